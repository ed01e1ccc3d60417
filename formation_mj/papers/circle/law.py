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

import functools
import math
from dataclasses import dataclass

import numpy as np

from formation_mj.kinds import Law
from formation_mj.network import Events, Network, inter_event_times, max_events_per_sample
from formation_mj.observations import PointObservation
from formation_mj.papers.circle import kernel
from formation_mj.recording import Recording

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
    """Law (14) on a schedule: periodic (12), event-triggered (23) or self-triggered (34)/(45), for
    R runs at once (built for one run; :meth:`stack` joins runs of one schedule and team size).

    Each call is one sample k = t / h: decide which robots compute (events), let them refresh the
    held l_i(t_k), g_i(t_k) (and send delta_i when the schedule says so), then command
    u_i(t) = phi [[k_r l_i(t_k), -1], [1, k_r l_i(t_k)]] p_hat_i(t) g_i(t_k) for every robot.
    Every array has the run axis first; a run's own numbers are its (1, ...) rows.
    """

    command = "velocity"
    # its compiled period steps the single integrator (4): ``periods`` on a plant of this motion (runner)
    motion = "drift"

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
        self.schedule = kernel.SCHEDULES[self.trigger]
        self.started = np.zeros(shape, dtype=bool)  # event-triggered: computed once already
        self.next_sample = np.zeros(shape, dtype=np.int64)  # self-triggered: the next event
        self.held_l = np.zeros(shape)  # l_i(t_k)
        self.held_g = np.zeros(shape)  # g_i(t_k)
        self.held_delta = np.zeros(shape)  # delta_hat_i = delta_i(t_k)
        self.underflow = np.zeros(runs, dtype=np.int64)
        # the interval (45) predicted at each robot's last event
        self.tau_45 = np.full(shape, self.h)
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

    @functools.cached_property
    def _numbers(self) -> tuple[np.ndarray, ...]:
        """The kernels' per-run numbers: the target (R, 2) and r^2 (R,) of ``kernel.measure``,
        and ``kernel.decide``'s from ``n_lt`` to ``k_r``."""
        a = self.rows

        def one(key: str) -> np.ndarray:  # a number per run: (R, 1) or (R, 1, 1) -> (R,)
            return np.ascontiguousarray(a[key].reshape(len(a[key]), -1)[:, 0])

        decide = (
            a["lt"], a["lt_own"], a["lt_minus"], a["lt_plus"], a["gamma"], a["sigma_gamma"],
            a["w_own"], a["w_minus"], one("unit2"), one("log_rho"), one("log_norm_upsilon_lt"),
            one("log_33"), one("log_sqrt_n_rho"), one("log_sigma"), one("log_45"), one("phi"),
            one("k_r"),
        )  # fmt: skip
        return a["target"][:, 0, :].copy(), one("radius2"), decide

    def _state(self) -> tuple[np.ndarray, ...]:
        """The schedules' and the law's state, as ``kernel.decide`` advances it in place."""
        return (self.started, self.next_sample, self.held_l, self.held_g, self.held_delta,
                self.tau_45, self.underflow)  # fmt: skip

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Commands (R, N, 2) [m/s] and the signals of one sample (``kernel.measure``, the
        network, then ``kernel.decide``)."""
        k = round(t / self.h)
        runs, n = obs.positions.shape[:2]
        target, radius2, numbers = self._numbers
        p_hat = np.empty((runs, n, 2))
        alpha, squared, l_now, delta = (np.empty((runs, n)) for _ in range(4))
        kernel.measure(obs.positions, target, self._next, radius2, self.rows["alpha_star"],
                       p_hat, alpha, squared, l_now, delta)  # eqs. (5), (7)  # fmt: skip
        minus = plus = delta  # what each robot received of i- and i+ (read by (23) alone)
        if self.schedule != kernel.SELF:  # neighbours monitor delta_j continuously
            self.network.broadcast(k, self._everyone, delta)
            if self.schedule == kernel.EVENT:
                received, ring = self.network.receive(k), self._ring
                minus, plus = received[:, ring, self._prev], received[:, ring, self._next]
        u, zeno = np.empty((runs, n, 2)), np.empty((runs, n))
        due, m = np.empty((runs, n), dtype=bool), np.zeros(runs, dtype=np.int64)
        if kernel.decide(k, self.h, self.schedule, p_hat, alpha, l_now, delta, minus, plus,
                         self._prev, *numbers, *self._state(), u, due, zeno, m):  # fmt: skip
            self._log(k, due, zeno, m)
            if self.schedule == kernel.SELF:
                self.network.broadcast(k, due, delta)  # sent only at the sender's events
        signals = {"alpha": alpha, "radius": np.sqrt(squared), "event": due, "zeno_bound": zeno}
        return u, signals

    def _log(self, k: int, due: np.ndarray, zeno: np.ndarray, m: np.ndarray) -> None:
        """Sample k's events, the bound each opens, and each run's m."""
        self.events.record(k, due)
        self._m.append(m.copy())
        self._bounds.append(zeno[due])  # the bound on the interval each event opens

    def periods(self, plant, rec: Recording, k: int, last: int) -> int:
        """Samples k .. last - 1 of every run on ``plant`` (of ``motion``, every message arriving
        in its sample) through ``kernel.periods``, their events logged and the network's counts
        advanced as ``step`` logs and counts them. Returns the samples stepped (``runner`` drives
        it)."""
        target, radius2, numbers = self._numbers
        col, net = rec.columns, self.network
        ms = np.zeros((last - k, plant.runs), dtype=np.int64)
        done = kernel.periods(
            k, last, self.h, self.schedule, plant.state, plant.velocities, plant.alive, target,
            self._next, self._prev, radius2, self.rows["alpha_star"], *numbers, *self._state(),
            col["positions"], col["velocities"], col["commands"], col["alpha"], col["radius"],
            col["event"], col["zeno_bound"], ms,
        )  # fmt: skip
        events = col["event"][:, k : k + done]  # (R, K, N)
        for j in np.flatnonzero(events.any(axis=(0, 2))):
            self._log(k + j, events[:, j], col["zeno_bound"][:, k + j], ms[j])
        if self.schedule == kernel.SELF:  # each robot sends at its events
            net.transmissions += events.sum(axis=1)
            net.delivered += np.einsum("rij,rkj->ri", net.listens.astype(int), events)
        else:  # every robot every sample, nothing lost
            net.transmissions += done
            net.delivered += done * net._fanin
        return done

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
