<!-- The fully actuated hexarotor platform. Inserted into the scene by
     amflow::sim::build_scene_xml, which replaces the two AMFLOW markers:
     the rotor sites come from amflow::sim::HexarotorParams (one source for
     the MJCF and the allocation matrix) and the arm bodies are generated
     from amflow::arm::default_arm(). The base inertia is set from
     HexarotorParams too (the inertial element below is rewritten). -->
<mujoco model="hexarotor">
  <default>
    <!-- Vehicle geoms: group 2 (the LiDAR excludes it, the camera sees it);
         contype 2 / conaffinity 1 collide with the world (contype 1) but not
         with each other. Friction 0.6: carbon/plastic on wood or grass. -->
    <default class="vehicle">
      <geom group="2" contype="2" conaffinity="1" condim="3" friction="0.6 0.005 0.0001"/>
      <site group="2"/>
      <!-- Visual-only parts: no collision pairs to test (the broadphase
           cost of ~30 geoms against the world's ~55 was half a step). -->
      <default class="vehicle_visual">
        <geom contype="0" conaffinity="0"/>
      </default>
    </default>
  </default>
  <asset>
    <material name="carbon" rgba="0.12 0.12 0.13 1" specular="0.3"/>
    <material name="motor" rgba="0.55 0.55 0.6 1" specular="0.6"/>
    <material name="prop_ccw" rgba="0.9 0.45 0.1 0.6"/>
    <material name="prop_cw" rgba="0.15 0.3 0.85 0.6"/>
    <material name="lidar_body" rgba="0.2 0.2 0.22 1"/>
    <material name="aluminium" rgba="0.7 0.72 0.75 1" specular="0.5"/>
    <material name="stick" rgba="0.85 0.75 0.5 1"/>
    <material name="gripper" rgba="0.25 0.25 0.25 1"/>
  </asset>
  <worldbody>
    <body name="base" pos="0 0 1.45" childclass="vehicle">
      <freejoint name="base_free"/>
      <!--AMFLOW:BASE_INERTIAL-->
      <!-- Visual/collision shell: central stack (battery, computer) and the
           landing skids. Their masses are inside the inertial above. -->
      <geom name="base_plate" type="cylinder" size="0.12 0.02" material="carbon" mass="0"/>
      <geom name="base_stack" class="vehicle_visual" type="box" size="0.08 0.06 0.035" pos="0 0 -0.05" material="carbon" mass="0"/>
      <geom name="skid_left" type="capsule" fromto="-0.12 0.14 -0.22 0.12 0.14 -0.22" size="0.008" material="carbon" mass="0"/>
      <geom name="skid_right" type="capsule" fromto="-0.12 -0.14 -0.22 0.12 -0.14 -0.22" size="0.008" material="carbon" mass="0"/>
      <geom name="leg_fl" class="vehicle_visual" type="capsule" fromto="0.06 0.06 -0.02 0.06 0.14 -0.22" size="0.007" material="carbon" mass="0"/>
      <geom name="leg_fr" class="vehicle_visual" type="capsule" fromto="0.06 -0.06 -0.02 0.06 -0.14 -0.22" size="0.007" material="carbon" mass="0"/>
      <geom name="leg_rl" class="vehicle_visual" type="capsule" fromto="-0.06 0.06 -0.02 -0.06 0.14 -0.22" size="0.007" material="carbon" mass="0"/>
      <geom name="leg_rr" class="vehicle_visual" type="capsule" fromto="-0.06 -0.06 -0.02 -0.06 -0.14 -0.22" size="0.007" material="carbon" mass="0"/>
      <!-- Livox Mid-360 (65 x 65 x 60 mm, 265 g: inside base_mass), mounted
           upside down under the stack (sensor z down): its -7..52 deg field
           then covers the ground and the task wall in front, not the sky. -->
      <geom name="lidar_housing" class="vehicle_visual" type="box" size="0.0325 0.0325 0.03" pos="0 0 -0.115" material="lidar_body" mass="0"/>
      <site name="lidar" pos="0 0 -0.12" quat="0 1 0 0" size="0.01"/>
      <!-- IMU at the base origin, axes aligned with the body frame. -->
      <site name="imu" pos="0 0 0" size="0.01"/>
      <!--AMFLOW:ROTORS-->
      <!--AMFLOW:ARM-->
    </body>
  </worldbody>
  <sensor>
    <!-- Ideal values; amflow::sim::ImuModel adds the MEMS noise. -->
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
  </sensor>
</mujoco>
