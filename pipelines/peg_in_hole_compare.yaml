# A/B comparisons of the main job on paired seeds (each seed draws the same
# hole, start pose, wind and sensor noise in every variant):
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio,ik_lio --seeds 50 -j 2
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants mpc_lio,mpc_mocap --seeds 50 -j 2
#   amflow compare pipelines/peg_in_hole_compare.yaml --variants indoor_mpc,indoor_ik --seeds 50 -j 2
# Outdoors (the default) the estimator is the LIO; the *_mocap variants put
# the motion-capture estimator in its place (an oracle outdoors): the node
# type and the edge list with its inputs (written once, `&mocap_edges`). The
# controllers share their ports, so MPC against IK is one line.
amflow: 1
name: peg_in_hole_compare
include: [peg_in_hole_outdoor.yaml]
plugins: [sim_mujoco, estimator_lio, estimator_mocap, task_peg, policy_diffusion,
          controller_wbmpc, controller_ik]
record: [sim.ground_truth, sim.ee_pose, metrics.ee_target, controller.command]
variants:
  mpc_lio: { nodes.controller.type: wbmpc }
  ik_lio: { nodes.controller.type: ik_controller, nodes.controller.params: {} }
  mpc_mocap:
    nodes.estimator.type: mocap_estimator
    edges: &mocap_edges
      [sim.imu -> estimator.imu, sim.mocap -> estimator.mocap,
             estimator.state -> ee_estimate.state, sim.joints -> ee_estimate.joints,
             sim.camera -> policy.camera, ee_estimate.ee_pose -> policy.ee_pose,
             estimator.state -> controller.state, sim.joints -> controller.joints,
             policy.ee_plan -> controller.ee_reference, controller.command -> sim.command,
             sim.ee_pose -> metrics.ee_pose, policy.ee_plan -> metrics.ee_reference,
             sim.ground_truth -> metrics.base_state, sim.task -> metrics.task]
  ik_mocap:
    nodes.estimator.type: mocap_estimator
    nodes.controller.type: ik_controller
    nodes.controller.params: {}   # the MPC's weights do not apply to IK
    edges: *mocap_edges
  indoor_mpc:
    nodes.sim.params.world: indoor
    nodes.sim.params.enable_lidar: false
    nodes.estimator.type: mocap_estimator
    edges: *mocap_edges
  indoor_ik:
    nodes.sim.params.world: indoor
    nodes.sim.params.enable_lidar: false
    nodes.estimator.type: mocap_estimator
    nodes.controller.type: ik_controller
    nodes.controller.params: {}   # the MPC's weights do not apply to IK
    edges: *mocap_edges
