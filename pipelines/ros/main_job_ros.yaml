# The main job outdoors (../peg_in_hole_outdoor.yaml: Diffusion Policy,
# whole-body MPC, LiDAR-inertial odometry), connected to its robot only
# through ROS topics: the sensors come from ros_source, the command and the
# policy's plan go out through ros_sink. Unchanged otherwise: same nodes,
# same parameters. Start it before the robot (robot_sim.yaml, or a real
# one's drivers with these topics); it ends when the robot's topics fall
# silent. scripts/ros_main_job.sh runs both.
amflow: 2
name: ros_main_job
description: Diffusion Policy + whole-body MPC + LIO outdoors, its robot on ROS topics
include: [../peg_in_hole_outdoor.yaml]
plugins: [ros_bridge]
clock: { mode: realtime, duration: 60.0 }
nodes:
  sim: null
  metrics: null
  robot:
    type: ros_source
    rate: 1000
    params: { ros_name: amflow_job, imu_topic: /robot/imu, lidar_topic: /robot/lidar,
              camera_topic: /robot/camera/image_raw, joints_topic: /robot/joint_states,
              joints_reference_topic: /robot/joint_states/reference,
              pose_topic: /robot/takeoff_pose, end_after_silence: 1.0 }
  estimator:
    inputs: { imu: robot.imu, lidar: robot.lidar, initial_pose: robot.pose, mocap: null }
  ee_estimate:
    inputs: { joints: robot.joints }
  # The policy keeps its fixed 10 Hz. The camera's frames come at the
  # robot's phase, so it sees them 83-103 ms old (8-10 ms in one process);
  # running it on each frame instead (rate: null, trigger: camera) cut that
  # to 10 ms but inserted 14 of 20 against 19 of 20 at the fixed rate
  # (seeds 1-10 twice each, docs/results/ros_main_job/).
  policy:
    inputs: { camera: robot.camera }
  controller:
    inputs: { joints: robot.joints }
  to_robot:
    type: ros_sink
    rate: 1000
    inputs: { command: controller.command, ee_plan: policy.ee_plan }
    params: { ros_name: amflow_job, command_topic: /amflow/cmd/wrench,
              command_joints_topic: /amflow/cmd/joints, ee_plan_topic: /amflow/ee_plan }
# The episode's video is the robot's (the scene camera is there).
video: null
record: [estimator.state, ee_estimate.ee_pose, policy.ee_plan, controller.command]
