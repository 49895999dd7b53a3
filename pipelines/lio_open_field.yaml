# LiDAR-inertial odometry over open ground: from the structured start the
# vehicle flies 35 m out to a corner of the field where the LiDAR sees
# little but the grass (x, y and yaw are then unobserved), hovers, and comes
# back. The estimate must be flagged kDegenerate out there, never silently
# wrong, and recover on return.
#   amflow run pipelines/lio_open_field.yaml --plots
amflow: 1
name: lio_open_field
description: LIO degeneracy over open ground (feature-poor field corner) and back
plugins: [sim_mujoco, estimator_lio, controller_ik, eval_odometry]
clock: { mode: sim, duration: 75.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    rate: 1000
    params: { world: outdoor_field, randomize: false, enable_camera: false, stand_time: 1.0 }
  lio:
    type: lio_estimator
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
    rate: 200
    params: { target: [0.1, 0.0, 1.45], yaw: 0.0 }
  metrics:
    type: trajectory_metrics
    trigger: estimate
    params: { start_time: 1.0 }
edges:
  - sim.imu -> lio.imu
  - sim.lidar -> lio.lidar
  - sim.ground_truth -> hold.state
  - path.reference -> hold.reference
  - hold.command -> sim.command
  - lio.state -> metrics.estimate
  - sim.ground_truth -> metrics.ground_truth
record: [sim.ground_truth, lio.state, lio.matched_points, lio.degeneracy, lio.solve_time,
         metrics.position_error, path.reference]
