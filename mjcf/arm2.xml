<!--
  Planar 2-link arm of seed paper 004 (robots 1, 2, 3, 7, 8, 9, 10; Table 2), moving in a VERTICAL plane
  under gravity, the paper's model (1a)-(1b) with no friction, damping or motor dynamics.

  Plane and axes: the arm moves in the world x-z plane of its base. Both joints are hinges about
  -y (axis "0 -1 0"), so seen from -y (x to the right, z up) a positive joint angle turns the next
  link counter-clockwise. Each link body has its x axis along the link; at q = 0 every link points
  along the base's +x (horizontal). Angle zero: q1 is measured from the horizontal +x axis, q2 from
  link 1 (relative angle), both counter-clockwise.
  Task space: the paper's x = [x_e, y_e] is (world x, world z) of site `end_effector` relative to the
  origin of body `chassis` (the shoulder, on the joint1 axis). Then, exactly as in the paper,
    x_e = l1 cos q1 + l2 cos(q1 + q2),   y_e = l1 sin q1 + l2 sin(q1 + q2),
  and gravity acts along -y_e (world -z), so g(q) has the paper's cos terms (Table 6):
    g1 = (m1 r1 + m2 l1) g cos q1 + m2 r2 g cos(q1 + q2),   g2 = m2 r2 g cos(q1 + q2).
  The arm has no other freedom: it does not leave its plane whatever the torques.

  Base: `chassis` is the fixed root body (no joint; attach with scene.compose(..., freejoint=False)).
  Its origin, the shoulder, sits 3.5 m above the attachment frame (a pedestal), so the arm (reach
  l1 + l2 = 3.0 m) never goes below the floor of the arena in any configuration. The plant must take
  task positions relative to the chassis origin, not to the attachment point.
  Pinocchio's MJCF parser drops the pos of the top-level body (its chassis frame sits at the origin);
  formation_mj.dynamics works in the chassis frame, which is right either way.

  Numbers (Table 2): m = (1.4, 1.6) kg, l = (1.4, 1.6) m, r = (0.7, 0.8) m from the joint to the centre
  of mass along the link, I = (0.27, 0.41) kg m^2 about the centre of mass, perpendicular to the plane.
  Each link has an explicit <inertial> (Pinocchio's MJCF parser ignores the mass of non-colliding
  geoms, and MuJoCo uses the explicit inertial over geom masses): pos = (r, 0, 0), mass m,
  diaginertia = (Ixx, Iyy, Izz) in the link frame, Iyy = I (the hinge-axis direction). The off-plane
  values are those of a slender rod along x: Ixx = 1e-3 kg m^2 (about the link's own axis) and
  Izz = I; MuJoCo requires the triangle inequality Ixx + Izz >= Iyy, so Izz cannot also be "small".
  Neither enters the planar dynamics. Gravity 9.8 m/s^2 (the paper's "g = 9.8"); Pinocchio ignores
  <option gravity>, so formation_mj.dynamics sets it explicitly.
  Joints: no damping, armature or friction loss (model (1b) has none). Motors: pure torque [N m],
  gear 1, no control limit (the paper has none).
  Contacts: none. Several arms share a plane (and possibly a base) in seed 004, so every geom is a
  visual capsule with contype = conaffinity = 0 (group 2, zero density): arms pass through each
  other and the floor, and nothing but the joint torques and gravity acts on them.
  Sites: `end_effector` at the tip of link 2 (the controlled point); `sensor` at the same point with
  its z axis along link 2 (rays run along a site's +z).
-->
<mujoco model="arm2">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.8"/>

  <default>
    <default class="arm2">
      <joint type="hinge" axis="0 -1 0" damping="0" armature="0" frictionloss="0" limited="false"/>
      <motor gear="1" ctrllimited="false"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="pedestal_grey" rgba="0.5 0.5 0.5 1"/>
    <material name="link1_orange" rgba="0.9 0.5 0.1 1"/>
    <material name="link2_blue" rgba="0.1 0.4 0.8 1"/>
  </asset>

  <worldbody>
    <body name="chassis" pos="0 0 3.5" childclass="arm2">
      <geom name="pedestal_visual" class="visual" fromto="0 0 -3.5 0 0 0" size="0.06"
        material="pedestal_grey"/>
      <body name="link1">
        <joint name="joint1"/>
        <inertial pos="0.7 0 0" mass="1.4" diaginertia="0.001 0.27 0.27"/>
        <geom name="link1_visual" class="visual" fromto="0 0 0 1.4 0 0" size="0.05"
          material="link1_orange"/>
        <body name="link2" pos="1.4 0 0">
          <joint name="joint2"/>
          <inertial pos="0.8 0 0" mass="1.6" diaginertia="0.001 0.41 0.41"/>
          <geom name="link2_visual" class="visual" fromto="0 0 0 1.6 0 0" size="0.04"
            material="link2_blue"/>
          <site name="end_effector" pos="1.6 0 0" size="0.03" rgba="0 0.8 0 1"/>
          <site name="sensor" pos="1.6 0 0" zaxis="1 0 0" size="0.02" rgba="0 0 0.8 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" class="arm2" joint="joint1"/>
    <motor name="motor2" class="arm2" joint="joint2"/>
  </actuator>
</mujoco>
