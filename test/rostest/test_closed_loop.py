#!/usr/bin/python3
"""rostest: the planner drives the simulated robot to a goal (closed_loop.test)."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, Twist
from std_msgs.msg import String


class TestClosedLoop(unittest.TestCase):
    def test_reaches_the_goal(self):
        rospy.init_node("test_closed_loop")
        status, truth, cmds = [], [], []
        rospy.Subscriber("planner/status", String, lambda m: status.append(m.data), queue_size=100)
        rospy.Subscriber("/sim/pose", PoseStamped, truth.append, queue_size=10)
        rospy.Subscriber("cmd_vel", Twist, cmds.append, queue_size=100)
        goal_pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        deadline = time.time() + 60
        while not truth and time.time() < deadline:
            time.sleep(0.1)
        self.assertTrue(truth, "no simulator")
        self.assertIn("waiting_for_goal", status)
        goal = PoseStamped()
        goal.header.frame_id = "odom"  # the odometry frame starts at the start pose (1.0, 1.2, 0 deg)
        goal.header.stamp = rospy.Time(0)
        goal.pose.position.x = 12.0
        goal.pose.orientation.w = 1.0
        goal_pub.publish(goal)
        t0 = rospy.Time.now()
        while "goal_reached" not in status and (rospy.Time.now() - t0).to_sec() < 60.0 and not rospy.is_shutdown():
            time.sleep(0.1)
        self.assertIn("driving", status)
        self.assertIn("goal_reached", status, f"status history: {status[-10:]}")
        p = truth[-1].pose.position
        # Odometry drifts: the true position is near, not at, the goal (13.0, 1.2) in the world.
        self.assertLess(math.hypot(p.x - 13.0, p.y - 1.2), 1.0, (p.x, p.y))
        self.assertGreater(max(c.linear.x for c in cmds), 0.5)
        self.assertEqual(cmds[-1].linear.x, 0.0)  # stopped at the goal


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_closed_loop", TestClosedLoop)
