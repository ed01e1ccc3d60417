<!--
  Sonar robot of seed 003 (§3.1): a castor-wheeled differential-drive robot with wheel encoders,
  three downward light sensors for line following, and an ultrasonic rangefinder on a servo. The
  chassis, wheels, casters, contacts and wheel servos are diffdrive.xml's, unchanged (its header
  has their numbers: mass 0.54 kg, round shell 0.14 m across (radius 0.07 m), z 0.006 to
  0.058 m, wheel radius 0.021 m, track 0.105 m, wheel speed limit 47.6 rad/s, torque limit
  0.05 N m, 2 ms timestep).

  Frame: the root body `chassis` has its origin at the axle midpoint at floor height, x forward, y
  to the left; the scene adds the free joint.

  Added here:
    Wheel encoders: jointpos sensors on the wheel hinges (the plant quantises them to 360 counts per
    revolution, 0.37 mm of travel per count).
    Light sensors: three sites 0.045 m ahead of the axle (just behind the front caster at 0.058 m),
    at y = +0.012, 0, -0.012 m (12 mm apart: with a 19 mm black stripe the middle one alone sees
    black when centred within 2.5 mm, two see it within 9.5 mm), 5 mm above the floor (under the
    shell's bottom at 6 mm, above the 0.4 mm tape stack), their +Z pointing down: the plant casts a
    ray along it against the floor and tape groups (0, 1) and reads the hit geom's reflectance.
    Sonar: a mast body `sonar_mast` on the vertical hinge `servo` at the robot's centre, 0.05 m up
    (above the wheels' tops at 0.042 m, below the shell's top at 0.058 m, so a horizontal beam meets
    another robot's shell, and casting with bodyexclude = this chassis leaves nothing of this robot
    in the sonar's geom group 3: the mast has visual geoms only). The transducer site `sonar` sits
    0.02 m out along the mast's x (the sensor's offset from the robot centre the plant calibrates
    for), its +Z along the beam. Servo angle 0 looks forward, pi backward.
    Servo: range -0.75 to 3.90 rad, covering the forward positions 0, +-7 pi / 36 (+-0.611) and the
    backward ones pi, pi +- 7 pi / 36 (2.531 to 3.752) with 0.14 rad to spare: a 266 degree servo
    (a hobby servo with a 180 degree gearbox would need the sensor turned on a second horn; the
    paper does not say which). Mast 0.01 kg (inertia 2e-6 kg m^2) plus a gear-train armature of
    1e-4 kg m^2: I = 1.02e-4 kg m^2. Position servo kp = 0.064 N m/rad, kv = 0.0051 N m s/rad:
    omega_n = sqrt(kp / I) = 25 rad/s, damping ratio kv / (2 sqrt(kp I)) = 1.0 (critically damped,
    no ringing): a step settles to 2 % in 5.8 / omega_n = 0.23 s. Torque limit 0.15 N m (a micro
    servo's stall torque, 1.5 kg cm). The plant settles the servo 0.30 s at each position.
-->
<mujoco model="sonar">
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
      <default class="servo">
        <!-- Sonar servo: a gear train's armature, position control (numbers in the header). -->
        <joint type="hinge" axis="0 0 1" armature="1e-4" damping="0" range="-0.75 3.9"/>
        <position kp="0.064" kv="0.0051" ctrlrange="-0.75 3.9" forcerange="-0.15 0.15"/>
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
    <material name="sonar_blue" rgba="0.1 0.3 0.8 1"/>
    <material name="can_silver" rgba="0.8 0.8 0.85 1"/>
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
      <!-- Light sensors: 0.045 m ahead of the axle, 12 mm apart, 5 mm up, +Z down. -->
      <site name="light_left" pos="0.045 0.012 0.005" zaxis="0 0 -1" size="0.003" rgba="1 1 0 1"/>
      <site name="light_center" pos="0.045 0 0.005" zaxis="0 0 -1" size="0.003" rgba="1 1 0 1"/>
      <site name="light_right" pos="0.045 -0.012 0.005" zaxis="0 0 -1" size="0.003" rgba="1 1 0 1"/>

      <!-- Sonar mast on the servo, at the centre, 0.05 m up; drawn on the deck (visual only). -->
      <body name="sonar_mast" pos="0 0 0.05">
        <inertial pos="0 0 0" mass="0.01" diaginertia="2e-6 2e-6 2e-6"/>
        <joint name="servo" class="servo"/>
        <geom name="mast_visual" class="visual" type="cylinder" size="0.004 0.012" pos="0 0 0.012"
          material="hub_grey"/>
        <geom name="sonar_board_visual" class="visual" type="box" size="0.004 0.022 0.01"
          pos="0.016 0 0.022" material="sonar_blue"/>
        <geom name="sonar_can_left_visual" class="visual" type="cylinder" size="0.008 0.003"
          pos="0.023 0.012 0.022" zaxis="1 0 0" material="can_silver"/>
        <geom name="sonar_can_right_visual" class="visual" type="cylinder" size="0.008 0.003"
          pos="0.023 -0.012 0.022" zaxis="1 0 0" material="can_silver"/>
        <!-- The beam's origin: 0.02 m from the robot centre, +Z along the beam. -->
        <site name="sonar" pos="0.02 0 0" zaxis="1 0 0" size="0.004" rgba="0 0 0.8 1"/>
      </body>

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
    <position name="servo_motor" class="servo" joint="servo"/>
  </actuator>

  <sensor>
    <jointvel name="left_wheel_speed" joint="left_wheel_joint"/>
    <jointvel name="right_wheel_speed" joint="right_wheel_joint"/>
    <jointpos name="left_wheel_encoder" joint="left_wheel_joint"/>
    <jointpos name="right_wheel_encoder" joint="right_wheel_joint"/>
    <jointpos name="servo_angle" joint="servo"/>
  </sensor>
</mujoco>
