# The fault campaign (docs/reliability.md): the outdoor main job
# (peg_in_hole_outdoor.yaml, unchanged) with one class of injected fault per
# variant, each named after what real hardware does, in the approach and
# contact phase (insertions come at 9 +/- 3 s). Every fault is defined here
# disabled; a variant switches its class on. The same variants with the IK
# baseline come from a grid axis:
#   amflow compare pipelines/faults_outdoor.yaml --seeds 100 --seed 101 -j 2 \
#     --grid nodes.controller.type=wbmpc,ik_controller
amflow: 2
name: faults_outdoor
description: The outdoor main job under injected sensor, link and compute faults, one class per variant
include: [peg_in_hole_outdoor.yaml]
plugins: [controller_ik]
record: [sim.ground_truth, estimator.state, sim.ee_pose, metrics.ee_target, controller.command]
faults:
  # A 2 s LiDAR outage: the LIO runs on the IMU alone and flags its state.
  lidar_dropout: { input: estimator.lidar, kind: drop, window: [5.0, 7.0], enabled: false }
  # Degraded returns (rain, dust): a quarter of the points survive, with a
  # 3 cm range error, for 6 s.
  lidar_sparse: { input: estimator.lidar, kind: degrade, keep: 0.25, window: [4.0, 10.0],
                  enabled: false }
  lidar_noisy: { input: estimator.lidar, kind: noise, sigma: 0.03, window: [4.0, 10.0],
                 enabled: false }
  # A 0.3 s IMU gap, and shocks: 2% of the samples with a 20-unit spike.
  imu_gap: { input: estimator.imu, kind: drop, window: [6.0, 6.3], enabled: false }
  imu_spikes: { input: estimator.imu, kind: spike, magnitude: 20, rate: 0.02,
                window: [2.0, 14.0], enabled: false }
  # The egocentric camera: 1.5 s of black frames, or 1.5 s of the same frame.
  camera_black: { input: policy.camera, kind: black, window: [5.0, 6.5], enabled: false }
  camera_frozen: { input: policy.camera, kind: freeze, window: [5.0, 6.5], enabled: false }
  # The policy stalls once for 1.5 s (its plan ages; the controller's guard).
  policy_stall: { node: policy, kind: overrun, duration: 1.5, window: [6.0, 6.05],
                  enabled: false }
  # The arm's servos stop answering for 2 s: no joint states.
  servo_silent: { output: sim.joints, kind: drop, window: [5.0, 7.0], enabled: false }
  # The estimate reaching the controller is NaN now and then.
  estimate_nan: { input: controller.state, kind: nonfinite, rate: 0.05, window: [4.0, 10.0],
                  enabled: false }
variants:
  nominal: {}
  lidar_dropout: { faults.lidar_dropout.enabled: true }
  lidar_degraded: { faults.lidar_sparse.enabled: true, faults.lidar_noisy.enabled: true }
  imu_faults: { faults.imu_gap.enabled: true, faults.imu_spikes.enabled: true }
  camera_black: { faults.camera_black.enabled: true }
  camera_frozen: { faults.camera_frozen.enabled: true }
  policy_stall: { faults.policy_stall.enabled: true }
  servo_silent: { faults.servo_silent.enabled: true }
  estimate_nan: { faults.estimate_nan.enabled: true }
