"""Metrics every paper shares: helpers over recorded series and the costs every run has.

A paper's own metrics live in its folder (``papers/<paper>/metrics.py``); numbers that belong to a
paper (a promised time, a tolerance) come from its scenario file's claims, never from here.
"""

import numpy as np

from formation_mj.geometry import closest_on_arcs, front_points, pair_distances, unicycle_of
from formation_mj.kinds import produces
from formation_mj.recording import RunResult


def max_or_nan(x: np.ndarray) -> float:
    """Largest element, NaN for none (a window a shortened run never reached)."""
    return float(x.max()) if x.size else float("nan")


def min_or_nan(x: np.ndarray) -> float:
    """Smallest element, NaN for none."""
    return float(x.min()) if x.size else float("nan")


def settling(t: np.ndarray, signal: np.ndarray, bound: float) -> float:
    """First time from which ``signal`` stays at or below ``bound`` [s]; inf if it never does, NaN
    without a bound."""
    if not np.isfinite(bound):
        return float("nan")
    ok = np.flip(np.logical_and.accumulate(np.flip(signal <= bound)))
    return float(t[np.argmax(ok)]) if ok.any() else float("inf")


def value_at(t: np.ndarray, signal: np.ndarray, when: float) -> float:
    """The signal at the first sample at or after ``when`` (NaN when the run is shorter)."""
    k = np.searchsorted(t, when - 1e-9)
    return float(signal[k]) if k < len(t) else float("nan")


def claim_on(result: RunResult, signal: str, check: str = "below_after"):
    """The scenario's first claim of ``check`` on ``signal``, or None: where a paper's metric takes
    its time or tolerance from (the scenario file states them, the metric never does)."""
    return next((c for c in result.spec.claims if c.signal == signal and c.check == check), None)


@produces(
    "saturation_time_s",
    "saturation_time_max_robot_s",
    "max_demand_ratio",
    "max_acceleration_m_s2",
    "max_speed_limit_m_s",
)
def common(result: RunResult) -> dict[str, float]:
    """Costs of every run: time with some actuator saturated (any robot; the worst robot) [s], the
    largest demand / limit ratio, and the plant's acceleration [m/s^2] and speed [m/s] limits."""
    ratio, h = result.recording.columns["demand_ratio"], result.period
    saturated = ratio > 1.0
    return {
        "saturation_time_s": float(saturated.any(axis=1).sum() * h),
        "saturation_time_max_robot_s": float(saturated.sum(axis=0).max() * h),
        "max_demand_ratio": float(ratio.max()),
        "max_acceleration_m_s2": float(result.max_acceleration),
        "max_speed_limit_m_s": float(result.max_speed),
    }


def commanded_unicycle(result: RunResult) -> np.ndarray:
    """(K, N, 2) every robot's command as (v, w): a law that commands a front point's planar
    velocity (it observes ``positions``) mapped through ``geometry.unicycle_of``."""
    cols = result.recording.columns
    if "positions" not in cols:
        return cols["commands"]
    theta = cols["poses"][..., 2]
    return unicycle_of(
        cols["commands"], np.cos(theta), np.sin(theta), result.spec.robots.front_point
    )


#: The suffix of a series judged between samples: a scenario with a claim on one has MuJoCo's
#: wheeled robots keep every physics step's poses (``runner.build_plant``).
BETWEEN = "_between"


def closest_between_samples(result: RunResult, ell: float) -> np.ndarray:
    """(K,) the smallest distance of any two robots' points ell ahead of their axles over each
    period [t_k, t_k+1] [m] (the last row: at the last sample), where samples alone could miss a
    pass-through. The ideal plant: each robot on the exact arc of the command it was given
    (``geometry.closest_on_arcs``). MuJoCo: the poses of every physics step of the period (the
    plant's trace, ``between``), where the run kept them; else the arcs of the velocities each
    robot had at the sample (the physics' own motion within a period leaves that arc by about
    a_max h^2 / 2, 0.24 mm for the diff-drive robots at 10 ms, and a front point by l times the
    angular acceleration's share more)."""
    cols, h = result.recording.columns, result.period
    poses = cols["poses"]
    if poses.shape[1] < 2:
        return np.full(len(poses), np.inf)
    at = pair_distances(front_points(poses, ell)).min(axis=1)
    if result.plant != "ideal" and "between" in cols:  # (K, S, N, 3): steps up to sample k
        steps = cols["between"][1:]  # the physics steps of [t_k, t_k+1], k < K - 1
        flat = steps.reshape(-1, *steps.shape[2:])
        inside = pair_distances(front_points(flat, ell)).min(axis=1)
        inside = inside.reshape(steps.shape[:2]).min(axis=1)
        return np.minimum(at, np.concatenate([inside, at[-1:]]))
    if result.plant == "ideal":
        vw = commanded_unicycle(result)
    elif "positions" in cols:  # measured front-point velocities
        c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
        vw = unicycle_of(cols["velocities"], c, s, result.spec.robots.front_point)
    else:
        vw = cols["velocities"]
    return np.concatenate([closest_on_arcs(poses, vw, h, ell), at[-1:]])
