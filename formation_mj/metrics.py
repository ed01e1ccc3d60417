"""Metrics: plain functions of a run's recorded arrays."""

import numpy as np

from formation_mj.runner import RunResult


def pair_distances(points: np.ndarray) -> np.ndarray:
    """(K, N(N-1)/2) distance of every unordered pair, from (K, N, 2) points [m]."""
    i, j = np.triu_indices(points.shape[1], 1)
    return np.linalg.norm(points[:, i] - points[:, j], axis=-1)


_COMMON = {
    "saturation_time_s",
    "saturation_time_max_robot_s",
    "max_demand_ratio",
    "max_acceleration_m_s2",
}
# Names of every signal and metric per law kind, so that scenario files can be checked before a run
# (tests/test_scenarios.py keeps these equal to what the functions below produce).
SIGNALS = {
    "tvf": {"leader_error", "formation_error", "min_pair_distance", "min_axle_distance"},
    "circle": {
        "radius_error",
        "spacing_error",
        "ccw_order",
        "min_pair_distance",
        "min_body_distance",
        "zeno_bound",
    },
    "taskspace": {
        "position_agreement",
        "velocity_agreement",
        "formation_error",
        "master_formation_error",
        "slave_formation_error",
        "estimate_error",
        "lyapunov_rise",
    },
}
METRICS = {
    "tvf": _COMMON
    | {
        "leader_error_final_m",
        "formation_error_final_m",
        "leader_error_max_after_settling_m",
        "formation_error_max_after_settling_m",
        "max_error_after_settling",
        "min_pair_distance",
        "min_pair_distance_time_s",
        "entry_closing_speed_m_s",
        "entry_allowance_m",
        "max_command_speed_m_s",
        "max_command_turn_rate_rad_s",
        "field_active_time_s",
        "field_activations",
        "epsilon",
        "eta_hat",
        "norm_A_inv",
        "eta_m",
        "eta_c",
    },
    "circle": _COMMON
    | {
        "average_inter_event_period_s",
        "min_inter_event_s",
        "max_events_per_sample",
        "computations_per_robot",
        "transmissions_per_robot",
        "computation_ratio",
        "transmission_ratio",
        "samples",
        "threshold_underflow",
        "radius_error_final",
        "spacing_error_final_rad",
        "order_defect_max_rad",
        "min_pair_distance",
        "max_speed_m_s",
        "norm_Ld",
        "norm_Upsilon_Ld",
        "xi_min",
        "tau_max_s",
        "zeno_bound_min_s",
        "zeno_bound_min_after_20s_s",
        "intervals_at_h_floor",
    },
    "taskspace": _COMMON
    | {
        "estimator_settling_s",
        "position_agreement_settling_s",
        "velocity_agreement_settling_s",
        "formation_settling_s",
        "position_agreement_at_15s_m",
        "velocity_agreement_at_15s_m_s",
        "formation_error_at_23s_m",
        "formation_error_final_m",
        "lyapunov_rise_max",
        "max_torque_Nm",
        "max_beta",
        "link_length_error_final_m",
        "max_theta_d_norm",
        "max_mu_hat_norm",
        "clipped_estimator_steps",
        "unconverged_estimator_steps",
        "rhs_evaluations_per_s",
        "estimator_step_s",
    },
}


def signals(result: RunResult) -> dict[str, np.ndarray]:
    """Time series (K,) the claims of the scenario's paper check."""
    kinds = {"tvf": _tvf_signals, "circle": _circle_signals, "taskspace": _taskspace_signals}
    return kinds[result.spec.law.kind](result)


def metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Scalar metrics of a run: the paper's own, then the costs every run has."""
    kind = {"tvf": _tvf_metrics, "circle": _circle_metrics, "taskspace": _taskspace_metrics}[
        result.spec.law.kind
    ]
    cols, h = result.recording.columns, result.period
    saturated = cols["demand_ratio"] > 1.0
    out = kind(result, series)
    out.update(
        {
            "saturation_time_s": float(saturated.any(axis=1).sum() * h),
            "saturation_time_max_robot_s": float(saturated.sum(axis=0).max() * h),
            "max_demand_ratio": float(cols["demand_ratio"].max()),
        }
    )
    out.update({k: float(v) for k, v in result.constants.items()})
    return out


def _tvf_signals(result: RunResult) -> dict[str, np.ndarray]:
    """Seed 001: ``leader_error``, ``formation_error`` (worst follower), ``min_pair_distance`` of
    the front points [m]."""
    cols = result.recording.columns
    leader = result.spec.law.leader - 1
    error = cols["error"]
    followers = np.delete(error, leader, axis=1)
    return {
        "leader_error": error[:, leader],
        "formation_error": followers.max(axis=1),
        "min_pair_distance": pair_distances(cols["alpha"]).min(axis=1),
        "min_axle_distance": pair_distances(cols["poses"][..., :2]).min(axis=1),
    }


def settling_time(result: RunResult) -> float:
    """Latest settling time any ``below_after`` claim of the scenario states [s]."""
    return max((c.after for c in result.spec.claims if c.check == "below_after"), default=0.0)


def _max(x: np.ndarray) -> float:
    return float(x.max()) if x.size else float("nan")


def _min(x: np.ndarray) -> float:
    return float(x.min()) if x.size else float("nan")


def _tvf_metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Seed 001: errors after settling, closest pass, the no-collision allowance, field use."""
    t = result.recording.t
    h = result.period
    cols = result.recording.columns
    after = t >= settling_time(result)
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
        "max_command_speed_m_s": float(np.abs(cols["commands"][..., 0]).max()),
        "max_command_turn_rate_rad_s": float(np.abs(cols["commands"][..., 1]).max()),
        "field_active_time_s": float(cols["field_active"].any(axis=1).sum() * h),
        "field_activations": int(
            np.count_nonzero(np.diff(cols["field_active"].astype(np.int8), axis=0) == 1)
            + cols["field_active"][0].sum()
        ),
    }
    return out


def _circle_signals(result: RunResult) -> dict[str, np.ndarray]:
    """Seed 000: ``radius_error`` max_i | ||p_hat_i|| - r | [m], ``spacing_error``
    max_i |alpha_i - alpha_i*| [rad], ``ccw_order`` 1 where Definition 1 holds (every alpha_i in
    (0, 2 pi), summing to 2 pi), ``min_pair_distance`` [m]."""
    cols, law = result.recording.columns, result.spec.law
    alpha = cols["alpha"]
    order = (alpha > 0).all(axis=1) & np.isclose(alpha.sum(axis=1), 2 * np.pi, rtol=0, atol=1e-9)
    return {
        "radius_error": np.abs(cols["radius"] - law.radius).max(axis=1),
        "spacing_error": np.abs(alpha - np.array(law.desired_angles)).max(axis=1),
        "ccw_order": order.astype(float),
        "min_pair_distance": pair_distances(cols["positions"]).min(axis=1),
        # bodies: axle midpoints of wheeled robots, the pucks' centres otherwise
        "min_body_distance": pair_distances(cols.get("poses", cols["positions"])[..., :2]).min(
            axis=1
        ),
        "zeno_bound": cols["zeno_bound"].min(axis=1),
    }


def _circle_metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Seed 000: Table 2's counts, the Zeno check, convergence at the end of the run.

    Counts are per robot and averaged over the robots, as Table 2 reports them (its computations
    are the run length over the average inter-event period: shared/notes/seed-000-circle-law.md).
    """
    counts = result.counts
    samples = len(result.recording.t)
    intervals = np.concatenate(counts["inter_event_times"])
    computations, transmissions = counts["computations"], counts["transmissions"]
    alpha_sum = result.recording.columns["alpha"].sum(axis=1)
    return {
        "average_inter_event_period_s": float(intervals.mean()) if intervals.size else float("nan"),
        "min_inter_event_s": float(intervals.min()) if intervals.size else float("inf"),
        "max_events_per_sample": float(counts["max_events_per_sample"]),
        "computations_per_robot": float(computations.mean()),
        "transmissions_per_robot": float(transmissions.mean()),
        "computation_ratio": float(computations.sum() / (samples * len(computations))),
        "transmission_ratio": float(transmissions.sum() / (samples * len(transmissions))),
        "samples": float(samples),
        "threshold_underflow": float(counts["threshold_underflow"]),
        "radius_error_final": float(series["radius_error"][-1]),
        "spacing_error_final_rad": float(series["spacing_error"][-1]),
        "order_defect_max_rad": float(np.abs(alpha_sum - 2 * np.pi).max()),
        "min_pair_distance": float(series["min_pair_distance"].min()),
        "max_speed_m_s": float(np.linalg.norm(result.recording.columns["commands"], axis=-1).max()),
        "zeno_bound_min_s": float(series["zeno_bound"].min()),
        "zeno_bound_min_after_20s_s": _min(series["zeno_bound"][result.recording.t >= 20.0]),
        # share of inter-event intervals at the sampling floor h: where the sampling, not the law,
        # kept the events apart
        "intervals_at_h_floor": float(np.mean(intervals <= 1.5 * result.period))
        if intervals.size
        else float("nan"),
    }


def surface_times(result: RunResult) -> np.ndarray:
    """(N,) t_1 (masters) and t_2 (slaves) of Theorems 2-3: for each robot the first instant from
    which its three estimators stay on their sliding surfaces (sigma_i = 0 or eps_i = 0) [s];
    inf if that never happens in the run."""
    on = result.recording.columns["on_surface"]
    t = result.recording.t
    stays = np.flip(np.logical_and.accumulate(np.flip(on, axis=0), axis=0), axis=0)
    first = np.argmax(stays, axis=0)
    return np.where(stays.any(axis=0), t[first], np.inf)


def surface_time(result: RunResult) -> float:
    """The latest of :func:`surface_times`: every estimator on its surface from then on [s]."""
    return float(surface_times(result).max())


def lyapunov_v1(result: RunResult) -> np.ndarray:
    """(K, N) V_1i of (16) (V*_3i of (22a) for slaves) with the true H_i(q), theta_d, mu_i.

    V_1i = s^T H s / 2 + theta-tilde_d^T theta-tilde_d / (2 Gamma_d) + mu-tilde^T mu-tilde /
    (2 Gamma_mu); the baseline (24) has no disturbance observer, and its V drops the mu term.
    The true parameters are the oracle's: the arm's base parameters (Pinocchio, from its MJCF) and
    the disturbances the run drew.
    """
    from formation_mj.laws import arm_models

    spec, cols = result.spec, result.recording.columns
    law = spec.law
    arms = arm_models(spec.robots.models)
    observer = law.variant != "baseline"
    v = np.zeros(cols["q"].shape[:2])
    for i, arm in enumerate(arms):
        n, p = arm.n, len(arm.columns)
        q, s = cols["q"][:, i, :n], cols["s"][:, i, :n]
        d_err = cols["theta_d"][:, i, :p] - arm.theta_d
        v[:, i] = 0.5 * (d_err * d_err).sum(axis=1) / law.gamma_d
        if observer:
            m_err = cols["mu_hat"][:, i, :n] - result.disturbances[i]
            v[:, i] += 0.5 * (m_err * m_err).sum(axis=1) / law.gamma_mu
        for k in range(len(q)):
            v[k, i] += 0.5 * s[k] @ arm.mass_matrix(q[k]) @ s[k]
    return v


def _taskspace_signals(result: RunResult) -> dict[str, np.ndarray]:
    """Seed 004: the agreement errors max_i ||x-tilde_i|| [m] and max_i ||x-tilde dot_i|| [m/s] of
    Figs. 5-6, the formation errors of Definitions 1-2 [m] (all, masters, slaves), the estimators'
    own formation error [m], and ``lyapunov_rise``: max_i (V_1i(t) - min_{t_1 <= tau <= t} V_1i) /
    V_1i(t_1), how far V_1i has climbed back above its lowest value since the estimators' surface
    time t_1 (t_2 for slaves, each robot its own), relative to V_1i(t_1); Theorem 2
    (V_1' = -s^T K s) says 0 (0 before t_1, where it promises nothing; inf for a robot whose
    estimators never stay on their surface, where it cannot be checked)."""
    cols = result.recording.columns
    m = result.spec.law.masters
    form = cols["formation_error"]
    v1 = lyapunov_v1(result)
    t = result.recording.t
    rise = np.zeros_like(v1)
    for i, t1 in enumerate(surface_times(result)):
        after = t >= t1
        if not after.any():  # never on its surface: Theorem 2 cannot be checked, the claim fails
            rise[:, i] = np.inf
            continue
        v = v1[after, i]
        rise[after, i] = (v - np.minimum.accumulate(v)) / (v[0] if v[0] > 0 else np.inf)
    rise = rise.max(axis=1)
    return {
        "position_agreement": np.linalg.norm(cols["x_tilde"], axis=-1).max(axis=1),
        "velocity_agreement": np.linalg.norm(cols["x_tilde_dot"], axis=-1).max(axis=1),
        "formation_error": form.max(axis=1),
        "master_formation_error": form[:, :m].max(axis=1),
        "slave_formation_error": form[:, m:].max(axis=1),
        "estimate_error": cols["estimate_error"].max(axis=1),
        "lyapunov_rise": rise,
    }


def settling(t: np.ndarray, signal: np.ndarray, bound: float) -> float:
    """First time from which ``signal`` stays at or below ``bound`` [s]; inf if it never does."""
    ok = np.flip(np.logical_and.accumulate(np.flip(signal <= bound)))
    return float(t[np.argmax(ok)]) if ok.any() else float("inf")


def _at(t: np.ndarray, signal: np.ndarray, when: float) -> float:
    """The signal at the first sample at or after ``when`` (NaN when the run is shorter)."""
    k = np.searchsorted(t, when - 1e-9)
    return float(signal[k]) if k < len(t) else float("nan")


def _taskspace_metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Seed 004: settling of agreement and formation (at the claims' bounds), the values at the
    paper's 15 s and 23 s, the estimates' sizes, and the integrator's work."""
    from formation_mj.laws import arm_models

    spec, t, cols = result.spec, result.recording.t, result.recording.columns
    bounds = {c.signal: c.bound for c in spec.claims}
    arms = arm_models(spec.robots.models)
    lengths = max(
        float(np.abs(cols["theta_k"][-1, i, : arm.n] - arm.link_lengths).max())
        for i, arm in enumerate(arms)
    )
    return {
        "estimator_settling_s": surface_time(result),
        "position_agreement_settling_s": settling(
            t, series["position_agreement"], bounds.get("position_agreement", 0.01)
        ),
        "velocity_agreement_settling_s": settling(
            t, series["velocity_agreement"], bounds.get("velocity_agreement", 0.01)
        ),
        "formation_settling_s": settling(
            t, series["formation_error"], bounds.get("formation_error", 0.01)
        ),
        "position_agreement_at_15s_m": _at(t, series["position_agreement"], 15.0),
        "velocity_agreement_at_15s_m_s": _at(t, series["velocity_agreement"], 15.0),
        "formation_error_at_23s_m": _at(t, series["formation_error"], 23.0),
        "formation_error_final_m": float(series["formation_error"][-1]),
        "lyapunov_rise_max": float(series["lyapunov_rise"].max()),
        "max_torque_Nm": float(np.nanmax(np.abs(cols["torque"]))),
        "max_beta": float(cols["beta"].max()),
        "link_length_error_final_m": lengths,
        "max_theta_d_norm": float(np.sqrt(np.nansum(cols["theta_d"] ** 2, axis=-1)).max()),
        "max_mu_hat_norm": float(np.sqrt(np.nansum(cols["mu_hat"] ** 2, axis=-1)).max()),
        "clipped_estimator_steps": float(result.counts.get("clipped_estimator_steps", 0)),
        "unconverged_estimator_steps": float(result.counts.get("unconverged_estimator_steps", 0)),
        "rhs_evaluations_per_s": float(result.physics_steps / result.sim_time_s),
    }
