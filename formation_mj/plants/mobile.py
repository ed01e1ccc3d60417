"""Mobile teams: the papers' ideal models (unicycle (1) of seed 001, single integrator (4) of seed
000) and differential-drive robots or pucks in MuJoCo, and the builder of either for a scenario.

Every plant holds R runs of one team (the batch; a single run is a batch of one): every array has
the run axis first, (R, N, ...). It takes one command per robot per control period, held constant
over the period (a digital controller), and returns the same observation; a MuJoCo plant here is the
only code that touches its simulations (a ``mujoco.batch.Batch``). ``advance`` returns the runs that
diverged in the period; they leave the batch and the others go on.
"""

import functools
from abc import ABC, abstractmethod

import mujoco
import numpy as np

from formation_mj.errors import ConfigError, DivergenceError
from formation_mj.geometry import unicycle_of
from formation_mj.observations import PointObservation, PoseObservation
from formation_mj.plants import kinematics
from formation_mj.plants.base import MujocoBatch, nonfinite_runs, period_ratio, planar_yaw
from formation_mj.plants.scene import compile_scene, compose

BATCHED = True  # this team's plants hold R runs (see plants.team)


class _Kinematic(ABC):
    """What the paper's ideal models share: a command held over each period, integrated exactly.

    Subclasses move ``state`` (R, N, d) in ``_move`` and say what they observe.
    """

    name = "ideal"
    max_acceleration = float("inf")  # a kinematic model changes velocity at once
    max_speed = float("inf")  # and has no motor to limit its speed
    limited = False
    disturbances = None

    def __init__(self, state: np.ndarray, period: float) -> None:
        self.state = np.array(state, dtype=float)
        self.velocities = np.zeros((*self.state.shape[:2], 2))
        self.period, self.time, self.physics_steps = period, 0.0, 0
        self.alive = np.ones(len(self.state), dtype=bool)
        self.ratios = np.ones(self.state.shape[:2])  # demand / limit: no limits
        self.ratios.flags.writeable = False

    @property
    def n(self) -> int:
        """Number of robots of a run."""
        return self.state.shape[1]

    @property
    def runs(self) -> int:
        """Number of runs."""
        return len(self.state)

    @property
    def timestep(self) -> float:
        """The model is integrated exactly over each period [s]."""
        return self.period

    def observe(self) -> "PoseObservation | PointObservation":
        """Current state and the commands being applied, as the subclass's observation."""
        return self.observation(self.state.copy(), self.velocities.copy())

    def actuate(self, command: np.ndarray) -> np.ndarray:
        """Hold (R, N, 2) commands over the next period; no limits: returns (R, N) ones (one
        array, read and never written)."""
        self.velocities = np.array(command, dtype=float)
        return self.ratios

    def advance(self) -> dict[int, DivergenceError]:
        """Integrate one control period; returns the runs whose state turned non-finite."""
        self._move(self.period)
        return self.advanced(1)

    def advanced(self, periods: int) -> dict[int, DivergenceError]:
        """The clock after ``periods`` periods that a law's compiled loop stepped on ``state``
        (with ``motion``, the plant's own kernel), and the runs whose state turned non-finite."""
        for _ in range(periods):  # as one period at a time adds it
            self.time += self.period
        self.physics_steps += periods
        return nonfinite_runs(self.state, self.alive, self.physics_steps, self.time, "ideal")

    @abstractmethod
    def _move(self, h: float) -> None:
        """Integrate the held command over h [s], in place."""


class IdealIntegrator(_Kinematic):
    """The single integrator p_i' = u_i (seed 000, eq. (4)): u [m/s] held over h moves u h."""

    observation = PointObservation  # positions (R, N, 2), velocities (R, N, 2)
    motion = "drift"  # its kernel in plants.kinematics, for a law's compiled loop

    def __init__(self, positions: np.ndarray, period: float) -> None:
        super().__init__(np.asarray(positions, dtype=float)[..., :2], period)

    @property
    def positions(self) -> np.ndarray:
        """(R, N, 2) positions [m]."""
        return self.state

    def _move(self, h: float) -> None:
        kinematics.drift(self.state, self.velocities, h)


class FrontPointDrive:
    """A planar-velocity law on unicycles through their front points (seed 001, eqs. (2)-(3)).

    The controlled point is l ahead of the axle; its velocity u maps to (v, w) = A(theta)^-1 u,
    A = [[cos, -l sin], [sin, l cos]], which is never singular (det A = l).

    Args:
        unicycles: the wheeled plant.
        front_point: (R,) l of each run [m].
    """

    motion = None  # what it integrates is its inner plant's, through a map no kernel knows

    def __init__(self, unicycles: "IdealUnicycle | MujocoDiffDrive", front_point) -> None:
        self.inner = unicycles
        self.ell = np.asarray(front_point, dtype=float).reshape(-1, 1)  # (R, 1)
        theta = unicycles.observe().poses[..., 2]
        self._heading = np.cos(theta), np.sin(theta)
        self.name = unicycles.name
        self.max_acceleration = unicycles.max_acceleration
        self.max_speed = unicycles.max_speed  # of the axle (the front point adds l |w| turning)

    def __getattr__(self, attr: str):
        return getattr(self.inner, attr)  # n, period, time, physics_steps, model ...

    def observe(self) -> PointObservation:
        """Front points, their velocities, and the underlying poses."""
        obs = self.inner.observe()
        theta = obs.poses[..., 2]
        self._heading = c, s = np.cos(theta), np.sin(theta)  # actuate() follows observe()
        v, lw = obs.velocities[..., 0], self.ell * obs.velocities[..., 1]
        positions, velocities = np.empty((*theta.shape, 2)), np.empty((*theta.shape, 2))
        positions[..., 0] = obs.poses[..., 0] + self.ell * c
        positions[..., 1] = obs.poses[..., 1] + self.ell * s
        velocities[..., 0], velocities[..., 1] = v * c - lw * s, v * s + lw * c
        return PointObservation(positions, velocities, obs.poses, obs.between)

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """(R, N, 2) front-point velocities [m/s] -> wheel or unicycle commands; returns ratios."""
        return self.inner.actuate(unicycle_of(u, *self._heading, self.ell))

    def advance(self) -> dict[int, DivergenceError]:
        """The wheeled plant's period."""
        return self.inner.advance()


class IdealUnicycle(_Kinematic):
    """The kinematic model (1), integrated exactly for a command held over each period.

    For constant (v, w) over h the unicycle moves on an arc; the chord is
    v h sinc(w h / 2) along theta + w h / 2, exact for every w (no integration error).
    """

    observation = PoseObservation  # poses (R, N, 3), velocities (v, w) (R, N, 2)
    motion = "arc"  # its kernel in plants.kinematics, for a law's compiled loop

    @property
    def poses(self) -> np.ndarray:
        """(R, N, 3) poses x [m], y [m], theta [rad]."""
        return self.state

    def _move(self, h: float) -> None:
        kinematics.arc(self.state, self.velocities, h)


@functools.lru_cache(maxsize=8)
def scene(robot: str, n: int, freejoint: bool) -> mujoco.MjModel:
    """The compiled scene of n robots ``robot``, each robot's frame at the origin: a run's poses
    are its state (free joints, or slides from the origin), never its model, so that runs of any
    poses share one model and one batch.

    Raises:
        ConfigError: the scene does not compile.
    """
    try:
        return compile_scene(compose(robot, np.zeros((n, 3)), freejoint=freejoint))
    except ValueError as exc:  # MuJoCo's compiler and dm_control's parser raise ValueError
        first = str(exc).strip().splitlines()[0]
        raise ConfigError("robots.model", f"cannot build the scene: {first}") from None


class MujocoDiffDrive(MujocoBatch):
    """R runs of N differential-drive robots of a composed scene, driven through their wheel motors.

    (v, w) maps to wheel speeds w_R,L = (v +- w b / 2) / r. Where a wheel would exceed its motor's
    limit, both wheel speeds are scaled by the same factor: the robot keeps the commanded path
    curvature (and so the direction of its front point's velocity) and slows down, as a motor driver
    does. Wheel radius r, track b and limit come from the compiled model, not from constants.

    Args:
        model: the scene (:func:`scene`); poses: (R, N, 3) initial poses; period: control period
        [s]; substeps: physics steps per period; threads: the batch's threads.
    """

    def __init__(self, model: mujoco.MjModel, poses: np.ndarray, period: float, substeps: int,
                 threads: int = 1, trace: bool = False) -> None:  # fmt: skip
        runs, n = poses.shape[:2]
        self.period, self.substeps = period, substeps
        # the poses at every physics step of the last period (trace): (R, S, N, 3), or None
        self._trace = np.repeat(poses[:, None], substeps, axis=1) if trace else None
        self.physics_steps = 0
        ids = mujoco.mjtObj
        self._qpos = np.zeros((n, 7), dtype=int)
        self._qvel = np.zeros((n, 6), dtype=int)
        self._ctrl = np.zeros((n, 2), dtype=int)  # left, right
        for i in range(n):
            prefix = f"r{i + 1}/"
            chassis = mujoco.mj_name2id(model, ids.mjOBJ_BODY, prefix + "chassis")
            free = model.body_jntadr[model.body_rootid[chassis]]
            if free < 0 or model.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE:
                raise ValueError(f"robot {prefix} has no free joint on its root body")
            self._qpos[i] = model.jnt_qposadr[free] + np.arange(7)
            self._qvel[i] = model.jnt_dofadr[free] + np.arange(6)
            for k, side in enumerate(("left", "right")):
                self._ctrl[i, k] = mujoco.mj_name2id(
                    model, ids.mjOBJ_ACTUATOR, f"{prefix}{side}_wheel_motor"
                )
            if i == 0:
                left = mujoco.mj_name2id(model, ids.mjOBJ_BODY, prefix + "left_wheel")
                right = mujoco.mj_name2id(model, ids.mjOBJ_BODY, prefix + "right_wheel")
                geom = mujoco.mj_name2id(model, ids.mjOBJ_GEOM, prefix + "left_wheel_geom")
                self.wheel_radius = float(model.geom_size[geom][0])
                self.track = float(np.linalg.norm(model.body_pos[left] - model.body_pos[right]))
                self.wheel_limit = float(model.actuator_ctrlrange[self._ctrl[i, 0], 1])
        self._open(model, n, runs, threads)
        # each robot's free joint at its pose, chassis origin at floor height: x y z qw qx qy qz
        half = 0.5 * poses[..., 2]
        root = np.zeros((runs, n, 7))
        root[..., :2], root[..., 3], root[..., 6] = poses[..., :2], np.cos(half), np.sin(half)
        self.qpos[:, self._qpos] = root
        self.start()
        self.max_acceleration = self._max_acceleration(model)
        self.max_speed = self.wheel_radius * self.wheel_limit  # both wheels at their limit

    def _max_acceleration(self, model: mujoco.MjModel) -> float:
        """Largest straight-line acceleration the motors give robot 1 [m/s^2].

        2 tau_max / (r M_eff), M_eff = robot mass + sum over wheels of (wheel inertia about its axle
        + rotor armature) / r^2, read from the joint-space mass matrix.
        """
        data = self.batch.get_data(0)
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        root = model.body_rootid[model.dof_bodyid[self._qvel[0, 0]]]
        wheel_dofs = model.actuator_trnid[self._ctrl[0], 0]
        wheel_dofs = model.jnt_dofadr[wheel_dofs]
        mass = (
            model.body_subtreemass[root] + full[wheel_dofs, wheel_dofs].sum() / self.wheel_radius**2
        )
        torque = model.actuator_forcerange[self._ctrl[0], 1]
        return float(2 * torque.min() / (self.wheel_radius * mass))

    @property
    def n(self) -> int:
        """Number of robots of a run."""
        return len(self._qpos)

    def observe(self) -> PoseObservation:
        """Poses and body velocities read from the free joints, (R, N, 3) and (R, N, 2)."""
        q, v = self.qpos[:, self._qpos], self.qvel[:, self._qvel]
        qw, qx, qy, qz = q[..., 3], q[..., 4], q[..., 5], q[..., 6]
        poses = np.empty((*q.shape[:2], 3))
        poses[..., :2] = q[..., :2]
        poses[..., 2] = theta = planar_yaw(q)
        velocities = np.empty((*q.shape[:2], 2))
        velocities[..., 0] = v[..., 0] * np.cos(theta) + v[..., 1] * np.sin(theta)
        # world yaw rate: third row of the body rotation applied to the body angular velocity
        velocities[..., 1] = (
            2 * (qx * qz - qw * qy) * v[..., 3]
            + 2 * (qy * qz + qw * qx) * v[..., 4]
            + (1 - 2 * (qx * qx + qy * qy)) * v[..., 5]
        )
        between = None if self._trace is None else self._trace.copy()
        return PoseObservation(poses, velocities, between)

    def advance(self) -> dict[int, DivergenceError]:
        """The period's physics steps in one call; with the trace, ``Batch.rollout``'s record of
        qpos after each step (the same steps in the same C loop, so the same bits)."""
        if self._trace is None:
            return self.steps(self.substeps)
        failed = self.steps(self.substeps, record="qpos")
        q = self._record[:, :, self._qpos]  # (R, S, N, 7)
        self._trace[..., :2], self._trace[..., 2] = q[..., :2], planar_yaw(q)
        return failed

    def wheel_speeds(self, vw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(..., 2) [left, right] wheel speeds [rad/s] after scaling, and (...) demand/limit
        ratios, of (..., 2) commands (v, w)."""
        half = 0.5 * self.track * vw[..., 1]
        wheels = np.empty(vw.shape)  # [left, right] = (v -+ w b / 2) / r
        wheels[..., 0], wheels[..., 1] = vw[..., 0] - half, vw[..., 0] + half
        wheels /= self.wheel_radius
        ratio = np.maximum(np.abs(wheels[..., 0]), np.abs(wheels[..., 1])) / self.wheel_limit
        return wheels / np.maximum(ratio, 1.0)[..., None], ratio

    def actuate(self, vw: np.ndarray) -> np.ndarray:
        """Send (R, N, 2) commands [m/s, rad/s] to the wheel motors; returns (R, N) ratios."""
        wheels, ratio = self.wheel_speeds(vw)
        self.ctrl[:, self._ctrl] = wheels
        return ratio


class MujocoPoint(MujocoBatch):
    """R runs of N point robots (``mjcf/point.xml``): a puck on world-aligned slides x, y with
    velocity servos, its frame at the origin, so that its position is its slide displacements.

    The paper's p_i' = u_i in physics: u_i is the servos' command.
    """

    def __init__(self, model: mujoco.MjModel, poses: np.ndarray, period: float, substeps: int,
                 threads: int = 1) -> None:  # fmt: skip
        runs, n = poses.shape[:2]
        self.period, self.substeps = period, substeps
        self.physics_steps = 0
        ids = mujoco.mjtObj
        joints = [
            [mujoco.mj_name2id(model, ids.mjOBJ_JOINT, f"r{i + 1}/slide_{a}") for a in "xy"]
            for i in range(n)
        ]
        self._qpos = model.jnt_qposadr[np.array(joints)]  # (N, 2)
        self._qvel = model.jnt_dofadr[np.array(joints)]
        self._ctrl = np.array(
            [
                [mujoco.mj_name2id(model, ids.mjOBJ_ACTUATOR, f"r{i + 1}/motor_{a}") for a in "xy"]
                for i in range(n)
            ]
        )
        self._open(model, n, runs, threads)
        self.limit = float(model.actuator_ctrlrange[self._ctrl[0, 0], 1])
        self.max_speed = self.limit * np.sqrt(2)  # both slide servos at their limit
        self.qpos[:, self._qpos] = poses[..., :2]
        self.start()

    @property
    def n(self) -> int:
        """Number of robots of a run."""
        return len(self._qpos)

    def observe(self) -> PointObservation:
        """Positions and world velocities of the pucks, (R, N, 2) each."""
        return PointObservation(self.qpos[:, self._qpos], self.qvel[:, self._qvel])

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """Send (R, N, 2) velocity commands [m/s]; returns (R, N) largest component / servo limit."""
        self.ctrl[:, self._ctrl] = u
        return np.maximum(np.abs(u[..., 0]), np.abs(u[..., 1])) / self.limit


def initial_state(robots, rngs: dict[str, np.random.Generator]) -> np.ndarray:
    """(N, 3) initial poses from the ``[robots]`` table, in file order.

    Given poses are perturbed by ``robots.jitter`` when it is positive; random ones are uniform over
    the annulus (by area) with uniform headings. Both draw from the ``initial_poses`` stream.
    """
    rng = rngs["initial_poses"]
    if robots.initial_poses is not None:
        poses = np.array(robots.initial_poses, dtype=float)
        if robots.jitter > 0:
            poses += rng.normal(0.0, robots.jitter, poses.shape)
        return poses
    return _random_poses(robots.random, rng)


def _random_poses(r, rng: np.random.Generator, tries: int = 10_000) -> np.ndarray:
    """(N, 3) poses uniform (by area) over an annulus, ``min_separation`` apart, uniform headings."""
    poses: list[np.ndarray] = []
    for _ in range(tries):
        radius = np.sqrt(rng.uniform(r.radius_min**2, r.radius_max**2))
        angle, heading = rng.uniform(0.0, 2 * np.pi), rng.uniform(-np.pi, np.pi)
        xy = np.array(r.center) + radius * np.array([np.cos(angle), np.sin(angle)])
        if all(np.hypot(*(xy - q[:2])) >= r.min_separation for q in poses):
            poses.append(np.array([xy[0], xy[1], heading]))
            if len(poses) == r.count:
                return np.array(poses)
    raise ConfigError("robots.random.min_separation", f"cannot place {r.count} robots so far apart")


def build(robots: list, plant: str, period: float, period_key: str, poses: list[np.ndarray],
          command: str, rngs: list[dict], threads: int = 1, trace: bool = False):  # fmt: skip
    """The named plant holding R runs, run r's team at ``poses[r]``, taking the law's kind of
    command.

    Args:
        robots: each run's validated ``[robots]`` table (one robot model and team size for all).
        plant: ``ideal`` or ``mujoco``.
        period: control period [s]; period_key: the scenario key that set it.
        poses: each run's (N, 3) initial poses in the law's order.
        command: ``unicycle`` for (v, w) laws, ``velocity`` for planar-velocity laws (on wheeled
            robots these drive the front point, ``robots.front_point`` ahead of the axle).
        rngs: each run's seed tree (unused: these plants have no noise of their own yet).
        threads: the MuJoCo batch's threads.
        trace: MuJoCo's wheeled robots: keep every physics step's poses (``between`` in the
            observation), for the closest approach between samples.

    Raises:
        ConfigError: the robots cannot take the command, the scene does not compile, or the period
            is not a whole number of MJCF steps.
        ValueError: the runs differ in robot model or team size (one batch per model).
    """
    first = robots[0]
    if any((r.model, r.n) != (first.model, first.n) for r in robots):
        raise ValueError("a batch needs one robot model and team size")
    point = first.model == "point"
    if point and command == "unicycle":
        raise ConfigError("robots.model", "this law commands (v, w): needs wheels")
    if command == "velocity" and not point and any(r.front_point is None for r in robots):
        raise ConfigError("robots.front_point", "required to steer wheeled robots")
    state = np.stack([np.asarray(p, dtype=float) for p in poses])  # (R, N, 3)
    if plant == "ideal":
        sim = IdealIntegrator(state, period) if point else IdealUnicycle(state, period)
    else:
        model = scene(first.model, first.n, not point)
        substeps = period_ratio(period, model.opt.timestep, period_key)
        if point:
            sim = MujocoPoint(model, state, period, substeps, threads)
        else:
            sim = MujocoDiffDrive(model, state, period, substeps, threads, trace)
    if command == "velocity" and not point:
        sim = FrontPointDrive(sim, [r.front_point for r in robots])
    return sim
