<!--
  Sandy seabed at depth: a 24 m x 24 m height field of seeded noise on a slope of a few degrees,
  with rocks. maris_vision.render.scenery fills the height field and places the rocks from the seed
  (world/generator "seabed"); the file holds only what does not depend on the seed.
  Frame: world origin on the seabed (the generator makes the height zero there), z up.
-->
<mujoco model="seabed">
  <!-- Water: drag from MuJoCo's fluid model; buoyancy is added by maris_vision.sim. -->
  <option density="1000" viscosity="0.0009" integrator="implicitfast"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <!-- No daylight at depth: a trace of ambient; the vehicle's spotlights light the scene. -->
    <headlight active="true" ambient="0.03 0.035 0.04" diffuse="0 0 0" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <map znear="0.01" zfar="40"/>
  </visual>

  <custom>
    <text name="world/generator" data="seabed"/>
  </custom>

  <asset>
    <!-- Grey-level textures from maris_vision.render.textures (python -m maris_vision.render.textures);
         the material colour tints them. Sand: 1 m tile with ripples; rock: 0.5 m tile. -->
    <texture name="sand" type="2d" file="textures/sand.png"/>
    <texture name="rock" type="2d" file="textures/rock.png"/>
    <material name="sand" texture="sand" rgba="0.78 0.71 0.56 1" texrepeat="1 1" texuniform="true"
              specular="0.05" shininess="0.05"/>
    <material name="rock" texture="rock" texrepeat="2 2" texuniform="true" specular="0.1" shininess="0.1"/>
    <!-- 0.1 m grid; elevation and size[2] are set by the generator. -->
    <hfield name="seabed" nrow="241" ncol="241" size="12 12 1 0.5"/>
  </asset>

  <worldbody>
    <geom name="floor" type="hfield" hfield="seabed" material="sand" group="0"/>
  </worldbody>
</mujoco>
