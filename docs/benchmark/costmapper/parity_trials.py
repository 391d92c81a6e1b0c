"""Drives trial 0 of each world with one exported model through bench.trial.run_trial (seed 0, 90 s
limit, threads 1); prints one JSON line per trial (the trajectory as a SHA-1 of its float32 points).
Run under two trees (old CostSource: Python torch; new: sterling._model) and compare."""
import hashlib, json, sys
import numpy as np
from sterling.bench.trial import method_cost_source, run_trial, trial_start
from sterling.robot import load_robot
from sterling.sim.world import World

model, order = sys.argv[1], sys.argv[2]
robot = load_robot("spot")
out = []
for env_i, env in enumerate(["env1", "env2", "env3", "env4", "env5", "env6", "env_sand"]):
    try:
        world = World(env)
    except Exception as e:
        print(env, "skip", e, file=sys.stderr); continue
    for method in ("sterling", "sterling-novelty", "sterling-runtime"):
        start, sim_seed = trial_start(world, 0, env_i, 0)
        src = method_cost_source(method, robot, model, order=order, threads=1)
        r = run_trial(world, robot, src, start, sim_seed, 90.0)
        d = {"env": env, "method": method, "reached": r["reached"], "time": round(r["time"], 6),
             "length": r["length"], "frames": r["frames"], "novel": src.novel_cells,
             "on": {k: round(v, 6) for k, v in sorted(r["distance_on"].items())},
             "traj": hashlib.sha1(r["trajectory"].tobytes()).hexdigest()[:12]}
        print(json.dumps(d), flush=True)
