"""The point-robot MJCF behaves as the single integrator p_i' = u_i of seed paper 000 (eq. 4).

The robot carries its own slide joints, so it is attached WITHOUT the free joint that
``scene.compose`` adds for wheeled robots (a free joint above the slides duplicates their freedoms and
the massless attachment body does not even compile). ``_compose`` below is that attachment; once
``scene.compose`` takes ``freejoint=False`` it is used instead, and checked to give the same scene.
"""

import os
import xml.etree.ElementTree as ET

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco
import numpy as np
import pytest
from dm_control import mjcf
from naming import unnamed_elements

from formation_mj.plants import scene
from formation_mj.resources import mjcf_path


def _local_compose(positions: np.ndarray) -> mjcf.RootElement:
    """Point robots ``r1``, ``r2``, ... on world-aligned frames at (x, y, 0), no free joint."""
    root = mjcf.from_path(str(mjcf_path("arena")))
    for i, (x, y) in enumerate(np.asarray(positions, dtype=float)):
        model = mjcf.from_path(str(mjcf_path("point")))  # fresh: a model can be attached only once
        model.model = f"r{i + 1}"
        frame = root.worldbody.attach(model)
        frame.pos = [x, y, 0.0]
    return root


def _compose(positions: np.ndarray) -> mujoco.MjModel:
    """Compiled scene of point robots at positions (N, 2) x [m], y [m]."""
    positions = np.asarray(positions, dtype=float)
    poses = np.column_stack([positions, np.zeros(len(positions))])
    return scene.compile_scene(scene.compose("point", poses, freejoint=False))


def _servo(model: mujoco.MjModel) -> tuple[float, float, float]:
    """Mass m [kg], servo gain kv [N s/m] and per-step error factor rho = m / (m + h kv).

    implicitfast integrates the velocity servo implicitly: (m + h kv) v+ = m v + h kv u, so the
    velocity error u - v shrinks by rho each step, and a held command from rest lags v t by
    h u sum_n rho^n = u m / kv in position.
    """
    m = float(model.body_mass[model.body("r1/chassis").id])
    kv = float(-model.actuator_biasprm[model.actuator("r1/motor_x").id, 2])
    assert kv == pytest.approx(model.actuator_gainprm[model.actuator("r1/motor_x").id, 0])
    return m, kv, m / (m + model.opt.timestep * kv)


def _clean(data: mujoco.MjData) -> bool:
    return all(w.number == 0 for w in data.warning) and bool(np.isfinite(data.qpos).all())


@pytest.fixture(scope="module")
def one_robot() -> mujoco.MjModel:
    return _compose([[0.0, 0.0]])


def test_robot_file_compiles_alone_with_the_documented_numbers():
    model = mujoco.MjModel.from_xml_path(str(mjcf_path("point")))
    assert (model.nq, model.nv, model.nu) == (2, 2, 2)
    assert [model.joint(j).type[0] for j in ("slide_x", "slide_y")] == [
        mujoco.mjtJoint.mjJNT_SLIDE
    ] * 2
    np.testing.assert_array_equal(model.joint("slide_x").axis, [1, 0, 0])
    np.testing.assert_array_equal(model.joint("slide_y").axis, [0, 1, 0])
    assert model.body("chassis").mass[0] == 2.0
    puck = model.geom("puck_visual")
    np.testing.assert_allclose(puck.size[:2], [0.25, 0.05])  # radius, half-height [m]
    ball = model.geom("puck_collision")  # sphere of the puck's radius at its mid-height
    assert ball.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE and ball.size[0] == puck.size[0]
    np.testing.assert_array_equal(ball.pos, puck.pos)
    for name in ("motor_x", "motor_y"):
        act = model.actuator(name)
        np.testing.assert_array_equal(act.ctrlrange, [-5000, 5000])
        assert act.ctrllimited[0] == 1 and act.forcelimited[0] == 0
    # The controlled point is the puck centre; the rangefinder looks along +x.
    np.testing.assert_allclose(model.site("center").pos, puck.pos)
    sensor_z = np.zeros(9)
    mujoco.mju_quat2Mat(sensor_z, model.site("sensor").quat)
    np.testing.assert_allclose(sensor_z.reshape(3, 3)[:, 2], [1, 0, 0], atol=1e-12)
    # Visual geoms in group 2 never collide; the collision geom is in group 3.
    for g in range(model.ngeom):
        if model.geom_group[g] == 2:
            assert model.geom_contype[g] == model.geom_conaffinity[g] == 0
        else:
            assert model.geom_group[g] == 3


def test_every_element_is_named():
    tree = ET.parse(mjcf_path("point"))
    for section in ("asset", "worldbody", "actuator", "sensor"):  # not <default>: classes only
        for el in tree.find(section).iter():
            if el.tag not in (section, "inertial"):  # inertial takes no name
                assert el.get("name"), f"unnamed <{el.tag}> in point.xml <{section}>"
    model = _compose([[0.0, 0.0], [3.0, 0.0]])
    assert unnamed_elements(model) == []


def test_pucks_touch_each_other_not_the_floor():
    """MuJoCo contacts a geom pair when (contype1 & conaffinity2) or (contype2 & conaffinity1)."""
    model = _compose([[0.0, 0.0], [0.45, 0.0]])  # radii 0.25: 0.05 m overlap
    floor = model.geom("floor").id
    pucks = [model.geom(f"r{i}/puck_collision").id for i in (1, 2)]

    def touch(a: int, b: int) -> bool:
        return bool(
            model.geom_contype[a] & model.geom_conaffinity[b]
            or model.geom_contype[b] & model.geom_conaffinity[a]
        )

    assert not touch(pucks[0], floor) and touch(*pucks)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pairs = {tuple(sorted(c.geom)) for c in data.contact[: data.ncon]}
    assert pairs == {tuple(sorted(pucks))}


def test_head_on_pucks_stop_at_moderate_speed():
    """Both commanded at 10 m/s towards each other: stopped, not passed through (header: the peak
    overlap is about 0.018 s * v, 0.18 m here; above about 25 m/s the servo pushes them through)."""
    model = _compose([[0.0, 0.0], [1.0, 0.0]])
    data = mujoco.MjData(model)
    data.ctrl[:] = [10.0, 0.0, -10.0, 0.0]
    gap = []
    for _ in range(500):
        mujoco.mj_step(model, data)
        gap.append(1.0 + data.qpos[2] - data.qpos[0])  # centre distance [m]
    radius = model.geom_size[model.geom("r1/puck_collision").id, 0]
    assert 2 * radius - min(gap) < 0.25 and 2 * radius - gap[-1] < 0.1
    assert data.ncon > 0 and _clean(data)


def test_steady_command_tracks_within_1_percent_in_two_steps(one_robot):
    """Error factor rho per 2 ms step (1/11): 9.1 % after one step, 0.83 % after two (4 ms)."""
    _, _, rho = _servo(one_robot)
    u = np.array([30.0, -20.0])
    data = mujoco.MjData(one_robot)
    data.ctrl[:] = u
    site = one_robot.site("r1/center").id
    vel = np.zeros(6)
    for n in range(1, 6):
        mujoco.mj_step(one_robot, data)
        mujoco.mj_forward(one_robot, data)  # mj_step leaves the kinematics of the step's start
        mujoco.mj_objectVelocity(one_robot, data, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
        np.testing.assert_allclose(vel[3:5], u * (1 - rho**n), rtol=1e-9)  # measured = derived
        assert vel[5] == 0.0 and not vel[:3].any()  # planar, no rotation
        if n >= 2:
            assert np.linalg.norm(vel[3:5] - u) < 0.01 * np.linalg.norm(u)
    assert _clean(data)


def test_displacement_over_1_s_is_v_t_less_the_servo_lag(one_robot):
    """From rest, a held command moves u (t - m / kv): 6 mm short of u t at 30 m/s, kv = 1e4 N s/m."""
    m, kv, _ = _servo(one_robot)
    u = np.array([30.0, -20.0])
    data = mujoco.MjData(one_robot)
    site = one_robot.site("r1/center").id
    mujoco.mj_forward(one_robot, data)
    start = data.site_xpos[site].copy()
    data.ctrl[:] = u
    steps = round(1.0 / one_robot.opt.timestep)
    for _ in range(steps):
        mujoco.mj_step(one_robot, data)
    mujoco.mj_forward(one_robot, data)  # site_xpos of the final state, not of the last step's start
    t = steps * one_robot.opt.timestep
    moved = data.site_xpos[site] - start
    np.testing.assert_allclose(moved[:2], u * (t - m / kv), rtol=0, atol=1e-9)
    assert np.all(np.abs(moved[:2] - u * t) <= np.abs(u) * m / kv * (1 + 1e-6))
    assert moved[2] == 0.0
    assert _clean(data)


def test_10_s_of_random_commands_steps_cleanly():
    """Uniform commands over the whole ctrlrange, new every 10 ms: no warning, no NaN, tracked."""
    model = _compose([[0.0, 0.0], [100.0, 0.0]])
    _, _, rho = _servo(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    hold = round(0.01 / model.opt.timestep)
    lo, hi = model.actuator_ctrlrange.T
    worst = 0.0
    for _ in range(round(10.0 / 0.01)):
        data.ctrl[:] = rng.uniform(lo, hi)
        start = data.qvel.copy()
        for _ in range(hold):
            mujoco.mj_step(model, data)
        if data.ncon == 0:  # unless the pucks met, the error after 5 steps is rho^5 of the jump
            err = np.abs(data.qvel - data.ctrl) - rho**hold * np.abs(data.ctrl - start)
            worst = max(worst, float(np.abs(err).max()))
    assert _clean(data)
    assert np.isfinite(data.qvel).all() and np.isfinite(data.qacc).all()
    assert worst < 1e-6  # m/s, against jumps of up to 10^4 m/s


def test_composed_robots_sit_where_asked():
    positions = np.array([[1.0, 2.0], [-30.0, 45.5]])
    model = _compose(positions)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for i, (x, y) in enumerate(positions):
        center = data.site_xpos[model.site(f"r{i + 1}/center").id]
        np.testing.assert_allclose(center, [x, y, 0.055], atol=1e-12)
    for _ in range(500):  # 1 s at rest, gravity on: no z freedom, so nothing moves
        mujoco.mj_step(model, data)
    for i, (x, y) in enumerate(positions):
        center = data.site_xpos[model.site(f"r{i + 1}/center").id]
        np.testing.assert_allclose(center, [x, y, 0.055], atol=1e-12)
    assert _clean(data)


def test_scene_compose_without_freejoint_matches_the_local_attachment():
    positions = np.array([[1.0, 2.0], [-3.0, 4.0]])
    ours = scene.compile_scene(_local_compose(positions))
    theirs = _compose(positions)
    assert (ours.nq, ours.nv, ours.nu, ours.nbody) == (
        theirs.nq,
        theirs.nv,
        theirs.nu,
        theirs.nbody,
    )
    np.testing.assert_array_equal(ours.body_pos, theirs.body_pos)
    np.testing.assert_array_equal(ours.body_quat, theirs.body_quat)
