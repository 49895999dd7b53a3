# amflow's main job, indoors (the paper's lab experiment): the Diffusion
# Policy trained on handheld UMI demonstrations sees the egocentric camera
# and the EE pose (motion capture + IMU estimate, through whole-body FK of
# the joint encoders) and plans EE motions; the whole-body MPC makes the
# hexarotor and its 4-DoF arm follow them until the stick is in the hole.
#   amflow run pipelines/peg_in_hole_indoor.yaml --plots
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_mocap --seeds 50 -j 2
amflow: 2
name: peg_in_hole_indoor
description: Diffusion Policy + whole-body MPC + motion capture, peg-in-hole indoors
plugins: [sim_mujoco, estimator_mocap, task_peg, policy_diffusion, controller_wbmpc]
clock: { mode: sim, duration: 20.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: controller.command }
    rate: 1000
    # The vehicle waits on its launch stand until the MPC's first command
    # (stand_time, as outdoors, where the LIO aligns with gravity there).
    params: { world: indoor, enable_lidar: false, enable_camera: true, camera_rate: 10,
              stand_time: 0.2 }
  estimator:
    type: mocap_estimator
    inputs: { imu: sim.imu, mocap: sim.mocap }
    trigger: imu
  ee_estimate:
    type: ee_forward_kinematics
    inputs: { state: estimator.state, joints: sim.joints }
    rate: 100
  policy:
    type: diffusion_policy
    inputs: { camera: sim.camera, ee_pose: ee_estimate.ee_pose }
    rate: 10
    latency: 0.05
    # blend_time: a new chunk cross-fades from the previous one over 0.3 s
    # (it is anchored at the EE pose the MPC reached, which lags the plan).
    # ddim_steps 16 instead of 8: lower tilt and EE error, and more
    # insertions, in both worlds on seeds 1-100 (docs/results.md), for twice
    # the inference time.
    params: { checkpoint: ../plugins/policy_diffusion/checkpoints/handheld_indoor.pt, ddim_steps: 16,
              blend_time: 0.3 }
  controller:
    type: wbmpc
    inputs: { state: estimator.state, joints: sim.joints, ee_reference: policy.ee_plan }
    rate: 100
    # The egocentric camera turns with the EE: hold its orientation 5x
    # tighter than the default (the policy was trained on a steady hand).
    # The 4-DoF arm has no wrist roll, so the EE's roll comes from the base:
    # a 2.5x stiffer base attitude keeps the vehicle level (median maximum
    # tilt 3.4 -> 2.5 deg outdoors, 3.5 -> 2.7 indoors, same successes on
    # seeds 1-100, docs/results.md).
    params: { w_ee_orientation: [50, 50, 50], w_attitude: [50, 50, 2] }
  metrics:
    type: task_metrics
    inputs:
      ee_pose: sim.ee_pose
      ee_reference: policy.ee_plan
      base_state: sim.ground_truth
      task: sim.task
    rate: 100
    params: { start_time: 0.5, time_limit: 20.0, end_after_success: 1.0 }
# `amflow run ... --video` films the episode into video.mp4: the scene
# camera (beside the wall, following the vehicle) and the policy's own 96x96
# view, with time, phase and success from the task status.
video: { views: [sim.scene_camera, sim.camera], status: sim.task, fps: 20 }
record: [sim.ground_truth, estimator.state, sim.ee_pose, ee_estimate.ee_pose, sim.task,
         metrics.ee_target, policy.ee_plan, controller.command]
