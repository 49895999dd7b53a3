# The simulated robot of the main job outdoors, as a real one appears to
# amflow: its drivers on ROS topics. The simulator's sensors are published
# (IMU 200 Hz, LiDAR 10 Hz, camera 10 Hz, joint encoders 100 Hz, the
# take-off spot's survey as a pose), its whole-body command is subscribed,
# as a flight controller's, a LiDAR's and a camera's ROS drivers would be.
# The task's referee (task_metrics) stays here, with the true state; it
# sees the policy's plan through ROS too. Run with the main job's side,
# main_job_ros.yaml, on one ROS master (docs/ros.md, "The main job over
# ROS"):
#   scripts/ros_main_job.sh --seeds 1-10
amflow: 2
name: ros_robot_sim
description: the simulated hexarotor and arm outdoors, sensors and command on ROS topics
include: [../peg_in_hole_outdoor.yaml]
plugins: [ros_bridge]
clock: { mode: realtime, duration: 20.0 }
nodes:
  # The flight stack's side: nothing of the main job runs here.
  estimator: null
  ee_estimate: null
  policy: null
  controller: null
  sim:
    inputs: { command: from_job.command }
  from_job:
    type: ros_source
    rate: 1000
    params: { ros_name: amflow_robot, command_topic: /amflow/cmd/wrench,
              command_joints_topic: /amflow/cmd/joints, ee_plan_topic: /amflow/ee_plan }
  to_job:
    type: ros_sink
    rate: 1000
    inputs: { imu: sim.imu, lidar: sim.lidar, camera: sim.camera, joints: sim.joints,
              pose: sim.mocap, ground_truth: sim.ground_truth }
    params: { ros_name: amflow_robot, imu_topic: /robot/imu, lidar_topic: /robot/lidar,
              camera_topic: /robot/camera/image_raw, joints_topic: /robot/joint_states,
              joints_reference_topic: /robot/joint_states/reference,
              pose_topic: /robot/takeoff_pose, ground_truth_topic: /robot/ground_truth,
              publish_tf: ground_truth }
  metrics:
    inputs: { ee_reference: from_job.ee_plan }
record: [sim.ground_truth, sim.ee_pose, sim.task, metrics.ee_target, from_job.command,
         from_job.ee_plan]
