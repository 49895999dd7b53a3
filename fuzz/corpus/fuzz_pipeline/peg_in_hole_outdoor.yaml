# amflow's main job, outdoors (the paper's field experiment): the same
# policy and whole-body MPC as peg_in_hole_indoor.yaml, unchanged, in the
# unseen outdoor field with wind, with the LiDAR-inertial odometry in place
# of motion capture. This is what ./scripts/quickstart.sh runs.
#   amflow run pipelines/peg_in_hole_outdoor.yaml --plots
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio --seeds 50 -j 2
# Everything else (the policy, the MPC, the metrics and the wiring between
# them) comes from the indoor pipeline. The mocap estimator's `mocap` input
# is not an input of the LIO, so it is dropped with a note (`amflow check`).
amflow: 2
name: peg_in_hole_outdoor
description: Diffusion Policy + whole-body MPC + LiDAR-inertial odometry, peg-in-hole outdoors in wind
include: [peg_in_hole_indoor.yaml]
plugins: [estimator_lio]
nodes:
  # The vehicle waits on its launch stand until the MPC's first command,
  # which comes once the LIO has aligned with gravity at rest (~0.5 s).
  sim: { params: { world: outdoor_field, enable_lidar: true } }
  estimator:
    type: lio_estimator
    # The LIO's world frame is fixed at the start by `initial_pose` (a
    # surveyed take-off spot; here the first motion-capture sample stands in).
    inputs: { imu: sim.imu, lidar: sim.lidar, initial_pose: sim.mocap }
