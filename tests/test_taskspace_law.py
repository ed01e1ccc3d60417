"""Seed 004's law: kinematic identities, the estimators' sliding surfaces, the exact reference
acceleration, Theorem 2's Lyapunov function, the graphs of the three cases, and bad input."""

import math
from pathlib import Path

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.cli import main
from formation_mj.dynamics import ArmModel
from formation_mj.errors import DivergenceError
from formation_mj.evaluate import judge
from formation_mj.graph import containment_weights
from formation_mj.leaders import CircularOrbit
from formation_mj.papers.taskspace.law import (
    ArmController,
    SlidingModeEstimators,
    formation_targets,
    without_master,
)
from formation_mj.papers.taskspace.metrics import lyapunov_v1
from formation_mj.runner import run

CASES = {"a": np.full(6, 1 / 6), "b": np.eye(6)[1], "c": np.eye(6)[2]}


def _case(name: str):
    s = spec.load(f"taskspace-case-{name}")
    return s, s.law.adjacency(s.robots.n), np.array(s.law.pinning), np.array(s.law.offsets)


@pytest.mark.parametrize("name", ["arm2", "arm3"])
def test_link_frames_give_the_kinematic_regressor_and_the_jacobian(name):
    arm = ArmModel(name)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, y = rng.uniform(-4, 4, (2, arm.n))
        U, S = arm.link_frames(q)
        R = np.array([-U[1], U[0]])
        np.testing.assert_allclose(R * (S @ y), arm.kinematic_regressor(q, y), atol=1e-14)
        np.testing.assert_allclose((R * arm.link_lengths) @ S, arm.jacobian(q), atol=1e-14)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_scenario_graphs_give_the_cases_gamma(case):
    """Fig. 4 (a)-(c): gamma = -L3^-1 L2 of the scenario's own edges, computed, not typed."""
    s, w, _, _ = _case(case)
    gamma = containment_weights(w, s.law.masters)
    np.testing.assert_allclose(gamma, np.tile(CASES[case], (8, 1)), atol=1e-12)


@pytest.mark.parametrize("case", sorted(CASES))
def test_position_bounds_are_half_the_closest_places(case):
    """The claims' tolerance is derived from the configuration, not chosen per case."""
    s, w, _, off = _case(case)
    gamma = containment_weights(w, s.law.masters)
    places = formation_targets(np.zeros((14, 2)), np.zeros(2), off, gamma)
    places[6:] = off[6:] + gamma @ places[:6]
    gaps = np.linalg.norm(places[:, None] - places[None], axis=-1)[np.triu_indices(14, 1)]
    bounds = {c.id: c.bound for c in s.claims}
    for claim in ("positions-agree", "formation-achieved"):
        assert bounds[claim] == pytest.approx(gaps.min() / 2, rel=2e-3)


def _run_estimators(case: str, scheme: str, h: float, duration: float):
    _, w, b, off = _case(case)
    est = SlidingModeEstimators(w, b, off, np.full(3, 800.0), np.zeros((14, 3)), scheme)
    leader = CircularOrbit()
    for k in range(round(duration / h)):
        est.step(k * h, h, leader)
    return est, containment_weights(w, 6), off, leader(duration)


@pytest.mark.parametrize("case", sorted(CASES))
def test_implicit_estimators_reach_the_exact_consensus(case):
    """Theorem 1 for (9)-(10), (18)-(19): sigma = 0 in finite time; on the surface the estimates
    are x_0 + delta_i, eta_i + sum gamma_j x-hat_j (Table 1, step 2) and beta stops growing."""
    est, gamma, off, (x0, v0, a0) = _run_estimators(case, "implicit", 1e-3, 6.0)
    beta = est.beta.copy()
    target = formation_targets(est.x, x0, off, gamma)
    np.testing.assert_allclose(est.x, target, atol=1e-12)
    np.testing.assert_allclose(est.v, np.tile(v0, (14, 1)), atol=1e-12)
    np.testing.assert_allclose(est.a, np.tile(a0, (14, 1)), atol=1e-12)
    leader = CircularOrbit()
    for k in range(500):
        est.step(6.0 + k * 1e-3, 1e-3, leader)
    np.testing.assert_allclose(est.beta, beta, rtol=1e-12)


def test_explicit_estimators_chatter_in_proportion_to_the_step():
    """Forward Euler of sgn: a chattering band about beta h d_i wide, so ten times the step gives
    about ten times the band (between 4 and 25 allows for beta, which grows with the band); at
    1 ms, beta' ~ Gamma (beta h d_i)^2 outruns the band and the adaptive gain escapes."""
    bands = []
    for h in (3e-4, 3e-5):  # both on their bands by 0.5 s; 0.75 s keeps the test short
        est, gamma, off, (x0, _, _) = _run_estimators("a", "explicit", h, 0.75)
        bands.append(np.abs(est.x - formation_targets(est.x, x0, off, gamma)).max())
    assert 4.0 < bands[0] / bands[1] < 25.0
    with np.errstate(all="ignore"):
        est, *_ = _run_estimators("a", "explicit", 1e-3, 1.5)
    assert not (np.abs(est.beta[:, 0]) < 1e6).all()


@pytest.mark.parametrize(("name", "jdot"), [("arm2", True), ("arm3", True), ("arm3", False)])
def test_reference_acceleration_is_the_derivative_of_the_reference_velocity(name, jdot):
    """(13b) is d/dt of (12) along the motion, J-hat's estimates moving at their rate (14b)."""
    arm = ArmModel(name)
    n = arm.n
    c = ArmController(
        arm, 0.2, 8.0, 55.0, 55.0, 55.0, [0.9, 0.7, 0.5][:n], redundancy_gain=0.9 * (n > 2),
        jdot_adaptation=jdot,
    )  # fmt: skip
    rng = np.random.default_rng(3)
    q0, dq0, ddq0 = rng.uniform(-1.5, 1.5, (3, n))
    x_hat0, v0, a0 = rng.uniform(-1, 1, (3, 2))

    def at(t, theta_k):
        q, dq = q0 + dq0 * t + 0.5 * ddq0 * t * t, dq0 + ddq0 * t
        x, dx = arm.end_effector(q), arm.jacobian(q) @ dq
        xh, vh = x_hat0 + v0 * t + 0.5 * a0 * t * t, v0 + a0 * t  # x-hat' = v-hat, v-hat' = a-hat
        return c.reference(q, dq, x, dx, xh, vh, a0, theta_k)

    _, ddq_r, dtheta = at(0.0, c.theta_k)
    eps = 2e-7  # central differences: error eps^2 f'''/6, ~1e-5 of |ddq_r| ~ 1e3 here at 1e-5
    ahead = at(eps, c.theta_k + eps * dtheta if jdot else c.theta_k)[0]
    behind = at(-eps, c.theta_k - eps * dtheta if jdot else c.theta_k)[0]
    np.testing.assert_allclose((ahead - behind) / (2 * eps), ddq_r, rtol=1e-6, atol=1e-6)


TWO_ARMS = """
name = "two-arms"
title = "one master, one slave"
notes = ""
[paper]
seed = "004"
citation = "test"
section = "test"
[run]
duration = 6.0
control_period = 0.01
record_period = 0.01
[robots]
models = ["arm2", "arm2"]
initial_q = [[-0.6, 1.2], [-0.9, 1.6]]
initial_dq = [[0.0, 0.0], [0.0, 0.0]]
disturbance_bound = 1.0
[law]
kind = "taskspace"
masters = 1
pinning = [1.0]
edges = [{ from = 1, to = 2, w = 1.0 }]
offsets = [[0.0, 0.0], [0.2, 0.2]]
alpha_master = 0.5
alpha_slave = 0.5
gamma_beta = 800.0
K = 8.0
gamma_k = 5.0
gamma_d = 5.0
gamma_mu = 5.0
theta_k0 = { arm2 = [1.2, 1.4] }
[[claims]]
id = "estimates-bounded"
signal = "lyapunov_rise"
check = "max_at_most"
bound = 1e-4
source = "Theorem 2"
"""


def _write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "two-arms.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_theorem2_lyapunov_function_does_not_grow_after_the_surface(tmp_path, plant):
    """V_1i (16) with the true H, theta_d, mu: V_1' = -s^T K s once the estimators slide, so the
    V_1 never climbs back above its running minimum (to the integrator's tolerance; on MuJoCo,
    where the law is a digital controller, to first order in its period: at most 0.25 ms here,
    where 1 ms lets V_1 rise by 1.2e-4)."""
    sets = ["law.step_max=0.00025"] if plant == "mujoco" else []
    result = run(spec.load(_write(tmp_path, TWO_ARMS), sets), plant)
    outcome = judge(result)
    t1 = outcome.metrics["estimator_settling_s"]
    assert 0 < t1 < 3.0
    assert outcome.metrics["lyapunov_rise_max"] <= 1e-4
    assert outcome.claims[0].passed
    v1 = lyapunov_v1(result)
    k1 = np.searchsorted(result.recording.t, t1)
    assert (v1[-1] < 0.999 * v1[k1]).all()  # it does fall: -s^T K s is not zero along the run
    assert outcome.series["position_agreement"][-1] < outcome.series["position_agreement"][0]


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_the_digital_controller_at_the_papers_gains_diverges_naming_time_and_robot(plant):
    """§4's gains and initial values at a fixed 10 ms period: the start-up transient needs
    periods of nanoseconds, and held torques blow up within the first periods."""
    s = spec.load("taskspace-case-a", ["law.controller=digital", "law.period=0.01"])
    with pytest.raises(
        DivergenceError, match=rf"{plant} plant diverged in \[\d\.\d+, \d\.\d+\] s, robot R1:"
    ):
        run(s, plant, duration=2.0)


def test_master_failure_drops_its_edges_and_reweights_the_slaves():
    s = spec.load("taskspace-master-failure")
    w = s.law.adjacency(s.robots.n)
    after = containment_weights(without_master(w, s.law.failure.master - 1), s.law.masters)
    expected = np.full(6, 1 / 5)
    expected[s.law.failure.master - 1] = 0.0
    np.testing.assert_allclose(after, np.tile(expected, (8, 1)), atol=1e-12)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        ("edges = [{ from = 1, to = 2, w = 1.0 }]", None),
        ("edges = [{ from = 2, to = 1, w = 1.0 }]", "law.edges.0"),  # a master hears a slave
        ("edges = [{ from = 1, to = 2, w = -1.0 }]", "law.edges.0.w"),
        ("initial_q = [[-0.6, 1.2], [-0.9, 1.6, 0.0]]", "robots.initial_q.1"),
        ("pinning = [1.0, 1.0]", "law.pinning"),
        ("theta_k0 = { arm3 = [1.2, 1.4, 1.0] }", "law.theta_k0"),
        ("K = 0.0", "law.K"),
    ],
)
def test_bad_taskspace_files_name_the_key(tmp_path, capsys, edit, key):
    field = edit.split(" = ")[0]
    lines = [edit if line.startswith(field + " = ") else line for line in TWO_ARMS.splitlines()]
    path = _write(tmp_path, "\n".join(lines))
    out = tmp_path / "out"
    code = main(["run", path, "--duration", "0.01", "--out", str(out)])
    err = capsys.readouterr().err
    if key is None:
        assert code == 0
        return
    assert code == 2
    assert err.count("\n") == 1 and key in err and path in err
    assert not out.exists()


def test_leader_derivatives_are_consistent():
    leader = CircularOrbit()
    eps = 1e-6
    for t in (0.0, 3.3, 17.0):
        x_p, v_p, _ = leader(t + eps)
        x_m, v_m, _ = leader(t - eps)
        _, v, a = leader(t)
        np.testing.assert_allclose((x_p - x_m) / (2 * eps), v, atol=1e-9)
        np.testing.assert_allclose((v_p - v_m) / (2 * eps), a, atol=1e-9)
    assert math.isclose(np.linalg.norm(leader(1.0)[1]), 0.2)


def test_remark8_slaves_follow_the_masters_measured_end_effectors(tmp_path):
    """Remark 8: with the masters' measured x_j in eps_i, the slave's position estimate sits at
    eta_i + x_1 (measured) once on its surface, not at eta_i + x-hat_1."""
    text = TWO_ARMS.replace("duration = 6.0", "duration = 3.0").replace(
        "[[claims]]", 'slave_reference = "measured"\n[[claims]]'
    )
    result = run(spec.load(_write(tmp_path, text)), "ideal")
    cols = result.recording.columns
    eta = np.array([0.2, 0.2])
    late = result.recording.t >= 2.0
    gap = np.linalg.norm(cols["x_hat"][late, 1] - (eta + cols["x"][late, 0]), axis=1)
    # x_1 is measured at every estimator step (1 ms) and the slave's estimate moves one step
    # behind: at most |dx_1/dt| h, under a millimetre here
    assert gap.max() < 1e-3
    master_gap = np.linalg.norm(cols["x_hat"][late, 1] - (eta + cols["x_hat"][late, 0]), axis=1)
    assert master_gap.max() > 10 * gap.max()  # not the estimate-based target of (18)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("gamma_mu = 5.0", "gamma_mu = 5.0\nestimator_step = 0.003", "law.estimator_step"),
        ('models = ["arm2", "arm2"]', 'models = ["point", "arm2"]', "robots.models.0"),
        ("[[claims]]", "failure = { master = 1, time = 1.0 }\n[[claims]]", "law.failure.master"),
    ],
)
def test_more_bad_taskspace_files(tmp_path, capsys, old, new, key):
    path = _write(tmp_path, TWO_ARMS.replace(old, new))
    assert main(["run", path, "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and key in err


def test_redundancy_targets_are_the_nearest_representatives():
    """lambda_i aims at pi/3 + 2 pi k nearest q_i2(0): robot 6 (q_62 = 6 rad) at pi/3 + 2 pi, so
    it does not fold through q_62 = pi; the 2-link arms have no lambda."""
    from formation_mj.papers.taskspace.kind import params as taskspace_params
    from formation_mj.papers.taskspace.law import nearest_target

    assert nearest_target(math.pi / 3, 6.0) == pytest.approx(math.pi / 3 + 2 * math.pi)
    assert nearest_target(math.pi / 3, -1.0) == pytest.approx(math.pi / 3)
    s = spec.load("taskspace-case-a")
    params = taskspace_params(s.law, s.robots)
    for q0, kw in zip(s.robots.initial_q, params.controllers, strict=True):
        if len(q0) == 3:
            assert abs(kw["redundancy_target"] - q0[1]) <= math.pi
            assert kw["redundancy_target"] % (2 * math.pi) == pytest.approx(math.pi / 3)


def test_the_compiled_estimators_reproduce_the_numpy_estimators_to_rounding():
    """The estimators were NumPy before their kernel (BLAS products, here sums in order): over
    1 s of 1-ms steps of case a, with and without a master's failure at 0.5 s (Corollary 2), the
    estimates agree with the NumPy estimators' (tests/data) to a few units in the last place of
    their metres, the gains and the surface flags exactly."""
    from formation_mj import runner

    old = np.load(Path(__file__).parent / "data" / "taskspace-estimators-numpy.npz")
    for name in ("taskspace-case-a", "taskspace-master-failure"):
        over = ["law.failure.time=0.5"] if "failure" in name else []
        law, _ = runner.setup(spec.load(name, over), "ideal", 0)
        law.estimate(1.0)
        assert np.abs(law._grid[::10] - old[name]).max() <= 8 * np.finfo(float).eps * 2.0, name
        np.testing.assert_array_equal(law._beta[::10], old[f"{name}-beta"])
        np.testing.assert_array_equal(law._surface[::10], old[f"{name}-surface"])
