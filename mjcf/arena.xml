<!--
  Flat arena: an infinite floor plane under a directional light. Robots are attached by
  formation_mj.scene.compose. Physics timestep 2 ms, implicit-in-velocity integration.
-->
<mujoco model="arena">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-30"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.1"/>
    <texture name="sky" type="skybox" builtin="gradient" width="512" height="512" rgb1="0.3 0.5 0.7"
      rgb2="0 0 0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" type="directional" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"
      group="0" friction="1 0.005 0.0001" condim="3"/>
  </worldbody>
</mujoco>
