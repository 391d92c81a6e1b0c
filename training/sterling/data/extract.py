"""`extract`: rosbags -> dataset shards (one per bag) of multi-viewpoint patches and IPT spectra.

All featurization is the C++ core's (`sterling._core`): the BEV warp, the viewpoint buffer and its
patch extraction, the spectral window and the IPT channels of each message, i.e. the code the
runtime nodelets run. This module only reads bags and writes arrays.

A shard is a folder `<bag name>.shard/` (written under a temporary name, then renamed, so a shard
that exists is complete; its patches go to disk as they are cut, so memory does not grow with the
bag's length): `meta.json`, `patches.npy` (P, px, px, 3) uint8 RGB, `patch_offsets.npy`
(N + 1,), `psd_<stream>.npy` (N, bins, channels) float32, `pose.npy` (N, 3) odometry x, y, yaw,
`stamp.npy` (N,), `speed.npy` (N,), `label.npy` (N,) int16 ground-truth terrain id or -1,
`overlay.npy` (N,) bool (leaves on top), `n_patches.npy` (N,).
"""
import array
import bisect
import dataclasses
import hashlib
import json
import logging
import math
import os
import re
import shutil
import time

import cv2
import numpy as np

import sterling._core as core

from ..config import dataclass_from_dict
from ..io import folder_beside, publish_folder
from ..jobs import map_jobs

log = logging.getLogger("sterling.extract")

TERRAIN_TOPIC = "/sim/terrain"
TERRAIN_MAP_TOPIC = "/sim/terrain_map"
SHARD_FORMAT = 2  # 2: meta.json has "config_digest" (what it was extracted with: config_digest())

# The message type each topic must carry (the nodelets subscribe to the same).
STREAM_TYPES = {"imu": ("sensor_msgs/Imu",), "legs": ("sensor_msgs/JointState",), "feet": ("sterling/FootStates",)}
IMAGE_TYPES = ("sensor_msgs/Image", "sensor_msgs/CompressedImage")


class ExtractError(RuntimeError):
    """A bag cannot be extracted; the message names the bag and the fault."""


class NoSampleError(ExtractError):
    """A readable bag that yields no sample (the message says why): with other bags that do, a
    warning; the last piece of a split recording is often shorter than skip_start."""


@dataclasses.dataclass
class ExtractOptions:
    skip_start: float = 5.0  # s at the start of a bag that are not sampled (authors' code: 5 s)
    sample_spacing: float = 0.2  # m of travel between samples
    min_patches: int = 2  # samples with fewer viewpoints are dropped (paper: 2 to 20)
    max_patches: int = 20  # viewpoints stored per sample at most (newest first)
    label_tolerance: float = 0.1  # s, ground-truth label must be this close to the sample

    @classmethod
    def from_dict(cls, d):
        opts = dataclass_from_dict(cls, d, "extraction")
        if not (opts.sample_spacing > 0 and opts.skip_start >= 0 and opts.label_tolerance > 0):
            raise ValueError(f"extraction.sample_spacing and label_tolerance must be > 0 and skip_start >= 0, got "
                             f"{opts.sample_spacing}, {opts.label_tolerance}, {opts.skip_start}")
        if not 1 <= opts.min_patches <= opts.max_patches:
            raise ValueError(f"extraction needs 1 <= min_patches <= max_patches, got {opts.min_patches} and "
                             f"{opts.max_patches}")
        return opts


# The IPT channels are the core's (core/ipt_channels.hpp), as the IPT nodelet packs them: which
# values of each message, in which order, and when a message is refused.

def imu_channels(msg):
    w, a = msg.angular_velocity, msg.linear_acceleration
    return core.imu_channels((w.x, w.y, w.z), (a.x, a.y, a.z))


def joint_channels(msg, joints):
    """(values, status, why) of a JointState for the legs stream (core.pack_joints): status 'ok',
    'size_mismatch', 'missing_joint' or 'other_publisher' (none of the leg joints: an arm's message on
    the same topic, skipped)."""
    status, values, why = core.pack_joints(msg.name, msg.position, msg.velocity, msg.effort, joints)
    return values, status, why


def feet_channels(msg):
    """(values, why) of a FootStates for the feet stream (core.pack_feet): by name when the message
    names its feet."""
    return core.pack_feet(msg.names, [(p.x, p.y, p.z) for p in msg.position], msg.penetration_mean,
                          msg.penetration_std)


def decode_image(msg, topic):
    """BGR uint8 image of a sensor_msgs/Image or CompressedImage; None (with a reason) if unusable.
    Checked by the BEV nodelet's rules (core image_check) before decoding: a truncated JPEG, which
    OpenCV decodes "successfully" with grey padding, is refused as the robot refuses it; the raw
    encodings are the nodelet's, mono8 as grey in three channels as the nodelet passes it on."""
    if hasattr(msg, "format"):  # CompressedImage
        data = bytes(msg.data)
        try:
            fmt, width, height = core.inspect_compressed_image(data)
        except ValueError as e:
            return None, f"{topic}: compressed image refused (format {msg.format!r}, {len(data)} bytes): {e}"
        if width * height > core.DEFAULT_MAX_IMAGE_PIXELS:
            return None, f"{topic}: {fmt} of {width} x {height} px is larger than {core.DEFAULT_MAX_IMAGE_PIXELS} px"
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        return (img, None) if img is not None else (None, f"{topic}: undecodable {msg.format!r} image")
    enc = msg.encoding
    channels = core.camera_encoding_channels(enc)
    if channels == 0:
        return None, f"{topic}: unsupported encoding {enc!r} ({core.accepted_camera_encodings()})"
    why = core.check_raw_image_layout(msg.width, msg.height, msg.step, channels, len(msg.data))
    if why:
        return None, f"{topic}: {enc} image refused: {why}"
    a = np.frombuffer(msg.data, np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
    a = a[:, : msg.width * channels].reshape(msg.height, msg.width, channels)
    conv = {"rgb8": cv2.COLOR_RGB2BGR, "mono8": cv2.COLOR_GRAY2BGR, "rgba8": cv2.COLOR_RGBA2BGR, "bgra8": cv2.COLOR_BGRA2BGR}
    return (cv2.cvtColor(a, conv[enc]) if enc in conv else a.copy()), None


def _T_from_tf(tf):
    t, q = tf.transform.translation, tf.transform.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, (t.x, t.y, t.z)
    return T


class OdomTrack:
    """Odometry poses by stamp, interpolated at any time inside the track."""

    def __init__(self):
        self.t, self.p = [], []

    def add(self, t, x, y, yaw):
        if self.t and t <= self.t[-1]:
            return
        self.t.append(t)
        self.p.append((x, y, yaw))

    def at(self, t, max_gap=0.2):
        i = bisect.bisect_left(self.t, t)
        if i == 0 or i == len(self.t):
            if self.t and abs(self.t[min(i, len(self.t) - 1)] - t) < 1e-6:
                return self.p[min(i, len(self.t) - 1)]
            return None
        t0, t1 = self.t[i - 1], self.t[i]
        if t1 - t0 > max_gap:
            return None
        a = (t - t0) / (t1 - t0)
        (x0, y0, h0), (x1, y1, h1) = self.p[i - 1], self.p[i]
        dh = (h1 - h0 + math.pi) % (2 * math.pi) - math.pi
        return (x0 + a * (x1 - x0), y0 + a * (y1 - y0), h0 + a * dh)


def shard_path(out_dir, bag_path):
    return os.path.join(out_dir, os.path.splitext(os.path.basename(bag_path))[0] + ".shard")


def config_digest(robot, options):
    """What a shard was extracted with: the parts of the robot config `extract` reads, and the
    options. A shard of other ones is not "done" (a re-run after fixing the YAML skipped every bag);
    an edit elsewhere in the file (the planner's, the costmap's, a comment) changes nothing."""
    cam = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in dataclasses.asdict(robot.camera).items()}
    used = {"kind": robot.kind, "base_frame": robot.base_frame, "camera": cam, "bev": robot.bev, "patch": robot.patch,
            "viewpoints": robot.viewpoints, "ipt_window": robot.ipt_window, "ipt_params": robot.ipt_params,
            "streams": {n: dataclasses.asdict(s) for n, s in robot.streams.items()}, "joints": robot.joints,
            "odometry": [robot.odom_topic, robot.odom_rate], "options": dataclasses.asdict(options)}
    return hashlib.sha256(json.dumps(used, sort_keys=True).encode()).hexdigest()


def extract_bag(bag_path, robot, out_dir, options=None, progress=None):
    """Extracts one bag into `<out_dir>/<bag>.shard`; returns the shard's meta dict.

    Raises ExtractError (naming the bag) for unreadable bags, missing required topics, topics of the
    wrong message type, and bags that yield no sample (with the main reason)."""
    import rosbag

    options = options or ExtractOptions()
    t_start = time.time()
    try:
        bag = rosbag.Bag(bag_path, "r")
    except Exception as exc:  # rosbag raises several unrelated types for damaged files
        hint = " (rosbag reindex repairs a bag whose recording was cut off)" if "unindexed" in str(exc).lower() else ""
        raise ExtractError(f"{bag_path}: cannot open the bag ({type(exc).__name__}: {exc}){hint}") from None
    try:
        info = bag.get_type_and_topic_info().topics
        cam = robot.camera
        image_topic = cam.topic + "/compressed" if cam.topic + "/compressed" in info else cam.topic
        required = {"camera": image_topic, "odometry": robot.odom_topic}
        required.update({f"IPT stream '{s.name}'": s.topic for s in robot.streams.values()})
        missing = [f"{what} ({topic})" for what, topic in required.items() if topic not in info or info[topic].message_count == 0]
        if missing:
            raise ExtractError(f"{bag_path}: no messages for {', '.join(missing)} (robot config {robot.path})")
        expected = {image_topic: IMAGE_TYPES, robot.odom_topic: ("nav_msgs/Odometry",)}
        expected.update({s.topic: STREAM_TYPES[s.name] for s in robot.streams.values()})
        for topic, types in expected.items():
            if info[topic].msg_type not in types:
                raise ExtractError(f"{bag_path}: {topic} carries {info[topic].msg_type}, expected {' or '.join(types)} "
                                   f"(robot config {robot.path})")
        writer = ShardWriter(shard_path(out_dir, bag_path))
        try:
            result = _extract(bag, bag_path, robot, image_topic, writer, options, progress, info)
        except BaseException:
            writer.abort()  # no half-written shard: its private folder goes
            raise
    except ExtractError:
        raise
    except Exception as exc:
        raise ExtractError(f"{bag_path}: extraction failed ({type(exc).__name__}: {exc})") from exc
    finally:
        bag.close()
    result["seconds"] = time.time() - t_start
    return result


class _Faults:
    """Counts of what was skipped, with the first detailed reason of each kind, for the log and the
    error a bag without samples gets."""

    def __init__(self):
        self.count, self.first = {}, {}

    def add(self, kind, why=None):
        self.count[kind] = self.count.get(kind, 0) + 1
        if why and kind not in self.first:
            self.first[kind] = why

    def get(self, kind):
        return self.count.get(kind, 0)

    def text(self, kind):
        return f"{kind} {self.count[kind]}" + (f" ({self.first[kind]})" if kind in self.first else "")


def measured_rate(stamps):
    """Hz of a stream: messages per second of recording, not counting gaps longer than 10 median
    periods (a pause is not a lower rate; a driver that drops one message in five is: the median
    period alone would not see it). None with fewer than 10 distinct stamps."""
    t = np.unique(np.asarray(stamps, np.float64))
    if len(t) < 10:
        return None
    dt = np.diff(t)
    typical = float(np.median(dt))
    span = float(dt[dt <= 10.0 * typical].sum())
    return int((dt <= 10.0 * typical).sum()) / span if span > 0 else None


def _check_rate(bag_path, what, topic, stamps, configured, measured_rates):
    rate = measured_rate(stamps)
    if rate is None:
        return
    measured_rates[what] = round(rate, 2)
    if abs(rate / configured - 1.0) > 0.1:
        effect = ("odometry gaps up to 4 periods of the configured rate are bridged" if what == "odometry" else
                  "the spectra are computed at the configured rate")
        log.warning("%s: %s (%s) runs at %.1f Hz, the robot config says %.1f Hz (%s): set it to what the robot "
                    "publishes", bag_path, topic, what, rate, configured, effect)


def _check_clock(bag_path, topic, lags, checked):
    """Header stamps later than the time the recorder received them mean another clock (or a
    driver stamping ahead): the patches and spectra are then paired with the wrong instants.
    Checked once per topic (`checked`), from at least 10 messages."""
    if topic in checked or len(lags) < 10:
        return
    checked.add(topic)
    lag = float(np.median(lags))
    if lag < -0.05:
        log.warning("%s: %s is stamped %.2f s ahead of when it was recorded (median): is it on another clock than the "
                    "other topics? Streams are paired by stamp", bag_path, topic, -lag)


def _compose(parent, base_frame, camera_frame):
    """(base_frame <- camera_frame, the child frames of the edges it went through) through their
    lowest common ancestor in `parent` (child -> (parent frame, T parent <- child)), as tf composes
    a lookup; None when the two are not connected."""
    base_frame, camera_frame = base_frame.lstrip("/"), camera_frame.lstrip("/")
    up_from_base, frame, T, seen = {}, base_frame, np.eye(4), set()
    while frame not in seen:  # frame <- base for every ancestor of the base (itself included)
        seen.add(frame)
        up_from_base[frame] = (T, list(seen - {frame}))
        if frame not in parent:
            break
        up, T_up = parent[frame]
        T, frame = T_up @ T, up
    frame, T, used, seen = camera_frame, np.eye(4), [], set()
    while frame not in up_from_base:
        if frame not in parent or frame in seen:
            return None
        seen.add(frame)
        used.append(frame)
        up, T_up = parent[frame]
        T, frame = T_up @ T, up
    T_lca_base, base_side = up_from_base[frame]
    return np.linalg.inv(T_lca_base) @ T, used + base_side


def _static_edges(bag, info):
    """Every /tf_static edge of the bag: child -> (parent frame, T parent <- child)."""
    parent = {}
    if "/tf_static" in info:
        for _, msg, _ in bag.read_messages(topics=["/tf_static"]):
            for tf in msg.transforms:
                parent[tf.child_frame_id.lstrip("/")] = (tf.header.frame_id.lstrip("/"), _T_from_tf(tf))
    return parent


def _static_extrinsics(static, base_frame, camera_frame):
    """base_frame <- camera_frame composed from the /tf_static edges `static` (_static_edges: a chain
    base_link -> body -> camera_link -> optical frame, or any tree holding both), as the BEV nodelet
    looks it up through tf; None when they do not connect them."""
    got = _compose(static, base_frame, camera_frame)
    return None if got is None else got[0]


MOUNT_TOLERANCE = (0.001, 0.1)  # m, deg: a /tf edge that moves less over a bag is a fixed mount


def _tf_extrinsics(bag, info, static, base_frame, camera_frame):
    """(base_frame <- camera_frame, how far it moves over the bag: (m, deg)) from /tf, with this bag's
    /tf_static edges `static` (_static_edges), for drivers that publish the camera's mounting on /tf
    (spot_ros sends the body's camera frames with every tf update); each /tf edge at its first value.
    None when they do not connect the two. The BEV nodelet looks the pose up through tf at each
    image's stamp."""
    if "/tf" not in info:
        return None
    first, moved = {}, {}  # child -> (parent, T, unit quaternion, translation); child -> (m, deg)
    for _, msg, _ in bag.read_messages(topics=["/tf"]):
        for tf in msg.transforms:
            child = tf.child_frame_id.lstrip("/")
            r, t = tf.transform.rotation, tf.transform.translation
            q = np.array([r.w, r.x, r.y, r.z], float)
            if not (np.isfinite(q).all() and np.linalg.norm(q) > 0.5):
                continue  # the nodelet's tf refuses it as well; the camera model checks what is used
            q /= np.linalg.norm(q)
            p = np.array([t.x, t.y, t.z], float)
            if child not in first:
                first[child] = (tf.header.frame_id.lstrip("/"), _T_from_tf(tf), q, p)
                moved[child] = (0.0, 0.0)
                continue
            _, _, q0, p0 = first[child]
            dm = float(np.linalg.norm(p - p0))
            deg = math.degrees(2.0 * math.acos(min(1.0, abs(float(q @ q0)))))
            moved[child] = (max(moved[child][0], dm), max(moved[child][1], deg))
    if not first:
        return None
    parent = {child: (up, T) for child, (up, T, _, _) in first.items()}
    parent.update(static)  # a frame on both: tf2 keeps the static edge, which does not move
    got = _compose(parent, base_frame, camera_frame)
    if got is None:
        return None
    T, used = got
    motion = [moved[c] for c in used if c in moved and c not in static]
    return T, (max((m for m, _ in motion), default=0.0), max((d for _, d in motion), default=0.0))


# rosbag record --split names its pieces NAME_0.bag, NAME_1.bag, ... with -O NAME, and
# PREFIX_<date>_0.bag, PREFIX_<date>_1.bag, ... (each piece its own date) with -o PREFIX or neither.
SPLIT_PIECE = re.compile(r"^(?P<prefix>.*?)_?(?P<date>\d{4}(?:-\d\d){5})?_(?P<n>\d+)\.bag$")
CONTINUATION_GAP = 1.0  # s: a piece starting this close after the previous piece's end continues its recording


def previous_piece(bag_path, start):
    """(path, start time) of the piece of a `rosbag record --split` recording that this bag, starting
    at `start` (s), continues: the piece numbered one lower, of the same prefix and naming, in the same
    folder, that ends within CONTINUATION_GAP s of `start` (the nearest if several do); else None."""
    import rosbag

    m = SPLIT_PIECE.match(os.path.basename(bag_path))
    if not m or int(m["n"]) == 0:
        return None
    folder = os.path.dirname(os.path.abspath(bag_path))
    best = None
    for name in sorted(os.listdir(folder)):
        p = SPLIT_PIECE.match(name)
        if not p or p["prefix"] != m["prefix"] or bool(p["date"]) != bool(m["date"]) or int(p["n"]) != int(m["n"]) - 1:
            continue
        path = os.path.join(folder, name)
        try:
            with rosbag.Bag(path, "r") as b:
                end, prev_start = b.get_end_time(), b.get_start_time()
        except Exception:  # noqa: BLE001 - an unreadable piece is that piece's fault, reported when it is extracted
            continue
        gap = abs(start - end)
        if gap <= CONTINUATION_GAP and (best is None or gap < best[0]):
            best = (gap, path, prev_start)
    return best[1:] if best else None


def _extract(bag, bag_path, robot, image_topic, writer, opt, progress, info):
    cam = robot.camera
    K, T = cam.K, cam.T_base_camera()
    extrinsics_from = intrinsics_from = "robot config"
    # The camera's frame as its images name it (the BEV nodelet places images by header.frame_id).
    camera_frame = cam.frame
    for _, msg, _ in bag.read_messages(topics=[image_topic]):
        camera_frame = msg.header.frame_id or cam.frame
        break
    # A later piece of a split recording continues the earlier one: no skip_start again, and
    # /tf_static (latched: recorded once, in the first piece, unless --repeat-latched) from there.
    previous = previous_piece(bag_path, bag.get_start_time())
    skip_start = 0.0 if previous else opt.skip_start
    static = _static_edges(bag, info)
    T_static = _static_extrinsics(static, robot.base_frame, camera_frame)
    if T_static is not None:
        T, extrinsics_from = T_static, "/tf_static"
    piece = previous
    if piece is not None:
        import rosbag
    while T_static is None and piece is not None:  # back through the pieces, only as far as needed
        with rosbag.Bag(piece[0], "r") as b:
            T_static = _static_extrinsics(_static_edges(b, b.get_type_and_topic_info().topics), robot.base_frame,
                                          camera_frame)
        if T_static is not None:
            T, extrinsics_from = T_static, f"/tf_static of {os.path.basename(piece[0])}"
        piece = previous_piece(*piece)
    if T_static is None:
        got = _tf_extrinsics(bag, info, static, robot.base_frame, camera_frame)
        if got is not None:
            T, (metres, degrees) = got
            extrinsics_from = "/tf"
            if metres > MOUNT_TOLERANCE[0] or degrees > MOUNT_TOLERANCE[1]:
                extrinsics_from = "/tf (first pose of a moving mount)"
                log.warning("%s: the camera's pose on /tf (%s <- %s) moves by up to %.3f m and %.2f deg over the bag (a "
                            "pan-tilt unit?): every image is placed with its first pose, the BEV nodelet follows tf per "
                            "image", bag_path, robot.base_frame, camera_frame, metres, degrees)
    if extrinsics_from == "robot config":
        log.warning("%s: neither /tf_static nor /tf connects %s and %s (the images' frame): the camera pose comes from "
                    "the robot config (camera.position, pitch_deg, yaw_deg); the BEV nodelet will use tf's", bag_path,
                    robot.base_frame, camera_frame)
    rectified = core.is_rectified_topic(cam.topic)  # the BEV nodelet's rule, by the image topic's name
    if cam.info_topic in info:
        for _, msg, _ in bag.read_messages(topics=[cam.info_topic]):
            got = core.intrinsics_from_camera_info(list(msg.K), list(msg.P), list(msg.D), rectified)
            if got["K"][0, 0] > 0 and got["K"][1, 1] > 0:
                K, intrinsics_from = np.asarray(got["K"], float), f"{cam.info_topic} ({got['source']})"
                if (msg.width, msg.height) != (cam.width, cam.height):
                    raise ExtractError(f"{bag_path}: {cam.info_topic} says {msg.width}x{msg.height} px, "
                                       f"the robot config {cam.width}x{cam.height}")
                if got["distorted"] and not rectified:
                    log.warning("%s: %s has lens distortion (D = %s) and %s is not rectified: the BEV assumes an "
                                "undistorted image, so these patches are distorted towards the image's edges; record "
                                "the rectified image (image_proc's image_rect; its P is then used)", bag_path,
                                cam.info_topic, [round(d, 4) for d in msg.D], cam.topic)
            break
    if intrinsics_from == "robot config":
        others = sorted(t for t, v in info.items() if v.msg_type == "sensor_msgs/CameraInfo")
        log.warning("%s: no usable camera_info on %s: the intrinsics come from the robot config (camera.fx, fy, cx, cy)%s",
                    bag_path, cam.info_topic, f"; camera_info topics in the bag: {', '.join(others)}" if others else "")
    projector = core.BevProjector(core.GroundPlaneCamera(K, T, cam.width, cam.height), robot.bev_spec())
    buffer = robot.viewpoint_buffer()
    window = robot.spectral_window()
    stream_index = {s.name: i for i, s in enumerate(robot.streams.values())}
    topic_stream = {s.topic: s.name for s in robot.streams.values()}
    odom = OdomTrack()
    labels = []  # (stamp, id, overlay)
    terrain_names = None
    faults = _Faults()
    measured_rates = {}

    # Odometry and labels first (poses are needed at image times).
    pre = [robot.odom_topic] + ([TERRAIN_TOPIC] if TERRAIN_TOPIC in info else []) + \
          ([TERRAIN_MAP_TOPIC] if TERRAIN_MAP_TOPIC in info else [])
    odom_stamps, lags, clock_checked = [], {}, set()
    for topic, msg, bag_t in bag.read_messages(topics=pre):
        if topic == robot.odom_topic:
            p = msg.pose.pose
            t = msg.header.stamp.to_sec()
            if t == 0.0:
                faults.add("odometry_stamp_0", f"{topic} stamped 0")
                continue
            q = p.orientation
            yaw, why = core.yaw_from_quaternion(q.w, q.x, q.y, q.z)  # the planner's rule
            if yaw is None or not (math.isfinite(p.position.x) and math.isfinite(p.position.y)):
                faults.add("odometry_invalid", f"{topic} at {t:.3f} s: {why or 'non-finite position'} (the planner "
                                               "refuses such odometry)")
                continue
            odom_stamps.append(t)
            lags.setdefault(topic, array.array("d")).append(bag_t.to_sec() - t)
            odom.add(t, p.position.x, p.position.y, yaw)
        elif topic == TERRAIN_TOPIC:
            labels.append((msg.header.stamp.to_sec(), msg.id, bool(msg.overlay)))
        else:
            terrain_names = list(msg.names)
    label_t = [l[0] for l in labels]
    if not odom.t:
        why = next((faults.text(k) for k in ("odometry_invalid", "odometry_stamp_0") if faults.get(k)), "no message")
        raise ExtractError(f"{bag_path}: {robot.odom_topic} has no usable message: {why}")
    _check_rate(bag_path, "odometry", robot.odom_topic, odom_stamps, robot.odom_rate, measured_rates)
    odom_gap = max(0.2, 4.0 / robot.odom_rate)  # s: an image between poses further apart has no pose

    # The IPT streams, read whole (small next to the images) and pushed in stamp order up to each
    # image's stamp: offline every sample is there, so a stream that arrives late in the bag (a
    # driver that buffers) is not "stale" as it would be live.
    # Flat float64 arrays, not lists of Python floats: an hour of Spot's streams is about 65 MB so,
    # four to five times that as lists (measured with tracemalloc on a 10-minute bag: 45 MB as lists).
    raw = {name: (array.array("d"), array.array("d")) for name in robot.streams}
    for topic, msg, bag_t in bag.read_messages(topics=list(topic_stream)):
        name = topic_stream[topic]
        stamp = msg.header.stamp.to_sec()
        if stamp == 0.0:
            faults.add(f"{name}_stamp_0", f"{topic} stamped 0")
            continue
        lags.setdefault(topic, array.array("d")).append(bag_t.to_sec() - stamp)
        status = None
        if name == "imu":
            values, why = imu_channels(msg), None
        elif name == "legs":
            values, status, why = joint_channels(msg, robot.joints)
        else:
            values, why = feet_channels(msg)
        if values is None:
            faults.add("joints_other_publisher" if status == "other_publisher" else f"bad_{name}_message", f"{topic}: {why}")
            continue
        raw[name][0].append(stamp)
        raw[name][1].extend(values)
    samples = {}  # name -> (stamps, values (n, channels)) in stamp order
    for name, (stamps, values) in raw.items():
        topic = robot.streams[name].topic
        if not stamps:
            kinds = [f"{name}_stamp_0", f"bad_{name}_message"] + (["joints_other_publisher"] if name == "legs" else [])
            why = next((faults.text(k) for k in kinds if faults.get(k)), "no message")
            raise ExtractError(f"{bag_path}: IPT stream '{name}' ({topic}) has no usable message: {why}")
        t = np.frombuffer(stamps, np.float64)
        order = np.argsort(t, kind="stable")
        samples[name] = (t[order], np.frombuffer(values, np.float64).reshape(len(t), -1)[order])
        _check_rate(bag_path, name, topic, samples[name][0], robot.streams[name].rate, measured_rates)
    del raw
    pending = {name: 0 for name in samples}
    for topic, values in lags.items():
        _check_clock(bag_path, topic, values, clock_checked)

    out = {k: [] for k in ("pose", "stamp", "speed", "label", "overlay", "n_patches")}
    psd = {name: [] for name in robot.streams}
    ipt_reasons = {}
    t_first = t_last = None
    last_sample_pose = None
    total = info[image_topic].message_count
    done = 0
    image_lags = []
    for topic, msg, stamp in _frames_in_stamp_order(bag, image_topic, max(2, int(round(cam.rate))), faults, image_lags):
        done += 1
        if progress is not None and done % 200 == 0:
            progress(done, total)
        if len(image_lags) >= 50:  # once (_check_clock remembers the topic), early enough to be read
            _check_clock(bag_path, topic, image_lags, clock_checked)
        if t_first is None:
            t_first = stamp
        t_last = stamp
        for name, (st, values) in samples.items():
            k = pending[name]
            while k < len(st) and st[k] <= stamp:
                if window.push(stream_index[name], float(st[k]), values[k]) == "rejected":
                    faults.add(f"bad_{name}_message", f"{robot.streams[name].topic}: sample at {st[k]:.3f} s refused "
                                                      "(non-finite, or a stamp repeated)")
                k += 1
            pending[name] = k
        img, why = decode_image(msg, topic)
        if img is None:
            faults.add("bad_image", why)
            continue
        pose = odom.at(stamp, odom_gap)
        if pose is None:
            faults.add("no_odometry", f"image at {stamp:.3f} s, odometry {odom.t[0]:.3f} .. {odom.t[-1]:.3f} s, gaps up "
                                      f"to {odom_gap:.2f} s bridged")
            continue
        if (img.shape[1], img.shape[0]) != (cam.width, cam.height):
            raise ExtractError(f"{bag_path}: {topic} images are {img.shape[1]}x{img.shape[0]} px, the camera model "
                               f"{cam.width}x{cam.height}")
        # A sample at this pose: the ground under it from the earlier frames, and the IPT window.
        if stamp - t_first >= skip_start and (
                last_sample_pose is None or math.hypot(pose[0] - last_sample_pose[0], pose[1] - last_sample_pose[1]) >= opt.sample_spacing):
            found = buffer.patches_at(pose)
            ws = window.windows(stamp)
            bad = [w for w in ws.values() if w["status"] != "ok"]
            if len(found["patches"]) < opt.min_patches:
                faults.add("few_viewpoints")
            elif bad:
                faults.add("ipt_not_ok", "; ".join(w.get("message") or f"{w['stream']}: {w['status']}" for w in bad))
                for w in bad:
                    ipt_reasons[f"{w['stream']}:{w['status']}"] = ipt_reasons.get(f"{w['stream']}:{w['status']}", 0) + 1
            else:
                k = min(len(found["patches"]), opt.max_patches)
                writer.append_patches(found["patches"][:k][..., ::-1])  # BGR -> RGB, to disk as they come
                for s in robot.streams:
                    psd[s].append(ws[s]["psd"].astype(np.float32))
                out["pose"].append(pose)
                out["stamp"].append(stamp)
                prev = odom.at(stamp - 0.5, odom_gap)
                out["speed"].append(math.hypot(pose[0] - prev[0], pose[1] - prev[1]) / 0.5 if prev else 0.0)
                out["n_patches"].append(k)
                lid, overlay = -1, False
                if labels:
                    j = bisect.bisect_left(label_t, stamp)
                    best = min((c for c in (j - 1, j) if 0 <= c < len(labels)), key=lambda c: abs(label_t[c] - stamp))
                    if abs(label_t[best] - stamp) <= opt.label_tolerance:
                        lid, overlay = labels[best][1], labels[best][2]
                out["label"].append(lid)
                out["overlay"].append(overlay)
                last_sample_pose = pose
        bev, valid = projector.warp(img)
        buffer.add(stamp, pose, bev, valid)

    n = len(out["stamp"])
    if n == 0:
        raise NoSampleError(f"{bag_path}: no sample: {_why_no_sample(faults, odom, t_first, t_last, opt, skip_start)}")
    if faults.count:
        log.info("%s: skipped %s", bag_path, "; ".join(faults.text(k) for k in faults.count))
    meta = {
        "bag": os.path.abspath(bag_path), "robot": robot.name, "robot_config": robot.path, "samples": n,
        "patch_px": robot.patch["px"], "patch_m": robot.patch["m"], "bev": robot.bev,
        "streams": {s.name: {"topic": s.topic, "rate": s.rate, "channels": s.channels, "bins": window.bin_count(s.name),
                             "window_length": window.window_length(s.name)} for s in robot.streams.values()},
        "terrain_names": terrain_names, "skipped": dict(faults.count), "skipped_first": dict(faults.first),
        "ipt_not_ok": ipt_reasons, "measured_rates": measured_rates,
        "extrinsics_from": extrinsics_from, "extrinsics_tried": EXTRINSICS_TRIED, "intrinsics_from": intrinsics_from, "camera_frame": camera_frame,
        "continues": os.path.basename(previous[0]) if previous else None, "skip_start": skip_start,
        "options": dataclasses.asdict(opt), "image_topic": image_topic,
        "config_digest": config_digest(robot, opt), "format": SHARD_FORMAT,
    }
    arrays = {
        "patch_offsets": np.concatenate([[0], np.cumsum(out["n_patches"])]).astype(np.int64),
        "pose": np.array(out["pose"], np.float64).reshape(-1, 3),
        "stamp": np.array(out["stamp"], np.float64),
        "speed": np.array(out["speed"], np.float32),
        "label": np.array(out["label"], np.int16),
        "overlay": np.array(out["overlay"], bool),
        "n_patches": np.array(out["n_patches"], np.int16),
    }
    for s, v in psd.items():
        arrays[f"psd_{s}"] = np.stack(v)
    writer.publish(meta, arrays)
    return meta


def _frames_in_stamp_order(bag, topic, depth, faults, lags):
    """The camera's messages as (topic, msg, stamp) in header-stamp order: a reorder buffer of
    `depth` frames (about 1 s) sorts a driver's local disorder, which live would clear the viewpoint
    buffer at every step back. A frame still older than one already given is skipped and counted;
    stamps of 0 are skipped and counted."""
    import heapq

    heap, newest, seq = [], None, 0

    def release():
        nonlocal newest
        stamp, _, msg = heapq.heappop(heap)
        if newest is not None and stamp == newest:
            faults.add("image_repeated", f"{topic}: a second frame stamped {stamp:.3f} s")
            return None
        if newest is not None and stamp < newest:
            faults.add("image_out_of_order", f"{topic}: frame at {stamp:.3f} s after {newest:.3f} s")
            return None
        newest = stamp
        return topic, msg, stamp

    for _, msg, bag_t in bag.read_messages(topics=[topic]):
        stamp = msg.header.stamp.to_sec()
        if stamp == 0.0:
            faults.add("image_stamp_0", f"{topic} stamped 0")
            continue
        lags.append(bag_t.to_sec() - stamp)
        heapq.heappush(heap, (stamp, seq, msg))  # seq: messages are not comparable
        seq += 1
        if len(heap) > depth:
            out = release()
            if out is not None:
                yield out
    while heap:
        out = release()
        if out is not None:
            yield out


def _why_no_sample(faults, odom, t_first, t_last, opt, skip_start):
    """The main reason a bag gave no sample, in the user's terms."""
    if t_first is None:
        return faults.text("image_stamp_0") if faults.get("image_stamp_0") else "no image"
    span = t_last - t_first
    path = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(odom.p, odom.p[1:]))
    kinds = [k for k in ("bad_image", "no_odometry", "ipt_not_ok", "few_viewpoints") if faults.get(k)]
    if kinds:
        main = max(kinds, key=faults.get)
        hint = {"few_viewpoints": f"the robot drove {path:.1f} m; a sample needs its ground seen from "
                                  f"{opt.min_patches} earlier viewpoints",
                "no_odometry": "the odometry does not cover the images' stamps (another clock?)",
                "ipt_not_ok": "the IPT window was incomplete at every sample",
                "bad_image": "no image could be used"}[main]
        return f"{hint}; skipped {'; '.join(faults.text(k) for k in faults.count)}"
    if span < skip_start:
        return (f"the images span {span:.1f} s, and sampling starts {skip_start:g} s into the bag "
                "(extract.skip_start)")
    return (f"the robot drove {path:.2f} m in {span:.1f} s of images (a sample every {opt.sample_spacing:g} m of "
            "travel after skip_start): it must move")


class NpyAppender:
    """A .npy file of rows (one dtype and row shape) written as they come: numpy's own header, which
    numpy pads so that the row count can grow in place (numpy.lib.format.GROWTH_AXIS_MAX_DIGITS), is
    rewritten with the final count on close, so that a shard's patches (about 1 GB per hour of driving)
    never have to be held in memory at once. The file is the one np.save writes."""

    def __init__(self, path, dtype, row_shape):
        self.path, self.dtype, self.row_shape, self.rows = path, np.dtype(dtype), tuple(row_shape), 0
        self.file = open(path, "wb")
        self._write_header()
        self.header_bytes = self.file.tell()

    def _write_header(self):
        np.lib.format.write_array_header_1_0(self.file, {"descr": np.lib.format.dtype_to_descr(self.dtype),
                                                         "fortran_order": False, "shape": (self.rows, *self.row_shape)})

    def append(self, rows):
        rows = np.ascontiguousarray(rows, self.dtype)
        if rows.shape[1:] != self.row_shape:
            raise ValueError(f"{self.path}: rows of shape {rows.shape[1:]}, the file holds {self.row_shape}")
        self.file.write(rows.data)
        self.rows += rows.shape[0]

    def close(self):
        self.file.seek(0)
        self._write_header()
        written = self.file.tell()
        self.file.close()
        if written != self.header_bytes:  # a numpy without the growth padding: the header ran into the rows
            raise ValueError(f"{self.path}: the .npy header grew from {self.header_bytes} to {written} bytes")


class ShardWriter:
    """Writes a shard folder atomically: everything goes into a private folder beside `path`
    (`.NAME.shard.XXXX.PID.part`, made at the first write), which takes the shard's name only when
    complete (publish); on any error (abort) it is removed, and a shard already at `path` stays as it
    was. Patches are streamed to disk as samples come (NpyAppender); the small arrays are written at
    publish. A folder a killed run left (its PID no longer running: SIGKILL, the OOM killer, a power
    cut) is removed when the shard is written again."""

    def __init__(self, path):
        self.path, self.tmp, self.patches = path, None, None

    def _folder(self):
        if self.tmp is None:
            _remove_stale_parts(self.path)
            self.tmp = folder_beside(self.path, f".{os.getpid()}.part")
        return self.tmp

    def append_patches(self, patches):
        if self.patches is None:
            self.patches = NpyAppender(os.path.join(self._folder(), "patches.npy"), np.uint8, patches.shape[1:])
        self.patches.append(patches)

    def abort(self):
        if self.patches is not None and not self.patches.file.closed:
            self.patches.file.close()
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)

    def publish(self, meta, arrays):
        path, tmp = self.path, self._folder()
        old = None  # where the shard this one replaces was moved aside, while it is there
        try:
            if self.patches is not None:
                self.patches.close()
            for k, a in arrays.items():
                np.save(os.path.join(tmp, k + ".npy"), np.ascontiguousarray(a))
            with open(os.path.join(tmp, "meta.json"), "w") as f:
                json.dump(meta, f, indent=1)
            publish_folder(tmp)
            if os.path.exists(path):
                # The old shard is moved aside before the new one takes its name and deleted after, so
                # that an interruption leaves the old or the new shard at `path`, never neither.
                aside = folder_beside(path, ".old")
                os.rmdir(aside)
                old = aside
                os.rename(path, old)
            os.rename(tmp, path)
        except BaseException:
            if old is not None and os.path.isdir(old) and not os.path.exists(path):
                os.rename(old, path)  # the new shard never took its place: the old one goes back
            self.abort()
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _remove_stale_parts(path):
    """Removes the private folders of `path`'s shard (`.NAME.shard.XXXX.PID.part`) whose process is
    no longer running; those of a live process (another extraction of the same bag) are left alone."""
    parent, base = os.path.dirname(os.path.abspath(path)), os.path.basename(path)
    try:
        names = os.listdir(parent)
    except OSError:
        return
    for name in names:
        if not (name.startswith(f".{base}.") and name.endswith(".part")):
            continue
        pid = name[: -len(".part")].rsplit(".", 1)[-1]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            log.info("%s: removing %s, left by a run that was killed (pid %s)", path, name, pid)
            shutil.rmtree(os.path.join(parent, name), ignore_errors=True)
        except OSError:
            pass  # PermissionError: alive, another user's


def write_shard(path, meta, arrays):
    """Writes a shard folder of in-memory arrays atomically (ShardWriter)."""
    ShardWriter(path).publish(meta, arrays)


def extract_bags(bags, robot, out_dir, options=None, overwrite=False, progress_factory=None, workers=1,
                 bag_done=None):
    """Extracts every bag (resumable: a finished shard is skipped). Returns (done, failed, empty):
    shard paths; (bag, fault) of bags that could not be extracted; (bag, reason) of bags that were
    read but gave no sample (NoSampleError: no shard; tried again on the next run).

    With workers > 1 and more than one bag to extract, the bags are extracted in that many
    processes (the shards are the same) and `bag_done(done, total)` is called after each (bags
    skipped as done count); else `progress_factory(i, bag)` gives each bag its progress callback.
    Two bags that would write the same shard (the same file name in different folders) are refused
    before any work: the second would have been skipped as done."""
    targets = {}
    for bag in bags:
        target = shard_path(out_dir, bag)
        if target in targets:
            raise ValueError(f"{targets[target]} and {bag} would both be extracted to {target}: rename one, or "
                             "extract them to separate --out folders")
        targets[target] = bag
    done, failed, empty, todo = [], [], [], []
    digest = config_digest(robot, options or ExtractOptions())
    for i, (target, bag) in enumerate(targets.items()):  # in the order of `bags`
        if os.path.isdir(target) and not overwrite:
            meta = _shard_meta(target)
            earlier = meta.get("config_digest")
            if earlier is not None and earlier != digest:
                fault = (f"{target} exists but was extracted with another robot config or other options than "
                         f"{robot.path} and these: --overwrite redoes it, or extract to another --out")
                log.error("[%d/%d] %s", i + 1, len(bags), fault)
                failed.append((bag, fault))
                continue
            moved = _continuation_changed(meta, bag) or _extrinsics_may_change(meta, bag)
            if moved is None:
                log.info("[%d/%d] %s: shard exists, skipped", i + 1, len(bags), target)
                done.append(target)
                continue
            log.info("[%d/%d] %s: %s: extracted again", i + 1, len(bags), target, moved)
        todo.append((i, bag))
    parallel = workers > 1 and len(todo) > 1
    jobs = [(i, bag, robot, out_dir, options, None if parallel else progress_factory) for i, bag in todo]
    for i, bag, meta, fault in map_jobs(_extract_job, jobs, workers):
        if isinstance(fault, NoSampleError):
            log.warning("[%d/%d] %s", i + 1, len(bags), fault)
            empty.append((bag, str(fault)))
        elif fault is not None:
            log.error("[%d/%d] %s", i + 1, len(bags), fault)
            failed.append((bag, str(fault)))
        else:
            target = shard_path(out_dir, bag)
            log.info("[%d/%d] %s: %d samples in %.1f s (skipped: %s)", i + 1, len(bags), target, meta["samples"],
                     meta["seconds"], ", ".join(f"{k} {v}" for k, v in meta["skipped"].items() if v) or "none")
            done.append(target)
        if parallel and bag_done is not None:
            bag_done(len(done) + len(failed) + len(empty), len(bags))
    return sorted(done), sorted(failed), sorted(empty)


def _continuation_changed(meta, bag_path):
    """None when a finished shard (its `meta`) was extracted with the split-recording context the bag
    has now (which piece it continues, if any: it sets skip_start and may give the camera pose); else
    what changed. Only bags named like a later piece are opened."""
    m = SPLIT_PIECE.match(os.path.basename(bag_path))
    if not meta or not m or int(m["n"]) == 0:  # an unreadable meta.json: named by the dataset reader
        return None
    import rosbag

    try:
        with rosbag.Bag(bag_path, "r") as b:
            start = b.get_start_time()
    except Exception:  # noqa: BLE001 - a damaged bag is named where it is read
        return None
    had = meta.get("continues")
    now = previous_piece(bag_path, start)
    now = os.path.basename(now[0]) if now else None
    return None if now == had else f"it continues {now or 'no earlier piece'} now, {had or 'none'} when extracted"


EXTRINSICS_TRIED = ["/tf_static", "/tf"]  # where extract looks for the camera pose, in order (meta.json)


def _extrinsics_may_change(meta, bag_path):
    """Why a finished shard is extracted again for its camera pose: it was placed with the robot
    config's pose by an extract that did not look at /tf yet (before 2026-12-24), and the bag has /tf;
    else None."""
    if not meta or meta.get("extrinsics_from") != "robot config" or "/tf" in meta.get("extrinsics_tried", []):
        return None
    import rosbag

    try:
        with rosbag.Bag(bag_path, "r") as b:
            has_tf = "/tf" in b.get_type_and_topic_info().topics
    except Exception:  # noqa: BLE001 - a damaged bag is named where it is read
        return None
    return "its camera pose came from the robot config and the bag's /tf may give it" if has_tf else None


def _shard_meta(shard):
    """A finished shard's meta.json as a dict; {} when it cannot be read (a damaged shard is named by
    the dataset reader, with its fault). Shards of format 1 have no config_digest."""
    try:
        with open(os.path.join(shard, "meta.json")) as f:
            meta = json.load(f)
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def _extract_job(job):
    """One bag of `extract_bags` (a job of `map_jobs`): (index, bag, meta or None, fault or None)."""
    i, bag, robot, out_dir, options, progress_factory = job
    progress = progress_factory(i, bag) if progress_factory else None
    try:
        return i, bag, extract_bag(bag, robot, out_dir, options, progress=progress), None
    except NoSampleError as exc:
        return i, bag, None, exc
    except ExtractError as exc:
        return i, bag, None, str(exc)
    finally:
        if progress is not None and hasattr(progress, "close"):
            progress.close()
