# LiDAR-inertial odometry while hovering in the outdoor field (wind on):
# base_hold on ground truth keeps the start pose; the LIO estimate's 1-second
# relative error and drift are measured against ground truth.
#   amflow run pipelines/lio_hover.yaml --plots
amflow: 2
name: lio_hover
description: LIO against ground truth, 30 s hover in the outdoor field
plugins: [sim_mujoco, estimator_lio, controller_ik, eval_odometry]
clock: { mode: sim, duration: 30.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: hold.command }
    rate: 1000
    params: { world: outdoor_field, randomize: false, enable_camera: false, stand_time: 1.0 }
  lio:
    type: lio_estimator
    inputs: { imu: sim.imu, lidar: sim.lidar }
    trigger: imu
    params: { initial_position: [0.1, 0.0, 1.45], initial_yaw: 0.0 }
  hold:
    type: base_hold
    inputs: { state: sim.ground_truth }
    rate: 200
    params: { target: [0.1, 0.0, 1.45], yaw: 0.0 }
  metrics:
    type: trajectory_metrics
    inputs: { estimate: lio.state, ground_truth: sim.ground_truth }
    trigger: estimate
    params: { start_time: 1.0 }
record: [sim.ground_truth, lio.state, lio.matched_points, lio.degeneracy, lio.solve_time,
         metrics.position_error]
