"""Seed 001 law: identities of its parts, and the ideal closed loop against Theorem 1's error dynamics."""

from pathlib import Path

import numpy as np
import pytest

from formation_mj import runner, spec
from formation_mj.errors import DivergenceError
from formation_mj.graph import FormationGraph
from formation_mj.leaders import Quadrifolium
from formation_mj.papers.tvf import kernel
from formation_mj.papers.tvf.kind import build
from formation_mj.papers.tvf.law import eta_hat
from formation_mj.runner import run

DATA = Path(__file__).parent / "data"


def quadrifolium(t, a, w):
    """m(t) of §5 and its derivatives (lobe length a [m], rate w [rad/s])."""
    return Quadrifolium(a, w)(t)


# Followers placed near their slots (R5 leads from m(0) = 0, heading 0), so no pair enters the field
# and every error obeys e' = -k tanh(e), eq. (17), exactly in continuous time.
NEAR_SLOTS = (
    "robots.initial_poses=[[-0.95,-0.10,0.1],[-1.0,0.45,-0.1],[-0.4,0.65,0.0],"
    "[-0.35,-0.55,0.2],[-0.25,0.05,0.0]]"
)


def test_quadrifolium_derivatives_match_finite_differences():
    h = 1e-5
    for t in np.linspace(0, 80, 17):
        _, dm, ddm = quadrifolium(t, 4.0, 2 * np.pi / 80)
        mp, dmp, _ = quadrifolium(t + h, 4.0, 2 * np.pi / 80)
        mm, dmm, _ = quadrifolium(t - h, 4.0, 2 * np.pi / 80)
        np.testing.assert_allclose((mp - mm) / (2 * h), dm, atol=1e-8)
        np.testing.assert_allclose((dmp - dmm) / (2 * h), ddm, atol=1e-8)
    # the curve closes on itself after one period and passes through the origin at t = 0
    np.testing.assert_allclose(quadrifolium(80.0, 4.0, 2 * np.pi / 80)[0], [0, 0], atol=1e-12)


def _front(poses, ell):
    return poses[:, :2] + ell * np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], 1)


def test_leader_command_moves_its_front_point_as_eq_23_asks():
    """A_n(theta_n) [v_n, w_n] = -k_m tanh(alpha_n - m) + m' (no robot within d), eqs. (3), (23)."""
    from formation_mj.observations import PoseObservation

    s = spec.load("tvf-quadrifolium")
    law = build(s.law, s.robots, 0.01, np.random.default_rng(0))
    ell, h, t = s.law.front_point, 1e-7, 3.0
    rng = np.random.default_rng(1)
    poses = np.array(s.robots.initial_poses) + rng.normal(0, 0.05, (5, 3))
    poses[4] += [0.4, 0.7, 2.0]  # the leader far from the others, turned
    obs = PoseObservation(poses[None], rng.normal(size=(1, 5, 2)))  # a batch of one run
    command, signals = law.step(t, obs)
    assert not signals["field_active"][0, 4]
    v, w = command[0, 4]
    moved = poses[4] + h * np.array([v * np.cos(poses[4, 2]), v * np.sin(poses[4, 2]), w])
    velocity = (_front(moved[None], ell) - _front(poses[4:5], ell))[0] / h
    m, dm, _ = quadrifolium(t, 4.0, 2 * np.pi / 80)
    np.testing.assert_allclose(
        velocity, -2.0 * np.tanh(_front(poses[4:5], ell)[0] - m) + dm, atol=1e-5
    )


def repulsion(alpha: np.ndarray, d: float, epsilon: float) -> tuple[np.ndarray, np.ndarray]:
    """beta_i of (20)-(22) and whether robot i is in a field, from the law's kernel alone: no
    gains, no formation, the last robot the leader at its own m, every heading 0 (so that the
    command (v, w) is (beta_x, beta_y / l))."""
    n, ell = len(alpha), 0.1
    poses = np.zeros((1, n, 3))
    poses[0, :, :2] = alpha - [ell, 0.0]
    own = np.empty((1, n, 6))
    kernel.messages(poses, np.zeros((1, n, 2)), np.array([ell]), own)
    outs = [np.empty((1, n, 2)) for _ in range(3)] + [np.empty((1, n)) for _ in range(2)]
    field = np.empty((1, n), dtype=bool)
    one = lambda x: np.array([x])  # noqa: E731
    kernel.control(own, np.zeros((1, n, n, 6)), np.zeros((1, n, n)), np.zeros((1, n, 2)),
                   np.zeros((1, n)), one(ell), one(d), one(epsilon), n - 1, False,
                   own[:, n - 1, :2].copy(), np.zeros((1, 2)), one(0.0), one(0.0), *outs, field)  # fmt: skip
    command = outs[0][0]
    return np.column_stack([command[:, 0], command[:, 1] * ell]), field[0]


def test_repulsion_is_zero_outside_d_and_an_unstable_focus_inside():
    alpha = np.array([[0.0, 0.0], [0.2, 0.1], [3.0, 0.0]])
    beta, inside = repulsion(alpha, d=0.3, epsilon=10.0)
    np.testing.assert_array_equal(inside, [True, True, False])
    np.testing.assert_array_equal(beta[2], [0.0, 0.0])
    diff = alpha[0] - alpha[1]
    np.testing.assert_allclose(beta[0], 10.0 * np.array([diff[0] - diff[1], diff[0] + diff[1]]))
    # sigma' of eq. (28)-(29) from the fields alone: d/dt ||a0 - a1||^2 = 4 eps ||a0 - a1||^2 > 0
    np.testing.assert_allclose(2 * diff @ (beta[0] - beta[1]), 4 * 10.0 * diff @ diff)


def test_paper_graph_matrix_and_eta_hat():
    s = spec.load("tvf-quadrifolium")
    p = build(s.law, s.robots, 0.01, None).p
    expected = np.array(
        [
            [1, -1, 0, 0, 0],
            [-0.5, 1, -0.5, 0, 0],
            [0, 0, 1, -1, 0],
            [0, 0, -0.5, 1, -0.5],
            [0, 0, 0, 0, 1],
        ]
    )
    np.testing.assert_array_equal(p.graph.pinned_laplacian, expected)  # A = Lambda L + Gamma
    bounds = eta_hat(p)
    a_inv = np.linalg.inv(expected)
    assert bounds["norm_A_inv"] == pytest.approx(np.linalg.norm(a_inv, 2), rel=1e-12)
    assert bounds["eta_m"] == pytest.approx(
        2 * 4.0 * 2 * np.pi / 80, rel=1e-6
    )  # max ||m'|| = 2 a w
    k_star, n = 3.0, 5
    eta_star = max(bounds["eta_m"], bounds["eta_c"])
    assert bounds["eta_hat"] == pytest.approx(
        np.linalg.norm(a_inv, 2) * (k_star * np.sqrt(2 * n) + eta_star * np.sqrt(n))
    )


def test_unreachable_robots():
    g = FormationGraph.from_edges(4, [(3, 2), (2, 1), (0, 1)], leader=3)
    assert g.unreachable() == [0]
    np.testing.assert_allclose(g.laplacian.sum(axis=1), 0)


def _closed_form(e0: np.ndarray, k: float, t: np.ndarray) -> np.ndarray:
    """Solution of e' = -k tanh(e), componentwise: sinh e(t) = sinh e(0) exp(-k t)."""
    return np.arcsinh(np.sinh(e0)[None] * np.exp(-k * t)[:, None])


def test_ideal_closed_loop_follows_theorem_1_error_dynamics():
    s = spec.load("tvf-quadrifolium", [NEAR_SLOTS, "run.plant_periods.ideal=0.001"])
    r = run(s, "ideal", duration=6.0)
    cols, t, h = r.recording.columns, r.recording.t, r.period
    assert not cols["field_active"].any(), "the check needs a run without repulsion"
    e = cols["front_points"] - cols["front_points_desired"]
    # Under a zero-order hold the front-point velocity turns with the heading during a period, and the
    # followers see their neighbours' velocities one period late: the error rate is off by at most
    # h (|w| |u| + |du/dt|) / 2 per unit time, so the closed-form error is off by at most T times that.
    alpha_dot = np.gradient(cols["front_points"], h, axis=0)
    u_dot = np.gradient(alpha_dot, h, axis=0)
    w = np.abs(cols["velocities"][:, :, 1])
    for i, k in enumerate(build(s.law, s.robots, 0.01, None).p.gains):
        rate = np.max(w[:, i] * np.linalg.norm(alpha_dot[:, i], axis=1))
        rate += np.percentile(np.linalg.norm(u_dot[:, i], axis=1), 99.9)
        tol = t[-1] * h * rate + 1e-9
        np.testing.assert_allclose(e[:, i], _closed_form(e[0, i], k, t), atol=tol)
    # and the errors really fell: by exp(-k T) while below 1 (tanh ~ linear)
    assert np.abs(e[-1]).max() < 1e-3 * np.abs(e[0]).max()


def test_converged_formation_has_the_papers_shape():
    """After convergence alpha_i - alpha_j = mu(t) R(theta_n) c_ji on every edge, eq. (7)."""
    s = spec.load("tvf-quadrifolium", [NEAR_SLOTS, "run.plant_periods.ideal=0.001"])
    r = run(s, "ideal", duration=12.0)
    cols, t = r.recording.columns, r.recording.t[-1]
    alpha, theta_n = cols["front_points"][-1], cols["poses"][-1, s.law.leader - 1, 2]
    mu = 1 + s.law.mu_amplitude * np.sin(2 * np.pi / s.law.quadrifolium_period * t)
    rot = np.array([[np.cos(theta_n), -np.sin(theta_n)], [np.sin(theta_n), np.cos(theta_n)]])
    for e in s.law.edges:
        # errors fell below 1e-4 m (the tanh law at this sampling): the shape holds to that
        np.testing.assert_allclose(
            alpha[e.to - 1] - alpha[e.source - 1], mu * rot @ np.array(e.c), atol=5e-4
        )


def test_eta_c_bounds_the_rate_of_every_label():
    """eta_c >= ||dC_ji/dt|| along m(t), by finite differences of C_ji = mu R(psi) c_ji (eq. (9))."""
    s = spec.load("tvf-quadrifolium")
    p = build(s.law, s.robots, 0.01, None).p
    bounds = eta_hat(p)
    ts = np.linspace(0, 80, 8001)
    dm = np.array([quadrifolium(t, 4.0, p.leader.rate)[1] for t in ts])
    psi = np.unwrap(np.arctan2(dm[:, 1], dm[:, 0]))  # the leader's heading once it tracks m(t)
    mu = 1 + 0.2 * np.sin(p.leader.rate * ts)
    rates = []
    for e in s.law.edges:
        c = (
            np.array(
                [
                    np.cos(psi) * e.c[0] - np.sin(psi) * e.c[1],
                    np.sin(psi) * e.c[0] + np.cos(psi) * e.c[1],
                ]
            ).T
            * mu[:, None]
        )
        rates.append(np.linalg.norm(np.gradient(c, ts, axis=0), axis=1).max())
    # a bound (R and dR/w_n are isometries: ||dC|| <= (|dmu| + mu |w_n|) ||c||), and a close one:
    # the two terms are orthogonal, so the sum exceeds the norm by at most |dmu| ||c|| (about 3 %)
    assert max(rates) <= bounds["eta_c"] * (1 + 1e-3)
    assert max(rates) >= bounds["eta_c"] * 0.95


def test_no_collision_fails_without_the_repulsive_field():
    """The claim can fail: with epsilon = 0 the crossing robots pass through each other."""
    from formation_mj.evaluate import judge

    s = spec.load("tvf-quadrifolium", ["law.epsilon_factor=0.0"])
    outcome = judge(run(s, "ideal", duration=3.0))
    claim = next(c for c in outcome.claims if c.id == "no-collision")
    assert not claim.passed
    assert outcome.metrics["min_pair_distance"] < s.law.d - 0.1  # deep inside, not a sampling dip


def _no_compiled_loop(monkeypatch):
    from formation_mj.papers.tvf.law import TvfLaw

    monkeypatch.setattr(TvfLaw, "motion", None)


def test_the_compiled_periods_are_the_sampled_loops_bit_for_bit(monkeypatch):
    """The ideal plant's loop in one kernel (kernel.periods) and the sampled loop calling the same
    kernels once per period give the same bits, in a batch of runs that differ."""
    s = spec.load("tvf-quadrifolium", ["robots.jitter=0.05"])
    fast = runner.runs([s, s], "ideal", [1, 2], 0.5)
    assert "compiled" in fast[0].recording.phases
    _no_compiled_loop(monkeypatch)
    slow = runner.runs([s, s], "ideal", [1, 2], 0.5)
    assert "compiled" not in slow[0].recording.phases
    for a, b in zip(fast, slow, strict=True):
        assert sorted(a.recording.columns) == sorted(b.recording.columns)
        for k, col in b.recording.columns.items():
            np.testing.assert_array_equal(a.recording.columns[k], col, err_msg=k)
        assert a.physics_steps == b.physics_steps
    assert not np.array_equal(
        fast[0].recording.columns["poses"], fast[1].recording.columns["poses"]
    )


def test_a_run_that_diverges_in_the_compiled_periods_stops_as_in_the_sampled_loop(monkeypatch):
    """Run 1 of two is made non-finite after its first period (the sampled one), so that it
    diverges in the next, the kernel's: the same error (step, time, robot) either way, and run 0
    finishes unchanged."""
    from formation_mj.plants.mobile import IdealUnicycle

    real = IdealUnicycle.advance

    def poisoned(self):
        failed = real(self)
        if self.physics_steps == 1:
            self.state[1, 2, 0] = np.nan  # run 1, robot R3 (its neighbours follow in the period)
        return failed

    monkeypatch.setattr(IdealUnicycle, "advance", poisoned)
    s = spec.load("tvf-quadrifolium")
    fast = runner.runs([s, s], "ideal", [0, 0], 0.01)
    _no_compiled_loop(monkeypatch)
    slow = runner.runs([s, s], "ideal", [0, 0], 0.01)
    assert isinstance(fast[1], DivergenceError) and "step 2, t = 0.0010 s, robot R" in str(fast[1])
    assert str(fast[1]) == str(slow[1])
    np.testing.assert_array_equal(
        fast[0].recording.columns["poses"], slow[0].recording.columns["poses"]
    )


def test_the_kernel_moves_the_numpy_laws_runs_by_rounding_alone():
    """The law was NumPy before its kernel; the kernel's tanh is the C library's (NumPy's own
    differs in the last bit for about a quarter of arguments), so the runs moved. Over 2 s (4000
    periods) of two runs recorded from the NumPy law (tests/data), the poses moved less than
    1e-9 m and the errors less than 1e-9 m: rounding, a millionth of the claims' finest scale
    (the field radius d = 0.3 m, error bounds of centimetres)."""
    for name in ("tvf-quadrifolium", "task-quadrifolium-tvf"):
        old = np.load(DATA / f"{name}-numpy-law.npz")
        new = run(spec.load(name), "ideal", duration=2.0).recording.columns
        assert np.abs(new["poses"][::10] - old["poses"]).max() < 1e-9, name
        assert np.abs(new["error"][::10] - old["error"]).max() < 1e-9, name
        assert np.abs(new["commands"][::10] - old["commands"]).max() < 1e-6, name  # m/s, rad/s
