<!-- Outdoor grass field (the paper's unseen environment): textured grass
     ground, a sky box, trees, poles and a small shed, low warm sun. Geoms
     are primitives so that mj_ray stays cheap for the simulated LiDAR.
     World geoms are group 0 with contype/conaffinity 1. Each object is its
     own static body: the broadphase then prunes it by its bounding box
     instead of testing every world geom against every vehicle geom. -->
<mujoco model="outdoor_field">
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" width="256" height="256"
             rgb1="0.45 0.65 0.95" rgb2="0.95 0.97 1.0"/>
    <texture name="grass" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.22 0.42 0.14" rgb2="0.26 0.47 0.16" mark="random" random="0.25" markrgb="0.35 0.55 0.2"/>
    <material name="grass" texture="grass" texrepeat="40 40" reflectance="0"/>
    <material name="bark" rgba="0.36 0.25 0.15 1"/>
    <material name="leaves" rgba="0.16 0.38 0.12 1"/>
    <material name="pole" rgba="0.55 0.55 0.5 1"/>
    <material name="shed" rgba="0.62 0.36 0.24 1"/>
    <material name="roof" rgba="0.3 0.3 0.32 1"/>
  </asset>
  <worldbody>
    <!-- Sun: a single directional light from the south-west, 35 deg high,
         warmer and more directional than the lab lamps; a bluish ambient for
         the sky. -->
    <light name="sun" directional="true" pos="0 0 10" dir="0.57 0.57 -0.57"
           diffuse="0.6 0.56 0.48" specular="0.15 0.15 0.15" ambient="0.12 0.13 0.16" castshadow="false"/>
    <!-- A plane's third size is its rendering grid spacing: 4 m keeps the
         software renderer at ~2 ms per frame (0.1 m would draw 640k quads). -->
    <geom name="ground" type="plane" size="40 40 4" material="grass" friction="1.0 0.005 0.0001"/>
    <!-- Trees: trunk capsules with ellipsoid crowns, 4-8 m from the task. -->
    <body name="tree1">
      <geom name="tree1_trunk" type="capsule" fromto="6 4 0 6 4 3" size="0.15" material="bark"/>
      <geom name="tree1_crown" type="ellipsoid" size="1.5 1.5 2" pos="6 4 4.2" material="leaves"/>
    </body>
    <body name="tree2">
      <geom name="tree2_trunk" type="capsule" fromto="-5 6 0 -5 6 2.5" size="0.12" material="bark"/>
      <geom name="tree2_crown" type="ellipsoid" size="1.2 1.2 1.6" pos="-5 6 3.5" material="leaves"/>
    </body>
    <body name="tree3">
      <geom name="tree3_trunk" type="capsule" fromto="4 -7 0 4 -7 3.5" size="0.2" material="bark"/>
      <geom name="tree3_crown" type="ellipsoid" size="2 2 2.2" pos="4 -7 4.8" material="leaves"/>
    </body>
    <body name="tree4">
      <geom name="tree4_trunk" type="capsule" fromto="-7 -4 0 -7 -4 2.8" size="0.14" material="bark"/>
      <geom name="tree4_crown" type="ellipsoid" size="1.4 1.4 1.8" pos="-7 -4 3.9" material="leaves"/>
    </body>
    <body name="tree5">
      <geom name="tree5_trunk" type="capsule" fromto="10 -1 0 10 -1 3" size="0.18" material="bark"/>
      <geom name="tree5_crown" type="ellipsoid" size="1.8 1.8 2" pos="10 -1 4.3" material="leaves"/>
    </body>
    <!-- Poles (lamp posts, a fence line). -->
    <body name="pole1">
      <geom name="pole1" type="cylinder" size="0.06 2.5" pos="3 3 2.5" material="pole"/>
    </body>
    <body name="pole2">
      <geom name="pole2" type="cylinder" size="0.06 2.5" pos="-3 -3 2.5" material="pole"/>
    </body>
    <body name="fence">
      <geom name="fence1" type="cylinder" size="0.05 0.6" pos="-4 0 0.6" material="pole"/>
      <geom name="fence2" type="cylinder" size="0.05 0.6" pos="-4 2 0.6" material="pole"/>
      <geom name="fence3" type="cylinder" size="0.05 0.6" pos="-4 -2 0.6" material="pole"/>
      <geom name="fence_rail" type="box" size="0.03 2.1 0.04" pos="-4 0 1.0" material="pole"/>
    </body>
    <!-- A small shed behind the task wall. -->
    <body name="shed">
      <geom name="shed_body" type="box" size="1.5 1.2 1.2" pos="5 0 1.2" material="shed"/>
      <geom name="shed_roof" type="box" size="1.7 1.4 0.08" pos="5 0 2.48" material="roof"/>
    </body>
    <!-- A bench, for some structure at low height. -->
    <body name="bench">
      <geom name="bench_seat" type="box" size="0.8 0.2 0.03" pos="-1.5 -4 0.45" material="bark"/>
      <geom name="bench_leg1" type="box" size="0.04 0.18 0.21" pos="-2.2 -4 0.21" material="pole"/>
      <geom name="bench_leg2" type="box" size="0.04 0.18 0.21" pos="-0.8 -4 0.21" material="pole"/>
    </body>
  </worldbody>
</mujoco>
