# amflow's main job, outdoors (the paper's field experiment): the same
# policy and whole-body MPC as peg_in_hole_indoor.yaml, unchanged, in the
# unseen outdoor field with wind, with the LiDAR-inertial odometry in place
# of motion capture. This is what ./scripts/quickstart.sh runs.
#   amflow run pipelines/peg_in_hole_outdoor.yaml --plots
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio --seeds 50 -j 2
# The LIO's world frame is fixed at the start by `initial_pose` (a surveyed
# take-off spot; here the first motion-capture sample stands in for it).
amflow: 1
name: peg_in_hole_outdoor
description: Diffusion Policy + whole-body MPC + LiDAR-inertial odometry, peg-in-hole outdoors in wind
include: [peg_in_hole_indoor.yaml]
plugins: [sim_mujoco, estimator_lio, task_peg, policy_diffusion, controller_wbmpc]
nodes:
  sim:
    # The vehicle waits on its launch stand until the MPC's first command,
    # which comes once the LIO has aligned with gravity at rest (~0.5 s).
    params: { world: outdoor_field, enable_lidar: true, stand_time: 0.2 }
  estimator:
    type: lio_estimator
    trigger: imu
    params: {}
edges:
  - sim.imu              -> estimator.imu
  - sim.lidar            -> estimator.lidar
  - sim.mocap            -> estimator.initial_pose
  - estimator.state      -> ee_estimate.state
  - sim.joints           -> ee_estimate.joints
  - sim.camera           -> policy.camera
  - ee_estimate.ee_pose  -> policy.ee_pose
  - estimator.state      -> controller.state
  - sim.joints           -> controller.joints
  - policy.ee_plan       -> controller.ee_reference
  - controller.command   -> sim.command
  - sim.ee_pose          -> metrics.ee_pose
  - policy.ee_plan       -> metrics.ee_reference
  - sim.ground_truth     -> metrics.base_state
  - sim.task             -> metrics.task
