<!--
  Differential-drive robot, Pioneer 3-DX class.

  Frame: the root body `chassis` has its origin at the axle midpoint at floor height (z = 0), x forward,
  y to the left, so a robot's planar pose (x, y, theta) is the chassis position and yaw. No free joint
  here: the scene adds one on the attachment frame.

  Numbers (Pioneer 3-DX datasheet class):
    mass 9.0 kg = chassis 7.8 kg + 2 wheels of 0.6 kg
    wheel radius r = 0.0975 m (read by the plant from geom_size of the wheel geoms, keep exact)
    track b = 0.33 m (wheel bodies at y = +-0.165, read by the plant, keep exact)
    max speed 1.2 m/s, so wheel speed limit 1.2 / 0.0975 = 12.3077 rad/s
    velocity servo kv = 10 N m s/rad: time constant about 5 ms out of saturation (reflected inertia
    about 0.047 kg m^2 per wheel); torque limit 1.5 N m per wheel, so a speed step is mostly a
    constant acceleration of 2 * 1.5 / (r * 9.81 kg effective) = 3.1 m/s^2.
  Traction and tipping: the whole robot's centre of mass sits c = 0.065 m behind the axle at
  h = 0.117 m, the caster L = 0.24 m behind the axle. Accelerating, weight shifts onto the caster
  and the wheels spin above mu g (L - c) / (L + mu h) = 4.8 m/s^2; braking, the caster lifts above
  g c / h = 5.4 m/s^2. Both stay 1.5 times above the 3.1 m/s^2 the motors can give.
  Wheel contacts: solref time constant 10 ms (5 timesteps). MuJoCo's contact reference damping
  b = 2 / (dmax * timeconst), about 210 1/s here, makes a steady turn slip sideways by
  v_side / v = omega / b (about 0.5 % at 1 rad/s); halve the time constant to halve it.
  Positive joint velocity of either wheel drives the robot forward (hinge axis +y, rolling on +x).
  The rear ball caster is frictionless (condim 1, priority over the floor).
-->
<mujoco model="diffdrive">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="diffdrive">
      <joint damping="0" armature="0.001" frictionloss="0"/>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0"/>
        <!-- Thin contact tread (2 mm): MuJoCo puts a cylinder's floor contacts at both rim edges, and a
          wide tread scrubs and chatters in turns. priority: these solref/friction win over the floor. -->
        <geom type="cylinder" size="0.0975 0.001" zaxis="0 1 0" friction="1 0.005 0.0001" condim="3"
          solref="0.01 1" priority="1" contype="1" conaffinity="1" group="3"/>
        <velocity kv="10" ctrlrange="-12.307692 12.307692" forcerange="-1.5 1.5"/>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.035" condim="1" priority="1" friction="0 0 0" solref="0.01 1"
          contype="1" conaffinity="1" group="3"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="3"/>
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
      <!-- Shell 0.42 x 0.26 x 0.18 m; 7.8 kg with the batteries low and aft: centre of mass 0.075 m
        behind the axle, 0.12 m up (box inertia of the shell). -->
      <inertial pos="-0.075 0 0.12" mass="7.8" diaginertia="0.065 0.136 0.159"/>
      <geom name="chassis_visual" class="visual" type="box" size="0.21 0.13 0.09" pos="-0.06 0 0.15"
        material="body_red"/>
      <geom name="deck_visual" class="visual" type="box" size="0.2 0.12 0.005" pos="-0.06 0 0.245"
        material="deck_black"/>
      <geom name="chassis_collision" class="collision" type="box" size="0.21 0.13 0.09"
        pos="-0.06 0 0.15"/>
      <site name="axle_center" pos="0 0 0.1" size="0.01"/>
      <site name="front_point" pos="0.15 0 0.25" size="0.01" rgba="0 0.8 0 1"/>
      <!-- Rangefinder mount on top: MuJoCo rays run along the site's +Z, here turned to point forward. -->
      <site name="sensor" pos="0.1 0 0.26" zaxis="1 0 0" size="0.01" rgba="0 0 0.8 1"/>

      <body name="left_wheel" pos="0 0.165 0.0975">
        <!-- Solid cylinder 0.6 kg, r = 0.0975 m, width 0.048 m; axis along y. -->
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.00154 0.00285 0.00154"/>
        <joint name="left_wheel_joint" class="wheel"/>
        <geom name="left_wheel_geom" class="wheel"/>
        <geom name="left_tire_visual" class="visual" type="cylinder" size="0.0975 0.024"
          zaxis="0 1 0" material="tire_black"/>
        <geom name="left_hub_visual" class="visual" type="box" size="0.06 0.026 0.012"
          material="hub_grey"/>
      </body>
      <body name="right_wheel" pos="0 -0.165 0.0975">
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.00154 0.00285 0.00154"/>
        <joint name="right_wheel_joint" class="wheel"/>
        <geom name="right_wheel_geom" class="wheel"/>
        <geom name="right_tire_visual" class="visual" type="cylinder" size="0.0975 0.024"
          zaxis="0 1 0" material="tire_black"/>
        <geom name="right_hub_visual" class="visual" type="box" size="0.06 0.026 0.012"
          material="hub_grey"/>
      </body>

      <!-- Ball caster at the rear, touching the floor at z = 0. -->
      <geom name="caster_geom" class="caster" pos="-0.24 0 0.035"/>
      <geom name="caster_visual" class="visual" type="sphere" size="0.035" pos="-0.24 0 0.035"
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
