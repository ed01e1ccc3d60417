"""Plants: the paper's ideal unicycle model (1), and differential-drive robots in MuJoCo.

Both take one command per robot per control period, (v_i, w_i), held constant over the period (a
digital controller), and return the same observation. The MuJoCo adapter is the only code that touches
MjData.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass

import mujoco
import numpy as np

from formation_mj.errors import DivergenceError


@dataclass(frozen=True)
class Observation:
    """State of the team at one control instant.

    Attributes:
        poses: (N, 3) x [m], y [m], theta [rad] of each wheel-axle midpoint.
        velocities: (N, 2) v [m/s] (forward speed of the axle midpoint), w [rad/s] (yaw rate).
    """

    poses: np.ndarray
    velocities: np.ndarray


@dataclass(frozen=True)
class PointObservation:
    """Controlled points of the team, for laws that command a planar velocity.

    Attributes:
        positions: (N, 2) x [m], y [m] of each controlled point.
        velocities: (N, 2) their velocity in the world frame [m/s].
        poses: (N, 3) axle-midpoint poses of wheeled robots (None for point robots).
    """

    positions: np.ndarray
    velocities: np.ndarray
    poses: np.ndarray | None = None


class _Kinematic(ABC):
    """What the paper's ideal models share: a command held over each period, integrated exactly.

    Subclasses move ``state`` in ``_move`` and say what they observe.
    """

    name = "ideal"
    max_acceleration = float("inf")  # a kinematic model changes velocity at once

    def __init__(self, state: np.ndarray, period: float) -> None:
        self.state = np.array(state, dtype=float)
        self.velocities = np.zeros((len(self.state), 2))
        self.period, self.time, self.physics_steps = period, 0.0, 0

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self.state)

    def observe(self) -> "Observation | PointObservation":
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
        _check_finite(self.state, self.physics_steps, self.time, "ideal")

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
        self._theta = unicycles.observe().poses[:, 2]
        self.name = unicycles.name
        self.max_acceleration = unicycles.max_acceleration

    def __getattr__(self, attr: str):
        return getattr(self.inner, attr)  # n, period, time, physics_steps, model ...

    def observe(self) -> PointObservation:
        """Front points, their velocities, and the underlying poses."""
        obs = self.inner.observe()
        self._theta = obs.poses[:, 2]  # actuate() follows observe() in every control period
        c, s = np.cos(self._theta), np.sin(self._theta)
        v, w = obs.velocities[:, 0], obs.velocities[:, 1]
        positions = obs.poses[:, :2] + self.ell * np.stack([c, s], 1)
        velocities = np.stack([v * c - self.ell * w * s, v * s + self.ell * w * c], 1)
        return PointObservation(positions, velocities, obs.poses)

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """(N, 2) front-point velocities [m/s] -> wheel or unicycle commands; returns ratios."""
        c, s = np.cos(self._theta), np.sin(self._theta)
        vw = np.stack([c * u[:, 0] + s * u[:, 1], (c * u[:, 1] - s * u[:, 0]) / self.ell], 1)
        return self.inner.actuate(vw)


def _check_finite(state: np.ndarray, step: int, time: float, plant: str) -> None:
    if not np.isfinite(state).all():
        bad = int(np.flatnonzero(~np.isfinite(state).reshape(len(state), -1).all(axis=1))[0])
        raise DivergenceError(
            f"{plant} plant diverged at step {step}, t = {time:.4f} s, robot R{bad + 1}: "
            "non-finite state"
        )


class IdealUnicycle(_Kinematic):
    """The kinematic model (1), integrated exactly for a command held over each period.

    For constant (v, w) over h the unicycle moves on an arc; the chord is
    v h sinc(w h / 2) along theta + w h / 2, exact for every w (no integration error).
    """

    observation = Observation  # poses (N, 3), velocities (v, w) (N, 2)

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


class MujocoTeam:
    """What every MuJoCo plant shares: stepping one control period and stopping on divergence.

    Subclasses set ``model``, ``data``, ``period``, ``substeps`` and ``_dof_robot`` (robot of each
    degree of freedom, -1 for none).
    """

    max_acceleration = float("inf")
    physics_steps = 0

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    def _robot_dofs(self, n: int) -> np.ndarray:
        """(nv,) robot index of each dof, from the root body of ``r{i}/chassis``.

        Also turns off MuJoCo's auto-reset: on a bad state MuJoCo would silently put the robots back
        at their initial pose and the clock at 0, hiding when and where the run diverged.
        """
        model = self.model
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        owner = np.full(model.nv, -1)
        for i in range(n):
            chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"r{i + 1}/chassis")
            owner[model.body_rootid[model.dof_bodyid] == model.body_rootid[chassis]] = i
        return owner

    def advance(self) -> None:
        """Step the physics through one control period; stop on a warning or a non-finite state."""
        before = self.data.warning.number.copy()
        start_qvel = self.data.qvel.copy()  # to name the culprit if the period blows up
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.physics_steps += self.substeps
        fresh = np.flatnonzero(self.data.warning.number > before)
        finite = np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()
        if fresh.size == 0 and finite:
            return
        if finite:
            kind = int(fresh[0])
            bad_dofs = self._warning_dofs(kind, int(self.data.warning.lastinfo[kind]))
            what = f"MuJoCo warning {mujoco.mjtWarning(kind).name}"
        else:
            # a NaN spreads to every body the constraint solver couples within one step, so name
            # the robot whose state was already bad, or else the fastest one, at the period's start
            bad = ~np.isfinite(start_qvel)
            bad_dofs = (
                np.flatnonzero(bad) if bad.any() else np.array([np.argmax(np.abs(start_qvel))])
            )
            what = "non-finite state"
        robots = sorted({int(self._dof_robot[k]) for k in bad_dofs if self._dof_robot[k] >= 0})
        who = ", ".join(f"R{i + 1}" for i in robots) or "unknown robot"
        raise DivergenceError(
            f"mujoco plant diverged at physics step {self.physics_steps}, "
            f"t = {self.time:.4f} s, {who}: {what}"
        )

    def _warning_dofs(self, kind: int, info: int) -> np.ndarray:
        """Dofs a warning's ``lastinfo`` points at: its meaning depends on the warning."""
        model, w = self.model, mujoco.mjtWarning
        if kind == w.mjWARN_BADQPOS and 0 <= info < model.nq:  # a qpos address
            joint = np.flatnonzero(model.jnt_qposadr <= info).max()
            return np.array([model.jnt_dofadr[joint]])
        if kind == w.mjWARN_BADCTRL and 0 <= info < model.nu:  # an actuator
            return np.array([model.jnt_dofadr[model.actuator_trnid[info, 0]]])
        if kind in (w.mjWARN_BADQVEL, w.mjWARN_BADQACC) and 0 <= info < model.nv:  # a dof
            return np.array([info])
        return np.array([], dtype=int)


class MujocoDiffDrive(MujocoTeam):
    """N differential-drive robots of a composed scene, driven through their wheel motors.

    (v, w) maps to wheel speeds w_R,L = (v +- w b / 2) / r. Where a wheel would exceed its motor's
    limit, both wheel speeds are scaled by the same factor: the robot keeps the commanded path
    curvature (and so the direction of its front point's velocity) and slows down, as a motor driver
    does. Wheel radius r, track b and limit come from the compiled model, not from constants.
    """

    name = "mujoco"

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
        # index arrays laid out for one fancy-indexing read per quantity
        self._xy = self._qpos[:, :2]
        self._quat = self._qpos[:, 3:7].T
        self._twist = self._qvel[:, [0, 1, 3, 4, 5]].T
        self._qpos_view, self._qvel_view = self.data.qpos, self.data.qvel  # views into MjData
        mujoco.mj_forward(model, self.data)
        self.max_acceleration = self._max_acceleration(model)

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

    def observe(self) -> Observation:
        """Poses and body velocities read from the free joints."""
        qw, qx, qy, qz = self._qpos_view[self._quat]  # (4, N)
        vx, vy, wx, wy, wz = self._qvel_view[self._twist]  # world linear, body angular
        poses = np.empty((self.n, 3))
        poses[:, :2] = self._qpos_view[self._xy]
        poses[:, 2] = theta = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        velocities = np.empty((self.n, 2))
        velocities[:, 0] = vx * np.cos(theta) + vy * np.sin(theta)
        # world yaw rate: third row of the body rotation applied to the body angular velocity
        velocities[:, 1] = (
            2 * (qx * qz - qw * qy) * wx
            + 2 * (qy * qz + qw * qx) * wy
            + (1 - 2 * (qx * qx + qy * qy)) * wz
        )
        return Observation(poses, velocities)

    def wheel_speeds(self, vw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) [left, right] wheel speeds [rad/s] after scaling, and (N,) demand/limit ratio."""
        v, w = vw[:, 0], vw[:, 1]
        half = 0.5 * self.track * w
        wheels = np.stack([v - half, v + half], 1) / self.wheel_radius
        ratio = np.abs(wheels).max(axis=1) / self.wheel_limit
        return wheels / np.maximum(ratio, 1.0)[:, None], ratio

    def actuate(self, vw: np.ndarray) -> np.ndarray:
        """Send (N, 2) commands [m/s, rad/s] to the wheel motors; returns (N,) demand/limit ratios."""
        wheels, ratio = self.wheel_speeds(vw)
        self.data.ctrl[self._ctrl] = wheels
        return ratio


class MujocoPoint(MujocoTeam):
    """N point robots (``mjcf/point.xml``): a puck on world-aligned slides x, y with velocity servos.

    The paper's p_i' = u_i in physics: u_i is the servos' command; the position is the placement
    of the robot's frame plus its slide displacements.
    """

    name = "mujoco"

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

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self._qpos)

    def observe(self) -> PointObservation:
        """Positions and world velocities of the pucks."""
        positions = self._origin + self.data.qpos[self._qpos]
        return PointObservation(positions, self.data.qvel[self._qvel].copy())

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """Send (N, 2) velocity commands [m/s]; returns (N,) largest component / servo limit."""
        self.data.ctrl[self._ctrl] = u
        return np.abs(u).max(axis=1) / self.limit
