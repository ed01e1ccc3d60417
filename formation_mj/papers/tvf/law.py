"""Seed 001: time-varying formation tracking with collision avoidance (Santiaguillo-Salinas and
Aranda-Bricaire, IFAC 2017), laws (23)-(24) on the front points of differential-drive robots.

Information structure: the leader knows m(t) and its own state; follower i knows the front points and
front-point velocities of its graph neighbours N_i, and the leader's heading theta_n and turn rate w_n
(C_ji of eq. (7) rotates with the leader, so the paper assumes them broadcast); the repulsive field (21)
uses the relative position of every robot closer than d (local sensing, not the graph). What a robot
knows of others travels through the communication layer (``network.Network``): each robot broadcasts
its front point, front-point velocity, heading and turn rate every sample, to its graph followers and
(the leader) to everyone; at t = 0 every robot knows its neighbours' initial state. Without faults a
message arrives in the sample it is sent, and the law is the paper's.
"""

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from formation_mj.graph import FormationGraph
from formation_mj.kinds import Law
from formation_mj.leaders import Quadrifolium, Shifted
from formation_mj.network import Network
from formation_mj.observations import PoseObservation
from formation_mj.papers.tvf import kernel
from formation_mj.recording import Recording

if TYPE_CHECKING:
    from formation_mj.papers.tvf.config import TvfConfig


@dataclass(frozen=True)
class TvfParams:
    """Gains and references of §5, 0-based graph inside."""

    graph: FormationGraph
    c_bar: np.ndarray  # (N, 2): (1/g_i) sum_{j in N_i} c_ji, zero for the leader
    c_max: float  # max ||c_ji|| over the edges [m]
    front_point: float
    k_m: float
    k_f: float
    d: float
    epsilon_factor: float
    leader: "Quadrifolium | Shifted"  # m(t)
    mu_amplitude: float
    rotating: bool = True  # C_ji turns with the leader robot, eq. (7); False: the world frame

    def mu(self, t: float) -> tuple[float, float]:
        """Scaling mu(t) = 1 + a sin(wt) of §5 and its derivative."""
        a, w = self.mu_amplitude, self.leader.rate
        return 1 + a * math.sin(w * t), a * w * math.cos(w * t)

    @property
    def gains(self) -> np.ndarray:
        """(N,) K = diag(k_f, ..., k_f, k_m) of eq. (13)."""
        k = np.full(self.graph.n, self.k_f)
        k[self.graph.leader] = self.k_m
        return k


def params(law: "TvfConfig", n: int) -> TvfParams:
    """The law's parameters from the file's ``[law]`` table (1-based there, 0-based here)."""
    graph = law.graph(n)
    c_sum = np.zeros((n, 2))
    for e in law.edges:
        c_sum[e.to - 1] += e.c
    g = graph.in_degree
    c_bar = np.divide(c_sum, g[:, None], out=np.zeros_like(c_sum), where=g[:, None] > 0)
    return TvfParams(
        graph=graph,
        c_bar=c_bar,
        c_max=max(float(np.hypot(*e.c)) for e in law.edges),
        front_point=law.front_point,
        k_m=law.k_m,
        k_f=law.k_f,
        d=law.d,
        epsilon_factor=law.epsilon_factor,
        leader=law.reference(),
        mu_amplitude=law.mu_amplitude,
        rotating=law.formation_frame == "leader",
    )


def rotated(c_bar: np.ndarray, cn, sn) -> np.ndarray:
    """(..., N, 2) R(theta_n) c_bar_i, eq. (8), for the leader's heading as each robot has it (cos
    and sin, (..., N) or broadcasting to it; c_bar (..., N, 2))."""
    out = np.empty(c_bar.shape)
    out[..., 0] = cn * c_bar[..., 0] - sn * c_bar[..., 1]
    out[..., 1] = sn * c_bar[..., 0] + cn * c_bar[..., 1]
    return out


def formation_targets(averaging: np.ndarray, c_bar: np.ndarray, mu: np.ndarray, alpha: np.ndarray,
                      cn: np.ndarray, sn: np.ndarray) -> np.ndarray:  # fmt: skip
    """(R, N, 2) (1/g_i) sum_j (alpha_j + C_ji), C_ji = mu R(theta_n) c_ji, eq. (7) and §2.3, of R
    runs: their (R, N, N) averaging matrices, (R, N, 2) c_bar, (R, 1, 1) mu, front points alpha
    (R, N, 2) and the leader's heading (cos, sin), (R, 1) or (R, N). The leader's row is the
    caller's (m(t))."""
    return np.einsum("rij,rjk->rik", averaging, alpha) + mu * rotated(c_bar, cn, sn)


def eta_hat(p: TvfParams, samples: int = 20001) -> dict[str, float]:
    """Velocity bound eta_hat of Lemma 2, eq. (25), from the graph, the gains and the references.

    eta_hat = ||A^-1||_2 (k* sqrt(2n) + eta* sqrt(n)), with ||A^-1||_2 = sqrt(rho(A^-T A^-1)) (the
    proof's spectral norm; the printed (25) lost its square root), k* = max(k_f, k_m),
    eta* = max(eta_m, eta_c). eta_m bounds ||dm/dt||; eta_c bounds ||dC_ji/dt|| of eq. (9), where the
    paper leaves w_n unbounded: we take the turn rate of m(t)'s tangent, the leader's w_n once it tracks.
    Both maxima are taken over one period on ``samples`` points.
    """
    a_inv = np.linalg.inv(p.graph.pinned_laplacian)
    norm_a_inv = float(np.sqrt(np.max(np.abs(np.linalg.eigvals(a_inv.T @ a_inv)))))
    eta_m, eta_c = _reference_rates(p.leader, p.mu_amplitude, p.c_max, p.rotating, samples)
    n = p.graph.n
    k_star = max(p.k_f, p.k_m)
    value = norm_a_inv * (k_star * np.sqrt(2 * n) + max(eta_m, eta_c) * np.sqrt(n))
    return {"eta_hat": value, "norm_A_inv": norm_a_inv, "eta_m": eta_m, "eta_c": eta_c}


@functools.lru_cache(maxsize=64)
def _reference_rates(leader: "Quadrifolium | Shifted", mu_amplitude: float, c_max: float,
                     rotating: bool, samples: int) -> tuple[float, float]:  # fmt: skip
    """eta_m and eta_c of :func:`eta_hat`, over one period of m(t) on ``samples`` points (the
    references alone: computed once per reference, not once per run of a sweep); in the world
    frame C_ji does not turn, and eta_c has no turn-rate term."""
    w = leader.rate
    ts = np.linspace(0.0, 2 * np.pi / w, samples)
    dm = np.array([leader(t)[1] for t in ts])
    ddm = np.array([leader(t)[2] for t in ts])
    speed = np.linalg.norm(dm, axis=1)
    turn_rate = np.abs(dm[:, 0] * ddm[:, 1] - dm[:, 1] * ddm[:, 0]) / speed**2 * rotating
    mu = 1 + mu_amplitude * np.sin(w * ts)
    dmu = np.abs(mu_amplitude * w * np.cos(w * ts))
    # ||dC/dt|| = ||dmu R c + mu dR c|| <= (|dmu| + mu |w_n|) ||c||: R and dR/w_n are isometries.
    return float(speed.max()), float(((dmu + mu * turn_rate) * c_max).max())


class TvfLaw(Law):
    """Laws (23)-(24) with the repulsive fields (21)-(22), for R runs at once (built for one run;
    :meth:`stack` joins runs of one team size and leader).

    Each call maps one observation to (v_i, w_i) for every robot of every run, and the signals the
    metrics use. Every array has the run axis first.
    """

    command = "unicycle"
    # its compiled period steps the kinematic model (1): ``periods`` on a plant of this motion (runner)
    motion = "arc"

    def __init__(self, params: TvfParams, period: float, rng: np.random.Generator) -> None:
        self.p, self.h = params, period
        bounds = eta_hat(params)
        self.eta = bounds
        # epsilon = factor * (2 eta_hat / d): Theorems 4-5 need epsilon > 2 eta_hat / d; §5 takes 4x.
        self.epsilon = params.epsilon_factor * 2 * bounds["eta_hat"] / params.d
        self.leader = params.graph.leader
        self.constants = {"epsilon": self.epsilon, **bounds}
        averaging = params.graph.averaging
        listens = averaging != 0  # i hears its graph neighbours j ...
        listens[:, self.leader] = True  # ... and the leader's heading and turn rate
        np.fill_diagonal(listens, False)
        self.network = Network(listens, rng)
        self._heard = listens[None, ..., None]
        # this run's numbers, each with a leading run axis of 1: stack() concatenates them
        self.rows = {
            "averaging": averaging[None],
            "c_bar": params.c_bar[None],
            "k": params.gains[None, :, None],
            "ell": np.array([[params.front_point]]),
            "d": np.array([[[params.d]]]),
            "epsilon": np.array([[[self.epsilon]]]),
        }
        self.references = [(params.leader, params.mu_amplitude)]  # m(t) and mu(t) of each run

    @classmethod
    def stack(cls, laws: "list[TvfLaw]") -> "TvfLaw":
        """One law over the runs of ``laws`` (each of one run, unused), in their order.

        Raises:
            ValueError: they differ in team size, leader or sampling period.
        """
        first = laws[0]
        for law in laws:
            mine, theirs = (law.p.graph.n, law.leader, law.h, law.p.rotating), (
                first.p.graph.n, first.leader, first.h, first.p.rotating)  # fmt: skip
            if mine != theirs:
                raise ValueError("a batch of seed 001 needs one team size, leader, period, frame")
        law = cls.__new__(cls)
        law.p, law.h, law.eta, law.epsilon = first.p, first.h, first.eta, first.epsilon
        law.leader, law.constants = first.leader, first.constants
        law.rows = {k: np.concatenate([lw.rows[k] for lw in laws]) for k in first.rows}
        law._heard = np.concatenate([lw._heard for lw in laws])
        law.network = Network.stack([lw.network for lw in laws])
        law.references = [ref for lw in laws for ref in lw.references]
        return law

    @functools.cached_property
    def _distinct(self) -> tuple[list, np.ndarray]:
        """The distinct references, and each run's index among them (R,)."""
        distinct = list(dict.fromkeys(self.references))
        return distinct, np.array([distinct.index(ref) for ref in self.references])

    @functools.cached_property
    def _listens(self) -> np.ndarray:
        """(R, N, N) who hears whom, as ``kernel.periods`` reads it."""
        return np.ascontiguousarray(self._heard[..., 0])

    @functools.cached_property
    def _everyone(self) -> np.ndarray:
        """(R, N) every robot sends every sample."""
        return np.ones(self.rows["k"].shape[:2], dtype=bool)

    @functools.cached_property
    def _numbers(self) -> tuple[np.ndarray, ...]:
        """The kernels' per-run numbers: k (R, N), ell, d, epsilon (R,)."""
        a = self.rows
        k, ell, d, epsilon = a["k"][..., 0], a["ell"][:, 0], a["d"][:, 0, 0], a["epsilon"][:, 0, 0]
        return k.copy(), ell.copy(), d.copy(), epsilon.copy()

    def _references(self, times: list[float]) -> tuple[np.ndarray, ...]:
        """m(t), dm/dt (K, R, 2) and mu(t), dmu/dt (K, R) of every run at K times, each distinct
        reference evaluated once per time, in Python floats (m(t) from ``leaders``, mu of §5)."""
        distinct, of = self._distinct
        rows = []
        for leader, a in distinct:
            w = leader.rate
            for t in times:
                position, velocity, _ = leader(t)
                rows.append((*position.tolist(), *velocity.tolist(),
                             1 + a * math.sin(w * t), a * w * math.cos(w * t)))  # fmt: skip
        table = np.array(rows).reshape(len(distinct), len(times), 6)[of].transpose(1, 0, 2)
        return (
            np.ascontiguousarray(table[..., 0:2]),
            np.ascontiguousarray(table[..., 2:4]),
            np.ascontiguousarray(table[..., 4]),
            np.ascontiguousarray(table[..., 5]),
        )

    def step(self, t: float, obs: PoseObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Command for every robot of every run (``kernel.messages``, the network, then
        ``kernel.control``).

        Args:
            t: time [s].
            obs: poses (R, N, 3) and body velocities (R, N, 2) [v m/s, w rad/s].

        Returns:
            (R, N, 2) commands [v m/s, w rad/s], and signals: ``front_points`` alpha_i and
            ``front_points_desired`` alpha_i* (R, N, 2) [m] of every robot's state at the sample
            (as sensed), and ``front_points_heard_desired`` of what each robot heard (the same
            without faults),
            ``error`` (R, N) ||alpha_i - alpha_i*|| (leader: ||alpha_n - m||) [m] and
            ``error_heard`` the same from what was heard, ``field_active`` (R, N).
        """
        runs, n = obs.poses.shape[:2]
        k_gain, ell, d, epsilon = self._numbers
        own = np.empty((runs, n, 6))  # each robot's message: alpha, its velocity, theta, w
        kernel.messages(obs.poses, obs.velocities, ell, own)
        k = round(t / self.h)
        if k == 0:
            self.network.prime(own)
        self.network.broadcast(k, self._everyone, own)
        heard = np.where(self._heard, self.network.receive(k), 0.0)  # (R, N, N, 6): i's view of j
        # the law acts on what it heard, the same without faults, stale under loss or delay (the
        # claims judge the recorded truth, alpha_i* of every robot's state: metrics.true_errors)
        command, true, star = (np.empty((runs, n, 2)) for _ in range(3))
        error, error_heard = np.empty((runs, n)), np.empty((runs, n))
        field = np.empty((runs, n), dtype=bool)
        kernel.control(own, heard, self.rows["averaging"], self.rows["c_bar"], k_gain, ell, d,
                       epsilon, self.leader, self.p.rotating, *(x[0] for x in self._references([t])), command,
                       true, star, error, error_heard, field)  # fmt: skip
        signals = {
            "front_points": own[..., :2].copy(),
            "front_points_desired": true,
            "front_points_heard_desired": star,
            "error": error,
            "error_heard": error_heard,
            "field_active": field,
        }
        return command, signals

    def periods(self, plant, rec: Recording, k: int, last: int) -> int:
        """Periods k .. last - 1 of every run on ``plant`` (of ``motion``, every message arriving
        in its sample) through ``kernel.periods``, the references at their samples evaluated
        first, as ``step`` evaluates them; the network's counts advanced. Returns the periods
        stepped (``runner`` drives it)."""
        k_gain, ell, d, epsilon = self._numbers
        listens = self._listens
        col = rec.columns
        m, dm, mu, dmu = self._references(rec.t[k:last].tolist())
        done = kernel.periods(
            k, last, self.h, plant.state, plant.velocities, plant.alive, listens,
            self.rows["averaging"], self.rows["c_bar"], k_gain, ell, d, epsilon, self.leader,
            self.p.rotating, m, dm, mu, dmu, col["poses"], col["velocities"], col["commands"],
            col["front_points"], col["front_points_desired"], col["front_points_heard_desired"],
            col["error"], col["error_heard"], col["field_active"],
        )  # fmt: skip
        self.network.transmissions += done  # every robot every sample, nothing lost
        self.network.delivered += done * self.network._fanin
        return done

    def summaries(self) -> list[dict[str, object]]:
        """Each run's counts: none (its messages are timed, not counted, as before)."""
        return [{} for _ in self.references]
