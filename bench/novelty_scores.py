#!/usr/bin/python3
"""Novelty scores per terrain of an exported STERLING model (the costmap's ~costmap/novelty): BEV
squares rendered by the simulator's camera at seeded random poses of a world (as the costmap nodelet
tiles them), scored against the model's bank of training features and calibrated threshold (score > 1:
novel, costed ~costmap/novel_cost); the measurement is sterling.bench.novelty.novelty_by_terrain.

    /usr/bin/python3 bench/novelty_scores.py --model sterling.pt [--world env_sand] [--frames 60] [--seed 0]
        [--out scores.json]
"""
import sys


def main(argv=None):
    from sterling.bench.frames import frame_tool_parser, run_frame_tool
    from sterling.bench.novelty import novelty_by_terrain

    args = frame_tool_parser(__doc__, "exported TorchScript model with a novelty bank", "env_sand", 60).parse_args(argv)
    result = run_frame_tool(args, novelty_by_terrain, needs=lambda meta: None if meta.get("novelty") else
                            "no novelty bank: export it again with this version")
    print(f"{result['world']}, {args.frames} frames, seed {args.seed}; k = {result['k']}, threshold at the "
          f"{result['quantile']} quantile of held-out patches")
    for n, r in sorted(result["per_terrain"].items(), key=lambda kv: kv[1]["mean_score"]):
        print(f"  {n:16s} {r['squares']:6d} squares: score mean {r['mean_score']:.3f}, p99 {r['p99_score']:.3f}, "
              f"novel {100 * r['novel_share']:.1f} %; nearest clusters' terrains "
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in list(r["nearest_cluster_terrain"].items())[:3]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
