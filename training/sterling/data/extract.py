"""`extract`: rosbags -> dataset shards (one per bag) of multi-viewpoint patches and IPT spectra.

All featurization is the C++ core's (`sterling._core`): the BEV warp, the viewpoint buffer and its
patch extraction, and the spectral window, i.e. the code the runtime nodelets run. This module only
reads bags, picks the channels, and writes arrays.

A shard is a folder `<bag name>.shard/` (written under a temporary name, then renamed, so a shard
that exists is complete): `meta.json`, `patches.npy` (P, px, px, 3) uint8 RGB, `patch_offsets.npy`
(N + 1,), `psd_<stream>.npy` (N, bins, channels) float32, `pose.npy` (N, 3) odometry x, y, yaw,
`stamp.npy` (N,), `speed.npy` (N,), `label.npy` (N,) int16 ground-truth terrain id or -1,
`overlay.npy` (N,) bool (leaves on top), `n_patches.npy` (N,).
"""
import bisect
import dataclasses
import json
import logging
import math
import os
import shutil
import time

import cv2
import numpy as np

import sterling._core as core

from ..config import dataclass_from_dict
from ..io import folder_beside, publish_folder
from ..jobs import map_jobs
from ..robot import FEET, LEG_JOINTS

log = logging.getLogger("sterling.extract")

TERRAIN_TOPIC = "/sim/terrain"
TERRAIN_MAP_TOPIC = "/sim/terrain_map"


class ExtractError(RuntimeError):
    """A bag cannot be extracted; the message names the bag and the fault."""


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


def imu_channels(msg):
    return (msg.angular_velocity.x, msg.angular_velocity.y, msg.linear_acceleration.z)


class JointOrder:
    """Maps a JointState's names onto the robot's 12 joints (position, velocity, effort = 36)."""

    def __init__(self):
        self.cache = {}

    def __call__(self, msg):
        names = tuple(msg.name)
        idx = self.cache.get(names)
        if idx is None:
            lookup = {n: i for i, n in enumerate(names)}
            missing = [j for j in LEG_JOINTS if j not in lookup]
            if missing:
                raise ExtractError(f"joint_states lacks joints {missing[:3]}{'...' if len(missing) > 3 else ''}")
            idx = self.cache[names] = [lookup[j] for j in LEG_JOINTS]
        if len(msg.position) != len(names) or len(msg.velocity) != len(names) or len(msg.effort) != len(names):
            return None
        return ([msg.position[i] for i in idx] + [msg.velocity[i] for i in idx] + [msg.effort[i] for i in idx])


def feet_channels(msg):
    if len(msg.position) != len(FEET) or len(msg.penetration_mean) != len(FEET) or len(msg.penetration_std) != len(FEET):
        return None
    out = []
    for k in range(len(FEET)):
        p = msg.position[k]
        out += [p.x, p.y, p.z, msg.penetration_mean[k], msg.penetration_std[k]]
    return out


def decode_image(msg, topic):
    """BGR uint8 image of a sensor_msgs/Image or CompressedImage; None (with a reason) if unusable."""
    if hasattr(msg, "format"):  # CompressedImage
        img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
        return (img, None) if img is not None else (None, f"{topic}: undecodable {msg.format!r} image")
    enc = msg.encoding
    channels = {"rgb8": 3, "bgr8": 3, "mono8": 1, "rgba8": 4, "bgra8": 4}.get(enc)
    if channels is None:
        return None, f"{topic}: unsupported encoding {enc!r} (rgb8, bgr8, mono8, rgba8, bgra8)"
    if msg.step < msg.width * channels or len(msg.data) < msg.step * msg.height:
        return None, f"{topic}: image data shorter than step x height"
    a = np.frombuffer(msg.data, np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
    a = a[:, : msg.width * channels].reshape(msg.height, msg.width, channels)
    conv = {"rgb8": cv2.COLOR_RGB2BGR, "mono8": cv2.COLOR_GRAY2BGR, "rgba8": cv2.COLOR_RGBA2BGR, "bgra8": cv2.COLOR_BGRA2BGR}
    return (cv2.cvtColor(a, conv[enc]) if enc in conv else a.copy()), None


def _quat_yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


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


def extract_bag(bag_path, robot, out_dir, options=None, progress=None):
    """Extracts one bag into `<out_dir>/<bag>.shard`; returns the shard's meta dict.

    Raises ExtractError (naming the bag) for unreadable bags and missing required topics."""
    import rosbag

    options = options or ExtractOptions()
    t_start = time.time()
    try:
        bag = rosbag.Bag(bag_path, "r")
    except Exception as exc:  # rosbag raises several unrelated types for damaged files
        raise ExtractError(f"{bag_path}: cannot open the bag ({type(exc).__name__}: {exc})") from None
    try:
        info = bag.get_type_and_topic_info().topics
        cam = robot.camera
        image_topic = cam.topic + "/compressed" if cam.topic + "/compressed" in info else cam.topic
        required = {"camera": image_topic, "odometry": robot.odom_topic}
        required.update({f"IPT stream '{s.name}'": s.topic for s in robot.streams.values()})
        missing = [f"{what} ({topic})" for what, topic in required.items() if topic not in info or info[topic].message_count == 0]
        if missing:
            raise ExtractError(f"{bag_path}: no messages for {', '.join(missing)} (robot config {robot.path})")
        result = _extract(bag, bag_path, robot, image_topic, out_dir, options, progress, info)
    except ExtractError:
        raise
    except Exception as exc:
        raise ExtractError(f"{bag_path}: extraction failed ({type(exc).__name__}: {exc})") from exc
    finally:
        bag.close()
    result["seconds"] = time.time() - t_start
    return result


def _extract(bag, bag_path, robot, image_topic, out_dir, opt, progress, info):
    cam = robot.camera
    K, T = cam.K, cam.T_base_camera()
    extrinsics_from = intrinsics_from = "robot config"
    if "/tf_static" in info:
        for _, msg, _ in bag.read_messages(topics=["/tf_static"]):
            for tf in msg.transforms:
                if tf.header.frame_id == robot.base_frame and tf.child_frame_id == cam.frame:
                    T, extrinsics_from = _T_from_tf(tf), "/tf_static"
    if cam.info_topic in info:
        for _, msg, _ in bag.read_messages(topics=[cam.info_topic]):
            if msg.K[0] > 0:
                K, intrinsics_from = np.array(msg.K, float).reshape(3, 3), cam.info_topic
                if (msg.width, msg.height) != (cam.width, cam.height):
                    raise ExtractError(f"{bag_path}: {cam.info_topic} says {msg.width}x{msg.height} px, "
                                       f"the robot config {cam.width}x{cam.height}")
            break
    projector = core.BevProjector(core.GroundPlaneCamera(K, T, cam.width, cam.height), robot.bev_spec())
    buffer = robot.viewpoint_buffer()
    window = robot.spectral_window()
    stream_index = {s.name: i for i, s in enumerate(robot.streams.values())}
    topic_stream = {s.topic: s.name for s in robot.streams.values()}
    joint_order = JointOrder()
    odom = OdomTrack()
    labels = []  # (stamp, id, overlay)
    terrain_names = None

    # Odometry and labels first (poses are needed at image times); IPT and images in stamp order.
    pre = [robot.odom_topic] + ([TERRAIN_TOPIC] if TERRAIN_TOPIC in info else []) + \
          ([TERRAIN_MAP_TOPIC] if TERRAIN_MAP_TOPIC in info else [])
    for topic, msg, _ in bag.read_messages(topics=pre):
        if topic == robot.odom_topic:
            p = msg.pose.pose
            odom.add(msg.header.stamp.to_sec(), p.position.x, p.position.y, _quat_yaw(p.orientation))
        elif topic == TERRAIN_TOPIC:
            labels.append((msg.header.stamp.to_sec(), msg.id, bool(msg.overlay)))
        else:
            terrain_names = list(msg.names)
    label_t = [l[0] for l in labels]

    out = {k: [] for k in ("pose", "stamp", "speed", "label", "overlay", "n_patches")}
    psd = {name: [] for name in robot.streams}
    patches = []
    skipped = {"no_odometry": 0, "few_viewpoints": 0, "ipt_not_ok": 0, "bad_image": 0, "bad_ipt_message": 0}
    ipt_reasons = {}
    t_first = None
    last_sample_pose = None
    total = sum(info[t].message_count for t in [image_topic] + list(topic_stream))
    done = 0
    for topic, msg, bag_t in bag.read_messages(topics=[image_topic] + list(topic_stream)):
        done += 1
        if progress is not None and done % 2000 == 0:
            progress(done, total)
        stamp = msg.header.stamp.to_sec()
        if t_first is None:
            t_first = stamp
        name = topic_stream.get(topic)
        if name is not None:
            if name == "imu":
                values = imu_channels(msg)
            elif name == "legs":
                values = joint_order(msg)
            else:
                values = feet_channels(msg)
            if values is None or window.push(stream_index[name], stamp, values) == "rejected":
                skipped["bad_ipt_message"] += 1
            continue
        img, why = decode_image(msg, topic)
        if img is None:
            skipped["bad_image"] += 1
            log.debug("%s", why)
            continue
        pose = odom.at(stamp)
        if pose is None:
            skipped["no_odometry"] += 1
            continue
        if (img.shape[1], img.shape[0]) != (cam.width, cam.height):
            raise ExtractError(f"{bag_path}: {topic} images are {img.shape[1]}x{img.shape[0]} px, the camera model "
                               f"{cam.width}x{cam.height}")
        # A sample at this pose: the ground under it from the earlier frames, and the IPT window.
        if stamp - t_first >= opt.skip_start and (
                last_sample_pose is None or math.hypot(pose[0] - last_sample_pose[0], pose[1] - last_sample_pose[1]) >= opt.sample_spacing):
            found = buffer.patches_at(pose)
            ws = window.windows(stamp)
            bad = [w for w in ws.values() if w["status"] != "ok"]
            if len(found["patches"]) < opt.min_patches:
                skipped["few_viewpoints"] += 1
            elif bad:
                skipped["ipt_not_ok"] += 1
                for w in bad:
                    ipt_reasons[f"{w['stream']}:{w['status']}"] = ipt_reasons.get(f"{w['stream']}:{w['status']}", 0) + 1
            else:
                k = min(len(found["patches"]), opt.max_patches)
                patches.append(found["patches"][:k][..., ::-1])  # BGR -> RGB
                for s in robot.streams:
                    psd[s].append(ws[s]["psd"].astype(np.float32))
                out["pose"].append(pose)
                out["stamp"].append(stamp)
                prev = odom.at(stamp - 0.5)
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
    meta = {
        "bag": os.path.abspath(bag_path), "robot": robot.name, "robot_config": robot.path, "samples": n,
        "patch_px": robot.patch["px"], "patch_m": robot.patch["m"], "bev": robot.bev,
        "streams": {s.name: {"topic": s.topic, "rate": s.rate, "channels": s.channels,
                             "bins": window.bin_count(s.name)} for s in robot.streams.values()},
        "terrain_names": terrain_names, "skipped": skipped, "ipt_not_ok": ipt_reasons,
        "extrinsics_from": extrinsics_from, "intrinsics_from": intrinsics_from,
        "options": dataclasses.asdict(opt), "image_topic": image_topic,
        "format": 1,
    }
    arrays = {
        "patches": np.concatenate(patches) if patches else np.zeros((0, robot.patch["px"], robot.patch["px"], 3), np.uint8),
        "patch_offsets": np.concatenate([[0], np.cumsum(out["n_patches"])]).astype(np.int64),
        "pose": np.array(out["pose"], np.float64).reshape(-1, 3),
        "stamp": np.array(out["stamp"], np.float64),
        "speed": np.array(out["speed"], np.float32),
        "label": np.array(out["label"], np.int16),
        "overlay": np.array(out["overlay"], bool),
        "n_patches": np.array(out["n_patches"], np.int16),
    }
    for s, v in psd.items():
        bins = window.bin_count(s)
        arrays[f"psd_{s}"] = np.stack(v) if v else np.zeros((0, bins, robot.streams[s].channels), np.float32)
    write_shard(shard_path(out_dir, bag_path), meta, arrays)
    return meta


def write_shard(path, meta, arrays):
    """Writes a shard folder atomically (temporary folder, then rename)."""
    tmp = folder_beside(path)
    old = None  # where the shard this one replaces was moved aside, while it is there
    try:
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
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def extract_bags(bags, robot, out_dir, options=None, overwrite=False, progress_factory=None, workers=1,
                 bag_done=None):
    """Extracts every bag (resumable: a finished shard is skipped). Returns (done, failed) lists.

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
    done, failed, todo = [], [], []
    for i, (target, bag) in enumerate(targets.items()):  # in the order of `bags`
        if os.path.isdir(target) and not overwrite:
            log.info("[%d/%d] %s: shard exists, skipped", i + 1, len(bags), target)
            done.append(target)
            continue
        todo.append((i, bag))
    parallel = workers > 1 and len(todo) > 1
    jobs = [(i, bag, robot, out_dir, options, None if parallel else progress_factory) for i, bag in todo]
    for i, bag, meta, fault in map_jobs(_extract_job, jobs, workers):
        if fault is not None:
            log.error("[%d/%d] %s", i + 1, len(bags), fault)
            failed.append((bag, fault))
        else:
            target = shard_path(out_dir, bag)
            log.info("[%d/%d] %s: %d samples in %.1f s (skipped: %s)", i + 1, len(bags), target, meta["samples"],
                     meta["seconds"], ", ".join(f"{k} {v}" for k, v in meta["skipped"].items() if v) or "none")
            done.append(target)
        if parallel and bag_done is not None:
            bag_done(len(done) + len(failed), len(bags))
    return sorted(done), sorted(failed)


def _extract_job(job):
    """One bag of `extract_bags` (a job of `map_jobs`): (index, bag, meta or None, fault or None)."""
    i, bag, robot, out_dir, options, progress_factory = job
    progress = progress_factory(i, bag) if progress_factory else None
    try:
        return i, bag, extract_bag(bag, robot, out_dir, options, progress=progress), None
    except ExtractError as exc:
        return i, bag, None, str(exc)
    finally:
        if progress is not None and hasattr(progress, "close"):
            progress.close()
