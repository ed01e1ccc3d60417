<!--
  Differential-drive robot, compact lab robot of Khepera IV class: the footprint and mass of that
  robot, not a copy of its datasheet; top speed set to 1.0 m/s. (A Pioneer 3-DX-sized body cannot run
  seed 001: front points 0.15 m ahead of the axle and d = 0.3 m need a body well under 0.3 m across.)

  Frame: the root body `chassis` has its origin at the axle midpoint at floor height (z = 0), x forward,
  y to the left, so a robot's planar pose (x, y, theta) is the chassis position and yaw. No free joint
  here: the scene adds one on the attachment frame. The axle is at the centre of the round body.

  Numbers:
    mass 0.54 kg = chassis 0.51 kg + 2 wheels of 0.015 kg; round shell 0.14 m across, 0.06 m tall
    (floor clearance 6 mm); whole-robot centre of mass on the axle (c = 0), h = 0.022 m up.
    wheel radius r = 0.021 m (read by the plant from geom_size of the wheel geoms, keep exact)
    track b = 0.105 m (wheel bodies at y = +-0.0525, read by the plant, keep exact)
    max speed 1.0 m/s, so wheel speed limit 1.0 / 0.021 = 47.619048 rad/s
    armature 1e-4 kg m^2 per wheel: a gear-motor rotor of about 1.1e-7 kg m^2 seen through a 30:1
    gearbox (J N^2). It is 30 times the wheel's own inertia and doubles the effective mass to
    M = m + 2 (I_wheel + armature) / r^2 = 1.01 kg, as in real small geared robots. It also keeps
    kv * timestep / (wheel inertia) near 1: with a 1e-5 rotor the servo and the wheel contact ring
    (30 % overshoot at 2 ms), because implicitfast treats kv implicitly but the contact solve does not.
    velocity servo kv = 0.05 N m s/rad: time constant (M / 2) r^2 / kv = 4.4 ms out of saturation
    (measured: 63 % of a small speed step in 6 ms, one 2 ms step of it latency; no overshoot).
    Torque limit 0.05 N m per wheel (small gear motor), so a speed step is mostly a constant
    acceleration of 2 * 0.05 / (r * 1.01 kg) = 4.7 m/s^2.
  Traction and tipping: one rear caster cannot give 5 m/s^2 in this footprint (with the caster at most
  0.055 m behind the axle and h = 0.022 m, the wheel-spin and caster-lift limits meet at about
  5.5 m/s^2 whatever the centre of mass), so there are two spring-loaded ball casters, front and rear,
  L = 0.058 m from the axle. The casters' contacts are softer (solref 0.0113 against the wheels' 0.005:
  one contact per wheel, so a caster's contact is sqrt(2) softer than when each wheel made two), so at
  rest the wheels carry 72 % of the weight (3.82 N, measured). Starting or braking at 4.7 m/s^2
  moves load from one caster to the other; the wheels' load stays at 3.43 N or more and neither caster
  unloads (both keep 0.05 N or more, measured). The wheels would spin above mu N_wheels / m =
  3.43 / 0.54 = 6.4 m/s^2 (mu = 1), and if a caster did lift, above mu g / (1 + mu h / L) = 7.1 m/s^2:
  1.35 times what the motors can give. Tipping needs g L / h = 26 m/s^2 (over a caster) or
  g (b / 2) / h = 23 m/s^2 sideways (over a wheel). Pitch stays under 3e-4 rad, the chassis within
  0.02 mm of its rest height.
  Contacts: four per robot, one under each wheel and one under each caster (a sphere of the wheel's
  radius on the hinge rolls as a disc with a single contact; a cylinder made two, one at each rim
  edge), and the shells meet only other shells. Five robots make 20 contacts (50 constraint rows)
  where cylinder wheels made 30 (90): raw mj_step 11.4 k -> 15.4 k steps/s for tvf-quadrifolium's
  five robots, 11.0 k -> 13.4 k for six (one run of each, this machine). The unicycle checks hold
  as before, and the turn rate is closer (0.06 % against 0.5 %: no rim edge sinks in a turn).
  Wheel contacts: solref time constant 5 ms (2.5 timesteps; MuJoCo's floor is 2). MuJoCo's contact
  reference damping b_ref ~ 2 / (dmax * timeconst) makes a steady turn slip sideways by
  v_side / v = omega / b_ref: measured 0.28 % per rad/s (b_ref about 360 1/s), so under 1 % for
  |omega| <= 3 rad/s; above about 3.4 rad/s the bound fails (1.0 % mean and chatter at 3.5 rad/s).
  A 10 ms time constant would give 0.53 % per rad/s, 1.1 % at 2 rad/s.
  Positive joint velocity of either wheel drives the robot forward (hinge axis +y, rolling on +x).
  The ball casters are frictionless (condim 1, priority over the floor).
-->
<mujoco model="diffdrive">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="diffdrive">
      <joint damping="0" armature="1e-4" frictionloss="0"/>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0"/>
        <!-- Contact wheel: a sphere of the wheel's radius on the axle, so one point contact under the
          axle (the unicycle's rolling contact), where a cylinder gives two, one at each rim edge. The
          wheel is a hinge, so the sphere rolls as a disc. priority: these solref/friction win over the
          floor. contype 0, conaffinity 1: it touches the floor (contype 1) and nothing else, not
          another robot's wheels or casters; robots meet through their shells. -->
        <geom type="sphere" size="0.021" friction="1 0.005 0.0001" condim="3" solref="0.005 1"
          priority="1" contype="0" conaffinity="1" group="3"/>
        <velocity kv="0.05" ctrlrange="-47.619048 47.619048" forcerange="-0.05 0.05"/>
      </default>
      <default class="caster">
        <!-- Spring-loaded ball: a softer contact than the wheels', so the wheels keep most of the load.
          It touches the floor only, as the wheels do. -->
        <geom type="sphere" size="0.006" condim="1" priority="1" friction="0 0 0" solref="0.0113 1"
          contype="0" conaffinity="1" group="3"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- The shell touches other robots' shells only (bit 3): with 6 mm of floor clearance a
          shell-floor pair never makes a contact, and is not tested every step. -->
        <geom contype="4" conaffinity="4" group="3"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_red" rgba="0.75 0.1 0.1 1"/>
    <material name="deck_black" rgba="0.15 0.15 0.15 1"/>
    <material name="tire_black" rgba="0.05 0.05 0.05 1"/>
    <material name="hub_grey" rgba="0.6 0.6 0.6 1"/>
  </asset>

  <worldbody>
    <body name="chassis" childclass="diffdrive">
      <!-- Shell 0.14 m across, z 0.006 to 0.058 m; 0.51 kg with battery and motors low: centre of mass
        over the axle, 0.022 m up (inertia of a uniform disc of the shell's size). -->
      <inertial pos="0 0 0.022" mass="0.51" diaginertia="0.00074 0.00074 0.00125"/>
      <geom name="chassis_visual" class="visual" type="cylinder" size="0.07 0.026" pos="0 0 0.032"
        material="body_red"/>
      <geom name="deck_visual" class="visual" type="cylinder" size="0.068 0.001" pos="0 0 0.059"
        material="deck_black"/>
      <geom name="chassis_collision" class="collision" type="cylinder" size="0.07 0.026"
        pos="0 0 0.032"/>
      <site name="axle_center" pos="0 0 0.021" size="0.005"/>
      <!-- Virtual point 0.15 m ahead of the axle (outside the body), drawn at deck height. -->
      <site name="front_point" pos="0.15 0 0.06" size="0.005" rgba="0 0.8 0 1"/>
      <!-- Rangefinder at the front rim, mid-height, so its ray meets other robots' shells: MuJoCo rays
        run along the site's +Z, here turned to point forward (the site's own body is excluded). -->
      <site name="sensor" pos="0.068 0 0.035" zaxis="1 0 0" size="0.004" rgba="0 0 0.8 1"/>

      <body name="left_wheel" pos="0 0.0525 0.021">
        <!-- Solid cylinder 0.015 kg, r = 0.021 m, width 0.008 m; axis along y. -->
        <inertial pos="0 0 0" mass="0.015" diaginertia="1.734e-6 3.3075e-6 1.734e-6"/>
        <joint name="left_wheel_joint" class="wheel"/>
        <geom name="left_wheel_geom" class="wheel"/>
        <geom name="left_tire_visual" class="visual" type="cylinder" size="0.021 0.004"
          zaxis="0 1 0" material="tire_black"/>
        <geom name="left_hub_visual" class="visual" type="box" size="0.012 0.0045 0.003"
          material="hub_grey"/>
      </body>
      <body name="right_wheel" pos="0 -0.0525 0.021">
        <inertial pos="0 0 0" mass="0.015" diaginertia="1.734e-6 3.3075e-6 1.734e-6"/>
        <joint name="right_wheel_joint" class="wheel"/>
        <geom name="right_wheel_geom" class="wheel"/>
        <geom name="right_tire_visual" class="visual" type="cylinder" size="0.021 0.004"
          zaxis="0 1 0" material="tire_black"/>
        <geom name="right_hub_visual" class="visual" type="box" size="0.012 0.0045 0.003"
          material="hub_grey"/>
      </body>

      <!-- Ball casters at the rear and the front, touching the floor at z = 0. -->
      <geom name="caster_geom" class="caster" pos="-0.058 0 0.006"/>
      <geom name="caster_visual" class="visual" type="sphere" size="0.006" pos="-0.058 0 0.006"
        material="hub_grey"/>
      <geom name="front_caster_geom" class="caster" pos="0.058 0 0.006"/>
      <geom name="front_caster_visual" class="visual" type="sphere" size="0.006" pos="0.058 0 0.006"
        material="hub_grey"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel_motor" class="wheel" joint="left_wheel_joint"/>
    <velocity name="right_wheel_motor" class="wheel" joint="right_wheel_joint"/>
  </actuator>

  <sensor>
    <jointvel name="left_wheel_speed" joint="left_wheel_joint"/>
    <jointvel name="right_wheel_speed" joint="right_wheel_joint"/>
  </sensor>
</mujoco>
