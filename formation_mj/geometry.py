"""Planar geometry over a team's arrays: front points and pair distances. NumPy only."""

import math

import numpy as np


def front_points(poses: np.ndarray, ell: float) -> np.ndarray:
    """(N, 2) points l ahead of the axle midpoints of (N, 3) poses along their headings [m]
    (seed 001, eq. (2))."""
    th = poses[:, 2]
    return poses[:, :2] + ell * np.stack([np.cos(th), np.sin(th)], 1)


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
