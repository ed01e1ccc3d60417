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
