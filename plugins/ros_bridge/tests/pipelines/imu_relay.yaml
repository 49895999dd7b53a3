# test_live_nodes.cpp: an IMU topic in through ros_source, out again through
# ros_sink (so that the source's output is connected), stamps as ROS time.
amflow: 2
name: imu_relay
plugins: [ros_bridge]
clock: { mode: realtime, duration: 6.0 }
nodes:
  listen:
    type: ros_source
    rate: 200
    params: { imu_topic: /amflow_test/backwards_imu, time_base: zero, ros_name: relay }
  relay:
    type: ros_sink
    rate: 200
    inputs: { imu: listen.imu }
    params: { imu_topic: /amflow_test/relayed_imu, time_base: zero, ros_name: relay }
