#!/usr/bin/python3
"""How closely the dense costmap (~costmap/stride_px 16: the model's fully convolutional dense() over
the whole BEV) matches the per-patch costs of the same 0.5 m squares (each square cut out and costed
alone by forward(), as tiling does); the measurement is sterling.bench.dense.dense_agreement.

    /usr/bin/python3 bench/dense_agreement.py --model sterling.pt [--world campus] [--frames 30] [--seed 0]
        [--out agreement.json]

Frames are rendered by the simulator's camera at seeded random poses of the world, warped by the
core's BevProjector with the robot's BEV (config/spot.yaml); every square the camera saw at least
min_valid_fraction of is compared. Prints mean, 99th percentile and max |dense - per-patch|, split by
squares seen whole and squares at the edge of the camera's view, the share of squares whose cost
moves by more than 0.1 (about the gap between adjacent preference tiers), and the mean cost per
terrain both ways.
"""
import argparse
import json
import os
import sys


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

    from sterling.allocator import tune_allocator_for_inference
    from sterling.bench.dense import dense_agreement
    from sterling.export import check_exported
    from sterling.robot import load_robot
    from sterling.sim.world import World

    tune_allocator_for_inference()
    torch.set_num_threads(args.threads)
    model, meta = check_exported(args.model)
    if not meta.get("dense_stride_px"):
        sys.exit(f"{args.model}: no dense mode (dense_stride_px missing): export it again with this version")
    bar = tqdm(total=args.frames, desc="frames", unit="frame", disable=not sys.stderr.isatty())
    result = dense_agreement(model, meta, load_robot(args.robot), World(args.world), args.frames, args.seed,
                             stride=args.stride, progress=lambda k, n: bar.update(1))
    bar.close()
    result["model"] = os.path.abspath(args.model)
    for name in ("all", "seen_whole", "edge_of_view"):
        s = result[name]
        if s["squares"]:
            print(f"{name:13s} {s['squares']:6d} squares: |dense - per-patch| mean {s['mean']:.4f}, p99 {s['p99']:.4f}, "
                  f"max {s['max']:.4f}; {100 * s['share_above_0.1']:.2f}% above 0.1")
    for n in result["terrain_order_per_patch"]:
        r = result["per_terrain"][n]
        print(f"  {n:16s} {r['squares']:6d} squares on one terrain: mean cost per-patch {r['per_patch_mean']:.3f}, "
              f"dense {r['dense_mean']:.3f}, mean |diff| {r['mean_abs_diff']:.3f}")
    print(f"terrains by mean cost, per-patch: {' < '.join(result['terrain_order_per_patch'])}")
    print(f"terrains by mean cost, dense:     {' < '.join(result['terrain_order_dense'])}")
    print(f"correlation of dense and per-patch costs over all squares: {result['pearson']:.3f}")
    print(f"for scale, |dense - per-patch cost of the square one patch to the right|: mean {result['neighbour_mean']:.4f}")
    if args.out:
        from sterling.io import atomic_path

        with atomic_path(args.out) as tmp:
            with open(tmp, "w") as f:
                json.dump(result, f, indent=1)
    return result


if __name__ == "__main__":
    main()
