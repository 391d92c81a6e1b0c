#!/usr/bin/python3
"""Runtime speed, side by side in one run: the C++ pipeline steps (runtime_bench, the nodelets'
code) and a per-frame Python/PyTorch implementation of the same costmap step (tiling + model).

    /usr/bin/python3 bench/runtime_bench.py [--model sterling.pt] [--frames 40] [--threads 2]

Without --model an untrained model of the same architecture is exported (the speed is the same).
"""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np
import torch

import sterling._core as core
from sterling.export import export_model, load_exported
from sterling.models import UtilityHead, VisualEncoder
from sterling.robot import load_robot
from sterling.sim.camera import CameraSim
from sterling.sim.world import World


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model")
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--world", default="campus")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp()
    model_path = args.model
    if not model_path:
        model_path = os.path.join(tmp, "model.pt")
        torch.manual_seed(0)
        export_model(VisualEncoder().eval(), UtilityHead().eval(), model_path, {"patch_px": 64, "patch_m": 0.5,
                     "method": "bench"}, np.zeros((2, 64, 64, 3), np.uint8))
    robot, world = load_robot("spot"), World(args.world)
    cam = CameraSim(robot, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    frames = [cam.render(world, (rng.uniform(5, 35), rng.uniform(5, 35), rng.uniform(-3, 3)), (0, 0, 0), 1.0 * k, 0.1)
              for k in range(args.frames)]
    path = os.path.join(tmp, "frames.bin")
    np.stack(frames).tofile(path)
    exe = os.path.join(os.environ.get("STERLING_BUILD", os.path.join(os.path.dirname(__file__), "..", "_build")),
                       "devel", "lib", "sterling", "runtime_bench")
    out = subprocess.run([exe, model_path, path, str(len(frames)), str(args.threads)], capture_output=True, text=True,
                         check=True).stdout
    print(out.rstrip().rsplit("\n", 1)[0])
    cpp_ms = float(out.strip().splitlines()[-1].split()[1])

    # The same costmap step in Python/PyTorch: numpy tiling of the core's BEV + the TorchScript forward.
    torch.set_num_threads(args.threads)
    model, meta = load_exported(model_path)
    proj = core.BevProjector(robot.camera.model(), robot.bev_spec())
    px = meta["patch_px"]
    times = []
    for k, f in enumerate(frames):
        bev, valid = proj.warp(f)
        t0 = time.perf_counter()
        h, w = valid.shape
        cells = valid.reshape(h // px, px, w // px, px).transpose(0, 2, 1, 3).reshape(-1, px * px)
        keep = (cells > 0).mean(axis=1) >= 0.5
        tiles = bev[..., ::-1].reshape(h // px, px, w // px, px, 3).transpose(0, 2, 4, 1, 3).reshape(-1, 3, px, px)[keep]
        with torch.no_grad():
            cost = model(torch.from_numpy(np.ascontiguousarray(tiles)))
        grid = np.full(len(keep), -1.0, np.float32)
        grid[keep] = cost.numpy()
        if k:
            times.append(1000 * (time.perf_counter() - t0))
    py_ms = float(np.median(times))
    print(f"costmap step, Python/PyTorch per frame: {py_ms:.2f} ms; C++ costmap nodelet step: {cpp_ms:.2f} ms; "
          f"ratio {py_ms / cpp_ms:.2f}x")


if __name__ == "__main__":
    main()
