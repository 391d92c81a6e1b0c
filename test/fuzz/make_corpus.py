#!/usr/bin/python3
"""Writes the seed corpora of the fuzz targets into test/fuzz/corpus/<target>/ (committed).

    /usr/bin/python3 test/fuzz/make_corpus.py            # all targets
    /usr/bin/python3 test/fuzz/make_corpus.py fuzz_image_check ...

The structured targets decode their input with fuzz_common.hpp's Input; the seeds here encode
real configurations in that layout (raw tags, i.e. exact values): the Spot and Jackal cameras and
BEV specs of config/, regular IMU streams, a robot driving past a wall, OccupancyGrids of the
costmap nodelet's layout. The file targets get real files: JPEG/PNG from OpenCV, a tiny TorchScript
cost model (also the model loader gtest's fixture), bags written with rosbag. The output is
deterministic except for the bags' and the model archive's internal timestamps; regenerate only
when an input format changes (the fuzzers add what they find in their own working corpus). Inputs
that once found a bug are copied into the corpus by hand and are not rewritten here (e.g.
fuzz_model_reader/meta_huge_*.json, fuzz_costmap_tiler/foreign_cells is written here).
Needs python3-opencv, python3-torch, python3-rosbag (and, for the sterling messages in the bag
seeds, a built _build/devel).
"""
import io
import json
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


# --- fuzz_common.hpp's encoding ------------------------------------------------------------------
def u8(v):
    return bytes([v & 0xFF])


def real(v):  # tag >= 0xf0: raw little-endian double
    return b"\xf0" + struct.pack("<d", float(v))


def real32(v):
    return b"\xf0" + struct.pack("<f", float(v))


def integer(v):
    return b"\xf0" + struct.pack("<i", int(v))


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# --- camera model / BEV --------------------------------------------------------------------------
def camera_bev():
    def seed(fx, fy, cx, cy, roll, pitch, yaw, pos, size, bev, image=None, raw_pose=None):
        b = real(fx) + real(0.0) + real(cx) + real(fy) + real(cy) + u8(0)  # K, no broken entry
        if raw_pose is not None:
            b += u8(0xE0) + b"".join(real(v) for v in raw_pose)
        else:
            b += u8(0) + real(roll) + real(pitch) + real(yaw) + b"".join(real(v) for v in pos)
        b += integer(size[0]) + integer(size[1])
        b += b"".join(real(v) for v in bev)  # resolution, x_min, x_max, half_width
        b += real(1.0) + real(0.0) + real(0.0) + real(size[0] / 2) + real(size[1] * 0.8)  # queries
        if image is not None:
            type_index, fill = image
            b += u8(type_index) + u8(0) + fill
        return b

    s = 80 / 2048  # the Spot's front camera (config/spot.yaml) scaled to 80 x 60 px
    d = math.radians
    spot = dict(fx=984.8 * s, fy=984.7 * s, cx=1020.6 * s, cy=780.6 * s)
    gradient = bytes((r * 3 + c) % 256 for r in range(60) for c in range(80))
    write("fuzz_camera_bev", "spot_80x60_mono", seed(**spot, roll=0, pitch=d(15), yaw=0, pos=(0.35, 0, 0.73),
                                                     size=(80, 60), bev=(20.0, 0.8, 5.0, 2.5), image=(0, gradient)))
    write("fuzz_camera_bev", "spot_bgr_small_bev", seed(**spot, roll=0, pitch=d(20), yaw=0, pos=(0.35, 0, 0.73),
                                                        size=(80, 60), bev=(16.0, 0.0, 4.0, 2.0), image=(1, b"")))
    write("fuzz_camera_bev", "jackal_rolled", seed(fx=60, fy=60, cx=40, cy=30, roll=d(5), pitch=d(25), yaw=d(10),
                                                   pos=(0.2, 0.05, 0.45), size=(80, 60), bev=(16.0, 0.5, 3.0, 1.5),
                                                   image=(4, b"")))
    write("fuzz_camera_bev", "sky", seed(**spot, roll=0, pitch=d(-30), yaw=0, pos=(0, 0, 0.7), size=(80, 60),
                                         bev=(10.0, 0.0, 5.0, 2.5)))
    write("fuzz_camera_bev", "paper_spec_no_size", seed(**spot, roll=0, pitch=d(15), yaw=0, pos=(0.35, 0, 0.73),
                                                        size=(0, 0), bev=(128.0, 0.0, 5.0, 2.5)))
    # regression: 2 * half_width * resolution = 2^32 + 480 px used to pass BevSpec::validate as 480 px
    write("fuzz_camera_bev", "regression_bev_width_wraps", seed(**spot, roll=0, pitch=d(15), yaw=0,
                                                                pos=(0.35, 0, 0.73), size=(80, 60),
                                                                bev=(1.0, 0.0, 2.0, 2147483888.0)))
    level = [0, 0, 1, 0.35, -1, 0, 0, 0, 0, -1, 0, 0.73, 0, 0, 0, 1]  # rows of T: optical axes in base_link
    write("fuzz_camera_bev", "raw_pose", seed(**spot, roll=0, pitch=0, yaw=0, pos=(0, 0, 0), size=(80, 60),
                                              bev=(10.0, 0.5, 5.0, 2.5), raw_pose=level))


# --- spectral window -----------------------------------------------------------------------------
def spectral_window():
    def header(window, streams, latency=0.2, gap=4.0, history=1.0, future=0.5):
        b = real(window) + real(latency) + real(gap) + real(history) + real(future) + u8(len(streams) - 1)
        for name, rate, channels, bins in streams:
            b += u8(name) + real(rate) + integer(channels) + integer(bins)
        return b + real(0.0)  # the clock's start

    def push(stream, dt, values, clock=None):
        # op: (op >> 4) selects the stream, op % 6 in 0..2 is a push
        how = 0x00 if clock is None else 0x10
        b = u8(stream << 4) + u8(how) + real(dt) + b"".join(real(v) for v in values)
        if clock is not None:
            b += real(clock)
        return b

    def window(stream):
        return u8((stream << 4) | 3)

    imu = header(0.5, [(0, 100.0, 3, 0), (1, 25.0, 2, 8)])
    b = imu
    for i in range(60):
        t = i * 0.01
        b += push(0, 0.01, [math.sin(2 * math.pi * 7 * t), math.cos(2 * math.pi * 3 * t), 9.81])
        if i % 4 == 0:
            b += push(1, 0.0, [0.1 * i, -0.05 * i])
    b += window(0) + window(1) + u8(4)
    write("fuzz_spectral_window", "imu_and_joints", b)

    b = header(0.3, [(0, 50.0, 1, 5)], latency=0.1)
    for i in range(30):
        b += push(0, 0.02, [math.sin(i)], clock=0.01)  # now = stamp + 0.01
    b += window(0)
    b += u8(0) + u8(0x30) + real(0.02) + real(1.0) + real(-50.0)  # the clock jumps back: buffers cleared
    b += window(0) + u8(5)
    write("fuzz_spectral_window", "clock_jump", b)

    b = header(0.2, [(2, 40.0, 2, 0)], gap=2.0)
    for i in range(12):
        b += push(0, 0.025 if i != 6 else 0.2, [i, -i])  # a gap
    b += u8(0) + u8(0xC0) + real(0.3) + real(1.0) + real(2.0)  # a late sample, inserted in order
    b += window(0) + u8(0x08 | 4) + real(0.1)
    write("fuzz_spectral_window", "gap_and_late", b)


# --- viewpoint buffer ----------------------------------------------------------------------------
def viewpoint_buffer():
    def header(res, x_min, x_max, hw, min_travel=0.1, max_frames=10, max_distance=2.0, side_px=16, side_m=0.5,
               frac=0.5):
        return (real(res) + real(x_min) + real(x_max) + real(hw) + real(min_travel) + integer(max_frames) +
                real(max_distance) + integer(side_px) + real(side_m) + real(frac) + real(10.0))  # first stamp

    def frame(op, dt, dx, dy, dth, grey=90, a=3, b=12):
        return u8(op) + real(dt) + u8(0) + real(dx) + real(dy) + real(dth) + u8(grey) + u8(a) + u8(b)

    def query(dx, dy, dth):
        return u8(2) + u8(0) + real(dx) + real(dy) + real(dth)

    b = header(20.0, 0.0, 4.0, 2.0)
    for i in range(8):
        b += frame(0, 0.1, 0.15, 0.0, 0.0, grey=40 + 20 * i, b=16)  # bgr8 frames, 0.15 m apart
        if i >= 2:
            b += query(0.0, 0.0, 0.0)
    b += query(-1.5, 0.0, 0.0) + query(-0.5, 0.3, 0.5)
    write("fuzz_viewpoint_buffer", "straight_bgr", b)

    b = header(16.0, 0.5, 3.0, 1.5, min_travel=0.05, max_frames=4, max_distance=1.0, side_px=8, side_m=0.25)
    for i in range(10):
        b += frame(9, 0.05, 0.05, 0.02, 0.1)  # mono8 frames on a curve
        b += query(-0.2, 0.0, 0.0)
    b += u8(0x81) + real(-1.0) + frame(0, 0, 0.1, 0, 0)[10:]  # stamp back: reset
    b += query(0.0, 0.0, 0.0)
    write("fuzz_viewpoint_buffer", "curve_mono_reset", b)


# --- costmap tiler -------------------------------------------------------------------------------
def costmap_tiler():
    def seed(res, x_min, x_max, hw, px, frac, how, image, a, b, foreign, costs, points, base, stamp):
        out = real(res) + real(x_min) + real(x_max) + real(hw) + integer(px) + real(frac) + u8(how) + image
        out += u8(a) + u8(b) + foreign
        out += b"".join(real32(c) for c in costs)
        out += b"".join(real(v) for p in points for v in p)
        out += b"".join(real(v) for v in base) + real(stamp) + real(1.0) + real(-0.5)
        return out

    w = h = 32  # 8 px/m, 0..4 m, half width 2 m; 8 px cells -> 4 x 4
    image = bytes(((r // 8) * 40 + (c // 8) * 10 + k * 3) % 256 for r in range(h) for c in range(w) for k in range(3))
    points = [(1.0, 0.0), (3.9, 1.9), (0.1, -1.9), (5.0, 0.0)]
    def seen(a, b, px=8, frac=0.5):  # cells the tiler keeps for the target's mask pattern
        need = math.ceil(frac * px * px)
        return sum(1 for cr in range(h // px) for cc in range(w // px)
                   if sum(((r // 3 + c * 5 + a) % 16) < (b % 17) for r in range(cr * px, cr * px + px)
                          for c in range(cc * px, cc * px + px)) >= need)

    write("fuzz_costmap_tiler", "all_seen", seed(8.0, 0.0, 4.0, 2.0, 8, 0.5, 0x01, image, 0, 16, b"",
                                                 [i / 15.0 for i in range(16)], points, (10.0, -3.0, 0.7), 12.5))
    odd = [0.2, float("nan"), 1.5, -0.1, 1.0, 0.0, float("inf"), 0.5, 0.33]
    n = seen(5, 9)
    write("fuzz_costmap_tiler", "partly_seen_nan", seed(8.0, 0.0, 4.0, 2.0, 8, 0.5, 0x00, image, 5, 9, b"",
                                                        (odd * 4)[:n], points, (0.0, 0.0, 0.0), 0.0))
    # a batch whose cells are not this tiler's (index 16 of a 4 x 4 grid): assemble must refuse it
    foreign = u8(0x80) + u8(3) + integer(0) + integer(15) + integer(16)
    write("fuzz_costmap_tiler", "foreign_cells", seed(8.0, 0.0, 4.0, 2.0, 8, 0.5, 0x02, image, 0, 16, foreign,
                                                      [0.1, 0.2, 0.3], points, (0.0, 0.0, 0.0), 0.0))


# --- arc planner ---------------------------------------------------------------------------------
DEFAULT_PLANNER = [("i", 31), 2.5, 6.0, 1.1, 0.5, 0.15, 1.0, 0.8, 0.02, 0.5, 1.0, -1.0, -0.5, 200.0, 0.8, ("i", 20),
                   0.25, 0.25, 1.0, 1.0, 0.5, 0.5, 0.05, 0.1, 1.5]


def planner_params(changes=None):
    values = list(DEFAULT_PLANNER)
    for i, v in (changes or {}).items():
        values[i] = v
    return b"".join(integer(v[1]) if isinstance(v, tuple) else real(v) for v in values)


def arc_planner():
    def seed(params, goal, obstacles, n, cell, x0, y0, costs, v, mv, md):
        b = params + real(goal[0]) + real(goal[1]) + u8(len(obstacles))
        b += b"".join(real(c) for o in obstacles for c in o)
        b += u8(n) + real(cell) + real(x0) + real(y0) + b"".join(real(c) for c in costs)
        return b + real(v) + real(mv) + real(md)

    wall = [(2.0, -0.6 + 0.1 * i) for i in range(13)]
    grid = [0.9 if 4 <= r <= 6 else 0.1 for r in range(12) for c in range(12)]  # an expensive band
    write("fuzz_arc_planner", "wall_and_terrain", seed(planner_params(), (5.0, 0.0), wall, 12, 0.5, -1.0, -3.0, grid,
                                                       0.5, 0.8, 1.0))
    write("fuzz_arc_planner", "geometry_only", seed(planner_params({9: 1.0}), (3.0, 3.0), [], 0, 0.5, 0, 0, [], 0.0,
                                                    1.2, 0.1))
    write("fuzz_arc_planner", "boxed_in", seed(planner_params({0: ("i", 11)}), (4.0, -1.0),
                                               [(0.8, y / 10.0) for y in range(-10, 11)], 4, 1.0, -2.0, -2.0,
                                               [-1.0, 0.5, float("nan"), 2.0] * 4, 1.0, 5.0, -1.0))
    # regression: no free arc and a NaN measured speed gave a NaN speed
    ring = [(0.32 * math.cos(math.radians(a)), 0.32 * math.sin(math.radians(a))) for a in range(0, 360, 10)]
    write("fuzz_arc_planner", "regression_nan_speed_no_free_arc", seed(planner_params({0: ("i", 5)}), (3.0, 0.0),
                                                                         ring, 0, 0.5, 0, 0, [], float("nan"),
                                                                         float("nan"), 1.0))


# --- navigator -----------------------------------------------------------------------------------
def navigator():
    def pose(x, y, th):
        return real(x) + real(y) + real(th)

    def grid(cells, w, h, origin=(0.8, -2.0, 0.0), res=0.5, in_odom=0):
        b = u8(4) + pose(*origin) + u8(in_odom) + real(res) + integer(w) + integer(h) + u8(0)
        return b + b"".join(u8(0) + u8(v + 1) for v in cells)  # selector < 0xf8, then value % 102 - 1

    def scan(points):
        return u8(6) + u8(len(points)) + b"".join(real(c) for p in points for c in p)

    def drive(use_terrain, n, with_scan, with_grid, start=100.0):
        b = u8(0) + u8(use_terrain) + u8(0) + real(start)  # default parameters, the clock
        b += u8(0) + pose(6.0, 1.0, 0.0)  # goal
        for i in range(n):
            b += u8(2) + pose(0.05 * i, 0.0, 0.01 * i) + real(0.5)  # odometry
            if with_grid:
                b += grid([(r * 7 + c) % 60 if c != 3 else -1 for c in range(8) for r in range(8)], 8, 8)
            if with_scan:
                b += scan([(2.5, -0.3 + 0.1 * k) for k in range(7)])
            b += u8(8)  # step
        return b

    write("fuzz_navigator", "terrain_drive", drive(1, 10, True, True))
    write("fuzz_navigator", "geometric_drive", drive(0, 12, True, False))
    b = drive(1, 4, False, True)
    b += u8(0x86) + real(50.0)  # (0x86 % 9 = 8: a step) the clock jumps back 50 s: everything cleared
    b += u8(3) + pose(0, 0, 0) + real(1.0) + real(0.0) + real(0.0) + real(0.0) + real(0.2)  # quaternion odometry
    b += u8(5) + pose(-2, -2, 0) + real(0.25) + integer(4) + integer(4) + b"".join(real32(0.3) for _ in range(16))
    b += u8(1)  # in odom
    b += u8(1) + u8(8) + u8(0x22) + u8(8)  # clear the goal, step, reset (0x22 % 9 = 7, bit 0x20), step
    write("fuzz_navigator", "jump_and_reset", b)


# --- image check ---------------------------------------------------------------------------------
def image_check():
    import cv2
    import numpy as np
    img = np.zeros((16, 24, 3), np.uint8)
    img[:, :, 0] = np.arange(24, dtype=np.uint8)[None, :] * 10
    img[:, :, 1] = np.arange(16, dtype=np.uint8)[:, None] * 15
    jpg = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 80])[1].tobytes()
    png = cv2.imencode(".png", img)[1].tobytes()
    prog = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_PROGRESSIVE, 1])[1].tobytes()
    write("fuzz_image_check", "real.jpg", jpg)
    write("fuzz_image_check", "progressive.jpg", prog)
    write("fuzz_image_check", "padded.jpg", jpg + b"\0" * 5)
    write("fuzz_image_check", "truncated.jpg", jpg[: len(jpg) // 2])
    write("fuzz_image_check", "real.png", png)
    write("fuzz_image_check", "truncated.png", png[:-12])
    # raw-layout fields (the data does not parse as an image): 640 x 480 bgr8, step 1920
    write("fuzz_image_check", "raw_layout", u8(0) + struct.pack("<IIIB", 640, 480, 1920, 3) +
          struct.pack("<Q", 640 * 480 * 3) + struct.pack("<I", 4096 * 4096))
    # regression: 64-bit fields whose products wrap around (2^32 x 2^32 px passed as 0 px)
    write("fuzz_image_check", "regression_raw_layout_wraps", u8(0xE0) +
          struct.pack("<QQQQQQ", 1 << 32, 1 << 32, 3 << 32, 3, 0, (1 << 64) - 1))


# --- model reader --------------------------------------------------------------------------------
def model_reader():
    import torch

    class Tiny(torch.nn.Module):
        """Cost = sigmoid of the patch's weighted mean colour; 6 features (mean and mean^2)."""

        def __init__(self):
            super().__init__()
            self.w = torch.nn.Parameter(torch.tensor([0.5, 0.25, 0.125]))

        def features(self, x):
            return x.float().mean(dim=(2, 3)) / 255.0

        def forward(self, x):
            return torch.sigmoid((self.features(x) * self.w).sum(1) * 4.0 - 1.0)

        @torch.jit.export
        def embed(self, x):
            f = self.features(x)
            return torch.cat([f, f * f], 1)

    meta = {"format_version": 1, "input": "uint8 RGB [B, 3, H, W]", "output": "cost [B] in [0, 1]",
            "embedding_dim": 6, "patch_px": 16, "patch_m": 0.5, "px_per_m": 32.0, "method": "fuzz-seed",
            "preference_order": "dark > bright"}
    d = os.path.join(HERE, "corpus", "fuzz_model_reader")
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "valid_model.pt")
    torch.jit.save(torch.jit.script(Tiny().eval()), path, _extra_files={"metadata.json": json.dumps(meta)})
    # The same model with the novelty contract (cost_of_features, novelty_bank_features): its bank is
    # the features of grey patches 40..120, so grey is known and saturated colour novel.

    class TinyNovelty(Tiny):
        def __init__(self):
            super().__init__()
            g = torch.arange(40.0, 121.0, 4.0) / 255.0
            self.register_buffer("bank", torch.stack([g, g, g, g * g, g * g, g * g], 1))

        @torch.jit.export
        def cost_of_features(self, f):
            return torch.sigmoid((f[:, :3] * self.w).sum(1) * 4.0 - 1.0)

        @torch.jit.export
        def novelty_bank_features(self):
            return self.bank

    nmeta = dict(meta, method="fuzz-novelty", novelty={"k": 2, "threshold": 0.05, "quantile": 0.99})
    torch.jit.save(torch.jit.script(TinyNovelty().eval()), os.path.join(d, "novelty_model.pt"),
                   _extra_files={"metadata.json": json.dumps(nmeta)})
    # metadata.json variants (inputs that do not start with "PK" are the metadata of the seed model)
    write("fuzz_model_reader", "meta_valid.json", json.dumps(meta).encode())
    write("fuzz_model_reader", "meta_minimal.json", b'{"format_version": 1, "patch_px": 16, "patch_m": 0.5, '
                                                    b'"embedding_dim": 6}')
    write("fuzz_model_reader", "meta_types.json", b'{"format_version": "1", "patch_px": 16.5, "patch_m": [0.5]}')
    write("fuzz_model_reader", "meta_numbers.json", b'{"format_version": 1, "patch_px": 512, "patch_m": 1e-300, '
                                                    b'"embedding_dim": -6, "px_per_m": 0}')


# --- bag reader ----------------------------------------------------------------------------------
def bag_reader():
    import rosbag
    import rospy
    from geometry_msgs.msg import TransformStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CompressedImage, Imu, JointState
    from tf2_msgs.msg import TFMessage
    sys.path.insert(0, os.path.join(ROOT, "_build", "devel", "lib", "python3", "dist-packages"))
    try:
        from sterling.msg import TerrainLabel
    except ImportError:
        TerrainLabel = None
    import cv2
    import numpy as np
    jpg = cv2.imencode(".jpg", np.full((8, 8, 3), 100, np.uint8))[1].tobytes()

    def messages():
        for i in range(6):
            t = rospy.Time(100, 10_000_000 * i)
            imu = Imu()
            imu.header.stamp, imu.header.frame_id = t, "base_link"
            imu.linear_acceleration.z = 9.81
            imu.orientation.w = 1.0
            yield "/imu/data", imu, t
            if i % 2 == 0:
                odom = Odometry()
                odom.header.stamp, odom.header.frame_id, odom.child_frame_id = t, "odom", "base_link"
                odom.pose.pose.position.x = 0.1 * i
                yield "/odom", odom, t
                tf = TransformStamped()
                tf.header.stamp, tf.header.frame_id, tf.child_frame_id = t, "odom", "base_link"
                tf.transform.rotation.w = 1.0
                yield "/tf", TFMessage([tf]), t
            if i % 3 == 0:
                img = CompressedImage()
                img.header.stamp, img.header.frame_id, img.format, img.data = t, "camera_optical", "jpeg", jpg
                yield "/camera/image_raw/compressed", img, t
                js = JointState()
                js.header.stamp, js.name, js.position = t, ["a", "b"], [0.1, 0.2]
                yield "/joint_states", js, t
                if TerrainLabel is not None:
                    yield "/sim/terrain", TerrainLabel(header=js.header, id=2, name="grass", overlay=""), t

    # Structured seeds (fuzz_bag_reader.cpp's layout): flags, then type, topic, sec, nsec, length, bytes.
    order = ["sensor_msgs/Imu", "sensor_msgs/JointState", "sensor_msgs/CompressedImage", "sensor_msgs/Image",
             "sensor_msgs/CameraInfo", "sensor_msgs/LaserScan", "nav_msgs/Odometry", "geometry_msgs/PoseStamped",
             "tf2_msgs/TFMessage", "sterling/FootStates", "sterling/TerrainLabel", "sterling/TerrainMap"]
    topics = {"/imu/data": 0, "/camera/image_raw/compressed": 1, "/odom": 2, "/tf": 3}

    def record(topic, msg, t):
        buf = io.BytesIO()
        msg.serialize(buf)
        data = buf.getvalue()
        return (u8(order.index(msg._type)) + u8(topics.get(topic, 0)) + struct.pack("<IIH", t.secs, t.nsecs, len(data))
                + data)

    msgs = list(messages())
    for name, flags in (("plain", 0x00 | (4 << 3)), ("bz2_small_chunks", 0x01), ("lz4", 0x02 | (2 << 3))):
        write("fuzz_bag_reader", name, u8(flags) + b"".join(record(*m) for m in msgs))
    write("fuzz_bag_reader", "one_odometry", u8(0) + record(*[m for m in msgs if m[0] == "/odom"][0]))
    # Whole bag files, for STERLING_FUZZ_RAW_BAGS=1 (not a corpus: rosbag itself crashes on damaged ones).
    d = os.path.join(HERE, "raw_bags", "seeds")
    os.makedirs(d, exist_ok=True)
    for name, compression in (("plain.bag", "none"), ("bz2.bag", "bz2"), ("lz4.bag", "lz4")):
        with rosbag.Bag(os.path.join(d, name), "w", compression=compression, chunk_threshold=1024) as bag:
            for topic, msg, t in msgs:
                bag.write(topic, msg, t)


def preference_order():
    """Operator orders as typed: cluster ids, terrain names (the 0x20 bit names the clusters), ties,
    spaces, and the faults the parser must refuse."""
    for name, how, text in (("ids", 0x0d, "2>0=3>1"), ("names", 0x2d, "sidewalk>grass=dirt>bush"),
                            ("spaces", 0x0d, " 1 = 0 > 2>3 "), ("unknown", 0x2d, "sidewalk=red_bricks>grass>dirt=bush"),
                            ("twice", 0x0d, "0>1>0>2>3"), ("empty_tier", 0x0d, "0>>1=2=3"), ("big_id", 0x0d, "0>1>2>3>999999")):
        centers = b"".join(bytes([0x10, 0x40 * i & 0xff, 0x80]) for i in range(((how >> 2) & 7) + 1) for _ in range((how & 3) + 1))
        write("fuzz_preference_order", name, bytes([how]) + centers + text.encode())


TARGETS = {
    "fuzz_preference_order": preference_order,
    "fuzz_camera_bev": camera_bev,
    "fuzz_spectral_window": spectral_window,
    "fuzz_viewpoint_buffer": viewpoint_buffer,
    "fuzz_costmap_tiler": costmap_tiler,
    "fuzz_arc_planner": arc_planner,
    "fuzz_navigator": navigator,
    "fuzz_image_check": image_check,
    "fuzz_model_reader": model_reader,
    "fuzz_bag_reader": bag_reader,
}

if __name__ == "__main__":
    for t in sys.argv[1:] or TARGETS:
        TARGETS[t]()
        print(f"{t}: {len(os.listdir(os.path.join(HERE, 'corpus', t)))} seeds")
