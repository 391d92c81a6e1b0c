#!/usr/bin/python3
"""rostest: in-manager subscribers receive the published object itself (zero_copy.test)."""
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from sterling.robot import load_robot
from sterling.sim.rosio import MessageFactory


class TestZeroCopy(unittest.TestCase):
    def test_same_object(self):
        rospy.init_node("test_zero_copy")
        results = []
        rospy.Subscriber("probe/result", String, lambda m: results.append(m.data), queue_size=10)
        factory = MessageFactory(load_robot("spot"))
        tf = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        tf.publish(factory.static_tf(0.0))
        info = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=1, latch=True)
        info.publish(factory.camera_info)
        img = rospy.Publisher("camera/image", Image, queue_size=2)
        time.sleep(1.0)
        deadline = time.time() + 30
        while time.time() < deadline:
            m = Image()
            m.header.stamp = rospy.Time.now()
            m.header.frame_id = "camera_optical"
            m.height, m.width, m.encoding, m.step = 480, 640, "bgr8", 640 * 3
            m.data = bytes(640 * 480 * 3)
            img.publish(m)
            time.sleep(0.2)
            if results:
                kv = dict(x.split("=") for x in results[-1].split())
                if int(kv["checked"]) >= 3 and kv["self_same"] != "-1":
                    break
        self.assertTrue(results, "no report from the probe")
        kv = dict(x.split("=") for x in results[-1].split())
        self.assertGreaterEqual(int(kv["checked"]), 3, results[-1])
        self.assertEqual(kv["same"], kv["checked"], "a subscriber in the manager got a copy: " + results[-1])
        self.assertEqual(kv["self_same"], "1", results[-1])


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_zero_copy", TestZeroCopy)
