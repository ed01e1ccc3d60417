"""Seed 003's pause-and-go law on the paper's own model: the estimator's identities (9)-(10), the
soundness the paper relies on, Proposition 1's bound (11), the faults, and Table 1's assembly."""

import math

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.evaluate import judge
from formation_mj.observations import TrackObservation
from formation_mj.papers.pausego.arcs import Arcs
from formation_mj.papers.pausego.law import PauseAndGo, phase_distance, uncertainty
from formation_mj.papers.pausego.metrics import bound_11, pursuit_gaps, sound
from formation_mj.papers.pausego.report import table1, trial_stats
from formation_mj.runner import run

R, REACH, NOISE = 0.7, 1.0, 0.02


def law(n: int = 3) -> PauseAndGo:
    return PauseAndGo(n, 0.1, 0.2, R, REACH, NOISE, 0.14)


def observe(readings) -> TrackObservation:
    """An observation with only readings set (the law reads nothing else)."""
    readings = np.asarray(readings, dtype=float)
    n = len(readings)
    nan = np.full(n, np.nan)
    return TrackObservation(
        readings=readings, phases=nan, positions=np.zeros((n, 2)),
        false=np.zeros((n, 2), bool), moved=nan, lateral=nan, wobble=nan, clearance=nan,
        lights=np.full((n, 3, 3), np.nan), beams=np.full((n, 6, 4), np.nan),
    )  # fmt: skip


def test_the_papers_numbers():
    """phi_v = 1.59 rad (§3.1) and phi_max = 4.2e-2 rad (footnote 5) from R, r_v, delta_max."""
    assert phase_distance(REACH, R) == pytest.approx(1.5912, abs=1e-4)
    assert uncertainty(R, REACH, NOISE) == pytest.approx(0.0413, abs=1e-4)


def test_update_and_prediction_are_eqs_9_and_10():
    """One step of robot 2 with a reading behind: Gamma = prior & (Y u -Y) (9), then shifted by
    u_2 - u-hat_1 with u-hat_1 = [0, omega_ref + c] before k_2 (8), (10)."""
    pg = law()
    d = 0.9
    u, signals = pg.step(0.0, observe([[np.nan, d], [d, np.nan], [np.nan, np.nan]]))
    phi = phase_distance(d, R)
    y = Arcs.of((phi - pg.phi_max, phi + pg.phi_max))
    measured = Arcs.full() & (y | -y)
    assert pg.prior[1][0] == measured.shift(u[1] - 0.3, u[1] - 0.0)
    # robot 3 saw nothing: (9)'s third case, I-bar u -I-bar, then the same shift
    beyond = Arcs.of((pg.phi_v, math.pi))
    assert pg.prior[2][1] == (beyond | -beyond).shift(u[2] - 0.3, u[2])
    assert signals["intervals"][1] == 2  # the sign is not known yet: two arcs
    assert u[0] == 0.1 and u[1] == 0.0  # (7a); (7b) before k_2


def test_a_pursuant_that_appears_is_identified_at_once():
    """A robot that stays put and sees a body enter its cone knows it came from behind: the one
    ahead could only have moved away ((8): inputs in [0, omega_ref + c]). §4.3: "each follower is
    observed to identify their closest pursuant in a single iteration"."""
    pg = law()
    pg.step(0.0, observe([[np.nan] * 2] * 3))
    u, signals = pg.step(55.0, observe([[np.nan, 0.95], [0.95, np.nan], [np.nan, np.nan]]))
    assert signals["identified"][1]
    assert pg.k_i[1] == 1
    kept = signals["pursuit"][1][~np.isnan(signals["pursuit"][1, :, 0])]
    lo, hi = Arcs.of(*map(tuple, kept)).hull()
    assert 0 < lo <= phase_distance(0.95, R) <= hi
    assert u[1] == pytest.approx(0.3)  # (7b): closer than 2 pi / 3, run ahead


@pytest.mark.parametrize("name", ["pause-and-go-3", "pause-and-go-5"])
def test_estimates_hold_the_truth_over_seeds(name):
    """On the paper's model, with |delta| <= delta_max: the order holds, every follower identifies
    its pursuant within (11), the team balances to epsilon, and no estimate loses the true phase
    but where the hardware's collision stop held a pursuant that (8) takes to move."""
    s = spec.load(name)
    for seed in range(25):
        outcome = judge(run(s, "ideal", seed=seed))
        # Fig. 2's "about 14 iterations" is one trial's observation: robots that start in sight
        # of each other wait longer for (6) (seed 98's robot 2 until iteration 11)
        failed = [c.id for c in outcome.claims if not c.passed]
        assert set(failed) <= {"balanced-by-iteration-14", "interval-sound"}, (seed, failed)
        if "interval-sound" in failed:  # only where §3.2's collision stop held a pursuant,
            cols = outcome.result.recording.columns  # which (8) takes to move: seed 23
            lost = np.flatnonzero(outcome.series["unsound"])[0]
            for i in np.flatnonzero(~sound(outcome.result)[lost]):
                assert cols["held"][lost - 1, cols["pursuant"][lost, i]], seed
        else:  # and nothing ever contradicted an estimate
            assert outcome.metrics["resets"] == outcome.metrics["rejected"] == 0, seed


def test_an_unseen_pursuant_still_catching_up_breaks_eq_8():
    """(8) takes an identified pursuant out of sight to move omega_ref. Four robots, seed 10: robot
    2 leaves robot 3's cone while it still runs at omega_ref + c, so robot 3's prediction (10)
    loses the truth and the next reading contradicts it (a finding, in the scenario's notes)."""
    result = run(spec.load("pause-and-go-robot-leaves"), "ideal", seed=10)
    cols = result.recording.columns
    k = 14  # the pause before the contradiction
    assert cols["identified"][k, 2] and np.isnan(cols["readings"][k, 2, 0])  # R2 out of sight
    assert cols["commands"][k, 1] == pytest.approx(0.1 + 0.12)  # ... and still catching up
    assert cols["rejected"][k + 1, 2] == cols["rejected"][k, 2] + 1
    outcome = judge(result)
    assert [c.id for c in outcome.claims if not c.passed] == ["interval-sound"]
    assert judge(run(spec.load("pause-and-go-robot-leaves"), "ideal", seed=0)).passed


def test_same_seed_same_bits_and_seeds_differ():
    s = spec.load("pause-and-go-3")
    a, b, c = (run(s, "ideal", seed=k).recording.columns for k in (3, 3, 4))
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    assert not np.array_equal(a["phases"], c["phases"])


def test_bound_11_as_written():
    """k~_2 = ceil((theta_2(0) - theta_1(0) - 2 (omega_ref + c)) / omega_ref), and the next
    follower's case from its initial gap, on a run's own numbers."""
    result = run(spec.load("pause-and-go-3"), "ideal", seed=1)
    theta0 = result.recording.columns["phases"][0]
    bound, holds = bound_11(result)
    assert bound[1] == math.ceil((theta0[1] - theta0[0] - 0.6) / 0.1)
    k2 = np.argmax(result.recording.columns["identified"][:, 1])
    gap = theta0[2] - theta0[1]
    assert gap > result.constants["phi_v"]  # unseen at the start: (11)'s second case
    assert bound[2] == k2 + math.ceil((gap - result.constants["phi_v"]) / 0.1)
    assert not holds  # c = 0.2 is not below epsilon / (N - 1) = 0.2 (hypothesis 3)


def test_a_stalled_leader_is_not_hit():
    """The leader's motors stop: robot 3 closes on it until its sonar ahead holds it (§3.2)."""
    s = spec.load("pause-and-go-leader-fault")
    result = run(s, "ideal", seed=0)
    cols = result.recording.columns
    assert cols["held"][:, 2].any()
    moved = cols["moved"][16:, 0]
    assert np.all(moved == 0)  # stalled from iteration 15: its go of 15 shows at 16
    assert judge(result).passed


def test_a_robot_that_leaves_is_gone_and_the_spacing_changes():
    s = spec.load("pause-and-go-robot-leaves")
    cols = run(s, "ideal", seed=0).recording.columns
    assert np.allclose(cols["spacing"][:20], 2 * np.pi / 4)
    assert np.allclose(cols["spacing"][20:], 2 * np.pi / 3)
    assert np.isnan(cols["readings"][20:, 2]).all()
    # robot 4, whose pursuant left, reads its new one (robot 2) behind it
    assert np.isfinite(cols["readings"][20:, 3, 0]).any()


def test_table1_over_trials():
    """Table 1's cells from five trials: min <= mode <= max, mean and standard error of the
    steady phases, the largest error; the paper's rows beside."""
    s = spec.load("pause-and-go-3")
    outcomes = [judge(run(s, "ideal", seed=k)) for k in range(5)]
    k_c = [int(o.metrics["k2_converged"]) for o in outcomes]
    counts = {k: k_c.count(k) for k in k_c}
    mode = min(k for k in counts if counts[k] == max(counts.values()))
    cells = trial_stats(outcomes, 2)
    assert [int(x) for x in cells[:3]] == [min(k_c), mode, max(k_c)]
    phases = [o.metrics["phase_r2_rad"] for o in outcomes]
    assert float(cells[3]) == pytest.approx(np.mean(phases), rel=1e-3)
    assert float(cells[4]) == pytest.approx(np.std(phases, ddof=1) / math.sqrt(5), rel=1e-2)
    assert float(cells[5]) == pytest.approx(max(abs(p - 2 * np.pi / 3) for p in phases), rel=1e-3)
    lines = "\n".join(table1([outcomes]))
    assert "| robot 2 | paper (hardware) | 5 | 6 | 7 | 7 | 2.02 | 0.15 | 0.23 |" in lines
    assert "| robot 3 | ideal | 5 |" in lines


def test_gaps_are_the_true_relative_phases():
    result = run(spec.load("pause-and-go-3"), "ideal", seed=2)
    theta = result.recording.columns["phases"]
    gaps = pursuit_gaps(result)
    assert np.isnan(gaps[:, 0]).all()
    assert np.allclose(gaps[:, 1], np.mod(theta[:, 1] - theta[:, 0], 2 * np.pi))


def test_the_reading_set_holds_every_phase_the_reading_allows():
    """Y u -Y of (5) from PauseAndGo.measured holds +-xi for every true chord d <= r_v and noise
    |delta| <= delta_max (the soundness (4) rests on)."""
    pg = law()
    rng = np.random.default_rng(0)
    for _ in range(2000):
        xi = rng.uniform(0.05, pg.phi_v)
        d = 2 * R * math.sin(xi / 2) + rng.uniform(-NOISE, NOISE)
        arcs = pg.measured(d)
        assert arcs.contains(xi) and arcs.contains(-xi), (xi, d)
