"""Planar geometry over a team's arrays: front points, pair distances, and the closest approach
of robots on exact arcs between samples (compiled: it runs over every period of a run)."""

import math

import numba
import numpy as np


def front_points(poses: np.ndarray, ell: float) -> np.ndarray:
    """(..., N, 2) points l ahead of the axle midpoints of (..., N, 3) poses along their headings
    [m] (seed 001, eq. (2))."""
    th = poses[..., 2]
    return poses[..., :2] + ell * np.stack([np.cos(th), np.sin(th)], axis=-1)


def unicycle_of(u: np.ndarray, c: np.ndarray, s: np.ndarray, ell) -> np.ndarray:
    """(..., 2) (v [m/s], w [rad/s]) of wheeled robots at headings of cosine c and sine s whose
    front point, ell ahead of the axle, moves at the planar velocity u (..., 2): A(theta)^-1 u,
    v = e . u, w = n . u / ell (seed 001, eq. (3); det A = ell, never singular)."""
    vw = np.empty(u.shape)
    vw[..., 0] = c * u[..., 0] + s * u[..., 1]
    vw[..., 1] = (c * u[..., 1] - s * u[..., 0]) / ell
    return vw


def pair_distances(points: np.ndarray) -> np.ndarray:
    """(K, N(N-1)/2) distance of every unordered pair, from (K, N, 2) points [m]."""
    i, j = np.triu_indices(points.shape[1], 1)
    out = np.empty((len(points), len(i)))
    x, y = points[..., 0], points[..., 1]
    for p, (a, b) in enumerate(zip(i, j, strict=True)):  # a pair at a time: no (K, P, 2) gather
        dx, dy = x[:, a] - x[:, b], y[:, a] - y[:, b]
        np.sqrt(dx * dx + dy * dy, out=out[:, p])
    return out


def min_front_point_gap(poses: np.ndarray, ell: float) -> float:
    """Smallest distance between the front points l ahead of (N, 3) poses [m] (inf for N = 1)."""
    if len(poses) < 2:
        return math.inf
    return float(pair_distances(front_points(poses, ell)[None]).min())


@numba.njit(cache=True, error_model="numpy")
def _on_arc(pose, vw, t, ell):
    """The point ``ell`` ahead of a unicycle that leaves ``pose`` (3,) with ``vw`` (2,) held,
    after t [s]: the exact arc, as the ideal plant moves it (the chord v t sinc(w t / 2) along
    theta + w t / 2, NumPy's sinc)."""
    turn = vw[1] * t
    half = pose[2] + 0.5 * turn
    x = turn / (2 * np.pi)
    y = np.pi * (x if x != 0 else 1.0e-20)
    chord = vw[0] * t * (math.sin(y) / y)
    heading = pose[2] + turn
    return (pose[0] + chord * math.cos(half) + ell * math.cos(heading),
            pose[1] + chord * math.sin(half) + ell * math.sin(heading))  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _gap(poses, vw, a, b, t, ell):
    """The distance of robots a and b's points on their arcs at t."""
    xa, ya = _on_arc(poses[a], vw[a], t, ell)
    xb, yb = _on_arc(poses[b], vw[b], t, ell)
    dx, dy = xa - xb, ya - yb
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, error_model="numpy")
def _closest(poses, vw, tau, ell, out):
    """``closest_on_arcs``' periods, compiled: the grid's closest pair and instant, then 40
    golden-section steps about it; the smaller (NaN where either is)."""
    n, samples = poses.shape[1], len(tau) - 1
    ratio = (math.sqrt(5.0) - 1) / 2
    xs, ys = np.empty(n), np.empty(n)
    for k in range(len(out)):
        p, c = poses[k], vw[k]
        best, at, one, other = math.inf, 0, 0, 1
        first = True
        for s in range(samples + 1):
            for i in range(n):  # every robot's point at this instant, once
                xs[i], ys[i] = _on_arc(p[i], c[i], tau[s], ell)
            for i in range(n):
                for j in range(i + 1, n):
                    dx, dy = xs[i] - xs[j], ys[i] - ys[j]
                    g = math.sqrt(dx * dx + dy * dy)
                    if first or g < best:  # the first smallest, in (instant, pair) order
                        best, at, one, other, first = g, s, i, j, False
        lo, hi = tau[max(at - 1, 0)], tau[min(at + 1, samples)]
        x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        f1, f2 = _gap(p, c, one, other, x1, ell), _gap(p, c, one, other, x2, ell)
        for _ in range(40):  # the bracket shrinks by 0.618 a step: 1e-8 of two grid intervals
            if f1 < f2:  # the minimum is in [lo, x2]
                hi, x2 = x2, x1
                x1 = hi - ratio * (hi - lo)
            else:
                lo, x1 = x1, x2
                x2 = lo + ratio * (hi - lo)
            f1, f2 = _gap(p, c, one, other, x1, ell), _gap(p, c, one, other, x2, ell)
        low = f1 if f1 <= f2 or f1 != f1 else f2  # np.minimum: a NaN wins
        out[k] = best if (best <= low or best != best) and low == low else low


def closest_on_arcs(poses: np.ndarray, vw: np.ndarray, h: float, ell: float = 0.0,
                    samples: int = 32) -> np.ndarray:  # fmt: skip
    """(K - 1,) the smallest distance of any pair of points ``ell`` ahead of the axles over each
    period [t_k, t_k + h] [m], the commands vw[k] held over it along exact arcs: a grid of
    ``samples`` instants a period, then golden-section search on the grid's closest pair about
    its closest instant (the distance of two points on arcs is smooth: a grid point's neighbours
    bracket its local minimum). Compiled (numba): a run's every period in one call."""
    out = np.empty(len(poses) - 1)
    poses = np.ascontiguousarray(poses, dtype=float)
    vw = np.ascontiguousarray(vw, dtype=float)
    _closest(poses, vw, np.linspace(0.0, h, samples + 1), float(ell), out)
    return out
