"""Many runs as one (``formation_mj.batch``): each run of a batch is bit for bit its own run, on
both plants, for every batched paper, with mixed seeds, gains and faults; a run that diverges
leaves the batch as its error and the others finish; a batch too large to record is split."""

import json

import mujoco
import numpy as np
import pytest

from formation_mj import runner, spec
from formation_mj.errors import DivergenceError
from formation_mj.evaluate import judge
from formation_mj.plants.mobile import MujocoPoint, scene

# (scenario, per-run overrides, plant, duration [s]): seeds, gains and fault settings differ
CASES = [
    ("circle-et-uniform", [[], ["law.sigma=0.5"], ["law.k_r=0.002"]], "ideal", 3.0),
    ("circle-st-uniform", [[], ["law.b=0.5"]], "mujoco", 1.0),
    ("circle-et-uniform-lossy", [[], ["faults.loss=0.5"], ["faults.delay=3"]], "ideal", 2.0),
    ("circle-et-uniform-stopped", [["faults.robots.0.start=0.5"], []], "mujoco", 1.0),
    ("circle-et-uniform-diffdrive", [[], ["robots.front_point=0.2"]], "mujoco", 0.5),
    (
        "tvf-quadrifolium-late",
        [["robots.jitter=0.02"], ["faults.delay=0"], ["faults.delay=4"]],
        "ideal",
        0.5,
    ),
    ("tvf-quadrifolium-blocked", [[], ["law.k_f=2.0"]], "mujoco", 0.3),
    (
        "observer-square-circle",
        [['law.topology="chain"'], ["law.mu=3.0", "law.k_zeta=0.5"]],
        "mujoco",
        1.0,
    ),
    ("observer-square-circle", [[], ['law.topology="complete"']], "ideal", 4.0),
    (
        "pause-and-go-3",
        [[], ["robots.track.sonar.miss=0.3", "robots.track.sonar.echoes=0.2"]],
        "mujoco",
        110.0,
    ),
    (
        "pause-and-go-robot-leaves",
        [[], ["law.c=0.05"], ["robots.track.sonar.noise=0.02"]],
        "ideal",
        1100.0,
    ),
]


def same(one, many) -> None:
    """Every recorded column, count, metric and claim, bit for bit (NaN for NaN)."""
    assert list(one.recording.columns) == list(many.recording.columns)
    for name, col in one.recording.columns.items():
        assert np.array_equal(col, many.recording.columns[name], equal_nan=True), name
    assert repr(one.counts) == repr(many.counts)
    a, b = judge(one), judge(many)
    assert json.dumps(a.metrics) == json.dumps(b.metrics)
    assert json.dumps([c.as_dict() for c in a.claims]) == json.dumps(
        [c.as_dict() for c in b.claims]
    )


@pytest.mark.parametrize(("name", "points", "plant", "duration"), CASES)
def test_each_run_of_a_batch_is_its_own_run(name, points, plant, duration):
    specs = [spec.load(name, p, study=False) for p in points]
    seeds = [11 + 7 * k for k in range(len(specs))]
    many = runner.runs(specs, plant, seeds, duration)
    for s, seed, got in zip(specs, seeds, many, strict=True):
        same(runner.run(s, plant, seed, duration), got)


def test_a_diverging_run_leaves_the_batch_and_the_others_finish():
    """phi = 1e6 overflows run 1 on the ideal plant: its error names the step, the time and the
    robot, as its own run's does, and runs 0 and 2 are their own runs."""
    specs = [spec.load("circle-et-uniform", p) for p in ([], ["law.phi=1e6"], [])]
    seeds = [1, 2, 3]
    many = runner.runs(specs, "ideal", seeds, 1.0)
    assert isinstance(many[1], DivergenceError)
    with pytest.raises(DivergenceError) as alone:
        runner.run(specs[1], "ideal", seeds[1], 1.0)
    assert str(many[1]) == str(alone.value) and "robot R" in str(many[1])
    for k in (0, 2):
        same(runner.run(specs[k], "ideal", seeds[k], 1.0), many[k])


def test_a_mujoco_run_that_warns_is_named_and_the_others_go_on():
    poses = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]] * 3)
    alone, plant = (MujocoPoint(scene("point", 2, False), p, 0.01, 5) for p in (poses[:1], poses))
    plant.qvel[1, 0] = 1e11  # run 1's first robot: a huge speed, BADQVEL
    for sim in (alone, plant):
        sim.actuate(np.full((sim.runs, 2, 2), 0.1))
    failed = plant.advance()
    assert list(failed) == [1] and "R1" in str(failed[1]) and "mjWARN_BADQVEL" in str(failed[1])
    assert not alone.advance()
    for _ in range(3):  # the runs left go on, each as on its own
        assert not plant.advance() and not alone.advance()
    np.testing.assert_array_equal(plant.qpos[0], alone.qpos[0])
    np.testing.assert_array_equal(plant.qpos[2], alone.qpos[0])
    assert plant.alive.tolist() == [True, False, True]
    assert mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_INTEGRATION) == (
        plant.batch.nstate
    )  # a period's start, kept per run, is what a replay needs


def test_a_batch_too_large_to_record_is_split_and_its_runs_unchanged(monkeypatch):
    specs = [spec.load("circle-et-uniform")] * 4
    seeds = [5, 6, 7, 8]
    whole = runner.runs(specs, "ideal", seeds, 1.0)
    one = sum(c.nbytes for c in whole[0].recording.columns.values())
    monkeypatch.setattr(runner, "memory_budget", lambda: int(1.5 * one))  # one run fits, two do not
    for a, b in zip(whole, runner.runs(specs, "ideal", seeds, 1.0), strict=True):
        same(a, b)
    # each run kept as its part of the batch ends (a sweep keeps a row): in order, every run
    kept = runner.runs(specs, "ideal", seeds, 1.0, each=lambda r, x: (r, x.seed))
    assert kept == [(0, 5), (1, 6), (2, 7), (3, 8)]


def test_the_batch_benchmark_measures_both_plants_beside_the_bare_batch():
    from formation_mj import report, throughput

    rows = throughput.batch_rows(sizes=(1, 2), names=["circle-et-uniform"], seconds=0.05)
    assert [(r["plant"], r["runs"]) for r in rows] == [
        ("ideal", 1), ("ideal", 2), ("mujoco", 1), ("mujoco", 2)
    ]  # fmt: skip
    for r in rows:
        assert r["runs_per_s"] > 0 and r["steps_per_s"] > 0
        assert (r["closed_over_bare"] is None) == (r["plant"] == "ideal")
    assert all(r["closed_over_bare"] > 0 for r in rows if r["plant"] == "mujoco")
    lines = report.batch_section(rows)
    assert lines[0] == "## Many runs as one" and sum(x.startswith("| circle") for x in lines) == 4


def test_the_batch_benchmark_takes_its_scenarios_from_their_tag_and_caps_a_batch():
    from formation_mj import catalog, throughput

    tagged = [e.name for e in catalog.entries() if throughput.TAG in e.tags]
    assert len(tagged) >= 4 and {e.seed for e in catalog.entries() if e.name in tagged} >= {
        "000", "001", "002", "003"
    }  # fmt: skip
    # a batch of more physics steps than the cap is not run; a single run always is
    rows = throughput.batch_rows(sizes=(1, 2), names=["circle-et-uniform"], seconds=0.05, cap=1)
    assert [(r["plant"], r["runs"]) for r in rows] == [("ideal", 1), ("mujoco", 1)]
