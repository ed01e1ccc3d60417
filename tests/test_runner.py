"""Runner: same seed same bits, seeds that matter, divergence stops with step, time and robot."""

import re

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.plants.mobile import IdealUnicycle
from formation_mj.runner import build_plant, prepare, run, seed_streams


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_same_seed_same_bits(plant):
    s = spec.load("tvf-quadrifolium", ["robots.jitter=0.02"])
    a = run(s, plant, seed=7, duration=0.5).recording
    b = run(s, plant, seed=7, duration=0.5).recording
    c = run(s, plant, seed=8, duration=0.5).recording
    assert a.columns.keys() == b.columns.keys()
    for name in a.columns:
        assert a.columns[name].tobytes() == b.columns[name].tobytes(), name
    assert a.columns["poses"].tobytes() != c.columns["poses"].tobytes()


def test_seed_streams_are_independent_of_each_other():
    one, two = seed_streams(3), seed_streams(3)
    first = one["initial_poses"].normal(size=4)
    two["sensors"].normal(size=100)  # drawing from one stream leaves the others untouched
    np.testing.assert_array_equal(first, two["initial_poses"].normal(size=4))


def test_ideal_plant_moves_on_the_exact_arc():
    plant = IdealUnicycle(np.zeros((1, 1, 3)), period=0.5)  # one run of one robot
    plant.actuate(np.array([[[1.0, np.pi]]]))  # half a turn of radius 1/pi in 1 s
    plant.advance()
    plant.advance()
    np.testing.assert_allclose(plant.poses[0, 0], [0.0, 2 / np.pi, np.pi], atol=1e-12)


def test_ideal_divergence_names_step_time_and_robot():
    plant = IdealUnicycle(np.zeros((2, 3, 3)), period=0.01)
    plant.actuate(np.array([[[0.0, 0.0]] * 3, [[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]]))
    (error,) = plant.advance().values()  # run 1 leaves, run 0 goes on
    assert re.search(r"step 1, t = 0\.0100 s, robot R2", str(error))
    assert plant.alive.tolist() == [True, False] and not plant.advance()


def _mujoco_runs(name: str, runs: int = 2):
    """The batched MuJoCo plant of ``runs`` runs of a scenario (seeds 0, 1, ...)."""
    s = spec.load(name)
    prepared = [prepare(s, "mujoco", seed) for seed in range(runs)]
    laws, states, rngs = zip(*prepared, strict=True)
    return build_plant([s] * runs, "mujoco", list(states), laws[0].command, list(rngs))


def test_mujoco_divergence_names_step_time_and_robot():
    plant = _mujoco_runs("tvf-quadrifolium")
    plant.actuate(np.zeros((2, 5, 2)))
    plant.advance()
    plant.qvel[1, plant._qvel[3, 0]] = np.inf  # run 1's robot R4 blows up
    # the period is replayed to its first failing step (no auto-reset: the clock is not put to 0)
    (error,) = plant.advance().values()
    assert re.search(r"physics step 6, from t = 0\.0100 s, R4 .*QVEL", str(error))
    assert plant.alive.tolist() == [True, False]


def test_mujoco_warning_on_a_bad_control_names_its_robot():
    plant = _mujoco_runs("tvf-quadrifolium")
    plant.actuate(np.zeros((2, 5, 2)))
    plant.ctrl[0, plant._ctrl[2, 1]] = np.nan  # run 0's R3 right wheel motor
    failed = plant.advance()
    match = r"step 1, .* R3 \(joint r3/right_wheel_joint\): MuJoCo warning mjWARN_BADCTRL \(Nan"
    assert list(failed) == [0] and re.search(match, str(failed[0]))


def test_unknown_plant_for_scenario_is_a_scenario_error():
    from formation_mj.errors import ScenarioError

    s = spec.load("tvf-quadrifolium", ['plants=["ideal"]'])
    with pytest.raises(ScenarioError, match="not offered"):
        run(s, "mujoco", duration=0.1)


def test_plant_views_read_and_write_the_batch_in_place():
    """The batched plants read and write the batch's own state rows (no copy held anywhere else);
    the (N, k) views of the one-MjData plants are MjData's memory."""
    import mujoco

    from formation_mj.errors import ConfigError
    from formation_mj.plants.base import rows

    for name in ("tvf-quadrifolium", "circle-et-uniform"):
        plant = _mujoco_runs(name)
        inner = getattr(plant, "inner", plant)
        inner.ctrl[1, inner._ctrl] = np.arange(inner._ctrl.size).reshape(inner._ctrl.shape)
        data = inner.batch.get_data(1)
        np.testing.assert_array_equal(data.ctrl[inner._ctrl], inner.ctrl[1, inner._ctrl])
        np.testing.assert_array_equal(data.qpos, inner.qpos[1])
        inner.advance()
        mujoco.mj_step(inner.model, data, nstep=inner.substeps)  # the batch steps as MjData does
        np.testing.assert_array_equal(data.qpos, inner.qpos[1])
    with pytest.raises(ConfigError, match="laid out alike"):
        rows(np.zeros(10), np.array([[0, 1], [3, 5]]))


def test_another_models_warning_leaves_the_batch_alone():
    """MuJoCo has one warning handler per process: a warning of another MjData is not a run's
    (each simulation's own counters say), and the runs go on with the same bits."""
    import mujoco

    from formation_mj.plants.base import MUJOCO_SAYS

    quiet, noisy = _mujoco_runs("tvf-quadrifolium"), _mujoco_runs("tvf-quadrifolium")
    for plant in (quiet, noisy):
        plant.actuate(np.tile([0.3, 0.5], (2, 5, 1)))
        assert not plant.advance()
    other = mujoco.MjData(noisy.model)
    other.qvel[0] = np.inf
    mujoco.mj_step(noisy.model, other)  # warns through the shared handler
    assert MUJOCO_SAYS
    assert not quiet.advance() and not noisy.advance()
    np.testing.assert_array_equal(quiet.qpos, noisy.qpos)
    assert quiet.physics_steps == noisy.physics_steps == 10


def test_the_loop_times_its_phases_and_the_baseline_its_model():
    """The phases add up to the loop's wall time; the baseline is bare mj_step on the model."""
    from formation_mj import throughput
    from formation_mj.evaluate import judge

    r = run(spec.load("circle-et-uniform"), "mujoco", duration=0.5, baseline=True)
    assert set(r.phase_s) == {"observe", "law", "network", "actuate", "recording", "physics"}
    assert all(v >= 0 for v in r.phase_s.values())
    assert sum(r.phase_s.values()) == pytest.approx(r.wall_time_s, rel=0.05)
    assert r.raw_steps_per_s > 0
    row = throughput.row(judge(r))
    assert row["ratio"] == pytest.approx(r.physics_steps / r.wall_time_s / r.raw_steps_per_s)
    shares = [row[name] for name, _ in throughput.SHARES if row[name] is not None]
    assert sum(shares) == pytest.approx(1.0)
    ideal = run(spec.load("observer-square-circle"), "ideal", duration=0.5, baseline=True)
    assert ideal.raw_steps_per_s is None and "network" not in ideal.phase_s  # sends nothing
    assert throughput.row(judge(ideal))["network"] is None
    # a compiled loop's periods after the first are one phase (law, network, plant, recording)
    assert ideal.phase_s["compiled"] > 0 and ideal.phase_s["physics"] < ideal.phase_s["compiled"]
    assert sum(ideal.phase_s.values()) == pytest.approx(ideal.wall_time_s, rel=0.05)
    sent = run(spec.load("tvf-quadrifolium"), "mujoco", duration=0.5)  # messages, timed apart
    assert sent.phase_s["network"] > 0
