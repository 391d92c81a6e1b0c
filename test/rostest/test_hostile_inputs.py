#!/usr/bin/python3
"""rostest: the hostile-input catalogue (hostile_inputs.test).

The whole pipeline runs in one manager (sterling.launch: BEV on the compressed camera, IPT, costmap,
planner, plus a second BevNodelet on the raw camera). This node is the robot: it publishes /clock
(use_sim_time) and synthetic valid streams at their real rates (IMU 200 Hz, legs and feet 25 Hz,
odometry and /tf 50 Hz, camera + camera_info 10 Hz, raw camera 4 Hz, scan 10 Hz), with a goal 1 km
ahead and a treadmill odometry (the pose stays put, the measured speed is the last command), so the
planner keeps driving. Each hostile-input class is one table entry (name, topic, expected error,
run function) run by one generic checker:

  1. the class's run function publishes its bad input (and asserts what is specific to it);
  2. an error (WARN for the time jump) from the manager on /rosout contains the class's needles
     (the topic, or the model file / parameter, and the problem);
  3. the manager is alive: same pid, still registered with the master;
  4. valid outputs resume: fresh costmaps with seen cells, IPT features with every stream present,
     raw BEV images, cmd_vel driving, status `driving`;
  5. throughout, every cmd_vel is finite, 0 <= linear <= planner/max_speed, |angular| <=
     max_yaw_rate, and zero whenever the valid odometry (or camera) published by this node is older
     than odom_timeout (costmap_timeout) + 0.5 s of ROS time.

Errors are throttled per call site (5 s of ROS time, or 5 s of wall time per topic and fault), so
the runner takes the next class whose throttle keys have been idle for 5.5 s on both clocks. No
assertion is on a wall-clock rate: message counts are taken over ROS (simulated) time; wall-clock
timeouts only bound the waits.

    /usr/bin/python3 test_hostile_inputs.py --list     prints the catalogue as a Markdown table
"""
import math
import os
import sys
import tempfile
import threading
import time
import unittest
import xmlrpc.client

import numpy as np

MANAGER = "/sterling_manager"
CAM, RAW, INFO, BEV = "/camera/image_raw/compressed", "/camera/image_raw", "/camera/camera_info", "/bev/bev"
IMU, LEGS, FEET_T, ODOM = "/imu/data", "/joint_states", "/foot_states", "/odom"
COSTMAP, SCAN, GOAL = "/costmap", "/scan", "/move_base_simple/goal"
RECONF, RELOAD = "/planner/set_parameters", "/costmap/reload_model"
T0 = 1000.0  # s, simulated time at start
SLACK = 0.5  # s of ROS time allowed for delivery before "stale" is enforced on cmd_vel
THROTTLE = 5.5  # s, idle time on both clocks before a throttle key is reused
KINDS = ("imu", "legs", "feet", "odom", "tf", "camera", "info", "raw", "scan")
OVERFLOW = 1431655766  # * 3 channels = 2 mod 2^32: the row size wraps to 2 bytes

CLASSES = []


def hostile(topic, needles=None, key=None, level="error", resume=True):
    """Registers a class. needles: substrings the /rosout message must hold (None: no error is
    expected, the input is valid or the fault is not observable by the nodelet); "model:NAME" is
    replaced by that fixture model's path. key: the throttled call site(s) it hits."""

    def deco(fn):
        keys = () if key is None else (key,) if isinstance(key, str) else tuple(key)
        CLASSES.append(dict(name=fn.__name__[2:], topic=topic, needles=needles, keys=keys, level=level, fn=fn,
                            resume=resume, doc=(fn.__doc__ or "").strip()))
        return fn

    return deco


# --------------------------------------------------------------------------------------------
# The catalogue. Each function runs with `self` = the test case; helpers are defined below.


@hostile(RAW, ("/camera/image_raw", "bgr8 image refused", "1431655766 x 1 px"), "bev.image.layout")
def c_raw_bgr8_width_overflow(self):
    """bgr8 Image{width 1431655766, height 1, step 2, 2 bytes}: width*3 wraps to 2 in 32 bits (it killed the manager)."""
    self.pub(RAW, self.raw_image(OVERFLOW, 1, 2, b"\0\0", "bgr8"))


@hostile(ODOM, ("/odom", "not plausible"), "planner./odom.invalid")
def c_odom_speed_1e9(self):
    """Odometry reporting 1e9 m/s for 1 s: refused; cmd_vel stays <= max_speed (zero while no valid odometry)."""
    self.override("odom", lambda m, t: self.set_speed(m, 1e9), 1.0, fresh=False)
    self.wait_sim(1.0)


@hostile(CAM, (CAM, "JPEG data is truncated"), "bev.compressed.refused")
def c_jpeg_truncated(self):
    """The first half of a valid JPEG frame on the compressed topic."""
    self.pub(CAM, self.compressed(self.jpeg[: len(self.jpeg) // 2]))


@hostile(IMU, (IMU, "rejected"), "ipt./imu/data.rejected")
def c_imu_nan(self):
    """One IMU sample with a NaN angular velocity."""
    self.pub(IMU, self.imu_msg(self.S.t, wy=float("nan")))


@hostile(BEV, (BEV, "do not match the geometry"), "costmap.bev.dims")
def c_bev_width_overflow(self):
    """The 1431655766 x 1 px, 2-byte image and mask inside a sterling/Bev on bev/bev (costmap nodelet)."""
    b = self.bev()
    b.image = self.raw_image(OVERFLOW, 1, 2, b"\0\0", "bgr8")
    b.valid = self.raw_image(OVERFLOW, 1, 2, b"\0\0", "mono8")
    self.pub(BEV, b)


@hostile(COSTMAP, (COSTMAP, "more than max_costmap_cells"), "planner./costmap.too_large")
def c_costmap_3000x3000(self):
    """A 3000 x 3000 OccupancyGrid (9 M cells) on costmap: refused (planner/max_costmap_cells)."""
    self.pub(COSTMAP, self.grid(3000, 3000))


@hostile(LEGS, (LEGS, "12 names but 12 positions, 11 velocities and 12 efforts"), "ipt.legs.sizes")
def c_legs_length_mismatch(self):
    """JointState with 12 names but 11 velocities."""
    m = self.legs_msg(self.S.t)
    m.velocity = m.velocity[:11]
    self.pub(LEGS, m)


@hostile(SCAN, (SCAN, "no transform base_link <- no_such_laser"), "planner.scan.tf")
def c_scan_unknown_frame(self):
    """Scans in a frame with no tf for 3 s: refused without waiting for tf; cmd_vel keeps its count and comes
    every control period, not in bursts (both counted over ROS time)."""
    self.override("scan", lambda m, t: self.set_frame(m, "no_such_laser"), 3.0)
    t0 = self.S.t
    self.wait_sim(3.0)
    got = self.cmds_between(t0 + 0.5, t0 + 3.0)
    n = len(got)
    expected = 2.5 / self.dt
    gaps = np.diff([r for r, _, _ in got])
    late = int((gaps >= 1.8 * self.dt).sum())
    self.note(f"{n} cmd_vel in 2.5 s of ROS time (nominal {expected:.0f}), {late} gaps of >= {1.8 * self.dt:.2f} s")
    # Counts over ROS time only: the messages, and the gaps of nearly two control periods between them (a
    # callback waiting for tf holds the planner's queue; its timer's commands then come late, in bursts).
    self.assertGreaterEqual(n, 0.8 * expected, f"cmd_vel slowed down: {n} messages in 2.5 s of ROS time")
    self.assertLessEqual(late, 0.2 * expected, f"cmd_vel came in bursts: {late} gaps of >= {1.8 * self.dt:.2f} s "
                                               f"of ROS time between {n} messages")


@hostile(RELOAD, ("model:missing", "cannot load the TorchScript model"))
def c_reload_missing_file(self):
    """~reload_model with ~model naming a file that does not exist: refused, the model in use goes on publishing."""
    self.reload_refused("missing", "cannot load the TorchScript model")


@hostile(CAM, (CAM, "12000 x 12000 px is larger than ~max_image_pixels"), "bev.compressed.big")
def c_jpeg_header_12000(self):
    """A ~60 kB JPEG whose frame header claims 12000 x 12000 px: refused before decoding."""
    self.pub(CAM, self.compressed(self.jpeg_12000))


@hostile(ODOM, ("/odom", "quaternion has norm 0"), "planner./odom.invalid")
def c_odom_zero_quaternion(self):
    """Odometry with the zero quaternion (an unset orientation)."""
    self.pub(ODOM, self.odom_msg(self.S.t, q=(0.0, 0.0, 0.0, 0.0)))


@hostile(RAW, ("/camera/image_raw", "rgba8 image refused", "1431655766 x 1 px"), "bev.image.layout")
def c_raw_rgba8_width_overflow(self):
    """rgba8 Image{width 1431655766, height 1, step 2, 2 bytes}."""
    self.pub(RAW, self.raw_image(OVERFLOW, 1, 2, b"\0\0", "rgba8"))


@hostile(RAW, ("/camera/image_raw", "rgba8 image refused", "1073741825 x 1 px"), "bev.image.layout")
def c_raw_rgba8_width_wraps(self):
    """rgba8 Image{width 1073741825, height 1, step 4, 4 bytes}: width*4 wraps to 4 in 32 bits."""
    self.pub(RAW, self.raw_image(1073741825, 1, 4, b"\0" * 4, "rgba8"))


@hostile(IMU, (IMU, "ahead of the clock"), "ipt./imu/data.future")
def c_imu_future_20s(self):
    """One IMU sample stamped 20 s ahead: refused; the IPT stream keeps publishing valid spectra (5 complete
    IPT messages within 3 s of ROS time; the future sample used to evict every real one for 20 s)."""
    t, n = self.S.t, len(self.ipt)
    self.pub(IMU, self.imu_msg(t + 20.0))
    complete = lambda: sum(1 for r, ok in self.ipt[n:] if ok and r > t + 0.3)  # noqa: E731
    self.wait_until(lambda: complete() >= 5 or self.S.t > t + 3.0, 30.0)
    self.assertGreaterEqual(complete(), 5, "the IPT stream stopped publishing complete spectra")


@hostile(COSTMAP, (COSTMAP, "ahead of the clock"), "planner./costmap.future")
def c_costmap_future_1h_then_camera_stops(self):
    """One costmap (in odom, so no tf can refuse it) stamped 1 h ahead after the camera stopped: it must not
    count as fresh; the robot stops within costmap_timeout of the last camera frame."""
    self.stop_stream_and_expect_stop("camera", self.costmap_timeout, "stale_costmap",
                                     last=lambda: self.pub(COSTMAP, self.grid(stamp=self.S.t + 3600.0, frame="odom")))


@hostile(RELOAD, ("model:over", "not finite or outside [0, 1]"), "costmap.invalid_costs")
def c_model_costs_over(self):
    """A model that passes the probe but returns costs 1.5-6: error, those cells are -1 (never a wrapped int8)."""
    self.bad_cost_model("over")


@hostile(FEET_T, (FEET_T, "expected 4 feet"), "ipt.feet.count")
def c_feet_wrong_count(self):
    """FootStates with 3 foot positions."""
    m = self.feet_msg(self.S.t)
    m.position = m.position[:3]
    self.pub(FEET_T, m)


@hostile(ODOM, ("/odom", "ahead of the clock"), "planner./odom.future")
def c_odom_future_1h_then_stops(self):
    """One Odometry stamped 1 h ahead, then odometry stops: the robot stops within odom_timeout."""
    self.stop_stream_and_expect_stop("odom", self.odom_timeout, "stale_odometry",
                                     last_msg=lambda m, t: self.set_stamp(m, t + 3600.0))


@hostile(RECONF, ("reconfigure refused", "alpha"))
def c_reconf_alpha_nan(self):
    """dynamic_reconfigure alpha: NaN: refused; the server then advertises the value in use (0.5)."""
    self.reconfigure_expect({"alpha": float("nan")}, {"alpha": 0.5})


@hostile(GOAL, (GOAL, "non-finite"), "planner.goal.nonfinite")
def c_goal_nan(self):
    """A goal with a NaN position: ignored, the robot keeps the previous goal."""
    g = self.goal_msg()
    g.pose.position.x = float("nan")
    self.pub(GOAL, g)
    self.restore_goal()


@hostile(SCAN, None)
def c_scan_wall_then_silent(self):
    """A wall 1.2 m ahead for 1 s (the robot slows down), then a silent scanner: the obstacles expire after
    obstacle_memory and the robot returns to its speed and course instead of avoiding a phantom wall."""
    def cruising():  # the treadmill robot at its steady speed, so that slowing down for the wall shows
        base = self.cmds_between(self.S.t - 0.5, self.S.t)
        return len(base) >= 5 and min(v for _, v, _ in base) > 0.9 * self.max_speed

    self.assertTrue(self.wait_until(cruising, 20.0), "not cruising at max_speed before the wall")
    moving = [(v, w) for _, v, w in self.cmds_between(self.S.t - 0.5, self.S.t)]
    k0 = float(np.median([w / v for v, w in moving]))
    v0 = float(np.median([v for v, _ in moving]))
    t0 = self.S.t
    t_end = t0 + 1.0  # the wall for 1 s, then nothing: the same override, so no empty scan comes in between
    self.override("scan", lambda m, t: self.set_ranges(m, self.wall(1.2)) if t < t_end else None, 3600.0)
    self.wait_sim(1.0)
    t_last = t_end
    try:
        during = self.cmds_between(t0 + 0.3, t_last)
        self.assertTrue(any(v < v0 - 0.1 or (v > 0 and abs(w / v - k0) > 0.3) for _, v, w in during),
                        f"the wall did not change the commands (was the scan seen?): baseline v {v0:.2f}, curvature "
                        f"{k0:.2f}; during {[(round(v, 2), round(w, 2)) for _, v, w in during][::4]}")
        deadline = t_last + self.obstacle_memory + 3.0

        def back_on_course():
            after = self.cmds_between(t_last + self.obstacle_memory, self.S.t)
            run = 0
            for _, v, w in after:
                run = run + 1 if v > 0.9 * v0 and abs(w / v - k0) < 0.2 else 0
                if run >= 5:
                    return True
            return False

        ok = self.wait_until(lambda: back_on_course() or self.S.t > deadline, 30.0) and back_on_course()
        tail = [(round(v, 2), round(w, 2)) for _, v, w in self.cmds_between(t_last + self.obstacle_memory, self.S.t)][-6:]
        self.assertTrue(ok, f"not back on course {self.obstacle_memory + 3.0:.1f} s after the scanner went silent "
                            f"(baseline v {v0:.2f}, curvature {k0:.2f}; last (v, w) {tail})")
    finally:
        self.S.overrides.pop("scan", None)


@hostile(BEV, (BEV, "the BEV has 100.000 px/m but the model"), "costmap.bev.resolution")
def c_bev_wrong_resolution(self):
    """A sterling/Bev at 100 px/m for a 128 px/m model."""
    self.pub(BEV, self.bev(resolution=100.0))


@hostile(INFO, (INFO, "unusable intrinsics"), "bev.info")
def c_info_nan_K(self):
    """CameraInfo with fx = NaN."""
    m = self.info_msg(self.S.t)
    m.K = [float("nan")] + list(m.K[1:])
    self.pub(INFO, m)


@hostile(CAM, (CAM, "neither JPEG nor PNG"), "bev.compressed.refused")
def c_jpeg_garbage(self):
    """5 kB of random bytes as a jpeg CompressedImage."""
    self.pub(CAM, self.compressed(b"\0" + os.urandom(5000)))


@hostile(RAW, ("/camera/image_raw", "unsupported image encoding '32FC1'"), "bev.image.encoding")
def c_raw_unsupported_32FC1(self):
    """A 32FC1 image on the raw camera topic."""
    self.pub(RAW, self.raw_image(640, 480, 640 * 4, b"\0" * (640 * 480 * 4), "32FC1"))


@hostile(ODOM, None)
def c_odom_speed_40(self):
    """Odometry reporting 40 m/s for 1.5 s (plausible for the core, so accepted) with max_speed raised to 2 m/s:
    the planner brakes from the measured speed and cmd_vel stays <= max_speed (it used to command 39.975 m/s;
    at 1 m/s the braking branch is not reached)."""
    try:
        type(self).limit_speed = 2.0  # read by the class-level cmd_vel monitor; raised before the planner's limit
        self.reconfigure_expect({"max_speed": 2.0}, {"max_speed": 2.0})
        self.wait_sim(0.3)
        t0 = self.S.t
        self.override("odom", lambda m, t: self.set_speed(m, 40.0), 1.5, fresh=True)
        self.wait_sim(1.5)
        during = self.cmds_between(t0 + 0.2, t0 + 1.5)
        self.assertTrue(during, "no cmd_vel while odometry said 40 m/s")
        self.note(f"max cmd_vel {max(v for _, v, _ in during):.3f} m/s while odometry said 40 m/s")
        self.assertLessEqual(max(v for _, v, _ in during), 2.0 + 1e-6)
    finally:
        self.reconfigure_expect({"max_speed": self.max_speed}, {"max_speed": self.max_speed})
        self.wait_sim(0.3)
        type(self).limit_speed = self.max_speed


@hostile(COSTMAP, (COSTMAP, "quaternion norm 0"), "planner.costmap.quaternion")
def c_costmap_zero_quaternion(self):
    """A costmap whose origin orientation is the zero quaternion."""
    self.pub(COSTMAP, self.grid(q=(0.0, 0.0, 0.0, 0.0)))


@hostile(IMU, (IMU, "older than the"), "ipt./imu/data.old")
def c_imu_zero_stamp(self):
    """One IMU sample stamped 0."""
    self.pub(IMU, self.imu_msg(0.0))


@hostile(RELOAD, ("model:corrupt", "cannot load the TorchScript model"))
def c_reload_corrupt_file(self):
    """~reload_model on 4 kB of random bytes."""
    self.reload_refused("corrupt", "cannot load the TorchScript model")


@hostile(RELOAD, ("model:nan", "not finite or outside [0, 1]"), "costmap.invalid_costs")
def c_model_costs_nan(self):
    """A model that passes the probe but returns NaN costs: error, those cells are -1."""
    self.bad_cost_model("nan")


@hostile(CAM, (CAM, "no transform base_link <- no_such_camera"), "bev.process.tf")
def c_camera_unknown_frame(self):
    """A valid JPEG in a frame with no tf (missing tf)."""
    self.pub(CAM, self.compressed(self.jpeg, frame="no_such_camera"))


@hostile(CAM, (CAM, "empty header.frame_id"), "bev.process.frame")
def c_camera_empty_frame(self):
    """A valid JPEG with an empty frame_id (tf2 would only say "invalid argument")."""
    self.pub(CAM, self.compressed(self.jpeg, frame=""))


@hostile(IMU, (IMU, "beyond +-1e+09"), "ipt./imu/data.rejected")
def c_imu_dbl_max(self):
    """IMU samples whose angular velocity is +-DBL_MAX (a driver's "unknown"): their squares overflowed the
    float32 PSD, published as a complete window of NaN and inf."""
    for k in range(4):
        self.pub(IMU, self.imu_msg(self.S.t, wx=(1.0 if k % 2 else -1.0) * sys.float_info.max))


@hostile(ODOM, ("/odom", "quaternion has norm 2"), "planner./odom.invalid")
def c_odom_nonunit_quaternion(self):
    """Odometry with a quaternion of norm 2."""
    self.pub(ODOM, self.odom_msg(self.S.t, q=(2.0, 0.0, 0.0, 0.0)))


@hostile(LEGS, (LEGS, "joint 'fl_hip_x' is missing"), "ipt.legs.joint")
def c_legs_missing_joint(self):
    """JointState without fl_hip_x (a renamed joint)."""
    m = self.legs_msg(self.S.t)
    m.name = ["fl_hip_roll"] + list(m.name[1:])
    self.pub(LEGS, m)


@hostile(COSTMAP, (COSTMAP, "50 cells for a 10 x 10 grid"), "planner./costmap.invalid")
def c_costmap_size_mismatch(self):
    """A 10 x 10 costmap with 50 cells."""
    g = self.grid()
    g.data = g.data[:50]
    self.pub(COSTMAP, g)


@hostile(RECONF, None)
def c_reconf_alpha_inf(self):
    """alpha: inf. dynamic_reconfigure's server clamps it to the cfg maximum (1) before the nodelet sees it:
    the advertised value is finite and in use."""
    try:
        self.reconfigure_expect({"alpha": float("inf")}, {"alpha": 1.0})
    finally:
        self.reconfigure_expect({"alpha": 0.5}, {"alpha": 0.5})


@hostile(RECONF, None)
def c_reconf_alpha_out_of_range(self):
    """alpha: -3: clamped by the server to the cfg minimum (0), advertised and in use."""
    try:
        self.reconfigure_expect({"alpha": -3.0}, {"alpha": 0.0})
    finally:
        self.reconfigure_expect({"alpha": 0.5}, {"alpha": 0.5})


@hostile(RECONF, ("reconfigure refused", "max_speed"))
def c_reconf_max_speed_nan(self):
    """max_speed: NaN: refused; the server advertises 1.0 (in use) and cmd_vel stays <= 1.0."""
    self.reconfigure_expect({"max_speed": float("nan")}, {"max_speed": 1.0})


@hostile(RECONF, None)
def c_reconf_max_speed_negative(self):
    """max_speed: -1: clamped to the cfg minimum 0.01 (the core's); cmd_vel then stays <= 0.01 (the advertised value is the one in use)."""
    try:
        self.reconfigure_expect({"max_speed": -1.0}, {"max_speed": 0.01})
        t0 = self.S.t
        self.wait_sim(1.0)
        after = self.cmds_between(t0 + 0.3, t0 + 1.0)
        self.assertTrue(after, "no cmd_vel after max_speed was lowered")
        self.assertLessEqual(max(v for _, v, _ in after), 0.01 + 1e-6)
    finally:
        self.reconfigure_expect({"max_speed": 1.0}, {"max_speed": 1.0})


@hostile(RELOAD, ("model:no_metadata", "no metadata.json"))
def c_reload_no_metadata(self):
    """A TorchScript file without metadata.json (wrong contract)."""
    self.reload_refused("no_metadata", "no metadata.json")


@hostile(RELOAD, ("model:format_2", "format_version 2"))
def c_reload_format_version_2(self):
    """metadata.json format_version 2 (wrong contract)."""
    self.reload_refused("format_2", "format_version 2")


@hostile(RELOAD, ("model:probe_out", "outside [0, 1] on the probe batch"))
def c_reload_probe_out_of_range(self):
    """A model returning 2 on the probe patches (wrong contract)."""
    self.reload_refused("probe_out", "outside [0, 1] on the probe batch")


@hostile(RELOAD, ("model:wrong_shape", "forward returned shape"))
def c_reload_wrong_output_shape(self):
    """forward returning [B, 2] (wrong contract)."""
    self.reload_refused("wrong_shape", "forward returned shape")


@hostile(RELOAD, ("model:no_embed", "no `embed` method"))
def c_reload_no_embed(self):
    """A model without embed() (wrong contract)."""
    self.reload_refused("no_embed", "no `embed` method")


@hostile(RELOAD, ("model:bad_px_per_m", "px_per_m -128"))
def c_reload_bad_px_per_m(self):
    """metadata.json px_per_m -128: loaded and reported success, then refused every BEV."""
    self.reload_refused("bad_px_per_m", "px_per_m -128")


@hostile(RELOAD, ("model:bad_json", "bad metadata.json"))
def c_reload_bad_json(self):
    """metadata.json that is not JSON."""
    self.reload_refused("bad_json", "bad metadata.json")


@hostile(RELOAD, ("model:truncated", "cannot load the TorchScript model"))
def c_reload_truncated_file(self):
    """The first half of a valid model file."""
    self.reload_refused("truncated", "cannot load the TorchScript model")


@hostile(BEV, (BEV, "px/m but the model", "model:wrong_resolution"), "costmap.bev.resolution")
def c_model_wrong_resolution(self):
    """A model for 150 px/m BEVs (the authors' 0.4267 m patch): loads, then every 128 px/m BEV is refused."""
    r = self.reload("wrong_resolution")
    try:
        self.assertTrue(r.success, r.message)
        t = self.S.t
        self.wait_sim(0.8)
        self.assertFalse([g for g in self.grids_since_stamp(t + 0.1)], "costmaps from BEVs the model does not fit")
    finally:
        self.restore_model()


@hostile(RAW, ("/camera/image_raw", "shorter than 480 rows"), "bev.image.layout")
def c_raw_truncated_data(self):
    """A 640 x 480 bgr8 header with 100 bytes of data."""
    self.pub(RAW, self.raw_image(640, 480, 1920, b"\0" * 100, "bgr8"))


@hostile(RAW, ("/camera/image_raw", "image of 0 x 0 px is empty"), "bev.image.layout")
def c_raw_zero_size(self):
    """A 0 x 0 image."""
    self.pub(RAW, self.raw_image(0, 0, 0, b"", "bgr8"))


@hostile(RAW, ("/camera/image_raw", "image is 320 x 240 px but camera_info says 640 x 480"), "bev.process.size")
def c_raw_wrong_size(self):
    """A valid 320 x 240 bgr8 image while camera_info says 640 x 480."""
    small = np.ascontiguousarray(self.frame[::2, ::2])
    self.pub(RAW, self.raw_image(320, 240, 960, small.tobytes(), "bgr8"))


@hostile(CAM, (CAM, "compressed image of 0 bytes is too short"), "bev.compressed.refused")
def c_jpeg_empty(self):
    """An empty CompressedImage."""
    self.pub(CAM, self.compressed(b""))


@hostile(CAM, (CAM, "image is 320 x 240 px but camera_info says 640 x 480 px; not decoded"), "bev.compressed.size")
def c_jpeg_wrong_size(self):
    """A valid 320 x 240 JPEG while camera_info says 640 x 480."""
    self.pub(CAM, self.compressed(self.jpeg_small))


@hostile(INFO, (CAM, "camera_info says 320 x 240 px"), "bev.compressed.size")
def c_info_wrong_size(self):
    """camera_info saying 320 x 240 for 0.6 s: the 640 x 480 frames are refused, then accepted again."""
    self.override("info", lambda m, t: self.set_info_size(m, 320, 240), 0.6, fresh=True)
    self.wait_sim(0.6)


@hostile(INFO, (INFO, "unusable intrinsics"), "bev.info")
def c_info_huge(self):
    """camera_info for a 100000 x 100000 px camera."""
    m = self.info_msg(self.S.t)
    m.width = m.height = 100000
    self.pub(INFO, m)


@hostile(CAM, (COSTMAP, "ahead of the clock"), "planner./costmap.future")
def c_camera_stamp_future_1h(self):
    """A valid frame stamped 1 h ahead: its costmap is refused by the planner, not kept as 'fresh'."""
    self.pub(CAM, self.compressed(self.jpeg, stamp=self.S.t + 3600.0))


@hostile(CAM, (COSTMAP, "older than the clock"), "planner./costmap.stale")
def c_camera_stamp_zero(self):
    """A valid frame stamped 0: its costmap is refused as stale."""
    self.pub(CAM, self.compressed(self.jpeg, stamp=0.0))


@hostile(ODOM, ("/odom", "older than the clock"), "planner./odom.stale")
def c_odom_zero_stamp(self):
    """Odometry stamped 0."""
    self.pub(ODOM, self.odom_msg(0.0))


@hostile(ODOM, ("/odom", "non-finite pose"), "planner./odom.invalid")
def c_odom_nan_position(self):
    """Odometry with x = NaN."""
    m = self.odom_msg(self.S.t)
    m.pose.pose.position.x = float("nan")
    self.pub(ODOM, m)


@hostile(SCAN, (SCAN, "malformed scan"), "planner.scan.malformed")
def c_scan_nan_angles(self):
    """A scan with angle_min = NaN."""
    m = self.scan_msg(self.S.t)
    m.angle_min = float("nan")
    self.pub(SCAN, m)


@hostile(SCAN, (SCAN, "ahead of the clock"), "planner./scan.future")
def c_scan_future_1h(self):
    """A scan stamped 1 h ahead."""
    self.pub(SCAN, self.scan_msg(self.S.t + 3600.0))


@hostile(COSTMAP, (COSTMAP, "no transform odom <- no_such_frame"), "planner.costmap.tf")
def c_costmap_unknown_frame(self):
    """A costmap in a frame with no tf."""
    self.pub(COSTMAP, self.grid(frame="no_such_frame"))


@hostile(GOAL, (GOAL, "cannot transform the goal from 'no_such_map'"), "planner.goal.tf")
def c_goal_unknown_frame(self):
    """A goal in an unknown frame: ignored without waiting for tf; the previous goal stays."""
    g = self.goal_msg()
    g.header.frame_id = "no_such_map"
    self.pub(GOAL, g)
    self.restore_goal()


@hostile(BEV, (BEV, "bad BEV geometry"), "costmap.bev.geometry")
def c_bev_nan_geometry(self):
    """A sterling/Bev with x_max = NaN."""
    self.pub(BEV, self.bev(x_max=float("nan")))


@hostile(BEV, (BEV, "BEV encodings 'mono16'"), "costmap.bev.encoding")
def c_bev_encoding_mono16(self):
    """A sterling/Bev whose image is mono16."""
    b = self.bev()
    b.image.encoding = "mono16"
    self.pub(BEV, b)


@hostile(BEV, (BEV, "BEV refused", "shorter than 640 rows"), "costmap.bev.layout")
def c_bev_truncated_data(self):
    """A 640 x 640 bgr8 BEV with 1000 bytes of data."""
    b = self.bev()
    b.image.data = b"\0" * 1000
    self.pub(BEV, b)


@hostile(IMU, (IMU, "older than the"), "ipt./imu/data.old")
def c_imu_past_10s(self):
    """One IMU sample stamped 10 s in the past."""
    self.pub(IMU, self.imu_msg(self.S.t - 10.0))


@hostile(LEGS, (LEGS, "rejected"), "ipt./joint_states.rejected")
def c_legs_nan(self):
    """JointState with a NaN position."""
    m = self.legs_msg(self.S.t)
    m.position = [float("nan")] + list(m.position[1:])
    self.pub(LEGS, m)


@hostile(FEET_T, (FEET_T, "rejected"), "ipt./foot_states.rejected")
def c_feet_nan(self):
    """FootStates with a NaN penetration depth."""
    m = self.feet_msg(self.S.t)
    m.penetration_mean = [float("nan")] + list(m.penetration_mean[1:])
    self.pub(FEET_T, m)


@hostile(CAM, (CAM, "JPEG data is truncated"), "bev.compressed.refused")
def c_flood_jpeg_truncated(self):
    """A flood: 300 truncated JPEGs in a burst."""
    bad = self.jpeg[: len(self.jpeg) // 2]
    for _ in range(300):
        self.pub(CAM, self.compressed(bad))


@hostile(CAM, None)
def c_flood_camera_valid(self):
    """A flood: 100 valid frames in a burst (queues drop, the pipeline keeps up)."""
    for _ in range(100):
        self.pub(CAM, self.compressed(self.jpeg))


@hostile(IMU, None)
def c_flood_imu_same_stamp(self):
    """A flood: 2000 IMU samples with one stamp (each replaces the last)."""
    t = self.S.t
    for k in range(2000):
        self.pub(IMU, self.imu_msg(t, wx=0.001 * k))


@hostile(ODOM, ("/odom", "non-finite pose"), "planner./odom.invalid")
def c_flood_odom_nan(self):
    """A flood: 1000 odometry messages with NaN positions."""
    m = self.odom_msg(self.S.t)
    m.pose.pose.position.y = float("nan")
    for _ in range(1000):
        self.pub(ODOM, m)


@hostile(RAW, ("/camera/image_raw", "bgr8 image refused"), "bev.image.layout")
def c_flood_raw_overflow(self):
    """A flood: 300 of the 1431655766 px overflow images."""
    m = self.raw_image(OVERFLOW, 1, 2, b"\0\0", "bgr8")
    for _ in range(300):
        self.pub(RAW, m)


@hostile(COSTMAP, (COSTMAP, "more than max_costmap_cells"), "planner./costmap.too_large")
def c_flood_costmap_too_large(self):
    """A flood: 20 costmaps of 600 x 600 cells."""
    for _ in range(20):
        self.pub(COSTMAP, self.grid(600, 600))


@hostile(SCAN, (SCAN, "30000 > 20000 ranges"), "planner.scan.malformed")
def c_scan_too_many_ranges(self):
    """A scan with 30000 ranges (planner/max_scan_points 20000)."""
    m = self.scan_msg(self.S.t)
    m.ranges = [5.0] * 30000
    m.angle_increment = 1e-4
    self.pub(SCAN, m)


@hostile(CAM, (COSTMAP, "older than the clock"), "planner./costmap.stale")
def c_camera_stamp_past_10s(self):
    """A valid frame stamped 10 s in the past."""
    self.pub(CAM, self.compressed(self.jpeg, stamp=self.S.t - 10.0))


@hostile(ODOM, ("/odom", "older than the clock"), "planner./odom.stale")
def c_odom_past_5s(self):
    """Odometry stamped 5 s in the past."""
    self.pub(ODOM, self.odom_msg(self.S.t - 5.0))


@hostile(COSTMAP, (COSTMAP, "outside -1 (unseen) .. 100"), "planner./costmap.invalid")
def c_costmap_cell_value(self):
    """A costmap holding the cell value -50."""
    g = self.grid()
    g.data[7] = -50
    self.pub(COSTMAP, g)


@hostile(SCAN, (SCAN, "older than the clock"), "planner./scan.stale")
def c_scan_zero_stamp(self):
    """A scan stamped 0."""
    self.pub(SCAN, self.scan_msg(0.0))


@hostile("/clock", (IMU, "time jumped back"), level="warn")
def c_time_jump_back_60s(self):
    """/clock jumps back 60 s (a looping bag) and the inputs pause 1.5 s: buffers reset as tf2 does, the planner
    stops while stale, then drives again on the new data, and the IPT stream resumes."""
    for k in KINDS:
        self.S.enabled[k] = False
    try:
        n = len(self.S.jumps)
        self.S.jump(-60.0)
        self.assertTrue(self.wait_until(lambda: len(self.S.jumps) > n, 10.0), "the clock did not jump")
        tj = self.S.jumps[-1]
        self.wait_sim(3.0)
        after = self.cmds_between(tj + 0.5, tj + 3.0)
        self.assertGreaterEqual(len(after), 10, f"the planner stopped publishing after the jump ({len(after)} cmd_vel)")
        # A cmd_vel is stamped when this process handles it: on a loaded machine commands published
        # before the jump arrive after it (seen in CI: 0.4 s of a pre-jump acceleration at tj + 0.5 s).
        # Those come first on the connection, so the planner's own answer is the run at the end: the
        # fault this guards against (pre-jump inputs taken as fresh, 60 s ahead of the clock) drives
        # through the whole 2.5 s.
        stopped = 0
        for _, v, w in reversed(after):
            if v != 0.0 or w != 0.0:
                break
            stopped += 1
        end = len(after) - stopped  # the last moving command is after[end - 1]
        moving = [(round(r - tj, 3), v, w) for r, v, w in after[max(0, end - 3):end]]
        self.assertGreaterEqual(stopped, 10, f"the robot kept driving on pre-jump inputs: only the last {stopped} of the "
                                             f"{len(after)} cmd_vel 0.5-3 s after the jump are zero; the last moving ones "
                                             f"(s after the jump, v, w): {moving}")
        st = [s for r, s in self.status if tj <= r]
        self.assertTrue(set(st) & {"waiting_for_odometry", "stale_odometry", "waiting_for_costmap", "stale_costmap"},
                        f"status after the jump: {st}")
    finally:
        for k in KINDS:
            self.S.enabled[k] = True


# --------------------------------------------------------------------------------------------


class Streamer(threading.Thread):
    """The synthetic robot: /clock and every valid stream at its real rate (ROS time slows down
    rather than bursting when the machine is busy)."""

    STEP_NS = 5_000_000  # 5 ms: the IMU period

    def __init__(self, tc):
        super().__init__(daemon=True)
        self.tc = tc
        self.tn = int(T0 * 1e9)
        self.k = 0
        self.lock = threading.Lock()
        self.enabled = {k: True for k in KINDS}
        self.overrides = {}
        self.last_valid = {"odom": -math.inf, "camera": -math.inf}
        self.jumps = []
        self.jump_pending = 0.0
        self.speed = 0.0
        self.stopped = False

    @property
    def t(self):
        return self.tn * 1e-9

    def jump(self, delta):
        with self.lock:
            self.jump_pending += delta

    def run(self):
        import rospy
        from rosgraph_msgs.msg import Clock

        tc = self.tc
        schedule = (  # kind, period in steps, phase, message maker, topic
            ("imu", 1, 0, tc.imu_msg, IMU), ("legs", 8, 0, tc.legs_msg, LEGS), ("feet", 8, 4, tc.feet_msg, FEET_T),
            ("odom", 4, 1, tc.odom_msg, ODOM), ("tf", 4, 1, tc.tf_msg, "/tf"), ("info", 20, 3, tc.info_msg, INFO),
            ("camera", 20, 3, lambda t: tc.compressed(tc.jpeg, stamp=t), CAM),
            ("raw", 50, 7, lambda t: tc.raw_image(640, 480, 1920, tc.frame_bytes, "bgr8", stamp=t), RAW),
            ("scan", 20, 13, tc.scan_msg, SCAN))
        wall0, sim0 = time.monotonic(), self.tn
        while not self.stopped and not rospy.is_shutdown():
            with self.lock:
                if self.jump_pending:
                    self.tn += int(round(self.jump_pending * 1e9))
                    self.jump_pending = 0.0
                    self.last_valid = {k: -math.inf for k in self.last_valid}
                    self.jumps.append(self.t)
                    wall0, sim0 = time.monotonic(), self.tn
                self.tn += self.STEP_NS
                self.k += 1
            t = self.t
            tc.pubs["/clock"].publish(Clock(tc.stamp(t)))
            for kind, period, phase, make, topic in schedule:
                if self.k % period != phase % period:
                    continue
                ov = self.overrides.get(kind)
                if ov is not None and t >= ov[1]:
                    self.overrides.pop(kind, None)
                    ov = None
                if not self.enabled[kind]:
                    continue
                msg = make(t)
                if ov is not None:
                    msg = ov[0](msg, t)
                if msg is None:
                    continue
                tc.pubs[topic].publish(msg)
                if kind in self.last_valid and (ov is None or ov[2]):
                    self.last_valid[kind] = t
            lag = wall0 + (self.tn - sim0) * 1e-9 - time.monotonic()
            if lag > 0:
                time.sleep(lag)
            elif lag < -0.05:  # behind: time slows down instead of catching up in a burst
                wall0, sim0 = time.monotonic(), self.tn


class TestHostileInputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import rospy
        from dynamic_reconfigure.client import Client
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import OccupancyGrid, Odometry
        from rosgraph_msgs.msg import Clock, Log
        from rospy.numpy_msg import numpy_msg
        from sensor_msgs.msg import CameraInfo, CompressedImage, Image, Imu, JointState, LaserScan
        from std_msgs.msg import String
        from std_srvs.srv import Trigger
        from tf2_msgs.msg import TFMessage

        import cv2

        import hostile_models
        from sterling.msg import Bev, FootStates, IptFeatures
        from sterling.robot import load_robot
        from sterling.sim.camera import CameraSim
        from sterling.sim.rosio import MessageFactory
        from sterling.sim.world import World

        t_setup = time.monotonic()
        rospy.init_node("test_hostile_inputs")
        cls.Log = Log
        g = lambda k, d: rospy.get_param("/planner/planner/" + k, d)  # noqa: E731 - defaults: core::NavigatorParams
        cls.max_speed, cls.max_yaw = g("max_speed", 1.0), g("max_yaw_rate", 1.5)
        cls.limit_speed = cls.max_speed
        cls.odom_timeout, cls.costmap_timeout = g("odom_timeout", 0.5), g("costmap_timeout", 1.0)
        cls.obstacle_memory, cls.dt = g("obstacle_memory", 1.0), g("dt", 0.05)
        cls.tmp = tempfile.mkdtemp(prefix="sterling_hostile_")
        cls.models = hostile_models.build_all(cls.tmp)

        robot = load_robot("spot")
        cls.factory = MessageFactory(robot)
        cam = CameraSim(robot, np.random.default_rng(1))
        cls.frame = cam.render(World("test_small"), (1.0, 1.2, 0.0), (0.0, 0.0, 0.0), 0.0, 0.1)
        cls.frame_bytes = cls.frame.tobytes()
        cls.jpeg = cv2.imencode(".jpg", cls.frame, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()
        cls.jpeg_small = cv2.imencode(".jpg", cls.frame[::2, ::2].copy())[1].tobytes()
        noise = np.random.default_rng(2).integers(0, 255, (150, 150, 3), dtype=np.uint8)
        big = bytearray(cv2.imencode(".jpg", noise, [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes())
        sof = big.index(b"\xff\xc0")
        big[sof + 5:sof + 9] = (12000).to_bytes(2, "big") * 2  # height, width
        cls.jpeg_12000 = bytes(big)
        cls.bev_image = np.random.default_rng(3).integers(0, 255, (640, 640, 3), dtype=np.uint8).tobytes()

        cls.logs, cls.cmds, cls.grids, cls.ipt, cls.raw_bevs, cls.status = [], [], [], [], [], []
        cls.violations, cls.notes = [], []
        types = {"/clock": Clock, IMU: Imu, LEGS: JointState, FEET_T: FootStates, ODOM: Odometry, "/tf": TFMessage,
                 INFO: CameraInfo, CAM: CompressedImage, RAW: Image, SCAN: LaserScan, BEV: Bev,
                 COSTMAP: numpy_msg(OccupancyGrid), GOAL: PoseStamped}
        cls.pubs = {t: rospy.Publisher(t, ty, queue_size=1000 if t in (IMU, "/clock") else 100) for t, ty in types.items()}
        cls.pubs["/tf_static"] = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        cls.pubs[GOAL] = rospy.Publisher(GOAL, PoseStamped, queue_size=10, latch=True)  # the planner may subscribe later
        cls.msg_types = dict(Bev=Bev, Image=Image, CompressedImage=CompressedImage, CameraInfo=CameraInfo, Imu=Imu,
                             JointState=JointState, FootStates=FootStates, Odometry=Odometry, LaserScan=LaserScan,
                             OccupancyGrid=numpy_msg(OccupancyGrid), PoseStamped=PoseStamped, TFMessage=TFMessage)
        rospy.Subscriber("/rosout", Log, cls.logs.append, queue_size=1000)
        rospy.Subscriber("/cmd_vel", Twist, cls.on_cmd, queue_size=100)
        rospy.Subscriber(COSTMAP, numpy_msg(OccupancyGrid), cls.on_grid, queue_size=20)
        rospy.Subscriber("/ipt/features", IptFeatures, cls.on_ipt, queue_size=20)
        rospy.Subscriber("/raw/bev/image", rospy.AnyMsg, cls.on_raw_bev, queue_size=5)
        rospy.Subscriber("/planner/status", String, lambda m: cls.status.append((cls.S.t, m.data)), queue_size=50)
        from diagnostic_msgs.msg import DiagnosticArray
        cls.diagnostics = []  # every DiagnosticStatus the nodelets published (diagnostic_updater, 1 Hz)
        rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: cls.diagnostics.extend(m.status), queue_size=100)

        cls.S = Streamer(cls)
        cls.S.start()
        cls.pubs["/tf_static"].publish(cls.factory.static_tf(T0))
        rospy.wait_for_service(RELOAD, 60)
        cls.reload_srv = rospy.ServiceProxy(RELOAD, Trigger)
        cls.dyn = Client("planner", timeout=60)
        # Started without a model (hostile_inputs.test): /diagnostics says so (ERROR, model loaded: no)
        # before the first one is loaded.
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not any(
                "sterling costmap (" in st.name and st.level == 2 and
                any(v.key == "model loaded" and v.value == "no" for v in st.values) for st in list(cls.diagnostics)):
            time.sleep(0.05)
        cls.no_model_reported = any("sterling costmap (" in st.name and st.level == 2 and
                                    any(v.key == "model loaded" and v.value == "no" for v in st.values)
                                    for st in list(cls.diagnostics))
        r = cls.reload("good")
        assert r.success, r.message
        cls.pubs[GOAL].publish(cls.goal_msg())
        cls.master = __import__("rosgraph").Master("/test_hostile_inputs")
        cls.manager_uri = cls.master.lookupNode(MANAGER)
        cls.manager_pid = xmlrpc.client.ServerProxy(cls.manager_uri).getPid("/test_hostile_inputs")[2]
        cls.setup_s = time.monotonic() - t_setup

    @classmethod
    def tearDownClass(cls):
        import shutil

        cls.S.stopped = True
        shutil.rmtree(cls.tmp, ignore_errors=True)

    # ---- recording and the cmd_vel monitor

    @staticmethod
    def from_manager(msg):
        return msg._connection_header.get("callerid") == MANAGER

    @classmethod
    def on_cmd(cls, msg):
        if not cls.from_manager(msg):
            return
        S = cls.S
        R, v, w = S.t, msg.linear.x, msg.angular.z
        cls.cmds.append((R, v, w))
        if math.isfinite(v):
            S.speed = min(max(v, 0.0), cls.max_speed)  # the treadmill robot: its measured speed is the command, within its limits
        bad = None
        if not (math.isfinite(v) and math.isfinite(w)):
            bad = f"non-finite cmd_vel ({v}, {w})"
        elif v < -1e-9 or v > cls.limit_speed + 1e-6:
            bad = f"linear {v:.3f} outside [0, {cls.limit_speed}]"
        elif abs(w) > cls.max_yaw + 1e-6:
            bad = f"angular {w:.3f} beyond max_yaw_rate {cls.max_yaw}"
        elif (v != 0.0 or w != 0.0) and not any(0.0 <= R - j < 0.3 for j in S.jumps):
            age_o, age_c = R - S.last_valid["odom"], R - S.last_valid["camera"]
            if age_o > cls.odom_timeout + SLACK:
                bad = f"moving ({v:.2f}, {w:.2f}) with the valid odometry {age_o:.2f} s old"
            elif age_c > cls.costmap_timeout + SLACK:
                bad = f"moving ({v:.2f}, {w:.2f}) with the valid camera frame {age_c:.2f} s old"
        if bad:
            cls.violations.append((R, bad))

    @classmethod
    def on_grid(cls, msg):
        if cls.from_manager(msg):
            cls.grids.append((cls.S.t, msg.header.stamp.to_sec(), np.asarray(msg.data, np.int8).copy()))

    @classmethod
    def on_ipt(cls, msg):
        if cls.from_manager(msg):
            cls.ipt.append((cls.S.t, all(msg.present)))

    @classmethod
    def on_raw_bev(cls, msg):
        if msg._connection_header.get("callerid") == MANAGER:
            cls.raw_bevs.append(cls.S.t)

    # ---- message makers (t in seconds of ROS time)

    @staticmethod
    def stamp(t):
        import rospy

        secs, nsecs = divmod(int(round(t * 1e9)), 10 ** 9)
        return rospy.Time(secs, nsecs)

    @classmethod
    def imu_msg(cls, t, wx=None, wy=0.0):
        m = cls.msg_types["Imu"]()
        m.header.stamp, m.header.frame_id = cls.stamp(t), "base_link"
        m.orientation.w = 1.0
        m.angular_velocity.x = math.sin(2 * math.pi * 3.0 * t) if wx is None else wx
        m.angular_velocity.y = wy
        m.linear_acceleration.z = 9.81 + 0.3 * math.sin(2 * math.pi * 7.0 * t)
        return m

    @classmethod
    def legs_msg(cls, t):
        from sterling.robot import LEG_JOINTS

        m = cls.msg_types["JointState"]()
        m.header.stamp = cls.stamp(t)
        m.name = list(LEG_JOINTS)
        s = math.sin(2 * math.pi * 2.0 * t)
        m.position, m.velocity, m.effort = [0.1 * s] * 12, [0.5 * s] * 12, [5.0 + s] * 12
        return m

    @classmethod
    def feet_msg(cls, t):
        from geometry_msgs.msg import Point

        from sterling.robot import FEET

        m = cls.msg_types["FootStates"]()
        m.header.stamp, m.header.frame_id = cls.stamp(t), "base_link"
        m.names, m.contact = list(FEET), [True] * 4
        z = -0.5 + 0.02 * math.sin(2 * math.pi * 2.0 * t)
        m.position = [Point(0.3, 0.17, z), Point(0.3, -0.17, z), Point(-0.3, 0.17, z), Point(-0.3, -0.17, z)]
        m.penetration_mean, m.penetration_std = [0.01] * 4, [0.002] * 4
        return m

    @classmethod
    def odom_msg(cls, t, q=(1.0, 0.0, 0.0, 0.0)):
        m = cls.msg_types["Odometry"]()
        m.header.stamp, m.header.frame_id, m.child_frame_id = cls.stamp(t), "odom", "base_link"
        o = m.pose.pose.orientation
        o.w, o.x, o.y, o.z = q
        m.twist.twist.linear.x = cls.S.speed
        return m

    @classmethod
    def tf_msg(cls, t):
        from geometry_msgs.msg import TransformStamped

        tf = TransformStamped()
        tf.header.stamp, tf.header.frame_id, tf.child_frame_id = cls.stamp(t), "odom", "base_link"
        tf.transform.rotation.w = 1.0
        return cls.msg_types["TFMessage"]([tf])

    @classmethod
    def info_msg(cls, t):
        info = cls.msg_types["CameraInfo"]()
        src = cls.factory.camera_info
        for f in ("width", "height", "distortion_model", "D", "K", "R", "P"):
            setattr(info, f, getattr(src, f))
        info.header.stamp, info.header.frame_id = cls.stamp(t), "camera_optical"
        return info

    @classmethod
    def compressed(cls, data, stamp=None, frame="camera_optical"):
        m = cls.msg_types["CompressedImage"]()
        m.header.stamp = cls.stamp(cls.S.t if stamp is None else stamp)
        m.header.frame_id, m.format, m.data = frame, "jpeg", data
        return m

    @classmethod
    def raw_image(cls, width, height, step, data, encoding, stamp=None):
        m = cls.msg_types["Image"]()
        m.header.stamp = cls.stamp(cls.S.t if stamp is None else stamp)
        m.header.frame_id = "camera_optical"
        m.width, m.height, m.step, m.data, m.encoding = width, height, step, data, encoding
        return m

    @classmethod
    def bev(cls, **geometry):
        b = cls.msg_types["Bev"]()
        b.header.stamp, b.header.frame_id = cls.stamp(cls.S.t), "base_link"
        b.image = cls.raw_image(640, 640, 1920, cls.bev_image, "bgr8")
        b.valid = cls.raw_image(640, 640, 640, b"\xff" * (640 * 640), "mono8")
        b.image.header.frame_id = b.valid.header.frame_id = "base_link"
        b.resolution, b.x_min, b.x_max, b.half_width = 128.0, 0.0, 5.0, 2.5
        for k, v in geometry.items():
            setattr(b, k, v)
        return b

    @classmethod
    def grid(cls, width=10, height=10, stamp=None, frame="base_link", q=(1.0, 0.0, 0.0, 0.0)):
        g = cls.msg_types["OccupancyGrid"]()
        g.header.stamp, g.header.frame_id = cls.stamp(cls.S.t if stamp is None else stamp), frame
        g.info.width, g.info.height, g.info.resolution = width, height, 0.5
        g.info.origin.position.x, g.info.origin.position.y = 0.0, -2.5
        o = g.info.origin.orientation
        o.w, o.x, o.y, o.z = q
        g.data = np.full(width * height, 20, np.int8)
        return g

    @classmethod
    def scan_msg(cls, t):
        m = cls.msg_types["LaserScan"]()
        m.header.stamp, m.header.frame_id = cls.stamp(t), "laser"
        m.angle_min, m.angle_max = -0.75 * math.pi, 0.75 * math.pi
        m.angle_increment = 1.5 * math.pi / 270
        m.range_min, m.range_max, m.scan_time = 0.05, 8.0, 0.1
        m.ranges = [float("inf")] * 271
        return m

    @staticmethod
    def wall(distance):
        """Scan ranges of a wall `distance` m ahead, across +-75 degrees."""
        a = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 271)
        return [distance / math.cos(x) if abs(x) < math.radians(75) else float("inf") for x in a]

    @classmethod
    def goal_msg(cls):
        g = cls.msg_types["PoseStamped"]()
        g.header.frame_id = "odom"
        g.pose.position.x = 1000.0
        g.pose.orientation.w = 1.0
        return g

    # message modifiers for overrides
    @staticmethod
    def set_speed(m, v):
        m.twist.twist.linear.x = v
        return m

    @staticmethod
    def set_frame(m, frame):
        m.header.frame_id = frame
        return m

    @classmethod
    def set_stamp(cls, m, t):
        m.header.stamp = cls.stamp(t)
        return m

    @staticmethod
    def set_ranges(m, ranges):
        m.ranges = ranges
        return m

    @staticmethod
    def set_info_size(m, w, h):
        m.width, m.height = w, h
        return m

    # ---- actions

    def pub(self, topic, msg):
        self.pubs[topic].publish(msg)

    def override(self, kind, fn, seconds, fresh=False):
        self.S.overrides[kind] = (fn, self.S.t + seconds, fresh)

    def note(self, text):
        self.notes.append(text)

    def wait_until(self, cond, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if cond():
                return True
            time.sleep(0.02)
        return cond()

    def wait_sim(self, seconds):
        """Waits `seconds` of ROS time (bounded by a generous wall-clock timeout)."""
        target = self.S.t + seconds
        self.assertTrue(self.wait_until(lambda: self.S.t >= target, 20.0 + 10.0 * seconds), "ROS time stopped")

    def cmds_between(self, t0, t1):
        return [c for c in list(self.cmds) if t0 <= c[0] <= t1]

    def grids_since_stamp(self, t):
        return [g for g in list(self.grids) if g[1] > t]

    @classmethod
    def reload(cls, name):
        import rospy

        rospy.set_param("/costmap/model", cls.models[name])
        return cls.reload_srv()

    def restore_model(self):
        r = self.reload("good")
        self.assertTrue(r.success, r.message)

    def restore_goal(self):
        time.sleep(0.1)
        self.pub(GOAL, self.goal_msg())

    def reload_refused(self, name, why):
        path = self.models[name]
        r = self.reload(name)
        try:
            self.assertFalse(r.success, f"{name}: reload succeeded: {r.message}")
            self.assertIn(path, r.message)
            self.assertIn(why, r.message)
            self.assertIn("the model in use stays: " + self.models["good"], r.message)
            # The model in use goes on costing frames: a refused reload never takes the costmap away.
            t = self.S.t
            self.assertTrue(self.wait_until(lambda: len(self.grids_since_stamp(t + 0.05)) >= 3, 20.0),
                            f"{name}: no costmap after the refused reload (the model in use must stay)")
            # ... and /diagnostics says so (WARN, the reason, a model loaded), before the model is restored.
            n = len(self.diagnostics)

            def refusal_reported():
                return any("sterling costmap (" in st.name and st.level == 1 and
                           any(v.key == "last reload refused" and why in v.value for v in st.values) and
                           any(v.key == "model loaded" and v.value == "yes" for v in st.values)
                           for st in self.diagnostics[n:])
            self.assertTrue(self.wait_until(refusal_reported, 20.0), f"{name}: /diagnostics never reported the refusal")
        finally:
            self.restore_model()

    def bad_cost_model(self, name):
        r = self.reload(name)
        try:
            self.assertTrue(r.success, f"{name} should pass the load-time probe: {r.message}")
            t = self.S.t
            self.assertTrue(self.wait_until(lambda: len(self.grids_since_stamp(t + 0.05)) >= 3, 20.0),
                            "no costmap from the model with invalid outputs")
            for _, stamp, data in self.grids_since_stamp(t + 0.05):
                self.assertEqual(data.size, 100)
                wrong = sorted(set(int(v) for v in data if v != -1))
                self.assertFalse(wrong, f"cells of a model returning {name} costs must be -1, got values {wrong[:10]}")
            self.assertTrue(self.wait_until(lambda: self.costmap_diagnostic("frames with invalid costs", lambda v: int(v) > 0), 20.0),
                            f"{name}: /diagnostics never counted the invalid costs")
        finally:
            self.restore_model()
        # The counts are of the model in use: the good model, reloaded, starts again from 0.
        self.assertTrue(self.wait_until(lambda: self.costmap_diagnostic("frames with invalid costs", lambda v: v == "0"), 20.0),
                        f"{name}: the invalid-cost count outlived the model that caused it")

    def costmap_diagnostic(self, key, ok):
        """True when the newest costmap status on /diagnostics has `key` with a value for which ok(value) holds."""
        sts = [st for st in self.diagnostics[-50:] if "sterling costmap (" in st.name]
        return bool(sts) and any(v.key == key and ok(v.value) for v in sts[-1].values)

    def reconfigure_expect(self, change, expect):
        cfg = self.dyn.update_configuration(change)
        for k, v in expect.items():
            self.assertTrue(math.isfinite(cfg[k]) and abs(cfg[k] - v) < 1e-9,
                            f"reconfigure {change}: the server answered {k} = {cfg[k]}, expected {v} (the value in use)")
            ok = self.wait_until(lambda: self.dyn.config is not None and abs(self.dyn.config[k] - v) < 1e-9, 5.0)
            self.assertTrue(ok, f"reconfigure {change}: the server advertises {k} = {self.dyn.config[k]}, expected {v}")

    def stop_stream_and_expect_stop(self, kind, timeout, status, last=None, last_msg=None):
        """Stops stream `kind` (last_msg: its final message is that one, modified, so that no valid message
        can follow it; last: published by the test 0.2 s after the stop, when the stream's last messages
        have gone through), then expects zero cmd_vel from timeout + SLACK after the stop."""
        if last_msg is None:
            self.S.enabled[kind] = False
        else:
            state = {"sent": False}

            def final(m, t):
                if state["sent"]:
                    return None
                state["sent"] = True
                return last_msg(m, t)

            self.override(kind, final, 3600.0, fresh=False)
            self.assertTrue(self.wait_until(lambda: state["sent"], 10.0), f"the {kind} stream did not publish")
        t_stop = self.S.t
        try:
            if last is not None:
                self.wait_sim(0.2)
                last()
            self.wait_sim(timeout + SLACK + 1.0)
            late = self.cmds_between(t_stop + timeout + SLACK, self.S.t)
            self.assertGreaterEqual(len(late), 5, f"the planner stopped publishing cmd_vel ({len(late)})")
            moving = [(round(v, 2), round(w, 2)) for _, v, w in late if v != 0.0 or w != 0.0]
            self.assertFalse(moving, f"still driving {timeout + SLACK:.1f} s after the {kind} stopped: {moving[:3]}")
            seen = [s for r, s in self.status if r >= t_stop]
            self.assertIn(status, seen)
        finally:
            self.S.overrides.pop(kind, None)
            self.S.enabled[kind] = True

    # ---- the generic checker

    def mark(self):
        return dict(t=self.S.t, logs=len(self.logs), cmds=len(self.cmds), grids=len(self.grids), ipt=len(self.ipt),
                    raw=len(self.raw_bevs), viol=len(self.violations), status=len(self.status))

    def logged(self, m, needles, level):
        lv = self.Log.WARN if level == "warn" else self.Log.ERROR
        for log in self.logs[m["logs"]:]:
            if log.name == MANAGER and log.level >= lv and all(n in log.msg for n in needles):
                return True
        return False

    def assert_alive(self):
        try:
            uri = self.master.lookupNode(MANAGER)
        except Exception as exc:  # noqa: BLE001 - rosgraph raises MasterError when the node is gone
            self.fail(f"the manager is no longer registered: {exc}")
        self.assertEqual(uri, self.manager_uri, "the manager was restarted")
        try:
            with open(f"/proc/{self.manager_pid}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            self.fail(f"the manager (pid {self.manager_pid}) died")
        self.assertNotIn(state, ("Z", "X"), f"the manager (pid {self.manager_pid}) died")

    def assert_resumed(self, m, timeout=15.0):
        t = m["t"]

        def state():
            grids = [g for g in self.grids[m["grids"]:] if g[1] > t and ((g[2] >= 0) & (g[2] <= 100)).sum() >= 20]
            ipt = [i for i in self.ipt[m["ipt"]:] if i[1]]
            raw = self.raw_bevs[m["raw"]:]
            driving = [c for c in self.cmds[m["cmds"]:] if c[1] > 0.01]
            status = self.status[-1][1] if self.status else ""
            return dict(costmaps=len(grids) >= 3, ipt=len(ipt) >= 2, raw_bev=len(raw) >= 1, cmd_vel=len(driving) >= 5,
                        status=status == "driving"), status

        ok = self.wait_until(lambda: all(state()[0].values()), timeout)
        s, status = state()
        self.assertTrue(ok, f"valid outputs did not resume within {timeout:.0f} s: missing "
                            f"{[k for k, v in s.items() if not v]} (status {status!r}, ROS time {self.S.t - t:.1f} s)")

    def resolve(self, needles):
        return tuple(self.models[n[6:]] if n.startswith("model:") else n for n in needles)

    def reset_world(self):
        """After a failed class: every stream back, the good model, the default limits."""
        self.S.overrides.clear()
        for k in KINDS:
            self.S.enabled[k] = True
        for action in (self.restore_model, self.restore_goal,
                       lambda: self.dyn.update_configuration({"alpha": 0.5, "max_speed": self.max_speed})):
            try:
                action()
            except Exception:  # noqa: BLE001 - best effort; the next class reports what is still wrong
                pass
        type(self).limit_speed = self.max_speed
        time.sleep(1.0)

    def run_class(self, c):
        """Runs one class and every generic check; returns the list of problems (empty: passed) and notes."""
        m = self.mark()
        n_notes = len(self.notes)
        problems = []

        def check(fn, *a):
            try:
                fn(*a)
            except AssertionError as exc:
                problems.append(str(exc).split("\n")[0][:300])
            except Exception as exc:  # noqa: BLE001 - a class's own fault is reported as its failure
                problems.append(f"{type(exc).__name__}: {exc}"[:300])

        check(c["fn"], self)
        time.sleep(0.05)
        check(self.assert_alive)
        if problems and "died" in problems[-1]:
            return problems, ""
        if c["needles"] is not None:
            needles = self.resolve(c["needles"])
            if not self.wait_until(lambda: self.logged(m, needles, c["level"]), 10.0):
                recent = [log.msg[:160] for log in self.logs[m["logs"]:] if log.name == MANAGER and log.level >= self.Log.WARN]
                problems.append(f"no {c['level']} on /rosout containing {needles}; the manager logged {recent[-3:]}")
        check(self.assert_alive)
        if c["resume"]:
            check(self.assert_resumed, self.mark())
        check(self.assert_alive)
        viol = self.violations[m["viol"]:]
        if viol:
            problems.append(f"{len(viol)} cmd_vel violations, first {viol[:2]}")
        return problems, "; ".join(self.notes[n_notes:])

    def test_catalogue(self):
        import rospy

        self.assertGreaterEqual(len(CLASSES), 40)
        self.assert_resumed(self.mark(), timeout=90.0)  # the pipeline drives before anything hostile
        t_start, results, used, waited = time.monotonic(), [], {}, 0.0
        pending = list(CLASSES)
        only = os.environ.get("HOSTILE_ONLY")
        if only:  # HOSTILE_ONLY=a,b / HOSTILE_SKIP=a,b: run a subset (debugging, checks against older builds)
            pending = [c for c in pending if c["name"] in only.split(",")]
        skip = os.environ.get("HOSTILE_SKIP")
        if skip:
            pending = [c for c in pending if c["name"] not in skip.split(",")]

        def ready(c):
            now_w, now_s = time.monotonic(), self.S.t
            return all(now_w - used[k][0] >= THROTTLE and (now_s - used[k][1] >= THROTTLE or now_s < used[k][1])
                       for k in c["keys"] if k in used)

        while pending:
            c = next((c for c in pending if ready(c)), None)
            if c is None:
                time.sleep(0.1)
                waited += 0.1
                continue
            pending.remove(c)
            t0 = time.monotonic()
            problems, note = self.run_class(c)
            ok, why = not problems, " | ".join(problems) or note
            for k in c["keys"]:
                used[k] = (time.monotonic(), self.S.t)
            results.append((c, ok, why, time.monotonic() - t0))
            rospy.loginfo("hostile class %s: %s in %.1f s %s", c["name"], "ok" if ok else "FAILED", results[-1][3], why)
            print(f"[{len(results):2d}] {c['name']:40s} {'ok' if ok else 'FAILED'} {results[-1][3]:5.1f} s  {why}",
                  flush=True)
            if not ok:
                try:
                    self.assert_alive()
                except AssertionError as exc:
                    results += [(p, False, f"not run: {exc}", 0.0) for p in pending]
                    break
                self.reset_world()
        total = time.monotonic() - t_start
        print(f"{len(results)} classes in {total:.0f} s (set-up {self.setup_s:.0f} s, waiting for throttles "
              f"{waited:.0f} s), {sum(ok for _, ok, _, _ in results)} passed", flush=True)
        failed = [f"{c['name']}: {why}" for c, ok, why, _ in results if not ok]
        self.assertFalse(failed, f"{len(failed)} of {len(results)} classes failed:\n" + "\n".join(failed))

    def test_diagnostics(self):
        """After the catalogue (test_catalogue runs first): each nodelet reported on /diagnostics, counted
        the hostile messages it refused (a status above OK while it did), and its outputs."""
        import re

        kinds = ("sterling bev", "sterling ipt", "sterling costmap", "sterling planner")
        seen = {k: [st for st in self.diagnostics if k + " (" in st.name] for k in kinds}  # "manager: sterling bev (/bev)"
        for k, sts in seen.items():
            self.assertTrue(sts, f"no /diagnostics status named '{k} (...)' in {len(self.diagnostics)} statuses")

        def most(sts, pattern):  # the largest value of the keys matching pattern (counts only grow)
            vals = [int(v.value) for st in sts for v in st.values if re.fullmatch(pattern, v.key)]
            return max(vals, default=0)

        problems = []
        for k, sts in seen.items():
            if most(sts, r".*: rejected") == 0:
                problems.append(f"{k}: no rejected message counted")
            if most(sts, r".*: published") == 0:
                problems.append(f"{k}: no published output counted")
            if not any(st.level >= 1 for st in sts):
                problems.append(f"{k}: never above OK although the catalogue attacked its inputs")
            if not any(st.level == 0 for st in sts):
                problems.append(f"{k}: never OK")
        if not any(v.key == "model loaded" and v.value == "yes" for st in seen["sterling costmap"] for v in st.values):
            problems.append("costmap: never reported 'model loaded: yes'")
        # (A refused ~reload_model's WARN, with the model kept, is asserted by each reload class.)
        if not self.no_model_reported:
            problems.append("costmap: never reported 'model loaded: no' (ERROR) before the first model (it starts without one)")
        self.assertFalse(problems, "\n".join(problems))


def catalogue_markdown():
    rows = ["| # | class | topic | expected error (substrings of one /rosout message) | what |", "|---|---|---|---|---|"]
    for i, c in enumerate(CLASSES, 1):
        err = "none expected" if c["needles"] is None else " + ".join(f"`{n}`" for n in c["needles"])
        if c["level"] == "warn":
            err += " (WARN)"
        rows.append(f"| {i} | `{c['name']}` | `{c['topic']}` | {err} | {' '.join(c['doc'].split())} |")
    return "\n".join(rows)


if __name__ == "__main__":
    if "--list" in sys.argv:
        print(catalogue_markdown())
        print(f"\n{len(CLASSES)} classes")
        sys.exit(0)
    import rostest

    rostest.rosrun("sterling", "test_hostile_inputs", TestHostileInputs)
