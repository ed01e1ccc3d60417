"""Seed 002's section of the bench report: per scenario and plant, the objectives' settling time,
overshoot and final error, and the linearised prediction beside the measured rate."""

from formation_mj.formatting import fmt
from formation_mj.papers.observer.metrics import OBJECTIVES
from formation_mj.recording import Outcome


def objectives(groups: list[list[Outcome]]) -> list[str]:
    """The objectives table and the rate table, every seed-002 scenario's first trial."""
    rows, rates = [], []
    for outcomes in groups:
        for o in outcomes:
            if not o.result.first_trial:
                continue
            m, name, plant = o.metrics, o.result.spec.name, o.result.plant
            cells = [
                f"{fmt(m[f'{k}_settling_s'])} / {fmt(m[f'{k}_overshoot'])} / {fmt(m[f'{k}_final'])}"
                for k in OBJECTIVES
            ]
            rows.append(
                f"| {name} | {plant} | "
                + " | ".join(cells)
                + f" | {fmt(m['lateral_error_final_m'])} |"
            )
            rates.append(
                f"| {name} | {plant} | {o.result.spec.law.topology} | {fmt(m['lambda_min_re'])} | "
                f"{fmt(m['rate_observer'])} / {fmt(m['rate_heading'])} / {fmt(m['rate_z23'])} | "
                f"{'yes' if m['hurwitz'] else 'no'} | {fmt(m['rate_predicted'])} | "
                f"{fmt(m['rate_measured'])} | {fmt(m['rate_ratio'])} |"
            )
    if not rows:
        return []
    return [
        "## Seed 002 (reconstructed law): the objectives",
        "",
        "The dissertation stops before its law; these runs use the reconstruction of "
        "shared/notes/seed-002-observer-law.md. Per objective: settling time [s] (2 % band of "
        "the error's peak; inf: not within the run) / overshoot (peak over initial, minus 1) / "
        "final error. On the line the lateral error is not driven to zero (the leader is not "
        "persistently exciting): the last column shows what is left.",
        "",
        "| scenario | plant | observers | heading (3.11) | formation (3.7) | centroid (3.12) "
        "| lateral error left [m] |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        "### Linearised prediction beside the measured rate",
        "",
        "Rates [1/s] of the observers (k_zeta min Re eig(L + mu B)), of the heading (k_omega "
        "min Re eig(L + B)) and of (z_2, z_3) (the slowest root of s^2 + k1 lambda s + "
        "omega_0^2 (1 + k2 lambda) over the eigenvalues lambda of L + B; omega_0 the RMS on the "
        "eight); measured: minus the log-slope of the chained-form error's envelope.",
        "",
        "| scenario | plant | topology | min Re lambda(L + B) | rates obs / heading / (z2, z3) "
        "| Hurwitz | predicted | measured | measured / predicted |",
        "|---|---|---|---|---|---|---|---|---|",
        *rates,
        "",
    ]
