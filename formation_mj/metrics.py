"""Metrics: plain functions of a run's recorded arrays."""

import numpy as np

from formation_mj.runner import RunResult


def pair_distances(points: np.ndarray) -> np.ndarray:
    """(K, N(N-1)/2) distance of every unordered pair, from (K, N, 2) points [m]."""
    i, j = np.triu_indices(points.shape[1], 1)
    return np.linalg.norm(points[:, i] - points[:, j], axis=-1)


def signals(result: RunResult) -> dict[str, np.ndarray]:
    """Time series (K,) the claims check: ``leader_error``, ``formation_error`` (worst follower),
    ``min_pair_distance`` of the front points [m]."""
    cols = result.recording.columns
    leader = result.spec.law.leader - 1
    error = cols["error"]
    followers = np.delete(error, leader, axis=1)
    return {
        "leader_error": error[:, leader],
        "formation_error": followers.max(axis=1),
        "min_pair_distance": pair_distances(cols["alpha"]).min(axis=1),
    }


def settling_time(result: RunResult) -> float:
    """Latest settling time any ``below_after`` claim of the scenario states [s]."""
    return max((c.after for c in result.spec.claims if c.check == "below_after"), default=0.0)


def _max(x: np.ndarray) -> float:
    return float(x.max()) if x.size else float("nan")


def metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Scalar metrics of a run.

    Saturation is time during which some wheel was asked for more than its motor's limit.
    """
    t = result.recording.t
    h = result.period
    cols = result.recording.columns
    after = t >= settling_time(result)
    saturated = cols["demand_ratio"] > 1.0
    k_min = int(np.argmin(series["min_pair_distance"]))
    dist = pair_distances(cols["alpha"])
    d = result.spec.law.d
    # Theorems 3-5 are for kinematic agents under a continuous-time law. A sampled law sees a pair
    # enter the field (22) only at the next sample, after closing v_c h; a robot that accelerates at
    # most a_max then needs v_c^2 / (4 a_max) more (both brake) before the pair stops closing.
    entering = (dist[:-1] > d) & (dist[1:] <= d)
    closing_speed = (dist[:-1] - dist[1:])[entering] / h
    a_max = result.constants["max_acceleration_m_s2"]
    allowance = closing_speed * h + closing_speed**2 / (4 * a_max)
    out = {
        "leader_error_final_m": float(series["leader_error"][-1]),
        "formation_error_final_m": float(series["formation_error"][-1]),
        # NaN when the run ends before the settling time (a shortened run)
        "leader_error_max_after_settling_m": _max(series["leader_error"][after]),
        "formation_error_max_after_settling_m": _max(series["formation_error"][after]),
        "max_error_after_settling": max(
            _max(series["leader_error"][after]), _max(series["formation_error"][after])
        ),
        "min_pair_distance": float(series["min_pair_distance"][k_min]),
        "min_pair_distance_time_s": float(t[k_min]),
        "entry_closing_speed_m_s": float(closing_speed.max(initial=0.0)),
        "entry_allowance_m": float(allowance.max(initial=0.0)),
        "saturation_time_s": float(saturated.any(axis=1).sum() * h),
        "saturation_time_max_robot_s": float(saturated.sum(axis=0).max() * h),
        "max_demand_ratio": float(cols["demand_ratio"].max()),
        "max_command_speed_m_s": float(np.abs(cols["commands"][..., 0]).max()),
        "max_command_turn_rate_rad_s": float(np.abs(cols["commands"][..., 1]).max()),
        "field_active_time_s": float(cols["field_active"].any(axis=1).sum() * h),
        "field_activations": int(
            np.count_nonzero(np.diff(cols["field_active"].astype(np.int8), axis=0) == 1)
            + cols["field_active"][0].sum()
        ),
    }
    out.update({k: float(v) for k, v in result.constants.items()})
    return out
