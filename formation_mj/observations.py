"""What a law sees of its team at one control instant: plain arrays, one type per robot kind.

Plants produce these, laws read them; neither side imports the other. NumPy only.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PoseObservation:
    """Wheeled robots as unicycles.

    Attributes:
        poses: (N, 3) x [m], y [m], theta [rad] of each wheel-axle midpoint.
        velocities: (N, 2) v [m/s] (forward speed of the axle midpoint), w [rad/s] (yaw rate).
        between: (S, N, 3) the poses at each physics step of the period that ended here, where
            the MuJoCo plant traces them (ground truth for the metrics, not for the law).
    """

    poses: np.ndarray
    velocities: np.ndarray
    between: np.ndarray | None = None


@dataclass(frozen=True)
class PointObservation:
    """Controlled points of the team, for laws that command a planar velocity.

    Attributes:
        positions: (N, 2) x [m], y [m] of each controlled point.
        velocities: (N, 2) their velocity in the world frame [m/s].
        poses: (N, 3) axle-midpoint poses of wheeled robots (None for point robots).
        between: as :class:`PoseObservation`'s, for wheeled robots.
    """

    positions: np.ndarray
    velocities: np.ndarray
    poses: np.ndarray | None = None
    between: np.ndarray | None = None


@dataclass(frozen=True)
class ArmObservation:
    """A team of arms, possibly of different dof n_i.

    Attributes:
        q: N arrays (n_i,) of joint angles [rad] (relative angles, q_1 from the horizontal).
        dq: N arrays (n_i,) of joint rates [rad/s].
        x: (N, 2) end-effector positions, the paper's (x, y) [m], in each arm's chassis frame.
        dx: (N, 2) end-effector velocities dx/dt = J(q) dq [m/s], same frame.
    """

    q: tuple[np.ndarray, ...]
    dq: tuple[np.ndarray, ...]
    x: np.ndarray
    dx: np.ndarray


@dataclass(frozen=True)
class TrackObservation:
    """Sonar robots on a circular track at a pause: what their sonars read, and the truth the
    metrics need. A law reads ``readings`` only; the other fields are the plant's ground truth,
    recorded for the claims.

    Attributes:
        readings: (N, 2) proximity distances [m] measured behind (column 0) and ahead (column 1)
            along the track by each robot's sonar, NaN where it read none.
        phases: (N,) true phase of each robot on the circle [rad], unwrapped (it only grows).
        positions: (N, 2) x [m], y [m] of each robot's axle midpoint.
        false: (N, 2) True where a reading is not of a robot's body (a false reading or an echo).
        moved: (N,) phase each robot moved in the last go [rad].
        lateral: (N,) RMS distance of the robot from the stripe's centre line over the last go [m].
        wobble: (N,) RMS heading error from the track's tangent over the last go [rad].
        clearance: (N,) least distance between robot i's centre and another robot's centre over
            the last period [m].
        lights: (N, S, 3) x [m], y [m] and reading (0 black to 1 white) of each downward light
            sensor at the end of the last go (NaN where the plant has none, or the robot did not
            drive yet).
        beams: (N, 2P, 4) the rays of the sonar's P positions each way at the last sweep: x0, y0
            (the transducer), x1, y1 (its median return) [m]; NaN for none.
    """

    readings: np.ndarray
    phases: np.ndarray
    positions: np.ndarray
    false: np.ndarray
    moved: np.ndarray
    lateral: np.ndarray
    wobble: np.ndarray
    clearance: np.ndarray
    lights: np.ndarray
    beams: np.ndarray


Observation = PoseObservation | PointObservation | ArmObservation | TrackObservation


def columns(obs: Observation) -> dict[str, np.ndarray]:
    """The recorded array fields of an observation (absent ones and per-robot tuples skipped: a
    law that has those records them padded)."""
    return {k: v for k, v in vars(obs).items() if isinstance(v, np.ndarray)}
