"""The ideal mobile plants' exact motion over one held command, as compiled arithmetic (numba):
the one copy that the plants' ``advance`` and the papers' compiled loops both step.

- :func:`arc`: the unicycle (1) with (v, w) held over h moves on an arc; the chord
  v h sinc(w h / 2) along theta + w h / 2 is exact for every w (NumPy's sinc, sin(pi x) / (pi x),
  x = w h / 2 pi).
- :func:`drift`: the single integrator p' = u with u held over h moves u h.
"""

import math

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def arc(poses, velocities, h):
    """(R, N, 3) poses (x, y, theta) moved in place by (R, N, 2) commands (v, w) held over h."""
    for r in range(poses.shape[0]):
        for i in range(poses.shape[1]):
            v, w = velocities[r, i, 0], velocities[r, i, 1]
            half = poses[r, i, 2] + 0.5 * w * h
            x = w * h / (2 * np.pi)
            y = np.pi * (x if x != 0 else 1.0e-20)
            chord = v * h * (math.sin(y) / y)
            poses[r, i, 0] += chord * math.cos(half)
            poses[r, i, 1] += chord * math.sin(half)
            poses[r, i, 2] += w * h


@numba.njit(cache=True, error_model="numpy")
def drift(points, velocities, h):
    """(R, N, 2) points moved in place by (R, N, 2) velocities held over h."""
    for r in range(points.shape[0]):
        for i in range(points.shape[1]):
            points[r, i, 0] += velocities[r, i, 0] * h
            points[r, i, 1] += velocities[r, i, 1] * h


@numba.njit(cache=True, error_model="numpy")
def diverged(state, alive):
    """Whether a run that ``alive`` (R,) marks has a non-finite value in its (R, N, d) state:
    a compiled loop stops there, and the plant's ``advanced`` names the run, time and robot."""
    for r in range(state.shape[0]):  # noqa: SIM110 (a loop numba compiles without a generator)
        if alive[r] and not np.isfinite(state[r]).all():
            return True
    return False
