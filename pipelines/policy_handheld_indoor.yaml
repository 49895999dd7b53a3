# The trained Diffusion Policy drives the handheld UMI device in the indoor
# lab (closed loop on the demonstration embodiment). The policy runs at
# 10 Hz, asynchronously: its chunk appears `latency` after the observation
# and is stamped with the observation time.
#   amflow run pipelines/policy_handheld_indoor.yaml --seed 3
#   amflow compare pipelines/policy_handheld_indoor.yaml --seeds 50 --seed 1
amflow: 1
name: policy_handheld_indoor
description: Diffusion Policy closed loop on the handheld UMI device, indoors
plugins: [sim_mujoco, policy_diffusion]
clock: { mode: sim, duration: 20.0, seed: 1 }
nodes:
  sim:
    type: handheld_sim
    rate: 1000
    params: { world: indoor, camera_rate: 10 }
  policy:
    type: diffusion_policy
    rate: 10
    latency: 0.05
    # 16 DDIM steps, as on the aerial platform (8: the same 49/50, docs/policy.md).
    params: { checkpoint: ../plugins/policy_diffusion/checkpoints/handheld_indoor.pt, ddim_steps: 16 }
edges:
  - sim.camera     -> policy.camera
  - sim.ee_pose    -> policy.ee_pose
  - sim.gripper    -> policy.gripper
  - policy.ee_plan -> sim.ee_plan
record: [sim.ee_pose, sim.task, policy.ee_plan]
