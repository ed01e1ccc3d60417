"""Seed 002's claim series (the objectives (3.7), (3.11), (3.12) and the observers) and the
characterisation's numbers: settling time, overshoot and final error of each objective, and the
measured convergence rate beside the predicted one.

Settling time: the first time from which an objective stays within 2 % of its largest value (the
classic settling band, measured from the peak: an error that starts small and grows, as the
centroid's does, settles against what it reached). Overshoot: how far the error's peak rises
above its initial value, as a fraction of it (0 for an error that never grows). These are the
study's definitions: the dissertation gives none.
"""

import numpy as np

from formation_mj.kinds import produces
from formation_mj.metrics import settling
from formation_mj.papers.observer.law import wrap
from formation_mj.recording import RunResult

OBJECTIVES = ("observer", "heading", "formation", "centroid")
BAND = 0.02  # the settling band, a fraction of the error's peak


@produces(
    "observer_error", "heading_error", "formation_error", "centroid_error", "tracking_error",
    "lateral_error", "along_error", "min_pair_distance",
)  # fmt: skip
def signals(result: RunResult) -> dict[str, np.ndarray]:
    """``observer_error`` max_i max(|zeta_1i - omega_0|, |zeta_2i - v_0|) [rad/s or m/s],
    ``heading_error`` max_i |theta_i - theta_0| (3.11) [rad], ``formation_error`` max over pairs
    ||(x_j - x_i) - (p_j - p_i)|| (3.7) [m], ``centroid_error`` ||mean_i x_i - x_0|| (3.12) [m],
    ``tracking_error`` max_i ||x_i - p_i - x_0|| [m], ``lateral_error`` and ``along_error``
    max_i |z_3i - z_30| and |z_2i - z_20| [m], ``min_pair_distance`` between axle midpoints [m]."""
    cols = result.recording.columns
    poses, leader, zeta = cols["poses"], cols["leader"], cols["zeta"]
    offsets = np.array(result.spec.law.offsets)
    xy = poses[..., :2]
    rel = xy - offsets  # x_i - p_i: (K, N, 2)
    i, j = np.triu_indices(xy.shape[1], 1)
    pair = rel[:, j] - rel[:, i]
    gaps = np.linalg.norm(xy[:, j] - xy[:, i], axis=-1)
    return {
        "observer_error": np.maximum(
            np.abs(zeta[:, 0] - leader[:, None, 4]), np.abs(zeta[:, 1] - leader[:, None, 3])
        ).max(axis=1),
        "heading_error": np.abs(wrap(poses[..., 2] - leader[:, None, 2])).max(axis=1),
        "formation_error": np.linalg.norm(pair, axis=-1).max(axis=1, initial=0.0),
        "centroid_error": np.linalg.norm(xy.mean(axis=1) - leader[:, :2], axis=-1),
        "tracking_error": np.linalg.norm(rel - leader[:, None, :2], axis=-1).max(axis=1),
        "lateral_error": np.abs(cols["z_error"][:, 2]).max(axis=1),
        "along_error": np.abs(cols["z_error"][:, 1]).max(axis=1),
        "min_pair_distance": gaps.min(axis=1, initial=np.inf),
    }


def decay_rate(t: np.ndarray, error: np.ndarray) -> float:
    """Measured convergence rate [1/s]: minus the log-slope of the error's upper envelope
    max_{t' >= t} error(t'), fitted where it lies between 10 % and 1e-9 of its start (the tail
    below is round-off), or over the run's second half where it never gets there. Negative: it
    grows."""
    env = np.flip(np.maximum.accumulate(np.flip(error)))
    if not np.isfinite(env[0]) or env[0] <= 0:
        return float("nan")
    window = (env <= 0.1 * env[0]) & (env >= max(1e-9 * env[0], 1e-13))
    if np.count_nonzero(window) < 10:
        window = t >= t[-1] / 2
    slope = np.polyfit(t[window], np.log(np.maximum(env[window], 1e-300)), 1)[0]
    return float(-slope)


@produces(
    *(f"{o}_{m}" for o in OBJECTIVES for m in ("settling_s", "overshoot", "final")),
    "settling_s", "rate_measured", "rate_ratio", "stable_measured", "stability_agrees",
    "tracking_error_final_m", "lateral_error_final_m", "along_error_final_m", "min_pair_distance_m",
)  # fmt: skip
def characterisation(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Per objective: settling time [s] (inf: not within the run), overshoot [fraction] and final
    value; the worst settling time; the measured rate of the chained-form error beside the
    predicted one; whether the run converged (the error's peak over the run's last quarter is
    below its peak over the second quarter, or it has reached 1e-9 of its start) and whether the
    Hurwitz prediction said so."""
    t = result.recording.t
    out: dict[str, float] = {}
    for name in OBJECTIVES:
        e = series[f"{name}_error"]
        start, peak = float(e[0]), float(e.max())
        out[f"{name}_settling_s"] = settling(t, e, BAND * peak) if peak > 0 else 0.0
        out[f"{name}_overshoot"] = float(max(e.max() / start - 1, 0.0)) if start > 0 else 0.0
        out[f"{name}_final"] = float(e[-1])
    out["settling_s"] = max(out[f"{o}_settling_s"] for o in OBJECTIVES)
    z = np.linalg.norm(result.recording.columns["z_error"], axis=1).max(axis=1)
    rate = decay_rate(t, z)
    out["rate_measured"] = rate
    predicted = result.constants["rate_predicted"]
    out["rate_ratio"] = rate / predicted if predicted > 0 else float("nan")
    half = len(t) // 2
    quarter = len(t) // 4
    converged = bool(
        np.isfinite(z).all()
        and (z[-1] <= 1e-9 * z[0] or z[-quarter:].max() < z[quarter:half].max())
    )
    out["stable_measured"] = float(converged)
    out["stability_agrees"] = float(converged == bool(result.constants["hurwitz"]))
    out["tracking_error_final_m"] = float(series["tracking_error"][-1])
    out["lateral_error_final_m"] = float(series["lateral_error"][-1])
    out["along_error_final_m"] = float(series["along_error"][-1])
    out["min_pair_distance_m"] = float(series["min_pair_distance"].min())
    return out
