#!/usr/bin/python3
"""rostest for sterling/BevNodelet and sterling/CostmapNodelet (launched by bev_costmap.test)."""
import os
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import CameraInfo, CompressedImage, Image
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from rostest_helpers import error_logged, until
from sterling.msg import Bev
from sterling.robot import load_robot
from sterling.sim.camera import CameraSim
from sterling.sim.rosio import MessageFactory
from sterling.sim.world import World


def export_random_model(path):
    """A valid (untrained) model in the exported contract, as `python3 -m sterling export` writes it."""
    import torch

    from sterling.export import export_model
    from sterling.models import UtilityHead, VisualEncoder

    torch.manual_seed(0)
    samples = np.random.default_rng(0).integers(0, 255, (4, 64, 64, 3), dtype=np.uint8)
    visual = VisualEncoder().eval()
    # Two feature clusters, as a STERLING export carries them: the features of a dark and a bright patch.
    with torch.no_grad():
        centers = visual(torch.stack([torch.full((3, 64, 64), 0.2), torch.full((3, 64, 64), 0.8)]))
    export_model(visual, UtilityHead().eval(), path,
                 {"patch_px": 64, "patch_m": 0.5, "method": "rostest", "preference_order": "0>1",
                  "clusters": {"centers": centers.tolist(), "terrains": ["smooth", "rough"]}}, samples)


class TestBevCostmap(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bev_costmap")
        cls.model = rospy.get_param("~model")
        cls.remove_models()
        cls.robot = load_robot("spot")
        cls.factory = MessageFactory(cls.robot)
        world = World("test_small")
        cam = CameraSim(cls.robot, np.random.default_rng(1))
        cls.frame = cam.render(world, (1.0, 1.2, 0.0), (0.0, 0.0, 0.0), 0.0, 0.1)
        cls.logs = []
        rospy.Subscriber("/rosout", Log, cls.logs.append, queue_size=100)
        cls.bevs, cls.grids, cls.dense_grids, cls.novel_grids, cls.odom_grids = [], [], [], [], []
        cls.outputs = [rospy.Subscriber("bev/bev", Bev, cls.bevs.append, queue_size=10),
                       rospy.Subscriber("costmap", OccupancyGrid, cls.grids.append, queue_size=10),
                       rospy.Subscriber("costmap_dense", OccupancyGrid, cls.dense_grids.append, queue_size=10),
                       rospy.Subscriber("costmap_novel", OccupancyGrid, cls.novel_grids.append, queue_size=10),
                       rospy.Subscriber("costmap_odom", OccupancyGrid, cls.odom_grids.append, queue_size=10)]
        cls.pub_img = rospy.Publisher("camera/image", Image, queue_size=2)
        cls.pub_info = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2, latch=True)
        cls.pub_tf = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        cls.pub_odom_tf = rospy.Publisher("/tf", TFMessage, queue_size=10)
        cls.pub_bev = rospy.Publisher("bev/bev", Bev, queue_size=2)  # a second publisher beside the BEV nodelet
        cls.pub_tf.publish(cls.factory.static_tf(0.0))
        info = cls.factory.camera_info
        info.header.stamp = rospy.Time.now()
        cls.pub_info.publish(info)
        cls.last_stamp = rospy.Time(0)
        # Ready when every connection is up (the BEV nodelet on the camera, this node on each output):
        # a frame published before that is lost, and on a loaded machine that takes more than a second.
        until(lambda: cls.pub_img.get_num_connections() > 0 and all(s.get_num_connections() > 0 for s in cls.outputs),
              60.0)
        time.sleep(0.5)

    @classmethod
    def tearDownClass(cls):
        cls.remove_models()

    @classmethod
    def remove_models(cls):
        """The model files this test writes (stale ones of an earlier run given the same ~model too)."""
        for path in (cls.model, cls.model + ".novelty.pt", cls.model + ".nodense.pt"):
            if os.path.exists(path):
                os.remove(path)

    def image(self, encoding="bgr8", data=None, width=640, height=480):
        m = Image()
        m.header.stamp = rospy.Time.now()
        m.header.frame_id = self.robot.camera.frame
        m.height, m.width, m.encoding = height, width, encoding
        m.step = width * {"bgr8": 3, "rgb8": 3, "mono8": 1}.get(encoding, 4)
        m.data = self.frame.tobytes() if data is None else data
        return m

    def publish_frame(self, stamp=None, **kw):
        """Publishes a camera image and returns its stamp (`stamp`, or now), strictly later than the
        previous one: the BEV and each costmap carry it, so a test can pick the output of this very
        frame (on a loaded machine the output of an earlier frame may still be arriving)."""
        m = self.image(**kw)
        if stamp is not None:
            m.header.stamp = stamp
        if m.header.stamp <= self.last_stamp:
            m.header.stamp = self.last_stamp + rospy.Duration(0, 1000)
        type(self).last_stamp = m.header.stamp
        self.pub_img.publish(m)
        return m.header.stamp

    def output_of(self, what, stamp, timeout=30.0):
        """The message of `what` stamped `stamp` (the frame's own output), or None after `timeout` s."""
        deadline = time.time() + timeout
        while time.time() < deadline and not rospy.is_shutdown():
            hit = next((m for m in reversed(what) if m.header.stamp == stamp), None)
            if hit is not None:
                return hit
            time.sleep(0.05)
        return None

    def error_logged(self, *needles, timeout=20.0):
        return error_logged(self.logs, *needles, timeout=timeout)

    def python_dense_cells(self, bev):
        """The OccupancyGrid cells of a BEV message's dense costmap, computed in Python: the exported
        model's dense() through torch, assembled and quantised by the core."""
        import torch

        import sterling._core as core
        from sterling.export import load_exported

        model, meta = load_exported(self.model)
        image = np.frombuffer(bev.image.data, np.uint8).reshape(bev.image.height, bev.image.width, 3)
        valid = np.frombuffer(bev.valid.data, np.uint8).reshape(bev.valid.height, bev.valid.width)
        tiler = core.CostmapTiler(core.BevSpec(bev.resolution, bev.x_min, bev.x_max, bev.half_width),
                                  meta["patch_px"], 0.5, 16)
        with torch.no_grad():
            dense = model.dense(torch.from_numpy(tiler.whole_image(image, bev.image.encoding == "bgr8")))[0].numpy()
        return core.to_occupancy(tiler.assemble_dense(dense, meta["dense_stride_px"], valid))["data"]

    def test_pipeline(self):
        # 1. A valid image -> a BEV with the configured geometry and a plausible validity mask.
        b = self.output_of(self.bevs, self.publish_frame())
        self.assertIsNotNone(b, "no BEV for a valid image")
        self.assertEqual((b.image.width, b.image.height), (640, 640))
        self.assertEqual(b.header.frame_id, "base_link")
        self.assertEqual((b.resolution, b.x_min, b.x_max, b.half_width), (128.0, 0.0, 5.0, 2.5))
        valid = np.frombuffer(b.valid.data, np.uint8).reshape(640, 640)
        self.assertTrue(0.2 < (valid > 0).mean() < 0.95)
        self.assertEqual(valid[-1, 320], 0)  # under the robot: never seen
        self.assertEqual(valid[200, 320], 255)  # 3.4 m ahead: seen

        # 2. Invalid inputs: an error naming the topic and the problem; then a valid frame still works.
        n = len(self.bevs)
        self.pub_img.publish(self.image(encoding="32FC1", data=b"\0" * (640 * 480 * 4)))
        self.assertTrue(self.error_logged("camera/image", "32FC1"), "no error for a bad encoding")
        self.pub_img.publish(self.image(data=self.frame[:240].tobytes(), height=240))
        self.assertTrue(self.error_logged("camera/image", "camera_info says 640 x 480"), "no error for a bad size")
        self.pub_img.publish(self.image(data=b"\0" * 100))
        self.assertTrue(self.error_logged("camera/image", "shorter than"), "no error for truncated data")
        wrong = self.image()
        wrong.header.frame_id = "no_such_frame"
        self.pub_img.publish(wrong)
        time.sleep(0.5)
        self.assertIsNotNone(self.output_of(self.bevs, self.publish_frame()), "the BEV nodelet stopped after bad input")
        self.assertEqual(len(self.bevs), n + 1)

        # 3. Costmap without a model: nothing published, and the reason is logged.
        time.sleep(1.0)
        self.assertEqual(len(self.grids), 0)
        self.assertTrue(self.error_logged("CostmapNodelet", self.model), "no error naming the missing model")

        # 4. A model appears: ~reload_model loads it and costmaps flow; unseen cells are -1.
        export_random_model(self.model)
        rospy.wait_for_service("costmap/reload_model", 10)
        res = rospy.ServiceProxy("costmap/reload_model", Trigger)()
        self.assertTrue(res.success, res.message)
        g = self.output_of(self.grids, self.publish_frame())
        self.assertIsNotNone(g, "no costmap after the model loaded")
        self.assertEqual((g.info.width, g.info.height), (10, 10))
        self.assertAlmostEqual(g.info.resolution, 0.5, places=6)
        data = np.array(g.data, np.int8).reshape(10, 10)  # [y cell, x cell]
        self.assertTrue((data[:, 0] == -1).all(), "the nearest row (under the robot) must be unseen")
        seen = data[data >= 0]
        self.assertGreater(seen.size, 20)
        self.assertTrue(((seen >= 0) & (seen <= 100)).all())

        # 4b. The dense mode: 37 x 37 cells of 0.125 m starting 0.1875 m inside the BEV, each the cost
        # of the 0.5 m square centred on it, equal to the model's dense() run by Python on the BEV.
        res = rospy.ServiceProxy("costmap_dense/reload_model", Trigger)()
        self.assertTrue(res.success, res.message)
        stamp = self.publish_frame()
        d = self.output_of(self.dense_grids, stamp)
        self.assertIsNotNone(d, "no dense costmap")
        bev = self.output_of(self.bevs, stamp)
        self.assertIsNotNone(bev)
        self.assertEqual((d.info.width, d.info.height), (37, 37))
        self.assertAlmostEqual(d.info.resolution, 0.125, places=6)
        self.assertAlmostEqual(d.info.origin.position.x, 0.1875, places=6)
        self.assertAlmostEqual(d.info.origin.position.y, -2.3125, places=6)
        mine, theirs = np.array(self.python_dense_cells(bev), int), np.array(d.data, int)
        np.testing.assert_array_equal(mine < 0, theirs < 0)  # the same squares unseen
        self.assertGreater((theirs >= 0).sum(), 300)
        # libtorch and torch may round a cost at x.5 % differently: one step of 0-100 at most.
        self.assertLessEqual(np.abs(mine - theirs).max(), 1)

        # 4b'. A model exported before the dense mode existed (no dense_stride_px): the dense nodelet says
        # so and falls back to tiling (0.5 m cells) instead of publishing nothing.
        import json

        import torch

        old_model = self.model + ".nodense.pt"
        extra = {"metadata.json": ""}
        m = torch.jit.load(self.model, _extra_files=extra)
        meta = json.loads(extra["metadata.json"])
        del meta["dense_stride_px"]
        torch.jit.save(m, old_model, _extra_files={"metadata.json": json.dumps(meta)})
        rospy.set_param("costmap_dense/model", old_model)
        res = rospy.ServiceProxy("costmap_dense/reload_model", Trigger)()
        self.assertTrue(res.success, res.message)
        fallback = self.output_of(self.dense_grids, self.publish_frame())
        self.assertIsNotNone(fallback, "no costmap from the fallback")
        self.assertAlmostEqual(fallback.info.resolution, 0.5, places=6)
        self.assertTrue(self.error_logged("stride_px 16", "no dense mode", "tiling"), "no error about the fallback")

        # 4c. Preferences changed at runtime (no retraining): a refused order changes nothing; an order
        # of the model's clusters makes every seen cell its nearest cluster's tier cost (0 or 100 with
        # two tiers), the reverse order the reverse costs; "" gives the model's own costs back.
        from sterling.srv import SetPreferenceOrder

        set_order = rospy.ServiceProxy("costmap/set_preference_order", SetPreferenceOrder)
        own = np.array(g.data, int)

        def next_grid():
            grid = self.output_of(self.grids, self.publish_frame())
            self.assertIsNotNone(grid, "no costmap after a preference change")
            return np.array(grid.data, int)

        res = set_order("mud>sand")
        self.assertFalse(res.success)
        self.assertIn("names no cluster of this model", res.message)
        res = set_order("rough>smooth")
        self.assertTrue(res.success, res.message)
        self.assertEqual(res.clusters, "1>0")
        a = next_grid()
        self.assertTrue(set(a[a >= 0].tolist()) <= {0, 100}, set(a.tolist()))
        res = set_order("0>1")
        self.assertTrue(res.success, res.message)
        b = next_grid()
        np.testing.assert_array_equal(b[b >= 0], 100 - a[a >= 0])
        self.assertTrue(set_order("").success)
        np.testing.assert_array_equal(next_grid(), own)

        # 4d. Novelty (~costmap/novelty true, novel_cost 0.77): the same model with a bank holding the
        # features of this very BEV's squares in its left half (y > 0) and a tiny threshold, so those
        # cells keep the model's own cost and the right half's cost 77.
        import sterling._core as core
        from sterling.export import export_model, load_exported

        bev = self.output_of(self.bevs, self.publish_frame())
        self.assertIsNotNone(bev)
        model, meta = load_exported(self.model)
        image = np.frombuffer(bev.image.data, np.uint8).reshape(bev.image.height, bev.image.width, 3)
        valid = np.frombuffer(bev.valid.data, np.uint8).reshape(bev.valid.height, bev.valid.width)
        tiler = core.CostmapTiler(core.BevSpec(bev.resolution, bev.x_min, bev.x_max, bev.half_width), 64, 0.5, 0)
        chw, cells = tiler.tile(image, valid, bev.image.encoding == "bgr8")
        left = np.array([tiler.assemble([], []).cell_centre(c // tiler.cols, c % tiler.cols)[1] > 0 for c in cells])
        with torch.no_grad():
            bank = model.embed(torch.from_numpy(chw[left])).numpy()
        torch.manual_seed(0)
        samples = np.random.default_rng(0).integers(0, 255, (4, 64, 64, 3), dtype=np.uint8)
        from sterling.models import UtilityHead, VisualEncoder

        visual = VisualEncoder().eval()  # the same seed-0 weights as export_random_model's
        export_model(visual, UtilityHead().eval(), self.model + ".novelty.pt",
                     dict(meta, novelty={"k": 1, "threshold": 1e-3, "quantile": 0.99}), samples, novelty_bank=bank)
        res = rospy.ServiceProxy("costmap_novel/reload_model", Trigger)()
        self.assertTrue(res.success, res.message)
        stamp = self.publish_frame()
        nov, plain = self.output_of(self.novel_grids, stamp), self.output_of(self.grids, stamp)
        self.assertIsNotNone(nov, "no costmap with novelty on")
        self.assertIsNotNone(plain)
        a, b = np.array(nov.data, int).reshape(10, 10), np.array(plain.data, int).reshape(10, 10)
        np.testing.assert_array_equal(a < 0, b < 0)
        # grid rows are BEV y from the right edge: rows 5-9 are y > 0 (left)
        self.assertTrue((a[5:][a[5:] >= 0] == b[5:][b[5:] >= 0]).all(), (a, b))
        self.assertTrue((a[:5][a[:5] >= 0] == 77).all(), a)
        self.assertGreater((a[:5] >= 0).sum(), 5)

        # 4e. ~costmap/frame odom: without odom <- base_link at the BEV's stamp the grid is refused
        # (no wait, no guess); with it, the same cells with the origin moved by that transform; a BEV
        # stamped 0 is refused although a lookup at 0 ("the newest") would succeed by now.
        res = rospy.ServiceProxy("costmap_odom/reload_model", Trigger)()
        self.assertTrue(res.success, res.message)
        stamp = self.publish_frame()
        self.assertIsNotNone(self.output_of(self.grids, stamp))
        self.assertTrue(self.error_logged("CostmapNodelet", "no transform odom <- base_link"),
                        "no error for a costmap without its tf")
        self.assertFalse([m for m in self.odom_grids if m.header.stamp == stamp], "a costmap placed without tf")

        def odom_tf(t):
            tf = TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = t, "odom", "base_link"
            tf.transform.translation.x, tf.transform.translation.y = 3.0, 4.0
            tf.transform.rotation.z = tf.transform.rotation.w = np.sqrt(0.5)  # yaw 90 deg
            return tf

        until(lambda: self.pub_odom_tf.get_num_connections() > 0, 10.0)
        stamp = max(rospy.Time.now(), self.last_stamp) + rospy.Duration(0.2)
        self.pub_odom_tf.publish(TFMessage([odom_tf(stamp - rospy.Duration(0.1)), odom_tf(stamp + rospy.Duration(0.1))]))
        time.sleep(0.5)  # the tf reaches the nodelet's buffer before the frame does
        self.assertEqual(self.publish_frame(stamp), stamp)
        placed, base = self.output_of(self.odom_grids, stamp), self.output_of(self.grids, stamp)
        self.assertIsNotNone(placed, "no costmap in odom with the tf there")
        self.assertIsNotNone(base)
        self.assertEqual(placed.header.frame_id, "odom")
        o, ob = placed.info.origin, base.info.origin
        self.assertAlmostEqual(o.position.x, 3.0 - ob.position.y, places=5)
        self.assertAlmostEqual(o.position.y, 4.0 + ob.position.x, places=5)
        self.assertAlmostEqual(o.orientation.z, np.sqrt(0.5), places=5)
        self.assertAlmostEqual(o.orientation.w, np.sqrt(0.5), places=5)
        np.testing.assert_array_equal(np.array(placed.data), np.array(base.data))

        zero = self.output_of(self.bevs, stamp)
        self.assertIsNotNone(zero)
        zero.header.stamp = rospy.Time(0)
        n_odom = len(self.odom_grids)
        until(lambda: self.pub_bev.get_num_connections() > 0, 10.0)
        self.pub_bev.publish(zero)
        self.assertTrue(self.error_logged("CostmapNodelet", "stamped 0 cannot be placed in odom"),
                        "no error for a BEV stamped 0")
        self.assertIsNotNone(self.output_of(self.grids, rospy.Time(0)), "the base_link costmap of that BEV is placed")
        self.assertFalse([m for m in self.odom_grids[n_odom:] if m.header.stamp.is_zero()], "a costmap placed at stamp 0")

        # 4f. A mono8 camera: its grey goes into all three channels of a bgr8 BEV, as `extract` trains on
        # it, and the costmap nodelet costs it (it needs a colour BEV; a mono8 BEV was refused).
        grey = cv2.cvtColor(self.frame, cv2.COLOR_BGR2GRAY)
        b = self.output_of(self.bevs, self.publish_frame(encoding="mono8", data=grey.tobytes()))
        self.assertIsNotNone(b, "no BEV for a mono8 image")
        self.assertEqual(b.image.encoding, "bgr8")
        px = np.frombuffer(b.image.data, np.uint8).reshape(640, 640, 3)
        self.assertTrue((px[..., 0] == px[..., 1]).all() and (px[..., 1] == px[..., 2]).all())
        self.assertGreater(px.max(), 0)
        self.assertIsNotNone(self.output_of(self.grids, b.header.stamp), "no costmap of a mono8 camera's BEV")

        # 5. A broken model file: the reload is refused, naming the file, and the model in use goes on
        # publishing (a half-copied file must not take the robot's costmap away).
        with open(self.model, "wb") as f:
            f.write(b"broken")
        res = rospy.ServiceProxy("costmap/reload_model", Trigger)()
        self.assertFalse(res.success)
        self.assertIn(self.model, res.message)
        self.assertIn("the model in use stays: " + self.model, res.message)
        self.assertIsNotNone(self.output_of(self.grids, self.publish_frame()), "no costmap after a refused reload")

        # 6. Errors are throttled per nodelet instance: one bad BEV reaches the four costmap nodelets
        # of this manager and each says so (NODELET_ERROR_THROTTLE's timer is per call site, shared
        # by every instance in the process: one of them spoke, three were silenced for 5 s).
        bad = self.output_of(self.bevs, self.publish_frame())
        self.assertIsNotNone(bad)
        bad.image.encoding = "16UC3"
        t0 = rospy.Time.now()
        self.pub_bev.publish(bad)
        said = lambda: [m for m in self.logs if m.level >= Log.ERROR and "'16UC3'" in m.msg and m.header.stamp >= t0]
        until(lambda: len(said()) >= 4, 20.0)
        self.assertEqual(len(said()), 4, [m.msg for m in said()])


if __name__ == "__main__":
    rostest.rosrun("sterling", "test_bev_costmap", TestBevCostmap)
