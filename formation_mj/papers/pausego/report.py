"""Seed 003's section of the bench report: Table 1 regenerated over the trials beside the paper's."""

import math
import statistics

import numpy as np

from formation_mj.formatting import fmt
from formation_mj.recording import Outcome

# Table 1 of seed 003: per follower, (k^c / p min, mode, max), steady phase (mean, se), max error.
PAPER = {2: ((6, 7, 7), (2.02, 0.15), 0.23), 3: ((11, 11, 14), (2.20, 0.24), 0.29)}


def trial_stats(outcomes: list[Outcome], robot: int) -> list[str]:
    """Table 1's cells for ``robot`` over one plant's trials (a failed identification is n.a.)."""
    k = [o.metrics[f"k{robot}_converged"] for o in outcomes]
    phase = [o.metrics[f"phase_r{robot}_rad"] for o in outcomes]
    error = [o.metrics[f"error_r{robot}_rad"] for o in outcomes]
    settled = [int(v) for v in k if math.isfinite(v)]
    if settled:
        mode = min(statistics.multimode(settled))  # the smallest of the most frequent
        ks = [str(min(settled)), str(mode), str(max(settled))]
    else:
        ks = ["n.a."] * 3
    unsettled = len(k) - len(settled)
    ks[-1] += f" ({unsettled} never)" * bool(unsettled)
    finite = [v for v in phase if math.isfinite(v)]
    mean = fmt(float(np.mean(finite))) if finite else "n.a."
    se = fmt(float(np.std(finite, ddof=1) / math.sqrt(len(finite)))) if len(finite) > 1 else "n.a."
    worst = [v for v in error if math.isfinite(v)]
    return [*ks, mean, se, fmt(max(worst)) if worst else "n.a."]


def table2(outcome: Outcome, iterations: int = 10) -> list[str]:
    """The appendix's Table 2 for one run: per iteration, the phase distances 2 arcsin(d~ / 2R)
    each robot read behind and ahead [rad], n.a. where none, false readings in [brackets]."""
    cols, radius = outcome.result.recording.columns, outcome.result.spec.robots.track.radius
    readings, false = cols["readings"], cols["false"]
    n = readings.shape[1]
    head = " | ".join(f"Back {i + 1} | Front {i + 1}" for i in range(n))
    rows = []
    for k in range(min(iterations, len(readings))):
        cells = []
        for i in range(n):
            for side in (0, 1):
                d = readings[k, i, side]
                if not math.isfinite(d):
                    cells.append("n.a.")
                    continue
                phi = fmt(2 * math.asin(min(d / (2 * radius), 1.0)))
                cells.append(f"[{phi}]" if false[k, i, side] else phi)
        rows.append(f"| {k + 1} | " + " | ".join(cells) + " |")
    return [
        f"Table 2 analogue, {outcome.result.plant} plant, seed {outcome.result.seed}: phase "
        "distances read behind and ahead (rad), n.a. where the sonar gave none, [false readings].",
        "",
        f"| iteration | {head} |",
        "|---|" + "---|" * (2 * n),
        *rows,
        "",
    ]


def table1(groups: list[list[Outcome]]) -> list[str]:
    """Table 1 regenerated for every pause-and-go scenario, per plant, beside the paper's rows."""
    lines = []
    for outcomes in groups:
        spec = outcomes[0].result.spec
        if not any(p.metric == "k2_converged" for p in spec.published):
            continue  # a scenario that does not reproduce Table 1
        plants = list(dict.fromkeys(o.result.plant for o in outcomes))
        rows = []
        for robot in (2, 3):
            (k_min, k_mode, k_max), (mean, se), worst = PAPER[robot]
            rows.append(
                f"| robot {robot} | paper (hardware) | 5 | {k_min} | {k_mode} | {k_max} | {mean} "
                f"| {se} | {worst} |"
            )
            for plant in plants:
                runs = [o for o in outcomes if o.result.plant == plant]
                cells = trial_stats(runs, robot)
                rows.append(
                    f"| robot {robot} | {plant} | {len(runs)} | " + " | ".join(cells) + " |"
                )
        lines += [
            f"## Table 1 of seed 003, regenerated: {spec.name}",
            "",
            "k^c / p: the first iteration at which follower i, knowing its pursuant, switches to "
            "omega_ref (the spacing achieved, §2.2); steady Theta_{i,i-1}: its mean from the "
            "earliest formation-error claim's time on, per trial, then mean and standard error "
            "over the trials; max error: the largest |mean - 2 pi / N| over the trials.",
            "",
            "| follower | source | trials | k^c/p min | mode | max | Theta mean (rad) | se (rad) "
            "| max error (rad) |",
            "|---|---|---|---|---|---|---|---|---|",
            *rows,
            "",
        ]
        first = [o for o in outcomes if o.result.first_trial]
        lines += table2(first[-1])  # the last plant: MuJoCo's sonar where there is one
    return lines
