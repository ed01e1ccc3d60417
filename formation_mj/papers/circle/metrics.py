"""Seed 000's claim series and metrics: convergence, order, distances, Table 2's counts, Zeno."""

import numpy as np

from formation_mj.geometry import pair_distances
from formation_mj.kinds import produces
from formation_mj.metrics import claim_on, max_or_nan, min_or_nan
from formation_mj.papers.circle.law import ccw_angles
from formation_mj.recording import RunResult


def truth(result: RunResult) -> tuple[np.ndarray, np.ndarray]:
    """(T, N) alpha_i [rad] and ||p_hat_i|| [m] from the recorded positions, not the law's own
    signals: a faulty sensor misleads the law, not the claims (without one they are the law's
    numbers, to the bit)."""
    p_hat = result.recording.columns["positions"] - np.array(result.spec.law.target)
    radius = np.sqrt(p_hat[..., 0] * p_hat[..., 0] + p_hat[..., 1] * p_hat[..., 1])
    return ccw_angles(p_hat), radius


@produces(
    "radius_error", "spacing_error", "ccw_order", "order_defect", "min_pair_distance",
    "min_body_distance", "zeno_bound",
)  # fmt: skip
def signals(result: RunResult) -> dict[str, np.ndarray]:
    """``radius_error`` max_i | ||p_hat_i|| - r | [m], ``spacing_error`` max_i |alpha_i - alpha_i*|
    [rad], ``ccw_order`` 1 where Definition 1 holds (every alpha_i in (0, 2 pi), summing to 2 pi),
    ``order_defect`` |sum_i alpha_i - 2 pi| [rad],
    ``min_pair_distance`` of the controlled points and ``min_body_distance`` of the bodies (axle
    midpoints of wheeled robots, the pucks' centres otherwise) [m], ``zeno_bound`` the smallest
    lower bound (33)/(45) on the next inter-event time over the robots [s]."""
    cols, law = result.recording.columns, result.spec.law
    alpha, radius = truth(result)
    total = alpha.sum(axis=1)
    order = (alpha > 0).all(axis=1) & np.isclose(total, 2 * np.pi, rtol=0, atol=1e-9)
    points = pair_distances(cols["positions"]).min(axis=1)
    bodies = points if "poses" not in cols else pair_distances(cols["poses"][..., :2]).min(axis=1)
    return {
        "radius_error": np.abs(radius - law.radius).max(axis=1),
        "spacing_error": np.abs(alpha - np.array(law.desired_angles)).max(axis=1),
        "ccw_order": order.astype(float),
        "order_defect": np.abs(total - 2 * np.pi),
        "min_pair_distance": points,
        "min_body_distance": bodies,  # the pucks' centres are their controlled points
        "zeno_bound": cols["zeno_bound"].min(axis=1),
    }


@produces(
    "average_inter_event_period_s", "min_inter_event_s", "max_events_per_sample",
    "computations_per_robot", "transmissions_per_robot", "computation_ratio",
    "transmission_ratio", "samples", "threshold_underflow", "intervals_at_h_floor",
    "zeno_margin_s", "zeno_informative_events", "zeno_violations", "zeno_margin_m_s",
    "zeno_informative_m_events", "zeno_violations_m",
)  # fmt: skip
def counts(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Table 2's counts, per robot and averaged over the robots as Table 2 reports them (its
    computations are the run length over the average inter-event period:
    shared/notes/seed-000-circle-law.md), and how the events sit against the sampling."""
    counts = result.counts
    samples = len(result.recording.t)
    intervals = np.concatenate(counts["inter_event_times"])
    computations, transmissions = counts["computations"], counts["transmissions"]
    times, bounds = counts["inter_event_times"], counts["event_bounds"]
    all_robots = zeno_margin(times, bounds, result.period)
    at_m = zeno_margin(times, bounds, result.period, counts["event_is_m"])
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
        # share of inter-event intervals at the sampling floor h: where the sampling, not the law,
        # kept the events apart
        "intervals_at_h_floor": float(np.mean(intervals <= 1.5 * result.period))
        if intervals.size
        else float("nan"),
        **all_robots,
        # the same over the intervals Theorem 1's proof bounds: those opened by robot m's events
        "zeno_margin_m_s": at_m["zeno_margin_s"],
        "zeno_informative_m_events": at_m["zeno_informative_events"],
        "zeno_violations_m": at_m["zeno_violations"],
    }


def zeno_margin(
    intervals: list[np.ndarray],
    bounds: list[np.ndarray],
    h: float,
    scope: list[np.ndarray] | None = None,
) -> dict[str, float]:
    """How the measured inter-event times sit against the paper's own lower bound on them.

    Each event opens an interval the law's bound ((33) event-triggered, (45) self-triggered, as
    it stood at the event) says is at least tau_m. The trigger is monitored at every sample of h,
    so an event is seen up to h late: the interval measured between two seen events, plus h, is
    the longest the continuously monitored one can have been. ``zeno_margin_s`` is the smallest
    (measured + h - tau_m) over every interval whose bound is positive (e^|l_i| underflows it to
    0 far from the circle): negative means events came faster than Theorem 1 (or 2) allows.
    ``zeno_informative_events``: the intervals whose bound exceeds h, where a measurement could
    refute it at all (on a grid coarser than the bound it cannot); ``zeno_violations``: the
    intervals of negative margin. ``scope`` (per robot, per event) keeps only the intervals
    opened by the events it marks. NaN: no interval closed."""
    margins, informative = [], 0
    for k, (measured, b) in enumerate(zip(intervals, bounds, strict=True)):
        tau = b[:-1]  # each event's bound on the interval it opens (the last opens none)
        kept = (tau > 0) & (scope[k][:-1] if scope is not None else True)
        margins.append(measured[kept] + h - tau[kept])
        informative += int(np.count_nonzero(kept & (tau > h)))
    margin = np.concatenate(margins) if margins else np.zeros(0)
    return {
        "zeno_margin_s": float(margin.min()) if margin.size else float("nan"),
        "zeno_informative_events": float(informative),
        "zeno_violations": float(np.count_nonzero(margin < 0)),
    }


@produces(
    "radius_error_final", "spacing_error_final_rad", "order_defect_max_rad", "min_pair_distance",
    "max_speed_m_s", "zeno_bound_min_s", "zeno_bound_min_after_settling_s",
    "l_scaled_max_after_settling",
)  # fmt: skip
def convergence(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Convergence at the end of the run, the order defect, the closest pass, the effort, and the
    paper's Zeno bound over the run and after the ``zeno_bound`` claim's settling time."""
    cols, t, law = result.recording.columns, result.recording.t, result.spec.law
    claim = claim_on(result, "zeno_bound", "above_after")
    after = claim.after if claim is not None else np.inf
    return {
        "radius_error_final": float(series["radius_error"][-1]),
        "spacing_error_final_rad": float(series["spacing_error"][-1]),
        "order_defect_max_rad": float(series["order_defect"].max()),
        "min_pair_distance": float(series["min_pair_distance"].min()),
        "max_speed_m_s": float(np.linalg.norm(cols["commands"], axis=-1).max()),
        "zeno_bound_min_s": float(series["zeno_bound"].min()),
        "zeno_bound_min_after_settling_s": min_or_nan(series["zeno_bound"][t >= after]),
        # |l_i| / unit^2, the exponent of (33) and (45), at its largest after the settling time
        "l_scaled_max_after_settling": max_or_nan(
            np.abs(law.radius**2 - cols["radius"][t >= after] ** 2) / law.trigger_length_unit**2
        ),
    }
