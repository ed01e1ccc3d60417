"""The bench report: every scenario of a suite on each of its plants, side by side (md + json + png)."""

import json
import math
from pathlib import Path

from formation_mj import __version__, plots
from formation_mj.evaluate import Outcome


def _fmt(x: float) -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return "n/a"
        return str(int(x)) if x.is_integer() and abs(x) < 1e12 else f"{x:.4g}"
    return str(x)


def _cell(text: str) -> str:
    """Text safe inside a markdown table cell (norms are written with bars)."""
    return text.replace("|", "\\|")


# Constants the law derives and the plant imposes, shown beside the costs.
CONSTANTS = [
    ("epsilon [1/s], field gain 4 (2 eta_hat / d)", "epsilon"),
    ("eta_hat [m/s], Lemma 2 velocity bound", "eta_hat"),
    ("||A^-1|| of Lemma 2", "norm_A_inv"),
    ("eta_m, eta_c [m/s]", ("eta_m", "eta_c")),
    (
        "largest (v, w) commanded [m/s, rad/s]",
        ("max_command_speed_m_s", "max_command_turn_rate_rad_s"),
    ),
    ("plant acceleration limit [m/s^2] (wheeled robots)", "max_acceleration_m_s2"),
    ("closing speed entering a field [m/s]", "entry_closing_speed_m_s"),
    ("no-collision allowance [m]", "entry_allowance_m"),
    ("||L_d^T||, ||Upsilon L_d^T|| of (23), (45)", ("norm_Ld", "norm_Upsilon_Ld")),
    ("longest self-triggered interval (45) at l_i = 0 [s]", "tau_max_s"),
    ("samples where e^|l_i| zeroed a threshold", "threshold_underflow"),
    ("estimators on their sliding surfaces from t_1 [s]", "estimator_settling_s"),
    (
        "max ||x-tilde||, ||x-tilde dot|| at t = 15 s [m, m/s]",
        ("position_agreement_at_15s_m", "velocity_agreement_at_15s_m_s"),
    ),
    (
        "max formation error at 23 s, at the end [m]",
        ("formation_error_at_23s_m", "formation_error_final_m"),
    ),
    (
        "settling below the bounds: positions, velocities, formation [s]",
        ("position_agreement_settling_s", "velocity_agreement_settling_s", "formation_settling_s"),
    ),
    ("largest rise of V_1 above its running minimum / V_1(t_1), Theorem 2", "lyapunov_rise_max"),
    ("largest joint torque [N m]", "max_torque_Nm"),
    ("largest adaptive gain beta", "max_beta"),
    ("largest link-length estimate error at the end [m]", "link_length_error_final_m"),
    (
        "estimator step [s]; implicit steps off the surface",
        ("estimator_step_s", "clipped_estimator_steps"),
    ),
    ("closed-loop right-hand sides per simulated s", "rhs_evaluations_per_s"),
]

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
        if spec.law.kind != "circle" or spec.law.trigger == "periodic":
            continue
        paper = {p.metric: p.paper for p in spec.published}
        for o in outcomes:
            cells = [f"{_fmt(o.metrics[m])} ({paper.get(m, '-')})" for _, m in TABLE2]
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


def _limited(o: Outcome, value: float) -> float | str:
    """A value only meaningful on a plant with actuator limits."""
    limited = o.result.plant != "ideal" and not o.result.spec.robots.arms  # arms: unlimited motors
    return value if limited else "no limits"


def scenario_section(outcomes: list[Outcome], figures: list[Path], root: Path) -> list[str]:
    """Markdown of one scenario: claims with margins per plant, published vs measured, costs."""
    spec = outcomes[0].result.spec
    lines = [
        f"## {spec.name}: {spec.title}",
        "",
        f"*{spec.paper.citation}*, {spec.paper.section}.",
        "",
    ]
    lines += [
        "| claim | source | "
        + " | ".join(f"{o.result.plant}: measured / bound (margin)" for o in outcomes)
        + " |"
    ]
    lines += ["|---|---|" + "---|" * len(outcomes)]
    for k, claim in enumerate(outcomes[0].claims):
        cells = []
        for o in outcomes:
            c = o.claims[k]
            if c.passed is None:
                cells.append(f"n/a: the run ends before t = {c.after:g} s")
                continue
            mark = "PASS" if c.passed else "**FAIL**"
            cells.append(f"{mark} {_fmt(c.measured)} / {_fmt(c.bound)} ({_fmt(c.margin)})")
        when = (
            f" (t >= {claim.after:g} s)"
            if claim.check in ("below_after", "above_after")
            else " (whole run)"
        )
        lines.append(f"| `{claim.id}`{when} | {_cell(claim.source)} | " + " | ".join(cells) + " |")
    lines += [""] + [f"- `{c.id}` bound: {_cell(c.why)}" for c in spec.claims if c.why]
    lines += [
        "",
        "| published quantity | paper | " + " | ".join(o.result.plant for o in outcomes) + " |",
        "|---|---|" + "---|" * len(outcomes),
    ]
    for pub in spec.published:
        lines.append(
            f"| {pub.quantity} | {pub.paper} | "
            + " | ".join(_fmt(o.metrics[pub.metric]) for o in outcomes)
            + " |"
        )
    lines += [
        "",
        "| cost | " + " | ".join(o.result.plant for o in outcomes) + " |",
        "|---|" + "---|" * len(outcomes),
    ]
    rows = [
        ("control period [s]", lambda o: o.result.period),
        ("physics steps (continuous laws: right-hand sides)", lambda o: o.result.physics_steps),
        ("wall time [s]", lambda o: o.result.wall_time_s),
        ("simulated s per wall s", lambda o: o.result.sim_time_s / o.result.wall_time_s),
        ("physics steps per wall s", lambda o: o.result.physics_steps / o.result.wall_time_s),
        ("time with an actuator saturated [s]", lambda o: o.metrics["saturation_time_s"]),
        (
            "largest actuator demand / limit",
            lambda o: _limited(o, o.metrics["max_demand_ratio"]),
        ),
        ("time inside a repulsive field [s]", lambda o: o.metrics["field_active_time_s"]),
    ]
    for name, get in rows:
        try:
            values = [_fmt(get(o)) for o in outcomes]
        except KeyError:  # a cost this paper's runs do not have
            continue
        lines.append(f"| {name} | " + " | ".join(values) + " |")
    for name, keys in CONSTANTS:
        keys = keys if isinstance(keys, tuple) else (keys,)
        if all(k in outcomes[0].metrics for k in keys) and any(
            math.isfinite(o.metrics[k]) for o in outcomes for k in keys
        ):
            values = [", ".join(_fmt(o.metrics[k]) for k in keys) for o in outcomes]
            lines.append(f"| {_cell(name)} | " + " | ".join(values) + " |")
    lines += [""]
    lines += [f"![{p.stem}]({p.relative_to(root).as_posix()})" for p in figures]
    if spec.notes:
        lines += [
            "",
            "Choices made where the paper is silent:",
            "",
            "```",
            spec.notes.strip(),
            "```",
        ]
    return [*lines, ""]


def write(groups: list[list[Outcome]], out: Path, suite: str) -> bool:
    """report.md, report.json and figures into ``out``; returns whether every claim passed."""
    lines = [f"# formation-mj {__version__}: suite `{suite}`", ""]
    data = []
    for outcomes in groups:
        name = outcomes[0].result.spec.name
        figures = plots.write_all(outcomes, out, prefix=f"{name}-")
        lines += scenario_section(outcomes, figures, out)
        data.append({"scenario": name, "runs": [o.summary() for o in outcomes]})
    lines += table2(groups)
    passed = all(o.passed for g in groups for o in g)
    lines.insert(2, f"All claims pass: **{'yes' if passed else 'no'}**.\n")
    (out / "report.md").write_text("\n".join(lines))
    (out / "report.json").write_text(
        json.dumps(
            {"suite": suite, "version": __version__, "passed": passed, "scenarios": data}, indent=2
        )
        + "\n"
    )
    return passed
