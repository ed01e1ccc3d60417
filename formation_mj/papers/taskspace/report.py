"""Seed 004's sections of the bench report: the reproduction finding (the bursts and the variants
that remove them), MuJoCo's loop against the oracle, and each digital controller's periods."""

import numpy as np

from formation_mj.formatting import cell, fmt
from formation_mj.papers.taskspace.metrics import burst
from formation_mj.recording import Outcome


def _claims(o: Outcome) -> str:
    """Each claim's id with pass / FAIL / n/a."""
    said = {True: "pass", False: "FAIL", None: "n/a"}
    return ", ".join(f"{c.id} {said[c.passed]}" for c in o.claims)


def finding(groups: list[list[Outcome]]) -> list[str]:
    """The bursts per scenario and robot, the claims each variant recovers, MuJoCo's loop beside
    the oracle, and the digital controllers' periods (every seed-004 scenario's first trial)."""
    firsts = [[o for o in g if o.result.first_trial] for g in groups]
    firsts = [g for g in firsts if g]
    if not firsts:
        return []
    n = max(o.result.spec.robots.n for g in firsts for o in g)
    head = " | ".join(f"R{i + 1}" for i in range(n))
    variants, robots, agreement, periods = [], [], [], []
    for g in firsts:
        by_plant = {o.result.plant: o for o in g}
        for o in g:
            r, m = o.result, o.metrics
            b = burst(r)
            late = b["late_velocity_error"]
            worst = int(np.nanargmax(late)) if np.isfinite(late).any() else None
            variants.append(
                f"| {r.spec.name} | {r.plant} | "
                f"{fmt(float(late[worst]) if worst is not None else np.nan)}"
                f"{f' (R{worst + 1})' if worst is not None else ''} | "
                f"{fmt(float(np.nanmin(b['theta_k_min'])))} / "
                f"{fmt(float(np.nanmax(b['theta_k_max'])))} | "
                f"{fmt(m['formation_error_at_claim_m'])} | {_claims(o)} |"
            )
            cells = [fmt(float(v)) for v in late] + [""] * (n - len(late))
            robots.append(f"| {r.spec.name} | {r.plant} | " + " | ".join(cells) + " |")
            counts = r.counts
            if "controller_periods" in counts:
                cells = [
                    (f"{k}" if h is None else f"{k} / {fmt(h)} @ {fmt(at)}")
                    + (f" ({f} floored)" if f else "")
                    for k, h, at, f in zip(
                        counts["controller_periods"], counts["shortest_period_s"],
                        counts["shortest_period_at_s"], counts["floored_periods"], strict=True,
                    )
                ]  # fmt: skip
                periods.append(f"| {r.spec.name} | {r.plant} | " + " | ".join(cells) + " |")
        if {"ideal", "mujoco"} <= by_plant.keys():
            a, b_ = by_plant["ideal"].metrics, by_plant["mujoco"].metrics
            agreement.append(
                f"| {g[0].result.spec.name} | "
                f"{fmt(a['position_agreement_at_claim_m'])} / {fmt(b_['position_agreement_at_claim_m'])} | "
                f"{fmt(abs(a['position_agreement_at_claim_m'] - b_['position_agreement_at_claim_m']))} | "
                f"{fmt(a['formation_error_at_claim_m'])} / {fmt(b_['formation_error_at_claim_m'])} | "
                f"{fmt(abs(a['formation_error_at_claim_m'] - b_['formation_error_at_claim_m']))} |"
            )  # fmt: skip
    out = [
        "## Seed 004: the reproduction finding",
        "",
        "At §4's gains the paper's promises (agreement within 15 s, the configuration within "
        "23 s) do not hold: after about 13 s the link-length estimates theta-hat_k of some arms "
        "burst and drag their end effectors off. An independent implementation written from the "
        "paper alone (hand-derived dynamics, the law in NumPy and C, fixed-step RK4 down to "
        "0.25 us) agrees with this one term by term and reproduces the bursts; Theorem 2's V_1 "
        "does not rise during one (energy moves from the theta-tilde_d term into s^T H s / 2). "
        "The start-up transient seeds them (theta-hat_d jumps from 0 to about 29 within 1 ms), so "
        "the variants below (`*-true-estimates`, `*-at-rest`, `*-projected`, "
        "`*-slow-kinematics`, each case (a) with one change, and the 1 kHz digital controllers "
        "at gains they can hold) show which promises each recovers. The paper's own scenarios "
        "keep their claims and fail where they fail.",
        "",
        "| scenario | plant | "
        + cell("burst: max ||x-tilde dot_i|| after 15 s [m/s] (robot)")
        + " | theta-hat_k min / max over the run [m] | formation error at 23 s [m] | claims |",
        "|---|---|---|---|---|---|",
        *variants,
        "",
        "### The burst per robot: max of the velocity error norm after 15 s [m/s]",
        "",
        f"| scenario | plant | {head} |",
        "|---|---|" + "---|" * n,
        *robots,
        "",
    ]
    if agreement:
        out += [
            "### MuJoCo's loop beside the oracle",
            "",
            "The oracle integrates the continuous law with (1b) (LSODA, Pinocchio); on MuJoCo each "
            "arm's digital controller picks its own period (forward Euler of (14b)-(14d), "
            "update-then-apply) and MuJoCo integrates one step per period. Bursts are sensitive "
            "to the start-up transient, so the plants may part after 13 s.",
            "",
            "| scenario | "
            + cell("max ||x-tilde|| at 15 s: ideal / mujoco [m]")
            + " | difference | formation error at 23 s: ideal / mujoco [m] | difference |",
            "|---|---|---|---|---|",
            *agreement,
            "",
        ]
    if periods:
        out += [
            "### The digital controllers' periods",
            "",
            "Per robot: periods taken / the shortest the rule chose [s] @ when [s] (and how many "
            "the floor raised). The rule: h = min(step_max, safety K / (Gamma_d ||Y_d||_F^2), "
            "safety 2 alpha / (Gamma_k ||Y_k||_F^2)); fixed-period controllers show their "
            "period count only.",
            "",
            f"| scenario | plant | {head} |",
            "|---|---|" + "---|" * n,
            *periods,
            "",
        ]
    return out


def sweep(rows: list[dict], plan: dict, folder) -> list[str]:
    """A seed-004 sweep's section: per grid point, how many runs finished (a diverging run is a
    row with its error), each claim's pass rate, and the spread of the formation error at 23 s
    and of the burst over the seeds (min / median / max; the disturbances mu_i are drawn from
    the seed)."""
    points: dict[tuple, list[dict]] = {}
    for r in rows:
        points.setdefault(tuple(r["overrides"]), []).append(r)
    ids = sorted({c["id"] for r in rows for c in r["claims"]})
    lines = []
    for point, runs in points.items():
        done = [r for r in runs if r["error"] is None]
        rates = []
        for claim in ids:
            said = [c["passed"] for r in done for c in r["claims"] if c["id"] == claim]
            judged = [p for p in said if p is not None]
            rates.append(f"{sum(judged)}/{len(judged)}" if judged else "n/a")
        spread = []
        for metric in ("formation_error_at_claim_m", "velocity_agreement_at_claim_m_s"):
            v = np.array([r["metrics"].get(metric, np.nan) for r in done], dtype=float)
            v = v[np.isfinite(v)]
            spread.append(
                f"{fmt(float(v.min()))} / {fmt(float(np.median(v)))} / {fmt(float(v.max()))}"
                if v.size else "n/a"
            )  # fmt: skip
        first = next((r["error"] for r in runs if r["error"]), "")
        lines.append(
            f"| {cell(' '.join(point)) or '(the file)'} | {len(done)}/{len(runs)} | "
            + " | ".join(rates)
            + f" | {' | '.join(spread)} | {cell(first[:120])} |"
        )
    return [
        "## Seed 004: claims and spread over the sweep",
        "",
        "Per grid point: runs that finished (the rest diverged: the first error is shown), each "
        "claim's pass rate over the finished runs, and min / median / max over the seeds of the "
        "formation error at 23 s and of max ||x-tilde dot|| at 15 s. Each seed draws its own "
        "disturbances mu_i, uniform in [-1, 1] N m.".replace("||", "\\|\\|"),
        "",
        "| grid point | finished | " + " | ".join(ids) + " | formation error at 23 s [m] "
        "| velocity error at 15 s [m/s] | first error |",
        "|---|---|" + "---|" * len(ids) + "---|---|---|",
        *lines,
        "",
    ]
