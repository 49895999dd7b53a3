# The simulator alone, the vehicle on its launch stand, filmed by the scene
# camera and the egocentric camera with the task's overlay
# (tests/test_video.cpp: `amflow run --video`, `amflow report --video`).
amflow: 2
plugins: [sim_mujoco]
clock: { duration: 1.0, seed: 3 }
nodes:
  sim: { type: mujoco_sim, rate: 1000, params: { stand_time: 0.5, enable_lidar: false } }
video: { views: [sim.scene_camera, sim.camera], status: sim.task, fps: 20, height: 240 }
record: [sim.ground_truth]
