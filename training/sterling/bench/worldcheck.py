"""`check-worlds`: is each benchmark environment one where the demonstration keeps to the preferred
terrain (issue 10 item 5)? Drives only the demonstration (the planner on ground-truth costs) from
trial starts of seeds that Table 1 does not use, and judges each trial by itself: it must reach the
goal and drive at most `min_traverse` m on terrains less preferred than the best terrain of its own
route. An environment that fails is a fault of the environment (its layout lets the planner, with
perfect costs, take the less preferred side), to be fixed in the world file before any method is
driven there; Table 1's success rule would otherwise compare methods with a reference that is off
the preferred terrain. No learned model is involved, so the check can run before any training."""
import dataclasses
import json
import os

from ..io import atomic_write_text
from ..sim.world import World
from .config import ranking_of
from .run import run_jobs
from .trial import demonstration_fault

# Trial starts of the check: seeds far from Table 1's (0, 1, 2), so that a world is judged on starts
# the table never drives (and the table's own demonstrations stay a second, separate look).
CHECK_SEEDS = [100, 101, 102]


def check_worlds(cfg, out_dir, seeds=None, workers=None, progress=None):
    """Drives the demonstration of every environment of `cfg` for `seeds` x cfg.trials starts; writes
    worldcheck.md / worldcheck.json into `out_dir` and returns {env name: [faults]} (empty lists: the
    environment passes)."""
    check = dataclasses.replace(cfg, methods=[], seeds=list(seeds or CHECK_SEEDS))
    results, wall = run_jobs(check, {}, workers, progress)
    faults, rows = {}, []
    for i, env in enumerate(check.envs):
        world = World(env.world)
        ranking_of(world, env.variant)
        rank = world.evaluation.rank(env.variant)
        faults[env.name] = []
        for seed in check.seeds:
            for k in range(check.trials):
                demo = results[(i, k, seed)][5]["demonstration"]
                off, fault = demonstration_fault(demo, rank, check.min_traverse)
                rows.append({"env": env.name, "world": env.world, "variant": env.variant, "seed": seed, "trial": k,
                             "reached": bool(demo["reached"]), "off_best_m": round(off, 2),
                             "distance_on": {t: round(d, 2) for t, d in sorted(demo["distance_on"].items())},
                             "fault": fault})
                if fault:
                    faults[env.name].append(f"seed {seed} trial {k}: {fault}")
    md = ["| Env. | world | demonstrations | reached | kept to the preferred terrain | max m off |", "|---|---|---|---|---|---|"]
    for env in check.envs:
        mine = [r for r in rows if r["env"] == env.name]
        md.append(f"| {env.name} | {env.world}:{env.variant} | {len(mine)} | {sum(r['reached'] for r in mine)} | "
                  f"{sum(r['fault'] is None for r in mine)} | {max(r['off_best_m'] for r in mine):.2f} |")
    bad = {n: f for n, f in faults.items() if f}
    md += ["", f"Seeds {', '.join(map(str, check.seeds))}, {check.trials} trials each, robot {check.robot}; a demonstration "
               f"passes when it reaches the goal and drives at most {check.min_traverse} m on terrains less preferred "
               f"than the best of its route; wall time {wall / 60:.1f} min.", ""]
    md += [f"- Env. {n}: " + "; ".join(f) for n, f in bad.items()] or ["Every environment passes."]
    os.makedirs(out_dir, exist_ok=True)
    atomic_write_text(os.path.join(out_dir, "worldcheck.md"), "\n".join(md) + "\n")
    atomic_write_text(os.path.join(out_dir, "worldcheck.json"),
                      json.dumps({"seeds": check.seeds, "trials": check.trials, "robot": check.robot,
                                  "min_traverse": check.min_traverse, "wall_s": wall, "faults": faults, "trials_run": rows},
                                 indent=1))
    return faults
