"""Seed 004's claim series and metrics: agreement, formation, Theorem 2's V_1, the estimates."""

import numpy as np

from formation_mj.kinds import produces
from formation_mj.metrics import claim_on, settling, value_at
from formation_mj.recording import RunResult


def _arms(spec):
    """The oracle's arm models (Pinocchio, from the MJCF), imported when a run is judged."""
    from formation_mj.dynamics import arm_model

    return [arm_model(name) for name in spec.robots.models]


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
    spec, cols = result.spec, result.recording.columns
    law = spec.law
    arms = _arms(spec)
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


@produces(
    "position_agreement", "velocity_agreement", "formation_error", "master_formation_error",
    "slave_formation_error", "estimate_error", "lyapunov_rise",
)  # fmt: skip
def signals(result: RunResult) -> dict[str, np.ndarray]:
    """The agreement errors max_i ||x-tilde_i|| [m] and max_i ||x-tilde dot_i|| [m/s] of
    Figs. 5-6, the formation errors of Definitions 1-2 [m] (all, masters, slaves), the estimators'
    own formation error [m], and ``lyapunov_rise``: max_i (V_1i(t) - min_{t_1 <= tau <= t} V_1i) /
    V_1i(t_1), how far V_1i has climbed back above its lowest value since the estimators' surface
    time t_1 (t_2 for slaves, each robot its own), relative to V_1i(t_1); Theorem 2
    (V_1' = -s^T K s) says 0 (0 before t_1, where it promises nothing). NaN throughout when a
    robot's estimators are not yet settled on their surfaces at the run's end: the run has not
    reached that robot's t_1, so the promise for every robot cannot be judged (the claim is n/a;
    ``estimator_settling_s`` is then inf)."""
    cols = result.recording.columns
    m = result.spec.law.masters
    form = cols["formation_error"]
    v1 = lyapunov_v1(result)
    t = result.recording.t
    rise = np.zeros_like(v1)
    for i, t1 in enumerate(surface_times(result)):
        after = t >= t1
        if not after.any():  # t_1 not reached in this run: Theorem 2 cannot be checked yet
            rise[:, i] = np.nan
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


@produces(
    "estimator_settling_s", "position_agreement_settling_s", "velocity_agreement_settling_s",
    "formation_settling_s", "position_agreement_at_claim_m", "velocity_agreement_at_claim_m_s",
    "formation_error_at_claim_m", "formation_error_final_m", "lyapunov_rise_max", "max_torque_Nm",
    "max_beta", "link_length_error_final_m", "max_theta_d_norm", "max_mu_hat_norm",
    "clipped_estimator_steps", "unconverged_estimator_steps", "rhs_evaluations_per_s",
    "smallest_theta_k_m", "controller_periods", "shortest_period_s", "floored_periods",
)  # fmt: skip
def convergence(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Settling of agreement and formation at the bounds of the claims on them, their values at the
    claims' settling times (the paper's 15 s and 23 s, as the scenario files state them), the
    estimates' sizes, and the integrator's work. NaN where the scenario has no such claim."""
    t, cols = result.recording.t, result.recording.columns
    arms = _arms(result.spec)
    lengths = max(
        float(np.abs(cols["theta_k"][-1, i, : arm.n] - arm.link_lengths).max())
        for i, arm in enumerate(arms)
    )
    out = {"estimator_settling_s": surface_time(result)}
    for signal, unit in (
        ("position_agreement", "m"), ("velocity_agreement", "m_s"), ("formation_error", "m")
    ):  # fmt: skip
        claim = claim_on(result, signal)
        bound, after = (claim.bound, claim.after) if claim else (np.nan, np.inf)
        name = "formation" if signal == "formation_error" else signal
        out[f"{name}_settling_s"] = settling(t, series[signal], bound)
        out[f"{signal}_at_claim_{unit}"] = value_at(t, series[signal], after)
    return {
        **out,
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
        "smallest_theta_k_m": float(np.nanmin(cols["theta_k"])),
        **periods(result),
    }


def periods(result: RunResult) -> dict[str, float]:
    """The digital controller's periods over all robots, the shortest the rule chose [s] and
    those taken at the floor; NaN for the continuous law (no periods)."""
    counts = result.counts
    if "controller_periods" not in counts:
        return dict.fromkeys(("controller_periods", "shortest_period_s", "floored_periods"), np.nan)
    shortest = [h for h in counts["shortest_period_s"] if h is not None]
    return {
        "controller_periods": float(sum(counts["controller_periods"])),
        "shortest_period_s": float(min(shortest)) if shortest else np.nan,
        "floored_periods": float(sum(counts["floored_periods"])),
    }


def burst(result: RunResult) -> dict[str, np.ndarray]:
    """Per robot (N,): the largest ||x-tilde dot_i|| after the velocities claim's settling time
    (15 s, the burst's size) [m/s], and the smallest and largest theta-hat_k over the run [m]."""
    t, cols = result.recording.t, result.recording.columns
    claim = claim_on(result, "velocity_agreement")
    after = t >= (claim.after if claim else 0.0)
    dx = np.linalg.norm(cols["x_tilde_dot"], axis=-1)
    late = dx[after].max(axis=0) if after.any() else np.full(dx.shape[1], np.nan)
    return {
        "late_velocity_error": late,
        "theta_k_min": np.nanmin(cols["theta_k"], axis=(0, 2)),
        "theta_k_max": np.nanmax(cols["theta_k"], axis=(0, 2)),
    }
