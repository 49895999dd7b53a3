#!/usr/bin/python3
"""Independent writer: writes, with Debian's python3-rosbag and the message
classes of python3-sensor-msgs & co., a bag such as other ROS drivers record,
for test_bag_python.cpp's ReadsBagThatPythonRosbagWrote. Usage: write_bag.py BAG"""
import math
import struct
import sys

import rosbag
import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import Image, Imu, JointState, PointCloud2, PointField
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

N = 100
STAMP = rospy.Time(5, 500)  # 5 s + 500 ns


def cloud(fields, pack, frame):
    """A cloud of N points; pack(i) returns point i's bytes."""
    msg = PointCloud2()
    msg.header.stamp = STAMP
    msg.header.frame_id = frame
    msg.fields = [PointField(name, off, dt, 1) for name, off, dt in fields]
    msg.height, msg.width = 1, N
    msg.data = b"".join(pack(i) for i in range(N))
    msg.point_step = len(msg.data) // N
    msg.row_step = msg.point_step * N
    msg.is_bigendian, msg.is_dense = False, True
    return msg


F32, F64, U8, U16, U32 = PointField.FLOAT32, PointField.FLOAT64, PointField.UINT8, PointField.UINT16, PointField.UINT32
stamp_ns = STAMP.to_nsec()
with rosbag.Bag(sys.argv[1], "w") as bag:
    # Ouster: t uint32 ns, ring uint16, intensity float32, padded to 32 bytes.
    ouster = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32), ("intensity", 16, F32), ("t", 20, U32),
                    ("reflectivity", 24, U16), ("ring", 26, U16)],
                   lambda i: struct.pack("<fff4xfIHH4x", i * 0.5, 1.0, -1.0, 3.0, i * 1000, 7, i % 64), "os_sensor")
    bag.write("/ouster/points", ouster, STAMP)
    # Livox (livox_ros_driver2's PointCloud2): timestamp float64 absolute ns, line uint8.
    livox = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32), ("intensity", 12, F32), ("tag", 16, U8),
                   ("line", 17, U8), ("timestamp", 18, F64)],
                  lambda i: struct.pack("<ffffBBd", 1.0, i * 0.25, 2.0, 10.0, 0, i % 4, float(stamp_ns + i * 2000)), "livox_frame")
    bag.write("/livox/lidar", livox, STAMP)
    # Livox with offset_time uint32 ns.
    livox_ot = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32), ("intensity", 12, F32), ("offset_time", 16, U32)],
                     lambda i: struct.pack("<ffffI", 1.0, 2.0, 3.0, 4.0, i * 3000), "livox_frame")
    bag.write("/livox/offset", livox_ot, STAMP)
    # Velodyne: time float32 s, ring uint16, one NaN point (a missing return).
    velodyne = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32), ("intensity", 12, F32), ("ring", 16, U16),
                      ("time", 18, F32)],
                     lambda i: struct.pack("<ffffHf", float("nan") if i == 7 else 2.0, 0.0, 0.0, 1.0, i % 16, i * 1e-4), "velodyne")
    bag.write("/velodyne_points", velodyne, STAMP)
    # No time field at all.
    plain = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32)], lambda i: struct.pack("<fff", 1.0, 2.0, float(i)), "map")
    bag.write("/plain_points", plain, STAMP)
    # A time field of the wrong type (t as float32).
    bad = cloud([("x", 0, F32), ("y", 4, F32), ("z", 8, F32), ("t", 12, F32)], lambda i: struct.pack("<ffff", 0, 0, 0, 0), "x")
    bag.write("/bad_points", bad, STAMP)

    img = Image()
    img.header.stamp, img.header.frame_id = STAMP, "cam"
    img.width, img.height, img.encoding, img.is_bigendian = 2, 2, "bgr8", 0
    img.step = 8  # 6 bytes of pixels + 2 of padding per row
    img.data = bytes([1, 2, 3, 4, 5, 6, 0, 0, 7, 8, 9, 10, 11, 12, 0, 0])
    bag.write("/camera/bgr", img, STAMP)
    mono = Image()
    mono.header.stamp = STAMP
    mono.width, mono.height, mono.encoding, mono.step = 3, 1, "mono8", 3
    mono.data = bytes([10, 20, 30])
    bag.write("/camera/mono", mono, STAMP)
    rgba = Image()
    rgba.header.stamp = STAMP
    rgba.width, rgba.height, rgba.encoding, rgba.step = 1, 1, "rgba8", 4
    rgba.data = bytes([1, 2, 3, 4])
    bag.write("/camera/rgba", rgba, STAMP)

    for k in range(3):
        imu = Imu()
        imu.header.stamp = rospy.Time(1, k * 10000000)
        imu.header.frame_id = "imu"
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = 0.01 * k, 0.02, 0.03
        imu.linear_acceleration.z = 9.8
        bag.write("/imu", imu, imu.header.stamp)

    js = JointState()
    js.header.stamp = STAMP
    js.name = ["a", "b"]
    js.position, js.velocity, js.effort = [1.5, -0.5], [], [3.0, 4.0]
    bag.write("/joint_states", js, STAMP)

    ps = PoseStamped()
    ps.header.stamp, ps.header.frame_id = STAMP, "map"
    ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = 4.0, 5.0, 6.0
    ps.pose.orientation.w, ps.pose.orientation.x = math.cos(0.3), math.sin(0.3)
    bag.write("/pose", ps, STAMP)

    odom = Odometry()
    odom.header.stamp, odom.header.frame_id, odom.child_frame_id = STAMP, "odom", "base_link"
    odom.pose.pose.position.x = 7.0
    # pitch = 0.4 rad: R = Ry(0.4); body twist (1, 0, 0) is world (cos 0.4, 0, -sin 0.4).
    odom.pose.pose.orientation.w, odom.pose.pose.orientation.y = math.cos(0.2), math.sin(0.2)
    odom.twist.twist.linear.x = 1.0
    odom.twist.twist.angular.y = 0.7
    bag.write("/odom", odom, STAMP)

    path = Path()
    path.header.stamp, path.header.frame_id = STAMP, "map"
    for i in range(4):
        p = PoseStamped()
        p.header.stamp = rospy.Time(6 + i, 0)
        p.pose.position.z = float(i)
        p.pose.orientation.w = 1.0
        path.poses.append(p)
    bag.write("/plan", path, STAMP)

    w = WrenchStamped()
    w.header.stamp, w.header.frame_id = STAMP, "map"
    w.wrench.force.z, w.wrench.torque.x = 20.0, -0.1
    bag.write("/cmd/wrench", w, STAMP)
    cj = JointState()
    cj.header.stamp = STAMP
    cj.name, cj.position = ["j0", "j1", "gripper"], [0.1, 0.2, 0.03]
    bag.write("/cmd/joints", cj, STAMP)

    tf = TFMessage()
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = STAMP, "map", "base_link"
    t.transform.translation.y = 2.5
    t.transform.rotation.w = 1.0
    tf.transforms.append(t)
    bag.write("/tf", tf, STAMP)

    bag.write("/chatter", String(data="hello"), STAMP)
print("wrote", sys.argv[1])
