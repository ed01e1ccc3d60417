"""Seed 002's law as reconstructed (``shared/notes/seed-002-observer-law.md``): the chained-form
states of every robot and of the virtual leader, the distributed observers of the leader's
velocities, and the control (omega_i, v_i).

The arithmetic is one compiled kernel (``kernel.py``); the ``Law`` holds the observers and the
leader's reference. Information structure: robot i uses its own pose, the z_j and
zeta_j of the robots it hears (a_ij > 0), and, where pinned (b_i > 0), the leader's z_0 and
(omega_0, v_0).
"""

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from formation_mj.kinds import Law
from formation_mj.observations import PoseObservation
from formation_mj.papers.observer import kernel
from formation_mj.papers.observer.reference import reference
from formation_mj.recording import Recording

if TYPE_CHECKING:  # the law needs no schema: a Leader is read by attribute
    from formation_mj.papers.observer.config import Leader


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi) [rad] (the note's (-pi, pi] but for the one point pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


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
    # its compiled period steps the paper's unicycles (3.1): ``periods`` on a plant of this motion (runner)
    motion = "arc"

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

    @functools.cached_property
    def _numbers(self) -> tuple[np.ndarray, ...]:
        """The kernel's per-run numbers: a, pinning, offsets, k_omega, k_zeta, k1, k2."""
        g = self.g
        return (g.a, self.pinning, g.offsets, *(np.ascontiguousarray(x[:, 0]) for x in (
            g.k_omega, g.k_zeta, g.k1, g.k2)))  # fmt: skip

    def step(self, t: float, obs: PoseObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Commands for every robot of every run (``kernel.control``).

        Args:
            t: time [s].
            obs: poses (R, N, 3) [m, m, rad].

        Returns:
            (R, N, 2) commands [v m/s, omega rad/s] and the signals, each (R, ...):
            ``positions`` (N, 2) axle midpoints [m], ``zeta`` (2, N) zeta_1 [rad/s], zeta_2 [m/s],
            ``z_error`` (3, N) z_i - z_0 (z_1 wrapped), ``leader`` (5,) x_0, y_0, theta_0, v_0,
            omega_0.
        """
        runs, n = obs.poses.shape[:2]
        q0 = self.leader(t)
        command = np.empty((runs, n, 2))
        zeta, z_error = np.empty((runs, 2, n)), np.empty((runs, 3, n))
        kernel.control(obs.poses, self.s, q0[:, :5].copy(), *self._numbers, self.h, command,
                       zeta, z_error)  # fmt: skip
        signals = {
            "positions": obs.poses[..., :2],
            "zeta": zeta,
            "z_error": z_error,
            "leader": q0[:, 5:],
        }
        return command, signals

    def periods(self, plant, rec: Recording, k: int, last: int) -> int:
        """Samples k .. last - 1 of every run on ``plant`` (of ``motion``) through
        ``kernel.periods``, the leader at their samples evaluated first, as ``step`` evaluates
        it. Returns the samples stepped (``runner`` drives it)."""
        col = rec.columns
        leaders = np.stack([self.leader(t) for t in rec.t[k:last].tolist()])
        return kernel.periods(
            k, last, self.h, plant.state, plant.velocities, plant.alive, self.s, leaders,
            *self._numbers, col["poses"], col["velocities"], col["commands"], col["positions"],
            col["zeta"], col["z_error"], col["leader"],
        )  # fmt: skip

    def summaries(self) -> list[dict[str, object]]:
        """Each run's counts: none."""
        return [{} for _ in range(self.runs)]
