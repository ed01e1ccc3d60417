"""Seed 003's claim series and metrics: the formation error of (2), the soundness of the interval
estimates, the order and the clearances, k_i against Proposition 1's bound (11), and Table 1.

Every series is per iteration (one control period of p steps). The truth comes from the plant's
recorded phases; the law's estimates from its signals.
"""

import math

import numpy as np

from formation_mj.kinds import produces
from formation_mj.papers.pausego import hypotheses
from formation_mj.plants.ring import faulty, neighbours
from formation_mj.recording import RunResult

# Table 1's rows: the followers robot 2 and robot 3.
TABLE_ROBOTS = (2, 3)


def rem(x):
    """rem(x) of §2.1 over arrays: x wrapped into [-pi, pi)."""
    return np.mod(np.asarray(x) + np.pi, 2 * np.pi) - np.pi


def present(result: RunResult) -> np.ndarray:
    """(K, N) True where a robot is on the track at an iteration (Remark 2's leavers are not)."""
    track, k = result.spec.robots.track, len(result.recording.t)
    return np.array([~faulty(track.leaves, track.count, i) for i in range(k)])


def first_departure(result: RunResult) -> int:
    """The first iteration at which a robot leaves (the run's length if none does)."""
    leaves = result.spec.robots.track.leaves
    return min((f.iteration for f in leaves), default=len(result.recording.t))


def pursuit_gaps(result: RunResult) -> np.ndarray:
    """(K, N) true Theta_{i, pursuant}(k) = theta_i - theta_pursuant in [0, 2 pi) [rad]; NaN for
    the leader and for robots off the track."""
    cols = result.recording.columns
    theta, pursuant = cols["phases"], cols["pursuant"]
    rows = np.arange(len(theta))[:, None]
    gap = np.mod(theta - theta[rows, np.maximum(pursuant, 0)], 2 * np.pi)
    return np.where((pursuant >= 0) & present(result), gap, np.nan)


def holds(pieces: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """(K, N) True where (K, N, PIECES, 2) recorded arcs hold xi (K, N) (within 1e-9 rad:
    rounding); True where xi is NaN (no pursuant)."""
    lo, hi = pieces[..., 0], pieces[..., 1]
    inside = ((lo - 1e-9 <= xi[..., None]) & (xi[..., None] <= hi + 1e-9)).any(axis=-1)
    # xi = -pi and pi are one point: a piece ending at pi holds a truth at -pi
    seam = np.isclose(np.abs(xi), np.pi)[..., None] & (np.abs(hi) >= np.pi - 1e-9)
    return inside | seam.any(axis=-1) | np.isnan(xi)


def sound(result: RunResult) -> np.ndarray:
    """(K, N) True where a follower's prediction of its pursuant, Gamma(kp | (k-1)p) of (10), and
    its estimate Gamma(kp | kp) of (9) both hold the true relative phase
    xi = rem(theta_i - theta_pursuant). A false reading the estimate rejects leaves both sound;
    a prediction that lost the truth does not (whatever the reading then does)."""
    cols = result.recording.columns
    xi = rem(pursuit_gaps(result))
    return holds(cols["predicted"], xi) & holds(cols["pursuit"], xi)


def reading_errors(result: RunResult) -> np.ndarray:
    """(K, N, 2) d~ - d of every reading behind and ahead [m], against the true centre-to-centre
    distance of the nearest robot that way; NaN where the sonar gave none."""
    cols = result.recording.columns
    theta, xy, on = cols["phases"], cols["positions"], present(result)
    error = np.full(cols["readings"].shape, np.nan)
    for k in range(len(theta)):
        index, _ = neighbours(theta[k], on[k])
        for side in (0, 1):
            j = index[:, side]
            true = np.linalg.norm(xy[k] - xy[k, np.maximum(j, 0)], axis=1)
            error[k, :, side] = np.where(j >= 0, cols["readings"][k, :, side] - true, np.nan)
    return error


def gaps_ahead(result: RunResult) -> np.ndarray:
    """(K, N) unwrapped theta_next - theta_i from each robot on the track to the next one in the
    team's order (the last robot's next is the first, one lap on) [rad]; NaN off the track. In
    (0, 2 pi) while the order holds: a pass shows (the phases are unwrapped)."""
    theta, on = result.recording.columns["phases"], present(result)
    gaps = np.full(theta.shape, np.nan)
    for k in range(len(theta)):
        idx = np.flatnonzero(on[k])
        gaps[k, idx] = theta[k, np.roll(idx, -1)] - theta[k, idx]
        gaps[k, idx[-1]] += 2 * np.pi
    return gaps


def order_violations(result: RunResult) -> np.ndarray:
    """(K,) number of robots on the track whose gap to the next one has left (0, 2 pi): someone
    passed someone."""
    gaps = gaps_ahead(result)
    return np.count_nonzero((gaps <= 0) | (gaps >= 2 * np.pi), axis=1)  # NaN counts as neither


@produces("formation_error", "unsound", "order_violations", "min_clearance")
def signals(result: RunResult) -> dict[str, np.ndarray]:
    """``formation_error`` max over every pair of consecutive robots (the closing pair, robot N to
    the leader, included) of |Theta - 2 pi / N| (2) [rad]; ``unsound``
    followers whose estimate lost the truth (or whose readings contradicted it);
    ``order_violations``; ``min_clearance`` the least centre-to-centre distance between robots
    over the iteration [m]."""
    cols = result.recording.columns
    # every consecutive pair, the closing one included, (2)
    error = np.abs(np.mod(gaps_ahead(result), 2 * np.pi) - cols["spacing"])
    return {
        "formation_error": np.nanmax(np.where(np.isnan(error), -np.inf, error), axis=1),
        "unsound": np.count_nonzero(~sound(result), axis=1),
        "order_violations": order_violations(result),
        "min_clearance": np.where(np.isnan(cols["clearance"]), np.inf, cols["clearance"]).min(1),
    }


def bound_11(result: RunResult) -> tuple[np.ndarray, bool]:
    """(N,) Proposition 1's k~_i in iterations (11) for each follower (NaN for the leader), from the
    initial phases and the measured k_{i-1}; and whether the Proposition's hypotheses hold."""
    law, track = result.spec.law, result.spec.robots.track
    theta0 = result.recording.columns["phases"][0]
    n, w, c = track.count, law.omega_ref, law.c
    phi_v = result.constants["phi_v"]
    phi_max = result.constants["phi_max"]
    k_i = identified_at(result)
    bound = np.full(n, np.nan)
    for i in range(1, n):
        theta = float(rem(theta0[i] - theta0[i - 1]))  # Theta_{i,i-1}(0)
        if i == 1:
            bound[i] = math.ceil((theta0[1] - theta0[0] - 2 * (w + c)) / w)
        elif theta > phi_v:
            bound[i] = k_i[i - 1] + math.ceil((theta - phi_v) / w)
        elif theta < 0:
            bound[i] = k_i[i - 1] + math.ceil((theta0[i] - theta0[i - 1] - phi_v) / w)
        else:
            if np.isfinite(k_i[i - 1]):  # Theta_{i,i-1}(k_{i-1}); no bound before k_{i-1}
                later = result.recording.columns["phases"][int(k_i[i - 1])]
                gap = float(rem(later[i] - later[i - 1]))
                bound[i] = k_i[i - 1] + math.ceil((gap - 4 * phi_max) / w)
    # as written: hypothesis 3 open (c = epsilon / (N - 1) breaks it)
    holds = not hypotheses.violations(theta0, n, w, c, law.epsilon, phi_v, phi_max)
    return bound, holds


def first_iteration(mask: np.ndarray) -> np.ndarray:
    """(N,) the first iteration at which a (K, N) mask holds for each follower; NaN if never (and
    for the leader)."""
    first = np.where(mask.any(axis=0), np.argmax(mask, axis=0), np.nan).astype(float)
    first[0] = np.nan
    return first


def identified_at(result: RunResult) -> np.ndarray:
    """(N,) k_i: the first iteration at which each follower knew its pursuant, (6)."""
    return first_iteration(result.recording.columns["identified"])


def converged_at(result: RunResult) -> np.ndarray:
    """(N,) k_i^c of Table 1, "the number of iterations for robot i to achieve the desired
    spacing": the first iteration at which follower i, knowing its pursuant, switches to omega_ref
    (§2.2: "if the desired distance is achieved, the control input u_2 is switched to
    omega_ref")."""
    cols = result.recording.columns
    return first_iteration(
        cols["identified"] & np.isclose(cols["commands"], result.spec.law.omega_ref)
    )


@produces(
    "identification_margin", "hypotheses_hold", "k2_identified", "k3_identified", "k2_bound",
    "k3_bound", "k2_converged", "k3_converged", "phase_r2_rad", "phase_r3_rad", "error_r2_rad",
    "error_r3_rad", "formation_error_final_rad", "unsound_fraction", "unsound_before_leaving",
    "resets", "rejected", "held_moves", "na_fraction", "false_readings",
    "readings_beyond_bound", "reading_error_max_m", "lateral_rms_mm",
    "wobble_rms_deg", "go_error_rms_rad",
)  # fmt: skip
def pause_and_go(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """k_i against (11); Table 1's k_i^c / p, steady phase and error of robots 2 and 3; how often
    the estimates lost the truth, and the sonar and the line following as the run saw them."""
    cols = result.recording.columns
    gaps = pursuit_gaps(result)
    bound, holds = bound_11(result)
    k_i = identified_at(result)
    margin = bound[1:] - k_i[1:]
    # Table 1's steady state: from the earliest time a claim holds the formation error from on
    settle = min(
        (c.after for c in result.spec.claims if c.signal == "formation_error"), default=0.0
    )
    k_c = converged_at(result)
    out = {
        # NaN when a follower never identified its pursuant: the claim fails
        "identification_margin": float(np.min(margin)) if np.isfinite(margin).all() else math.nan,
        "hypotheses_hold": float(holds),
    }
    steady = result.recording.t >= settle
    for r in TABLE_ROBOTS:
        i = r - 1
        have = i < len(k_i)
        out[f"k{r}_identified"] = float(k_i[i]) if have else math.nan
        out[f"k{r}_bound"] = float(bound[i]) if have else math.nan
        out[f"k{r}_converged"] = float(k_c[i]) if have else math.nan
        window = gaps[steady, i] if have else np.array([])
        spacing = cols["spacing"][steady, i][np.isfinite(window)] if have else np.array([])
        window = window[np.isfinite(window)]
        phase = float(window.mean()) if window.size else math.nan
        out[f"phase_r{r}_rad"] = phase  # theta-bar of Table 1, this trial's
        out[f"error_r{r}_rad"] = abs(phase - spacing[0]) if window.size else math.nan
    moved, commands = cols["moved"], cols["commands"]
    on = present(result)
    errors = reading_errors(result)
    errors = errors[np.isfinite(errors) & ~cols["false"]]  # the false ones are counted apart
    beyond = np.abs(errors) > result.spec.robots.track.sonar.noise + 1e-12
    readings = cols["readings"][on]
    out.update(
        formation_error_final_rad=float(series["formation_error"][-1]),
        unsound_fraction=float(np.mean(series["unsound"] > 0)),
        # Remark 2's departure contradicts the estimates of the robot behind the leaver
        unsound_before_leaving=float(series["unsound"][: first_departure(result)].sum()),
        resets=float(cols["resets"][-1].sum()),
        rejected=float(cols["rejected"][-1].sum()),
        held_moves=float(cols["held"].sum()),
        na_fraction=float(np.isnan(readings).mean()),
        false_readings=float(cols["false"].sum()),
        # (3) assumes |d~ - d| <= delta_max: the share of clean readings (the sonar's geometry and
        # noise, no false reading) that break it, and the largest clean error
        readings_beyond_bound=float(np.mean(beyond)) if beyond.size else 0.0,
        reading_error_max_m=float(np.abs(errors).max()) if errors.size else 0.0,
        lateral_rms_mm=1e3 * float(np.sqrt(np.mean(cols["lateral"][on] ** 2))),
        wobble_rms_deg=math.degrees(float(np.sqrt(np.mean(cols["wobble"][on] ** 2)))),
        # the go of iteration k shows in the observation of k + 1
        go_error_rms_rad=float(np.sqrt(np.mean((moved[1:] - commands[:-1])[on[1:]] ** 2)))
        if len(moved) > 1
        else 0.0,
    )
    return out
