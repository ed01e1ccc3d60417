"""Seed 001's claim series and metrics: tracking and formation errors, distances, field use."""

import numpy as np

from formation_mj.geometry import pair_distances
from formation_mj.kinds import produces
from formation_mj.metrics import closest_between_samples, max_or_nan
from formation_mj.papers.tvf.law import formation_targets, params
from formation_mj.recording import RunResult


@produces("leader_error", "formation_error", "min_pair_distance", "min_pair_distance_between",
          "min_axle_distance")  # fmt: skip
def signals(result: RunResult) -> dict[str, np.ndarray]:
    """``leader_error`` ||alpha_n - m||, ``formation_error`` (worst follower) ||alpha_i - alpha_i*||,
    ``min_pair_distance`` of the front points at the samples and ``min_pair_distance_between``
    over each period (``metrics.closest_between_samples``: Theorems 3-5 are for all t), and
    ``min_axle_distance`` of the axle midpoints (the bodies) [m]."""
    cols = result.recording.columns
    leader = result.spec.law.leader - 1
    error = true_errors(result)
    followers = np.delete(error, leader, axis=1)
    return {
        "leader_error": error[:, leader],
        "formation_error": followers.max(axis=1),
        "min_pair_distance": pair_distances(cols["front_points"]).min(axis=1),
        "min_pair_distance_between": closest_between_samples(result, result.spec.law.front_point),
        "min_axle_distance": pair_distances(cols["poses"][..., :2]).min(axis=1),
    }


def true_errors(result: RunResult) -> np.ndarray:
    """(T, N) ||alpha_i - alpha_i*|| of the recorded poses (the leader's: ||alpha_n - m||) [m]:
    the truth the claims judge, whatever a faulty sensor or a stale message made the law believe
    (without faults, the law's ``error`` to the bit)."""
    law, poses = result.spec.law, result.recording.columns["poses"]
    p = params(law, result.spec.robots.n)
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    alpha = np.empty((*poses.shape[:2], 2))
    alpha[..., 0] = poses[..., 0] + law.front_point * c  # eq. (2), as the law computes it
    alpha[..., 1] = poses[..., 1] + law.front_point * s
    n, t = p.graph.leader, result.recording.t
    # every recorded sample as a run of one, the law's own arithmetic (to the bit)
    mu = np.array([p.mu(float(tk))[0] for tk in t])[:, None, None]
    rows = len(t)
    turned = (c[:, n, None], s[:, n, None]) if p.rotating else (1.0, 0.0)  # R(theta_n) or I
    star = formation_targets(
        np.repeat(p.graph.averaging[None], rows, axis=0),
        np.repeat(p.c_bar[None], rows, axis=0),
        mu, alpha, *turned,
    )  # fmt: skip
    star[:, n] = np.array([p.leader(float(tk))[0] for tk in t])
    e = alpha - star
    return np.sqrt((e * e).sum(-1))


def settling_time(result: RunResult) -> float:
    """Latest settling time any ``below_after`` claim of the scenario states [s]."""
    return max((c.after for c in result.spec.claims if c.check == "below_after"), default=0.0)


def entry_allowance(result: RunResult) -> float:
    """What a sampled law on a real plant cannot avoid of the field's distance d [m], fixed before
    the run from the scenario and the robot model, never from the signal it judges.

    Theorems 3-5 are for kinematic agents under a continuous-time law. A sampled law sees a pair
    enter the field (22) only at the next sample, after closing v_c h, and robots that accelerate
    at most a_max then close v_c^2 / (4 a_max) more while both brake. v_c = 2 v_max: two robots
    head on at the speed limit v_max, the motors' (r times the wheel limit, mujoco) or, where the
    plant has none, the bound eta_hat of Lemma 2 on every robot's speed (the ideal plant). The
    front point's extra speed l |w| when a robot turns is not counted: at the motors' limit it
    would make the bound negative (no run could fail it), so the claim assumes the law's approach
    is a translation.
    """
    v_max = min(result.max_speed, result.constants["eta_hat"])
    v_c = 2.0 * v_max
    return float(v_c * result.period + v_c**2 / (4.0 * result.max_acceleration))


@produces(
    "leader_error_final_m", "formation_error_final_m", "leader_error_max_after_settling_m",
    "formation_error_max_after_settling_m", "max_error_after_settling", "min_pair_distance",
    "min_pair_distance_time_s", "min_pair_distance_between_m", "entry_closing_speed_m_s",
    "entry_allowance_m",
    "max_command_speed_m_s", "max_command_turn_rate_rad_s", "field_active_time_s",
    "field_activations",
)  # fmt: skip
def tracking(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Errors after the claims' settling time, the closest pass (at the samples and between them),
    the allowance of no-collision-less-sampling-allowance, the commands and the field's use."""
    t = result.recording.t
    h = result.period
    cols = result.recording.columns
    after = t >= settling_time(result)
    k_min = int(np.argmin(series["min_pair_distance"]))
    dist = pair_distances(cols["front_points"])
    d = result.spec.law.d
    entering = (dist[:-1] > d) & (dist[1:] <= d)
    closing_speed = (dist[:-1] - dist[1:])[entering] / h  # measured, for the report alone
    return {
        "leader_error_final_m": float(series["leader_error"][-1]),
        "formation_error_final_m": float(series["formation_error"][-1]),
        # NaN when the run ends before the settling time (a shortened run)
        "leader_error_max_after_settling_m": max_or_nan(series["leader_error"][after]),
        "formation_error_max_after_settling_m": max_or_nan(series["formation_error"][after]),
        "max_error_after_settling": max(
            max_or_nan(series["leader_error"][after]), max_or_nan(series["formation_error"][after])
        ),
        "min_pair_distance": float(series["min_pair_distance"][k_min]),
        "min_pair_distance_time_s": float(t[k_min]),
        "min_pair_distance_between_m": float(series["min_pair_distance_between"].min()),
        "entry_closing_speed_m_s": float(closing_speed.max(initial=0.0)),
        "entry_allowance_m": entry_allowance(result),
        "max_command_speed_m_s": float(np.abs(cols["commands"][..., 0]).max()),
        "max_command_turn_rate_rad_s": float(np.abs(cols["commands"][..., 1]).max()),
        "field_active_time_s": float(cols["field_active"].any(axis=1).sum() * h),
        "field_activations": int(
            np.count_nonzero(np.diff(cols["field_active"].astype(np.int8), axis=0) == 1)
            + cols["field_active"][0].sum()
        ),
    }
