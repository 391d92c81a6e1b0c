#!/usr/bin/python3
"""Runtime speed, side by side in one run: the C++ pipeline steps (runtime_bench, the nodelets'
code) and a per-frame Python/PyTorch implementation of the same costmap step (tiling + model), each
with the allocator tuning the product applies (sterling::model::tuneAllocatorForInference,
sterling/allocator.py) and with glibc's defaults, each in a fresh process that has done nothing else
(the defaults' speed depends on what the process did before: see the README's Benchmarks).

    /usr/bin/python3 bench/runtime_bench.py [--model sterling.pt] [--frames 40] [--threads 2]

The C++ step also with OpenBLAS's own thread pool left at its default (sterling::model::limitBlasThreads
not applied; sterling/threads.py is the Python twin).

Then the costmap modes side by side (tuned allocator, the nodelet's model::Costmapper): today's
5 m x +-2.5 m BEV and the full view 8 m x +-4 m (config/spot_fullview.yaml), each tiled (0.5 m cells)
and dense (~costmap/stride_px 16: 0.125 m cells). Without --model an untrained model of the same
architecture is exported (the speed is the same).
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def python_step(model_path, frames_path, n, threads, tune):
    """The costmap step in Python/PyTorch on the frames file: numpy tiling of the core's BEV + the
    TorchScript forward; median ms per frame (the first frame is warm-up)."""
    if tune:
        from sterling.allocator import tune_allocator_for_inference

        tune_allocator_for_inference()
    import torch

    import sterling._core as core
    from sterling.export import load_exported
    from sterling.robot import load_robot
    from sterling.threads import set_torch_threads

    set_torch_threads(threads)  # and OpenBLAS held to one thread, as the C++ step (model::limitBlasThreads)
    frames = np.fromfile(frames_path, np.uint8).reshape(n, 480, 640, 3)
    model, meta = load_exported(model_path)
    robot = load_robot("spot")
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
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model")
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--world", default="campus")
    ap.add_argument("--python-step", nargs=2, metavar=("FRAMES_BIN", "TUNE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.python_step:  # the child process of one Python measurement
        print(python_step(args.model, args.python_step[0], args.frames, args.threads, args.python_step[1] == "1"))
        return

    import torch

    from sterling.export import export_model
    from sterling.models import UtilityHead, VisualEncoder
    from sterling.robot import load_robot
    from sterling.sim.camera import CameraSim
    from sterling.sim.world import World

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
    cpp, py = {}, {}
    for tune in ("1", "0"):
        out = subprocess.run([exe, model_path, path, str(len(frames)), str(args.threads), tune], capture_output=True,
                             text=True, check=True).stdout
        print(out.rstrip().rsplit("\n", 1)[0])
        cpp[tune] = float(out.strip().splitlines()[-1].split()[1])
        child = [sys.executable, os.path.abspath(__file__), "--model", model_path, "--frames", str(len(frames)),
                 "--threads", str(args.threads), "--python-step", path, tune]
        py[tune] = float(subprocess.run(child, capture_output=True, text=True, check=True).stdout.split()[-1])
    # OpenBLAS's own thread pool at its default (model::limitBlasThreads not applied), allocator tuned.
    out = subprocess.run([exe, model_path, path, str(len(frames)), str(args.threads), "1", "0", "5", "2.5", "0"],
                         capture_output=True, text=True, check=True).stdout
    print(out.rstrip().rsplit("\n", 1)[0])
    cpp["blas_pool"] = float(out.strip().splitlines()[-1].split()[1])
    # The alternatives to tuning glibc: Debian's jemalloc and tcmalloc preloaded (glibc left untuned).
    for name, lib, package in (("jemalloc", "libjemalloc.so.2", "libjemalloc2"),
                               ("tcmalloc", "libtcmalloc_minimal.so.4", "libtcmalloc-minimal4")):
        so = os.path.join("/usr/lib/x86_64-linux-gnu", lib)
        if not os.path.exists(so):
            print(f"{name}: {so} not installed (apt install {package}), skipped")
            continue
        out = subprocess.run([exe, model_path, path, str(len(frames)), str(args.threads), "0"], capture_output=True,
                             text=True, check=True, env={**os.environ, "LD_PRELOAD": so}).stdout
        cpp[name] = float(out.strip().splitlines()[-1].split()[1])
    print(f"costmap step, C++ (the nodelet's code): {cpp['1']:.2f} ms tuned allocator, {cpp['0']:.2f} ms glibc "
          f"defaults: tuning {cpp['0'] / cpp['1']:.2f}x faster" +
          "".join(f"; {n} preloaded {cpp[n]:.2f} ms ({cpp['0'] / cpp[n]:.2f}x)" for n in ("jemalloc", "tcmalloc") if n in cpp))
    print(f"costmap step, C++: {cpp['1']:.2f} ms with OpenBLAS held to one thread, {cpp['blas_pool']:.2f} ms with its "
          f"default pool (one spinning worker per core): holding it {cpp['blas_pool'] / cpp['1']:.2f}x faster")
    print(f"costmap step, Python/PyTorch per frame: {py['1']:.2f} ms tuned allocator, {py['0']:.2f} ms glibc "
          f"defaults: tuning {py['0'] / py['1']:.2f}x faster")
    print(f"C++ against Python, both tuned: Python / C++ = {py['1'] / cpp['1']:.2f}x")
    modes = {}
    for view, extent in (("5 m x +-2.5 m", ("5", "2.5")), ("8 m x +-4 m", ("8", "4"))):
        for stride in ("0", "16"):
            out = subprocess.run([exe, model_path, path, str(len(frames)), str(args.threads), "1", stride, *extent],
                                 capture_output=True, text=True, check=True).stdout
            print(out.rstrip().rsplit("\n", 1)[0])
            modes[view, stride] = float(out.strip().splitlines()[-1].split()[1])
    base = modes["5 m x +-2.5 m", "0"]
    print("costmap modes (C++, tuned; ratio = ms / today's tiled 5 m x +-2.5 m):")
    for (view, stride), ms in modes.items():
        what = "tiled, 0.5 m cells" if stride == "0" else f"dense, stride {stride} px (0.125 m cells)"
        print(f"  {view:14s} {what:38s} {ms:7.2f} ms  {1000 / ms:6.1f} Hz  {ms / base:5.2f}x")


if __name__ == "__main__":
    main()
