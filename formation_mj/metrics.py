"""Metrics every paper shares: helpers over recorded series and the costs every run has.

A paper's own metrics live in its folder (``papers/<paper>/metrics.py``); numbers that belong to a
paper (a promised time, a tolerance) come from its scenario file's claims, never from here.
"""

import numpy as np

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
