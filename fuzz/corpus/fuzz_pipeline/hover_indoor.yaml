# The vehicle holds a level hover in the indoor lab with the arm at its
# nominal posture: the smallest closed loop over the MuJoCo simulator.
#   amflow run pipelines/hover_indoor.yaml
amflow: 2
name: hover_indoor
description: base_hold keeps the hexarotor at its (non-randomised) start pose indoors
plugins: [sim_mujoco, controller_ik]
clock: { mode: sim, duration: 5.0, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: hold.command }
    rate: 1000
    params: { world: indoor, randomize: false, enable_lidar: false, enable_camera: false }
  hold:
    type: base_hold
    inputs: { state: sim.ground_truth, joints: sim.joints }
    rate: 200
    # sim_mujoco's start without randomize: base at (0.1, 0, 1.45), yaw 0.
    params: { target: [0.1, 0.0, 1.45], yaw: 0.0 }
record: [sim.ground_truth]
