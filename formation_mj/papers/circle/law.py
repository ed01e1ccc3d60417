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
from formation_mj.network import (
    Events,
    EventTriggered,
    Network,
    Periodic,
    SelfTriggered,
    inter_event_times,
    max_events_per_sample,
)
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


SCHEDULES = {"periodic": Periodic, "event": EventTriggered, "self": SelfTriggered}


class CircleFormation(Law):
    """Law (14) on a schedule: periodic (12), event-triggered (23) or self-triggered (34)/(45), for
    R runs at once (built for one run; :meth:`stack` joins runs of one schedule and team size).

    Each call is one sample k = t / h: decide which robots compute (events), let them refresh the
    held l_i(t_k), g_i(t_k) (and send delta_i when the schedule says so), then command
    u_i(t) = phi [[k_r l_i(t_k), -1], [1, k_r l_i(t_k)]] p_hat_i(t) g_i(t_k) for every robot.
    Every array has the run axis first; a run's own numbers are its (1, ...) rows.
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
        listens = np.zeros((n, n), dtype=bool)
        for i in range(n):
            listens[i, (i - 1) % n] = listens[i, (i + 1) % n] = True  # N_i = {i-, i+}, (2)-(3)
        self.network = Network(listens, rng, loss, delay)
        lt = spacing_laplacian(p.alpha_star)  # L_d^T
        ring = np.arange(n)
        prev, nxt = (ring - 1) % n, (ring + 1) % n  # i-, i+ of (2)-(3)
        xi = left_null_vector(lt)
        gamma = np.sqrt(xi)  # Upsilon = diag(gamma_i), Lemma 2
        norm_lt = float(np.linalg.norm(lt, 2))
        norm_upsilon_lt = float(np.linalg.norm(gamma[:, None] * lt, 2))
        a, a_minus = p.alpha_star, np.roll(p.alpha_star, 1)
        norm_upsilon_inv = float(1 / gamma.min())  # ||Upsilon^-1||
        unit2 = p.length_unit**2
        self._prev, self._next = prev, nxt
        # this run's numbers, each with a leading run axis of 1: stack() concatenates them
        self.rows = {
            "target": p.target[None, None, :],  # (R, 1, 2)
            "radius2": np.array([[p.radius**2]]),
            "phi": np.array([[p.phi]]),
            "k_r": np.array([[p.k_r]]),
            "alpha_star": p.alpha_star[None],
            "lt": lt[None],
            # L_d^T's three diagonals: delta_bar_i = own delta_i + minus delta_i- + plus delta_i+
            "lt_own": np.diag(lt)[None].copy(),
            "lt_minus": lt[ring, prev][None],
            "lt_plus": lt[ring, nxt][None],
            "gamma": gamma[None],
            "sigma_gamma": (p.sigma * gamma)[None],
            "w_own": (a_minus / (a + a_minus))[None],  # weights of (13)
            "w_minus": (a / (a + a_minus))[None],
            "unit2": np.array([[unit2]]),
            "log_rho": np.array([[math.log(p.rho)]]),
            "log_norm_upsilon_lt": np.array([[math.log(norm_upsilon_lt)]]),
            # (33): tau_m = 2 pi sigma / (phi (sqrt(N) rho e^|l| + sigma) ||Upsilon L_d^T|| ||Upsilon^-1||)
            "log_33": np.array(
                [[math.log(TWO_PI * p.sigma / (p.phi * norm_upsilon_lt * norm_upsilon_inv))]]
            ),
            "log_sqrt_n_rho": np.array([[math.log(math.sqrt(n) * p.rho)]]),
            "log_sigma": np.array([[math.log(p.sigma)]]),
            # (45): log(2 pi / (phi (b + 1) ||L_d^T||))
            "log_45": np.array([[math.log(TWO_PI / (p.phi * (p.b + 1) * norm_lt))]]),
        }
        self.xi, self.lt = xi, lt
        self.constants = {
            "norm_Ld": norm_lt,
            "norm_Upsilon_Ld": norm_upsilon_lt,
            "xi_min": float(xi.min()),
            # (45) at |l_i| = 0: the longest interval self-triggering can predict [s]
            "tau_max_s": TWO_PI / (p.phi * (p.b + 1) * norm_lt * p.rho),
        }
        self._start(1, n)

    def _start(self, runs: int, n: int) -> None:
        """The state of R runs at t = 0."""
        shape = (runs, n)
        self.events = Events(runs, n)
        self._everyone = np.ones(shape, dtype=bool)
        self._ring = np.arange(n)
        self.schedule = SCHEDULES[self.trigger](shape)
        self.held_l = np.zeros(shape)  # l_i(t_k)
        self.held_g = np.zeros(shape)  # g_i(t_k)
        self.held_delta = np.zeros(shape)  # delta_hat_i = delta_i(t_k)
        self.underflow = np.zeros(runs, dtype=int)
        self.tau_45 = np.full(
            shape, self.h
        )  # the interval (45) predicted at each robot's last event
        # per event sample: the bound (33)/(45) each robot's event states, and m = argmax_j
        # |gamma_j delta_bar_j| of each run, the one robot whose next interval Theorem 1's proof
        # bounds by (33) (ineq. (29) holds for m alone)
        self._bounds: list[np.ndarray] = []
        self._m: list[np.ndarray] = []

    @classmethod
    def stack(cls, laws: "list[CircleFormation]") -> "CircleFormation":
        """One law over the runs of ``laws`` (each of one run, unused), in their order.

        Raises:
            ValueError: they differ in schedule, team size or sampling period.
        """
        first = laws[0]
        for law in laws:
            if (law.trigger, len(law.p.alpha_star), law.h) != (
                first.trigger, len(first.p.alpha_star), first.h
            ):  # fmt: skip
                raise ValueError("a batch of seed 000 needs one schedule, team size and period")
        law = cls.__new__(cls)
        law.p, law.h, law.trigger = first.p, first.h, first.trigger
        law._prev, law._next = first._prev, first._next
        law.rows = {k: np.concatenate([lw.rows[k] for lw in laws]) for k in first.rows}
        law.network = Network.stack([lw.network for lw in laws])
        law.constants = first.constants
        law._start(len(laws), len(first.p.alpha_star))
        return law

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Commands (R, N, 2) [m/s] and the signals of one sample."""
        a, k = self.rows, round(t / self.h)
        p_hat = obs.positions - a["target"]  # eq. (5)
        x, y = p_hat[..., 0], p_hat[..., 1]
        alpha = ccw_angles(p_hat, self._next)  # eq. (7), alpha_i; alpha_i- = alpha of i-, (9)
        squared = x * x + y * y  # ||p_hat_i||^2
        l_now = a["radius2"] - squared  # l_i(t)
        delta = alpha / a["alpha_star"]
        if self.schedule.sends_every_sample:  # neighbours monitor delta_j continuously
            self.network.broadcast(k, self._everyone, delta)
        due = self.schedule.due(k, self._trigger_23(k, delta, l_now))
        zeno = self._zeno_bound(l_now)
        if due.any():
            self.events.record(k, due)
            g_now = (
                1 + (a["w_own"] * alpha - a["w_minus"] * alpha[..., self._prev]) / TWO_PI
            )  # (13)
            self.held_l = np.where(due, l_now, self.held_l)
            self.held_g = np.where(due, g_now, self.held_g)
            self.held_delta = np.where(due, delta, self.held_delta)
            if isinstance(self.schedule, SelfTriggered):
                self.network.broadcast(k, due, delta)  # sent only at the sender's events
                tau = self._interval_45(l_now, due.any(axis=1))
                self.tau_45 = np.where(due, tau, self.tau_45)
                self.schedule.schedule(k, due, tau, self.h)
                zeno = self.tau_45.copy()
            # delta_bar of the true deltas: an analysis quantity, no robot sees it
            delta_bar = np.einsum("rij,rj->ri", a["lt"], delta)
            self._m.append(np.argmax(np.abs(a["gamma"] * delta_bar), axis=1))
            self._bounds.append(zeno[due])  # the bound on the interval each event opens
        kl = a["k_r"] * self.held_l
        gain = a["phi"] * self.held_g
        u = np.empty_like(p_hat)  # eq. (14)
        u[..., 0] = gain * (kl * x - y)
        u[..., 1] = gain * (x + kl * y)
        signals = {
            "alpha": alpha,
            "radius": np.sqrt(squared),
            "event": due,
            "zeno_bound": zeno,
        }
        return u, signals

    def _zeno_bound(self, l_now: np.ndarray) -> np.ndarray:
        """(R, N) the paper's own lower bound on the next inter-event time [s]: tau_m of (33) at the
        current |l_i| (event-triggered), the interval (45) last predicted (self-triggered), h
        (periodic). The sampled run never triggers faster than h; this says how fast the law asks."""
        if isinstance(self.schedule, SelfTriggered):
            return self.tau_45.copy()
        if isinstance(self.schedule, EventTriggered):
            a = self.rows
            scale = np.abs(l_now) / a["unit2"]
            log_den = np.logaddexp(a["log_sqrt_n_rho"] + scale, a["log_sigma"])
            return np.exp(a["log_33"] - log_den)
        return np.full(l_now.shape, self.h)

    def _log_scale(self, l_now: np.ndarray) -> np.ndarray:
        """log(rho e^{|l_i|}), which never overflows; l_i in the trigger's length unit."""
        return self.rows["log_rho"] + np.abs(l_now) / self.rows["unit2"]

    def _trigger_23(self, k: int, delta: np.ndarray, l_now: np.ndarray) -> np.ndarray | None:
        """f_i(t) of (23): |e_i| - sigma |gamma_i delta_bar_i| / (||Upsilon L_d^T|| rho e^|l_i|)."""
        if not isinstance(self.schedule, EventTriggered):
            return None
        a, received, ring = self.rows, self.network.receive(k), self._ring
        minus, plus = received[:, ring, self._prev], received[:, ring, self._next]
        # delta_bar = L_d^T delta, from own delta and the neighbours' received ones
        delta_bar = a["lt_own"] * delta + a["lt_minus"] * minus
        delta_bar += a["lt_plus"] * plus
        e = self.held_delta - delta
        with np.errstate(divide="ignore"):
            log_thr = np.log(a["sigma_gamma"] * np.abs(delta_bar))
        log_thr -= a["log_norm_upsilon_lt"] + self._log_scale(l_now)
        threshold = np.exp(log_thr)  # 0 where e^{|l_i|} would overflow
        self.underflow += (threshold == 0).sum(axis=1)
        return np.abs(e) - threshold

    def _interval_45(self, l_now: np.ndarray, computing: np.ndarray) -> np.ndarray:
        """tau_i = 2 pi / (phi (b + 1) ||L_d^T|| rho e^{|l_i|}) of (45) [s], (R, N); the
        underflows counted in the runs ``computing`` (R,)."""
        tau = np.exp(self.rows["log_45"] - self._log_scale(l_now))
        self.underflow += computing * (tau == 0).sum(axis=1)
        return tau

    def summaries(self) -> list[dict[str, object]]:
        """Each run's counts of the communication layer after the runs."""
        ks, due = self.events.mask()
        runs, n = self.events.shape
        e, r, i = np.nonzero(due)  # every event, in the order of the samples, runs and robots
        bounds = np.concatenate(self._bounds) if self._bounds else np.zeros(0)
        is_m = np.stack(self._m)[e, r] == i if self._m else np.zeros(0, dtype=bool)
        robot = r * n + i  # each event's (run, robot), its events kept in sample order
        order = np.argsort(robot, kind="stable")
        cut = np.cumsum(np.bincount(robot, minlength=runs * n))[:-1]
        samples, bounds, is_m = (np.split(x[order], cut) for x in (ks[e], bounds, is_m))
        out = []
        for run in range(runs):
            own = slice(run * n, (run + 1) * n)
            out.append(
                {
                    "computations": np.array([len(x) for x in samples[own]]),
                    **self.network.counts(run),
                    "inter_event_times": inter_event_times(samples[own], self.h),
                    "event_bounds": bounds[own],
                    "event_is_m": is_m[own],
                    "max_events_per_sample": max_events_per_sample(samples[own]),
                    "threshold_underflow": int(self.underflow[run]),
                }
            )
        return out
