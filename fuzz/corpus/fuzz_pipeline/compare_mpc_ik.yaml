# Whole-body MPC against the decoupled IK baseline on the scripted
# peg-in-hole reference, indoors and outdoors (wind), on paired seeds:
#   amflow compare pipelines/compare_mpc_ik.yaml --variants mpc,ik --seeds 20 -j 2
#   amflow compare pipelines/compare_mpc_ik.yaml --variants mpc_outdoor,ik_outdoor --seeds 20 -j 2
# The controllers share their ports: a variant changes one line (the type).
amflow: 2
name: compare_mpc_ik
include: [track_indoor.yaml]
plugins: [sim_mujoco, estimator_mocap, task_peg, controller_wbmpc, controller_ik]
clock: { mode: sim, duration: 15.0, seed: 100 }
record: [sim.ground_truth, sim.ee_pose, metrics.ee_target, controller.command]
variants:
  mpc: { nodes.controller.type: wbmpc }
  ik: { nodes.controller.type: ik_controller }
  mpc_outdoor: { nodes.controller.type: wbmpc, nodes.sim.params.world: outdoor_field }
  ik_outdoor: { nodes.controller.type: ik_controller, nodes.sim.params.world: outdoor_field }
