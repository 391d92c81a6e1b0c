#!/usr/bin/python3
"""How closely the dense costmap (~costmap/stride_px 16: the model's fully convolutional dense() over
the whole BEV) matches the per-patch costs of the same 0.5 m squares (each square cut out and costed
alone by forward(), as tiling does). The difference is the convolutions' zero padding: a patch costed
alone sees zeros around its border, the same square inside the whole BEV sees its neighbours.

    /usr/bin/python3 bench/dense_agreement.py --model sterling.pt [--world campus] [--frames 30] [--seed 0]
        [--out agreement.json]

Frames are rendered by the simulator's camera at random poses of the world (seeded), warped by the
core's BevProjector with the robot's BEV (config/spot.yaml); every square the camera saw at least
min_valid_fraction of is compared. Prints mean, 99th percentile and max |dense - per-patch|, split by
squares seen whole and squares at the edge of the camera's view, and the share of squares whose
cost moves by more than 0.1 (about the gap between adjacent preference tiers).
"""
import argparse
import json
import os
import sys

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="exported TorchScript model with a dense mode")
    ap.add_argument("--robot", default="spot")
    ap.add_argument("--world", default="campus")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--stride", type=int, default=16, help="px between the compared squares")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", help="JSON file for the numbers")
    args = ap.parse_args(argv)

    import torch
    from tqdm import tqdm

    import sterling._core as core
    from sterling.allocator import tune_allocator_for_inference
    from sterling.export import check_exported
    from sterling.robot import load_robot
    from sterling.sim.camera import CameraSim
    from sterling.sim.world import World

    tune_allocator_for_inference()
    torch.set_num_threads(args.threads)
    model, meta = check_exported(args.model)
    if not meta.get("dense_stride_px"):
        sys.exit(f"{args.model}: no dense mode (dense_stride_px missing): export it again with this version")
    robot, world = load_robot(args.robot), World(args.world)
    cam = CameraSim(robot, np.random.default_rng(args.seed))
    rng = np.random.default_rng(args.seed + 1)
    projector = core.BevProjector(robot.camera.model(), robot.bev_spec())
    min_valid = robot.patch["min_valid_fraction"]
    tiler = core.CostmapTiler(robot.bev_spec(), meta["patch_px"], min_valid, args.stride)
    px = meta["patch_px"]
    m = 6.0  # m inside the world's extent, so the BEV sees ground, not the world's edge
    lo, hi = (world.x_min + m, world.y_min + m), (world.x_max - m, world.y_max - m)
    empty = tiler.assemble([], [])
    centres = np.array([empty.cell_centre(k // tiler.cols, k % tiler.cols) for k in range(tiler.rows * tiler.cols)])
    half = 0.5 * px / robot.bev_spec().resolution - 0.05  # m, the square's corners, just inside
    offsets = [(0.0, 0.0), (half, half), (half, -half), (-half, half), (-half, -half)]
    diffs, whole, terrain, dense_all, patch_all = [], [], [], [], []
    for k in tqdm(range(args.frames), desc="frames", unit="frame", disable=not sys.stderr.isatty()):
        pose = (rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(-np.pi, np.pi))
        bev, valid = projector.warp(cam.render(world, pose, (0, 0, 0), 1.0 * k, 0.1))
        with torch.no_grad():
            dense = tiler.assemble_dense(model.dense(torch.from_numpy(tiler.whole_image(bev, True)))[0].numpy(),
                                         int(meta["dense_stride_px"]), valid).cost.ravel()
            chw, cells = tiler.tile(bev, valid, True)
            per_patch = model(torch.from_numpy(chw)).numpy()
        if not len(cells):
            continue
        diffs.append(np.abs(dense[cells] - per_patch))
        dense_all.append(dense[cells])
        patch_all.append(per_patch)
        seen = (chw.reshape(len(cells), 3, -1).max(axis=1) > 0).mean(axis=1)  # share of non-black pixels
        whole.append(seen >= 0.999)
        # The terrain of squares that lie on one terrain (centre and corners agree), else -1.
        c, s_ = np.cos(pose[2]), np.sin(pose[2])
        ids = np.array([[world.label_at(pose[0] + c * (bx + ox) - s_ * (by + oy), pose[1] + s_ * (bx + ox) + c * (by + oy))
                         for ox, oy in offsets] for bx, by in centres[cells]])
        terrain.append(np.where((ids == ids[:, :1]).all(axis=1), ids[:, 0], -1))
    d, w = np.concatenate(diffs), np.concatenate(whole)
    t, dn, pp = np.concatenate(terrain), np.concatenate(dense_all), np.concatenate(patch_all)
    names = world.library.names
    per_terrain = {names[i]: {"squares": int((t == i).sum()), "per_patch_mean": float(pp[t == i].mean()),
                              "dense_mean": float(dn[t == i].mean()), "mean_abs_diff": float(d[t == i].mean())}
                   for i in sorted(set(t.tolist()) - {-1}) if (t == i).sum() >= 20}
    order_pp = sorted(per_terrain, key=lambda n: per_terrain[n]["per_patch_mean"])
    order_dn = sorted(per_terrain, key=lambda n: per_terrain[n]["dense_mean"])

    def stats(x):
        return {"squares": int(len(x)), "mean": float(x.mean()) if len(x) else None,
                "p99": float(np.percentile(x, 99)) if len(x) else None, "max": float(x.max()) if len(x) else None,
                "share_above_0.1": float((x > 0.1).mean()) if len(x) else None}

    result = {"model": os.path.abspath(args.model), "world": args.world, "frames": args.frames, "seed": args.seed,
              "stride_px": args.stride, "patch_px": px, "all": stats(d), "seen_whole": stats(d[w]),
              "edge_of_view": stats(d[~w]), "per_terrain": per_terrain,
              "terrain_order_per_patch": order_pp, "terrain_order_dense": order_dn,
              "pearson": float(np.corrcoef(dn, pp)[0, 1])}
    for name in ("all", "seen_whole", "edge_of_view"):
        s = result[name]
        if s["squares"]:
            print(f"{name:13s} {s['squares']:6d} squares: |dense - per-patch| mean {s['mean']:.4f}, p99 {s['p99']:.4f}, "
                  f"max {s['max']:.4f}; {100 * s['share_above_0.1']:.2f}% above 0.1")
    for n in order_pp:
        r = per_terrain[n]
        print(f"  {n:12s} {r['squares']:6d} squares on one terrain: mean cost per-patch {r['per_patch_mean']:.3f}, "
              f"dense {r['dense_mean']:.3f}, mean |diff| {r['mean_abs_diff']:.3f}")
    print(f"terrains by mean cost, per-patch: {' < '.join(order_pp)}")
    print(f"terrains by mean cost, dense:     {' < '.join(order_dn)}")
    print(f"correlation of dense and per-patch costs over all squares: {result['pearson']:.3f}")
    if args.out:
        from sterling.io import atomic_path

        with atomic_path(args.out) as tmp:
            with open(tmp, "w") as f:
                json.dump(result, f, indent=1)
    return result


if __name__ == "__main__":
    main()
