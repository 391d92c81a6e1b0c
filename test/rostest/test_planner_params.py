#!/usr/bin/python3
"""rostest (planner_params.test): every field of core::NavigatorParams set in the parameter server
reaches the PlannerNodelet (its latched planner/parameters reports the value in use), a misspelt
key is refused at start-up instead of being silently ignored, reconfiguring one field leaves the
others as loaded, and bad parameters of every nodelet are refused by name while the manager keeps
serving."""
import os
import time
import unittest

import rosgraph
import rosparam
import rospkg
import rospy
import rostest
import yaml
from nodelet.srv import NodeletLoad, NodeletUnload
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

import sterling._core as core
from rostest_helpers import error_logged, until


class TestPlannerParams(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planner_params")
        cls.logs, cls.reported = [], []
        cls.rosout = rospy.Subscriber("/rosout", Log, cls.logs.append, queue_size=200)
        rospy.Subscriber("planner/parameters", String, lambda m: cls.reported.append(m.data), queue_size=5)

    def test_every_field_reaches_the_nodelet(self):
        deadline = time.time() + 30.0
        while not self.reported and time.time() < deadline:
            time.sleep(0.1)
        self.assertTrue(self.reported, "no planner/parameters from the nodelet")
        got = yaml.safe_load(self.reported[0])  # as loaded (another test reconfigures alpha later)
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

    # (nodelet, parameter overrides on top of config/spot.yaml, what the refusal must say; {n} is the
    # nodelet's name)
    BAD = [
        ("BevNodelet", {"bev/resolution": "abc"}, ["{n}/bev/resolution must be a number, got a string"]),
        ("BevNodelet", {"bev/reslution": 64.0}, ["unknown parameter {n}/bev/reslution"]),
        ("BevNodelet", {"diagnostic_period": 1.0e10}, ["{n}/diagnostic_period = 1e+10 is outside"]),
        ("BevNodelet", {"bev/resolution": 1000.0, "bev/x_max": 16.38, "bev/half_width": 8.19}, ["16380 x 16380 px", "px in all"]),
        ("BevNodelet", {"base_frame": 5}, ["{n}/base_frame must be a string, got an integer"]),
        ("IptNodelet", {"ipt/joints": "a b c"}, ["{n}/ipt/joints must list 12 joint names, got a string"]),
        ("IptNodelet", {"ipt/streams/imu/topic": ""}, ["{n}/ipt/streams/imu/topic is missing or empty"]),
        ("IptNodelet", {"ipt/window": "4.0"}, ["{n}/ipt/window must be a number, got a string"]),
        ("IptNodelet", {"ipt/streams/imu/bins": 100.4}, ["{n}/ipt/streams/imu/bins must be an integer, got a number"]),
        ("CostmapNodelet", {"costmap/stride_px": 15.6}, ["{n}/costmap/stride_px must be an integer, got a number"]),
        ("CostmapNodelet", {"model": 7}, ["{n}/model must be a string, got an integer"]),
        ("CostmapNodelet", {"costmap/thread": 2}, ["unknown parameter {n}/costmap/thread"]),
        ("PlannerNodelet", {"planner/dt": 1.0e-6}, ["dt must be in [0.01, 1] s", "under {n}/planner"]),
        ("PlannerNodelet", {"planner/distance_weight": 1.0e300}, ["distance_weight must be in [-1000, 1000]", "under {n}/planner"]),
        ("PlannerNodelet", {"planner": [1, 2]}, ["{n}/planner must be a mapping, got a list"]),
        ("PlannerNodelet", {"tf_tolerance": "0.1"}, ["{n}/tf_tolerance must be a number, got a string"]),
    ]

    def test_bad_parameters_are_refused_by_name_and_the_manager_keeps_serving(self):
        """Each nodelet is loaded into the running manager by this test (once its /rosout connection
        is up, so that no refusal is missed); each must log an error naming the parameter, and the
        manager must still hold the planner loaded at start afterwards."""
        from nodelet.srv import NodeletList

        deadline = time.time() + 30.0
        while time.time() < deadline:  # connected to every /rosout publisher, the manager included
            pubs = [n for t, ns in rosgraph.Master("/t").getSystemState()[0] if t == "/rosout" for n in ns]
            if "/manager" in pubs and self.rosout.get_num_connections() >= len(pubs):
                break
            time.sleep(0.1)
        else:
            self.fail(f"/rosout: connected to {self.rosout.get_num_connections()} of its publishers {pubs}")
        spot = yaml.safe_load(open(os.path.join(rospkg.RosPack().get_path("sterling"), "config", "spot.yaml")))
        load = rospy.ServiceProxy("/manager/load_nodelet", NodeletLoad)
        unload = rospy.ServiceProxy("/manager/unload_nodelet", NodeletUnload)
        load.wait_for_service(30.0)
        for k, (kind, overrides, needles) in enumerate(self.BAD):
            name = f"/bad{k}"
            rosparam.upload_params(name, spot)
            for key, value in overrides.items():
                rospy.set_param(f"{name}/{key}", value)
            self.assertTrue(load(name, f"sterling/{kind}", [], [], [], "").success, f"{kind} {overrides}: load failed")
            wanted = [n.format(n=name) for n in needles]
            self.assertTrue(error_logged(self.logs, *wanted, timeout=20.0), f"{kind} with {overrides}: no error {wanted}")
            unload(name)
        listed = rospy.ServiceProxy("/manager/list", NodeletList)()
        self.assertIn("/planner", listed.nodelets)

    def test_the_logger_services_leave_the_manager_running(self):
        """rqt_logger_level's calls: ~get_loggers, then ~set_logger_level and ~get_loggers again. With
        Debian's rosconsole the first call freed log4cxx's repository and the second segfaulted the
        manager; the nodelets replace ~get_loggers (ros_glue::installSafeGetLoggers)."""
        from nodelet.srv import NodeletList
        from roscpp.srv import GetLoggers, SetLoggerLevel

        get = rospy.ServiceProxy("/manager/get_loggers", GetLoggers)
        get.wait_for_service(30.0)
        names = {l.name: l.level for l in get().loggers}
        self.assertIn("ros", names)
        rospy.ServiceProxy("/manager/set_logger_level", SetLoggerLevel)("ros.nodelet", "debug")
        self.assertEqual({l.name: l.level for l in get().loggers}.get("ros.nodelet"), "debug")
        rospy.ServiceProxy("/manager/set_logger_level", SetLoggerLevel)("ros.nodelet", "info")
        self.assertIn("/planner", rospy.ServiceProxy("/manager/list", NodeletList)().nodelets)

    def test_reconfiguring_one_field_leaves_the_others_as_loaded(self):
        """max_speed 4.0 and distance_weight 30 (valid for the core) are outside the old cfg ranges
        (3, 20): setting alpha alone clamped them without a word."""
        import dynamic_reconfigure.client

        deadline = time.time() + 30.0
        while not self.reported and time.time() < deadline:
            time.sleep(0.1)
        client = dynamic_reconfigure.client.Client("/planner", timeout=30.0)
        n = len(self.reported)
        wanted = rospy.get_param("/planner/planner")
        try:
            client.update_configuration({"alpha": 0.3})
            self.assertTrue(until(lambda: len(self.reported) > n and yaml.safe_load(self.reported[-1])["alpha"] == 0.3,
                                  20.0), f"alpha not reconfigured: {self.reported[-1:]}")
            got = yaml.safe_load(self.reported[-1])
            for name in ("max_speed", "distance_weight", "terrain_weight", "gamma", "max_accel"):
                self.assertAlmostEqual(float(got[name]), float(wanted[name]), places=9, msg=name)
            # The parameter server's ~planner/alpha says the value in use (it kept the YAML's before).
            self.assertTrue(until(lambda: rospy.get_param("/planner/planner/alpha") == 0.3, 20.0),
                            f"~planner/alpha is {rospy.get_param('/planner/planner/alpha')} after the reconfigure to 0.3")
            self.assertAlmostEqual(float(rospy.get_param("/planner/planner/max_speed")), float(wanted["max_speed"]), places=9)
        finally:
            client.update_configuration({"alpha": wanted["alpha"]})


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_planner_params", TestPlannerParams)
