"""The virtual leader's reference q_0(t) = (x_0, y_0, theta_0) and its inputs (v_0, omega_0),
which satisfy (3.10) exactly: a circle, a lemniscate of Gerono (a figure-eight), a line and seed
001's quadrifolium.

Scalar functions of t (Python floats, ``math``): the law evaluates one per sample for a whole batch
of runs, so a run's bits do not depend on the runs beside it.
"""

import math
from typing import TYPE_CHECKING

from formation_mj.leaders import Quadrifolium, Shifted, unicycle

if TYPE_CHECKING:  # the law needs no schema: a Leader is read by attribute
    from formation_mj.papers.observer.config import Leader


def reference(leader: "Leader", t: float) -> tuple[float, float, float, float, float]:
    """x_0 [m], y_0 [m], theta_0 [rad], v_0 [m/s], omega_0 [rad/s] at time t [s]."""
    xs, ys, ths = leader.start
    if leader.path == "line":
        v = leader.speed
        return xs + v * t * math.cos(ths), ys + v * t * math.sin(ths), ths, v, 0.0
    if leader.path == "circle":
        v, w = leader.speed, leader.turn_rate
        th = ths + w * t
        r = v / w  # signed radius: the centre is on the left for w > 0
        return (
            xs + r * (math.sin(th) - math.sin(ths)),
            ys - r * (math.cos(th) - math.cos(ths)),
            th,
            v,
            w,
        )
    if leader.path == "quadrifolium":  # m(t) about start, heading along dm/dt
        return unicycle(Shifted(Quadrifolium(leader.size, 2 * math.pi / leader.period),
                                (xs, ys)), t)  # fmt: skip
    # eight: X = a sin(w t), Y = a sin(w t) cos(w t) in the frame of its axis, turned by theta_s.
    a, w = leader.size, 2 * math.pi / leader.period
    s1, c1 = math.sin(w * t), math.cos(w * t)
    s2, c2 = math.sin(2 * w * t), math.cos(2 * w * t)
    x, y = a * s1, 0.5 * a * s2
    dx, dy = a * w * c1, a * w * c2
    ddx, ddy = -a * w * w * s1, -2 * a * w * w * s2
    speed2 = dx * dx + dy * dy  # never 0: c1 = 0 gives |c2| = 1
    ct, st = math.cos(ths), math.sin(ths)
    return (
        xs + ct * x - st * y,
        ys + st * x + ct * y,
        ths + math.atan2(dy, dx),
        math.sqrt(speed2),
        (dx * ddy - dy * ddx) / speed2,  # signed curvature times speed
    )


def turn_rate(leader: "Leader") -> float:
    """The leader's omega_0 the linearised prediction uses: constant on the circle and the line,
    the RMS over one lap on the eight and the quadrifolium [rad/s]."""
    if leader.path not in ("eight", "quadrifolium"):
        return leader.turn_rate if leader.path == "circle" else 0.0
    laps = [reference(leader, leader.period * k / 2000)[4] for k in range(2000)]
    return math.sqrt(sum(w * w for w in laps) / len(laps))
