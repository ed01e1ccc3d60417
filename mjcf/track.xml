<!--
  Taped-circle arena of seed 003 (§3.1): arena.xml's floor and light (timestep 2 ms, implicitfast)
  plus the circle the robots follow, a narrow black adhesive tape on top of a wider white one.

  Numbers (the paper gives R = 0.7 m and no widths; these are common tape widths):
    centre line radius R = 0.7 m (the plant moves every disc by track.radius - R)
    black tape 19 mm wide: black for |r - R| < 9.5 mm
    white tape 50 mm wide under it: white for 9.5 mm < |r - R| < 25 mm
    floor elsewhere (a light sensor reads black ~0.05, white ~0.85, floor ~0.35: the plant's table)

  The tape is four thin discs (cylinders) centred on the origin, each 0.1 mm thick, stacked so a
  downward ray meets the topmost disc that covers its radius (top to bottom):
    tape_inner_floor  r < R - 25 mm     floor-coloured: hides the discs below inside the circle
    tape_inner_white  r < R - 9.5 mm    white: the white inside the black
    tape_black        r < R + 9.5 mm    black
    tape_outer_white  r < R + 25 mm     white: the white outside the black
  So black for |r - R| < 9.5 mm, white for 9.5 mm < |r - R| < 25 mm, floor-coloured inside and the
  floor plane outside. The stack is 0.4 mm high: the wheels roll on the floor plane through it.
  The plant reads R and the widths back from these radii (the file is the one source of them) and
  sets the radii on the dm_control element attributes after compose, before compiling.

  Collisions: the discs are visual only (contype = conaffinity = 0, group 1): rays see them,
  contacts never do. The light sensors cast against groups 0 (floor) and 1 (tape) only; the sonars
  against group 3 (the robots' collision geoms) only, so they never see the tape.
-->
<mujoco model="track">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-30"/>
  </visual>

  <default>
    <default class="tape">
      <!-- Thin visual disc: never collides; group 1, seen by the light sensors. -->
      <geom type="cylinder" contype="0" conaffinity="0" group="1" density="0"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.1"/>
    <material name="tape_floor" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="tape_white" rgba="0.95 0.95 0.95 1"/>
    <material name="tape_black" rgba="0.02 0.02 0.02 1"/>
    <texture name="sky" type="skybox" builtin="gradient" width="512" height="512" rgb1="0.3 0.5 0.7"
      rgb2="0 0 0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" type="directional" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"
      group="0" friction="1 0.005 0.0001" condim="3"/>
    <!-- size = radius, half-height; pos z = centre height (tops at 0.1, 0.2, 0.3, 0.4 mm). -->
    <geom name="tape_outer_white" class="tape" size="0.725 0.00005" pos="0 0 0.00005"
      material="tape_white"/>
    <geom name="tape_black" class="tape" size="0.7095 0.00005" pos="0 0 0.00015"
      material="tape_black"/>
    <geom name="tape_inner_white" class="tape" size="0.6905 0.00005" pos="0 0 0.00025"
      material="tape_white"/>
    <geom name="tape_inner_floor" class="tape" size="0.675 0.00005" pos="0 0 0.00035"
      material="tape_floor"/>
  </worldbody>
</mujoco>
