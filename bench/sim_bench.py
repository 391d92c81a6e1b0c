#!/usr/bin/python3
"""Simulator speed, measured side by side in one run (no timed tests; see README "Benchmarks").

    taskset -c 0 /usr/bin/python3 bench/sim_bench.py [--minutes 1] [--world campus]

Prints the median time to render one default-size camera frame on one core (the core's ground
renderer alone, then with lighting and noise, then JPEG encoding), and how many times faster than
real time a bag is generated, each against its target (frame < 5 ms, bag > 10x real time).
"""
import argparse
import os
import tempfile
import time

import cv2
import numpy as np

import sterling._core as core
from sterling.robot import load_robot
from sterling.sim.camera import CameraSim
from sterling.sim.rosio import write_bag
from sterling.sim.simulator import Simulator, TeleopPolicy
from sterling.sim.world import World


def median_ms(fn, n=60):
    fn()  # warm up
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1000.0 * float(np.median(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--world", default="campus")
    ap.add_argument("--robot", default="spot")
    ap.add_argument("--minutes", type=float, default=1.0)
    args = ap.parse_args()
    cv2.setNumThreads(1)  # the core and the Python side share this OpenCV
    world, robot = World(args.world), load_robot(args.robot)
    tex = world.texture()
    cam_model = robot.camera.model()
    renderer = core.GroundRenderer()
    rng = np.random.default_rng(0)
    poses = [(rng.uniform(world.x_min + 2, world.x_max - 2), rng.uniform(world.y_min + 2, world.y_max - 2),
              rng.uniform(-3, 3)) for _ in range(64)]
    it = iter(range(10 ** 9))
    render_core = median_ms(lambda: renderer.render(cam_model, tex, poses[next(it) % 64]))
    cam = CameraSim(robot, np.random.default_rng(1))
    frame = [None]

    def full():
        frame[0] = cam.render(world, poses[next(it) % 64], (0.01, -0.01, 0.0), 5.0, 0.1)

    render_full = median_ms(full)
    jpeg = median_ms(lambda: cam.encode(frame[0]))
    print(f"camera frame {robot.camera.width}x{robot.camera.height}, one core, median of 60:")
    print(f"  core GroundRenderer.render      {render_core:6.2f} ms   target 5 ms: {5.0 / render_core:4.1f}x under")
    print(f"  + lighting, shadows, noise      {render_full:6.2f} ms   target 5 ms: {5.0 / render_full:4.1f}x under")
    print(f"  JPEG encode (quality {robot.camera.jpeg_quality})        {jpeg:6.2f} ms")

    with tempfile.TemporaryDirectory() as d:
        reg = max(world.regions, key=lambda r: r.area) if world.regions else None
        c = reg.polygon.mean(axis=0) if reg is not None else np.array([0.5 * (world.x_min + world.x_max), 0.5 * (world.y_min + world.y_max)])
        sim = Simulator(world, robot, seed=1, start=(c[0], c[1], 0.0))
        policy = TeleopPolicy(world, np.random.default_rng(2))
        t0 = time.perf_counter()
        info = write_bag(os.path.join(d, "bench.bag"), sim, policy, args.minutes * 60.0)
        wall = time.perf_counter() - t0
        size = os.path.getsize(os.path.join(d, "bench.bag")) / 1e6
    ratio = info["duration"] / wall
    print(f"bag generation ({args.world}, {robot.name}, {info['duration']:.0f} s simulated): {wall:.1f} s wall, "
          f"{ratio:.1f}x real time   target 10x: {ratio / 10.0:.2f} of target ({size:.0f} MB, {size / info['duration'] * 60:.0f} MB/min)")


if __name__ == "__main__":
    main()
