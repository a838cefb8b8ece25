<!--
  MARIS-style underwater vehicle-manipulator system (UVMS), robot only.

  One file is the truth for MuJoCo (physics, rendering) and Pinocchio (kinematics): keep the robot a
  single body tree under <worldbody> (Pinocchio's MJCF parser keeps only the first tree), give every
  body an explicit <inertial>, and mark camera poses with sites (Pinocchio ignores <camera>).

  Frames: vehicle x forward, y left, z up, origin at the hull centre. Units SI, angles in radians.
  Hull 1.5 x 1.0 x 0.6 m, 190 kg, centre of mass 5 cm below the hull centre (righting moment with
  the centre of buoyancy above it, see the buoyancy/* numerics).
-->
<mujoco model="maris_uvms">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="uvms">
      <geom contype="1" conaffinity="1" condim="3" friction="0.8 0.02 0.001" density="0"/>
      <default class="arm">
        <joint damping="2.0" armature="0.05" frictionloss="0.5"/>
        <geom material="arm"/>
      </default>
      <default class="finger">
        <!-- Geared finger drives: reflected rotor inertia (armature) and gearbox damping sized so a servo at
             its torque limit closes at about velocity_limit/finger (proximal 42 N m / 28 = 1.5 rad/s; distal
             joints set 13 N m s, 19.5 / 13 = 1.5 rad/s). Joint damping, not servo kv: Euler integrates it
             implicitly, so it cannot destabilise a stiff grasp. -->
        <joint damping="28" armature="0.05"/>
        <!-- Rubber pads: stiff (timeconst 4 ms = 2 x the default timestep) and with impedance near 1, so a
             friction grip does not creep; solmix makes these win over the touched object's defaults. -->
        <geom material="finger" condim="4" friction="1.2 0.02 0.001" solref="0.004 1" solimp="0.99 0.999 0.002" solmix="1000"/>
      </default>
      <default class="thruster">
        <!-- Thrust along the site's x axis, newtons (a 3.5 kW class thruster) -->
        <motor gear="1 0 0 0 0 0" ctrlrange="-250 250" forcerange="-250 250"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="hull_float" rgba="0.95 0.75 0.10 1" specular="0.3" shininess="0.3"/>
    <material name="hull_frame" rgba="0.25 0.27 0.30 1" specular="0.2"/>
    <material name="housing" rgba="0.70 0.72 0.75 1" specular="0.6" shininess="0.6"/>
    <material name="arm" rgba="0.82 0.83 0.85 1" specular="0.5" shininess="0.5"/>
    <material name="joint_ring" rgba="0.15 0.15 0.17 1" specular="0.3"/>
    <material name="finger" rgba="0.20 0.20 0.22 1" specular="0.2"/>
    <material name="pad" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <custom>
    <!-- Joint velocity limits (rad/s): MuJoCo has no such attribute; maris_vision.robot reads these. -->
    <numeric name="velocity_limit/j1" data="0.8"/>
    <numeric name="velocity_limit/j2" data="0.8"/>
    <numeric name="velocity_limit/j3" data="1.0"/>
    <numeric name="velocity_limit/j4" data="1.0"/>
    <numeric name="velocity_limit/j5" data="1.5"/>
    <numeric name="velocity_limit/j6" data="1.5"/>
    <numeric name="velocity_limit/j7" data="2.0"/>
    <numeric name="velocity_limit/finger" data="1.5"/>
    <!-- Fingertip normal force limit (N), the seed's 150 N; finger torque ranges derive from it. -->
    <numeric name="gripper/fingertip_force_max" data="150"/>
    <!-- Displaced volume (m^3) and centre of buoyancy in the vehicle frame (m): 1 % positive buoyancy. The
         centre is trimmed (as a vehicle is ballasted) to sit above the robot's centre of mass with the arm
         stowed (x = 0.043), so the vehicle floats level; 0.21 m above it, it rights itself when tilted. -->
    <numeric name="buoyancy/volume_m3" data="0.2171"/>
    <numeric name="buoyancy/center" data="0.043 0 0.10"/>
    <!-- Lens distortion of each camera behind its flat port (OpenCV plumb_bob k1 k2 p1 p2 k3): MuJoCo
         renders pinhole images, maris_vision.render.lens distorts them; calib/maris_stereo.yaml holds the same. -->
    <numeric name="camera/cam_left/distortion" data="0.092 -0.061 0.0005 -0.0004 0.012"/>
    <numeric name="camera/cam_right/distortion" data="0.088 -0.055 -0.0003 0.0006 0.010"/>
  </custom>

  <worldbody>
    <body name="vehicle" childclass="uvms">
      <freejoint name="vehicle_root"/>
      <inertial pos="0 0 -0.05" mass="190" diaginertia="21.5 41.3 51.5"/>
      <!-- Hull: buoyant float on top, open frame below, pressure housings inside the frame. -->
      <geom name="hull_float" type="box" pos="0 0 0.18" size="0.75 0.5 0.12" material="hull_float"/>
      <geom name="hull_frame_left" type="box" pos="0 0.46 -0.12" size="0.75 0.04 0.18" material="hull_frame"/>
      <geom name="hull_frame_right" type="box" pos="0 -0.46 -0.12" size="0.75 0.04 0.18" material="hull_frame"/>
      <geom name="hull_skid_left" type="box" pos="0 0.40 -0.28" size="0.72 0.03 0.02" material="hull_frame"/>
      <geom name="hull_skid_right" type="box" pos="0 -0.40 -0.28" size="0.72 0.03 0.02" material="hull_frame"/>
      <geom name="housing_main" type="cylinder" pos="-0.1 0 -0.08" zaxis="1 0 0" size="0.14 0.45" material="housing"/>
      <geom name="camera_housing" type="box" pos="0.72 0 -0.04" size="0.05 0.12 0.05" material="housing"/>

      <!-- Thrusters: four vectored horizontal (45 deg), four vertical. Thrust along site x. -->
      <site name="thruster_hfl" pos="0.60 0.38 -0.05" xyaxes="0.7071068 -0.7071068 0 0.7071068 0.7071068 0" size="0.05"/>
      <site name="thruster_hfr" pos="0.60 -0.38 -0.05" xyaxes="0.7071068 0.7071068 0 -0.7071068 0.7071068 0" size="0.05"/>
      <site name="thruster_hrl" pos="-0.60 0.38 -0.05" xyaxes="0.7071068 0.7071068 0 -0.7071068 0.7071068 0" size="0.05"/>
      <site name="thruster_hrr" pos="-0.60 -0.38 -0.05" xyaxes="0.7071068 -0.7071068 0 0.7071068 0.7071068 0" size="0.05"/>
      <site name="thruster_vfl" pos="0.45 0.30 0.18" xyaxes="0 0 1 0 1 0" size="0.05"/>
      <site name="thruster_vfr" pos="0.45 -0.30 0.18" xyaxes="0 0 1 0 1 0" size="0.05"/>
      <site name="thruster_vrl" pos="-0.45 0.30 0.18" xyaxes="0 0 1 0 1 0" size="0.05"/>
      <site name="thruster_vrr" pos="-0.45 -0.30 0.18" xyaxes="0 0 1 0 1 0" size="0.05"/>

      <!-- Stereo pair: baseline 0.12 m along vehicle y, looking forward and 50 deg down.
           fovy 46.83 deg at 640x480 gives the in-water horizontal field of view of 60 deg. -->
      <camera name="cam_left" pos="0.775 0.06 -0.06" xyaxes="0 -1 0 0.7660444 0 0.6427876" fovy="46.826" resolution="640 480"/>
      <camera name="cam_right" pos="0.775 -0.06 -0.06" xyaxes="0 -1 0 0.7660444 0 0.6427876" fovy="46.826" resolution="640 480"/>
      <site name="cam_left" pos="0.775 0.06 -0.06" xyaxes="0 -1 0 0.7660444 0 0.6427876" size="0.01" group="5"/>
      <site name="cam_right" pos="0.775 -0.06 -0.06" xyaxes="0 -1 0 0.7660444 0 0.6427876" size="0.01" group="5"/>

      <!-- Vehicle spotlights: the main light at depth (cone, inverse-square falloff). -->
      <light name="spot_left" type="spot" pos="0.74 0.42 -0.20" dir="0.6427876 -0.10 -0.7660444" cutoff="38" exponent="6" attenuation="0.15 0 0.85" diffuse="1.6 1.6 1.55" specular="0.3 0.3 0.3" castshadow="false"/>
      <light name="spot_right" type="spot" pos="0.74 -0.42 -0.20" dir="0.6427876 0.10 -0.7660444" cutoff="38" exponent="6" attenuation="0.15 0 0.85" diffuse="1.6 1.6 1.55" specular="0.3 0.3 0.3" castshadow="false"/>

      <!-- 7-DOF arm hanging under the front of the hull; arm_base z points down, x forward. -->
      <body name="arm_base" pos="0.50 0 -0.30" quat="0 1 0 0">
        <inertial pos="0 0 0.02" mass="4.0" diaginertia="0.012 0.012 0.016"/>
        <geom name="arm_base_geom" class="arm" type="cylinder" pos="0 0 0.02" size="0.08 0.03" material="joint_ring"/>
        <body name="link1" pos="0 0 0.05">
          <joint name="j1" class="arm" axis="0 0 1" range="-2.97 2.97" actuatorfrcrange="-120 120"/>
          <inertial pos="0 0 0.05" mass="3.5" diaginertia="0.011 0.011 0.009"/>
          <geom name="link1_geom" class="arm" type="cylinder" pos="0 0 0.05" size="0.065 0.05"/>
          <body name="link2" pos="0 0 0.12">
            <joint name="j2" class="arm" axis="0 1 0" range="-2.0 2.0" actuatorfrcrange="-150 150"/>
            <inertial pos="0 0 0.10" mass="4.0" diaginertia="0.02 0.02 0.006"/>
            <geom name="link2_ring" class="arm" type="cylinder" zaxis="0 1 0" size="0.065 0.07" material="joint_ring"/>
            <geom name="link2_geom" class="arm" type="capsule" fromto="0 0 0.04 0 0 0.20" size="0.055"/>
            <body name="link3" pos="0 0 0.20">
              <joint name="j3" class="arm" axis="0 0 1" range="-2.97 2.97" actuatorfrcrange="-80 80"/>
              <inertial pos="0 0 0.12" mass="3.5" diaginertia="0.02 0.02 0.005"/>
              <geom name="link3_geom" class="arm" type="capsule" fromto="0 0 0.01 0 0 0.21" size="0.052"/>
              <body name="link4" pos="0 0 0.25">
                <joint name="j4" class="arm" axis="0 1 0" range="-2.5 2.5" actuatorfrcrange="-100 100"/>
                <inertial pos="0 0 0.09" mass="3.0" diaginertia="0.014 0.014 0.004"/>
                <geom name="link4_ring" class="arm" type="cylinder" zaxis="0 1 0" size="0.058 0.062" material="joint_ring"/>
                <geom name="link4_geom" class="arm" type="capsule" fromto="0 0 0.04 0 0 0.18" size="0.048"/>
                <body name="link5" pos="0 0 0.20">
                  <joint name="j5" class="arm" axis="0 0 1" range="-2.97 2.97" actuatorfrcrange="-50 50"/>
                  <inertial pos="0 0 0.10" mass="2.5" diaginertia="0.01 0.01 0.003"/>
                  <geom name="link5_geom" class="arm" type="capsule" fromto="0 0 0.01 0 0 0.17" size="0.045"/>
                  <body name="link6" pos="0 0 0.20">
                    <joint name="j6" class="arm" axis="0 1 0" range="-2.0 2.0" actuatorfrcrange="-40 40"/>
                    <inertial pos="0 0 0.03" mass="1.5" diaginertia="0.003 0.003 0.002"/>
                    <geom name="link6_ring" class="arm" type="cylinder" zaxis="0 1 0" size="0.048 0.052" material="joint_ring"/>
                    <geom name="link6_geom" class="arm" type="cylinder" pos="0 0 0.05" size="0.042 0.03"/>
                    <body name="link7" pos="0 0 0.08">
                      <joint name="j7" class="arm" axis="0 0 1" range="-3.05 3.05" actuatorfrcrange="-30 30"/>
                      <inertial pos="0 0 0.05" mass="1.8" diaginertia="0.004 0.004 0.003"/>
                      <!-- Palm: a disc carrying three fingers, a opposing b and c side by side (Barrett-like):
                           a power grasp wraps a cylinder lying along y, a tripod pinches between the three tips. -->
                      <geom name="palm_geom" class="arm" type="cylinder" pos="0 0 0.05" size="0.06 0.05" material="housing"/>
                      <site name="ee" pos="0 0 0.10" size="0.01" group="5"/>
                      <!-- Grasp frame: where a power-grasped cylinder's axis sits, between the finger pads
                           (0.12-0.15 m below the palm face for 45-240 mm, maris_vision.sim.gripper). -->
                      <site name="grasp" pos="0 0 0.23" size="0.01" group="5"/>
                      <!-- Fingers: proximal 150 mm, distal 130 mm (capsules r 16 / 14 mm, rubber pads 1 mm proud on the
                           inner side). Finger a (x +60 mm) closes between b and c (y +-30 mm, both at x -60 mm): the fingers
                           interlace, so the hand can close fully on a thin cylinder. j1: -1.5 (open, 86 deg out) to 1.6;
                           j2: -0.5 (over-extended, to hold the distal pads parallel in a pinch) to 1.8. Servo targets for
                           a given object: maris_vision.sim.gripper. -->
                      <body name="finger_a_proximal" pos="0.06 0 0.10" euler="0 0 0">
                        <joint name="finger_a_j1" class="finger" axis="0 -1 0" range="-1.5 1.6" actuatorfrcrange="-42 42"/>
                        <inertial pos="0 0 0.075" mass="0.3" diaginertia="5.6e-4 5.6e-4 4e-5"/>
                        <geom name="finger_a_proximal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.15" size="0.016"/>
                        <geom name="finger_a_proximal_pad" class="finger" type="box" pos="-0.009 0 0.075" size="0.008 0.012 0.055" material="pad"/>
                        <body name="finger_a_distal" pos="0 0 0.15">
                          <joint name="finger_a_j2" class="finger" axis="0 -1 0" range="-0.5 1.8" damping="13" actuatorfrcrange="-19.5 19.5"/>
                          <inertial pos="0 0 0.065" mass="0.15" diaginertia="2.1e-4 2.1e-4 1.5e-5"/>
                          <geom name="finger_a_distal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.116" size="0.014"/>
                          <geom name="finger_a_pad" class="finger" type="box" pos="-0.007 0 0.06" size="0.008 0.014 0.045" material="pad"/>
                          <site name="finger_a_tip" pos="0 0 0.13" size="0.005" group="5"/>
                        </body>
                      </body>
                      <body name="finger_b_proximal" pos="-0.06 0.03 0.10" euler="0 0 3.1415927">
                        <joint name="finger_b_j1" class="finger" axis="0 -1 0" range="-1.5 1.6" actuatorfrcrange="-42 42"/>
                        <inertial pos="0 0 0.075" mass="0.3" diaginertia="5.6e-4 5.6e-4 4e-5"/>
                        <geom name="finger_b_proximal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.15" size="0.016"/>
                        <geom name="finger_b_proximal_pad" class="finger" type="box" pos="-0.009 0 0.075" size="0.008 0.012 0.055" material="pad"/>
                        <body name="finger_b_distal" pos="0 0 0.15">
                          <joint name="finger_b_j2" class="finger" axis="0 -1 0" range="-0.5 1.8" damping="13" actuatorfrcrange="-19.5 19.5"/>
                          <inertial pos="0 0 0.065" mass="0.15" diaginertia="2.1e-4 2.1e-4 1.5e-5"/>
                          <geom name="finger_b_distal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.116" size="0.014"/>
                          <geom name="finger_b_pad" class="finger" type="box" pos="-0.007 0 0.06" size="0.008 0.014 0.045" material="pad"/>
                          <site name="finger_b_tip" pos="0 0 0.13" size="0.005" group="5"/>
                        </body>
                      </body>
                      <body name="finger_c_proximal" pos="-0.06 -0.03 0.10" euler="0 0 3.1415927">
                        <joint name="finger_c_j1" class="finger" axis="0 -1 0" range="-1.5 1.6" actuatorfrcrange="-42 42"/>
                        <inertial pos="0 0 0.075" mass="0.3" diaginertia="5.6e-4 5.6e-4 4e-5"/>
                        <geom name="finger_c_proximal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.15" size="0.016"/>
                        <geom name="finger_c_proximal_pad" class="finger" type="box" pos="-0.009 0 0.075" size="0.008 0.012 0.055" material="pad"/>
                        <body name="finger_c_distal" pos="0 0 0.15">
                          <joint name="finger_c_j2" class="finger" axis="0 -1 0" range="-0.5 1.8" damping="13" actuatorfrcrange="-19.5 19.5"/>
                          <inertial pos="0 0 0.065" mass="0.15" diaginertia="2.1e-4 2.1e-4 1.5e-5"/>
                          <geom name="finger_c_distal_geom" class="finger" type="capsule" fromto="0 0 0 0 0 0.116" size="0.014"/>
                          <geom name="finger_c_pad" class="finger" type="box" pos="-0.007 0 0.06" size="0.008 0.014 0.045" material="pad"/>
                          <site name="finger_c_tip" pos="0 0 0.13" size="0.005" group="5"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="thr_hfl" class="thruster" site="thruster_hfl"/>
    <motor name="thr_hfr" class="thruster" site="thruster_hfr"/>
    <motor name="thr_hrl" class="thruster" site="thruster_hrl"/>
    <motor name="thr_hrr" class="thruster" site="thruster_hrr"/>
    <motor name="thr_vfl" class="thruster" site="thruster_vfl"/>
    <motor name="thr_vfr" class="thruster" site="thruster_vfr"/>
    <motor name="thr_vrl" class="thruster" site="thruster_vrl"/>
    <motor name="thr_vrr" class="thruster" site="thruster_vrr"/>
    <!-- Arm joint torque motors: the velocity controllers (DCL) in maris_vision.sim drive them. -->
    <motor name="j1_motor" joint="j1" ctrlrange="-120 120"/>
    <motor name="j2_motor" joint="j2" ctrlrange="-150 150"/>
    <motor name="j3_motor" joint="j3" ctrlrange="-80 80"/>
    <motor name="j4_motor" joint="j4" ctrlrange="-100 100"/>
    <motor name="j5_motor" joint="j5" ctrlrange="-50 50"/>
    <motor name="j6_motor" joint="j6" ctrlrange="-40 40"/>
    <motor name="j7_motor" joint="j7" ctrlrange="-30 30"/>
    <!-- Finger position servos (kp in N m/rad). forcerange = gripper/fingertip_force_max (150 N) x lever:
         proximal 0.28 m (the whole finger, 0.15 + 0.13) -> 42 N m; distal 0.13 m -> 19.5 N m. -->
    <position name="finger_a_j1_servo" joint="finger_a_j1" kp="150" ctrlrange="-1.5 1.6" forcerange="-42 42"/>
    <position name="finger_a_j2_servo" joint="finger_a_j2" kp="150" ctrlrange="-0.5 1.8" forcerange="-19.5 19.5"/>
    <position name="finger_b_j1_servo" joint="finger_b_j1" kp="150" ctrlrange="-1.5 1.6" forcerange="-42 42"/>
    <position name="finger_b_j2_servo" joint="finger_b_j2" kp="150" ctrlrange="-0.5 1.8" forcerange="-19.5 19.5"/>
    <position name="finger_c_j1_servo" joint="finger_c_j1" kp="150" ctrlrange="-1.5 1.6" forcerange="-42 42"/>
    <position name="finger_c_j2_servo" joint="finger_c_j2" kp="150" ctrlrange="-0.5 1.8" forcerange="-19.5 19.5"/>
  </actuator>
</mujoco>
