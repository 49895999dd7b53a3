<!-- The main job and its simulated robot, two amflow processes on one ROS
     master (roslaunch starts a roscore if none runs): what
     scripts/ros_main_job.sh does for many seeds, as one launch.
       roslaunch amflow_ros sim_robot.launch seed:=1
     The robot starts 4 s after the main job (its libtorch and checkpoint
     load first); the launch ends when the robot's episode does. -->
<launch>
  <arg name="seed" default="1"/>
  <arg name="out" default="runs"/>
  <arg name="duration" default="20"/>
  <arg name="robot_delay" default="4"/>
  <include file="$(find amflow_ros)/launch/main_job.launch">
    <arg name="seed" value="$(arg seed)"/>
    <arg name="out" value="$(arg out)"/>
  </include>
  <node pkg="amflow_ros" type="amflow_node" name="amflow_robot" output="screen" required="true"
        launch-prefix="bash -c 'sleep $(arg robot_delay); $0 $@'"
        args="ros/robot_sim.yaml --seed $(arg seed) --out $(arg out) --set clock.duration=$(arg duration)"/>
</launch>
