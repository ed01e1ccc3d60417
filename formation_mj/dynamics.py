"""Rigid-arm dynamics and regressors of the planar arms of seed 004, from Pinocchio.

Pinocchio reads the same MJCF file that MuJoCo simulates (``mjcf/arm2.xml``, ``mjcf/arm3.xml``), so the
oracle plant, the regressors and the physics share one description. Conventions (see the file headers):
the arm moves in the x-z plane of its ``chassis`` frame, hinge axes along -y, and the paper's task
coordinates (x, y) are (x, z) of site ``end_effector`` in the chassis frame, so that
x = sum_k l_k cos(q_1 + ... + q_k), y = sum_k l_k sin(q_1 + ... + q_k) and gravity acts along -y.

Model (1b) of the paper: H(q) ddq + C(q, dq) dq + g(q) = u. Property 4 (Slotine-Li):
H(q) ddq_r + C(q, dq) dq_r + g(q) = Y_d(q, dq, dq_r, ddq_r) theta_d. Property 2: J(q) y = Y_k(q, y) theta_k.

Traps of Pinocchio's MJCF parser (pin 4.1) handled here: it ignores ``<option gravity>`` (the gravity is
read from the MuJoCo compilation of the same file and set on the Pinocchio model), and it drops the
``pos`` of the top-level body (all task quantities are taken in the chassis frame, which is right
whether or not the parser keeps that offset).
"""

from functools import cache
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from formation_mj import chain
from formation_mj.resources import mjcf_path

#: Names of the 10 inertial parameters of one link, in Pinocchio's ``Inertia.toDynamicParameters``
#: order: mass [kg], first moments m c [kg m], rotational inertia about the joint frame origin
#: [kg m^2], all in the link's joint frame.
LINK_PARAMETERS = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")

# Random states used once, at construction, to find the identifiable columns of the regressor.
_BASIS_SEED = 20240604
_BASIS_SAMPLES = 64
# A column is kept when the part of it outside the span of the columns kept before it is larger than
# this fraction of the largest column norm. Measured: dependent columns give at most 2.4e-16,
# independent ones at least 0.08 (arm3) and 0.14 (arm2).
_BASIS_RTOL = 1e-9


class ArmModel:
    """Rigid-body model of one planar arm, built with Pinocchio from the arm's MJCF file.

    Joint vectors are (n,) arrays: angles q [rad], rates dq [rad/s], accelerations ddq [rad/s^2],
    torques tau [N m]. Task vectors are (2,) arrays of the paper's (x, y) [m] in the chassis frame.

    The dynamic regressor keeps a fixed basis of the identifiable parameters (Gautier's base
    parameters, found numerically): the full (n, 10 n) joint-torque regressor is sampled at random
    states, its columns are scanned in Pinocchio's order (link 1 first; per link ``LINK_PARAMETERS``)
    and a column is kept when it is not a linear combination of the columns kept before it (the
    diagonal of the R factor of an unpivoted QR, relative tolerance ``_BASIS_RTOL``). The dropped
    columns are either identically zero (e.g. I_xx, the link mass of link 1) or fixed combinations
    Y_dropped = Y_kept beta (e.g. the mass of link k + 1, equivalent to a point mass on link k); their
    parameters are folded into ``theta_d = theta_kept + beta theta_dropped``, so that
    ``Y_d theta_d = Y theta`` exactly.

    For the planar arms this leaves 3 parameters per link k (6 for arm2, 9 for arm3): ``mc_x_k`` =
    m_k r_k + (m_{k+1} + ... + m_n) l_k, ``mc_z_k`` (centre of mass off the link axis, in the plane;
    0 for Table 2's arms) and ``I_yy_k`` = I_k + m_k r_k^2 + (m_{k+1} + ... + m_n) l_k^2 (about the
    hinge). The paper's Table 3 is another linear parameterisation of the same H, C, g: it assumes
    on-axis centres of mass (no ``mc_z``) and keeps products such as theta_d2 = l1 theta_d5 (2-link),
    theta_d3 = l1 theta_d8, theta_d5 = l1 theta_d9, theta_d6 = l2 theta_d9 (3-link) as separate
    parameters.

    Attributes:
        name: the arm file stem, e.g. ``"arm2"``.
        model: the Pinocchio model (gravity set).
        n: number of joints (dof).
        gravity_acceleration: (3,) gravity [m/s^2] in the world frame of the arm file, from its
            ``<option gravity>``.
        link_lengths: (n,) link lengths l_k [m], joint axis to joint axis, the last to the end effector;
            the kinematic parameters theta_k of Property 2.
        theta_k: alias of ``link_lengths``.
        link_rates: (n, n) S, joint rates -> link angular rates about the plane normal (constant).
        link_angles0: (n,) phi_0, each link's angle in the task plane at q = 0 [rad], so that link
            k points along (cos phi_k, sin phi_k) with phi = S q + phi_0 (checked at construction).
        theta_full: (10 n,) all inertial parameters of the links, Pinocchio's order.
        columns: indices into ``theta_full`` of the identifiable columns kept.
        parameter_names: names of the kept columns, e.g. ``"mc_x_1"``.
        theta_d: (p,) the true base parameters, with the dropped parameters folded in.
        grouping: (p, 10 n) matrix with ``theta_d = grouping @ theta_full``.
    """

    def __init__(self, name: str = "arm2", path: Path | str | None = None) -> None:
        """Load an arm.

        Args:
            name: arm file stem under ``mjcf/`` (``"arm2"`` or ``"arm3"``).
            path: explicit MJCF path, overriding ``name``'s lookup.
        """
        self.name = name
        path = Path(path) if path is not None else mjcf_path(name)
        self.path = path
        self.model = pin.buildModelFromMJCF(str(path))
        # Pinocchio ignores <option gravity>; MuJoCo's compilation of the same file has it.
        self.gravity_acceleration = np.array(
            mujoco.MjModel.from_xml_path(str(path)).opt.gravity, dtype=float
        )
        self.model.gravity = pin.Motion(self.gravity_acceleration, np.zeros(3))
        self.data = self.model.createData()
        self.n = self.model.nv
        if (
            self.model.nq != self.n
            or self.model.njoints != self.n + 1
            or list(self.model.parents) != [0, *range(self.n)]
        ):
            raise ValueError(f"{path}: expected a serial chain of one-dof joints")

        self._ee = self.model.getFrameId("end_effector")
        self._base = self.model.getFrameId("chassis")
        if self._ee >= len(self.model.frames) or self._base >= len(self.model.frames):
            raise ValueError(f"{path}: needs a body 'chassis' and a site 'end_effector'")
        # Chassis frame is fixed: its placement does not depend on q.
        pin.framesForwardKinematics(self.model, self.data, np.zeros(self.model.nq))
        base = self.data.oMf[self._base]
        self._base_pos = base.translation.copy()
        # Rows of the world-to-task map: the chassis x and z axes (task x and y).
        self._task_rows = base.rotation[:, [0, 2]].T.copy()  # (2, 3)
        # Normal to the arm's plane, oriented so that (task x, task y, normal) is right-handed.
        self._normal = -base.rotation[:, 1].copy()

        # Link lengths: joint origin to joint origin, the last one to the end effector.
        tips = [self.data.oMi[k].translation for k in range(2, self.n + 1)]
        tips.append(self.data.oMf[self._ee].translation)
        self.link_lengths = np.array(
            [np.linalg.norm(tips[k] - self.data.oMi[k + 1].translation) for k in range(self.n)]
        )
        self.theta_k = self.link_lengths

        self.theta_full = np.concatenate(
            [self.model.inertias[k].toDynamicParameters() for k in range(1, self.n + 1)]
        )
        self._choose_basis()
        self._link_rates = self._angular_map(np.zeros(self.n))
        self._points = np.empty((self.n + 1, 3))
        u0, _ = self.link_frames(np.zeros(self.n))
        self.link_angles0 = np.arctan2(u0[1], u0[0])
        probe = np.random.default_rng(_BASIS_SEED).uniform(-np.pi, np.pi, (4, self.n))
        if any(not np.allclose(self._angular_map(q), self._link_rates, atol=1e-12) for q in probe):
            raise ValueError(f"{path}: not a planar chain (link rates depend on q)")
        for q in probe:  # the compiled law's link directions: phi = S q + phi_0
            phi = self._link_rates @ q + self.link_angles0
            if not np.allclose(self.link_frames(q)[0], [np.cos(phi), np.sin(phi)], atol=1e-12):
                raise ValueError(f"{path}: link directions are not S q + phi_0")
        self._link_rates.setflags(write=False)
        self.link_angles0.setflags(write=False)
        self._zero = np.zeros(self.n)
        self._y_full = np.empty((self.n, 10 * self.n))
        self.chain = self._chain()

    def _chain(self) -> chain.Chain:
        """The compiled arithmetic's constants of this planar chain (``formation_mj.chain``), read
        from Pinocchio's model at q = 0 and checked against its regressor and kinematics."""
        model, data, n = self.model, self.data, self.n
        pin.forwardKinematics(model, data, np.zeros(n))
        origins = [data.oMi[k].translation.copy() for k in range(1, n + 1)]
        origins.append(pin.updateFramePlacement(model, data, self._ee).translation.copy())
        rows = self._task_rows
        frames = np.array([rows @ data.oMi[k].rotation for k in range(1, n + 1)])
        normals = [data.oMi[k].rotation.T @ self._normal for k in range(1, n + 1)]
        weights = np.array(
            [[x * x, 2 * x * y, y * y, 2 * x * z, 2 * y * z, z * z] for x, y, z in normals]
        )  # n^T I n over (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)
        out = chain.Chain(
            S=np.array(self._link_rates),
            links=np.array([rows @ (origins[k + 1] - origins[k]) for k in range(n)]),
            base=rows @ (origins[0] - self._base_pos),
            frames=frames,
            axis_inertia=weights,
            gravity=rows @ self.gravity_acceleration,
            columns=np.array(self.columns, dtype=np.int64),
            theta_full=self.theta_full.copy(),
        )
        rng = np.random.default_rng(_BASIS_SEED)
        for _ in range(4):  # the structure holds at other states too (tests/test_chain.py: more)
            q, v, w, a = rng.uniform(-np.pi, np.pi, (4, n))
            Y = self.full_regressor(q, v, w, a)
            ok = np.allclose(chain.regressor(out.S, out.links, out.frames, out.axis_inertia,
                                             out.gravity, q, v, w, a, True), Y,
                             rtol=0, atol=1e-9 * (1 + np.abs(Y).max()))  # fmt: skip
            if not ok or not np.allclose(chain.end_effector(out.S, out.links, out.base, q),
                                         self.end_effector(q), atol=1e-12):  # fmt: skip
                raise ValueError(f"{self.path}: not a planar chain the compiled dynamics can hold")
        return out

    # ------------------------------------------------------------------ dynamics (model (1b))

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix H(q) of (1b), from CRBA.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (n, n) symmetric positive-definite matrix [kg m^2].
        """
        M = pin.crba(self.model, self.data, q)  # upper triangle filled
        return np.triu(M) + np.triu(M, 1).T

    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal matrix C(q, dq) of (1b), with dH/dt - 2 C skew-symmetric.

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].

        Returns:
            (n, n) matrix [kg m^2/s]; C dq are the Coriolis and centrifugal torques [N m].
        """
        return pin.computeCoriolisMatrix(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque g(q) of (1b).

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (n,) torques [N m] that hold the arm still at q.
        """
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def rnea(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Inverse dynamics: tau = H(q) ddq + C(q, dq) dq + g(q).

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].
            ddq: (n,) joint accelerations [rad/s^2].

        Returns:
            (n,) joint torques [N m].
        """
        return pin.rnea(self.model, self.data, q, dq, ddq).copy()

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Forward dynamics of (1b) (articulated-body algorithm).

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].
            tau: (n,) joint torques [N m], u + mu of (1b).

        Returns:
            (n,) joint accelerations [rad/s^2].
        """
        return pin.aba(self.model, self.data, q, dq, tau).copy()

    # ------------------------------------------------------------------ kinematics (model (1a))

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """Task position x = h(q) of (1a): the end effector in the chassis frame.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (2,) paper's (x, y) [m] = chassis-frame (x, z) of site ``end_effector``.
        """
        pin.forwardKinematics(self.model, self.data, q)
        p = pin.updateFramePlacement(self.model, self.data, self._ee).translation
        return self._task_rows @ (p - self._base_pos)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Task Jacobian J(q) of (1a), dx/dt = J(q) dq.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (2, n) matrix [m/rad].
        """
        J = pin.computeFrameJacobian(self.model, self.data, q, self._ee, pin.LOCAL_WORLD_ALIGNED)
        return self._task_rows @ J[:3]

    def jacobian_dot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Time derivative of the task Jacobian along the motion, so ddx = J ddq + dJ dq.

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].

        Returns:
            (2, n) matrix [m/(rad s)].
        """
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, dq)
        pin.updateFramePlacement(self.model, self.data, self._ee)
        dJ = pin.getFrameJacobianTimeVariation(
            self.model, self.data, self._ee, pin.LOCAL_WORLD_ALIGNED
        )
        return self._task_rows @ dJ[:3]

    def kinematic_regressor(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Kinematic regressor Y_k(q, y) of Property 2 (2): J(q) y = Y_k(q, y) theta_k.

        Link k moves its tip relative to its joint by omega_k x (l_k u_k), with u_k the unit vector
        along the link and omega_k = (joint-k frame angular Jacobian) y the link's angular velocity
        for joint rates y; so column k is omega_k(y) x u_k, the derivative of J(q) y with respect to
        l_k. It uses only q and y (link directions and angular Jacobians from Pinocchio), not the
        lengths; for these arms it is [-sin(q_1 + ... + q_k); cos(q_1 + ... + q_k)] (y_1 + ... + y_k).

        Args:
            q: (n,) joint angles [rad].
            y: (n,) joint-space vector, e.g. rates [rad/s].

        Returns:
            (2, n) matrix; times theta_k = link lengths [m] it gives J(q) y.
        """
        U, S = self.link_frames(q)
        return np.array([-U[1], U[0]]) * (S @ y)

    def joint_points(self, q: np.ndarray) -> np.ndarray:
        """The arm drawn as a polyline: the shoulder, each further joint and the end effector.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            (n + 1, 2) points, the paper's (x, y) [m] in the chassis frame; the last is h(q).
        """
        return (self._task_rows @ (self._tips(q) - self._base_pos).T).T

    def _tips(self, q: np.ndarray) -> np.ndarray:
        """(n + 1, 3) world positions of joints 1..n and the end effector at q (Pinocchio)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        tips = self._points
        for k in range(1, self.n + 1):
            tips[k - 1] = data.oMi[k].translation
        tips[self.n] = pin.updateFramePlacement(model, data, self._ee).translation
        return tips

    def link_frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link directions and link rates of the planar chain, the pieces of Y_k and J-hat.

        With u_k the unit vector along link k and S the map from joint rates to link angular rates
        (about the plane normal), column k of Y_k(q, y) is rot90(u_k) (S y)_k, so that
        Y_k(q, y) = rot90(U) diag(S y), J-hat(q) = rot90(U) diag(theta_k-hat) S for any length
        estimates, and d/dt rot90(u_k) = -u_k (S dq)_k. U comes from Pinocchio's forward
        kinematics; S from its angular Jacobians, which do not depend on q for a planar chain
        (checked at construction), so it is computed once.

        Args:
            q: (n,) joint angles [rad].

        Returns:
            U (2, n) unit link directions in task coordinates, and S (n, n) [rad/rad] (for a
            serial planar chain, ones on and below the diagonal). S is shared: do not modify it.
        """
        tips = self._tips(q)
        u = self._task_rows @ (tips[1:] - tips[:-1]).T
        u /= np.sqrt(u[0] ** 2 + u[1] ** 2)
        return u, self._link_rates

    @property
    def link_rates(self) -> np.ndarray:
        """(n, n) S of :meth:`link_frames` (read-only)."""
        return self._link_rates

    def _angular_map(self, q: np.ndarray) -> np.ndarray:
        """(n, n) joint rates -> link angular rates about the plane normal, at q (Pinocchio)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        return np.array(
            [
                self._normal @ pin.getJointJacobian(model, data, k, pin.LOCAL_WORLD_ALIGNED)[3:]
                for k in range(1, self.n + 1)
            ]
        )

    # ------------------------------------------------------------------ dynamic regressor

    def full_regressor(
        self, q: np.ndarray, dq: np.ndarray, dqr: np.ndarray, ddqr: np.ndarray
    ) -> np.ndarray:
        """Slotine-Li regressor over all 10 n inertial parameters, by polarisation.

        Pinocchio's joint-torque regressor W(q, v, a) gives W theta = H a + C(q, v) v + g, quadratic in
        v through the symmetric bilinear form b(v, w) = C(q, v) w (Christoffel form). So
        C(q, dq) dqr = b(dq, dqr) = [W(q, dq + dqr, 0) - W(q, dq - dqr, 0)] theta / 4 (g cancels) and
        Y = W(q, 0, ddqr) + [W(q, dq + dqr, 0) - W(q, dq - dqr, 0)] / 4: three Pinocchio calls, the
        same as DESIGN.md's five-call recipe.

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].
            dqr: (n,) reference rates [rad/s].
            ddqr: (n,) reference accelerations [rad/s^2].

        Returns:
            (n, 10 n) matrix with Y theta_full = H ddqr + C(q, dq) dqr + g [N m].
        """
        return self._polarised(q, dq, dqr, ddqr).copy()

    def _polarised(
        self, q: np.ndarray, dq: np.ndarray, dqr: np.ndarray, ddqr: np.ndarray
    ) -> np.ndarray:
        """:meth:`full_regressor` into a buffer that the next call overwrites."""
        model, data, zero, Y = self.model, self.data, self._zero, self._y_full
        np.copyto(Y, pin.computeJointTorqueRegressor(model, data, q, dq + dqr, zero))
        Y -= pin.computeJointTorqueRegressor(model, data, q, dq - dqr, zero)
        Y *= 0.25
        Y += pin.computeJointTorqueRegressor(model, data, q, zero, ddqr)
        return Y

    def regressor(
        self, q: np.ndarray, dq: np.ndarray, dqr: np.ndarray, ddqr: np.ndarray
    ) -> np.ndarray:
        """Dynamic regressor Y_d of Property 4 on the identifiable parameters.

        Args:
            q: (n,) joint angles [rad].
            dq: (n,) joint rates [rad/s].
            dqr: (n,) reference rates [rad/s].
            ddqr: (n,) reference accelerations [rad/s^2].

        Returns:
            (n, p) matrix with Y_d theta_d = H(q) ddqr + C(q, dq) dqr + g(q) [N m].
        """
        return self._polarised(q, dq, dqr, ddqr)[:, self.columns]  # a copy (fancy indexing)

    def _choose_basis(self) -> None:
        """Fix the identifiable columns and the grouped parameters theta_d (see the class doc)."""
        rng = np.random.default_rng(_BASIS_SEED)
        n, zero = self.n, np.zeros(self.n)
        blocks = []
        for _ in range(_BASIS_SAMPLES):
            q, v, a = rng.uniform(-np.pi, np.pi, (3, n))
            blocks.append(pin.computeJointTorqueRegressor(self.model, self.data, q, v, a).copy())
            blocks.append(pin.computeJointTorqueRegressor(self.model, self.data, q, zero, a).copy())
        W = np.vstack(blocks)
        R = np.linalg.qr(W, mode="r")
        scale = np.linalg.norm(W, axis=0).max()
        keep = np.abs(np.diag(R)) > _BASIS_RTOL * scale
        columns = np.flatnonzero(keep)
        dropped = np.flatnonzero(~keep)
        beta, *_ = np.linalg.lstsq(W[:, columns], W[:, dropped], rcond=None)
        beta[np.abs(beta) < _BASIS_RTOL * np.abs(beta).max(initial=1.0)] = 0.0  # round-off, ~1e-16
        grouping = np.zeros((columns.size, W.shape[1]))
        grouping[np.arange(columns.size), columns] = 1.0
        grouping[:, dropped] = beta
        self.columns = columns
        self.grouping = grouping
        self.theta_d = grouping @ self.theta_full
        self.parameter_names = tuple(f"{LINK_PARAMETERS[c % 10]}_{c // 10 + 1}" for c in columns)


@cache
def arm_model(name: str) -> ArmModel:
    """The one ArmModel of ``mjcf/NAME.xml`` in this process, shared by every robot, law, plant and
    metric that needs it (each call recomputes what it reads from q, so sharing is safe)."""
    return ArmModel(name)
