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

if TYPE_CHECKING:
    from formation_mj.papers.tvf.config import TvfConfig

# The unstable counter-clockwise focus of eq. (21): [[1, -1], [1, 1]] (alpha_i - alpha_j).
FOCUS = np.array([[1.0, -1.0], [1.0, 1.0]])


def repulsion(alpha: np.ndarray, d: float | np.ndarray, epsilon: float | np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """beta_i of eqs. (20)-(22) for every robot.

    Args:
        alpha: (..., N, 2) front points [m] (leading axes: runs).
        d: minimum allowed distance [m], a number or one per run (..., 1, 1).
        epsilon: field gain [1/s], likewise.

    Returns:
        beta (..., N, 2) [m/s] and the (..., N, N) boolean matrix delta_ij (pairs inside the field).
    """
    diff = alpha[..., :, None, :] - alpha[..., None, :, :]  # alpha_i - alpha_j
    dist2 = (diff * diff).sum(-1)
    delta = (dist2 <= d * d) & (dist2 > 0)  # eq. (22), j != i (the pair i, i adds 0 anyway)
    if not delta.any():  # the usual case: nobody within d, no field
        return np.zeros_like(alpha), delta
    beta = epsilon * (diff * delta[..., None]).sum(-2) @ FOCUS.T
    return beta, delta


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
    def _everyone(self) -> np.ndarray:
        """(R, N) every robot sends every sample."""
        return np.ones(self.rows["k"].shape[:2], dtype=bool)

    def _references(self, t: float) -> tuple[np.ndarray, ...]:
        """m(t), dm/dt (R, 2) and mu(t), dmu/dt (R, 1, 1) of every run (one row where the runs
        share their reference), each distinct reference evaluated once (in Python floats, as a
        run on its own does)."""
        distinct, of = self._distinct
        m, dm, mu, dmu = [], [], [], []
        for leader, a in distinct:
            position, velocity, _ = leader(t)
            w = leader.rate
            m.append(position)
            dm.append(velocity)
            mu.append(1 + a * math.sin(w * t))
            dmu.append(a * w * math.cos(w * t))
        if len(distinct) == 1:  # one reference for every run: its rows broadcast
            return (
                np.array(m),
                np.array(dm),
                np.array(mu)[:, None, None],
                np.array(dmu)[:, None, None],
            )
        m, dm = np.array(m)[of], np.array(dm)[of]
        return m, dm, np.array(mu)[of, None, None], np.array(dmu)[of, None, None]

    def step(self, t: float, obs: PoseObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Command for every robot of every run.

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
        a, n = self.rows, self.leader
        theta, v, w = obs.poses[..., 2], obs.velocities[..., 0], obs.velocities[..., 1]
        c, s = np.cos(theta), np.sin(theta)
        heading = np.empty_like(obs.velocities)
        heading[..., 0], heading[..., 1] = c, s
        alpha = obs.poses[..., :2] + a["ell"][..., None] * heading  # eq. (2)
        lw = a["ell"] * w
        alpha_dot = np.empty_like(alpha)  # A_i(theta_i) [v, w] = v heading + l w normal, eq. (3)
        alpha_dot[..., 0], alpha_dot[..., 1] = v * c - lw * s, v * s + lw * c
        # each robot's message: front point, its velocity, heading, turn rate
        k = round(t / self.h)
        own = np.concatenate([alpha, alpha_dot, theta[..., None], w[..., None]], axis=-1)
        if k == 0:
            self.network.prime(own)
        self.network.broadcast(k, self._everyone, own)
        heard = np.where(self._heard, self.network.receive(k), 0.0)  # (R, N, N, 6): i's view of j
        # R(theta_n) as each follower heard it, and dR/dt = R(theta_n) [[0, -1], [1, 0]] w_n (10)
        cn, sn, wn = np.cos(heard[:, :, n, 4]), np.sin(heard[:, :, n, 4]), heard[:, :, n, 5]
        cn[:, n], sn[:, n], wn[:, n] = c[:, n], s[:, n], w[:, n]  # the leader knows its own
        if not self.p.rotating:  # the world frame: R = I, dR/dt = 0
            cn, sn, wn = np.ones_like(cn), np.zeros_like(sn), np.zeros_like(wn)
        rc = rotated(a["c_bar"], cn, sn)
        drc = np.empty_like(rc)
        drc[..., 0], drc[..., 1] = -rc[..., 1] * wn, rc[..., 0] * wn
        m, dm, mu, dmu = self._references(t)
        # alpha_i* = (1/g_i) sum_j (alpha_j + C_ji), C_ji = mu R(theta_n) c_ji: eqs. (7), §2.3.
        alpha_star = np.einsum("rij,rijk->rik", a["averaging"], heard[..., 0:2]) + mu * rc
        # d alpha_i*/dt = (1/g_i) sum_j (d alpha_j/dt + dC_ji/dt), dC_ji/dt of eq. (9).
        alpha_star_dot = np.einsum("rij,rijk->rik", a["averaging"], heard[..., 2:4])
        alpha_star_dot += dmu * rc + mu * drc
        alpha_star[:, n], alpha_star_dot[:, n] = m, dm  # the leader tracks m(t), eq. (23)
        e = alpha - alpha_star  # eqs. (14)-(15)
        # alpha_i* of every robot's state at this sample, what Theorem 1's limit is about; the law
        # acts on what it heard, the same without faults, stale under loss or delay (the claims
        # judge the recorded truth: metrics.true_errors)
        turned = (c[:, n, None], s[:, n, None]) if self.p.rotating else (1.0, 0.0)
        alpha_star_true = formation_targets(a["averaging"], a["c_bar"], mu, alpha, *turned)
        alpha_star_true[:, n] = m
        e_true = alpha - alpha_star_true
        beta, delta = repulsion(alpha, a["d"], a["epsilon"])  # eqs. (20)-(22)
        u = -a["k"] * np.tanh(e) + alpha_star_dot + beta  # eqs. (23)-(24), inside A_i^-1
        command = np.empty_like(u)  # A_i^-1 u = [heading . u, normal . u / l]
        command[..., 0] = c * u[..., 0] + s * u[..., 1]
        command[..., 1] = (c * u[..., 1] - s * u[..., 0]) / a["ell"]
        signals = {
            "front_points": alpha,
            "front_points_desired": alpha_star_true,
            "front_points_heard_desired": alpha_star,
            "error": np.sqrt((e_true * e_true).sum(-1)),
            "error_heard": np.sqrt((e * e).sum(-1)),
            "field_active": delta.any(axis=-1),
        }
        return command, signals

    def summaries(self) -> list[dict[str, object]]:
        """Each run's counts: none (its messages are timed, not counted, as before)."""
        return [{} for _ in self.references]
