#!/usr/bin/python3
"""rostest (planner_params.test): every field of core::NavigatorParams set in the parameter server
reaches the PlannerNodelet (its latched planner/parameters reports the value in use), and a misspelt
key is refused at start-up instead of being silently ignored."""
import time
import unittest

import rospy
import rostest
import yaml
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

import sterling._core as core
from rostest_helpers import error_logged


class TestPlannerParams(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planner_params")
        cls.logs, cls.reported = [], []
        rospy.Subscriber("/rosout", Log, cls.logs.append, queue_size=200)
        rospy.Subscriber("planner/parameters", String, lambda m: cls.reported.append(m.data), queue_size=5)

    def test_every_field_reaches_the_nodelet(self):
        deadline = time.time() + 30.0
        while not self.reported and time.time() < deadline:
            time.sleep(0.1)
        self.assertTrue(self.reported, "no planner/parameters from the nodelet")
        got = yaml.safe_load(self.reported[-1])
        wanted = rospy.get_param("/planner/planner")
        defaults = core.NavigatorParams().to_dict()
        fields = core.NavigatorParams.fields()
        self.assertEqual(set(got), set(fields))
        for name in fields:
            self.assertIn(name, wanted, f"{name} is not set by planner_params_nondefault.yaml")
            self.assertNotEqual(wanted[name], defaults[name], f"{name}: the test value must differ from the default")
            self.assertAlmostEqual(float(got[name]), float(wanted[name]), places=9, msg=name)

    def test_a_misspelt_key_is_refused(self):
        self.assertTrue(error_logged(self.logs, "unknown parameter", "max_sped", timeout=30.0))


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_planner_params", TestPlannerParams)
