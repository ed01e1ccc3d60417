"""The arm plants of seed 004 (formation_mj.plants.arms): MuJoCo arms against the rigid-body oracle (1b).

The team is the paper's §4 Example 1: 14 arms, robots 1-3 and 7-10 two-link, 4-6 and 11-14 three-link,
all bases at the origin, from the paper's initial angles and rates. Without control these arms swing
hard: within 0.5 s the joint rates reach 18 rad/s and the accelerations 245 rad/s^2 (robot 5).

Integrators and the tolerances they give:
- IdealArms: classical RK4 on Pinocchio's aba, global error O(h^4) (measured 3.5e-9 rad at h = 1 ms
  against h = 0.1 ms, 0.5 s).
- MuJoCo with ``integrator="RK4"`` is the same Butcher tableau on the same dynamics (mj_forward equals
  Pinocchio to ~1e-14): the two plants agree to round-off (measured 3e-15 rad, 4e-14 rad/s).
- The arena's ``implicitfast`` integrator: the arms have no damping and no velocity-dependent
  actuator force, so it reduces to semi-implicit (symplectic) Euler, first order (it gives the same
  bits as ``mjINT_EULER`` here). At the arena's 2 ms it is 0.059 rad off the oracle after 0.5 s and the
  error halves with h (0.030 rad at 1 ms). Each step's local error is about h^2/2 |ddq|, so over
  T / h steps, without amplification, the global error is about (h/2) T max|ddq| = 0.12 rad at 2 ms.
"""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from naming import unnamed_elements

from formation_mj.dynamics import ArmModel
from formation_mj.errors import DivergenceError
from formation_mj.observations import ArmObservation
from formation_mj.plants import scene
from formation_mj.plants.arms import IdealArms, MujocoArms, compose_arms

# Seed 004, §4 Example 1.
MODELS = ["arm2"] * 3 + ["arm3"] * 3 + ["arm2"] * 4 + ["arm3"] * 4
Q0 = [
    [5, -1], [5, 6], [5, 12], [5, -1, 13], [5, 5, 1], [5, 6, 6], [11, 6],
    [4, 8], [4, 14], [5, 24], [4, 1, 13], [4, 1, 19], [4, 7, 1], [4, 2, 5],
]  # fmt: skip
DQ0 = [[1, 2] if len(q) == 2 else [1, 2, 3] for q in Q0]
N = len(MODELS)
DOFS = tuple(len(q) for q in Q0)
PERIOD = 0.01  # [s] control period used here
T = 0.5  # [s]
ARM = {name: ArmModel(name) for name in ("arm2", "arm3")}
ZERO = [np.zeros(n) for n in DOFS]


def _mujoco(timestep: float | None = None, integrator: int | None = None, **kwargs) -> MujocoArms:
    model = compose_arms(MODELS)
    if timestep is not None:
        model.opt.timestep = timestep
    if integrator is not None:
        model.opt.integrator = integrator
    substeps = round(PERIOD / model.opt.timestep)
    return MujocoArms(model, N, PERIOD, substeps, **kwargs)


def _run(plant, duration: float, torque=None) -> ArmObservation:
    torque = ZERO if torque is None else torque
    while plant.time < duration - 1e-9:
        plant.actuate(torque)
        plant.advance()
    return plant.observe()


def _flat(joints) -> np.ndarray:
    return np.concatenate(joints)


def test_paper_team_compiles_every_element_named_and_plants_agree_on_the_interface():
    model = compose_arms(MODELS)
    assert model.nq == model.nv == model.nu == sum(DOFS) == 35
    assert unnamed_elements(model) == []
    for i, name in enumerate(MODELS):  # robot i is the model asked for
        assert model.joint(f"r{i + 1}/joint{ARM[name].n}").id >= 0
    # the arms' geoms never collide: not with each other, not with the floor
    arm_geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith("r")]
    assert not model.geom_contype[arm_geoms].any() and not model.geom_conaffinity[arm_geoms].any()

    mj = MujocoArms(model, N, PERIOD, 5, Q0, DQ0)
    ideal = IdealArms(MODELS, Q0, DQ0, PERIOD, 5)
    for plant in (mj, ideal):
        assert plant.n == N and plant.dofs == DOFS and plant.max_acceleration == np.inf
        np.testing.assert_array_equal(plant.actuate(ZERO), np.ones(N))
        obs = plant.observe()
        assert [q.shape for q in obs.q] == [(n,) for n in DOFS]
        assert obs.x.shape == obs.dx.shape == (N, 2)
        np.testing.assert_array_equal(_flat(obs.q), _flat(Q0))
        np.testing.assert_array_equal(_flat(obs.dq), _flat(DQ0))
    # the task space is (1a) in the chassis frame: same in both plants, and h(q) of ArmModel
    a, b = mj.observe(), ideal.observe()
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.dx, b.dx, rtol=0, atol=1e-12)
    for i, name in enumerate(MODELS):
        np.testing.assert_allclose(a.x[i], ARM[name].end_effector(np.array(Q0[i])), atol=1e-13)
    with pytest.raises(ValueError, match="R4 has 3 joints"):
        mj.actuate([np.zeros(2)] * N)


def test_compose_takes_one_model_per_robot_or_one_for_all():
    model = scene.compile_scene(scene.compose(["arm2", "arm3"], np.zeros((2, 3)), freejoint=False))
    assert model.njnt == 5 and model.joint("r2/joint3").id == 4
    single = scene.compile_scene(scene.compose("arm3", np.zeros((2, 3)), freejoint=False))
    assert single.njnt == 6
    with pytest.raises(ValueError, match="3 robot models for 2 poses"):
        scene.compose(["arm2"] * 3, np.zeros((2, 3)), freejoint=False)


def test_mujoco_rk4_reproduces_the_ideal_plant_to_round_off():
    """Same tableau, same dynamics: any gap is round-off (measured 3e-15 rad, 4e-14 rad/s)."""
    h = 0.002
    mj = _mujoco(h, mujoco.mjtIntegrator.mjINT_RK4, q0=Q0, dq0=DQ0)
    ideal = IdealArms(MODELS, Q0, DQ0, PERIOD, round(PERIOD / h))
    a, b = _run(mj, T), _run(ideal, T)
    assert mj.physics_steps == ideal.physics_steps == round(T / h)
    assert mj.time == pytest.approx(ideal.time, abs=1e-12)
    np.testing.assert_allclose(_flat(a.q), _flat(b.q), rtol=0, atol=1e-11)
    np.testing.assert_allclose(_flat(a.dq), _flat(b.dq), rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.dx, b.dx, rtol=0, atol=1e-10)
    assert np.abs(_flat(b.dq)).max() > 10  # the test is not trivial: the arms swing hard


def test_arena_integrator_is_first_order_within_its_error_estimate():
    """implicitfast = semi-implicit Euler here: error ~ c h, below (h/2) T max|ddq|."""
    oracle = _flat(_run(IdealArms(MODELS, Q0, DQ0, PERIOD, 10), T).q)  # RK4, h = 1 ms: 3.5e-9 rad
    errors = {}
    for h in (0.002, 0.001):
        mj = _mujoco(h, q0=Q0, dq0=DQ0)
        assert mj.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        worst_acc = 0.0
        while mj.time < T - 1e-9:
            mj.actuate(ZERO)
            mj.advance()
            worst_acc = max(worst_acc, np.abs(mj.data.qacc).max())
        errors[h] = np.abs(_flat(mj.observe().q) - oracle).max()
        assert errors[h] < 0.5 * h * T * worst_acc  # measured 0.059 < 0.12 rad at 2 ms
    assert errors[0.002] / errors[0.001] == pytest.approx(2.0, rel=0.1)  # first order: 1.99


def test_ideal_plant_conserves_energy_to_rk4_accuracy():
    """No torque, no disturbance: kinetic + potential energy drifts as h^4 (15.4x per halving)."""
    drift = {}
    for h in (0.002, 0.001):
        plant = IdealArms(MODELS, Q0, DQ0, PERIOD, round(PERIOD / h))

        def energy(p=plant):
            return np.array(
                [
                    pin.computeKineticEnergy(a.model, a.data, q, dq)
                    + pin.computePotentialEnergy(a.model, a.data, q)
                    for a, q, dq in zip(p.arms, p.q, p.dq, strict=True)
                ]
            )

        start, worst = energy(), 0.0
        while plant.time < T - 1e-9:
            plant.actuate(ZERO)
            plant.advance()
            worst = max(worst, np.abs(energy() - start).max())
        drift[h] = worst
    assert drift[0.001] < 1e-6  # [J], of up to 30 J; measured 1.1e-7
    assert 12 < drift[0.002] / drift[0.001] < 20  # 2^4 = 16


def _gravity(q0) -> list[np.ndarray]:
    return [ARM[name].gravity(np.array(q, float)) for name, q in zip(MODELS, q0, strict=True)]


def test_gravity_compensation_holds_the_arms_still_and_mu_is_a_joint_force():
    """u = g(q) holds every arm at rest for 1 s; with a disturbance mu, u = g - mu does (1b)."""
    rng = np.random.default_rng(4)
    mu = [rng.uniform(-1.0, 1.0, n) for n in DOFS]  # the paper: elements drawn from [-1, 1]
    g = _gravity(Q0)
    held = [gi - mi for gi, mi in zip(g, mu, strict=True)]
    for plant, torque in (
        (_mujoco(q0=Q0), g),  # the arena's implicitfast at 2 ms
        (_mujoco(q0=Q0, disturbance=mu), held),
        (IdealArms(MODELS, Q0, None, PERIOD, 5, disturbance=mu), held),
    ):
        obs = _run(plant, 1.0, torque)
        assert np.abs(_flat(obs.q) - _flat(Q0)).max() < 1e-6  # measured 0 rad (rates ~1e-14 rad/s)
        assert np.abs(_flat(obs.dq)).max() < 1e-6
    # and the disturbance does push: u = g with mu accelerates by H^-1 mu, as (1b) says
    mj = _mujoco(q0=Q0)
    mj.set_disturbance(mu)
    mj.actuate(g)
    mujoco.mj_forward(mj.model, mj.data)
    expected = [
        ARM[name].forward_dynamics(np.array(q, float), np.zeros(len(q)), gi + mi)
        for name, q, gi, mi in zip(MODELS, Q0, g, mu, strict=True)
    ]
    np.testing.assert_allclose(mj.data.qacc, _flat(expected), rtol=0, atol=1e-10)
    assert np.abs(mj.data.qacc).min() > 1e-3


def test_divergence_names_step_time_and_robot():
    mj = _mujoco(q0=Q0, dq0=DQ0)
    torque = [t.copy() for t in ZERO]
    torque[4][1] = np.nan  # robot R5: MuJoCo refuses the ctrl with a warning
    mj.actuate(torque)
    match = r"physics step 1, from t = 0\.0000 s, R5 \(joint r5/joint2\): .*BADCTRL"
    with pytest.raises(DivergenceError, match=match):
        mj.advance()

    mj = _mujoco(q0=Q0, dq0=DQ0)
    mj.actuate(ZERO)
    mj.advance()
    mj.data.qvel[mj.model.joint("r12/joint2").dofadr[0]] = np.inf  # robot R12 blows up
    # no auto-reset: the time keeps counting; the first step of the period fails, on R12's dof
    match = r"physics step 6, from t = 0\.0100 s, R12 \(joint r12/joint2\): .*QVEL at DOF"
    with pytest.raises(DivergenceError, match=match):
        mj.advance()

    ideal = IdealArms(MODELS, Q0, DQ0, PERIOD, 4)
    torque = [t.copy() for t in ZERO]
    torque[8][0] = np.nan
    ideal.actuate(torque)
    with pytest.raises(DivergenceError, match=r"RK4 step 4, t = 0\.0100 s, robot R9"):
        ideal.advance()
