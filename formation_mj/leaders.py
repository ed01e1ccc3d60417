"""Reference trajectories that the papers' leaders follow, each with its first two derivatives.

Each is a frozen callable: ``leader(t) -> (p, dp/dt, d2p/dt2)``, three (2,) arrays [m], [m/s],
[m/s^2] at time t [s] (the form a law evaluates once per sample), and ``path(ts) -> (K, 2)``
positions at many times (for figures and recordings). NumPy only.
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Quadrifolium:
    """m(t) = a sin(2 w t) [cos w t, sin w t] (seed 001, §5): a four-leaved rose of lobe length a.

    Attributes:
        amplitude: a [m].
        rate: w [rad/s]; the rose is traced once in 2 pi / w.
    """

    amplitude: float
    rate: float

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """m, dm/dt, d2m/dt2 at t."""
        a, w = self.amplitude, self.rate
        s2, c2 = math.sin(2 * w * t), math.cos(2 * w * t)
        ex, ey = math.cos(w * t), math.sin(w * t)  # e(t); n(t) = (-ey, ex)
        # r(t) = a sin 2wt along e(t), which turns at rate w: polar derivatives.
        r, dr, ddr = a * s2, 2 * w * a * c2, -4 * w * w * a * s2
        radial, tangential = ddr - r * w * w, 2 * dr * w
        return (
            np.array([r * ex, r * ey]),
            np.array([dr * ex - r * w * ey, dr * ey + r * w * ex]),
            np.array([radial * ex - tangential * ey, radial * ey + tangential * ex]),
        )

    def path(self, ts: np.ndarray) -> np.ndarray:
        """(K, 2) m(t) at times ts [s]."""
        r = self.amplitude * np.sin(2 * self.rate * ts)
        return np.column_stack([r * np.cos(self.rate * ts), r * np.sin(self.rate * ts)])


@dataclass(frozen=True)
class CircularOrbit:
    """x_0(t) = c + r [sin(w t); -cos(w t)] (seed 004, §4: c = (1, -1), r = 1, w = 0.2).

    Attributes:
        center: c [m].
        radius: r [m].
        rate: w [rad/s] (counter-clockwise).
    """

    center: tuple[float, float] = (1.0, -1.0)
    radius: float = 1.0
    rate: float = 0.2

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_0, dx_0/dt, d2x_0/dt2 at t."""
        r, w = self.radius, self.rate
        s, c = math.sin(w * t), math.cos(w * t)
        return (
            np.array([self.center[0] + r * s, self.center[1] - r * c]),
            np.array([r * w * c, r * w * s]),
            np.array([-r * w * w * s, r * w * w * c]),
        )

    def path(self, ts: np.ndarray) -> np.ndarray:
        """(K, 2) x_0(t) at times ts [s]."""
        c, r, w = self.center, self.radius, self.rate
        return np.column_stack([c[0] + r * np.sin(w * ts), c[1] - r * np.cos(w * ts)])


@dataclass(frozen=True)
class Circle:
    """A unicycle's circle from a start pose: p(t) = start + r [sin(th) - sin(th_s), cos(th_s) -
    cos(th)], th = th_s + w t, r = v / w (the centre on the left for w > 0); seed 002's leader.

    Attributes:
        start: x [m], y [m], heading th_s [rad] at t = 0.
        speed: v [m/s].
        turn_rate: w [rad/s], not 0.
    """

    start: tuple[float, float, float]
    speed: float
    turn_rate: float

    @property
    def rate(self) -> float:
        """|w| [rad/s]: the circle is traced once in 2 pi / |w|."""
        return abs(self.turn_rate)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p, dp/dt, d2p/dt2 at t."""
        x, y, th0 = self.start
        v, w = self.speed, self.turn_rate
        th, r = th0 + w * t, v / w
        c, s = math.cos(th), math.sin(th)
        return (
            np.array([x + r * (s - math.sin(th0)), y + r * (math.cos(th0) - c)]),
            np.array([v * c, v * s]),
            np.array([-v * w * s, v * w * c]),
        )

    def path(self, ts: np.ndarray) -> np.ndarray:
        """(K, 2) p(t) at times ts [s]."""
        x, y, th0 = self.start
        th, r = th0 + self.turn_rate * np.asarray(ts), self.speed / self.turn_rate
        return np.column_stack([x + r * (np.sin(th) - math.sin(th0)),
                                y + r * (math.cos(th0) - np.cos(th))])  # fmt: skip


@dataclass(frozen=True)
class Shifted:
    """A path moved by a constant offset: p(t) + offset (a place of a formation about it).

    Attributes:
        base: the path (``rate``, a call and ``path``).
        offset: [m].
    """

    base: "Quadrifolium | Circle"
    offset: tuple[float, float]

    @property
    def rate(self) -> float:
        """The base path's rate [rad/s]."""
        return self.base.rate

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p + offset, dp/dt, d2p/dt2 at t."""
        p, dp, ddp = self.base(t)
        return p + np.asarray(self.offset), dp, ddp

    def path(self, ts: np.ndarray) -> np.ndarray:
        """(K, 2) positions at times ts [s]."""
        return self.base.path(ts) + np.asarray(self.offset)


def unicycle(leader, t: float) -> tuple[float, float, float, float, float]:
    """x [m], y [m], heading [rad], speed v [m/s] and turn rate omega [rad/s] of a unicycle that
    follows the path ``leader`` (never at rest) at t: heading along dp/dt, omega its rate."""
    p, dp, ddp = leader(t)
    speed2 = float(dp @ dp)
    return (
        float(p[0]),
        float(p[1]),
        math.atan2(dp[1], dp[0]),
        math.sqrt(speed2),
        float(dp[0] * ddp[1] - dp[1] * ddp[0]) / speed2,
    )
