"""Seed 000's sections of the bench report: Table 2 regenerated beside the paper's rows, and
Zeno behaviour against the sampling."""

import math

from formation_mj.formatting import fmt
from formation_mj.recording import Outcome

# Table 2 of seed 000: its columns, and the metrics that regenerate them.
TABLE2 = [
    ("average inter-event period (s)", "average_inter_event_period_s"),
    ("number of computation times", "computations_per_robot"),
    ("number of data transmission times", "transmissions_per_robot"),
]


def table2(groups: list[list[Outcome]]) -> list[str]:
    """Table 2 regenerated: each triggered circle scenario and plant beside the paper's row."""
    rows = []
    for outcomes in groups:
        spec = outcomes[0].result.spec
        if spec.law.trigger == "periodic":
            continue
        paper = {p.metric: p.paper for p in spec.published}
        for o in outcomes:
            cells = [f"{fmt(o.metrics[m])} ({paper.get(m, '-')})" for _, m in TABLE2]
            rows.append(f"| {spec.name} | {o.result.plant} | " + " | ".join(cells) + " |")
    if not rows:
        return []
    head = "| scenario | plant | " + " | ".join(name for name, _ in TABLE2) + " |"
    return [
        "## Table 2 of seed 000, regenerated: measured (paper)",
        "",
        "Per robot, averaged over the six robots; the paper's initial positions and its sigma, "
        "rho, b are not published, so magnitudes and relations compare, not digits.",
        "",
        head,
        "|---|---|" + "---|" * len(TABLE2),
        *rows,
        "",
    ]


def _exponent_limit(o: Outcome) -> float:
    """The largest |l_i| / unit^2 at which the paper's bound is still h: (33) under
    event-triggering, (45) under self-triggering (nan: no |l| makes it h)."""
    law, m, h = o.result.spec.law, o.metrics, o.result.period
    n = o.result.spec.robots.n
    if law.trigger == "self":  # (45): 2 pi / (phi (b + 1) ||L_d^T|| rho e^|l|) >= h
        arg = 2 * math.pi / (h * law.phi * (law.b + 1) * m["norm_Ld"] * law.rho)
    else:  # (33): 2 pi sigma / (phi (sqrt(N) rho e^|l| + sigma) ||Upsilon L|| ||Upsilon^-1||) >= h
        k = m["norm_Upsilon_Ld"] / math.sqrt(m["xi_min"])
        arg = (2 * math.pi * law.sigma / (h * law.phi * k) - law.sigma) / (math.sqrt(n) * law.rho)
    return math.log(arg) if arg > 0 else math.nan


def _sigma_needed(o: Outcome) -> float:
    """The sigma that makes (33) equal h at the run's largest |l_i| after settling, its trajectory
    held fixed (nan: none does); sigma enters (45) not at all."""
    law, m, h = o.result.spec.law, o.metrics, o.result.period
    k = m["norm_Upsilon_Ld"] / math.sqrt(m["xi_min"])
    room = 2 * math.pi - h * law.phi * k
    if law.trigger == "self" or room <= 0:
        return math.nan
    n = o.result.spec.robots.n
    return (
        h * law.phi * k * math.sqrt(n) * law.rho * math.exp(m["l_scaled_max_after_settling"]) / room
    )


def zeno(groups: list[list[Outcome]]) -> list[str]:
    """bound-covers-sampling explained: what |l|, sigma or r would bring the bound up to h, and
    no-zeno where the trigger was monitored on a fine grid."""
    rows, fine = [], []
    for outcomes in groups:
        for o in outcomes:
            spec, m = o.result.spec, o.metrics
            if spec.law.trigger == "periodic":
                continue
            if any(c.id == "no-zeno" for c in o.claims):
                verdict = {
                    c.id: "n/a" if c.passed is None else "PASS" if c.passed else "FAIL"
                    for c in o.claims
                }
                fine.append(
                    f"| {spec.name} | {o.result.plant} | {fmt(o.result.period)} | "
                    f"{fmt(m['zeno_margin_s'])} | {fmt(m['zeno_informative_events'])} | "
                    f"{fmt(m['zeno_violations'])} | {fmt(m['zeno_margin_m_s'])} | "
                    f"{fmt(m['zeno_informative_m_events'])} | {fmt(m['min_inter_event_s'])} | "
                    f"{fmt(m['intervals_at_h_floor'])} | {verdict['no-zeno']} | "
                    f"{verdict.get('bound-holds-for-m', 'n/a')} |"
                )
                continue
            limit, have = _exponent_limit(o), m["l_scaled_max_after_settling"]
            r = spec.law.radius
            radius = r * math.sqrt(limit / have) if limit > 0 and have > 0 else math.nan
            rows.append(
                f"| {spec.name} | {o.result.plant} | {fmt(o.result.period)} | "
                f"{fmt(m['zeno_bound_min_after_settling_s'])} | {fmt(have)} | {fmt(limit)} | "
                f"{fmt(_sigma_needed(o))} | {fmt(radius)} |"
            )
    if not rows and not fine:
        return []
    out = ["## Zeno behaviour and the sampling of seed 000", ""]
    if rows:
        out += [
            "`bound-covers-sampling`: the paper's lower bound on the inter-event time ((33) "
            "event-triggered, (45) self-triggered) against the sampling period h after the "
            "transient. Both bounds fall as e^-|l_i| (l_i = r^2 - ||p_hat_i||^2, in the trigger's "
            "length unit squared): the bound reaches h only while |l_i| stays below the limit "
            "shown. First order, the run's trajectory held fixed: the sigma that lifts (33) to h "
            "at the run's largest |l_i| (admissible only below 1; sigma does not enter (45)), and "
            "the radius r at which the same relative radius error keeps |l_i| (proportional to "
            "r^2) within the limit.",
            "",
            "| scenario | plant | h [s] | smallest bound after settling [s] | largest abs(l_i) "
            "after settling | largest abs(l_i) for bound >= h | sigma for bound >= h | "
            "r for bound >= h |",
            "|---|---|---|---|---|---|---|---|",
            *rows,
            "",
        ]
    if fine:
        out += [
            "`no-zeno`: the trigger monitored on a fine grid (the law's continuous-time ideal). "
            "The margin is the smallest (measured interval + grid step - the bound at its "
            "event) over every interval whose bound is positive; informative intervals are those "
            "whose bound exceeds the grid step, the only ones a measurement could refute; the "
            "share at the grid floor counts intervals of one grid step, where the bound "
            "underflowed to 0 (|l_i| > about 700) and every step triggers. The columns at m "
            "keep the intervals opened by the events of robot m = argmax_j |gamma_j "
            "delta_bar_j|, the one robot whose next interval Theorem 1's proof bounds by (33) "
            "(its inequality (29) holds for m alone). Where no-zeno fails and "
            "bound-holds-for-m passes, the paper's proof stands and its conclusion does not: "
            "another robot's delta_bar_i crosses zero, the threshold of (23) falls to zero with "
            "it while e_i grows at a rate its neighbours' held errors set, and its events "
            "accumulate geometrically before the crossing (Zeno behaviour; the paper's own model "
            "solved exactly shows it, tests/test_circle_law.py).",
            "",
            "| scenario | plant | grid [s] | margin [s] | informative intervals | intervals "
            "below the bound | margin at m [s] | informative at m | shortest interval [s] | "
            "share at the grid floor | no-zeno | bound-holds-for-m |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
            *fine,
            "",
        ]
    return out


def tables(groups: list[list[Outcome]]) -> list[str]:
    """Seed 000's report sections: Table 2, then Zeno and the sampling."""
    return table2(groups) + zeno(groups)
