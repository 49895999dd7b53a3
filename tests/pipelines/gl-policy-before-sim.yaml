# policy_diffusion (which brings OpenCV's libraries, and with them libGLX,
# through libtorch) loaded before sim_mujoco, whose egocentric camera is
# recorded: MuJoCo cannot load OpenGL for its OSMesa context. The run must
# fail at configure with an error that says what to do, not end in MuJoCo's
# "Press Enter to exit" (tests/test_cli.cpp).
amflow: 2
plugins: [policy_diffusion, sim_mujoco]
clock: { duration: 0.2, seed: 1 }
nodes:
  sim: { type: mujoco_sim, rate: 1000, params: { enable_lidar: false } }
record: [sim.camera]
