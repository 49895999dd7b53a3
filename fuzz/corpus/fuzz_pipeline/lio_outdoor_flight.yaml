# LiDAR-inertial odometry evaluated open loop: base_hold flies the hexarotor
# (fed by ground truth) two ~44 m loops around the trees, poles and shed of
# the outdoor field and a last 10 m leg (~100 m in 2 minutes), at up to 2 m/s
# with yaw following the loop and altitude changes, in wind; the LIO estimate
# is compared with ground truth. The vehicle rests on its stand for the first
# second (stand_time), where the LIO aligns with gravity, as before a take-off.
#   amflow run pipelines/lio_outdoor_flight.yaml --plots
# metrics.json: ate_rmse_m, final_drift_percent, rpe_mean_m, max_roll_pitch_error_deg,
# hover_1s_error_rms_m, degenerate_samples (docs/estimation.md has the numbers).
amflow: 2
name: lio_outdoor_flight
description: LIO against ground truth on a 2-minute, ~100 m flight in the outdoor field
plugins: [sim_mujoco, estimator_lio, controller_ik, eval_odometry]
clock: { mode: sim, duration: 125.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: hold.command }
    rate: 1000
    # randomize false: the start pose is (0.1, 0, 1.45), yaw 0 (the LIO's initial pose).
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
      # x, y, z, yaw: a rectangle around the shed and trees, twice, climbing.
      waypoints: [0.1, 0.0, 1.45, 0.0,
                  0.1, -2.5, 1.5, 0.0,
                  8.5, -2.5, 1.8, 0.0,
                  8.5, 8.0, 2.0, 1.5708,
                  -2.0, 8.0, 1.8, 3.1416,
                  -2.0, -1.5, 1.6, 4.7124,
                  0.1, -2.5, 2.0, 6.2832,
                  8.5, -2.5, 2.3, 6.2832,
                  8.5, 8.0, 2.0, 7.854,
                  -2.0, 8.0, 2.4, 9.4248,
                  -2.0, -1.5, 2.0, 10.996,
                  0.1, -2.5, 1.6, 12.566,
                  5.0, -2.5, 1.8, 12.566,
                  0.1, -2.5, 1.6, 12.566,
                  0.1, 0.0, 1.45, 12.566]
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
