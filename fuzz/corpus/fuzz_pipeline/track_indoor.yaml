# The whole-body MPC follows the scripted approach-and-insert reference in the
# indoor lab, with the base state estimated from motion capture and the IMU.
#   amflow run pipelines/track_indoor.yaml
#   amflow run pipelines/track_indoor.yaml --set nodes.controller.params.horizon=30
amflow: 2
name: track_indoor
description: whole-body MPC tracking the scripted peg-in-hole reference, indoors
plugins: [sim_mujoco, estimator_mocap, task_peg, controller_wbmpc]
vars: { ctrl_rate: 100 }
clock: { mode: sim, duration: 15.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: controller.command }
    rate: 1000
    params: { world: indoor, enable_lidar: false, enable_camera: false }
  estimator:
    type: mocap_estimator
    inputs: { imu: sim.imu, mocap: sim.mocap }
    trigger: imu
  reference:
    type: scripted_insertion
    inputs: { task: sim.task, ee_pose: sim.ee_pose }
    rate: 10
  controller:
    type: wbmpc
    inputs: { state: estimator.state, joints: sim.joints, ee_reference: reference.ee_plan }
    rate: ${ctrl_rate}
  metrics:
    type: task_metrics
    inputs:
      ee_pose: sim.ee_pose
      ee_reference: reference.ee_plan
      base_state: sim.ground_truth
      task: sim.task
    rate: 100
    params: { start_time: 0.5, time_limit: 15.0 }
record: [sim.ground_truth, estimator.state, sim.ee_pose, sim.task, metrics.ee_target, controller.command]
