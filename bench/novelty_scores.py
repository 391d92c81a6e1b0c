#!/usr/bin/python3
"""Novelty scores per terrain of an exported STERLING model (the costmap's ~costmap/novelty): BEV
squares rendered by the simulator's camera at seeded random poses of a world (as the costmap nodelet
tiles them), scored against the model's bank of training features and calibrated threshold (score > 1:
novel, costed ~costmap/novel_cost); the measurement is sterling.bench.novelty.novelty_by_terrain.

    /usr/bin/python3 bench/novelty_scores.py --model sterling.pt [--world env_sand] [--frames 60] [--seed 0]
        [--out scores.json]
"""
import argparse
import json
import os
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="exported TorchScript model with a novelty bank")
    ap.add_argument("--robot", default="spot")
    ap.add_argument("--world", default="env_sand")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", help="JSON file for the numbers")
    args = ap.parse_args(argv)

    import torch
    from tqdm import tqdm

    from sterling.allocator import tune_allocator_for_inference
    from sterling.bench.novelty import novelty_by_terrain
    from sterling.export import check_exported
    from sterling.robot import load_robot
    from sterling.sim.world import World

    tune_allocator_for_inference()
    torch.set_num_threads(args.threads)
    model, meta = check_exported(args.model)
    bar = tqdm(total=args.frames, desc="frames", unit="frame", disable=not sys.stderr.isatty())
    try:
        result = novelty_by_terrain(model, meta, load_robot(args.robot), World(args.world), args.frames, args.seed,
                                    progress=lambda k, n: bar.update(1))
    except ValueError as e:
        sys.exit(f"{args.model}: {e}")
    bar.close()
    result["model"] = os.path.abspath(args.model)
    print(f"{result['world']}, {args.frames} frames, seed {args.seed}; k = {result['k']}, threshold at the "
          f"{result['quantile']} quantile of held-out patches")
    for n, r in sorted(result["per_terrain"].items(), key=lambda kv: kv[1]["mean_score"]):
        print(f"  {n:16s} {r['squares']:6d} squares: score mean {r['mean_score']:.3f}, p99 {r['p99_score']:.3f}, "
              f"novel {100 * r['novel_share']:.1f} %; nearest clusters' terrains "
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in list(r["nearest_cluster_terrain"].items())[:3]))
    if args.out:
        from sterling.io import atomic_write_text

        atomic_write_text(args.out, json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
