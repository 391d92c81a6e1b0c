#!/usr/bin/python3
"""rostest: the closed-loop simulator node (launched by sim_node.test)."""
import math
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CompressedImage, Imu, JointState, LaserScan
from std_msgs.msg import String

from sterling.msg import FootStates, TerrainLabel, TerrainMap


class Recorder:
    def __init__(self, topic, cls):
        self.msgs = []
        rospy.Subscriber(topic, cls, self.msgs.append, queue_size=1000)


class TestSimNode(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_node")
        cls.rec = {
            "odom": Recorder("/odom", Odometry), "imu": Recorder("/imu/data", Imu),
            "legs": Recorder("/joint_states", JointState), "feet": Recorder("/foot_states", FootStates),
            "camera": Recorder("/camera/image_raw/compressed", CompressedImage),
            "terrain": Recorder("/sim/terrain", TerrainLabel), "scan": Recorder("/scan", LaserScan),
            "status": Recorder("/sim/status", String), "map": Recorder("/sim/terrain_map", TerrainMap),
        }
        cls.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        # The simulator's /clock starts at 1000 s: a deadline taken before its first message (time 0)
        # would already have passed when it arrives (seen on a loaded machine). Wait for it on the
        # wall clock, which is the only clock running before it.
        wall_deadline = time.monotonic() + 60.0
        while rospy.Time.now().is_zero() and time.monotonic() < wall_deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        cls.clock_started = not rospy.Time.now().is_zero()

    def drive(self, v, w, seconds, bad_every=0):
        t_end = rospy.Time.now() + rospy.Duration(seconds)
        k = 0
        while rospy.Time.now() < t_end and not rospy.is_shutdown():
            msg = Twist()
            msg.linear.x, msg.angular.z = v, w
            if bad_every and k % bad_every == 0:
                msg.linear.x = float("nan")
            self.cmd.publish(msg)
            k += 1
            rospy.sleep(0.05)

    def test_drives_and_publishes(self):
        self.assertTrue(self.clock_started, "no /clock from the simulator within 60 s of wall time")
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while not self.rec["odom"].msgs and rospy.Time.now() < deadline:
            rospy.sleep(0.1)
        self.assertTrue(self.rec["odom"].msgs, "no odometry from the simulator")
        x0 = self.rec["odom"].msgs[-1].pose.pose.position.x
        for key, r in self.rec.items():
            if key != "map":  # latched, arrives once
                del r.msgs[:]
        t0 = rospy.Time.now()
        self.drive(0.8, 0.0, 6.0, bad_every=7)  # every 7th command is NaN: ignored, not fatal
        elapsed = (rospy.Time.now() - t0).to_sec()
        odom = self.rec["odom"].msgs
        self.assertGreater(odom[-1].pose.pose.position.x - x0, 0.8 * 0.5 * elapsed,
                           "the robot did not move forward under cmd_vel")
        # Rates from the messages' own stamps (simulated time), not from how many a loaded machine
        # delivered in a window: the typical spacing is the nominal period, and no more messages
        # arrive than the window can hold (a lost message widens one gap; it cannot shrink the median).
        for key, rate in (("imu", 200.0), ("odom", 50.0), ("legs", 25.0), ("feet", 25.0), ("camera", 10.0)):
            st = np.array([m.header.stamp.to_sec() for m in self.rec[key].msgs])
            self.assertGreater(len(st), 0.25 * rate * elapsed, f"{key}: only {len(st)} messages in {elapsed:.1f} s")
            self.assertLessEqual(len(st), rate * (st[-1] - st[0]) + 1.5, f"{key}: more messages than stamps allow")
            self.assertAlmostEqual(float(np.median(np.diff(st))), 1.0 / rate, delta=0.02 / rate, msg=key)
        stamps = [m.header.stamp.to_sec() for m in self.rec["imu"].msgs]
        self.assertTrue(all(b > a for a, b in zip(stamps, stamps[1:])), "IMU stamps not increasing")
        img = cv2.imdecode(np.frombuffer(self.rec["camera"].msgs[-1].data, np.uint8), cv2.IMREAD_COLOR)
        self.assertEqual(img.shape, (480, 640, 3))
        self.assertTrue(self.rec["terrain"].msgs and self.rec["terrain"].msgs[-1].name)
        self.assertTrue(self.rec["map"].msgs, "no latched terrain map")
        m = self.rec["map"].msgs[-1]
        self.assertEqual(len(m.labels), m.width * m.height)
        status = self.rec["status"].msgs[-1].data
        bad = int(dict(kv.split("=") for kv in status.split())["bad_cmds"])
        self.assertGreater(bad, 0, status)
        scan = self.rec["scan"].msgs[-1]
        self.assertEqual(len(scan.ranges), 271)

    def test_stops_without_commands(self):
        self.assertTrue(self.clock_started, "no /clock from the simulator within 60 s of wall time")
        self.drive(0.8, 0.3, 2.0)
        rospy.sleep(2.0)  # > cmd_timeout: the simulator brakes to a stop
        odom = self.rec["odom"].msgs[-1]
        self.assertLess(abs(odom.twist.twist.linear.x), 0.1)


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_sim_node", TestSimNode)
