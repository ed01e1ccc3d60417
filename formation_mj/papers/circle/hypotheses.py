"""Seed 000's hypotheses on a point of a domain, beyond its ``[law]`` table's own checks (which
refuse sigma outside (0, 1), rho <= 1, b <= 0, an inadmissible alpha* and a breaking (35))."""

import numpy as np

from formation_mj.geometry import front_points


def check(spec, poses: np.ndarray) -> list[str]:
    """Robots whose controlled point starts at p_0: §II.B labels a robot by its direction from
    p_0, and (12) has none there."""
    points = np.asarray(poses)[:, :2]
    if spec.robots.model != "point" and spec.robots.front_point is not None:
        points = front_points(np.asarray(poses), spec.robots.front_point)
    r = np.hypot(*(points - np.array(spec.law.target)).T)
    return [
        f"R{i + 1} starts at p_0: §II.B labels it by no direction" for i in np.flatnonzero(r == 0)
    ]
