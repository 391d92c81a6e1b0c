"""Does novelty scoring make the third fork of trail_km_b likelier? (session 24, a diagnostic, not a
product result). Drives the hike (bench.hike.run_hike, as `sterling hike` does) from 40 m before the
fork at 691.5 m for 60 m, with the STERLING exports of the given training seeds, novelty off and on
(bench.trial.method_cost_source: `sterling`, `sterling-novelty`), at diagnostic simulator seeds
100-104 (no reported hike uses them). Prints one JSON line per run: wrong_fork and off_trail counts,
the cells the costmap scored novel and the frames.

    cd /work && /usr/bin/python3 main/docs/hike/fork_study.py --work runs/hike_work --seeds 0,2 > runs/fork_a.jsonl
"""
import argparse
import json
import os

from sterling.bench.hike import HikeConfig, run_hike
from sterling.bench.trial import method_cost_source
from sterling.robot import load_robot
from sterling.sim.world import World

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--work", required=True, help="the hike's --work folder (seed<T>/models/sterling_r0.pt)")
ap.add_argument("--seeds", default="0,1,2", help="training seeds")
args = ap.parse_args()
cfg = HikeConfig.load(os.path.join(os.path.dirname(os.path.abspath(__file__)), "hike_trail_b.yaml"))
world = World(cfg.world)
robot = load_robot(cfg.robot)
fork = world.trail.fork_at[2]
for t in [int(x) for x in args.seeds.split(",")]:
    model = os.path.join(args.work, f"seed{t}", "models", "sterling_r0.pt")
    for sim_seed in range(100, 105):
        for method in ("sterling", "sterling-novelty"):
            src = method_cost_source(method, robot, model_path=model)
            r = run_hike(world, robot, src, sim_seed, cfg.params, start_s=fork - 40.0, length=60.0)
            reasons = [i[2] for i in r["interventions"]]
            print(json.dumps(dict(t=t, sim=sim_seed, method=method, wrong_fork=reasons.count("wrong_fork"),
                                  off_trail=reasons.count("off_trail"), novel_cells=src.novel_cells, frames=r["frames"],
                                  where=[(round(i[3], 1), round(i[4], 1), i[2]) for i in r["interventions"]])), flush=True)
