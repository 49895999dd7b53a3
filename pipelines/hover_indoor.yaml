# The vehicle holds a level hover in the indoor lab with the arm at its
# nominal posture: the smallest closed loop over the MuJoCo simulator.
#   amflow run pipelines/hover_indoor.yaml
amflow: 1
name: hover_indoor
description: base_hold keeps the hexarotor at its (non-randomised) start pose indoors
plugins: [sim_mujoco, controller_ik]
clock: { mode: sim, duration: 5.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    rate: 1000
    params: { world: indoor, randomize: false, enable_lidar: false, enable_camera: false }
  hold:
    type: base_hold
    rate: 200
    # sim_mujoco's start without randomize: base at (0.1, 0, 1.45), yaw 0.
    params: { target: [0.1, 0.0, 1.45], yaw: 0.0 }
edges:
  - sim.ground_truth -> hold.state
  - sim.joints -> hold.joints
  - hold.command -> sim.command
record: [sim.ground_truth]
