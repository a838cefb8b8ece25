<!--
  Harbour floor: silty concrete apron beside a quay wall with mooring piles, littered with tyres,
  concrete blocks, a chain, a rope and debris that maris_vision.render.scenery places from the seed
  (world/generator "harbour").
  Frame: floor at z = 0, world origin 4 m from the quay wall (which runs along x at y = +4).
-->
<mujoco model="harbour">
  <!-- Water: drag from MuJoCo's fluid model; buoyancy is added by maris_vision.sim. -->
  <option density="1000" viscosity="0.0009" integrator="implicitfast"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <!-- Murky, shallow water: a little ambient; the vehicle's spotlights light the scene. -->
    <headlight active="true" ambient="0.05 0.055 0.05" diffuse="0 0 0" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <map znear="0.01" zfar="40"/>
  </visual>

  <custom>
    <text name="world/generator" data="harbour"/>
  </custom>

  <asset>
    <!-- Grey-level textures from maris_vision.render.textures (python -m maris_vision.render.textures);
         the material colour tints them. Silt: one 2 m concrete slab with its joints. -->
    <texture name="silt" type="2d" file="textures/silt.png"/>
    <texture name="rock" type="2d" file="textures/rock.png"/>
    <material name="silt" texture="silt" rgba="0.46 0.43 0.35 1" texrepeat="0.5 0.5" texuniform="true"
              specular="0.05" shininess="0.05"/>
    <material name="concrete" texture="rock" rgba="0.62 0.62 0.60 1" texrepeat="2 2" texuniform="true"
              specular="0.1" shininess="0.1"/>
    <material name="algae_concrete" texture="rock" rgba="0.36 0.40 0.30 1" texrepeat="1 1" texuniform="true"
              specular="0.05"/>
    <material name="rubber" rgba="0.06 0.06 0.06 1" specular="0.2" shininess="0.3"/>
    <material name="rust" texture="rock" rgba="0.45 0.25 0.12 1" specular="0.2" shininess="0.2"/>
    <material name="rope" rgba="0.62 0.56 0.28 1" specular="0.05"/>
    <material name="wood" rgba="0.36 0.27 0.17 1" specular="0.05"/>
    <material name="plastic" rgba="0.20 0.45 0.70 1" specular="0.5" shininess="0.6"/>
  </asset>

  <worldbody>
    <geom name="floor" type="plane" size="15 15 0.05" material="silt" group="0"/>
    <geom name="quay_wall" type="box" pos="0 4.5 3" size="15 0.5 3" material="algae_concrete" group="0"/>
    <geom name="pile_1" type="cylinder" pos="-6 3.7 3" size="0.25 3" material="algae_concrete" group="0"/>
    <geom name="pile_2" type="cylinder" pos="0 3.7 3" size="0.25 3" material="algae_concrete" group="0"/>
    <geom name="pile_3" type="cylinder" pos="6 3.7 3" size="0.25 3" material="algae_concrete" group="0"/>
  </worldbody>
</mujoco>
