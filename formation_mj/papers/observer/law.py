"""Seed 002's law as reconstructed (``shared/notes/seed-002-observer-law.md``): the chained-form
states of every robot and of the virtual leader, the distributed observers of the leader's
velocities, and the control (omega_i, v_i).

Pure functions over arrays whose last axis is the robot (leading axes: runs of a batch), and a
``Law`` that holds the observers. Information structure: robot i uses its own pose, the z_j and
zeta_j of the robots it hears (a_ij > 0), and, where pinned (b_i > 0), the leader's z_0 and
(omega_0, v_0).
"""

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from formation_mj.kinds import Law
from formation_mj.observations import PoseObservation
from formation_mj.papers.observer.reference import reference

if TYPE_CHECKING:  # the law needs no schema: a Leader is read by attribute
    from formation_mj.papers.observer.config import Leader


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi) [rad] (the note's (-pi, pi] but for the one point pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


def chained(x, y, theta, px, py) -> tuple:
    """Chained-form states (z_1, z_2, z_3) of unicycles at (x, y, theta) whose formation offsets
    are (px, py) (0 for the leader), arrays of one shape:

        z_1 = theta, z_2 = (x - px) cos theta + (y - py) sin theta,
        z_3 = (x - px) sin theta - (y - py) cos theta,

    so that dz_1 = u_1 = omega, dz_2 = u_2 = v - omega z_3, dz_3 = z_2 u_1.
    """
    c, s = np.cos(theta), np.sin(theta)
    dx, dy = x - px, y - py
    return theta, dx * c + dy * s, dx * s - dy * c


def consensus(a: np.ndarray, w: np.ndarray, s: np.ndarray, s0: np.ndarray):
    """The disagreements of several stacked states at once, component 0 an angle.

    Args:
        a: (..., N, N) a_ij (i hears j); w: (..., K, N) each component's pinning (b_i, or
            mu_i b_i for the observers); s: (..., K, N) the robots' states; s0: (..., K, 1) the
            leader's.

    Returns:
        (..., K, N) sum_j a_ij (s_i - s_j) + w_i (s_i - s_0), and (..., K, N) s_i - s_0, the
        angle differences wrapped.
    """
    pairs = s[..., :, None] - s[..., None, :]  # s_i - s_j: row i, column j
    pairs[..., 0, :, :] = wrap(pairs[..., 0, :, :])
    lead = s - s0
    lead[..., 0, :] = wrap(lead[..., 0, :])
    return (a[..., None, :, :] * pairs).sum(axis=-1) + w * lead, lead


def control(zeta1, zeta2, e1, e2, e3, z3, k_omega, k1, k2):
    """(omega_i, v_i), each (..., N):

    omega_i = zeta_1i - k_omega e_1i
    v_i     = zeta_2i + (omega_i - zeta_1i) z_3i - k1 e_2i - k2 zeta_1i e_3i
    """
    feedback = -k_omega * e1  # omega_i - zeta_1i
    return zeta1 + feedback, zeta2 + feedback * z3 - k1 * e2 - k2 * zeta1 * e3


@dataclass(frozen=True)
class Gains:
    """The law's parameters for R runs of N robots (leading axis: the run).

    Attributes:
        a: (R, N, N) a_ij; b: (R, N) b_i; offsets: (R, 2, N) p_x, p_y [m].
        k_omega, k_zeta, mu, k1, k2: (R, 1) gains.
        leaders: the runs' leaders, each once; leader_of: (R,) index of each run's leader there.
    """

    a: np.ndarray
    b: np.ndarray
    offsets: np.ndarray
    k_omega: np.ndarray
    k_zeta: np.ndarray
    mu: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    leaders: "tuple[Leader, ...]"
    leader_of: np.ndarray

    @classmethod
    def stack(cls, gains: "list[Gains]") -> "Gains":
        """The gains of many runs as one batch."""
        leaders = tuple(dict.fromkeys(lead for g in gains for lead in g.leaders))
        return cls(
            *(np.concatenate([getattr(g, k) for g in gains]) for k in
              ("a", "b", "offsets", "k_omega", "k_zeta", "mu", "k1", "k2")),
            leaders=leaders,
            leader_of=np.array([leaders.index(g.leaders[i]) for g in gains for i in g.leader_of]),
        )  # fmt: skip


class ObserverLaw(Law):
    """The reconstructed law over R runs of N robots at once (built for one run; :meth:`stack`
    joins runs of one team size): each sample computes every robot's (v_i, omega_i) from zeta at
    the sample, then moves the observers one period on (a digital observer: Euler over the
    control period h).

    The observers start at zeta = 0: no robot knows the leader's velocities.
    """

    command = "unicycle"

    def __init__(self, gains: Gains, period: float) -> None:
        self.g, self.h = gains, period
        r, n = gains.b.shape
        self.runs, self.n = r, n
        # s = (z_1, z_2, z_3, zeta_1, zeta_2) of every robot; each row's leader pinning
        self.s = np.zeros((r, 5, n))
        self.pinning = np.stack([gains.b] * 3 + [gains.mu * gains.b] * 2, axis=1)
        self.constants = {}

    @classmethod
    def stack(cls, laws: "list[ObserverLaw]") -> "ObserverLaw":
        """One law over the runs of ``laws`` (unused), in their order.

        Raises:
            ValueError: they differ in team size or control period.
        """
        first = laws[0]
        if any((lw.n, lw.h) != (first.n, first.h) for lw in laws):
            raise ValueError("a batch of seed 002 needs one team size and control period")
        law = cls(Gains.stack([lw.g for lw in laws]), first.h)
        law.constants = first.constants
        return law

    def leader(self, t: float) -> np.ndarray:
        """(R, 10) the leader's s_0 = (z_10, z_20, z_30, omega_0, v_0), then its x_0, y_0,
        theta_0, v_0, omega_0 at t, each distinct leader evaluated once."""
        rows = []
        for lead in self.g.leaders:
            x, y, th, v, w = reference(lead, t)
            c, s = math.cos(th), math.sin(th)
            rows.append((th, x * c + y * s, x * s - y * c, w, v, x, y, th, v, w))  # chained(q_0)
        return np.array(rows)[self.g.leader_of]

    def step(self, t: float, obs: PoseObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Commands for every robot of every run.

        Args:
            t: time [s].
            obs: poses (R, N, 3) [m, m, rad].

        Returns:
            (R, N, 2) commands [v m/s, omega rad/s] and the signals, each (R, ...):
            ``positions`` (N, 2) axle midpoints [m], ``zeta`` (2, N) zeta_1 [rad/s], zeta_2 [m/s],
            ``z_error`` (3, N) z_i - z_0 (z_1 wrapped), ``leader`` (5,) x_0, y_0, theta_0, v_0,
            omega_0.
        """
        g, s, poses = self.g, self.s, obs.poses
        q0 = self.leader(t)
        s0 = q0[:, :5, None]
        s[:, 0], s[:, 1], s[:, 2] = chained(
            poses[..., 0], poses[..., 1], poses[..., 2], g.offsets[:, 0], g.offsets[:, 1]
        )
        e, lead = consensus(g.a, self.pinning, s, s0)
        omega, v = control(
            s[:, 3], s[:, 4], e[:, 0], e[:, 1], e[:, 2], s[:, 2], g.k_omega, g.k1, g.k2
        )
        signals = {
            "positions": poses[..., :2],
            "zeta": s[:, 3:].copy(),
            "z_error": lead[:, :3],
            "leader": q0[:, 5:],
        }
        s[:, 3:] -= self.h * g.k_zeta[..., None] * e[:, 3:]  # the observers, Euler over h
        command = np.empty((*poses.shape[:2], 2))
        command[..., 0], command[..., 1] = v, omega
        return command, signals

    def summaries(self) -> list[dict[str, object]]:
        """Each run's counts: none."""
        return [{} for _ in range(self.runs)]
