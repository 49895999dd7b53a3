# A/B comparisons of the main job on paired seeds (each seed draws the same
# hole, start pose, wind and sensor noise in every variant):
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio,ik_lio --seeds 50 -j 2
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio,mpc_mocap --seeds 50 -j 2
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants indoor_mpc,indoor_ik --seeds 50 -j 2
# Outdoors (the default) the estimator is the LIO; the *_mocap variants put
# the motion-capture estimator in its place (an oracle outdoors): its type
# and its one input the LIO does not have. The controllers share their
# ports, so MPC against IK is one line: the MPC's weights, which IK does not
# declare, are dropped with a note.
amflow: 2
name: peg_in_hole_compare
include: [peg_in_hole_outdoor.yaml]
plugins: [estimator_mocap, controller_ik]
record: [sim.ground_truth, sim.ee_pose, metrics.ee_target, controller.command]
variants:
  mpc_lio: { nodes.controller.type: wbmpc }
  ik_lio: { nodes.controller.type: ik_controller }
  mpc_mocap: { nodes.estimator.type: mocap_estimator, nodes.estimator.inputs.mocap: sim.mocap }
  ik_mocap:
    nodes.estimator.type: mocap_estimator
    nodes.estimator.inputs.mocap: sim.mocap
    nodes.controller.type: ik_controller
  indoor_mpc:
    nodes.sim.params: { world: indoor, enable_lidar: false }  # merged into the sim's params
    nodes.estimator.type: mocap_estimator
    nodes.estimator.inputs.mocap: sim.mocap
  indoor_ik:
    nodes.sim.params: { world: indoor, enable_lidar: false }
    nodes.estimator.type: mocap_estimator
    nodes.estimator.inputs.mocap: sim.mocap
    nodes.controller.type: ik_controller
