"""Arm teams (seed 004): the rigid-body model (1b) and MuJoCo arms, and the builder of either.

Both plants take one joint-torque vector u_i per robot per control period, held constant over the
period (a digital controller), add the robot's constant joint disturbance mu_i, and return the same
:class:`ArmObservation`. The model is (1b) of the paper,

    H_i(q_i) ddq_i + C_i(q_i, dq_i) dq_i + g_i(q_i) = u_i + mu_i,

with task coordinates x_i = h_i(q_i) of (1a): the paper's (x, y) are the world (x, z) of site
``r{i}/end_effector`` relative to body ``r{i}/chassis`` (the shoulder), see the headers of
``mjcf/arm2.xml`` and ``mjcf/arm3.xml``. A team may mix arms of different dof n_i, so joint
quantities are tuples of per-robot arrays, task quantities (N, 2) arrays.

- :class:`IdealArms` integrates (1b) with the arm's compiled dynamics (``formation_mj.chain``, the
  structure Pinocchio reads from the arm's MJCF file, :class:`ArmModel`) by
  classical RK4: the oracle.
- :class:`MujocoArms` drives the arms of a scene composed by :func:`formation_mj.plants.scene.compose`
  (``freejoint=False``) through their torque motors, and writes mu_i into ``qfrc_applied``.

A continuous-time law (no hold) is integrated with either plant through :meth:`dynamics` (robot
i's sensing and forward dynamics at any state) and :meth:`place` (robot i's state afterwards): the
plant supplies the physics, the law's own loop integrates.

Units: angles [rad], rates [rad/s], accelerations [rad/s^2], torques [N m], positions [m],
velocities [m/s], times [s].
"""

from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from formation_mj import chain
from formation_mj.chain import Chain
from formation_mj.dynamics import ArmModel, arm_model
from formation_mj.errors import ConfigError, DivergenceError
from formation_mj.observations import ArmObservation
from formation_mj.plants import capi
from formation_mj.plants.base import (
    MujocoTeam,
    check_state,
    listen_to_mujoco,
    mujoco_says,
    period_ratio,
)
from formation_mj.plants.scene import compile_scene, compose
from formation_mj.resources import mjcf_path

Joints = Sequence[np.ndarray] | Sequence[Sequence[float]]


class ArmDynamics(NamedTuple):
    """Robot i of a plant as a continuous-time system, for a law integrated with it (compiled).

    Attributes:
        q, dq: (n,) its joint angles [rad] and rates [rad/s] now.
        mu: (n,) its constant disturbance [N m], added to the torque in (1b).
        chain: its kinematics (1a) and dynamics (1b) (``formation_mj.chain``, Pinocchio's
            structure).
    """

    q: np.ndarray
    dq: np.ndarray
    mu: np.ndarray
    chain: Chain


def _per_robot(values: Joints | None, dofs: Sequence[int], what: str) -> list[np.ndarray]:
    """N arrays (n_i,) of floats from ``values`` (None: zeros), checking every length."""
    if values is None:
        return [np.zeros(n) for n in dofs]
    if len(values) != len(dofs):
        raise ValueError(f"{what}: {len(values)} entries for {len(dofs)} robots")
    out = []
    for i, (v, n) in enumerate(zip(values, dofs, strict=True)):
        v = np.array(v, dtype=float).reshape(-1)
        if v.shape != (n,):
            raise ValueError(f"{what}: robot R{i + 1} has {n} joints, got {v.size} values")
        out.append(v)
    return out


def compose_arms(
    models: str | Sequence[str], bases: np.ndarray | None = None, arena: str = "arena"
) -> mujoco.MjModel:
    """Compiled scene of arms on the arena, for :class:`MujocoArms`.

    Args:
        arena: arena file stem under ``mjcf/`` (``arena_arms``: the fine step of digital arm
            controllers).
        models: arm file stem (``"arm2"``, ``"arm3"``) for all robots, or one per robot; with a
            single stem, ``bases`` fixes N.
        bases: (N, 2) x [m], y [m] of each arm's attachment frame on the floor (its shoulder is
            the chassis origin, 3.5 m above); None puts every base at the origin (the arms never
            touch: their geoms do not collide).

    Returns:
        The compiled model, arm i namespaced ``r{i+1}``.
    """
    if bases is None:
        if isinstance(models, str):
            raise ValueError("one arm model for all robots needs the bases to fix N")
        bases = np.zeros((len(models), 2))
    bases = np.asarray(bases, dtype=float)
    if bases.ndim != 2 or bases.shape[1] != 2:
        raise ValueError(f"bases must have shape (N, 2), got {bases.shape}")
    poses = np.column_stack([bases, np.zeros(len(bases))])
    return compile_scene(compose(models, poses, arena=arena, freejoint=False))


class IdealArms:
    """The paper's rigid-arm model (1b), integrated by classical RK4: the oracle plant.

    Each control period is ``substeps`` RK4 steps of h = period / substeps of the first-order
    system (q, dq)' = (dq, H^-1 (u + mu - C dq - g)), with the torque u held and mu constant;
    the dynamics is compiled from the structure Pinocchio reads from the arm's own MJCF file
    (:attr:`ArmModel.chain`, checked against Pinocchio's forward dynamics in
    tests/test_chain.py). RK4's global error is O(h^4); there is no friction,
    damping or motor model, exactly as (1b).

    Attributes:
        arms: N ArmModel, one per robot (robots of one kind share an instance).
        dofs: (N,) tuple of joint counts n_i.
        period: control period [s].
        substeps: RK4 steps per control period.
        time: simulated time [s].
        physics_steps: RK4 steps taken.
    """

    name = "ideal"
    max_acceleration = float("inf")  # torques are unlimited (the paper has no bound)
    max_speed = float("inf")
    limited = False

    def __init__(
        self,
        models: Sequence[str | ArmModel],
        q0: Joints,
        dq0: Joints | None,
        period: float,
        substeps: int = 1,
        disturbance: Joints | None = None,
    ) -> None:
        """Place the team at its initial state.

        Args:
            models: one arm per robot: a file stem (``"arm2"``, ``"arm3"``) or an ArmModel.
            q0: N arrays (n_i,) of initial joint angles [rad].
            dq0: N arrays (n_i,) of initial joint rates [rad/s]; None for rest.
            period: control period [s].
            substeps: RK4 steps per control period (>= 1).
            disturbance: N arrays (n_i,) of constant joint disturbances mu_i [N m] of (1b);
                None for none.
        """
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self.arms = tuple(m if isinstance(m, ArmModel) else arm_model(m) for m in models)
        self.dofs = tuple(arm.n for arm in self.arms)
        self.q = _per_robot(q0, self.dofs, "q0")
        self.dq = _per_robot(dq0, self.dofs, "dq0")
        self.torque = _per_robot(None, self.dofs, "u")
        self.disturbances = _per_robot(disturbance, self.dofs, "disturbance")
        self.period, self.substeps = period, int(substeps)
        self.time, self.physics_steps = 0.0, 0

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self.arms)

    def set_disturbance(self, mu: Joints | None) -> None:
        """Set the constant joint disturbances mu_i of (1b).

        Args:
            mu: N arrays (n_i,) [N m]; None for none.
        """
        self.disturbances = _per_robot(mu, self.dofs, "disturbance")

    def observe(self) -> ArmObservation:
        """Joint state and the task kinematics x = h(q) (1a), dx = J(q) dq."""
        x = np.array([arm.end_effector(q) for arm, q in zip(self.arms, self.q, strict=True)])
        dx = np.array(
            [arm.jacobian(q) @ dq for arm, q, dq in zip(self.arms, self.q, self.dq, strict=True)]
        )
        return ArmObservation(
            tuple(q.copy() for q in self.q), tuple(dq.copy() for dq in self.dq), x, dx
        )

    def actuate(self, command: Joints) -> np.ndarray:
        """Hold joint torques over the next period.

        Args:
            command: N arrays (n_i,) of joint torques u_i [N m].

        Returns:
            (N,) demand ratios: ones (the torques are unlimited).
        """
        self.torque = _per_robot(command, self.dofs, "torques")
        return np.ones(self.n)

    def sense(self, i: int, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End effector x = h(q) and dx = J(q) dq of robot i at (q, dq), (1a) (compiled)."""
        c = self.arms[i].chain
        return chain.end_effector(c.S, c.links, c.base, q), chain.jacobian(c.S, c.links, q) @ dq

    @property
    def timestep(self) -> float:
        """The RK4 step [s]."""
        return self.period / self.substeps

    def dynamics(self, i: int) -> ArmDynamics:
        """Robot i as a continuous-time system: (1b) of its chain (Pinocchio's structure)."""
        return ArmDynamics(
            self.q[i].copy(), self.dq[i].copy(), self.disturbances[i].copy(), self.arms[i].chain
        )

    def stepper(self, i: int) -> "IdealArm":
        """Robot i as a digital controller's plant: (1b) by RK4 over each period, torque held."""
        return IdealArm(self.arms[i], self.q[i], self.dq[i], self.disturbances[i], i)

    def place(self, i: int, q: np.ndarray, dq: np.ndarray, span: tuple[float, float],
              evaluations: int) -> None:  # fmt: skip
        """Robot i at (q, dq) after a continuous integration over ``span`` [s] that evaluated its
        dynamics ``evaluations`` times (or a stepper's run of that many steps)."""
        self.q[i], self.dq[i] = q.copy(), dq.copy()
        self.physics_steps += evaluations

    def advance(self) -> None:
        """Integrate one control period; stop on a non-finite state, naming the robot."""
        h = self.period / self.substeps
        for i, arm in enumerate(self.arms):
            tau = self.torque[i] + self.disturbances[i]  # right-hand side u + mu of (1b)
            q, dq = self.q[i], self.dq[i]
            for _ in range(self.substeps):
                q, dq = chain.rk4_step(arm.chain, q, dq, tau, h)
            self.q[i], self.dq[i] = q, dq
        self.physics_steps += self.substeps
        self.time += self.period
        for i, (q, dq) in enumerate(zip(self.q, self.dq, strict=True)):
            if not (np.isfinite(q).all() and np.isfinite(dq).all()):
                raise DivergenceError(
                    f"ideal plant diverged at RK4 step {self.physics_steps}, "
                    f"t = {self.time:.4f} s, robot R{i + 1}: non-finite state"
                )


class MujocoArms(MujocoTeam):
    """N arms of a composed scene, driven by their torque motors ``r{i}/motor{k}``.

    Each control period is ``substeps`` MuJoCo steps (the arena's timestep and integrator) with
    ``ctrl`` held; mu_i sits in ``qfrc_applied`` of the robot's dofs, a generalised joint force
    like u_i, so the simulated model is (1b). Joints ``r{i}/joint1``, ``r{i}/joint2``, ... are read
    in order. The motors have no ctrl or force limit: the demand ratio is one.

    MuJoCo's automatic reset on a bad state is turned off on ``model`` (``mjDSBL_AUTORESET``), so a
    divergence keeps its time and state for the error message instead of jumping back to t = 0.

    Attributes:
        model, data: the MuJoCo model and its data (the only MjData user for arms).
        dofs: (N,) tuple of joint counts n_i.
        period: control period [s].
        substeps: physics steps per control period.
    """

    limited = False  # the motors have no ctrl or force limit

    def __init__(
        self,
        model: mujoco.MjModel,
        n: int,
        period: float,
        substeps: int,
        q0: Joints | None = None,
        dq0: Joints | None = None,
        disturbance: Joints | None = None,
        arm_files: Sequence[str] | None = None,
    ) -> None:
        """Resolve names once and place the team at its initial state.

        Args:
            model: compiled scene, e.g. from :func:`compose_arms`; its option flags are changed
                (auto-reset off).
            n: number of arms ``r1`` .. ``rN``.
            period: control period [s], ``substeps`` times ``model.opt.timestep``.
            substeps: physics steps per control period.
            q0: N arrays (n_i,) of initial joint angles [rad]; None for the model's qpos0 (zeros).
            dq0: N arrays (n_i,) of initial joint rates [rad/s]; None for rest.
            disturbance: N arrays (n_i,) of constant joint disturbances mu_i [N m]; None for none.
            arm_files: the MJCF file stem of each arm, for :meth:`stepper`.
        """
        self.arm_files = None if arm_files is None else tuple(arm_files)
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.model, self.data = model, mujoco.MjData(model)
        self.period, self.substeps = period, int(substeps)
        self.physics_steps = 0
        obj = mujoco.mjtObj
        joints, motors, chassis, sites = [], [], [], []
        for i in range(n):
            p = f"r{i + 1}/"
            chassis.append(mujoco.mj_name2id(model, obj.mjOBJ_BODY, p + "chassis"))
            sites.append(mujoco.mj_name2id(model, obj.mjOBJ_SITE, p + "end_effector"))
            if min(chassis[-1], sites[-1]) < 0:
                raise ValueError(f"robot {p} has no body 'chassis' or site 'end_effector'")
            ids = []
            while (j := mujoco.mj_name2id(model, obj.mjOBJ_JOINT, f"{p}joint{len(ids) + 1}")) >= 0:
                ids.append(j)
            if not ids or any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in ids):
                raise ValueError(f"robot {p} has no hinge joints {p}joint1, {p}joint2, ...")
            joints.append(ids)
            motors.append(
                [
                    mujoco.mj_name2id(model, obj.mjOBJ_ACTUATOR, f"{p}motor{k + 1}")
                    for k in range(len(ids))
                ]
            )
            if min(motors[-1]) < 0 or any(
                model.actuator_trnid[a, 0] != j for a, j in zip(motors[-1], ids, strict=True)
            ):
                raise ValueError(f"robot {p} needs motor{{k}} on joint{{k}} for every joint")
        self.dofs = tuple(len(ids) for ids in joints)
        flat = np.concatenate(joints)
        self._qpos = model.jnt_qposadr[flat]  # (sum n_i,) all joints, robot by robot
        self._qvel = model.jnt_dofadr[flat]
        self._ctrl = np.concatenate(motors)
        self._split = np.cumsum(self.dofs)[:-1]  # flat -> per robot
        self._robot_of_joint = np.repeat(np.arange(n), self.dofs)
        self._joint_ids, self._chassis, self._site = flat, np.array(chassis), np.array(sites)
        self._dof_robot = self._robot_dofs(n)
        # MujocoTeam.advance reads warning.lastinfo as a dof index; MuJoCo gives a qpos address
        # (BADQPOS), a dof (BADQVEL, BADQACC) or an actuator (BADCTRL). For these arms the three
        # coincide, which is checked here so that the robot named in a divergence is right.
        if not (
            np.array_equal(self._qpos, self._qvel)
            and np.array_equal(self._ctrl, self._qvel)
            and model.nq == model.nv == model.nu == self._qvel.size
        ):
            raise ValueError("the scene must hold only the arms' hinges and motors, in order")
        self.set_state(q0, dq0)
        self.set_disturbance(disturbance)

    @property
    def n(self) -> int:
        """Number of robots."""
        return len(self.dofs)

    def set_state(self, q: Joints | None, dq: Joints | None = None) -> None:
        """Place the arms at joint angles q [rad] and rates dq [rad/s] (None: zeros)."""
        self.data.qpos[self._qpos] = np.concatenate(_per_robot(q, self.dofs, "q0"))
        self.data.qvel[self._qvel] = np.concatenate(_per_robot(dq, self.dofs, "dq0"))
        mujoco.mj_forward(self.model, self.data)

    @property
    def disturbances(self) -> list[np.ndarray]:
        """The true mu_i of (1b), as applied."""
        return np.split(self.data.qfrc_applied[self._qvel].copy(), self._split)

    def set_disturbance(self, mu: Joints | None) -> None:
        """Set the constant joint disturbances mu_i of (1b) as applied joint forces.

        Args:
            mu: N arrays (n_i,) [N m]; None for none.
        """
        self.data.qfrc_applied[self._qvel] = np.concatenate(
            _per_robot(mu, self.dofs, "disturbance")
        )

    def observe(self) -> ArmObservation:
        """Joint state, and the end effectors from MuJoCo's kinematics at the current qpos.

        After ``mj_step`` the positions in MjData belong to the state before the last step, so
        the kinematics is recomputed first (``mj_kinematics``, state unchanged).
        """
        mujoco.mj_kinematics(self.model, self.data)
        q = tuple(np.split(self.data.qpos[self._qpos], self._split))
        dq = tuple(np.split(self.data.qvel[self._qvel], self._split))
        ends = [self._end_effector(i, dq[i]) for i in range(self.n)]
        return ArmObservation(q, dq, np.array([x for x, _ in ends]), np.array([v for _, v in ends]))

    def _slices(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """qpos addresses, dof addresses and actuators of robot i."""
        mask = self._robot_of_joint == i
        return self._qpos[mask], self._qvel[mask], self._ctrl[mask]

    def sense(self, i: int, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End effector of robot i at (q, dq) from MuJoCo's kinematics of the scene."""
        qa, va, _ = self._slices(i)
        self.data.qpos[qa], self.data.qvel[va] = q, dq
        mujoco.mj_kinematics(self.model, self.data)
        return self._end_effector(i, dq)

    def stepper(self, i: int) -> "MujocoArm":
        """Robot i alone in MuJoCo's compilation of its own MJCF file (``arm_files``), at its
        state and disturbance in the scene: the arms do not interact, and a model of its own
        keeps its own period."""
        if self.arm_files is None:
            raise ValueError("a stepper needs the arms' MJCF files (arm_files)")
        qa, va, _ = self._slices(i)
        return MujocoArm(
            self.arm_files[i], self.data.qpos[qa], self.data.qvel[va],
            self.data.qfrc_applied[va], i,
        )  # fmt: skip

    def place(self, i: int, q: np.ndarray, dq: np.ndarray, span: tuple[float, float],
              steps: int) -> None:  # fmt: skip
        """Robot i at (q, dq) in the scene after its stepper ran over ``span`` [s] in ``steps``
        MuJoCo steps."""
        qa, va, _ = self._slices(i)
        self.data.qpos[qa], self.data.qvel[va] = q, dq
        self.data.time = span[1]
        mujoco.mj_forward(self.model, self.data)
        self.physics_steps += steps

    def _end_effector(self, i: int, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x, dx of robot i from MuJoCo's kinematics (computed), joint rates dq."""
        joints = self._joint_ids[self._robot_of_joint == i]
        return _task_state(self.data, self._chassis[i], self._site[i], joints, dq)

    def actuate(self, command: Joints) -> np.ndarray:
        """Send joint torques to the motors for the next period.

        Args:
            command: N arrays (n_i,) of joint torques u_i [N m].

        Returns:
            (N,) demand ratios: ones (the motors are unlimited).
        """
        self.data.ctrl[self._ctrl] = np.concatenate(_per_robot(command, self.dofs, "torques"))
        return np.ones(self.n)


class IdealViews(NamedTuple):
    """What a compiled loop steps of an ideal arm: its state (q, dq, written in place), its
    disturbance mu and the chain's constants (:class:`formation_mj.chain.Chain`)."""

    q: np.ndarray
    dq: np.ndarray
    mu: np.ndarray
    chain: Chain


class MujocoViews(NamedTuple):
    """What a compiled loop steps of a MuJoCo arm: the ``mjModel*`` and ``mjData*`` as integers,
    the (1,) view of ``opt.timestep`` (:func:`capi.timestep`), and views into MjData: qpos, qvel,
    qacc, ctrl, the end-effector site's position, the hinges' anchors and axes (n, 3), and the
    chassis frame (world -> task rows (2, 3), origin (3,))."""

    model: int
    data: int
    timestep: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    ctrl: np.ndarray
    tip: np.ndarray
    anchors: np.ndarray
    axes: np.ndarray
    rows: np.ndarray
    origin: np.ndarray


class _Stepper:
    """One arm stepped by a compiled digital controller (``views()``); the loop hands control back
    at every sample, where :meth:`check` looks at the state the steps made."""

    def __init__(self, robot: int) -> None:
        self.robot, self._checked_at = robot, 0.0

    def check(self, t: float, beyond: bool = False) -> None:
        """Raise when the state (or MuJoCo) went bad since the last check, naming the robot and
        the window; ``t`` [s] is the time reached, ``beyond`` says that the compiled loop stopped
        there at a value beyond MuJoCo's limit (1e10)."""
        problem = self._problem() or beyond * "a joint angle, rate or acceleration beyond 1e10"
        if problem:
            raise DivergenceError(
                f"{self.plant} plant diverged in [{self._checked_at:.6f}, {t:.6f}] s, "
                f"robot R{self.robot + 1}: {problem}"
            )
        self._checked_at = t


class IdealArm(_Stepper):
    """(1b) of one arm by classical RK4 over each period (``chain.rk4_step``: Pinocchio's
    structure, compiled), the torque held and mu added."""

    plant = "ideal"

    def __init__(self, arm: ArmModel, q: np.ndarray, dq: np.ndarray, mu: np.ndarray,
                 robot: int) -> None:  # fmt: skip
        super().__init__(robot)
        self.arm = arm
        self._views = IdealViews(q.copy(), dq.copy(), mu.copy(), arm.chain)

    def views(self) -> IdealViews:
        """The arrays a compiled loop steps (its state changes in place)."""
        return self._views

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """q [rad], dq [rad/s] now."""
        return self._views.q.copy(), self._views.dq.copy()

    def _problem(self) -> str:
        ok = np.isfinite(self._views.q).all() and np.isfinite(self._views.dq).all()
        return "" if ok else "non-finite state"


class MujocoArm(_Stepper):
    """One arm in its own MuJoCo model, stepped in MuJoCo's loop with the period as timestep.

    Each period is MuJoCo's split step, called from compiled code (:mod:`capi`): ``mj_step1``
    (positions and velocities at the current state, so the end-effector site is current), the
    controller's torque into ``ctrl``, ``opt.timestep = h``, ``mj_step2`` (semi-implicit Euler, the
    integrator of the arm files; the split step needs it). mu_i sits in ``qfrc_applied``. The
    task velocity dx = sum_k dq_k axis_k x (p_ee - anchor_k) is the site's true Jacobian times dq:
    a measurement, never used for control.
    """

    plant = "mujoco"

    def __init__(self, name: str, q: np.ndarray, dq: np.ndarray, mu: np.ndarray,
                 robot: int) -> None:  # fmt: skip
        super().__init__(robot)
        model = mujoco.MjModel.from_xml_path(str(mjcf_path(name)))
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        if model.nq != model.nv or model.nv != model.nu or model.njnt != model.nv:
            raise ValueError(f"{name}: expected hinges with one motor each")
        if model.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
            raise ValueError(f"{name}: the split step mj_step1/mj_step2 needs the Euler integrator")
        listen_to_mujoco()
        self.model, self.data = model, mujoco.MjData(model)
        d = self.data
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, dq, mu
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chassis")
        mujoco.mj_kinematics(model, d)
        self._views = MujocoViews(
            model._address, d._address, capi.timestep(model), d.qpos, d.qvel, d.qacc, d.ctrl,
            d.site_xpos[site], d.xanchor, d.xaxis,
            d.xmat[base].reshape(3, 3).T[[0, 2]].copy(), d.xpos[base].copy(),
        )  # fmt: skip

    def views(self) -> MujocoViews:
        """The pointers and views a compiled loop steps (they alias this arm's MjData)."""
        return self._views

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """q [rad], dq [rad/s] now."""
        return self.data.qpos.copy(), self.data.qvel.copy()

    def _problem(self) -> str:
        check_state(self.model, self.data)  # MuJoCo checks a state before it integrates, not after
        fresh = np.flatnonzero(self.data.warning.number)
        if fresh.size:
            said = mujoco_says(int(fresh[0]))
            return f"MuJoCo warning {mujoco.mjtWarning(int(fresh[0])).name}" + f" ({said})" * bool(
                said
            )
        ok = np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()
        return "" if ok else "non-finite state"


def _task_state(
    data: mujoco.MjData, base: int, site: int, joints: np.ndarray | slice, dq: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The end effector in the paper's (x, y) from MuJoCo's computed kinematics: x = h(q) and
    dx = sum_k dq_k axis_k x (p_ee - anchor_k) over the arm's hinges ``joints``, both in the frame
    of body ``base`` (the chassis), whose (x, z) are the paper's (x, y)."""
    rot = data.xmat[base].reshape(3, 3)  # chassis-to-world
    tip = data.site_xpos[site]
    vel = (dq[:, None] * np.cross(data.xaxis[joints], tip - data.xanchor[joints])).sum(axis=0)
    return (rot.T @ (tip - data.xpos[base]))[[0, 2]], (rot.T @ vel)[[0, 2]]


def initial_state(robots, rngs: dict[str, np.random.Generator]):
    """(q, dq): N rows of initial joint angles [rad] and rates [rad/s] (rest where not given),
    the angles moved by draws uniform in [-initial_q_spread, initial_q_spread] from the
    ``initial_poses`` stream where the spread is positive."""
    q = robots.initial_q
    if robots.initial_q_spread > 0:
        rng, spread = rngs["initial_poses"], robots.initial_q_spread
        q = [tuple(np.add(row, rng.uniform(-spread, spread, len(row))).tolist()) for row in q]
    dq = robots.initial_dq if robots.initial_dq is not None else [[0.0] * len(row) for row in q]
    return q, dq


def at_start(robots, state):
    """``robots`` with ``initial_q`` where the arms start (the drawn spread applied), so that a law
    built from it (seed 004's redundancy target) sees the start the plant has."""
    if robots.initial_q_spread == 0:
        return robots
    return robots.model_copy(
        update={"initial_q": tuple(map(tuple, state[0])), "initial_q_spread": 0.0}
    )


def draw_disturbances(robots, rng: np.random.Generator) -> list[np.ndarray]:
    """Constant joint disturbances mu_i of (1b), elements uniform in [-bound, bound] [N m]."""
    bound = robots.disturbance_bound
    return [rng.uniform(-bound, bound, len(q)) for q in robots.initial_q]


def build(robots, plant: str, period: float, period_key: str, state, command: str,
          rngs: dict[str, np.random.Generator]):  # fmt: skip
    """The arm team at its initial joint ``state`` (q, dq), with disturbances drawn from the
    ``disturbances`` stream.

    Args:
        robots: the validated ``[robots]`` table.
        plant: ``ideal`` or ``mujoco``.
        period: control period [s]; period_key: the scenario key that set it.
        state: (q, dq) from :func:`initial_state`.
        command: the law's command; arms take ``torque``.
        rngs: the seed tree.

    Raises:
        ConfigError: the law does not command torques, or the period is not a whole number of
            MJCF steps.
    """
    if command != "torque":
        raise ConfigError("robots.models", f"arms take joint torques, this law commands {command}")
    q0, dq0 = state
    mu = draw_disturbances(robots, rngs["disturbances"])
    if plant == "ideal":
        return IdealArms(robots.models, q0, dq0, period, 1, mu)
    model = compose_arms(list(robots.models), arena="arena_arms")
    substeps = period_ratio(period, model.opt.timestep, period_key)
    return MujocoArms(model, robots.n, period, substeps, q0, dq0, mu, robots.models)
