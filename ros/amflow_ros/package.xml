<?xml version="1.0"?>
<!-- amflow as a ROS 1 package for roslaunch (docs/ros.md, "Launching"):
     export ROS_PACKAGE_PATH=<amflow>/ros:$ROS_PACKAGE_PATH, then
     roslaunch amflow_ros main_job.launch. Nothing is built here: the node
     is scripts/amflow_node, a wrapper around `amflow run`. -->
<package format="2">
  <name>amflow_ros</name>
  <version>0.1.0</version>
  <description>amflow's pipelines as ROS nodes: the main job (Diffusion Policy, whole-body MPC,
    LiDAR-inertial odometry) and its simulated robot, connected through ROS topics.</description>
  <maintainer email="amflow@localhost">amflow</maintainer>
  <license>MIT</license>
  <exec_depend>roscpp</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
</package>
