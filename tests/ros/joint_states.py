#!/usr/bin/python3
"""A stand-in for the Shadow Hand driver's joint states in glovemap's tests
(rospy, a real master at ROS_MASTER_URI): publishes sensor_msgs/JointState on
/joint_states at 50 Hz until interrupted, naming PREFIX + each robot joint with
its value, and one joint the stream does not drive (the wrist), first.

    joint_states.py PREFIX THJ1 THJ2 THJ3 THJ4 THJ5 FFJ1 FFJ2 FFJ3 FFJ4
"""
import sys

import rospy
from sensor_msgs.msg import JointState

prefix = sys.argv[1]
names = ["THJ1", "THJ2", "THJ3", "THJ4", "THJ5", "FFJ1", "FFJ2", "FFJ3", "FFJ4"]
values = [float(v) for v in sys.argv[2:11]]
rospy.init_node("glovemap_test_joint_states", anonymous=True)
pub = rospy.Publisher("/joint_states", JointState, queue_size=4)
rate = rospy.Rate(50)
while not rospy.is_shutdown():
    m = JointState()
    m.header.stamp = rospy.Time.now()
    m.name = [prefix + "WRJ1"] + [prefix + n for n in names]
    m.position = [0.3] + values
    m.velocity = [0.0] * 10
    m.effort = [0.0] * 10
    pub.publish(m)
    rate.sleep()
