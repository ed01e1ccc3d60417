"""Plants of torque-controlled planar arms (seed 004): the rigid-body model (1b) and MuJoCo arms.

Both plants take one joint-torque vector u_i per robot per control period, held constant over the
period (a digital controller), add the robot's constant joint disturbance mu_i, and return the same
:class:`ArmObservation`. The model is (1b) of the paper,

    H_i(q_i) ddq_i + C_i(q_i, dq_i) dq_i + g_i(q_i) = u_i + mu_i,

with task coordinates x_i = h_i(q_i) of (1a): the paper's (x, y) are the world (x, z) of site
``r{i}/end_effector`` relative to body ``r{i}/chassis`` (the shoulder), see the headers of
``mjcf/arm2.xml`` and ``mjcf/arm3.xml``. A team may mix arms of different dof n_i, so joint
quantities are tuples of per-robot arrays, task quantities (N, 2) arrays.

- :class:`IdealArms` integrates (1b) with Pinocchio's forward dynamics (:class:`ArmModel`) by
  classical RK4: the oracle.
- :class:`MujocoArms` drives the arms of a scene composed by :func:`formation_mj.scene.compose`
  (``freejoint=False``) through their torque motors, and writes mu_i into ``qfrc_applied``.

Units: angles [rad], rates [rad/s], accelerations [rad/s^2], torques [N m], positions [m],
velocities [m/s], times [s].
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from formation_mj import scene
from formation_mj.dynamics import ArmModel
from formation_mj.errors import DivergenceError
from formation_mj.plant import MujocoTeam
from formation_mj.resources import mjcf_path

Joints = Sequence[np.ndarray] | Sequence[Sequence[float]]


@dataclass(frozen=True)
class ArmObservation:
    """State of a team of arms at one control instant.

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


class Feedback(Protocol):
    """A continuous-time controller with states of its own, closed around a plant by
    :func:`integrate_closed_loop` (the paper's controllers are continuous-time)."""

    def controller_state(self, i: int) -> np.ndarray:
        """(c_i,) the controller states of robot i (adaptive estimates)."""

    def rates(
        self,
        i: int,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        x: np.ndarray,
        dx: np.ndarray,
        state: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torque u_i (n_i,) [N m] and the rate of the controller states at time t [s]."""

    def set_controller_state(self, i: int, state: np.ndarray) -> None:
        """Store the controller states of robot i at the end of a period."""


@dataclass(frozen=True)
class Tolerance:
    """Error control of the closed-loop integrator (scipy's LSODA)."""

    rtol: float = 1e-6
    atol: float = 1e-8


def integrate_closed_loop(
    robot: int,
    q0: np.ndarray,
    dq0: np.ndarray,
    feedback: Feedback,
    sense: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    accelerate: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    t_eval: np.ndarray,
    tolerance: Tolerance,
) -> tuple[np.ndarray, int]:
    """Integrate (1b) closed by a continuous-time law for one robot, from t_eval[0] to t_eval[-1].

    The state is (q, dq, controller states); the plant senses the end effector x, dx at (q, dq)
    and gives the joint accelerations under u (its disturbance mu added). LSODA (scipy) switches
    between Adams and BDF steps with error control: the paper's gains make the start-up transient
    a matter of microseconds and stiff, the rest of the run smooth.

    Args:
        robot: 0-based index.
        q0, dq0: (n,) joint angles [rad] and rates [rad/s] at t_eval[0].
        feedback: the law.
        sense: (q, dq) -> (x, dx) [m, m/s], the plant's measurement of the end effector.
        accelerate: (q, dq, u) -> ddq [rad/s^2], the plant's dynamics (1b) with u + mu.
        t_eval: (K,) increasing times at which the state is returned [s].
        tolerance: error control.

    Returns:
        (K, 2 n + c) states at t_eval, and the number of right-hand-side evaluations.

    Raises:
        DivergenceError: the integrator failed or the state became non-finite, with the time.
    """
    n = len(q0)
    z0 = np.concatenate([q0, dq0, feedback.controller_state(robot)])

    reached = [t_eval[0]]  # the latest time the integrator evaluated, for the error message

    def rhs(tau: float, z: np.ndarray) -> np.ndarray:
        reached[0] = max(reached[0], tau) if np.isfinite(z).all() else reached[0]
        qq, vv = z[:n], z[n : 2 * n]
        x, dx = sense(qq, vv)
        u, dc = feedback.rates(robot, tau, qq, vv, x, dx, z[2 * n :])
        return np.concatenate([vv, accelerate(qq, vv, u), dc])

    if len(t_eval) < 2:  # nothing to integrate
        return z0[None, :].copy(), 0
    with np.errstate(all="ignore"):
        sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), z0, method="LSODA", t_eval=t_eval,
                        rtol=tolerance.rtol, atol=tolerance.atol)  # fmt: skip
    done = sol.y.shape[1] if sol.y.ndim == 2 else 0
    bad = ~np.isfinite(sol.y).all(axis=0) if done else np.array([True])
    if not sol.success or done < len(t_eval) or bad.any():
        raise DivergenceError(
            f"closed loop diverged near t = {reached[0]:.6f} s, robot R{robot + 1}: "
            f"{sol.message if not sol.success else 'non-finite state'}"
        )
    return sol.y.T.copy(), int(sol.nfev)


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
    return scene.compile_scene(scene.compose(models, poses, arena=arena, freejoint=False))


class IdealArms:
    """The paper's rigid-arm model (1b), integrated by classical RK4: the oracle plant.

    Each control period is ``substeps`` RK4 steps of h = period / substeps of the first-order
    system (q, dq)' = (dq, aba(q, dq, u + mu)), with the torque u held and mu constant; the
    forward dynamics is Pinocchio's articulated-body algorithm on the arm's own MJCF file
    (:meth:`ArmModel.forward_dynamics`). RK4's global error is O(h^4); there is no friction,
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
        cache: dict[str, ArmModel] = {}
        for m in models:
            if not isinstance(m, ArmModel) and m not in cache:
                cache[m] = ArmModel(m)
        self.arms = tuple(m if isinstance(m, ArmModel) else cache[m] for m in models)
        self.dofs = tuple(arm.n for arm in self.arms)
        self.q = _per_robot(q0, self.dofs, "q0")
        self.dq = _per_robot(dq0, self.dofs, "dq0")
        self.torque = _per_robot(None, self.dofs, "u")
        self.disturbance = _per_robot(disturbance, self.dofs, "disturbance")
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
        self.disturbance = _per_robot(mu, self.dofs, "disturbance")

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
        """End effector x = h(q) and dx = J(q) dq of robot i at (q, dq), (1a)."""
        arm = self.arms[i]
        return arm.end_effector(q), arm.jacobian(q) @ dq

    def solve_closed_loop(
        self, i: int, feedback: Feedback, t_eval: np.ndarray, tolerance: Tolerance
    ) -> np.ndarray:
        """Robot i under a continuous-time law over t_eval (no hold): (1b) with Pinocchio's forward
        dynamics, :func:`integrate_closed_loop`.

        Returns:
            (K, 2 n + c) states (q, dq, controller states) at t_eval.
        """
        arm, mu = self.arms[i], self.disturbance[i]
        z, nfev = integrate_closed_loop(
            i, self.q[i], self.dq[i], feedback, lambda q, dq: self.sense(i, q, dq),
            lambda q, dq, u: arm.forward_dynamics(q, dq, u + mu), t_eval, tolerance,
        )  # fmt: skip
        n = arm.n
        self.q[i], self.dq[i] = z[-1, :n].copy(), z[-1, n : 2 * n].copy()
        self.physics_steps += nfev
        return z

    def advance(self) -> None:
        """Integrate one control period; stop on a non-finite state, naming the robot."""
        h = self.period / self.substeps
        for i, arm in enumerate(self.arms):
            tau = self.torque[i] + self.disturbance[i]  # right-hand side u + mu of (1b)
            q, dq = self.q[i], self.dq[i]
            for _ in range(self.substeps):
                q, dq = _rk4_step(arm, q, dq, tau, h)
            self.q[i], self.dq[i] = q, dq
        self.physics_steps += self.substeps
        self.time += self.period
        for i, (q, dq) in enumerate(zip(self.q, self.dq, strict=True)):
            if not (np.isfinite(q).all() and np.isfinite(dq).all()):
                raise DivergenceError(
                    f"ideal plant diverged at RK4 step {self.physics_steps}, "
                    f"t = {self.time:.4f} s, robot R{i + 1}: non-finite state"
                )


def _rk4_step(
    arm: ArmModel, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """One classical RK4 step of (q, dq)' = (dq, H^-1 (tau - C dq - g)) over h [s]."""
    a1 = arm.forward_dynamics(q, dq, tau)
    v2 = dq + 0.5 * h * a1
    a2 = arm.forward_dynamics(q + 0.5 * h * dq, v2, tau)
    v3 = dq + 0.5 * h * a2
    a3 = arm.forward_dynamics(q + 0.5 * h * v2, v3, tau)
    v4 = dq + h * a3
    a4 = arm.forward_dynamics(q + h * v3, v4, tau)
    q_next = q + (h / 6.0) * (dq + 2.0 * v2 + 2.0 * v3 + v4)
    dq_next = dq + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_next, dq_next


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

    name = "mujoco"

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
            arm_files: the MJCF file stem of each arm, for :meth:`solve_closed_loop`.
        """
        self.arm_files = None if arm_files is None else tuple(arm_files)
        self._singles: dict[str, tuple[mujoco.MjModel, mujoco.MjData]] = {}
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
        the kinematics is recomputed first (``mj_kinematics``, state unchanged). The end-effector
        velocity is sum_k dq_k axis_k x (p_ee - anchor_k) over the robot's hinges.
        """
        model, data = self.model, self.data
        mujoco.mj_kinematics(model, data)
        q = data.qpos[self._qpos]
        dq = data.qvel[self._qvel]
        origin = data.xpos[self._chassis]  # (N, 3)
        rot = data.xmat[self._chassis].reshape(-1, 3, 3)  # chassis-to-world
        ee = data.site_xpos[self._site]  # (N, 3)
        lever = ee[self._robot_of_joint] - data.xanchor[self._joint_ids]
        joint_vel = dq[:, None] * np.cross(data.xaxis[self._joint_ids], lever)
        vel = np.zeros((self.n, 3))
        np.add.at(vel, self._robot_of_joint, joint_vel)
        # world -> chassis frame, then its (x, z): the paper's (x, y)
        x = np.einsum("nji,nj->ni", rot, ee - origin)[:, [0, 2]]
        dx = np.einsum("nji,nj->ni", rot, vel)[:, [0, 2]]
        return ArmObservation(
            tuple(np.split(q, self._split)), tuple(np.split(dq, self._split)), x, dx
        )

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

    def solve_closed_loop(
        self, i: int, feedback: Feedback, t_eval: np.ndarray, tolerance: Tolerance
    ) -> np.ndarray:
        """Robot i under a continuous-time law over t_eval (no hold).

        MuJoCo supplies the physics: the forward dynamics (``mj_forward``: ``qacc`` under ``ctrl``
        and the disturbance in ``qfrc_applied``) and the kinematics of the end effector;
        :func:`integrate_closed_loop` integrates, because MuJoCo's fixed-step integrators hold the
        torque over a step and the paper's law is continuous. The arms do not interact, so each is
        integrated alone, on MuJoCo's compilation of its own MJCF file (the file the scene
        attaches; ``arm_files``), a fifth of the cost of the 14-arm scene per evaluation; the
        scene then takes the final state.

        Returns:
            (K, 2 n + c) states (q, dq, controller states) at t_eval.
        """
        if self.arm_files is None:
            raise ValueError("continuous integration needs the arms' MJCF files (arm_files)")
        model, data = self._single_arm(self.arm_files[i])
        qa, va, _ = self._slices(i)
        data.qfrc_applied[:] = self.data.qfrc_applied[va]
        warned = data.warning.number.copy()
        ee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chassis")

        def sense(q, dq):
            data.qpos[:], data.qvel[:] = q, dq
            mujoco.mj_kinematics(model, data)
            rot = data.xmat[base].reshape(3, 3)
            tip = data.site_xpos[ee]
            vel = (dq[:, None] * np.cross(data.xaxis, tip - data.xanchor)).sum(axis=0)
            return (rot.T @ (tip - data.xpos[base]))[[0, 2]], (rot.T @ vel)[[0, 2]]

        def accelerate(q, dq, u):
            data.qpos[:], data.qvel[:], data.ctrl[:] = q, dq, u
            mujoco.mj_forward(model, data)
            return data.qacc.copy()

        q0, dq0 = self.data.qpos[qa].copy(), self.data.qvel[va].copy()
        z, nfev = integrate_closed_loop(i, q0, dq0, feedback, sense, accelerate, t_eval, tolerance)
        if (fresh := np.flatnonzero(data.warning.number > warned)).size:
            raise DivergenceError(
                f"mujoco plant diverged in [{t_eval[0]:.4f}, {t_eval[-1]:.4f}] s, robot R{i + 1}: "
                f"MuJoCo warning {mujoco.mjtWarning(int(fresh[0])).name}"
            )
        n = len(qa)
        self.data.qpos[qa], self.data.qvel[va] = z[-1, :n], z[-1, n : 2 * n]
        self.data.time = t_eval[-1]
        mujoco.mj_forward(self.model, self.data)
        self.physics_steps += nfev
        return z

    def _single_arm(self, name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """MuJoCo's compilation of one arm's MJCF file alone (cached per file)."""
        if name not in self._singles:
            model = mujoco.MjModel.from_xml_path(str(mjcf_path(name)))
            model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
            if model.nq != model.nv or model.nv != model.nu:
                raise ValueError(f"{name}: expected hinges with one motor each")
            self._singles[name] = (model, mujoco.MjData(model))
        return self._singles[name]

    def _end_effector(self, i: int, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x, dx of robot i from MuJoCo's kinematics (computed), joint rates dq."""
        data = self.data
        joints = self._joint_ids[self._robot_of_joint == i]
        rot = data.xmat[self._chassis[i]].reshape(3, 3)
        ee = data.site_xpos[self._site[i]]
        vel = (dq[:, None] * np.cross(data.xaxis[joints], ee - data.xanchor[joints])).sum(axis=0)
        return (rot.T @ (ee - data.xpos[self._chassis[i]]))[[0, 2]], (rot.T @ vel)[[0, 2]]

    def actuate(self, command: Joints) -> np.ndarray:
        """Send joint torques to the motors for the next period.

        Args:
            command: N arrays (n_i,) of joint torques u_i [N m].

        Returns:
            (N,) demand ratios: ones (the motors are unlimited).
        """
        self.data.ctrl[self._ctrl] = np.concatenate(_per_robot(command, self.dofs, "torques"))
        return np.ones(self.n)
