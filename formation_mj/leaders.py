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
