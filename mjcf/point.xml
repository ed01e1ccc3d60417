<!--
  Point robot for seed paper 000: each robot is a kinematic point, p_i' = u_i (eq. 4), with u_i a planar
  velocity. Embodied as an air-hockey-style puck driven by two stiff velocity servos, one per world axis.
  The scenario runs at the paper's scale (circle radius r = 100 length units read as metres, tangential
  speed 40 m/s), so this is a fast holonomic vehicle, not a model of any lab robot.

  Frame: the root body `chassis` has its origin at floor height (z = 0) and carries the two slide joints
  `slide_x` (axis 1 0 0) and `slide_y` (axis 0 1 0); their qpos is the displacement [m] from the
  attachment point, their qvel the planar velocity [m/s]. The controlled point p_i IS the puck centre:
  site `center`. The robot has no heading (a point); site `sensor` looks along the frame's +x.

  Attachment: NO free joint. This file must be attached to a world-aligned frame WITHOUT the
  free joint that scene.compose adds for wheeled robots: a free joint above the slides duplicates
  their x and y freedoms (the mass matrix is singular in that pair, m [[1, 1], [1, 1]]) and leaves z
  to gravity with nothing under the puck (it glides, no floor contact). With the frame's yaw kept at 0
  the slide axes are the world axes, so u_i is in world coordinates, as in the paper. No z, roll,
  pitch or yaw freedom: the puck stays level at its height whatever the forces, gravity included.

  Numbers:
    puck: solid cylinder, radius 0.25 m, height 0.1 m, mass 2 kg, 5 mm floor clearance (z 0.005 to
    0.105 m, centre 0.055 m up). Inertia of a uniform cylinder: Ixx = Iyy = m (3 R^2 + H^2) / 12 =
    0.032917 kg m^2, Izz = m R^2 / 2 = 0.0625 kg m^2 (only the mass matters on slides).
    velocity servo kv = 10000 N s/m per axis: time constant tau = m / kv = 0.2 ms (0.1 timestep).
    With implicitfast the servo is integrated implicitly: after each 2 ms step the velocity error is
    multiplied by rho = m / (m + h kv) = 1/11, so a command step is within 9.1 % after one step and
    0.83 % after two (4 ms); over a held command the position lags v t by exactly v m / kv = v tau
    (7.2 mm at 36 m/s). No joint damping, friction or armature.
    ctrlrange +-5000 m/s per axis: the paper's radial transient at r = 100 reaches a few thousand m/s
    in the first samples for robots far from the circle; the range passes it unclipped, so this plant
    tracks eq. 4 and the ideal-vs-MuJoCo gap is inertia plus the 0.2 ms servo. Physically, no 2 kg
    vehicle does this: 5000 m/s reached in 4 ms is about 1e6 m/s^2, a servo force of up to
    kv * 10000 = 1e8 N. There is therefore no force limit (forcerange left unset): eq. 4 has none,
    and a finite one is an actuator-saturation study to be added deliberately. The steady circle
    itself needs only m v^2 / r = 2 * 40^2 / 100 = 32 N (16 m/s^2). Commands beyond +-5000 m/s are
    clipped by MuJoCo: the scenario must keep |u_i| below it, or the plant differs from eq. 4.
  Contacts: the pucks collide with each other but not with the floor. MuJoCo makes a contact when
  (contype1 & conaffinity2) || (contype2 & conaffinity1); the floor has contype = conaffinity = 1 and
  the puck contype = conaffinity = 2, so puck-floor gives 0 and puck-puck gives 2. (Pucks do not
  collide with diff-drive robots, whose geoms use bit 1.) The collision geom is a sphere of the puck's
  radius at the puck's mid-height: all pucks sit at that height with no z freedom, so sphere-sphere
  gives the same contact as cylinder-cylinder (centre distance 2R, horizontal normal) but analytically;
  MuJoCo's convex cylinder-cylinder test let two pucks pushed together at 1 m/s creep through each
  other. Contact time constant 4 ms (2 timesteps, MuJoCo's safe minimum), frictionless (condim 1).
  The servo wins against any soft contact at speed: measured head-on, both pucks commanded towards
  each other at v, the peak overlap is about 0.018 s * v (0.18 m at 10 m/s, 0.37 m at 20 m/s, held;
  they pass through at 30 m/s and above), the held overlap about 0.0053 s * v. So contacts model a
  touch, not a crash at the paper's 40 m/s: a no-collision claim must read centre distances from the
  recorded positions, not contact forces.
  Rays: rangefinders ignore contype and see every geom. Below the puck top (z <= 0.105 m) the sphere
  lies inside the visual cylinder, so rays there read the cylinder; between 0.105 and 0.305 m the
  sphere sticks up above the puck and a ray at that height would hit it.
-->
<mujoco model="point">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="point">
      <joint type="slide" damping="0" armature="0" frictionloss="0" limited="false"/>
      <velocity kv="10000" ctrlrange="-5000 5000"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- Bit 2 only: pucks touch each other, never the floor (bit 1). Frictionless, 4 ms. -->
        <geom contype="2" conaffinity="2" group="3" condim="1" friction="0 0 0" solref="0.004 1"
          density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="puck_blue" rgba="0.1 0.3 0.8 1"/>
    <material name="top_white" rgba="0.9 0.9 0.9 1"/>
  </asset>

  <worldbody>
    <body name="chassis" childclass="point">
      <joint name="slide_x" axis="1 0 0"/>
      <joint name="slide_y" axis="0 1 0"/>
      <!-- Solid puck R 0.25 m, H 0.1 m, 2 kg, centre 0.055 m up (5 mm clearance). -->
      <inertial pos="0 0 0.055" mass="2" diaginertia="0.032917 0.032917 0.0625"/>
      <geom name="puck_visual" class="visual" type="cylinder" size="0.25 0.05" pos="0 0 0.055"
        material="puck_blue"/>
      <geom name="top_visual" class="visual" type="cylinder" size="0.2 0.001" pos="0 0 0.106"
        material="top_white"/>
      <!-- Sphere of the puck's radius at its mid-height: exact puck-puck contacts (see header). -->
      <geom name="puck_collision" class="collision" type="sphere" size="0.25" pos="0 0 0.055"/>
      <!-- The controlled point p_i of eq. (4): the puck centre. -->
      <site name="center" pos="0 0 0.055" size="0.01" rgba="0 0.8 0 1"/>
      <!-- Rangefinder at the rim, mid-height: MuJoCo rays run along the site's +Z, here turned to +x
        (the site's own body is excluded from its ray). -->
      <site name="sensor" pos="0.248 0 0.055" zaxis="1 0 0" size="0.008" rgba="0 0 0.8 1"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="motor_x" class="point" joint="slide_x"/>
    <velocity name="motor_y" class="point" joint="slide_y"/>
  </actuator>

  <sensor>
    <jointvel name="speed_x" joint="slide_x"/>
    <jointvel name="speed_y" joint="slide_y"/>
  </sensor>
</mujoco>
