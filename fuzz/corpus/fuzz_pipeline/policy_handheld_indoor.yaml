# The trained Diffusion Policy drives the handheld UMI device in the indoor
# lab (closed loop on the demonstration embodiment). The policy runs at
# 10 Hz, asynchronously: its chunk appears `latency` after the observation
# and is stamped with the observation time.
#   amflow run pipelines/policy_handheld_indoor.yaml --seed 3
#   amflow compare pipelines/policy_handheld_indoor.yaml --seeds 50 --seed 1
amflow: 2
name: policy_handheld_indoor
description: Diffusion Policy closed loop on the handheld UMI device, indoors
plugins: [sim_mujoco, policy_diffusion]
clock: { mode: sim, duration: 20.0, seed: 1 }
nodes:
  sim:
    type: handheld_sim
    inputs: { ee_plan: policy.ee_plan }
    rate: 1000
    params: { world: indoor, camera_rate: 10 }
  policy:
    type: diffusion_policy
    inputs: { camera: sim.camera, ee_pose: sim.ee_pose, gripper: sim.gripper }
    rate: 10
    latency: 0.05
    # 16 DDIM steps, as on the aerial platform (8: the same 49/50, docs/policy.md).
    params: { checkpoint: ../plugins/policy_diffusion/checkpoints/handheld_indoor.pt, ddim_steps: 16 }
record: [sim.ee_pose, sim.task, policy.ee_plan]
