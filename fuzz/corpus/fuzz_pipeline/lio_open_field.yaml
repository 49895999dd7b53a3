# LiDAR-inertial odometry over open ground: from the structured start the
# vehicle flies 35 m out to a corner of the field where the LiDAR sees
# little but the grass (x, y and yaw are then unobserved), hovers, and comes
# back. The estimate must be flagged kDegenerate out there, never silently
# wrong, and recover on return.
#   amflow run pipelines/lio_open_field.yaml --plots
amflow: 2
name: lio_open_field
description: LIO degeneracy over open ground (feature-poor field corner) and back
plugins: [sim_mujoco, estimator_lio, controller_ik, eval_odometry]
clock: { mode: sim, duration: 75.0, seed: 1 }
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
  path:
    type: trajectory_generator
    rate: 100
    params:
      max_speed: 2.0
      max_yaw_rate: 0.5
      start_time: 3.0
      dwell: 5.0
      waypoints: [0.1, 0.0, 1.45, 0.0,
                  0.1, -2.5, 1.5, 0.0,
                  -25.0, -27.0, 1.5, 0.0,
                  0.1, -2.5, 1.5, 0.0]
  hold:
    type: base_hold
    inputs: { state: sim.ground_truth, reference: path.reference }
    rate: 200
    params: { target: [0.1, 0.0, 1.45], yaw: 0.0 }
  metrics:
    type: trajectory_metrics
    inputs: { estimate: lio.state, ground_truth: sim.ground_truth }
    trigger: estimate
    params: { start_time: 1.0 }
record: [sim.ground_truth, lio.state, lio.matched_points, lio.degeneracy, lio.solve_time,
         metrics.position_error, path.reference]
