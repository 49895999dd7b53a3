# The LiDAR-inertial odometry on a recording: a bag's IMU, scans and motion
# capture (the initial pose) replayed through `lio_estimator` with the main
# job's wiring and parameters (pipelines/peg_in_hole_outdoor.yaml). On the bag
# of an outdoor main-job run (`amflow run pipelines/peg_in_hole_outdoor.yaml
# --bag`) it reproduces that run's estimator.state sample for sample
# (docs/ros.md, "Replaying a bag"; tested by ros_bridge.BagPlayer.*).
#   amflow run pipelines/ros/lio_replay.yaml --set nodes.replay.params.bag=RUN/run.bag
# The run ends with the bag (at_end: end_run); clock.duration only bounds it.
amflow: 2
name: lio_replay
description: the LIO on a replayed bag (IMU, LiDAR, initial pose)
plugins: [ros_bridge, estimator_lio]
clock: { mode: sim, duration: 3600.0, seed: 1 }
nodes:
  replay:
    type: bag_player
    rate: 1000          # the simulator's rate: each message comes out on the tick it did in the run
    params:
      bag: ""           # set it: --set nodes.replay.params.bag=RUN/run.bag
      imu_topic: /sim/imu
      lidar_topic: /sim/lidar
      pose_topic: /sim/mocap
      # The simulator delivers motion capture 10 ms after its stamp
      # (sim_mujoco's mocap latency); the LIO takes the pose it has when it aligns.
      pose_latency: 0.01
      # A scan's duration is not in PointCloud2 (read: its last point's offset,
      # a float, or less when that point had no return); the LIO integrates to
      # the scan's end, so give the simulator's: (20000 - 1) / (10 * 20000) s.
      lidar_duration: 0.099995
      at_end: end_run
  estimator:
    type: lio_estimator
    trigger: imu
    inputs: { imu: replay.imu, lidar: replay.lidar, initial_pose: replay.pose }
record: [estimator.state, estimator.matched_points, estimator.degeneracy]
