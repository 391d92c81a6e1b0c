#!/usr/bin/python3
"""rostest: the nodelet pipeline on a replayed simulator bag (pipeline.test)."""
import os
import subprocess
import tempfile
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import String
from std_srvs.srv import Trigger

import sterling._core as core
from sterling.msg import Bev, IptFeatures

from test_bev_costmap import export_random_model


class TestPipeline(unittest.TestCase):
    def test_replayed_bag_drives_every_nodelet(self):
        rospy.init_node("test_pipeline")
        model = rospy.get_param("~model")
        export_random_model(model)
        rospy.wait_for_service("costmap/reload_model", 30)
        self.assertTrue(rospy.ServiceProxy("costmap/reload_model", Trigger)().success)
        rec = {"bev": [], "costmap": [], "ipt": [], "cmd": [], "status": []}
        rospy.Subscriber("bev/bev", Bev, rec["bev"].append, queue_size=10)
        rospy.Subscriber("costmap", OccupancyGrid, rec["costmap"].append, queue_size=10)
        rospy.Subscriber("ipt/features", IptFeatures, rec["ipt"].append, queue_size=100)
        rospy.Subscriber("cmd_vel", Twist, rec["cmd"].append, queue_size=100)
        rospy.Subscriber("planner/status", String, lambda m: rec["status"].append(m.data), queue_size=100)
        goal_pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        tmp = tempfile.mkdtemp()
        bag = os.path.join(tmp, "replay.bag")
        subprocess.run(["/usr/bin/python3", "-m", "sterling", "simulate", "--world", "test_small", "--minutes", "0.4",
                        "--seed", "4", "--out", bag], check=True, capture_output=True)
        goal = PoseStamped()
        goal.header.frame_id = "odom"
        goal.pose.position.x = 10.0
        goal.pose.orientation.w = 1.0
        goal_pub.publish(goal)
        time.sleep(1.0)
        subprocess.run(["rosbag", "play", "--clock", "-q", "-r", "1.5", bag], check=True, timeout=120)
        time.sleep(1.0)
        self.assertGreater(len(rec["bev"]), 50, "BEVs")
        self.assertGreater(len(rec["costmap"]), 20, "costmaps")
        self.assertGreater(len(rec["ipt"]), 50, "IPT features")
        moving = [c for c in rec["cmd"] if c.linear.x > 0.05]
        self.assertGreater(len(moving), 10, f"cmd_vel (status history {rec['status'][-5:]})")
        # The runtime IPT spectra equal the offline ones (core.periodogram of the same last 2 s).
        complete = [m for m in rec["ipt"] if all(m.present)]
        self.assertTrue(complete, "no IPT message with every stream present")
        m = complete[len(complete) // 2]
        self.assertEqual(list(m.streams), ["feet", "imu", "legs"])  # sorted by the parameter server
        imu = []
        with rosbag.Bag(bag) as b:
            for _, msg, _ in b.read_messages(topics=["/imu/data"]):
                if msg.header.stamp <= m.header.stamp:
                    imu.append((msg.angular_velocity.x, msg.angular_velocity.y, msg.linear_acceleration.z))
        _, psd = core.periodogram(np.array(imu[-400:]), 200.0)
        k = m.streams.index("imu")
        offset = sum(m.bins[i] * m.channels[i] for i in range(k))
        got = np.array(m.psd[offset:offset + m.bins[k] * m.channels[k]]).reshape(m.bins[k], m.channels[k])
        np.testing.assert_allclose(got, psd, rtol=1e-4, atol=1e-6 * psd.max())


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_pipeline", TestPipeline)
