"""Seed 000: distributed event- and self-triggered circular formation of anonymous robots.

Law (12)-(14) of the seed, with l_i = r^2 - ||p_hat_i||^2 (its source [30] and its eq. (18) keep the
square that eq. (12) drops; see shared/notes/seed-000-circle-law.md) and g_i of (13).

Information structure: robot i senses p_hat_i (the target relative to itself) and the relative
positions of its two neighbours i- and i+, from which it gets alpha_i (the angle from itself to i+)
and alpha_i- (from i- to itself); it never uses a label or an absolute position. Under the event and
periodic schedules it also receives delta_j = alpha_j / alpha_j* from both neighbours at every sample
(its trigger (23) needs delta_bar_i); under the self-triggered schedule neighbours send delta_j only at
their own events.

The trigger thresholds divide by rho e^{|l_i|}: they are computed in log space, so that while |l_i| is
large (about 1e4 at r = 100 until the radius has nearly converged) the threshold is exactly zero
instead of NaN, and every sample triggers. ``threshold_underflow`` counts those samples.
"""

import math
from dataclasses import dataclass

import numpy as np

from formation_mj.kinds import Law
from formation_mj.network import Events, EventTriggered, Network, Periodic, SelfTriggered
from formation_mj.observations import PointObservation

TWO_PI = 2 * math.pi


def ccw_angles(p_hat: np.ndarray, plus: np.ndarray | None = None) -> np.ndarray:
    """(N,) alpha_i = angle p_i p_0 p_{i+}, counter-clockwise from p_hat_i to p_hat_{i+}, in [0, 2 pi).

    Args:
        p_hat: (..., N, 2) positions relative to the target, in label order [m] (a recording's
            (T, N, 2) too).
        plus: (N,) the index of each robot's i+ (default: the next label, i + 1 mod N).
    """
    theta = np.arctan2(p_hat[..., 1], p_hat[..., 0])
    following = np.roll(theta, -1, axis=-1) if plus is None else theta[..., plus]
    return np.mod(following - theta, TWO_PI)


def spacing_laplacian(alpha_star: np.ndarray) -> np.ndarray:
    """(N, N) L_d^T of (22): row i has w_ij = alpha_j* / (alpha_i* + alpha_j*) for j in {i-, i+}.

    delta' = -(phi / 2 pi) L_d^T delta is the spacing dynamics (21)-(22).
    """
    n = len(alpha_star)
    lt = np.zeros((n, n))
    for i in range(n):
        for j in ((i - 1) % n, (i + 1) % n):
            w = alpha_star[j] / (alpha_star[i] + alpha_star[j])
            lt[i, j] -= w
            lt[i, i] += w
    return lt


def left_null_vector(laplacian: np.ndarray) -> np.ndarray:
    """xi > 0 with xi^T L = 0 and sum xi = 1 (Lemma 2), for L = L_d^T."""
    values, vectors = np.linalg.eig(laplacian.T)
    xi = np.real(vectors[:, np.argmin(np.abs(values))])
    return xi / xi.sum()


def label_anonymous(
    positions: np.ndarray, target: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Order that labels anonymous robots by the three rules of §II.B.

    1) ascending counter-clockwise angle around the target, 2) on a shared ray, ascending distance,
    3) robots at the same position in random order.

    Returns:
        (N,) indices: ``positions[order]`` are the robots R1..RN.
    """
    rel = positions - target
    angle = np.round(np.mod(np.arctan2(rel[:, 1], rel[:, 0]), TWO_PI), 12)
    dist = np.round(np.hypot(rel[:, 0], rel[:, 1]), 12)
    return np.lexsort((rng.permutation(len(positions)), dist, angle))


@dataclass(frozen=True)
class CircleParams:
    """The law's constants (§V), from a scenario's ``law`` table."""

    target: np.ndarray
    radius: float
    phi: float
    k_r: float
    alpha_star: np.ndarray
    sigma: float
    rho: float
    b: float
    length_unit: float = 1.0  # l_i / unit^2 is what enters e^{|l_i|}


class CircleFormation(Law):
    """Law (14) on a schedule: periodic (12), event-triggered (23) or self-triggered (34)/(45).

    Each call is one sample k = t / h: decide which robots compute (events), let them refresh the
    held l_i(t_k), g_i(t_k) (and send delta_i when the schedule says so), then command
    u_i(t) = phi [[k_r l_i(t_k), -1], [1, k_r l_i(t_k)]] p_hat_i(t) g_i(t_k) for every robot.
    """

    command = "velocity"

    def __init__(
        self,
        p: CircleParams,
        trigger: str,
        h: float,
        rng: np.random.Generator,
        loss: float = 0.0,
        delay: int = 0,
    ) -> None:
        n = len(p.alpha_star)
        self.p, self.h, self.trigger = p, h, trigger
        ring = np.zeros((n, n), dtype=bool)
        for i in range(n):
            ring[i, (i - 1) % n] = ring[i, (i + 1) % n] = True  # N_i = {i-, i+}, eqs. (2)-(3)
        self.network = Network(ring, rng, loss, delay)
        self.events = Events(n)
        self.schedule = {"periodic": Periodic, "event": EventTriggered, "self": SelfTriggered}[
            trigger
        ](n)
        self.lt = spacing_laplacian(p.alpha_star)  # L_d^T
        self._ring = ring = np.arange(n)
        self._prev, self._next = (ring - 1) % n, (ring + 1) % n  # i-, i+ of (2)-(3)
        # L_d^T's three diagonals: delta_bar_i = own delta_i + minus delta_i- + plus delta_i+
        self._lt_own, self._lt_minus = np.diag(self.lt).copy(), self.lt[ring, self._prev]
        self._lt_plus = self.lt[ring, self._next]
        self.xi = left_null_vector(self.lt)
        self.gamma = np.sqrt(self.xi)  # Upsilon = diag(gamma_i), Lemma 2
        self._sigma_gamma = p.sigma * self.gamma
        self.norm_lt = float(np.linalg.norm(self.lt, 2))
        self.norm_upsilon_lt = float(np.linalg.norm(self.gamma[:, None] * self.lt, 2))
        a, a_minus = p.alpha_star, np.roll(p.alpha_star, 1)
        self.w_own, self.w_minus = a_minus / (a + a_minus), a / (a + a_minus)  # weights of (13)
        self.held_l = np.zeros(n)  # l_i(t_k)
        self.held_g = np.zeros(n)  # g_i(t_k)
        self.held_delta = np.zeros(n)  # delta_hat_i = delta_i(t_k)
        self.underflow = 0
        self.tau_45 = np.full(n, h)  # the interval (45) predicted at each robot's last event
        self.event_bounds: list[list[float]] = [[] for _ in range(n)]  # (33)/(45) at each event
        # whether the robot was m = argmax_j |gamma_j delta_bar_j| at its event: the one robot
        # whose next interval Theorem 1's proof bounds by (33) (ineq. (29) holds for m alone)
        self.event_is_m: list[list[bool]] = [[] for _ in range(n)]
        norm_upsilon_inv = float(1 / self.gamma.min())  # ||Upsilon^-1||
        # (33): tau_m = 2 pi sigma / (phi (sqrt(N) rho e^|l| + sigma) ||Upsilon L_d^T|| ||Upsilon^-1||)
        self._log_33 = math.log(
            TWO_PI * p.sigma / (p.phi * self.norm_upsilon_lt * norm_upsilon_inv)
        )
        self.constants = {
            "norm_Ld": self.norm_lt,
            "norm_Upsilon_Ld": self.norm_upsilon_lt,
            "xi_min": float(self.xi.min()),
            # (45) at |l_i| = 0: the longest interval self-triggering can predict [s]
            "tau_max_s": TWO_PI / (p.phi * (p.b + 1) * self.norm_lt * p.rho),
        }

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Commands (N, 2) [m/s] and the signals of one sample."""
        p, k = self.p, round(t / self.h)
        p_hat = obs.positions - p.target  # eq. (5)
        x, y = p_hat[:, 0], p_hat[:, 1]
        alpha = ccw_angles(p_hat, self._next)  # eq. (7), alpha_i; alpha_i- = alpha of i-, (9)
        squared = x * x + y * y  # ||p_hat_i||^2
        l_now = p.radius**2 - squared  # l_i(t)
        delta = alpha / p.alpha_star
        if self.schedule.sends_every_sample:  # neighbours monitor delta_j continuously
            self.network.broadcast(k, np.ones(len(alpha), dtype=bool), delta)
        due = self.schedule.due(k, self._trigger_23(k, delta, l_now))
        if due.any():
            self.events.record(k, due)
            g_now = 1 + (self.w_own * alpha - self.w_minus * alpha[self._prev]) / TWO_PI  # (13)
            self.held_l = np.where(due, l_now, self.held_l)
            self.held_g = np.where(due, g_now, self.held_g)
            self.held_delta = np.where(due, delta, self.held_delta)
            if isinstance(self.schedule, SelfTriggered):
                self.network.broadcast(k, due, delta)  # sent only at the sender's events
                tau = self._interval_45(l_now)
                self.tau_45 = np.where(due, tau, self.tau_45)
                self.schedule.schedule(k, due, tau, self.h)
        zeno = self._zeno_bound(l_now)
        if due.any():  # delta_bar of the true deltas: an analysis quantity, no robot sees it
            m = int(np.argmax(np.abs(self.gamma * (self.lt @ delta))))
        for i in np.flatnonzero(due):  # the bound on the interval that this event opens
            self.event_bounds[i].append(float(zeno[i]))
            self.event_is_m[i].append(bool(i == m))
        kl = p.k_r * self.held_l
        gain = p.phi * self.held_g
        u = np.empty_like(p_hat)  # eq. (14)
        u[:, 0] = gain * (kl * x - y)
        u[:, 1] = gain * (x + kl * y)
        signals = {
            "alpha": alpha,
            "radius": np.sqrt(squared),
            "event": due,
            "zeno_bound": zeno,
        }
        return u, signals

    def _zeno_bound(self, l_now: np.ndarray) -> np.ndarray:
        """(N,) the paper's own lower bound on the next inter-event time [s]: tau_m of (33) at the
        current |l_i| (event-triggered), the interval (45) last predicted (self-triggered), h
        (periodic). The sampled run never triggers faster than h; this says how fast the law asks."""
        if isinstance(self.schedule, SelfTriggered):
            return self.tau_45.copy()
        if isinstance(self.schedule, EventTriggered):
            n = len(l_now)
            scale = np.abs(l_now) / self.p.length_unit**2
            log_den = np.logaddexp(
                math.log(math.sqrt(n) * self.p.rho) + scale, math.log(self.p.sigma)
            )
            return np.exp(self._log_33 - log_den)
        return np.full(len(l_now), self.h)

    def _log_scale(self, l_now: np.ndarray) -> np.ndarray:
        """log(rho e^{|l_i|}), which never overflows; l_i in the trigger's length unit."""
        return math.log(self.p.rho) + np.abs(l_now) / self.p.length_unit**2

    def _trigger_23(self, k: int, delta: np.ndarray, l_now: np.ndarray) -> np.ndarray | None:
        """f_i(t) of (23): |e_i| - sigma |gamma_i delta_bar_i| / (||Upsilon L_d^T|| rho e^|l_i|)."""
        if not isinstance(self.schedule, EventTriggered):
            return None
        received = self.network.receive(k)
        ring = self._ring
        minus, plus = received[ring, self._prev], received[ring, self._next]
        # delta_bar = L_d^T delta, from own delta and the neighbours' received ones
        delta_bar = self._lt_own * delta + self._lt_minus * minus
        delta_bar += self._lt_plus * plus
        e = self.held_delta - delta
        with np.errstate(divide="ignore"):
            log_thr = np.log(self._sigma_gamma * np.abs(delta_bar))
        log_thr -= math.log(self.norm_upsilon_lt) + self._log_scale(l_now)
        threshold = np.exp(log_thr)  # 0 where e^{|l_i|} would overflow
        self.underflow += len(threshold) - np.count_nonzero(threshold)
        return np.abs(e) - threshold

    def _interval_45(self, l_now: np.ndarray) -> np.ndarray:
        """tau_i = 2 pi / (phi (b + 1) ||L_d^T|| rho e^{|l_i|}) of (45) [s]."""
        p = self.p
        log_tau = math.log(TWO_PI / (p.phi * (p.b + 1) * self.norm_lt)) - self._log_scale(l_now)
        tau = np.exp(log_tau)
        self.underflow += len(tau) - np.count_nonzero(tau)
        return tau

    def summary(self) -> dict[str, object]:
        """Counts of the communication layer after a run."""
        return {
            "computations": self.events.computations,
            "transmissions": self.network.transmissions,
            "messages_lost": self.network.lost,
            "messages_cut": self.network.cut,
            "inter_event_times": self.events.inter_event_times(self.h),
            "event_bounds": [np.array(b) for b in self.event_bounds],
            "event_is_m": [np.array(b, dtype=bool) for b in self.event_is_m],
            "max_events_per_sample": self.events.max_events_per_sample(),
            "threshold_underflow": self.underflow,
        }
