"""The benchmark's run: every environment x seed x trial as one job (the demonstration and every
method from the same start), in spawned worker processes, then the report."""
import logging
import os
import time

import cv2
import numpy as np

from ..jobs import default_workers, map_jobs
from ..robot import load_robot
from ..sim.world import World
from .config import ground_truth_costs, ranking_of, terrain_order
from .prepare import NoModel, missing_models
from .report import write_report
from .trial import method_cost_source, no_model_trial, run_trial, trial_start

log = logging.getLogger("sterling.benchmark")


def _job(args):
    env_index, env, trial, seed, cfg, models, threads = args
    cv2.setNumThreads(1)
    world = World.shared(env.world)
    robot = load_robot(cfg.robot)
    tiers = ranking_of(world, env.variant)
    order = terrain_order(tiers)
    start, sim_seed = trial_start(world, seed, env_index if env.index is None else env.index, trial)
    limit = cfg.time_extra + cfg.time_per_metre * float(np.hypot(*(world.evaluation.goal - start[:2])))
    out = {}
    for method in ["demonstration", *cfg.methods]:
        if isinstance(models.get((method, order, seed)), NoModel):
            out[method] = dict(no_model_trial(world, start), wall=0.0, novel_cells=0, invalid_cells=0)
            continue
        source = method_cost_source(method, robot, model_path=models.get((method, order, seed)), order=order,
                                    gt_costs=ground_truth_costs(world, tiers) if method == "demonstration" else None,
                                    threads=threads)
        t = time.monotonic()
        res = run_trial(world, robot, source, start, sim_seed, limit)
        res["wall"] = time.monotonic() - t
        res["novel_cells"] = source.novel_cells
        res["invalid_cells"] = source.invalid_cells
        if source.invalid_cells:  # the nodelet's diagnostics warn "model returned invalid costs (cells unseen)"
            log.warning("%s, %s trial %d seed %d: the model returned %d invalid costs in %d frames (cells unseen)",
                        method, env.name, trial, seed, source.invalid_cells, source.invalid_frames)
        out[method] = res
    return env_index, trial, seed, start, sim_seed, out


def run_jobs(cfg, models, workers=None, progress=None):
    """Every (environment, trial, seed) of `cfg` driven by the demonstration and cfg.methods; returns
    {(env index, trial, seed): _job's result} and the wall time in s."""
    workers = workers or default_workers()
    jobs = [(i, env, k, seed, cfg, models, 1) for seed in cfg.seeds for i, env in enumerate(cfg.envs)
            for k in range(cfg.trials)]
    results = {}
    t0 = time.monotonic()

    def done(r):
        results[(r[0], r[1], r[2])] = r
        env = cfg.envs[r[0]]
        log.info("benchmark: env %s trial %d seed %d done (%d/%d, %.1f min): %s", env.name, r[1], r[2], len(results),
                 len(jobs), (time.monotonic() - t0) / 60,
                 ", ".join(f"{m} {'goal' if o['reached'] else 'no goal'}" for m, o in r[5].items()))
        if progress:
            progress(len(results), len(jobs))

    for r in map_jobs(_job, jobs, workers):
        done(r)
    return results, time.monotonic() - t0


def run_benchmark(cfg, models, out_dir, workers=None, progress=None):
    os.makedirs(out_dir, exist_ok=True)
    results, wall = run_jobs(cfg, models, workers, progress)
    return write_report(cfg, results, out_dir, wall, missing=missing_models(models))
