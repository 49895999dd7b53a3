#!/usr/bin/python3
"""Independent reader: checks, with Debian's python3-rosbag, the bag that
test_bag_python.cpp's WritesBagThatPythonRosbagReads wrote through BagWriter.
The expected values are the formulas that test writes. Exits 0 and prints OK,
or prints every mismatch and exits 1. Usage: check_bag.py [--live] BAG

--live: the bag is what `rosbag record` recorded of the same messages on live
topics (test_live.cpp's RosbagRecordsWhatAmflowPublishes), where /tf is the
odometry publisher's base transform instead of a TfData."""
import math
import struct
import sys

import rosbag
from sensor_msgs import point_cloud2

errors = []


def check(cond, what):
    if not cond:
        errors.append(what)


def near(a, b, tol=1e-9):
    return abs(a - b) <= tol


N = 1000  # points of the cloud
live = "--live" in sys.argv[1:]
bag = rosbag.Bag([a for a in sys.argv[1:] if a != "--live"][0])
info = bag.get_type_and_topic_info().topics
expected_types = {
    "/imu": "sensor_msgs/Imu",
    "/lidar": "sensor_msgs/PointCloud2",
    "/camera": "sensor_msgs/Image",
    "/camera/compressed": "sensor_msgs/CompressedImage",
    "/joints": "sensor_msgs/JointState",
    "/joints/reference": "sensor_msgs/JointState",
    "/pose": "geometry_msgs/PoseStamped",
    "/odom": "nav_msgs/Odometry",
    "/plan": "nav_msgs/Path",
    "/cmd/wrench": "geometry_msgs/WrenchStamped",
    "/cmd/joints": "sensor_msgs/JointState",
    "/tf": "tf2_msgs/TFMessage",
    "/clock": "rosgraph_msgs/Clock",
}
for topic, type_ in expected_types.items():
    check(topic in info, "topic %s missing" % topic)
    if topic in info:
        check(info[topic].msg_type == type_, "%s is %s, expected %s" % (topic, info[topic].msg_type, type_))
check(info["/imu"].message_count == 5, "/imu has %d messages, expected 5" % info["/imu"].message_count)

last_t = None
for topic, msg, t in bag.read_messages():
    check(last_t is None or t >= last_t, "record times go backwards at %s" % topic)
    last_t = t
    if topic == "/imu":
        k = round(msg.header.stamp.to_nsec() / 5000000)
        check(msg.header.frame_id == "imu_link", "imu frame_id %r" % msg.header.frame_id)
        check(msg.header.stamp.to_nsec() == k * 5000000, "imu stamp")
        check(near(msg.angular_velocity.x, 0.1 * k) and near(msg.angular_velocity.z, -0.3),
              "imu angular_velocity %s" % msg.angular_velocity)
        check(near(msg.linear_acceleration.z, 9.81), "imu linear_acceleration.z")
        check(msg.orientation_covariance[0] == -1.0, "imu orientation_covariance[0] should be -1")
        cov = list(msg.angular_velocity_covariance)
        check(cov == [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4], "gyro covariance layout %s" % cov)
        cov = list(msg.linear_acceleration_covariance)
        check(cov == [4e-2, 0, 0, 0, 4e-2, 0, 0, 0, 4e-2], "accel covariance layout %s" % cov)
    elif topic == "/lidar":
        check(msg.header.frame_id == "lidar_link", "cloud frame_id %r" % msg.header.frame_id)
        check(msg.header.stamp.to_nsec() == 100000000, "cloud stamp %d" % msg.header.stamp.to_nsec())
        names = [f.name for f in msg.fields]
        check(names == ["x", "y", "z", "intensity", "t", "ring"], "cloud fields %s" % names)
        tf = [f for f in msg.fields if f.name == "t"][0]
        check(tf.datatype == 6, "field t has datatype %d, expected 6 (uint32)" % tf.datatype)
        check(msg.width * msg.height == N, "cloud has %d points" % (msg.width * msg.height))
        pts = list(point_cloud2.read_points(msg, field_names=("x", "y", "z", "intensity", "t", "ring")))
        check(len(pts) == N, "read_points gave %d points" % len(pts))
        for i, (x, y, z, inten, tt, ring) in enumerate(pts):
            if not (x == 0.25 * i and y == -0.125 * i and z == 0.25):
                errors.append("point %d xyz %s" % (i, (x, y, z)))
                break
            # The writer's float32 offset of i * 100 us (within half a float32 ulp, 3.7 ns),
            # rounded to the nearest ns.
            t_ns = round(struct.unpack("<f", struct.pack("<f", i * 1e-4))[0] * 1e9)
            if not (inten == float(i % 256) and tt == t_ns and abs(tt - i * 100000) <= 4 and ring == i % 16):
                errors.append("point %d intensity/t/ring %s" % (i, (inten, tt, ring)))
                break
    elif topic == "/camera":
        check(msg.encoding == "rgb8" and msg.width == 4 and msg.height == 3 and msg.step == 12,
              "image %s %dx%d step %d" % (msg.encoding, msg.width, msg.height, msg.step))
        data = bytes(msg.data)
        check(list(data) == [(k * 7) % 256 for k in range(36)], "image pixels %s" % list(data))
        check(msg.header.frame_id == "camera_link", "image frame_id")
    elif topic == "/camera/compressed":
        check(msg.format == "png", "compressed format %r" % msg.format)
        check(bytes(msg.data[:8]) == b"\x89PNG\r\n\x1a\n", "compressed data is not a PNG")
    elif topic == "/joints":
        check(list(msg.name) == ["shoulder", "elbow", "wrist", "roll"], "joint names %s" % list(msg.name))
        check(list(msg.position) == [0.1, 0.2, 0.3, 0.4], "joint positions %s" % list(msg.position))
        check(list(msg.velocity) == [1.0, 2.0, 3.0, 4.0], "joint velocities")
        check(len(msg.effort) == 0, "joint effort should be empty")
    elif topic == "/joints/reference":
        check(list(msg.position) == [0.15, 0.25, 0.35, 0.45], "joint references %s" % list(msg.position))
    elif topic == "/pose":
        check(msg.header.frame_id == "map", "pose frame_id")
        p, q = msg.pose.position, msg.pose.orientation
        check((p.x, p.y, p.z) == (1.0, 2.0, 3.0), "pose position")
        check(near(q.w, math.cos(0.25)) and near(q.z, math.sin(0.25)), "pose orientation %s" % q)
    elif topic == "/odom":
        check(msg.header.frame_id == "map" and msg.child_frame_id == "base_link", "odom frames")
        q = msg.pose.pose.orientation
        # yaw = pi/2: twist.linear is the world velocity (1, 0, 0) in the body: (0, -1, 0).
        check(near(q.w, math.sqrt(0.5)) and near(q.z, math.sqrt(0.5)), "odom orientation %s" % q)
        lin = msg.twist.twist.linear
        check(near(lin.x, 0.0) and near(lin.y, -1.0) and near(lin.z, 0.5), "odom twist.linear %s" % lin)
        check(near(msg.twist.twist.angular.z, 0.2), "odom twist.angular")
        check(len(msg.pose.covariance) == 36 and all(c == 0 for c in msg.pose.covariance), "odom covariance")
    elif topic == "/plan":
        check(len(msg.poses) == 3, "plan has %d poses" % len(msg.poses))
        for i, ps in enumerate(msg.poses):
            check(ps.header.stamp.to_nsec() == 200000000 + i * 100000000, "plan pose %d stamp" % i)
            check(ps.pose.position.x == 0.5 * i, "plan pose %d x" % i)
    elif topic == "/cmd/wrench":
        f, tq = msg.wrench.force, msg.wrench.torque
        check((f.x, f.y, f.z) == (1.0, -2.0, 3.0) and (tq.x, tq.y, tq.z) == (0.1, 0.2, -0.3), "wrench")
        check(msg.header.frame_id == "map", "wrench frame_id")
    elif topic == "/cmd/joints":
        check(list(msg.name) == ["shoulder", "elbow", "wrist", "roll", "gripper"], "cmd joint names %s" % list(msg.name))
        check(list(msg.position) == [0.5, 0.6, 0.7, 0.8, 0.04], "cmd joint positions %s" % list(msg.position))
    elif topic == "/tf":
        tr = msg.transforms[0]
        check(tr.header.frame_id == "map" and tr.child_frame_id == "base_link", "tf frames")
        # Live: the odometry's pose (0, 0, 1), yaw pi/2; the bag test's TfData: (1, 2, 3).
        check(tr.transform.translation.z == (1.0 if live else 3.0), "tf translation")
        if live:
            check(near(tr.transform.rotation.z, math.sqrt(0.5)), "tf rotation %s" % tr.transform.rotation)
    elif topic == "/clock":
        check(msg.clock.to_nsec() == 300000000, "clock")
bag.close()

if errors:
    print("\n".join(errors))
    sys.exit(1)
print("OK")
