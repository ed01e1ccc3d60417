"""Shared tasks: several laws on the same robots, starts, leader, formation and claims.

A task is a ``[task]`` table (``schema.Task``, in ``scenarios/tasks/``); a scenario of one law on
it extends the task's file and gives that law's own gains, and the law's ``TASK`` mapping fills in
the rest of its ``[law]`` table (so the task is stated once). Every law on a task is judged by the
same series and costs, computed here from the recording alone (the robots' axle midpoints, the
commands the plant got, the demand on its motors), never from the law's own signals.
"""

import numpy as np

from formation_mj.geometry import pair_distances
from formation_mj.kinds import produces
from formation_mj.metrics import claim_on, closest_between_samples, commanded_unicycle, settling

#: Columns of the comparison: (heading, metric, format).
COLUMNS = (
    ("place error at the end [m]", "task_place_error_final_m", ".3g"),
    ("formation (shape) error at the end [m]", "task_formation_error_final_m", ".3g"),
    ("tracking error at the end [m]", "task_tracking_error_final_m", ".3g"),
    ("settling [s]", "task_settling_s", ".3g"),
    ("closest bodies at the samples [m]", "task_min_pair_distance_m", ".3g"),
    ("and between them [m]", "task_min_pair_distance_between_m", ".3g"),
    ("effort: integral of sum v^2 [m^2/s]", "task_effort_v", ".3g"),
    ("integral of sum w^2 [rad^2/s]", "task_effort_w", ".3g"),
    ("saturated share", "task_saturated_share", ".3g"),
    ("broadcasts sent", "task_broadcasts", ".0f"),
)


def _places(result) -> tuple[np.ndarray, np.ndarray]:
    """(K, N, 2) axle midpoints and (K, N, 2) their places p_0(t) + c_i."""
    task, rec = result.spec.task, result.recording
    points = rec.columns["poses"][..., :2]
    lead = task.leader.leader().path(rec.t)
    return points, lead[:, None, :] + np.asarray(task.formation)[None]


@produces("task_place_error", "task_formation_error", "task_tracking_error",
          "task_min_pair_distance", "task_min_pair_distance_between")  # fmt: skip
def signals(result) -> dict[str, np.ndarray]:
    """A task's series, (K,) each [m]: the largest distance of a robot from its place, of the
    shape (places and robots about their centroids), of the centroid from the places' centroid,
    and the closest pair of robots (axle midpoints) at the samples and over each period
    (``metrics.closest_between_samples``)."""
    points, places = _places(result)
    gap = points - places
    shape = gap - gap.mean(axis=1, keepdims=True)
    n = points.shape[1]
    return {
        "task_place_error": np.linalg.norm(gap, axis=-1).max(axis=1),
        "task_formation_error": np.linalg.norm(shape, axis=-1).max(axis=1),
        "task_tracking_error": np.linalg.norm(gap.mean(axis=1), axis=-1),
        "task_min_pair_distance": pair_distances(points).min(axis=1)
        if n > 1
        else np.full(len(gap), np.inf),
        "task_min_pair_distance_between": closest_between_samples(result, 0.0),
    }


@produces("task_place_error_final_m", "task_formation_error_final_m",
          "task_tracking_error_final_m", "task_settling_s", "task_min_pair_distance_m",
          "task_min_pair_distance_between_m",
          "task_effort_v", "task_effort_w", "task_saturated_share", "task_broadcasts")  # fmt: skip
def metrics(result, series: dict[str, np.ndarray]) -> dict[str, float]:
    """A task's costs: the errors at the end [m], the settling of the place error below its
    claim's bound [s], the closest bodies [m], the effort (integrals of sum_i v_i^2 and w_i^2 of
    the commands, rectangle rule over the periods), the share of robot-periods with a motor
    saturated (NaN where the plant has no limits), and the broadcasts sent (the network's count;
    a law without one broadcasts every robot's state every period)."""
    t, h = result.recording.t, result.period
    claim = claim_on(result, "task_place_error")
    vw = commanded_unicycle(result)
    sent = result.counts.get("transmissions")
    ratio = result.recording.columns["demand_ratio"]
    return {
        "task_place_error_final_m": float(series["task_place_error"][-1]),
        "task_formation_error_final_m": float(series["task_formation_error"][-1]),
        "task_tracking_error_final_m": float(series["task_tracking_error"][-1]),
        "task_settling_s": settling(t, series["task_place_error"], claim.bound)
        if claim
        else float("nan"),
        "task_min_pair_distance_m": float(series["task_min_pair_distance"].min()),
        "task_min_pair_distance_between_m": float(series["task_min_pair_distance_between"].min()),
        "task_effort_v": float((vw[..., 0] ** 2).sum() * h),
        "task_effort_w": float((vw[..., 1] ** 2).sum() * h),
        "task_saturated_share": float((ratio > 1).mean()) if result.limited else float("nan"),
        "task_broadcasts": float(np.sum(sent)) if sent is not None else float(ratio.size),
    }


def comparison(outcomes: list) -> list[str]:
    """The report's section "Laws on shared tasks": per task and plant, one row per law (its
    first trial) with the claims passed, the task's costs and the wall time; empty where no
    outcome ran on a task."""
    firsts = {}  # a scenario's first trial on each plant (a task's claims judge one start)
    for o in outcomes:
        if o.result.spec.task is not None:
            firsts.setdefault((o.result.spec.name, o.result.plant), o)
    on = list(firsts.values())
    if not on:
        return []
    lines = [
        "## Laws on shared tasks",
        "",
        "Each task states the robots, their starts, the leader's path, the formation, the graph and "
        "the claims once (`scenarios/tasks/`); each law maps it into its own `[law]` table. The "
        "errors are of the axle midpoints against their places p_0(t) + c_i, from the recording "
        "alone, whatever the law controls.",
        "",
    ]
    tasks = dict.fromkeys((o.result.spec.task.name, o.result.plant) for o in on)
    for task, plant in tasks:
        rows = [o for o in on if (o.result.spec.task.name, o.result.plant) == (task, plant)]
        head = ["law", "scenario", "claims passed", *(c[0] for c in COLUMNS), "wall [s]"]
        lines += [f"### {task} on {plant}", "", "| " + " | ".join(head) + " |",
                  "|" + "---|" * len(head)]  # fmt: skip
        for o in rows:
            judged = [c for c in o.claims if c.passed is not None]
            passed = sum(c.passed for c in judged)
            cells = [
                o.result.spec.law.kind,
                f"`{o.result.spec.name}`",
                f"{passed}/{len(judged)}",
                *(_cell(o.metrics.get(m), f) for _, m, f in COLUMNS),
                f"{o.result.wall_time_s:.1f}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
        failed = [
            (o.result.spec.law.kind, c.id) for o in rows for c in o.claims if c.passed is False
        ]
        if failed:
            lines += ["", "Failed: " + "; ".join(f"{k}: {c}" for k, c in failed) + "."]
        lines.append("")
    return lines


def _cell(x, fmt: str) -> str:
    return "-" if x is None or not np.isfinite(x) else format(x, fmt)
