"""`calibrate`: the planner's terrain weight chosen on the calibration worlds (config/worlds/calib_*,
never Table 1's environments) with the ground-truth demonstration (README: planner calibration)."""
import json
import math
import os
import time

import cv2
import numpy as np

from ..io import atomic_write_text
from ..jobs import default_workers, map_jobs
from ..robot import load_robot
from ..sim.world import World
from .config import ground_truth_costs, ranking_of
from .trial import CostSource, off_best_metres, run_trial, trial_start

CALIBRATION_WORLDS = ["calib_a", "calib_b", "calib_c"]
CALIBRATION_WEIGHTS = [12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0]


def _calibration_job(args):
    world_name, trial, weight, robot_name, seed, time_per_metre, time_extra = args
    cv2.setNumThreads(1)
    world = World.shared(world_name)
    robot = load_robot(robot_name)
    tiers = ranking_of(world, "default")
    start, sim_seed = trial_start(world, seed, CALIBRATION_WORLDS.index(world_name) if world_name in CALIBRATION_WORLDS
                                  else 99, trial)
    limit = time_extra + time_per_metre * float(np.hypot(*(world.evaluation.goal - start[:2])))
    res = run_trial(world, robot, CostSource("demonstration", gt_costs=ground_truth_costs(world, tiers)), start,
                    sim_seed, limit, overrides={"terrain_weight": float(weight)})
    res.pop("trajectory")
    return world_name, trial, weight, res


def choose_weight(weights, acceptable):
    """The centre (in log scale) of the longest run of consecutive acceptable weights: the demonstration
    keeps to the preferred terrain and reaches the goal on either side of it, so a learned cost that is
    somewhat weaker or stronger than the ground truth still works. None when no weight is acceptable."""
    best, run = [], []
    for w, ok in zip(weights, acceptable):
        run = run + [w] if ok else []
        if len(run) > len(best):
            best = run
    if not best:
        return None
    centre = math.exp(0.5 * (math.log(best[0]) + math.log(best[-1])))
    return min(best, key=lambda w: abs(math.log(w) - math.log(centre)))


def calibrate(out_dir, robot="spot", worlds=None, weights=None, trials=3, seed=0, min_traverse=0.5,
              time_per_metre=4.0, time_extra=30.0, workers=None, progress=None):
    """Runs the ground-truth demonstration on the calibration worlds for each terrain weight (alpha and
    everything else as in the robot YAML) and picks the weight (choose_weight). A weight is acceptable
    when every trial reaches the goal and drives at most min_traverse m more off the preferred tier
    than the best weight did on that trial (so an unavoidable crossing, as calib_c's grass gap, is not
    held against any weight). Writes calibration.md / calibration.json; returns (weight, rows)."""
    worlds = worlds or CALIBRATION_WORLDS
    weights = sorted(weights or CALIBRATION_WEIGHTS)
    for w in worlds:
        if w.startswith("env"):
            raise ValueError(f"calibrate: {w} is a benchmark environment; calibrate on other worlds")
    if trials < 1:
        raise ValueError(f"calibrate: trials must be at least 1, got {trials}")
    for w in worlds:  # a config error here, named, rather than in every worker
        World(w)
    load_robot(robot)
    jobs = [(w, k, wt, robot, seed, time_per_metre, time_extra) for w in worlds for k in range(trials) for wt in weights]
    results = []
    t0 = time.monotonic()
    workers = workers or default_workers()
    for r in map_jobs(_calibration_job, jobs, workers):
        results.append(r)
        if progress:
            progress(len(results), len(jobs))
    by = {(w, k, wt): res for w, k, wt, res in results}
    rows = []
    acceptable = []
    for wt in weights:
        ok_all, off, reached, times = True, [], 0, []
        for w in worlds:
            rank = World(w).evaluation.rank("default")
            for k in range(trials):
                trial_runs = [by[(w, k, x)] for x in weights]
                best = min(min((rank.get(t, len(rank)) for t, d in r["distance_on"].items() if d >= min_traverse),
                               default=0) for r in trial_runs)
                floor = min(off_best_metres(r, rank, best) for r in trial_runs if r["reached"]) \
                    if any(r["reached"] for r in trial_runs) else 0.0
                r = by[(w, k, wt)]
                o = off_best_metres(r, rank, best)
                off.append(o)
                times.append(r["time"])
                reached += int(r["reached"])
                ok_all &= bool(r["reached"]) and o <= floor + min_traverse
        acceptable.append(ok_all)
        rows.append({"terrain_weight": wt, "acceptable": ok_all, "reached": f"{reached}/{len(worlds) * trials}",
                     "mean_off_best_m": round(float(np.mean(off)), 2), "max_off_best_m": round(float(np.max(off)), 2),
                     "mean_time_s": round(float(np.mean(times)), 1)})
    chosen = choose_weight(weights, acceptable)
    wall = time.monotonic() - t0
    os.makedirs(out_dir, exist_ok=True)
    md = ["| terrain_weight | acceptable | goal reached | mean m off the preferred tier | max | mean time (s) |",
          "|---|---|---|---|---|---|"]
    md += [f"| {r['terrain_weight']:g} | {'yes' if r['acceptable'] else 'no'} | {r['reached']} | {r['mean_off_best_m']} | "
           f"{r['max_off_best_m']} | {r['mean_time_s']} |" for r in rows]
    md += ["", f"Worlds {', '.join(worlds)}, {trials} trials each (seed {seed}), robot {robot}, the demonstration "
               f"(ground-truth costs); chosen terrain_weight: {chosen if chosen is not None else 'none acceptable'}; "
               f"wall time {wall / 60:.1f} min."]
    atomic_write_text(os.path.join(out_dir, "calibration.md"), "\n".join(md) + "\n")
    atomic_write_text(os.path.join(out_dir, "calibration.json"),
                      json.dumps({"chosen_terrain_weight": chosen, "rows": rows, "worlds": worlds, "trials": trials,
                                  "seed": seed, "robot": robot, "min_traverse": min_traverse, "wall_s": wall}, indent=1))
    return chosen, rows
