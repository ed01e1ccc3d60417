<!--
  Arena of the seed-004 arms: the flat floor of arena.xml with a physics step of 0.1 ms and MuJoCo's
  RK4 integrator. The arms have no contacts, damping or limits (model (1b)), so the smooth-system
  integrator fits; 0.1 ms lets a digital controller run at periods down to 0.1 ms. A continuous-time
  law does not use this step: MujocoArms.solve_closed_loop integrates MuJoCo's forward dynamics
  with adaptive steps (LSODA).
-->
<mujoco model="arena_arms">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0001" integrator="RK4"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="0"/>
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
