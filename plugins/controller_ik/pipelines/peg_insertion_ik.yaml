# Peg-in-hole with the decoupled IK baseline on the true state: the scripted
# reference, the simulator, the paper's metrics. Swap `ctrl` for the MPC node
# (same ports) to compare.
#   amflow run plugins/controller_ik/pipelines/peg_insertion_ik.yaml --seed 3
#   amflow run plugins/controller_ik/pipelines/peg_insertion_ik.yaml --set nodes.sim.params.world=outdoor_field
amflow: 2
name: peg_insertion_ik
description: scripted peg-in-hole with ik_controller (ground-truth state)
plugins: [sim_mujoco, task_peg, controller_ik]
clock: { mode: sim, duration: 12.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: ctrl.command }
    rate: 1000
    params: { world: indoor, enable_lidar: false, enable_camera: false }
  plan: { type: scripted_insertion, rate: 10, inputs: { task: sim.task, ee_pose: sim.ee_pose } }
  ctrl:
    type: ik_controller
    rate: 200
    inputs: { state: sim.ground_truth, joints: sim.joints, ee_reference: plan.ee_plan }
  eval:
    type: task_metrics
    rate: 100
    inputs: { ee_pose: sim.ee_pose, ee_reference: plan.ee_plan, base_state: sim.ground_truth,
              task: sim.task }
record: [sim.ground_truth, sim.ee_pose, ctrl.command, eval.ee_target]
