"""The benchmark's report: success per method and environment (Table 1) at the configured threshold
and two stricter ones, the demonstration's metres per terrain, trials.csv / table.csv / table.md /
summary.json and one picture per environment."""
import csv
import dataclasses
import json
import math
import os

from ..io import atomic_path, atomic_write_csv, atomic_write_text
from ..sim.world import World
from .config import env_slug, ranking_of
from .plots import LABELS, plot_env
from .trial import best_tier, demonstration_fault, judge, off_best_metres, traversed


def success_table(cfg, results, min_traverse):
    """{method: {env name: {seed: [success per trial]}}} and the per-trial rows, at one threshold."""
    table = {m: {} for m in cfg.methods}
    rows = []
    for i, env in enumerate(cfg.envs):
        world = World(env.world)
        ranking_of(world, env.variant)  # a missing variant raises, naming the world file
        rank = world.evaluation.rank(env.variant)
        for seed in cfg.seeds:
            for k in range(cfg.trials):
                _, _, _, start, sim_seed, out = results[(i, k, seed)]
                demo = out["demonstration"]
                best = best_tier(demo, rank, min_traverse)
                for method in ["demonstration", *cfg.methods]:
                    res = out[method]
                    ok, bad = judge(res, demo, rank, min_traverse)
                    if method != "demonstration":
                        table[method].setdefault(env.name, {}).setdefault(seed, []).append(ok)
                    rows.append({"env": env.name, "world": env.world, "variant": env.variant, "method": method,
                                 "seed": seed, "trial": k, "start_x": round(float(start[0]), 3),
                                 "start_y": round(float(start[1]), 3),
                                 "start_yaw_deg": round(math.degrees(float(start[2])), 2), "sim_seed": sim_seed,
                                 "success": int(ok), "reached": int(res["reached"]), "status": res["status"],
                                 "time_s": round(res["time"], 2), "length_m": round(res["length"], 2),
                                 "min_goal_distance_m": round(res["min_goal_distance"], 3),
                                 "off_best_m": round(off_best_metres(res, rank, best), 2),
                                 "traversed": ";".join(f"{t}:{d:.1f}" for t, d in sorted(traversed(res, min_traverse).items())),
                                 "distance_on": ";".join(f"{t}:{d:.2f}" for t, d in sorted(res["distance_on"].items())),
                                 "worse_than_demonstration": ";".join(bad), "collisions": res["collisions"],
                                 "wall_s": round(res["wall"], 1)})
    return table, rows


def _cell(per_seed):
    flat = [ok for v in per_seed.values() for ok in v]
    return f"{sum(flat)}/{len(flat)}"


def _markdown(cfg, table):
    names = [e.name for e in cfg.envs]
    seeds = len(cfg.seeds) > 1
    md = ["| Approach | " + " | ".join(names) + " | total" + (" | per seed" if seeds else "") + " |",
          "|---|" + "---|" * (len(names) + 1 + int(seeds))]
    for m in cfg.methods:
        total = sum(sum(sum(v) for v in table[m][n].values()) for n in names)
        count = sum(sum(len(v) for v in table[m][n].values()) for n in names)
        per = [sum(sum(table[m][n][k]) for n in names) for k in cfg.seeds]
        md.append(f"| {LABELS[m]} | " + " | ".join(_cell(table[m][n]) for n in names) + f" | {total}/{count}"
                  + (f" | {', '.join(map(str, per))} (of {cfg.trials * len(names)} each)" if seeds else "") + " |")
    return md


def _demonstration_md(cfg, results):
    """Mean metres of the demonstration per terrain and environment (what the judging allows), from
    the unrounded results, judged by check-worlds' own rule (`demonstration_fault`)."""
    md = ["| Env. | demonstration: mean m per terrain | mean m off the best tier | off it by more than "
          f"{cfg.min_traverse} m, or no goal |", "|---|---|---|---|"]
    for i, env in enumerate(cfg.envs):
        world = World(env.world)
        rank = world.evaluation.rank(env.variant)
        demos = [results[(i, k, seed)][5]["demonstration"] for seed in cfg.seeds for k in range(cfg.trials)]
        per = {}
        for demo in demos:
            for t, d in demo["distance_on"].items():
                per[t] = per.get(t, 0.0) + d / len(demos)
        judged = [demonstration_fault(demo, rank, cfg.min_traverse) for demo in demos]
        off = sum(o for o, _ in judged) / max(len(judged), 1)
        # Item 5's condition on the environments (check-worlds): a demonstration off its route's best
        # tier makes the per-terrain rule compare methods with a reference off the preferred terrain.
        strays = sum(fault is not None for _, fault in judged)
        md.append(f"| {env.name} | " + ", ".join(f"{t} {d:.1f}" for t, d in sorted(per.items(), key=lambda x: -x[1]))
                  + f" | {off:.2f} | {strays}/{len(demos)} |")
    return md


def write_report(cfg, results, out_dir, wall, sensitivity=(1.0, 2.0), missing=()):
    """`missing`: the prepare.NoModel entries (methods whose model a step refused); their trials are in
    the table as failures and named under it."""
    table, rows = success_table(cfg, results, cfg.min_traverse)
    for i, env in enumerate(cfg.envs):
        world = World(env.world)
        trajs = {}
        for seed in cfg.seeds:
            for k in range(cfg.trials):
                for method, res in results[(i, k, seed)][5].items():
                    trajs.setdefault(method, []).append(res["trajectory"])
        plot_env(world, env, ranking_of(world, env.variant), trajs, os.path.join(out_dir, f"env_{env_slug(env.name)}.png"))
    atomic_write_csv(os.path.join(out_dir, "trials.csv"), rows)
    names = [e.name for e in cfg.envs]
    with atomic_path(os.path.join(out_dir, "table.csv")) as tmp:
        with open(tmp, "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(["approach", *names])
            for m in cfg.methods:
                wr.writerow([LABELS[m], *(_cell(table[m][n]) for n in names)])
    md = _markdown(cfg, table)
    if missing:
        md += ["", "No model (its trials count as failures, status `no_model` in trials.csv):"]
        md += [f"- {LABELS.get(m.method, m.method)}, seed {m.seed}, ranking `{m.ranking}`: {m.reason}" for m in missing]
    md += ["", f"{cfg.trials} trials per cell and seed, seeds {', '.join(map(str, cfg.seeds))} (training and "
               f"trial starts); a trial fails when it drives more than the demonstration plus {cfg.min_traverse} m on "
               f"a terrain less preferred than the best of the demonstration's route; robot {cfg.robot}; wall time "
               f"{wall / 60:.1f} min.", "", "The demonstration (the planner on ground-truth costs):", ""]
    md += _demonstration_md(cfg, results)
    for thr in sensitivity:
        md += ["", f"Same trials judged with a terrain counted as traversed after {thr} m:", ""]
        md += _markdown(cfg, success_table(cfg, results, thr)[0])
    atomic_write_text(os.path.join(out_dir, "table.md"), "\n".join(md) + "\n")
    summary = {"wall_s": wall, "trials": cfg.trials, "seeds": cfg.seeds, "robot": cfg.robot,
               "min_traverse": cfg.min_traverse, "no_model": [dataclasses.asdict(m) for m in missing],
               "table": {m: {n: {str(k): sum(v) for k, v in per.items()} for n, per in table[m].items()}
                         for m in cfg.methods}}
    atomic_write_text(os.path.join(out_dir, "summary.json"), json.dumps(summary, indent=1))
    return table, wall


