<!-- The main job on a robot: amflow's pipeline pipelines/ros/main_job_ros.yaml
     subscribes to the robot's sensors and publishes the whole-body command
     (docs/ros.md lists the topics). Start the robot's drivers beside it,
     remapped onto these topics, e.g. (not part of amflow):
       <remap from="/livox/lidar" to="/robot/lidar"/>
     roslaunch amflow_ros main_job.launch seed:=3 out:=/data/runs -->
<launch>
  <arg name="seed" default="1"/>
  <arg name="out" default="runs"/>
  <arg name="extra" default=""/>
  <node pkg="amflow_ros" type="amflow_node" name="amflow_main_job" output="screen"
        args="ros/main_job_ros.yaml --seed $(arg seed) --out $(arg out) $(arg extra)"/>
</launch>
