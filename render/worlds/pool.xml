<!--
  MARIS pool trials: a 10 m x 6 m x 4 m deep pool with light-blue tiles and grout lines.
  Static environment only: maris_vision.render.world attaches render/uvms.xml and the objects.
  Frame: floor at z = 0, world origin at the pool centre, x along the pool's length.
  The water surface (z = 4) is not modelled; daylight enters through it as a dim directional light.
-->
<mujoco model="pool">
  <!-- Water: drag from MuJoCo's fluid model; buoyancy is added by maris_vision.sim. -->
  <option density="1000" viscosity="0.0009" integrator="implicitfast"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <!-- Headlight reduced to a little ambient light; the vehicle's spotlights light the scene. -->
    <headlight active="true" ambient="0.06 0.07 0.08" diffuse="0 0 0" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <map znear="0.01" zfar="40"/>
  </visual>

  <custom>
    <text name="world/generator" data="pool"/>
  </custom>

  <asset>
    <!-- One texture = one 0.25 m tile; its edge mark is the grout line. -->
    <texture name="tile" type="2d" builtin="flat" width="64" height="64" rgb1="0.72 0.87 0.95"
             mark="edge" markrgb="0.42 0.50 0.55" random="0.02"/>
    <texture name="tile_dark" type="2d" builtin="flat" width="64" height="64" rgb1="0.10 0.22 0.48"
             mark="edge" markrgb="0.35 0.42 0.50"/>
    <material name="tile" texture="tile" texrepeat="4 4" texuniform="true" specular="0.5" shininess="0.6"/>
    <material name="lane" texture="tile_dark" texrepeat="4 4" texuniform="true" specular="0.5" shininess="0.6"/>
  </asset>

  <worldbody>
    <light name="daylight" directional="true" pos="0 0 4" dir="0.2 0.1 -1" diffuse="0.25 0.3 0.35"
           specular="0 0 0" castshadow="false"/>
    <!-- group 0: the floor and walls (placement rays hit only group 0); group 1: decoration. -->
    <geom name="floor" type="plane" size="5 3 0.05" material="tile" group="0"/>
    <geom name="wall_front" type="box" pos="5.1 0 2" size="0.1 3.2 2" material="tile" group="0"/>
    <geom name="wall_back" type="box" pos="-5.1 0 2" size="0.1 3.2 2" material="tile" group="0"/>
    <geom name="wall_left" type="box" pos="0 3.1 2" size="5 0.1 2" material="tile" group="0"/>
    <geom name="wall_right" type="box" pos="0 -3.1 2" size="5 0.1 2" material="tile" group="0"/>
    <!-- Lane lines of dark tiles, flush with the floor, as in competition pools. -->
    <geom name="lane_left" type="box" pos="0 1.5 0.0005" size="4.5 0.125 0.0005" material="lane"
          contype="0" conaffinity="0" group="1"/>
    <geom name="lane_right" type="box" pos="0 -1.5 0.0005" size="4.5 0.125 0.0005" material="lane"
          contype="0" conaffinity="0" group="1"/>
  </worldbody>
</mujoco>
