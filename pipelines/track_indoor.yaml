# The whole-body MPC follows the scripted approach-and-insert reference in the
# indoor lab, with the base state estimated from motion capture and the IMU.
#   amflow run pipelines/track_indoor.yaml
#   amflow run pipelines/track_indoor.yaml --set nodes.controller.params.horizon=30
amflow: 1
name: track_indoor
description: whole-body MPC tracking the scripted peg-in-hole reference, indoors
plugins: [sim_mujoco, estimator_mocap, task_peg, controller_wbmpc]
vars: { ctrl_rate: 100 }
clock: { mode: sim, duration: 15.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    rate: 1000
    params: { world: indoor, enable_lidar: false, enable_camera: false }
  estimator:
    type: mocap_estimator
    trigger: imu
  reference:
    type: scripted_insertion
    rate: 10
  controller:
    type: wbmpc
    rate: ${ctrl_rate}
  metrics:
    type: task_metrics
    rate: 100
    params: { start_time: 0.5, time_limit: 15.0 }
edges:
  - sim.task           -> reference.task
  - sim.ee_pose        -> reference.ee_pose
  - sim.imu            -> estimator.imu
  - sim.mocap          -> estimator.mocap
  - estimator.state    -> controller.state
  - sim.joints         -> controller.joints
  - reference.ee_plan  -> controller.ee_reference
  - controller.command -> sim.command
  - sim.ee_pose        -> metrics.ee_pose
  - reference.ee_plan  -> metrics.ee_reference
  - sim.ground_truth   -> metrics.base_state
  - sim.task           -> metrics.task
record: [sim.ground_truth, estimator.state, sim.ee_pose, sim.task, metrics.ee_target, controller.command]
