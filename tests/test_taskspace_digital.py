"""Seed 004's digital controller in the plant's own loop: its period rule, its order of accuracy
against the continuous oracle, its counts, the compiled law against the law's identities, and the
scenario files that extend case (a)."""

import itertools
from pathlib import Path

import numpy as np
import pytest
from test_taskspace_law import TWO_ARMS, _write

from formation_mj import spec
from formation_mj.cli import main
from formation_mj.papers.taskspace import kernel, loop
from formation_mj.runner import run, setup


def _theta(result) -> np.ndarray:
    """(N, n) link-length estimates at the end of a run."""
    return result.recording.columns["theta_k"][-1]


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_the_digital_controller_converges_to_the_continuous_law_at_first_order(tmp_path, plant):
    """Forward Euler of (14b)-(14d) with the torque held over each period, the plant RK4 (ideal)
    or MuJoCo's semi-implicit Euler: halving the period halves the gap to the LSODA oracle (first
    order), and at 1 ms the gap is already small against the estimates' own motion."""
    path = _write(tmp_path, TWO_ARMS)
    length, grid = 0.5, "law.estimator_step=0.00025"  # the same estimates for every period
    oracle = run(spec.load(path, [grid]), "ideal", duration=length)
    gaps = []
    for period in (0.001, 0.0005, 0.00025):
        sets = [grid, "law.controller=digital", f"law.period={period}"]
        digital = run(spec.load(path, sets), plant, duration=length)
        gaps.append(np.nanmax(np.abs(_theta(digital) - _theta(oracle))))
    moved = np.nanmax(np.abs(_theta(oracle) - oracle.recording.columns["theta_k"][0]))
    assert gaps[0] < 0.05 * moved
    for coarse, fine in itertools.pairwise(gaps):
        assert 1.7 < coarse / fine < 2.3  # first order: 2


def test_mujoco_runs_the_law_in_its_own_loop_and_counts_each_robots_periods(tmp_path):
    """The mujoco plant runs the continuous law as each arm's digital controller, one MuJoCo
    step per self-chosen period: every period within [floor, step_max], the counts per robot in
    the summary, and the run within 1 % of the end effectors' motion of the ideal oracle."""
    path = _write(tmp_path, TWO_ARMS)
    s = spec.load(path)
    length = 0.5
    mj = run(s, "mujoco", duration=length)
    ideal = run(s, "ideal", duration=length)
    c = mj.counts
    assert len(c["controller_periods"]) == s.robots.n
    for k, h, at, floored in zip(c["controller_periods"], c["shortest_period_s"],
                                 c["shortest_period_at_s"], c["floored_periods"], strict=True):  # fmt: skip
        assert k >= length / s.law.step_max  # never longer than step_max
        assert s.law.step_floor <= h <= s.law.step_max and 0 <= at < length
        assert floored == 0  # these gains never ask for less than the floor
    assert mj.physics_steps == sum(c["controller_periods"])
    assert "controller_periods" not in ideal.counts  # the oracle has no periods
    gap = np.abs(mj.recording.columns["x"] - ideal.recording.columns["x"]).max()
    assert (
        gap
        < 0.01 * np.abs(ideal.recording.columns["x"][-1] - ideal.recording.columns["x"][0]).max()
    )


def test_a_floor_above_the_rule_flags_the_periods_it_raises(tmp_path):
    """A step the rule wants shorter than law.step_floor is taken at the floor and counted."""
    path = _write(tmp_path, TWO_ARMS)
    result = run(spec.load(path, ["law.step_floor=0.001", "law.step_max=0.001"]), "mujoco",
                 duration=0.05)  # fmt: skip
    assert sum(result.counts["floored_periods"]) > 0
    assert min(result.counts["shortest_period_s"]) == pytest.approx(0.001)


def test_a_fixed_period_takes_exactly_its_periods(tmp_path):
    """law.period = 1 ms: one MuJoCo step per millisecond per robot, no rule, no floor."""
    path = _write(tmp_path, TWO_ARMS)
    result = run(spec.load(path, ["law.controller=digital", "law.period=0.001"]), "mujoco",
                 duration=0.1)  # fmt: skip
    last = result.recording.t[-1]  # the arms are run to the last sample
    assert result.counts["controller_periods"] == [round(last / 0.001)] * 2
    assert result.counts["shortest_period_s"] == [None, None]


def test_update_then_apply_uses_the_advanced_estimates():
    """kernel.advance: the torque (14a) is -K s + Y_d theta-hat_d(t + h) - mu-hat(t + h), the
    estimates advanced by forward Euler with (14b)-(14d)."""
    rng = np.random.default_rng(3)
    s0, _ = setup(spec.load("taskspace-case-a"), "ideal", 0)
    c = s0.controllers[3]  # a 3-link arm
    n, p = c.arm.n, len(c.theta_d)
    Y, s, dk = rng.normal(size=(n, p)), rng.normal(size=n), rng.normal(size=n)
    theta_k, theta_d, mu = rng.uniform(0.5, 1.5, n), rng.normal(size=p), rng.normal(size=n)
    before = theta_k.copy(), theta_d.copy(), mu.copy()
    h = 1e-4
    plan = np.array([h, 1e-3, 1e-9, 0.5])  # fixed period h
    u, taken, chosen, floored, asked = kernel.advance(
        Y, s, dk, 1.0, theta_k, theta_d, mu, c.constants, plan, 1.0
    )
    assert taken == h and chosen == 0 and asked == 0 and not floored
    np.testing.assert_allclose(theta_k, before[0] + h * dk, rtol=1e-14)
    np.testing.assert_allclose(theta_d, before[1] - h * c.gamma_d * Y.T @ s, rtol=1e-14)
    np.testing.assert_allclose(mu, before[2] + h * c.gamma_mu * s, rtol=1e-14)
    np.testing.assert_allclose(u, -c.K * s + Y @ theta_d - mu, rtol=1e-13, atol=1e-13)
    # the rule: h = safety K / (Gamma_d ||Y_d||^2) when that is the smallest limit
    plan = np.array([0.0, 1.0, 1e-12, 0.5])
    _, taken, chosen, _, asked = kernel.advance(
        Y, s, dk, 0.0, theta_k, theta_d, mu, c.constants, plan, 1.0
    )
    assert chosen == pytest.approx(0.5 * c.K / (c.gamma_d * (Y * Y).sum()), rel=1e-14)
    assert asked == chosen  # above the floor, the rule's choice is taken
    # below the floor: the floor is taken and counted, the rule's own demand kept
    plan = np.array([0.0, 1.0, 10 * chosen, 0.5])
    _, taken, raised, floored, asked_again = kernel.advance(
        Y, s, dk, 0.0, theta_k, theta_d, mu, c.constants, plan, 1.0
    )
    assert floored and raised == taken == 10 * chosen
    assert asked_again == chosen  # the limits depend on the regressors alone


def test_the_sample_lands_every_period_on_the_recording(tmp_path):
    """Periods land on every sample instant: the states are those at t_eval exactly."""
    path = _write(tmp_path, TWO_ARMS)
    law, plant = setup(spec.load(path), "ideal", 0)
    law.estimate(0.05)
    t_eval = np.array([0.0, 0.013, 0.02, 0.0345])
    z, _, done = loop.run_arm(0, law, plant.stepper(0), t_eval, law.timing)
    assert z.shape[0] == 4 and done.steps >= 35
    np.testing.assert_array_equal(z[0, :2], plant.q[0])


def test_a_file_that_extends_case_a_is_case_a_with_its_own_tables():
    """extends: tables merged key by key, the rest replaced; the variants change one thing."""
    base = spec.load("taskspace-case-a")
    projected = spec.load("taskspace-case-a-projected")
    assert projected.law.theta_k_bounds == (0.1, 5.0)
    assert projected.law.model_copy(update={"theta_k_bounds": None}) == base.law
    assert projected.claims == base.claims and projected.robots == base.robots
    rest = spec.load("taskspace-case-a-at-rest")
    assert all(not any(v) for v in rest.robots.initial_dq)
    assert rest.robots.initial_q == base.robots.initial_q
    true = spec.load("taskspace-case-a-true-estimates")
    law, _ = setup(true, "ideal", 0)
    for c in law.controllers:
        np.testing.assert_array_equal(c.theta_d, c.arm.theta_d)
        np.testing.assert_allclose(c.theta_k, c.arm.link_lengths, rtol=1e-15)  # Table 2, as typed


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('extends = "no-such-scenario"\nname = "x"\n', "extends"),
        ('extends = "taskspace-case-a"\n', "name"),
        ('extends = 3\nname = "x"\n', "extends"),
        ('extends = "taskspace-case-a"\nname = "x"\n[law]\ngamma_k = -1.0\n', "law.gamma_k"),
    ],
)
def test_bad_extending_files_name_the_key(tmp_path, capsys, text, key):
    path = tmp_path / "variant.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert (
        main(["run", str(path), "--plant", "ideal", "--duration", "0.01", "--out", str(out)]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and key in err[0]
    assert not out.exists()


def test_an_extends_cycle_is_refused(tmp_path, capsys):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(f'extends = "{b}"\nname = "a"\n')
    b.write_text(f'extends = "{a}"\nname = "b"\n')
    assert main(["run", str(a), "--plant", "ideal", "--duration", "0.01"]) == 2
    assert "cycle" in capsys.readouterr().err


def test_bad_digital_periods_name_the_key(tmp_path, capsys):
    path = Path(_write(tmp_path, TWO_ARMS))
    for sets, key in (
        (["law.controller=digital", "law.period=0.0015"], "law.period"),
        (["law.step_safety=1.5"], "law.step_safety"),
        (["law.step_floor=0.01"], "law.step_floor"),
    ):
        argv = ["run", str(path), "--plant", "mujoco", "--duration", "0.01"]
        assert main([*argv, *[a for s in sets for a in ("--set", s)]]) == 2
        assert key in capsys.readouterr().err


def test_the_report_shows_the_bursts_the_agreement_and_each_robots_periods(tmp_path):
    """report.finding: a row per scenario and plant with every claim, a burst cell per robot, the
    plants side by side, and each digital controller's periods per robot."""
    from formation_mj.evaluate import judge
    from formation_mj.papers.taskspace.report import finding

    path = _write(tmp_path, TWO_ARMS)
    s = spec.load(path)
    outcomes = [judge(run(s, plant, duration=0.2)) for plant in ("ideal", "mujoco")]
    lines = finding([outcomes])
    text = "\n".join(lines)
    rows = [line for line in lines if line.startswith("| two-arms |")]
    assert len(rows) == 2 + 2 + 1 + 1  # variants, per robot, agreement, periods
    assert "estimates-bounded" in rows[0]
    periods = rows[-1].split("|")[3:-1]
    mj = outcomes[1].result.counts
    assert len(periods) == s.robots.n
    assert all(str(k) in cell for k, cell in zip(mj["controller_periods"], periods, strict=True))
    assert "MuJoCo's loop beside the oracle" in text
    for line in lines:  # every table row has as many cells as its header
        if line.startswith("|"):
            assert not line.endswith("||")


def test_the_sweep_section_gives_pass_rates_and_the_spread_over_seeds():
    """report.sweep: per grid point, runs finished, each claim's pass rate over the finished runs,
    min / median / max of the formation error at 23 s, the first error."""
    from formation_mj.papers.taskspace.report import sweep

    def row(seed, passed, formation, error=None):
        return {
            "seed": seed, "overrides": [], "error": error,
            "claims": [] if error else [{"id": "formation-achieved", "passed": passed}],
            "metrics": {} if error else {"formation_error_at_claim_m": formation,
                                         "velocity_agreement_at_claim_m_s": 0.1},
        }  # fmt: skip

    rows = [row(0, True, 0.01), row(1, False, 0.3), row(2, True, 0.02), row(3, None, 0, "boom")]
    lines = sweep(rows, {}, None)
    line = next(x for x in lines if x.startswith("| (the file)"))
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[1] == "3/4" and cells[2] == "2/3"
    assert cells[3] == "0.01 / 0.02 / 0.3" and cells[-1] == "boom"


def test_the_projection_fades_an_outward_rate_across_its_layer_and_keeps_the_box():
    """law.theta_k_bounds: the rate (14b) as written inside the box, an outward rate scaled by
    the distance to the face over kernel.PROJECTION_LAYER within the layer (zero at the face),
    an inward rate untouched: continuous in theta-hat_k, so the box is invariant."""
    s0, _ = setup(spec.load("taskspace-case-a-projected"), "ideal", 0)
    free, _ = setup(spec.load("taskspace-case-a"), "ideal", 0)
    c, c_free = s0.controllers[3], free.controllers[3]
    rng = np.random.default_rng(5)
    n, layer = c.arm.n, kernel.PROJECTION_LAYER
    for _ in range(20):
        q, dq = rng.uniform(-2, 2, n), rng.normal(size=n)
        x, dx, xh, vh, ah = (rng.normal(size=2) for _ in range(5))
        for where, fade in (
            (3.0, 1.0),
            (0.1 + 0.3 * layer, 0.3),
            (0.1, 0.0),
            (5.0 - 0.6 * layer, 0.6),
        ):
            theta = np.full(n, where)
            rate = c.reference(q, dq, x, dx, xh, vh, ah, theta)[2]
            written = c_free.reference(q, dq, x, dx, xh, vh, ah, theta)[2]
            outward = written < 0 if where < 2.5 else written > 0
            np.testing.assert_allclose(
                rate[outward], fade * written[outward], rtol=1e-12, atol=1e-15
            )
            np.testing.assert_array_equal(rate[~outward], written[~outward])


def test_an_oracle_that_grinds_is_stopped_and_named(tmp_path):
    """law.rhs_limit: an arm's LSODA solve that spends its right-hand-side budget stops the run
    with one line naming the robot and the time: 1000 a simulated second over 4.99 s is 4990, where
    each arm takes about 7700."""
    from formation_mj.errors import DivergenceError

    path = _write(tmp_path, TWO_ARMS)
    with pytest.raises(
        DivergenceError,
        match=r"oracle stalled near t = [0-9.]+ s, robot R[12]: 4990 right-hand sides by then",
    ):
        run(spec.load(path, ["law.rhs_limit=1000.0"]), "ideal", duration=5.0)


def test_a_spread_of_starts_moves_every_joint_within_it_and_the_law_sees_the_start():
    """robots.initial_q_spread: each joint angle moved by a draw in [-spread, spread] from the
    seed (the same draw for the same seed, another for another seed), and the redundancy target
    (the nearest pi/3 + 2 pi k) chosen from the angle the arm starts at, not the file's."""
    from formation_mj.papers.taskspace.law import nearest_target

    base = spec.load("taskspace-case-a")
    moved = spec.load("taskspace-case-a", ["robots.initial_q_spread=1.0"])
    (law, plant), twin = setup(moved, "ideal", 3), setup(moved, "ideal", 3)[1]
    other = setup(moved, "ideal", 4)[1]
    for i, row in enumerate(base.robots.initial_q):
        shift = plant.q[i] - np.array(row)
        assert np.all(np.abs(shift) <= 1.0) and np.any(shift != 0)
        np.testing.assert_array_equal(plant.q[i], twin.q[i])
        assert not np.array_equal(plant.q[i], other.q[i])
        if len(row) > 2:
            want = nearest_target(base.law.redundancy_target, plant.q[i][1])
            assert law.controllers[i].constants[kernel.Q_TARGET] == want
    assert "initial_poses" in moved.robots.seed_draws
    assert "initial_poses" not in base.robots.seed_draws


def test_a_digital_controller_held_at_its_floor_says_so_when_it_diverges():
    """Seed 3's R2 starts 0.05 rad from the stretched posture: the rule asks for periods of about
    1e-16 s at once (||Y_d||^2 ~ 6e14), the floor (1e-7 s) is taken, and the arm diverges within
    10 ms; the error names the floor and what the rule asked for (far below it)."""
    from formation_mj.errors import DivergenceError

    moved = spec.load("taskspace-case-a", ["robots.initial_q_spread=1.0"])
    with pytest.raises(
        DivergenceError,
        match=r"robot R2: .*held at law.step_floor = 1e-07 s .* down to [0-9.]+e-[1-9][0-9] s",
    ):
        run(moved, "mujoco", seed=3, duration=0.02)
