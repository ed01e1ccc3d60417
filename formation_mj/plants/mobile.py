"""Mobile teams: the papers' ideal models (unicycle (1) of seed 001, single integrator (4) of seed
000) and differential-drive robots or pucks in MuJoCo, and the builder of either for a scenario.

Every plant takes one command per robot per control period, held constant over the period (a
digital controller), and returns the same observation; a MuJoCo plant here is the only code that
touches its MjData.
"""

from abc import ABC, abstractmethod

import mujoco
import numpy as np

from formation_mj.errors import ConfigError
from formation_mj.observations import PointObservation, PoseObservation
from formation_mj.plants.base import MujocoTeam, check_finite, period_ratio, planar_yaw, rows
from formation_mj.plants.scene import compile_scene, compose


class _Kinematic(ABC):
    """What the paper's ideal models share: a command held over each period, integrated exactly.

    Subclasses move ``state`` in ``_move`` and say what they observe.
    """

    name = "ideal"
    max_acceleration = float("inf")  # a kinematic model changes velocity at once
    max_speed = float("inf")  # and has no motor to limit its speed
    limited = False
    disturbances = None

    def __init__(self, state: np.ndarray, period: float) -> None:
        self.state = np.array(state, dtype=float)
        self.velocities = np.zeros((len(self.state), 2))
        self.period, self.time, self.physics_steps = period, 0.0, 0

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self.state)

    @property
    def timestep(self) -> float:
        """The model is integrated exactly over each period [s]."""
        return self.period

    def observe(self) -> "PoseObservation | PointObservation":
        """Current state and the commands being applied, as the subclass's observation."""
        return self.observation(self.state.copy(), self.velocities.copy())

    def actuate(self, command: np.ndarray) -> np.ndarray:
        """Hold (N, 2) commands over the next period; no limits: returns (N,) ones."""
        self.velocities = np.array(command, dtype=float)
        return np.ones(self.n)

    def advance(self) -> None:
        """Integrate one control period; stop on a non-finite state."""
        self._move(self.period)
        self.time += self.period
        self.physics_steps += 1
        check_finite(self.state, self.physics_steps, self.time, "ideal")

    @abstractmethod
    def _move(self, h: float) -> None:
        """Integrate the held command over h [s], in place."""


class IdealIntegrator(_Kinematic):
    """The single integrator p_i' = u_i (seed 000, eq. (4)): u [m/s] held over h moves u h."""

    observation = PointObservation  # positions (N, 2), velocities (N, 2)

    def __init__(self, positions: np.ndarray, period: float) -> None:
        super().__init__(np.asarray(positions, dtype=float)[:, :2], period)

    @property
    def positions(self) -> np.ndarray:
        """(N, 2) positions [m]."""
        return self.state

    def _move(self, h: float) -> None:
        self.state += self.velocities * h


class FrontPointDrive:
    """A planar-velocity law on unicycles through their front points (seed 001, eqs. (2)-(3)).

    The controlled point is l ahead of the axle; its velocity u maps to (v, w) = A(theta)^-1 u,
    A = [[cos, -l sin], [sin, l cos]], which is never singular (det A = l).
    """

    def __init__(self, unicycles: "IdealUnicycle | MujocoDiffDrive", front_point: float) -> None:
        self.inner, self.ell = unicycles, front_point
        theta = unicycles.observe().poses[:, 2]
        self._heading = np.cos(theta), np.sin(theta)
        self.name = unicycles.name
        self.max_acceleration = unicycles.max_acceleration
        self.max_speed = unicycles.max_speed  # of the axle (the front point adds l |w| turning)

    def __getattr__(self, attr: str):
        return getattr(self.inner, attr)  # n, period, time, physics_steps, model ...

    def observe(self) -> PointObservation:
        """Front points, their velocities, and the underlying poses."""
        obs = self.inner.observe()
        theta = obs.poses[:, 2]
        self._heading = c, s = np.cos(theta), np.sin(theta)  # actuate() follows observe()
        v, lw = obs.velocities[:, 0], self.ell * obs.velocities[:, 1]
        positions, velocities = np.empty((len(theta), 2)), np.empty((len(theta), 2))
        positions[:, 0] = obs.poses[:, 0] + self.ell * c
        positions[:, 1] = obs.poses[:, 1] + self.ell * s
        velocities[:, 0], velocities[:, 1] = v * c - lw * s, v * s + lw * c
        return PointObservation(positions, velocities, obs.poses)

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """(N, 2) front-point velocities [m/s] -> wheel or unicycle commands; returns ratios."""
        c, s = self._heading
        vw = np.empty(u.shape)
        vw[:, 0], vw[:, 1] = c * u[:, 0] + s * u[:, 1], (c * u[:, 1] - s * u[:, 0]) / self.ell
        return self.inner.actuate(vw)


class IdealUnicycle(_Kinematic):
    """The kinematic model (1), integrated exactly for a command held over each period.

    For constant (v, w) over h the unicycle moves on an arc; the chord is
    v h sinc(w h / 2) along theta + w h / 2, exact for every w (no integration error).
    """

    observation = PoseObservation  # poses (N, 3), velocities (v, w) (N, 2)

    @property
    def poses(self) -> np.ndarray:
        """(N, 3) poses x [m], y [m], theta [rad]."""
        return self.state

    def _move(self, h: float) -> None:
        v, w = self.velocities[:, 0], self.velocities[:, 1]
        half = self.state[:, 2] + 0.5 * w * h
        chord = v * h * np.sinc(w * h / (2 * np.pi))  # np.sinc(x) = sin(pi x) / (pi x)
        self.state[:, 0] += chord * np.cos(half)
        self.state[:, 1] += chord * np.sin(half)
        self.state[:, 2] += w * h


class MujocoDiffDrive(MujocoTeam):
    """N differential-drive robots of a composed scene, driven through their wheel motors.

    (v, w) maps to wheel speeds w_R,L = (v +- w b / 2) / r. Where a wheel would exceed its motor's
    limit, both wheel speeds are scaled by the same factor: the robot keeps the commanded path
    curvature (and so the direction of its front point's velocity) and slows down, as a motor driver
    does. Wheel radius r, track b and limit come from the compiled model, not from constants.
    """

    def __init__(self, model: mujoco.MjModel, n: int, period: float, substeps: int) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        self.period, self.substeps = period, substeps
        self.physics_steps = 0
        ids = mujoco.mjtObj
        self._qpos = np.zeros((n, 7), dtype=int)
        self._qvel = np.zeros((n, 6), dtype=int)
        self._ctrl = np.zeros((n, 2), dtype=int)  # left, right
        self._dof_robot = self._robot_dofs(n)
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
        # views into MjData, made once: x y z qw qx qy qz and world vx vy vz, body wx wy wz
        self._pose, self._twist = rows(self.data.qpos, self._qpos), rows(self.data.qvel, self._qvel)
        self._wheels = rows(self.data.ctrl, self._ctrl)
        mujoco.mj_forward(model, self.data)
        self.max_acceleration = self._max_acceleration(model)
        self.max_speed = self.wheel_radius * self.wheel_limit  # both wheels at their limit

    def _max_acceleration(self, model: mujoco.MjModel) -> float:
        """Largest straight-line acceleration the motors give robot 1 [m/s^2].

        2 tau_max / (r M_eff), M_eff = robot mass + sum over wheels of (wheel inertia about its axle
        + rotor armature) / r^2, read from the joint-space mass matrix.
        """
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, self.data, full)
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
        """Number of robots."""
        return len(self._qpos)

    def observe(self) -> PoseObservation:
        """Poses and body velocities read from the free joints."""
        q, v = self._pose, self._twist
        qw, qx, qy, qz = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
        poses = np.empty((self.n, 3))
        poses[:, :2] = q[:, :2]
        poses[:, 2] = theta = planar_yaw(q)
        velocities = np.empty((self.n, 2))
        velocities[:, 0] = v[:, 0] * np.cos(theta) + v[:, 1] * np.sin(theta)
        # world yaw rate: third row of the body rotation applied to the body angular velocity
        velocities[:, 1] = (
            2 * (qx * qz - qw * qy) * v[:, 3]
            + 2 * (qy * qz + qw * qx) * v[:, 4]
            + (1 - 2 * (qx * qx + qy * qy)) * v[:, 5]
        )
        return PoseObservation(poses, velocities)

    def wheel_speeds(self, vw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) [left, right] wheel speeds [rad/s] after scaling, and (N,) demand/limit ratio."""
        half = 0.5 * self.track * vw[:, 1]
        wheels = np.empty(vw.shape)  # [left, right] = (v -+ w b / 2) / r
        wheels[:, 0], wheels[:, 1] = vw[:, 0] - half, vw[:, 0] + half
        wheels /= self.wheel_radius
        ratio = np.maximum(np.abs(wheels[:, 0]), np.abs(wheels[:, 1])) / self.wheel_limit
        return wheels / np.maximum(ratio, 1.0)[:, None], ratio

    def actuate(self, vw: np.ndarray) -> np.ndarray:
        """Send (N, 2) commands [m/s, rad/s] to the wheel motors; returns (N,) demand/limit ratios."""
        self._wheels[:], ratio = self.wheel_speeds(vw)
        return ratio


class MujocoPoint(MujocoTeam):
    """N point robots (``mjcf/point.xml``): a puck on world-aligned slides x, y with velocity servos.

    The paper's p_i' = u_i in physics: u_i is the servos' command; the position is the placement
    of the robot's frame plus its slide displacements.
    """

    def __init__(self, model: mujoco.MjModel, n: int, period: float, substeps: int) -> None:
        self.model, self.data = model, mujoco.MjData(model)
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
        chassis = [mujoco.mj_name2id(model, ids.mjOBJ_BODY, f"r{i + 1}/chassis") for i in range(n)]
        mujoco.mj_forward(model, self.data)
        self._origin = self.data.xpos[chassis, :2].copy()  # where each frame was placed
        self._dof_robot = self._robot_dofs(n)
        self.limit = float(model.actuator_ctrlrange[self._ctrl[0, 0], 1])
        self.max_speed = self.limit * np.sqrt(2)  # both slide servos at their limit
        # views into MjData, made once
        self._slides = rows(self.data.qpos, self._qpos)
        self._rates = rows(self.data.qvel, self._qvel)
        self._servos = rows(self.data.ctrl, self._ctrl)

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self._qpos)

    def observe(self) -> PointObservation:
        """Positions and world velocities of the pucks."""
        return PointObservation(self._origin + self._slides, self._rates.copy())

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """Send (N, 2) velocity commands [m/s]; returns (N,) largest component / servo limit."""
        self._servos[:] = u
        return np.maximum(np.abs(u[:, 0]), np.abs(u[:, 1])) / self.limit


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


def build(robots, plant: str, period: float, period_key: str, poses: np.ndarray, command: str,
          rngs: dict[str, np.random.Generator]):  # fmt: skip
    """The named plant with the team at ``poses``, taking the law's kind of command.

    Args:
        robots: the validated ``[robots]`` table.
        plant: ``ideal`` or ``mujoco``.
        period: control period [s]; period_key: the scenario key that set it.
        poses: (N, 3) initial poses in the law's order.
        command: ``unicycle`` for (v, w) laws, ``velocity`` for planar-velocity laws (on wheeled
            robots these drive the front point, ``robots.front_point`` ahead of the axle).
        rngs: the seed tree (unused: these plants have no noise of their own yet).

    Raises:
        ConfigError: the robots cannot take the command, the scene does not compile, or the period
            is not a whole number of MJCF steps.
    """
    point = robots.model == "point"
    if point and command == "unicycle":
        raise ConfigError("robots.model", "this law commands (v, w): needs wheels")
    if command == "velocity" and not point and robots.front_point is None:
        raise ConfigError("robots.front_point", "required to steer wheeled robots")
    if plant == "ideal":
        sim = IdealIntegrator(poses, period) if point else IdealUnicycle(poses, period)
    else:
        try:
            model = compile_scene(compose(robots.model, poses, freejoint=not point))
        except ValueError as exc:  # MuJoCo's compiler and dm_control's parser raise ValueError
            first = str(exc).strip().splitlines()[0]
            raise ConfigError("robots.model", f"cannot build the scene: {first}") from None
        substeps = period_ratio(period, model.opt.timestep, period_key)
        sim = (MujocoPoint if point else MujocoDiffDrive)(model, robots.n, period, substeps)
    if command == "velocity" and not point:
        sim = FrontPointDrive(sim, robots.front_point)
    return sim
