"""Seed 000's section of the bench report: Table 2 regenerated beside the paper's rows."""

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
