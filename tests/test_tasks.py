"""Shared tasks: one task, several laws, the same starts, reference, plant and claims; the task's
series from the recording alone; bad task files named; the comparison in bench's report."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from formation_mj import spec, tasks
from formation_mj.cli import main
from formation_mj.evaluate import judge
from formation_mj.runner import run

LAWS = ("observer", "tvf", "consensus")
TASKS = ("circle", "quadrifolium")


@pytest.mark.parametrize("task", TASKS)
def test_every_law_on_a_task_meets_the_same_robots_reference_and_claims(task):
    """The three laws' scenarios of a task differ in their [law] table alone, and each law's table
    carries the task's graph, places and leader (mapped, never restated)."""
    specs = [spec.load(f"task-{task}-{law}") for law in LAWS]
    first = specs[0]
    for s in specs:
        assert s.law.kind in LAWS and s.task == first.task
        assert (s.robots, s.run, s.claims, s.plants) == (first.robots, first.run, first.claims,
                                                         first.plants)  # fmt: skip
    observer, tvf, consensus = specs
    places = np.array(first.task.formation)
    centre = places.mean(axis=0)
    np.testing.assert_allclose(np.array(observer.law.offsets), places - centre, atol=1e-15)
    np.testing.assert_allclose(observer.law.leader.start[:2], centre, atol=1e-15)
    assert observer.law.pins == first.task.pins and observer.law.topology == "custom"
    (lead,) = first.task.pins
    assert tvf.law.leader == lead and tvf.law.formation_frame == "world"
    for e in tvf.law.edges:  # c_ji = c_i - c_j
        np.testing.assert_allclose(e.c, places[e.to - 1] - places[e.source - 1], atol=1e-15)
    assert tvf.law.front_point == first.robots.front_point
    np.testing.assert_allclose(consensus.law.offsets, places)
    # the leader every law follows is the task's path, moved to its place where the law says so
    t = 13.7
    p0 = first.task.leader.leader()(t)[0]
    np.testing.assert_allclose(tvf.law.reference()(t)[0], p0 + places[lead - 1], atol=1e-12)
    np.testing.assert_allclose(consensus.law.leader.leader()(t)[0], p0, atol=1e-12)


def _fake(points: np.ndarray, t: np.ndarray, task):
    """A result whose recording holds the given axle midpoints (K, N, 2) only."""
    poses = np.concatenate([points, np.zeros((*points.shape[:2], 1))], axis=-1)
    still = np.zeros((*points.shape[:2], 2))  # (v, w) = 0 between the samples
    return SimpleNamespace(
        spec=SimpleNamespace(task=task), plant="ideal", period=float(t[1] - t[0]),
        recording=SimpleNamespace(t=t, columns={"poses": poses, "commands": still}),
    )  # fmt: skip


def test_the_task_series_are_zero_at_the_places_and_split_a_shift_from_a_shape():
    """At their places every series is zero but the closest pair (the formation's own); the whole
    team moved by d: the place and tracking errors are |d| and the shape error 0; one robot moved
    by d: the shape error is |d| (N - 1) / N and the tracking error |d| / N."""
    task = spec.load("task-circle-observer").task
    t = np.linspace(0.0, 10.0, 11)
    places = task.leader.leader().path(t)[:, None, :] + np.array(task.formation)[None]
    at = tasks.signals(_fake(places, t, task))
    for name in ("task_place_error", "task_formation_error", "task_tracking_error"):
        np.testing.assert_allclose(at[name], 0.0, atol=1e-12)
    np.testing.assert_allclose(at["task_min_pair_distance"], 1.0, atol=1e-12)  # the square's side
    np.testing.assert_allclose(at["task_min_pair_distance_between"], 1.0, atol=1e-12)
    d = np.array([0.03, -0.04])
    moved = tasks.signals(_fake(places + d, t, task))
    np.testing.assert_allclose(moved["task_place_error"], 0.05, atol=1e-12)
    np.testing.assert_allclose(moved["task_tracking_error"], 0.05, atol=1e-12)
    np.testing.assert_allclose(moved["task_formation_error"], 0.0, atol=1e-12)
    one = places.copy()
    one[:, 2] += d
    single = tasks.signals(_fake(one, t, task))
    np.testing.assert_allclose(single["task_formation_error"], 0.05 * 3 / 4, atol=1e-12)
    np.testing.assert_allclose(single["task_tracking_error"], 0.05 / 4, atol=1e-12)


def test_a_front_point_laws_offset_is_its_own_price_on_the_task():
    """Seed 001's law steers front points l = 0.1 m ahead of the axles: on the circle it holds the
    shape (shape error far below l) while its axle midpoints trail their places by l."""
    outcome = judge(run(spec.load("task-circle-tvf"), "ideal", duration=30.0))
    m = outcome.metrics
    assert m["task_formation_error_final_m"] < 0.01
    assert m["task_place_error_final_m"] == pytest.approx(0.1, abs=0.005)


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        (["law.offsets=[[0.0, 0.0]]"], "law.offsets"),  # the task states the places
        (["task.formation=[[0.5, 0.5]]"], "task.formation"),
        (["task.pins=[7]"], "task.pins.0"),
        (["task.edges=[]"], "task.edges"),
        (["task.edges.0.to=9"], "task.edges.0.to"),
        (["task.pins=[1, 1]"], "task.pins"),
        (["robots.model='point'"], "robots.model"),
        (["task.leader.amplitude=2.0"], "task.leader.amplitude"),
        (["law.kind='circle'"], "law.kind"),
    ],
)
def test_a_bad_task_names_the_file_and_key(sets, key, capsys):
    """One line, exit 2, naming the key: a key the task owns restated, places that do not fit, a
    pin beyond N, no spanning tree, an edge to no robot, a robot pinned twice, robots without
    axles, a key of another path, a law that runs on no task."""
    args = ["run", "task-circle-consensus", "--duration", "0.1"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f": {key}:" in err and "task-circle" in err


def test_seed_001s_law_refuses_a_task_with_two_pins(capsys):
    assert main(["run", "task-circle-tvf", "--set", "task.pins=[1, 3]", "--duration", "0.1"]) == 2
    assert "task.pins: seed 001's law has one leader robot" in capsys.readouterr().err


def test_a_path_names_the_key_where_it_sits():
    """The path model of a task is also seed 001's law.leader_path and the example law's
    law.leader: its errors name the key of the table it sits in."""
    from formation_mj.errors import ConfigError
    from formation_mj.schema import TaskPath

    orbit = TaskPath(path="orbit", speed=1.0)
    for key in ("task.leader", "law.leader_path", "law.leader"):
        with pytest.raises(ConfigError) as err:
            orbit.check(key)
        assert err.value.key == f"{key}.turn_rate"


def test_bench_compares_the_laws_of_a_task_on_each_plant(tmp_path, capsys):
    """bench on a task's tag: the report's comparison has one row per law on each plant, with the
    claims judged and the task's costs."""
    out = tmp_path / "bench"
    code = main(["bench", "--suite", "task-circle", "--duration", "1.0", "--no-figures",
                 "--out", str(out)])  # fmt: skip
    assert code in (0, 1)
    report = (out / "report.md").read_text()
    assert "## Laws on shared tasks" in report
    for plant in ("ideal", "mujoco"):
        section = report.split(f"### circle on {plant}")[1].split("###")[0]
        rows = [line for line in section.splitlines() if line.startswith("| ") and "`task-" in line]
        assert sorted(r.split(" | ")[0].strip("| ") for r in rows) == sorted(LAWS)
    data = json.loads((out / "report.json").read_text())
    names = {s["scenario"] for s in data["scenarios"]}
    assert names == {f"task-circle-{law}" for law in LAWS}


def test_the_closest_approach_between_samples_follows_the_exact_arcs():
    """geometry.closest_on_arcs against a 20001-point search of the same arcs (which can only
    find more), to 1e-9 m; and two robots that pass through each other between two samples are
    found to meet (at the samples alone they are 1 m and 3 m apart)."""
    from formation_mj.geometry import closest_on_arcs

    def along_arc(pose, vw, t, ell):  # the exact arc, written out here: (..., 2) points at t
        turn = vw[..., 1] * t
        half = pose[..., 2] + 0.5 * turn
        chord = vw[..., 0] * t * np.sinc(turn / (2 * np.pi))
        heading = pose[..., 2] + turn
        return np.stack([pose[..., 0] + chord * np.cos(half) + ell * np.cos(heading),
                         pose[..., 1] + chord * np.sin(half) + ell * np.sin(heading)], -1)  # fmt: skip

    rng = np.random.default_rng(5)
    k, n, h, ell = 40, 4, 0.05, 0.1
    poses = np.concatenate([rng.uniform(-1, 1, (k, n, 2)), rng.uniform(-3, 3, (k, n, 1))], -1)
    vw = np.concatenate([rng.uniform(-3, 3, (k, n, 1)), rng.uniform(-40, 40, (k, n, 1))], -1)
    found = closest_on_arcs(poses, vw, h, ell)
    tau = np.linspace(0.0, h, 20001)
    i, j = np.triu_indices(n, 1)
    for row in range(k - 1):
        pts = along_arc(poses[row][None], vw[row][None], tau[:, None], ell)  # (S, N, 2)
        brute = np.linalg.norm(pts[:, i] - pts[:, j], axis=-1).min()
        assert found[row] <= brute + 1e-12 and brute - found[row] < 1e-9
    # head on at 10 m/s from 1 m apart: they cross at t = 0.05 s, 3 m apart at t = h = 0.2 s
    crossing = np.array([[[-0.5, 0.0, 0.0], [0.5, 0.0, np.pi]]] * 2)
    straight = np.array([[[10.0, 0.0], [10.0, 0.0]]] * 2)
    assert closest_on_arcs(crossing, straight, 0.2)[0] == pytest.approx(0.0, abs=1e-9)


def test_a_traced_mujoco_period_is_the_same_steps_and_keeps_each_ones_poses():
    """MuJoCo's wheeled robots stepped one physics step at a time with their poses kept (a claim
    on a series judged between samples asks for it) give the same bits as the period at once,
    and the trace's last step is the next sample's pose."""
    from formation_mj.plants import mobile

    poses = [np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 1.0], [-1.0, 0.3, -2.0]])]
    plants_ = [mobile.build([spec.load("task-circle-tvf").robots.model_copy(
        update={"initial_poses": tuple(map(tuple, poses[0])), "jitter": 0.0})], "mujoco", 0.01,
        "run.control_period", poses, "unicycle", [{}], trace=trace) for trace in (False, True)]  # fmt: skip
    command = np.array([[[0.3, 0.5], [0.2, -1.0], [0.4, 2.0]]])
    for _ in range(20):
        for p in plants_:
            p.actuate(command)
            p.advance()
    plain, traced = (p.observe() for p in plants_)
    np.testing.assert_array_equal(plain.poses, traced.poses)
    assert plain.between is None and traced.between.shape == (1, plants_[1].substeps, 3, 3)
    np.testing.assert_array_equal(traced.between[0, -1], traced.poses[0])
