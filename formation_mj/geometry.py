"""Planar geometry over a team's arrays: front points and pair distances. NumPy only."""

import math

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


def along_arc(pose: np.ndarray, vw: np.ndarray, t, ell: float) -> np.ndarray:
    """(..., 2) the point ``ell`` ahead of unicycles that leave (..., 3) poses with (..., 2)
    commands (v, w) held, after t [s] (broadcast against the poses' leading axes): exact arcs,
    as the ideal plant moves them (the chord v t sinc(w t / 2) along theta + w t / 2)."""
    turn = vw[..., 1] * t
    half = pose[..., 2] + 0.5 * turn
    chord = vw[..., 0] * t * np.sinc(turn / (2 * np.pi))  # np.sinc(x) = sin(pi x) / (pi x)
    heading = pose[..., 2] + turn
    out = np.empty((*np.shape(turn), 2))
    out[..., 0] = pose[..., 0] + chord * np.cos(half) + ell * np.cos(heading)
    out[..., 1] = pose[..., 1] + chord * np.sin(half) + ell * np.sin(heading)
    return out


def closest_on_arcs(poses: np.ndarray, vw: np.ndarray, h: float, ell: float = 0.0,
                    samples: int = 32, chunk: int = 4096) -> np.ndarray:  # fmt: skip
    """(K - 1,) the smallest distance of any pair of points ``ell`` ahead of the axles over each
    period [t_k, t_k + h] [m], the commands vw[k] held over it along exact arcs: a grid of
    ``samples`` instants a period, then golden-section search on the grid's closest pair about
    its closest instant (the distance of two points on arcs is smooth: a grid point's neighbours
    bracket its local minimum)."""
    k_rows = len(poses) - 1
    out = np.empty(k_rows)
    tau = np.linspace(0.0, h, samples + 1)
    i, j = np.triu_indices(poses.shape[1], 1)
    ratio = (np.sqrt(5.0) - 1) / 2
    for start in range(0, k_rows, chunk):
        rows = slice(start, min(start + chunk, k_rows))
        p, c = poses[rows], vw[rows]
        pts = along_arc(p[:, None], c[:, None], tau[None, :, None], ell)  # (k, S + 1, N, 2)
        gap = np.linalg.norm(pts[:, :, i] - pts[:, :, j], axis=-1)  # (k, S + 1, P)
        flat = gap.reshape(len(gap), -1).argmin(axis=1)
        at, pair = np.unravel_index(flat, gap.shape[1:])
        best = gap.reshape(len(gap), -1)[np.arange(len(gap)), flat]
        lo = tau[np.maximum(at - 1, 0)]
        hi = tau[np.minimum(at + 1, samples)]
        a, b = i[pair], j[pair]
        rk = np.arange(len(gap))
        one, other = (p[rk, a], c[rk, a]), (p[rk, b], c[rk, b])  # the closest pair's arcs
        x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        f1, f2 = _gap(one, other, x1, ell), _gap(one, other, x2, ell)
        for _ in range(40):  # the bracket shrinks by 0.618 a step: 1e-8 of two grid intervals
            left = f1 < f2  # the minimum is in [lo, x2]
            hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
            x1, x2 = (
                np.where(left, hi - ratio * (hi - lo), x2),
                np.where(left, x1, lo + ratio * (hi - lo)),
            )
            f1, f2 = _gap(one, other, x1, ell), _gap(one, other, x2, ell)
        out[rows] = np.minimum(best, np.minimum(f1, f2))
    return out


def _gap(one: tuple, other: tuple, t: np.ndarray, ell: float) -> np.ndarray:
    """(k,) the distance of two points on arcs (each (pose, command) of k unicycles) at t (k,)."""
    return np.linalg.norm(along_arc(*one, t, ell) - along_arc(*other, t, ell), axis=-1)
