#!/usr/bin/python3
"""Extraction featurization: the C++ core (sterling._core, what `extract` uses) against a plain
Python/NumPy/OpenCV/SciPy implementation of the same steps, side by side on the same decoded bag.

    /usr/bin/python3 bench/extract_bench.py BAG [--robot spot]

Both paths do, per camera frame: the BEV warp, the viewpoint buffer update, and at each sample the
patches of the ground under the robot from every buffered frame plus the 2 s IPT spectra of every
stream. Bag reading and JPEG decoding are done once, before timing (they are the same for both).
The Python path exists only here, as the yardstick: the package never re-implements featurization.
"""
import argparse
import math
import time

import cv2
import numpy as np
import scipy.signal

import sterling._core as core
from sterling.data.extract import JointOrder, OdomTrack, decode_image, feet_channels, imu_channels, _quat_yaw
from sterling.robot import load_robot


def load(bag_path, robot):
    import rosbag

    cam = robot.camera
    topics = {cam.topic + "/compressed": "camera", robot.odom_topic: "odom"}
    topics.update({s.topic: s.name for s in robot.streams.values()})
    odom, frames, ipt = OdomTrack(), [], {s: [] for s in robot.streams}
    jo = JointOrder(robot.joints)
    with rosbag.Bag(bag_path) as bag:
        for topic, msg, _ in bag.read_messages(topics=list(topics)):
            kind, t = topics[topic], msg.header.stamp.to_sec()
            if kind == "odom":
                p = msg.pose.pose
                odom.add(t, p.position.x, p.position.y, _quat_yaw(p.orientation))
            elif kind == "camera":
                frames.append((t, decode_image(msg, topic)[0]))
            else:
                v = imu_channels(msg) if kind == "imu" else (jo(msg) if kind == "legs" else feet_channels(msg))[0]
                ipt[kind].append((t, v))
    return odom, frames, ipt


def run_core(robot, odom, frames, ipt, spacing=0.2):
    proj = core.BevProjector(robot.camera.model(), robot.bev_spec())
    buf = robot.viewpoint_buffer()
    win = robot.spectral_window()
    streams = {k: (np.array([t for t, _ in v]), np.array([x for _, x in v], float)) for k, v in ipt.items()}
    cursor = {k: 0 for k in streams}
    last, n = None, 0
    for t, img in frames:
        for k, (ts, xs) in streams.items():
            j = np.searchsorted(ts, t, side="right")
            if j > cursor[k]:
                win.push_many(k, ts[cursor[k]:j], xs[cursor[k]:j])
                cursor[k] = j
        pose = odom.at(t)
        if pose is None:
            continue
        if last is None or math.hypot(pose[0] - last[0], pose[1] - last[1]) >= spacing:
            buf.patches_at(pose)
            win.windows(t)
            last, n = pose, n + 1
        bev, valid = proj.warp(img)
        buf.add(t, pose, bev, valid)
    return n


def run_python(robot, odom, frames, ipt, spacing=0.2):
    cam, spec = robot.camera, robot.bev
    H = core.bev_homography(cam.K, cam.T_base_camera(), spec["resolution"], spec["x_min"], spec["x_max"], spec["half_width"])
    W, Hh = int(round(2 * spec["half_width"] * spec["resolution"])), int(round((spec["x_max"] - spec["x_min"]) * spec["resolution"]))
    valid = cv2.warpPerspective(np.full((cam.height, cam.width), 255, np.uint8), H, (W, Hh), flags=cv2.INTER_NEAREST)
    res, px, side = spec["resolution"], robot.patch["px"], robot.patch["m"]
    g2b = np.array([[0, -res, spec["half_width"] * res], [-res, 0, spec["x_max"] * res], [0, 0, 1.0]])
    k = px / side
    p2l = np.array([[0, -1 / k, side / 2 - 0.5 / k], [-1 / k, 0, side / 2 - 0.5 / k], [0, 0, 1.0]])
    mat = lambda p: np.array([[math.cos(p[2]), -math.sin(p[2]), p[0]], [math.sin(p[2]), math.cos(p[2]), p[1]], [0, 0, 1.0]])
    frames_buf = []
    streams = {k2: (np.array([t for t, _ in v]), np.array([x for _, x in v], float)) for k2, v in ipt.items()}
    last, n = None, 0
    for t, img in frames:
        pose = odom.at(t)
        if pose is None:
            continue
        if last is None or math.hypot(pose[0] - last[0], pose[1] - last[1]) >= spacing:
            for fp, bev, val in reversed(frames_buf):
                if math.hypot(fp[0] - pose[0], fp[1] - pose[1]) > 2.0:
                    continue
                M = g2b @ np.linalg.inv(mat(fp)) @ mat(pose) @ p2l
                v = cv2.warpPerspective(val, M, (px, px), flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP)
                p = cv2.warpPerspective(bev, M, (px, px), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
                p[v == 0] = 0
            for name, s in robot.streams.items():
                ts, xs = streams[name]
                j = np.searchsorted(ts, t, side="right")
                m = int(round(robot.ipt_window * s.rate))
                if j >= m:
                    scipy.signal.periodogram(xs[j - m:j], s.rate, axis=0)
            last, n = pose, n + 1
        bev = cv2.warpPerspective(img, H, (W, Hh), flags=cv2.INTER_LINEAR)
        if not frames_buf or math.hypot(frames_buf[-1][0][0] - pose[0], frames_buf[-1][0][1] - pose[1]) >= 0.1:
            frames_buf.append((pose, bev, valid))
            frames_buf = [f for f in frames_buf[-20:] if math.hypot(f[0][0] - pose[0], f[0][1] - pose[1]) <= 2.0]
    return n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bag")
    ap.add_argument("--robot", default="spot")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    robot = load_robot(args.robot)
    odom, frames, ipt = load(args.bag, robot)
    t0 = time.perf_counter()
    n_core = run_core(robot, odom, frames, ipt)
    t_core = time.perf_counter() - t0
    t0 = time.perf_counter()
    n_py = run_python(robot, odom, frames, ipt)
    t_py = time.perf_counter() - t0
    print(f"{len(frames)} frames, {n_core} samples (python path {n_py}), one OpenCV thread:")
    print(f"  C++ core (sterling._core)   {t_core:7.2f} s   {len(frames) / t_core:7.1f} frames/s")
    print(f"  plain Python/OpenCV/SciPy   {t_py:7.2f} s   {len(frames) / t_py:7.1f} frames/s")
    print(f"  ratio: the core is {t_py / t_core:.2f}x faster")


if __name__ == "__main__":
    main()
