"""The diff-drive MJCF behaves as a unicycle: (v, omega) in, (v, omega) out, no sideways motion."""

import os
import xml.etree.ElementTree as ET

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco
import numpy as np
import pytest
from naming import unnamed_elements

from formation_mj.plants.scene import compile_scene, compose
from formation_mj.resources import mjcf_path


def _geometry(model: mujoco.MjModel, prefix: str = "r1/") -> tuple[float, float]:
    """Wheel radius r [m] and track b [m], read the way the plant reads them."""
    r = model.geom_size[model.geom(f"{prefix}left_wheel_geom").id][0]
    left = model.body_pos[model.body(f"{prefix}left_wheel").id]
    right = model.body_pos[model.body(f"{prefix}right_wheel").id]
    return float(r), float(np.linalg.norm(left - right))


def _wheel_speeds(v: float, omega: float, r: float, b: float) -> np.ndarray:
    """Unicycle (v [m/s], omega [rad/s]) to wheel speeds (left, right) [rad/s]."""
    return np.array([(v - omega * b / 2) / r, (v + omega * b / 2) / r])


def _drive(model, v, omega, duration, on_step=None):
    """Hold (v, omega) from rest; return data and per-step body-frame velocities (T, 6).

    Columns: angular x, y, z [rad/s], linear x, y, z [m/s] of site ``r1/axle_center`` in its own
    (chassis-aligned) frame. ``on_step(k, data)``, if given, is called before step k, with the state
    after step k - 1: to change the command or to record.
    """
    data = mujoco.MjData(model)
    data.ctrl[:2] = _wheel_speeds(v, omega, *_geometry(model))
    site = model.site("r1/axle_center").id
    steps = round(duration / model.opt.timestep)
    vel = np.zeros((steps, 6))
    for k in range(steps):
        if on_step is not None:
            on_step(k, data)
        mujoco.mj_step(model, data)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, vel[k], 1)
    return data, vel


def _normal_forces(model, data, geoms: list[str]) -> np.ndarray:
    """Floor normal force [N] on each named geom, summed over its contacts (0 when out of contact)."""
    ids = [model.geom(g).id for g in geoms]
    out, wrench = np.zeros(len(ids)), np.zeros(6)
    for i in range(data.ncon):
        pair = data.contact[i].geom
        for j, g in enumerate(ids):
            if g in pair:
                mujoco.mj_contactForce(model, data, i, wrench)
                out[j] += wrench[0]
    return out


def _start_accel(model, prefix: str = "r1/") -> float:
    """Torque-limited start-up acceleration a = 2 tau / (r M) [m/s^2].

    The wheel servo saturates at its torque limit tau, so a speed step is a constant acceleration;
    M = m + 2 (I_wheel + armature) / r^2 is the mass with the wheels' and rotors' inertia reflected.
    """
    r, _ = _geometry(model, prefix)
    tau = model.actuator_forcerange[0, 1]
    dof = model.joint(f"{prefix}left_wheel_joint").dofadr[0]
    i_wheel = model.body_inertia[model.body(f"{prefix}left_wheel").id][1] + model.dof_armature[dof]
    mass = model.body_subtreemass[model.body(f"{prefix}chassis").id] + 2 * i_wheel / r**2
    return 2 * tau / (r * mass)


@pytest.fixture(scope="module")
def one_robot() -> mujoco.MjModel:
    return compile_scene(compose("diffdrive", np.zeros((1, 3))))


def test_robot_file_compiles_alone_with_the_documented_geometry():
    model = mujoco.MjModel.from_xml_path(str(mjcf_path("diffdrive")))
    assert model.nbody == 4 and model.nu == 2
    assert model.body("chassis").id == 1 and np.all(model.body_pos[1] == 0)
    assert model.body_subtreemass[1] == pytest.approx(0.54)
    r, b = _geometry(model, prefix="")
    assert (r, b) == (pytest.approx(0.021, abs=1e-12), pytest.approx(0.105, abs=1e-12))
    assert model.actuator_ctrlrange[0] == pytest.approx([-1.0 / 0.021, 1.0 / 0.021], rel=1e-6)
    assert model.site("front_point").pos == pytest.approx([0.15, 0, 0.06])
    # Compact: the round shell fits inside 0.14 m, so front points 0.3 m apart leave the bodies clear.
    shell = model.geom("chassis_collision")
    assert shell.size[0] * 2 == pytest.approx(0.14) and model.geom_rbound[shell.id] < 0.08
    # Mass properties are given, not derived from geoms: every body has an <inertial>.
    root = ET.parse(mjcf_path("diffdrive")).getroot()
    bodies = root.iter("body")
    assert all(body.find("inertial") is not None for body in bodies)
    for g in range(model.ngeom):
        visual = model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        assert model.geom_group[g] == (2 if visual else 3), model.geom(g).name


def test_scene_names_everything_and_steps_10_s_cleanly():
    model = compile_scene(compose("diffdrive", np.array([[0, 0, 0], [3, 0, np.pi / 2]])))
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert unnamed_elements(model) == []
    data = mujoco.MjData(model)
    r, b = _geometry(model)
    commands = np.r_[_wheel_speeds(0.8, 1.5, r, b), _wheel_speeds(-0.8, -2.0, r, b)]
    assert np.abs(commands).max() <= model.actuator_ctrlrange[0, 1]  # within the wheel limit
    data.ctrl[:] = commands
    for _ in range(round(10.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


# Unicycle check. Tolerances: 5 % on v and omega, 1 % of v sideways (the benchmark's promise).
# What the model gives (measured, 2 ms step): v within 0.03 % (contact penetration of about 0.01 mm
# shortens the rolling radius); omega within 0.06 % (one point contact under each wheel);
# sideways speed / v = omega / b_ref with MuJoCo's contact reference damping b_ref, measured
# 0.28 % per rad/s at the wheels' 5 ms contact time constant (0.58 % at 2 rad/s, 0.87 % at 3 rad/s):
# wheel friction holds the robot, and the small residue is MuJoCo's constraint stabilisation, not
# code. The 1 % bound holds for |omega| up to 3 rad/s and fails above about 3.4 rad/s; the turn rates
# used here go to 2 rad/s, and to 3 rad/s for the edge of that range.
@pytest.mark.parametrize(
    ("v", "omega"),
    [(0.5, 0.0), (0.5, 0.5), (0.5, 2.0), (0.3, -2.0), (-0.5, 1.0), (0.5, 3.0), (0.0, 1.0)],
)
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

    The robot starts with constant a = 2 tau / (r M) (see ``_start_accel``) and loses v^2 / (2 a)
    against the ideal v T. Tolerance 2 mm + 0.1 % of v T: the servo's exponential tail after
    saturation (tau / kv r times the 4.4 ms time constant, about 0.1 mm) and the rolling radius
    shortened by contact penetration (< 0.05 %).
    """
    model = one_robot
    v, duration = 0.5, 5.0
    accel = _start_accel(model)
    assert 4.0 <= accel <= 5.5  # the documented motor budget, about 5 m/s^2
    data, _ = _drive(model, v, 0.0, duration)
    chassis = model.body("r1/chassis").id
    x, y = data.xpos[chassis][:2]
    expected = v * duration - v**2 / (2 * accel)
    assert abs(x - expected) <= 0.002 + 0.001 * v * duration
    assert abs(y) <= 1e-9  # left/right symmetric: no drift at all


def test_reversal_is_torque_limited_and_stays_level(one_robot):
    """+0.8 m/s, then -0.8 m/s: reverses in 1.6 / a, no tipping, no hop, wheels loaded throughout.

    The robot first settles at rest for 0.2 s (it is placed without contact penetration), then starts
    at +0.8 m/s, and switches to -0.8 m/s 1 s later.

    Measured: 0.342 s from the switch to 99 % of -0.8 m/s (1.6 m/s / 4.72 m/s^2 = 0.339 s); chassis
    height within 0.02 mm of rest, tilt 0.22 mrad at most; wheels' floor load 3.43 N or more of the
    5.30 N weight, every wheel and both casters in contact at every step.
    """
    model = one_robot
    r, b = _geometry(model)
    dt = model.opt.timestep
    v, start, switch, duration = 0.8, 0.2, 1.2, 2.2
    k_start, k_switch = round(start / dt), round(switch / dt)
    chassis = model.body("r1/chassis").id
    geoms = [
        f"r1/{g}"
        for g in ("left_wheel_geom", "right_wheel_geom", "caster_geom", "front_caster_geom")
    ]
    steps = round(duration / dt)
    z, tilt, loads = np.zeros(steps), np.zeros(steps), np.zeros((steps, len(geoms)))

    def record(k, data):
        if k == 0:
            data.ctrl[:2] = 0.0
        if k == k_start:
            data.ctrl[:2] = _wheel_speeds(v, 0.0, r, b)
        if k == k_switch:
            data.ctrl[:2] = _wheel_speeds(-v, 0.0, r, b)
        if k:
            z[k - 1] = data.xpos[chassis][2]
            tilt[k - 1] = np.arccos(np.clip(data.xmat[chassis][8], -1, 1))  # chassis z-axis vs up
            loads[k - 1] = _normal_forces(model, data, geoms)

    data, vel = _drive(model, v, 0.0, duration, on_step=record)
    z[-1], loads[-1] = data.xpos[chassis][2], _normal_forces(model, data, geoms)
    assert [w.number for w in data.warning] == [0] * len(data.warning)

    accel = _start_accel(model)
    after = vel[k_switch:, 3]
    t_reverse = (np.argmax(after <= -0.99 * v) + 1) * dt
    assert after.min() <= -0.99 * v  # it does get there
    assert 2 * v / accel <= t_reverse <= 2 * v / accel + 0.02  # torque-limited, no slip
    assert after[round(0.5 / dt) :] == pytest.approx(-v, rel=0.01)  # and holds -0.8 m/s

    settled = slice(round(0.1 / dt), steps)  # after the first touch-down
    assert np.abs(z[settled]).max() <= 1e-4  # no hop: within 0.1 mm of the floor height
    assert tilt[settled].max() <= 1e-3  # no tipping: pitch and roll under 1 mrad
    assert np.all(loads[settled] > 0)  # every wheel and caster in contact at every step
    # Traction: the wheels' floor load carries the motors' acceleration with 30 % to spare (mu = 1).
    weight = model.body_subtreemass[chassis] * -model.opt.gravity[2]
    mu = model.geom_friction[model.geom(geoms[0]).id][0]
    wheel_load = loads[settled, :2].sum(axis=1)
    assert mu * wheel_load.min() >= 1.3 * model.body_subtreemass[chassis] * accel
    assert wheel_load.min() >= 0.6 * weight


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
