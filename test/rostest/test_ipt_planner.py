#!/usr/bin/python3
"""rostest for sterling/IptNodelet and sterling/PlannerNodelet (ipt_planner.test)."""
import math
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Point, PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import String

from rostest_helpers import error_logged, until
from sterling.msg import FootStates, IptFeatures
from sterling.robot import FEET, LEG_JOINTS


class TestIptPlanner(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_ipt_planner")
        cls.logs, cls.ipt, cls.cmds, cls.status = [], [], [], []
        rospy.Subscriber("/rosout", Log, cls.logs.append, queue_size=200)
        rospy.Subscriber("ipt/features", IptFeatures, cls.ipt.append, queue_size=50)
        rospy.Subscriber("cmd_vel", Twist, cls.cmds.append, queue_size=100)
        rospy.Subscriber("planner/status", String, lambda m: cls.status.append(m.data), queue_size=50)
        cls.imu = rospy.Publisher("/imu/data", Imu, queue_size=500)
        cls.legs = rospy.Publisher("/joint_states", JointState, queue_size=50)
        cls.feet = rospy.Publisher("/foot_states", FootStates, queue_size=50)
        cls.goal = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1)
        cls.odom = rospy.Publisher("odom", Odometry, queue_size=10)
        cls.costmap = rospy.Publisher("costmap", OccupancyGrid, queue_size=2)
        cls.scan = rospy.Publisher("scan", LaserScan, queue_size=2)
        # Ready when the nodelets are connected to every input: what is published before that is lost,
        # and on a loaded machine that can take more than a second.
        inputs = (cls.imu, cls.legs, cls.feet, cls.goal, cls.odom, cls.costmap, cls.scan)
        until(lambda: all(p.get_num_connections() > 0 for p in inputs), 60.0)
        time.sleep(0.5)

    def error_logged(self, *needles, timeout=20.0):
        return error_logged(self.logs, *needles, timeout=timeout)

    def stream(self, seconds, bad=None, arm=False):
        """Publishes IMU at 200 Hz and legs/feet at 25 Hz for `seconds` of wall time (with `arm`, an
        arm's JointState on the same topic after each legs message). Stamps follow the
        nominal schedule from the start (k / rate), and every sample that is due is sent, so a loaded
        machine's late wake-ups delay samples (well within max_latency) but never leave a gap in the
        stamps, which the window would rightly call a gap."""
        t0_wall, t0 = time.time(), rospy.Time.now()
        sent = {"imu": 0, "legs": 0}
        while time.time() - t0_wall < seconds:
            elapsed = time.time() - t0_wall
            while sent["imu"] <= elapsed * 200.0:
                k = sent["imu"]
                m = Imu()
                m.header.stamp = t0 + rospy.Duration.from_sec(k / 200.0)
                m.angular_velocity.x = math.sin(k * 0.3)
                m.linear_acceleration.z = 9.81 + 0.1 * math.cos(k * 0.7)
                if bad == "imu":
                    m.angular_velocity.y = float("nan")
                self.imu.publish(m)
                sent["imu"] += 1
            while sent["legs"] <= elapsed * 25.0:
                k = sent["legs"]
                stamp = t0 + rospy.Duration.from_sec(k / 25.0)
                j = JointState()
                j.header.stamp = stamp
                j.name = list(LEG_JOINTS)
                j.position = [0.1 * math.sin(k * 0.08)] * 12
                j.velocity = [0.0] * (11 if bad == "legs" else 12)
                j.effort = [5.0] * 12
                self.legs.publish(j)
                if arm:  # another publisher: none of the leg joints, and (legally) no velocity or effort
                    self.legs.publish(JointState(header=j.header, name=["arm0.sh0", "arm0.sh1"], position=[0.1, 0.2]))
                f = FootStates()
                f.header.stamp = stamp
                f.names = list(FEET)
                f.contact = [True] * 4
                f.position = [Point(0.3, 0.17, -0.5)] * (3 if bad == "feet" else 4)
                f.penetration_mean = [0.01] * 4
                f.penetration_std = [0.002] * 4
                self.feet.publish(f)
                sent["legs"] += 1
            time.sleep(0.005)

    def test_a_bad_stream_topic_is_refused_at_start_and_the_manager_lives(self):
        """ipt_bad (ipt_planner.test) has an invalid IPT topic name: it advertises nothing, and a
        listener on its output does not take the manager (and the other nodelets) down."""
        rospy.Subscriber("ipt_bad/features", IptFeatures, lambda m: None, queue_size=1)
        time.sleep(2.0)  # a throwing connectCb would have killed the manager by now
        published = {name for name, _ in rospy.get_published_topics()}
        self.assertNotIn("/ipt_bad/features", published)
        self.assertIn("/ipt/features", published)
        del self.ipt[:]
        self.stream(3.0)
        self.assertTrue(any(all(m.present) for m in self.ipt), [m.status for m in self.ipt[-3:]])

    def test_a_legs_stream_on_a_wheeled_robot_is_refused_at_start(self):
        """ipt_wheeled_legs (ipt_planner.test): jackal.yaml plus a legs stream is refused at start and
        the nodelet stays idle (advertises nothing), as robot.py refuses the file. (Its FATAL is logged
        at load, before this node listens to /rosout.)"""
        rospy.Subscriber("ipt_wheeled_legs/features", IptFeatures, lambda m: None, queue_size=1)
        time.sleep(1.0)
        self.assertNotIn("/ipt_wheeled_legs/features", {name for name, _ in rospy.get_published_topics()})

    def test_ipt(self):
        self.stream(0.6, bad="imu")
        self.assertTrue(self.error_logged("/imu/data", "rejected"))
        self.stream(0.6, bad="legs")
        self.assertTrue(self.error_logged("/joint_states", "12 names but 12 positions, 11 velocities and 12 efforts"))
        self.stream(0.6, bad="feet")
        self.assertTrue(self.error_logged("/foot_states", "expected 4 feet"))
        del self.ipt[:]
        n_logs = len(self.logs)
        # A complete 2 s window of every stream, with an arm's JointState on the legs topic too: it
        # is ignored without an error (extract skips it the same way).
        self.stream(3.0, arm=True)
        complete = [m for m in self.ipt if all(m.present)]
        self.assertTrue(complete, [m.status for m in self.ipt[-3:]])
        self.assertFalse([m.msg for m in self.logs[n_logs:] if m.level >= Log.ERROR and "/joint_states" in m.msg])
        m = complete[-1]
        self.assertEqual(sorted(m.streams), ["feet", "imu", "legs"])
        sizes = dict(zip(m.streams, zip(m.bins, m.channels)))
        self.assertEqual(sizes["imu"], (201, 3))
        self.assertEqual(sizes["legs"], (25, 36))
        self.assertEqual(sizes["feet"], (25, 20))
        self.assertEqual(len(m.psd), 201 * 3 + 25 * 36 + 25 * 20)
        # streams stop: the window goes stale
        self.assertTrue(until(lambda: "stale" in self.ipt[-1].status), self.ipt[-1].status)

    def odometry(self, x=0.0):
        o = Odometry()
        o.header.stamp = rospy.Time.now()
        o.header.frame_id = "odom"
        o.pose.pose.position.x = x
        o.pose.pose.orientation.w = 1.0
        return o

    def drive_inputs(self, seconds, stop=None, speed=0.0, at_least=0.0):
        """Fresh odometry at the origin (moving at `speed` m/s) and a cheap 5 x 5 m costmap ahead of it,
        in odom, at 10 Hz, for `seconds`; with stop, until stop() holds once `at_least` s have passed
        (then for at most `seconds`: on a loaded machine the planner's reaction takes longer)."""
        grid = OccupancyGrid()
        grid.header.frame_id = "odom"
        grid.info.width, grid.info.height, grid.info.resolution = 10, 10, 0.5
        grid.info.origin.position.x, grid.info.origin.position.y = 0.0, -2.5
        grid.info.origin.orientation.w = 1.0
        grid.data = [10] * 100
        for k in range(int(seconds * 10)):
            grid.header.stamp = rospy.Time.now()
            self.costmap.publish(grid)
            o = self.odometry()
            o.twist.twist.linear.x = speed
            self.odom.publish(o)
            time.sleep(0.1)
            if stop is not None and k + 1 >= at_least * 10 and stop():
                return

    def driving(self):
        """The planner says it drives and has sent a forward command."""
        return "driving" in self.status and any(c.linear.x > 0 for c in self.cmds)

    def test_pending_goal(self):
        """A goal in a frame tf cannot transform yet is kept and retried, not dropped (a latched goal
        arrives once): the planner says so, and drives once the transform appears."""
        import tf2_ros
        from geometry_msgs.msg import TransformStamped

        g = PoseStamped()
        g.header.frame_id = "test_map"
        g.pose.position.x = 5.0
        g.pose.orientation.w = 1.0
        del self.status[:]
        del self.cmds[:]
        self.goal.publish(g)
        self.assertTrue(self.error_logged("move_base_simple/goal", "cannot transform the goal", "kept"))
        self.drive_inputs(10.0, stop=lambda: "waiting_for_goal_transform" in self.status, at_least=1.0)
        self.assertIn("waiting_for_goal_transform", self.status)
        self.assertNotIn("driving", self.status)
        self.assertEqual(self.cmds, [])  # idle before it: nothing to stop, cmd_vel left to others
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = "test_map", "odom"
        t.transform.rotation.w = 1.0
        broadcaster = tf2_ros.StaticTransformBroadcaster()
        broadcaster.sendTransform(t)
        del self.cmds[:]
        self.drive_inputs(10.0, stop=self.driving)
        self.assertIn("driving", self.status)
        self.assertGreater(max(c.linear.x for c in self.cmds), 0.0)
        # A static transform never ages: 1.5 s of driving past goal_transform_max_age (1 s here), no
        # warning that the localiser stopped.
        self.drive_inputs(1.5)
        self.assertFalse([m.msg for m in self.logs if "test_map" in m.msg and "has the localiser stopped" in m.msg])
        # While it drives, a new goal in a frame tf does not know replaces that goal: the robot is
        # told to stop (fresh inputs all along, so no stale-input stop explains it), not left with
        # its last forward command.
        g.header.frame_id = "test_nowhere"
        del self.status[:]
        self.goal.publish(g)

        def stopped_for_goal():
            return (self.status and self.status[-1] == "waiting_for_goal_transform" and self.cmds
                    and self.cmds[-1].linear.x == 0.0 and self.cmds[-1].angular.z == 0.0)

        self.drive_inputs(10.0, stop=stopped_for_goal, at_least=0.5)
        self.assertTrue(stopped_for_goal(), (self.status[-3:], self.cmds[-1:]))
        time.sleep(1.0)  # inputs stop: the robot stops

    def test_planner(self):
        g = PoseStamped()
        g.header.frame_id = "odom"
        g.pose.position.x = float("nan")
        self.goal.publish(g)
        self.assertTrue(self.error_logged("move_base_simple/goal", "non-finite"))
        bad = self.odometry()
        bad.pose.pose.position.y = float("inf")
        self.odom.publish(bad)
        self.assertTrue(self.error_logged("odom", "non-finite"))
        other = self.odometry()
        other.header.frame_id = "vision"  # another frame's pose: goals and costmaps are placed in odom
        self.odom.publish(other)
        self.assertTrue(self.error_logged("odom", "odometry of '' in 'vision' refused"))
        other = self.odometry()
        other.child_frame_id = "camera_link"
        self.odom.publish(other)
        self.assertTrue(self.error_logged("odom", "odometry of 'camera_link' in 'odom' refused"))
        grid = OccupancyGrid()
        grid.header.frame_id = "odom"
        grid.info.width, grid.info.height, grid.info.resolution = 10, 10, 0.5
        grid.data = [0] * 100
        self.costmap.publish(grid)  # origin orientation left as the zero quaternion
        self.assertTrue(self.error_logged("costmap", "quaternion norm 0"))
        grid.info.origin.orientation.w = 1.0
        grid.data = [0] * 50  # wrong size
        self.costmap.publish(grid)
        self.assertTrue(self.error_logged("costmap", "50 cells for a 10 x 10 grid"))
        s = LaserScan()
        s.angle_min = float("nan")
        self.scan.publish(s)
        self.assertTrue(self.error_logged("scan", "malformed"))
        # Valid input: a goal 5 m ahead, fresh odometry and a cheap costmap in odom -> driving.
        g.pose.position.x = 5.0
        g.pose.orientation.w = 1.0
        self.goal.publish(g)
        del self.cmds[:]
        del self.status[:]  # test_pending_goal's "driving" must not count here
        self.drive_inputs(10.0, stop=self.driving)
        self.assertIn("driving", self.status)
        self.assertGreater(max(c.linear.x for c in self.cmds), 0.0)
        # While it drives, a goal the navigator refuses (finite, but beyond 1e8 m) replaces that goal:
        # the robot is told to stop (inputs fresh all along), not left with its last forward command.
        far = PoseStamped()
        far.header.frame_id = "odom"
        far.pose.position.x = 1e9
        far.pose.orientation.w = 1.0
        self.goal.publish(far)

        def stopped():
            return self.cmds and self.cmds[-1].linear.x == 0.0 and self.cmds[-1].angular.z == 0.0

        self.drive_inputs(10.0, stop=lambda: stopped() and self.status[-1] == "waiting_for_goal", at_least=0.5)
        self.assertTrue(self.error_logged("move_base_simple/goal", "not plausible"))
        self.assertTrue(stopped(), self.cmds[-1:])
        self.assertEqual(self.status[-1], "waiting_for_goal")
        self.goal.publish(g)
        del self.cmds[:]
        self.drive_inputs(10.0, stop=self.driving)
        self.assertGreater(max(c.linear.x for c in self.cmds), 0.0)
        # Odometry stops: zero velocity and the reason in the status.
        until(lambda: self.cmds[-1].linear.x == 0.0 and self.status[-1] in ("stale_odometry", "stale_costmap"))
        self.assertEqual(self.cmds[-1].linear.x, 0.0)
        self.assertIn(self.status[-1], ("stale_odometry", "stale_costmap"))

    def test_reconfigure(self):
        """dynamic_reconfigure: a lower max_speed set at run time limits the next commands."""
        from dynamic_reconfigure.client import Client

        client = Client("planner", timeout=10)
        before = client.get_configuration(timeout=5)
        self.assertAlmostEqual(before["max_speed"], 1.0)  # config/spot.yaml
        self.assertAlmostEqual(before["terrain_weight"], 400.0)  # config/spot.yaml
        g = PoseStamped()
        g.header.frame_id = "odom"
        g.pose.position.x = 5.0
        g.pose.orientation.w = 1.0

        def drive(enough):  # the robot moves at 0.5 m/s, 5 m from the goal: the planner would keep accelerating
            self.goal.publish(g)
            del self.cmds[:]
            forward = lambda: [c.linear.x for c in self.cmds if c.linear.x > 0]  # noqa: E731
            self.drive_inputs(10.0, stop=lambda: enough(forward()), speed=0.5, at_least=2.0)
            return forward()

        moving = drive(lambda m: m and max(m) > 0.5)
        self.assertTrue(moving and max(moving) > 0.5, moving[-5:])
        after = client.update_configuration({"max_speed": 0.2, "alpha": 0.7})
        self.assertAlmostEqual(after["max_speed"], 0.2)
        self.assertAlmostEqual(after["alpha"], 0.7)
        time.sleep(0.2)
        moving = drive(lambda m: len(m) >= 10)
        self.assertTrue(moving, "no motion command after the reconfigure")
        self.assertLessEqual(max(moving[3:]), 0.2 + 1e-6)  # the first few may predate the change
        client.update_configuration({"max_speed": 1.0, "alpha": 0.5})

    def test_stale_localiser(self):
        """A goal in a localiser's frame whose transform stops updating (the localiser died): the
        planner keeps driving on odometry, but warns naming the transform and its age, and
        /diagnostics turns WARN; a fresh transform clears the WARN (ipt_planner.test sets
        goal_transform_max_age 1 s). A static transform (test_pending_goal's) never ages."""
        import tf2_ros
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from geometry_msgs.msg import TransformStamped

        diags = []
        sub = rospy.Subscriber("/diagnostics", DiagnosticArray,
                               lambda m: diags.extend(s for s in m.status if "sterling planner" in s.name))
        broadcaster = tf2_ros.TransformBroadcaster()
        t = TransformStamped()
        # odom -> test_localiser, not the other way: test_pending_goal has made the static test_map
        # odom's parent, and a frame has one parent.
        t.header.frame_id, t.child_frame_id = "odom", "test_localiser"
        t.transform.rotation.w = 1.0

        def localise():
            t.header.stamp = rospy.Time.now()
            broadcaster.sendTransform(t)

        # What is sent before the planner's tf listener is connected is lost.
        until(lambda: broadcaster.pub_tf.get_num_connections() > 0, 20.0)
        for _ in range(5):
            localise()
            time.sleep(0.1)
        g = PoseStamped()
        g.header.frame_id = "test_localiser"
        g.pose.position.x = 5.0
        g.pose.orientation.w = 1.0
        del self.cmds[:]
        self.goal.publish(g)

        def warned():
            return any(m.level == Log.WARN and "test_localiser" in m.msg and "has the localiser stopped" in m.msg
                       for m in self.logs)

        def stale_diag():
            return any(d.level == DiagnosticStatus.WARN and "goal transform odom <- test_localiser" in d.message
                       for d in diags)

        self.drive_inputs(20.0, stop=lambda: warned() and stale_diag(), at_least=1.5)
        self.assertTrue(warned(), "no warning naming the goal's stale transform")
        self.assertTrue(stale_diag(), [d.message for d in diags[-3:]])
        age = [float(v.value) for d in diags for v in d.values if v.key == "goal transform age [s]"]
        self.assertTrue(age and max(age) > 1.0, age)
        n = len(self.cmds)
        self.drive_inputs(3.0, stop=lambda: any(c.linear.x > 0 for c in self.cmds[n:]), at_least=0.5)
        self.assertTrue(any(c.linear.x > 0 for c in self.cmds[n:]), "stopped: the warning must not stop the robot")
        # The localiser comes back: fresh transforms at 10 Hz, and /diagnostics drops the WARN.
        n = len(diags)
        deadline = time.time() + 20.0
        fresh = lambda: any("goal transform" not in d.message and any(  # noqa: E731
            v.key == "goal transform age [s]" and float(v.value) < 1.0 for v in d.values) for d in diags[n:])
        while time.time() < deadline and not fresh():
            localise()
            self.drive_inputs(0.1)
        self.assertTrue(fresh(), [d.message for d in diags[n:][-3:]])
        sub.unregister()


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_ipt_planner", TestIptPlanner)
