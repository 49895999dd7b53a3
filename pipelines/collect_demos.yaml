# Handheld UMI demonstrations of peg-in-hole in the indoor lab (the paper's
# training data): a scripted human-like demonstrator moves the handheld
# device (the aerial end-effector's gripper, camera and stick, without the
# drone); the hole and the initial gripper pose are randomised per seed.
# Each successful run appends one /data/demo_<i> to the HDF5 dataset.
# Two choices made for the aerial platform (docs/policy.md): the lab's
# lighting is randomised per seed (a key light from any direction, brightness,
# colour temperature), and the hand wanders off its intended path while
# reaching (`wobble`), with the intended path recorded as the action
# (corrective labels). Together they took the aerial success on seeds 1-50
# from 36/50 to 44/50 indoors and from 33/50 to 43/50 outdoors with the same
# controller (docs/policy.md).
#   amflow collect pipelines/collect_demos.yaml --demos 80 --seed 1000
#   amflow collect pipelines/collect_demos.yaml --demos 5 --set nodes.recorder.params.file=/tmp/d.h5
amflow: 2
name: collect_demos
description: scripted human-like demonstrations with the handheld UMI device, recorded to HDF5
plugins: [sim_mujoco, task_peg, policy_tools]
clock: { mode: sim, duration: 20.0, seed: 1000 }
nodes:
  sim:
    type: handheld_sim
    inputs: { ee_plan: demonstrator.ee_plan }
    rate: 1000
    params: { world: indoor, camera_rate: 10, light_randomization: true }
  demonstrator:
    type: human_demonstrator
    inputs: { task: sim.task, ee_pose: sim.ee_pose }
    rate: 50
    params: { wobble: 0.015, wobble_angle: 0.02 }
  recorder:
    type: demo_recorder
    inputs:
      camera: sim.camera
      ee_pose: sim.ee_pose
      gripper: sim.gripper
      action: demonstrator.intended_plan
      task: sim.task
    rate: 10
    params: { file: data/demos_indoor.h5, tail: 1.0 }
