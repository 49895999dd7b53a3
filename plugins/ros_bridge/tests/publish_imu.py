#!/usr/bin/python3
"""Independent publisher (rospy) for test_live_nodes.cpp: waits for a
subscriber on TOPIC, then publishes one sensor_msgs/Imu per stamp given (s),
in that order, 20 ms apart. Usage: publish_imu.py TOPIC STAMP..."""
import sys
import time

import rospy
from sensor_msgs.msg import Imu

rospy.init_node("publish_imu", anonymous=True, disable_signals=True)
pub = rospy.Publisher(sys.argv[1], Imu, queue_size=100)
deadline = time.time() + 30
while pub.get_num_connections() == 0:
    if time.time() > deadline:
        sys.exit("no subscriber on %s after 30 s" % sys.argv[1])
    time.sleep(0.05)
time.sleep(0.3)
for k, s in enumerate(sys.argv[2:]):
    m = Imu()
    m.header.stamp = rospy.Time.from_sec(float(s))
    m.linear_acceleration.z = 9.81
    m.angular_velocity.x = float(k)
    pub.publish(m)
    time.sleep(0.02)
time.sleep(0.5)
print("published", len(sys.argv) - 2)
