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


def main(argv=None):
    from sterling.bench.dense import dense_agreement
    from sterling.bench.frames import frame_tool_parser, run_frame_tool

    ap = frame_tool_parser(__doc__, "exported TorchScript model with a dense mode", "campus", 30)
    ap.add_argument("--stride", type=int, default=16, help="px between the compared squares")
    args = ap.parse_args(argv)
    result = run_frame_tool(
        args, lambda *a, **k: dense_agreement(*a, stride=args.stride, **k),
        needs=lambda meta: None if meta.get("dense_stride_px") else
        "no dense mode (dense_stride_px missing): export it again with this version")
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
    return result


if __name__ == "__main__":
    main()
