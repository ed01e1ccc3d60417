"""The diff-drive MJCF behaves as a unicycle: (v, omega) in, (v, omega) out, no sideways motion."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco
import numpy as np
import pytest

from formation_mj.resources import mjcf_path
from formation_mj.scene import compile_scene, compose

OBJECTS = {  # object type -> count attribute of MjModel
    mujoco.mjtObj.mjOBJ_BODY: "nbody",
    mujoco.mjtObj.mjOBJ_JOINT: "njnt",
    mujoco.mjtObj.mjOBJ_GEOM: "ngeom",
    mujoco.mjtObj.mjOBJ_SITE: "nsite",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "nu",
    mujoco.mjtObj.mjOBJ_SENSOR: "nsensor",
    mujoco.mjtObj.mjOBJ_LIGHT: "nlight",
}


def _geometry(model: mujoco.MjModel, prefix: str = "r1/") -> tuple[float, float]:
    """Wheel radius r [m] and track b [m], read the way the plant reads them."""
    r = model.geom_size[model.geom(f"{prefix}left_wheel_geom").id][0]
    left = model.body_pos[model.body(f"{prefix}left_wheel").id]
    right = model.body_pos[model.body(f"{prefix}right_wheel").id]
    return float(r), float(np.linalg.norm(left - right))


def _wheel_speeds(v: float, omega: float, r: float, b: float) -> np.ndarray:
    """Unicycle (v [m/s], omega [rad/s]) to wheel speeds (left, right) [rad/s]."""
    return np.array([(v - omega * b / 2) / r, (v + omega * b / 2) / r])


def _drive(model, v, omega, duration):
    """Hold (v, omega) from rest; return data and per-step body-frame velocities (T, 6).

    Columns: angular x, y, z [rad/s], linear x, y, z [m/s] of site ``r1/axle_center`` in its own
    (chassis-aligned) frame.
    """
    data = mujoco.MjData(model)
    data.ctrl[:2] = _wheel_speeds(v, omega, *_geometry(model))
    site = model.site("r1/axle_center").id
    steps = round(duration / model.opt.timestep)
    vel = np.zeros((steps, 6))
    for k in range(steps):
        mujoco.mj_step(model, data)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, vel[k], 1)
    return data, vel


@pytest.fixture(scope="module")
def one_robot() -> mujoco.MjModel:
    return compile_scene(compose("diffdrive", np.zeros((1, 3))))


def test_robot_file_compiles_alone_with_the_documented_geometry():
    model = mujoco.MjModel.from_xml_path(str(mjcf_path("diffdrive")))
    assert model.nbody == 4 and model.nu == 2
    assert model.body("chassis").id == 1 and np.all(model.body_pos[1] == 0)
    assert model.body_subtreemass[1] == pytest.approx(9.0)
    r, b = _geometry(model, prefix="")
    assert (r, b) == (pytest.approx(0.0975, abs=1e-12), pytest.approx(0.33, abs=1e-12))
    assert model.actuator_ctrlrange[0] == pytest.approx([-1.2 / 0.0975, 1.2 / 0.0975], rel=1e-5)
    for g in range(model.ngeom):
        visual = model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        assert model.geom_group[g] == (2 if visual else 3), model.geom(g).name


def test_scene_names_everything_and_steps_10_s_cleanly():
    model = compile_scene(compose("diffdrive", np.array([[0, 0, 0], [3, 0, np.pi / 2]])))
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for obj, count in OBJECTS.items():
        for i in range(getattr(model, count)):
            assert mujoco.mj_id2name(model, obj, i), f"unnamed {obj.name} {i}"
    data = mujoco.MjData(model)
    r, b = _geometry(model)
    data.ctrl[:] = np.r_[_wheel_speeds(1.0, 1.5, r, b), _wheel_speeds(-0.8, -2.0, r, b)]
    for _ in range(round(10.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


# Unicycle check. Tolerances: 5 % on v and omega, 1 % of v sideways (the benchmark's promise).
# What the model gives (measured, 2 ms step): v within 0.05 % (contact penetration of about 0.05 mm
# shortens the rolling radius); omega within 1 % (the outer wheel, loaded more in a turn, sinks
# more); sideways speed / v = omega / b_ref with MuJoCo's contact reference damping
# b_ref = 2 / (dmax * timeconst) = 2 / (0.95 * 0.01 s), i.e. 0.24 % at 0.5 rad/s: wheel friction
# holds the robot, and the small residue is MuJoCo's constraint stabilisation, not code.
@pytest.mark.parametrize(("v", "omega"), [(0.5, 0.0), (0.5, 0.5), (0.0, 1.0)])
def test_steady_command_gives_unicycle_velocities(one_robot, v, omega):
    settle, duration = 1.0, 3.0
    data, vel = _drive(one_robot, v, omega, duration)
    steady = vel[round(settle / one_robot.opt.timestep) :]
    v_meas, omega_meas = steady[:, 3].mean(), steady[:, 2].mean()
    if v:
        assert abs(v_meas - v) <= 0.05 * abs(v)
        assert np.abs(steady[:, 4]).max() <= 0.01 * abs(v)  # sideways, kept by friction
    assert abs(omega_meas - omega) <= 0.05 * max(abs(omega), 0.1)  # straight: |omega| < 5e-3 rad/s
    assert [w.number for w in data.warning] == [0] * len(data.warning)


def test_straight_command_moves_v_t(one_robot):
    """From rest, x(T) = v T - v^2 / (2 a), a the torque-limited start-up acceleration.

    The wheel servo saturates at its torque limit tau, so the robot starts with constant
    a = 2 tau / (r M), M = m + 2 (I_wheel + armature) / r^2 (wheel inertia reflected), and loses
    v^2 / (2 a) against the ideal v T. Tolerance 2 mm + 0.1 % of v T: the servo's exponential tail
    after saturation (< 0.1 mm at kv = 10 N m s/rad) and the rolling radius shortened by contact
    penetration (< 0.1 %).
    """
    model = one_robot
    v, duration = 0.5, 5.0
    r, _ = _geometry(model)
    tau = model.actuator_forcerange[0, 1]
    dof = model.joint("r1/left_wheel_joint").dofadr[0]
    i_wheel = model.body_inertia[model.body("r1/left_wheel").id][1] + model.dof_armature[dof]
    mass = model.body_subtreemass[model.body("r1/chassis").id] + 2 * i_wheel / r**2
    accel = 2 * tau / (r * mass)
    data, _ = _drive(model, v, 0.0, duration)
    chassis = model.body("r1/chassis").id
    x, y = data.xpos[chassis][:2]
    expected = v * duration - v**2 / (2 * accel)
    assert abs(x - expected) <= 0.002 + 0.001 * v * duration
    assert abs(y) <= 1e-9  # left/right symmetric: no drift at all


def test_composed_robots_sit_at_their_poses():
    poses = np.array([[0.0, 0.0, 0.0], [2.0, -1.5, 2.5], [-3.0, 4.0, -1.0]])
    model = compile_scene(compose("diffdrive", poses))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for k, (x, y, theta) in enumerate(poses, start=1):
        body = model.body(f"r{k}/chassis").id
        rot = data.xmat[body].reshape(3, 3)
        assert data.xpos[body] == pytest.approx([x, y, 0.0], abs=1e-12)
        assert np.arctan2(rot[1, 0], rot[0, 0]) == pytest.approx(theta, abs=1e-12)
        assert rot[2, 2] == pytest.approx(1.0, abs=1e-12)  # level
        assert model.joint(f"r{k}/root/").type == mujoco.mjtJoint.mjJNT_FREE


def test_compose_rejects_a_bad_pose_array():
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        compose("diffdrive", np.zeros(3))
