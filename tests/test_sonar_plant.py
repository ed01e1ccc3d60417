"""Seed 003's sonar robots on the taped circle (``formation_mj.plants.sonar``).

Tolerances come from what the plant is built of:

- A go lands within GO_TOL = 0.01 rad (7 mm of arc at R = 0.7 m) of its command: the encoders'
  count is 0.37 mm, the stop overshoots by at most one physics step at 0.1 m/s (0.2 mm), the
  zig-zag (RMS heading error ~0.035 rad) lengthens the path by ~0.06 %, the tyres slip a little;
  measured +0.0008 to +0.0040 rad over 81 goes of 0.1-0.3 rad (the robots go a little long). The
  tolerance is 2.5 times the worst.
- The stripe: the line follower keeps the axle within the black tape on RMS (|r - R| < 9.5 mm;
  measured 1-3 mm) and within the white tape at the end of the go (< 25 mm).
- A clean sonar reading is within delta_max (uniform noise, the median of eight cannot exceed it)
  plus the geometric bias: the nearest of 5 rays across +-0.26 rad meets the shell off its centre
  line and reads long, measured 0 to +4 mm for chords up to 0.55 m (BIAS here), up to +25 mm
  near 0.9 m.
"""

import numpy as np
import pytest
from naming import unnamed_elements

from formation_mj.plants.ring import chord
from formation_mj.plants.sonar import MujocoSonarTeam
from formation_mj.runner import OneRun
from formation_mj.schema import Departure, Sonar, Track

PERIOD = 8.0  # s: a sweep (4.4 s), the rest (1 s) and a go window of 2.6 s (0.26 m at 0.1 m/s)
GO_TOL = 0.01  # rad, see the module docstring
BIAS = 0.005  # m, a clean reading's geometric bias bound below 0.55 m
TAPE = ("tape_outer_white", "tape_black", "tape_inner_white", "tape_inner_floor")
PHASES = np.array([0.0, 0.5, 3.5])  # robot 2 0.346 m ahead of robot 1; robot 3 out of sight


def sonar_team(track: Track, phases: np.ndarray, seed: int = 0) -> OneRun:
    """A batch of one run of the plant, as a one-run law sees it."""
    return OneRun(MujocoSonarTeam([track], phases[None], PERIOD, [np.random.default_rng(seed)]))


def team(seed: int = 0, phases: np.ndarray = PHASES, **kw) -> OneRun:
    return sonar_team(Track(count=len(phases), spacing=(0.84, 2.02), **kw), phases, seed)


def data(plant: OneRun):
    """The run's MjData (a copy, kinematics and contacts of its last step's start)."""
    return plant.batch.get_data(0)


@pytest.fixture(scope="module")
def scene():
    """One team and its first observation (the constructor's sweep), before anything moves."""
    plant = team()
    return plant, plant.observe()


def test_scene_is_named_and_tape_is_visual_only(scene):
    plant, _ = scene
    model = plant.model
    assert unnamed_elements(model) == []
    ids = [model.geom(name).id for name in TAPE]
    assert (model.geom_contype[ids] == 0).all() and (model.geom_conaffinity[ids] == 0).all()
    assert (model.geom_group[ids] == 1).all()
    # the discs follow track.radius: black within 9.5 mm, white within 25 mm of R
    assert model.geom_size[ids[1], 0] == pytest.approx(0.7095)
    assert model.geom_size[ids[0], 0] == pytest.approx(0.725)
    assert plant.time == pytest.approx(0.0, abs=1e-9)
    # the rays the constructor's sweep cast: 3 robots x 6 positions x 8 pings x 5 rays, and the
    # light sensors none (nothing drove yet)
    sonar = Sonar()
    assert plant.rays.tolist() == [3 * 2 * sonar.positions * sonar.readings * sonar.rays]
    assert plant.light_rays.tolist() == [0]


def test_sonar_reads_the_robot_ahead_and_nothing_beyond(scene):
    _, first = scene
    d = chord(PHASES[1] - PHASES[0], 0.7)
    noise = Sonar().noise
    assert abs(first.readings[0, 1] - d) <= noise + BIAS  # robot 1 sees robot 2 ahead
    assert abs(first.readings[1, 0] - d) <= noise + BIAS  # robot 2 sees robot 1 behind
    # robot 3 is 1.39 m and 1.38 m from the others: beyond r_v = 1 m both ways
    assert np.isnan(first.readings[[0, 1, 2, 2], [0, 1, 0, 1]]).all()
    assert not first.false.any()


def test_go_lands_on_its_arc_along_the_stripe(scene):
    plant, _ = scene
    u = np.array([0.2, 0.2, 0.0])
    ratio = plant.actuate(u)
    assert ratio == pytest.approx(0.7 * u / plant.arc_max)
    start = plant.observe().phases
    plant.advance()
    obs = plant.observe()
    assert plant.time == pytest.approx(PERIOD, abs=1e-9)
    assert np.abs(obs.moved[:2] - 0.2).max() < GO_TOL
    # the phases are where the bodies are: atan2 of the axle midpoints, unwrapped from the start
    where = np.arctan2(obs.positions[:, 1], obs.positions[:, 0])
    assert np.angle(np.exp(1j * (obs.phases - where))) == pytest.approx(0, abs=1e-9)
    assert (obs.phases >= start - 1e-4).all()
    assert abs(obs.moved[2]) < 1e-4  # u = 0 does not move
    assert (obs.lateral < 0.0095).all()  # RMS within the black stripe
    assert (np.abs(np.hypot(*obs.positions.T) - 0.7) < 0.025).all()  # on the white tape
    assert (obs.wobble[:2] < 0.1).all()  # RMS heading error while it drives: it follows the line
    assert obs.clearance == pytest.approx(
        [np.hypot(*(obs.positions[0] - obs.positions[1]))] * 2 + [obs.clearance[2]], abs=0.01
    )  # the nearest robot's distance, at rest at the end
    tape = {plant.model.geom(name).id for name in TAPE}
    now = data(plant)
    ncon = now.ncon
    touched = set(now.contact.geom1[:ncon]) | set(now.contact.geom2[:ncon])
    assert ncon > 0 and not tape & touched, "the tape took a contact"


def test_beyond_range_reads_nan_within_range_reads():
    """On a 1.5 m circle a robot 1.2 m ahead lies in the forward beam: r_v = 1 m discards it, a
    1.3 m range reads it. At 1.2 m the 5 rays are 0.16 m apart, more than the 0.14 m shell, so
    only a ray near its edge hits it and the bias is large (measured +0.053 m): bound 0.08 m."""
    gap = 2 * np.arcsin(1.2 / 3.0)
    phases = np.array([0.0, gap, 3.6])
    for r_v, seen in ((1.0, False), (1.3, True)):
        track = Track(count=3, radius=1.5, spacing=(0.84, 2.02), sonar=Sonar(range=r_v))
        ahead = sonar_team(track, phases).observe().readings[0, 1]
        if seen:
            assert abs(ahead - 1.2) <= Sonar().noise + 0.08
        else:
            assert np.isnan(ahead)


def test_same_seed_same_bits():
    runs = []
    for _ in range(2):
        plant = team(seed=7, sonar=Sonar(miss=0.2, echoes=0.1, obstruction=0.2))
        plant.actuate(np.array([0.1, 0.25, 0.15]))
        plant.advance()
        runs.append((plant.observe(), data(plant).qpos.copy()))
    (a, qa), (b, qb) = runs
    assert qa.tobytes() == qb.tobytes()
    for field in vars(a):
        assert getattr(a, field).tobytes() == getattr(b, field).tobytes(), field


@pytest.mark.parametrize("fault", ["obstruction", "echoes"])
def test_false_readings_are_flagged(fault):
    """Robots 1.2 m apart see no robot: whatever they read is a foreign object or an echo."""
    plant = team(phases=np.array([0.0, 2.1, 4.2]), sonar=Sonar(**{fault: 0.999}))
    obs = plant.observe()
    finite = np.isfinite(obs.readings)
    assert finite.sum() >= 3
    assert (obs.false == finite).all()


def test_stalled_robot_stays_and_departed_robot_is_gone():
    plant = team(
        stalls=(Departure(robot=1, iteration=0),), leaves=(Departure(robot=3, iteration=0),)
    )
    first = plant.observe()
    assert np.isnan(first.readings[2]).all() and np.isnan(first.clearance[2])
    plant.actuate(np.array([0.2, 0.2, 0.2]))
    plant.advance()
    obs = plant.observe()
    assert abs(obs.moved[0]) < 1e-4  # stalled: the motors do not turn
    assert abs(obs.moved[1] - 0.2) < GO_TOL
    assert obs.moved[2] == 0 and obs.phases[2] == PHASES[2]  # gone: frozen
    assert np.isnan(obs.readings[2]).all() and np.isnan(obs.lateral[2])
    assert obs.positions[2] == pytest.approx(0.7 * np.array([np.cos(3.5), np.sin(3.5)]))


def test_a_robot_that_leaves_is_gone_from_the_next_observation():
    """Robot 2 leaves at iteration 1: the sweep the observation of iteration 1 shows is without
    it (as the ideal plant and the law take it), and robot 1 no longer reads a body ahead."""
    plant = team(leaves=(Departure(robot=2, iteration=1),))
    assert np.isfinite(plant.observe().readings[0, 1])  # robot 1 sees robot 2 at the start
    plant.actuate(np.zeros(3))
    plant.advance()
    obs = plant.observe()
    assert np.isnan(obs.readings[1]).all() and np.isnan(obs.readings[0, 1])
    assert np.isnan(obs.clearance[1])


def test_a_run_that_does_not_drive_first_is_in_a_batch_as_alone():
    """Run 0 stands still in the first go while run 1 drives (the batch's first inner periods are
    run 1's alone): run 0's first go, one iteration later, is the one it drives alone."""
    track = Track(count=3, spacing=(0.84, 2.02))
    both = MujocoSonarTeam([track, track], np.stack([PHASES, PHASES]), PERIOD,
                           [np.random.default_rng(s) for s in (0, 1)])  # fmt: skip
    alone = team(seed=0)
    both.actuate(np.array([[0.0, 0.0, 0.0], [0.2, 0.2, 0.2]]))
    alone.actuate(np.zeros(3))
    assert not both.advance()
    alone.advance()
    both.actuate(np.full((2, 3), 0.15))
    alone.actuate(np.full(3, 0.15))
    assert not both.advance()
    alone.advance()
    np.testing.assert_array_equal(both.qpos[0], data(alone).qpos)
    ours, its = both.observe(), alone.observe()
    for field in vars(its):
        np.testing.assert_array_equal(getattr(ours, field)[0], getattr(its, field), err_msg=field)
