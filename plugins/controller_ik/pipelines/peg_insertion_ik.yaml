# Peg-in-hole with the decoupled IK baseline on the true state: the scripted
# reference, the simulator, the paper's metrics. Swap `ctrl` for the MPC node
# (same ports) to compare.
#   amflow run plugins/controller_ik/pipelines/peg_insertion_ik.yaml --seed 3
#   amflow run plugins/controller_ik/pipelines/peg_insertion_ik.yaml --set nodes.sim.params.world=outdoor_field
amflow: 1
name: peg_insertion_ik
description: scripted peg-in-hole with ik_controller (ground-truth state)
plugins: [sim_mujoco, task_peg, controller_ik]
clock: { mode: sim, duration: 12.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    rate: 1000
    params: { world: indoor, enable_lidar: false, enable_camera: false }
  plan: { type: scripted_insertion, rate: 10 }
  ctrl: { type: ik_controller, rate: 200 }
  eval: { type: task_metrics, rate: 100 }
edges:
  - sim.ground_truth -> ctrl.state
  - sim.joints -> ctrl.joints
  - plan.ee_plan -> ctrl.ee_reference
  - ctrl.command -> sim.command
  - sim.task -> plan.task
  - sim.ee_pose -> plan.ee_pose
  - sim.ee_pose -> eval.ee_pose
  - plan.ee_plan -> eval.ee_reference
  - sim.ground_truth -> eval.base_state
  - sim.task -> eval.task
record: [sim.ground_truth, sim.ee_pose, ctrl.command, eval.ee_target]
