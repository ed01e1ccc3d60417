"""Pinocchio arm dynamics (formation_mj.dynamics) against MuJoCo and the closed forms of seed 004.

Both engines read the same MJCF file (``mjcf/arm2.xml``, ``mjcf/arm3.xml``). Every identity is checked
at random states with q in [-pi, pi] rad, rates in [-3, 3] rad/s, accelerations in [-10, 10] rad/s^2,
where torques are up to about 200 N m. Tolerances (all near double precision, stated per test):
torques 1e-11 N m, inertia 1e-12 kg m^2, positions 1e-13 m, Jacobians 1e-13 m/rad. Finite-difference
checks (dH/dt, dJ/dt) use a central difference with step h = 1e-6, whose round-off error is about
eps |H| / h = 2e-16 * 6 / 1e-6 ~ 1e-9 per entry (measured up to 3e-9 in dH/dt - 2 C): tolerance 2e-8.
"""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco
import numpy as np
import pytest

from formation_mj.dynamics import ArmModel
from formation_mj.plants import scene
from formation_mj.resources import mjcf_path

G = 9.8  # [m/s^2], the paper's "g = 9.8"
TABLE2 = {  # seed 004, Table 2: masses m [kg], lengths l [m], joint-to-CoM r [m], CoM inertia I [kg m^2]
    "arm2": {"m": (1.4, 1.6), "l": (1.4, 1.6), "r": (0.7, 0.8), "I": (0.27, 0.41)},
    "arm3": {
        "m": (1.4, 1.0, 0.8),
        "l": (1.4, 1.0, 0.8),
        "r": (0.7, 0.5, 0.4),
        "I": (0.27, 0.1, 0.05),
    },
}
ARMS = tuple(TABLE2)
SAMPLES = 50
TAU_TOL = 1e-11  # [N m]
M_TOL = 1e-12  # [kg m^2]
POS_TOL = 1e-13  # [m], [m/rad]
FD_STEP = 1e-6
FD_TOL = 2e-8


@pytest.fixture(scope="module", params=ARMS)
def arm(request) -> ArmModel:
    return ArmModel(request.param)


@pytest.fixture(scope="module")
def mj(arm: ArmModel) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(mjcf_path(arm.name)))
    return model, mujoco.MjData(model)


def _states(n: int, seed: int = 0):
    """SAMPLES random (q, dq, dqr, ddqr) of (n,) arrays [rad, rad/s, rad/s, rad/s^2]."""
    rng = np.random.default_rng(seed)
    for _ in range(SAMPLES):
        yield (
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(-3, 3, n),
            rng.uniform(-3, 3, n),
            rng.uniform(-10, 10, n),
        )


def _paper_hcg(name: str, q: np.ndarray, dq: np.ndarray):
    """H, C, g of seed 004's Tables 3-6 for Table 2's parameters (Table 4's H13: cos(q2 + q3))."""
    p = TABLE2[name]
    m, L, r, Ic = (np.array(p[k]) for k in "mlrI")  # Table 2
    if name == "arm2":
        t = [  # Table 3, 2-link
            m[0] * r[0] ** 2 + m[1] * (L[0] ** 2 + r[1] ** 2) + Ic[0] + Ic[1],
            m[1] * L[0] * r[1],
            m[1] * r[1] ** 2 + Ic[1],
            m[0] * r[0] + m[1] * L[0],
            m[1] * r[1],
        ]
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        H = np.array([[t[0] + 2 * t[1] * c2, t[2] + t[1] * c2], [t[2] + t[1] * c2, t[2]]])
        C = np.array([[-t[1] * dq[1] * s2, -t[1] * (dq[0] + dq[1]) * s2], [t[1] * dq[0] * s2, 0.0]])
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        g = np.array([t[3] * G * c1 + t[4] * G * c12, t[4] * G * c12])
        return H, C, g
    t = [  # Table 3, 3-link; t[0] is theta_d1
        m[0] * r[0] ** 2 + (m[1] + m[2]) * L[0] ** 2 + Ic[0],
        m[1] * r[1] ** 2 + m[2] * L[1] ** 2 + Ic[1],
        m[1] * r[1] * L[0] + m[2] * L[1] * L[0],
        m[2] * r[2] ** 2 + Ic[2],
        m[2] * r[2] * L[0],
        m[2] * r[2] * L[1],
        m[0] * r[0] + m[1] * L[0] + m[2] * L[0],
        m[1] * r[1] + m[2] * L[1],
        m[2] * r[2],
    ]
    c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
    s2, s3, s23 = np.sin(q[1]), np.sin(q[2]), np.sin(q[1] + q[2])
    H11 = t[0] + t[1] + t[3] + 2 * t[2] * c2 + 2 * t[4] * c23 + 2 * t[5] * c3
    H12 = t[1] + t[3] + t[2] * c2 + t[4] * c23 + 2 * t[5] * c3
    H13 = t[3] + t[4] * c23 + t[5] * c3  # Table 4 prints "theta_d5 (q2 + q3)"
    H22 = t[1] + t[3] + 2 * t[5] * c3
    H23 = t[3] + t[5] * c3
    H = np.array([[H11, H12, H13], [H12, H22, H23], [H13, H23, t[3]]])
    d1, d2, d3 = dq
    C = np.array(  # Table 5, 3-link
        [
            [
                -t[2] * d2 * s2 - t[4] * (d2 + d3) * s23 - t[5] * d3 * s3,
                -t[2] * (d1 + d2) * s2 - t[4] * (d1 + d2 + d3) * s23 - t[5] * d3 * s3,
                -(t[4] * s23 + t[5] * s3) * (d1 + d2 + d3),
            ],
            [
                t[2] * d1 * s2 + t[4] * d1 * s23 - t[5] * d3 * s3,
                -t[5] * d3 * s3,
                -t[5] * (d1 + d2 + d3) * s3,
            ],
            [t[4] * d1 * s23 + t[5] * (d1 + d2) * s3, t[5] * (d1 + d2) * s3, 0.0],
        ]
    )
    c1, c12, c123 = np.cos(q[0]), np.cos(q[0] + q[1]), np.cos(q.sum())
    g3 = t[8] * G * c123
    g2 = t[7] * G * c12 + g3
    g = np.array([t[6] * G * c1 + g2, g2, g3])  # Table 6, 3-link
    return H, C, g


def _paper_forward_kinematics(name: str, q: np.ndarray) -> np.ndarray:
    """x = sum_k l_k [cos, sin](q_1 + ... + q_k) [m]."""
    phi = np.cumsum(q)
    L = np.array(TABLE2[name]["l"])
    return np.array([L @ np.cos(phi), L @ np.sin(phi)])


def _site_task_position(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's end_effector site relative to the chassis origin, as the paper's (x, y) = world (x, z)."""
    rel = data.site("end_effector").xpos - data.body("chassis").xpos
    return rel[[0, 2]]


# ------------------------------------------------------------------ the MJCF files


def test_mjcf_matches_table2(arm: ArmModel, mj) -> None:
    """Masses, CoM distances, inertias and lengths of the MJCF are Table 2's, exactly."""
    model, _ = mj
    p = TABLE2[arm.name]
    links = [model.body(f"link{k + 1}") for k in range(arm.n)]
    np.testing.assert_array_equal([b.mass[0] for b in links], p["m"])
    np.testing.assert_array_equal([b.ipos for b in links], [[r, 0, 0] for r in p["r"]])
    np.testing.assert_array_equal([b.iquat for b in links], [[1, 0, 0, 0]] * arm.n)
    np.testing.assert_array_equal([b.inertia[1] for b in links], p["I"])  # about the hinge axis (y)
    np.testing.assert_array_equal([b.pos[0] for b in links[1:]], p["l"][:-1])
    np.testing.assert_array_equal(model.site("end_effector").pos, [p["l"][-1], 0, 0])
    np.testing.assert_allclose(arm.link_lengths, p["l"], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -G])
    np.testing.assert_array_equal(arm.gravity_acceleration, [0, 0, -G])
    # The paper's model (1b): no damping, armature, friction; no contacts; torque motors, gear 1.
    assert model.nv == model.nu == arm.n
    for k in range(arm.n):
        joint = model.joint(f"joint{k + 1}")
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_array_equal(joint.axis, [0, -1, 0])
        assert model.actuator(f"motor{k + 1}").trnid[0] == joint.id
    np.testing.assert_array_equal(model.dof_damping, 0)
    np.testing.assert_array_equal(model.dof_armature, 0)
    np.testing.assert_array_equal(model.dof_frictionloss, 0)
    np.testing.assert_array_equal(model.geom_contype, 0)
    np.testing.assert_array_equal(model.geom_conaffinity, 0)
    np.testing.assert_array_equal(model.actuator_gear[:, 0], 1)
    assert not model.actuator_ctrllimited.any()
    # Pinocchio sees the same links (the explicit <inertial> elements), CoM inertia I about y.
    for k in range(arm.n):
        inertia = arm.model.inertias[k + 1]
        assert inertia.mass == p["m"][k]
        np.testing.assert_allclose(inertia.lever, [p["r"][k], 0, 0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(inertia.inertia[1, 1], p["I"][k], rtol=0, atol=1e-15)


def test_every_element_named(mj) -> None:
    model, _ = mj
    for obj, count in (
        (mujoco.mjtObj.mjOBJ_BODY, "nbody"),
        (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
        (mujoco.mjtObj.mjOBJ_GEOM, "ngeom"),
        (mujoco.mjtObj.mjOBJ_SITE, "nsite"),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu"),
    ):
        start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # the world body
        for i in range(start, getattr(model, count)):
            assert mujoco.mj_id2name(model, obj, i), (obj, i)


def test_scene_keeps_gravity_and_dynamics(arm: ArmModel) -> None:
    """Arms attached by scene.compose (fixed frames) keep g = 9.8 and their own mass matrix."""
    root = scene.compose(arm.name, np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 0.0]]), freejoint=False)
    model = scene.compile_scene(root)
    data = mujoco.MjData(model)
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -G])
    assert model.nv == 2 * arm.n
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, 2 * arm.n)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)  # MuJoCo 4: (m, d, dst)
    for i in range(2):
        dofs = slice(i * arm.n, (i + 1) * arm.n)
        np.testing.assert_allclose(M[dofs, dofs], arm.mass_matrix(q[dofs]), rtol=0, atol=M_TOL)
        base = data.body(f"r{i + 1}/chassis").xpos
        rel = data.site(f"r{i + 1}/end_effector").xpos - base
        np.testing.assert_allclose(rel[[0, 2]], arm.end_effector(q[dofs]), rtol=0, atol=POS_TOL)
    assert data.body("r2/chassis").xpos[2] == 3.5  # the pedestal keeps the arm above the floor


# ------------------------------------------------------------------ Pinocchio against MuJoCo


def test_rnea_equals_mj_inverse(arm: ArmModel, mj) -> None:
    """Pinocchio's rnea is MuJoCo's mj_inverse (no passive or contact forces in these models)."""
    model, data = mj
    worst = 0.0
    for q, dq, _, ddq in _states(arm.n, seed=1):
        data.qpos[:], data.qvel[:], data.qacc[:] = q, dq, ddq
        mujoco.mj_inverse(model, data)
        assert not data.qfrc_passive.any() and data.ncon == 0
        worst = max(worst, np.abs(arm.rnea(q, dq, ddq) - data.qfrc_inverse).max())
    assert worst < TAU_TOL  # measured 2.8e-14 N m (both arms)


def test_crba_equals_mj_full_m(arm: ArmModel, mj) -> None:
    model, data = mj
    M = np.zeros((arm.n, arm.n))
    worst = 0.0
    for q, *_ in _states(arm.n, seed=2):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)  # MuJoCo 4: (m, d, dst)
        worst = max(worst, np.abs(arm.mass_matrix(q) - M).max())
    assert worst < M_TOL  # measured 4e-15 (arm2), 5e-15 (arm3) kg m^2


def test_forward_dynamics_equals_mujoco(arm: ArmModel, mj) -> None:
    """aba(q, dq, tau) is MuJoCo's qacc with ctrl = tau (torque motors, gear 1), and inverts rnea."""
    model, data = mj
    worst_mj = worst_inv = 0.0
    for q, dq, tau, _ in _states(arm.n, seed=3):
        tau = 20 * tau
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, dq, tau
        mujoco.mj_forward(model, data)
        ddq = arm.forward_dynamics(q, dq, tau)
        worst_mj = max(worst_mj, np.abs(ddq - data.qacc).max())
        worst_inv = max(worst_inv, np.abs(arm.rnea(q, dq, ddq) - tau).max())
    assert worst_mj < 1e-10  # [rad/s^2]; measured 3e-13 (arm2), 2e-12 (arm3)
    assert worst_inv < TAU_TOL


def test_end_effector_and_jacobian_equal_mujoco_site(arm: ArmModel, mj) -> None:
    """Task position and Jacobian are MuJoCo's end_effector site mapped to (x, y) = world (x, z)."""
    model, data = mj
    site = model.site("end_effector").id
    jacp = np.zeros((3, arm.n))
    for q, *_ in _states(arm.n, seed=4):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        x = arm.end_effector(q)
        np.testing.assert_allclose(x, _site_task_position(model, data), rtol=0, atol=POS_TOL)
        np.testing.assert_allclose(x, _paper_forward_kinematics(arm.name, q), rtol=0, atol=POS_TOL)
        mujoco.mj_jacSite(model, data, jacp, None, site)
        np.testing.assert_allclose(arm.jacobian(q), jacp[[0, 2]], rtol=0, atol=POS_TOL)
        # the paper's plane: the site never leaves y = 0
        assert abs(data.site_xpos[site][1]) < POS_TOL


def test_jacobian_dot_is_the_time_derivative(arm: ArmModel) -> None:
    for q, dq, *_ in _states(arm.n, seed=5):
        fd = (arm.jacobian(q + FD_STEP * dq) - arm.jacobian(q - FD_STEP * dq)) / (2 * FD_STEP)
        np.testing.assert_allclose(arm.jacobian_dot(q, dq), fd, rtol=0, atol=FD_TOL)


# ------------------------------------------------------------------ regressors


def test_dynamic_regressor_identity(arm: ArmModel) -> None:
    """Y_d(q, dq, dqr, ddqr) theta_d = H ddqr + C(q, dq) dqr + g with dq != dqr (Property 4)."""
    worst = worst_full = 0.0
    for q, dq, dqr, ddqr in _states(arm.n, seed=6):
        H, C, g = arm.mass_matrix(q), arm.coriolis(q, dq), arm.gravity(q)
        target = H @ ddqr + C @ dqr + g
        worst = max(worst, np.abs(arm.regressor(q, dq, dqr, ddqr) @ arm.theta_d - target).max())
        full = arm.full_regressor(q, dq, dqr, ddqr) @ arm.theta_full
        worst_full = max(worst_full, np.abs(full - target).max())
        # The test discriminates: the matrix C is not symmetric, and the Coriolis term at (dq, dqr)
        # is not the one at (dqr, dqr) that a regressor built from W(q, dqr, ddqr) would give.
        assert np.abs(C - C.T).max() > 1e-3
        assert np.abs(C @ dqr - arm.coriolis(q, dqr) @ dqr).max() > 1e-3
    assert worst < TAU_TOL  # measured 3e-14 (arm2), 1e-13 (arm3) N m
    assert worst_full < TAU_TOL


def test_polarisation_matches_design_recipe(arm: ArmModel) -> None:
    """The three-call polarisation equals DESIGN.md's five-call one."""
    import pinocchio as pin

    def torque_regressor(q, v, a):
        return pin.computeJointTorqueRegressor(arm.model, arm.data, q, v, a).copy()

    z = np.zeros(arm.n)
    for q, dq, dqr, ddqr in _states(arm.n, seed=7):
        Yg = torque_regressor(q, z, z)
        YM = torque_regressor(q, z, ddqr) - Yg
        Yc = [torque_regressor(q, x, z) - Yg for x in (dq + dqr, dq, dqr)]
        design = YM + (Yc[0] - Yc[1] - Yc[2]) / 2 + Yg
        np.testing.assert_allclose(arm.full_regressor(q, dq, dqr, ddqr), design, rtol=0, atol=1e-12)


def test_coriolis_is_christoffel(arm: ArmModel) -> None:
    """dH/dt - 2 C is skew-symmetric (Property 3), and C(q, dq) dq is rnea's velocity term."""
    for q, dq, *_ in _states(arm.n, seed=8):
        C = arm.coriolis(q, dq)
        dH = (arm.mass_matrix(q + FD_STEP * dq) - arm.mass_matrix(q - FD_STEP * dq)) / (2 * FD_STEP)
        N = dH - 2 * C
        np.testing.assert_allclose(N, -N.T, rtol=0, atol=FD_TOL)
        velocity_term = arm.rnea(q, dq, np.zeros(arm.n)) - arm.gravity(q)
        np.testing.assert_allclose(C @ dq, velocity_term, rtol=0, atol=TAU_TOL)


def test_base_parameters(arm: ArmModel) -> None:
    """theta_d: 3 identifiable parameters per link (planar, vertical), the Table 2 combinations.

    Kept per link k: first moments mc_x (along the link), mc_z (across it, in the plane) and the
    inertia about the hinge at the joint, I_yy; the masses of links 2..n are folded into link k-1.
    """
    p = TABLE2[arm.name]
    m, L, r, Ic = (np.array(p[k]) for k in "mlrI")  # Table 2
    n = arm.n
    assert arm.columns.size == 3 * n == arm.theta_d.size
    expected_names = []
    expected = []
    for k in range(n):
        outboard = m[k + 1 :].sum()  # mass carried at the tip of link k [kg]
        expected_names += [f"mc_x_{k + 1}", f"mc_z_{k + 1}", f"I_yy_{k + 1}"]
        expected += [
            m[k] * r[k] + outboard * L[k],
            0.0,
            Ic[k] + m[k] * r[k] ** 2 + outboard * L[k] ** 2,
        ]
    assert arm.parameter_names == tuple(expected_names)
    np.testing.assert_allclose(arm.theta_d, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(arm.grouping @ arm.theta_full, arm.theta_d, rtol=0, atol=0)
    # the kept columns are a basis: full column rank over random states
    rows = [arm.regressor(*s) for s in _states(n, seed=9)]
    assert np.linalg.matrix_rank(np.vstack(rows)) == 3 * n


def test_kinematic_regressor_identity(arm: ArmModel) -> None:
    """J(q) y = Y_k(q, y) theta_k with theta_k the link lengths (Property 2), and its closed form."""
    for q, _, y, _ in _states(arm.n, seed=10):
        Yk = arm.kinematic_regressor(q, y)
        np.testing.assert_allclose(Yk @ arm.theta_k, arm.jacobian(q) @ y, rtol=0, atol=POS_TOL)
        phi, s = np.cumsum(q), np.cumsum(y)
        np.testing.assert_allclose(Yk, [-np.sin(phi) * s, np.cos(phi) * s], rtol=0, atol=POS_TOL)


# ------------------------------------------------------------------ the paper's closed forms


def test_pinocchio_matches_tables_3_to_6(arm: ArmModel) -> None:
    """H, C and g from Pinocchio are Tables 3-6 of seed 004 with Table 2's parameters."""
    worst = {"H": 0.0, "C": 0.0, "g": 0.0}
    for q, dq, *_ in _states(arm.n, seed=11):
        H, C, g = _paper_hcg(arm.name, q, dq)
        worst["H"] = max(worst["H"], np.abs(arm.mass_matrix(q) - H).max())
        worst["C"] = max(worst["C"], np.abs(arm.coriolis(q, dq) - C).max())
        worst["g"] = max(worst["g"], np.abs(arm.gravity(q) - g).max())
    assert worst["H"] < M_TOL, worst  # measured 2e-15 (arm2), 4e-15 (arm3) kg m^2
    assert worst["C"] < M_TOL, worst  # [kg m^2/s]; measured 4e-15
    assert worst["g"] < TAU_TOL, worst  # measured 7e-15 (arm2), 1.4e-14 (arm3) N m
