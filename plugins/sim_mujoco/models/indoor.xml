<!-- Indoor lab (the paper's training environment): a 10 x 10 x 3.5 m room,
     grey floor, light walls, an even light from four ceiling lamps and no
     shadows. World geoms are group 0 with contype/conaffinity 1; each object
     is its own static body so that the broadphase prunes it by its box. -->
<mujoco model="indoor">
  <asset>
    <texture name="lab_floor" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.50 0.50 0.52" rgb2="0.42 0.42 0.44"/>
    <material name="lab_floor" texture="lab_floor" texrepeat="10 10" reflectance="0"/>
    <material name="lab_wall" rgba="0.82 0.82 0.78 1"/>
    <material name="lab_ceiling" rgba="0.9 0.9 0.9 1"/>
    <material name="lab_mat" rgba="0.15 0.35 0.6 1"/>
  </asset>
  <worldbody>
    <!-- Even light: four diffuse lamps near the ceiling corners aimed at the
         room's centre (equal intensity, no shadows), so vertical surfaces
         such as the task wall are lit as well as the floor. -->
    <light name="lamp_1" directional="true" pos="3 3 3.3" dir="-0.5 -0.5 -0.7" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05" castshadow="false"/>
    <light name="lamp_2" directional="true" pos="-3 3 3.3" dir="0.5 -0.5 -0.7" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05" castshadow="false"/>
    <light name="lamp_3" directional="true" pos="3 -3 3.3" dir="-0.5 0.5 -0.7" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05" castshadow="false"/>
    <light name="lamp_4" directional="true" pos="-3 -3 3.3" dir="0.5 0.5 -0.7" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05" castshadow="false"/>
    <!-- Third size: rendering grid spacing (coarse: cheap software rendering). -->
    <geom name="floor" type="plane" size="5 5 1" material="lab_floor" friction="0.8 0.005 0.0001"/>
    <!-- Walls 0.1 m thick, ceiling at 3.5 m: the LiDAR sees a closed room. -->
    <body name="wall_north">
      <geom name="wall_north" type="box" size="5 0.05 1.75" pos="0 5.05 1.75" material="lab_wall"/>
    </body>
    <body name="wall_south">
      <geom name="wall_south" type="box" size="5 0.05 1.75" pos="0 -5.05 1.75" material="lab_wall"/>
    </body>
    <body name="wall_east">
      <geom name="wall_east" type="box" size="0.05 5 1.75" pos="5.05 0 1.75" material="lab_wall"/>
    </body>
    <body name="wall_west">
      <geom name="wall_west" type="box" size="0.05 5 1.75" pos="-5.05 0 1.75" material="lab_wall"/>
    </body>
    <body name="ceiling">
      <geom name="ceiling" type="box" size="5 5 0.05" pos="0 0 3.55" material="lab_ceiling"/>
    </body>
    <!-- A safety-net frame and a floor mat: a few features for the LiDAR. -->
    <body name="net_post_1">
      <geom name="net_post_1" type="cylinder" size="0.04 1.6" pos="-3 3 1.6" material="lab_mat"/>
    </body>
    <body name="net_post_2">
      <geom name="net_post_2" type="cylinder" size="0.04 1.6" pos="-3 -3 1.6" material="lab_mat"/>
    </body>
    <body name="table">
      <geom name="table" type="box" size="0.6 0.4 0.38" pos="-3.5 0 0.38" material="lab_mat"/>
    </body>
  </worldbody>
</mujoco>
