"""Runner: same seed same bits, seeds that matter, divergence stops with step, time and robot."""

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.errors import DivergenceError
from formation_mj.plants.mobile import IdealUnicycle
from formation_mj.runner import run, seed_streams, setup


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
    plant = IdealUnicycle(np.zeros((1, 3)), period=0.5)
    plant.actuate(np.array([[1.0, np.pi]]))  # half a turn of radius 1/pi in 1 s
    plant.advance()
    plant.advance()
    np.testing.assert_allclose(plant.poses[0], [0.0, 2 / np.pi, np.pi], atol=1e-12)


def test_ideal_divergence_names_step_time_and_robot():
    plant = IdealUnicycle(np.zeros((3, 3)), period=0.01)
    plant.actuate(np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]))
    with pytest.raises(DivergenceError, match=r"step 1, t = 0\.0100 s, robot R2"):
        plant.advance()


def test_mujoco_divergence_names_step_time_and_robot():
    s = spec.load("tvf-quadrifolium")
    _, plant = setup(s, "mujoco", 0)
    plant.actuate(np.zeros((5, 2)))
    plant.advance()
    plant.data.qvel[plant._qvel[3, 0]] = np.inf  # robot R4 blows up
    # the period is replayed to its first failing step (no auto-reset: the clock is not put to 0)
    with pytest.raises(DivergenceError, match=r"physics step 6, from t = 0\.0100 s, R4 .*QVEL"):
        plant.advance()


def test_mujoco_warning_on_a_bad_control_names_its_robot():
    s = spec.load("tvf-quadrifolium")
    _, plant = setup(s, "mujoco", 0)
    plant.actuate(np.zeros((5, 2)))
    plant.data.ctrl[plant._ctrl[2, 1]] = np.nan  # R3's right wheel motor
    match = r"step 1, .* R3 \(joint r3/right_wheel_joint\): MuJoCo warning mjWARN_BADCTRL \(Nan"
    with pytest.raises(DivergenceError, match=match):
        plant.advance()


def test_unknown_plant_for_scenario_is_a_scenario_error():
    from formation_mj.errors import ScenarioError

    s = spec.load("tvf-quadrifolium", ['plants=["ideal"]'])
    with pytest.raises(ScenarioError, match="not offered"):
        run(s, "mujoco", duration=0.1)


def test_plant_views_read_and_write_mjdata_in_place():
    """The plants' (N, k) views are MjData's own memory at the robots' addresses."""
    import mujoco

    from formation_mj.plants.base import rows

    for name in ("tvf-quadrifolium", "circle-et-uniform"):
        _, plant = setup(spec.load(name), "mujoco", 0)
        inner = getattr(plant, "inner", plant)
        data = inner.data
        for buffer, index in ((data.qpos, inner._qpos), (data.qvel, inner._qvel)):
            view = rows(buffer, index)
            np.testing.assert_array_equal(view, buffer[index])
            assert np.shares_memory(view, buffer)
        servo = rows(data.ctrl, inner._ctrl)
        servo[:] = np.arange(servo.size).reshape(servo.shape)
        np.testing.assert_array_equal(data.ctrl[inner._ctrl], servo)
        mujoco.mj_step(inner.model, data)  # MuJoCo still owns the memory: no copy was made
    from formation_mj.errors import ConfigError

    with pytest.raises(ConfigError, match="laid out alike"):
        rows(np.zeros(10), np.array([[0, 1], [3, 5]]))


def test_another_models_warning_replays_to_a_sound_period():
    """MuJoCo has one warning handler per process: a warning of another MjData replays the
    period, which is sound, and the run goes on with the same bits as without it."""
    import mujoco

    from formation_mj.plants.base import MUJOCO_SAYS

    s = spec.load("tvf-quadrifolium")
    (_, quiet), (_, noisy) = setup(s, "mujoco", 0), setup(s, "mujoco", 0)
    for plant in (quiet, noisy):
        plant.actuate(np.tile([0.3, 0.5], (5, 1)))
        plant.advance()
    other = mujoco.MjData(noisy.model)
    other.qvel[0] = np.inf
    mujoco.mj_step(noisy.model, other)  # warns through the shared handler
    assert MUJOCO_SAYS
    quiet.advance()
    noisy.advance()
    assert not MUJOCO_SAYS
    np.testing.assert_array_equal(quiet.data.qpos, noisy.data.qpos)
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
    shares = [row[name] for name, _ in throughput.SHARES]
    assert sum(shares) == pytest.approx(1.0)
    ideal = run(spec.load("observer-square-circle"), "ideal", duration=0.5, baseline=True)
    assert ideal.raw_steps_per_s is None and "network" not in ideal.phase_s  # sends nothing
    assert throughput.row(judge(ideal))["network"] is None
    sent = run(spec.load("tvf-quadrifolium"), "ideal", duration=0.5)  # messages, timed apart
    assert sent.phase_s["network"] > 0


def test_a_state_gone_bad_in_a_periods_last_step_stops_that_period(monkeypatch):
    """MuJoCo checks qpos and qvel before it integrates: the state the last physics step of a
    period makes is checked before the law sees it, and named by that step."""
    import mujoco

    s = spec.load("tvf-quadrifolium")
    _, plant = setup(s, "mujoco", 0)
    dof = plant._qvel[1, 0]
    step = mujoco.mj_step

    def step_then_blow_up(model, data, nstep=1):  # R2 goes bad in the 10th step, the last of two
        step(model, data, nstep=nstep)
        if data.time >= 0.02 - 1e-9:
            data.qvel[dof] = np.nan

    monkeypatch.setattr(mujoco, "mj_step", step_then_blow_up)
    plant.actuate(np.zeros((5, 2)))
    plant.advance()
    with pytest.raises(DivergenceError, match=r"physics step 10, from t = 0\.0180 s, R2 .*QVEL"):
        plant.advance()
