"""`benchmark`: the paper's preference-alignment experiment (Table 1) in closed-loop simulation.

Every trial drives the simulated robot from the environment's start (randomised per trial) to its
goal with the runtime's logic, run in lockstep with the simulator instead of through ROS: the
camera frame is JPEG-compressed and decoded (as the bags and the default transport carry it),
warped by the core's `BevProjector` with the static homography, tiled by the core's
`CostmapTiler`, costed by the exported TorchScript model, quantised to the OccupancyGrid's 0-100,
and planned on by the core's `ArcPlanner` with the robot config's `planner` section, on drifting
odometry. The C++ nodelets run the same core classes; lockstep makes trials reproducible and
independent of the machine's load.

Methods (all learned ones trained once on the same campus data, never per environment):
  geometric   the planner without its terrain term (the nodelet's planner/use_terrain false)
  rca         RCA-like: cost regressed from IMU roughness (ignores the ranking)
  ser         SE-R-like encoder + the ranking's utility
  supervised  encoder + cost head trained on ground-truth labels, costs from the ranking
  sterling    STERLING encoder + the ranking's utility
The demonstration of each trial is the same planner on ground-truth terrain costs (tier i of n ->
i / (n - 1), the linear extrapolation the paper uses for its supervised baseline). A trial succeeds
when the robot reaches the goal and, on every terrain less preferred than the best terrain of the
demonstration's route, drives at most what the demonstration drove there plus `min_traverse` m
(judged per terrain: a corner the demonstration grazed does not allow a method to cross that
terrain wholesale).

Seeds: each seed k of `seeds` trains the learned methods with seed k and draws the trials' starts and
simulator seeds from k, so Table 1 counts len(seeds) x trials trials per cell.
"""
import csv
import dataclasses
import json
import logging
import math
import multiprocessing as mp
import os
import subprocess
import sys
import time
from typing import List

import cv2
import numpy as np

import sterling._core as core

from .config import ConfigError, Section, load_yaml, resolve_config
from .io import atomic_path, atomic_write_text
from .robot import load_robot
from .sim.simulator import Simulator
from .sim.world import World

log = logging.getLogger("sterling.benchmark")

METHODS = ["geometric", "rca", "ser", "supervised", "sterling"]
ABLATIONS = ["sterling-tiers"]  # not in Table 1: STERLING clusters costed linearly by tier (see TierHead)
from .plots import COLOURS, LABELS, plot_env  # noqa: F401 - plot_env is part of this module's API


@dataclasses.dataclass
class EnvSpec:
    name: str       # column title, e.g. "6 (a)"
    world: str      # world file
    variant: str    # preference variant in the world's evaluation section


@dataclasses.dataclass
class BenchmarkConfig:
    robot: str = "spot"
    trials: int = 5
    seeds: List[int] = dataclasses.field(default_factory=lambda: [0])
    min_traverse: float = 0.5        # m on a terrain before it counts as traversed
    time_per_metre: float = 4.0      # s of time limit per metre of straight-line distance
    time_extra: float = 30.0         # s added to the time limit
    envs: List[EnvSpec] = dataclasses.field(default_factory=list)
    methods: List[str] = dataclasses.field(default_factory=lambda: list(METHODS))
    epochs: int = 20                 # training epochs of the learned encoders (prepare step)
    cost_epochs: int = 20            # epochs of the supervised / RCA-like cost models

    @classmethod
    def load(cls, path=None):
        path = resolve_config(path or "benchmark")
        d = Section(load_yaml(path), path)
        seeds = d.raw("seeds", None)
        if seeds is None:
            seeds = [d.number("seed", 0, integer=True)]
        if not isinstance(seeds, list) or not seeds or not all(isinstance(k, int) and k >= 0 for k in seeds) \
                or len(set(seeds)) != len(seeds):
            raise d.error("seeds", "a non-empty list of distinct non-negative integers is required")
        c = cls(robot=d.string("robot", "spot"), trials=d.number("trials", 5, lo=1, hi=1000, integer=True),
                seeds=list(seeds), min_traverse=d.number("min_traverse", 0.5, lo=0.0, hi=10.0),
                time_per_metre=d.number("time_per_metre", 4.0, lo=0.5), time_extra=d.number("time_extra", 30.0, lo=0.0),
                epochs=d.number("epochs", 20, lo=1, integer=True), cost_epochs=d.number("cost_epochs", 20, lo=1, integer=True))
        methods = d.raw("methods", list(METHODS))
        bad = [m for m in methods if m not in METHODS + ABLATIONS]
        if bad:
            raise d.error("methods", f"unknown method {bad[0]!r} (known: {', '.join(METHODS + ABLATIONS)})")
        c.methods = list(methods)
        envs = d.raw("envs", None)
        if not isinstance(envs, list) or not envs:
            raise d.error("envs", "a non-empty list of {name, world, variant} is required")
        for i, e in enumerate(envs):
            if not isinstance(e, dict) or "world" not in e:
                raise d.error(f"envs[{i}]", "expected {name, world, variant (optional)}")
            c.envs.append(EnvSpec(str(e.get("name", e["world"])), str(e["world"]), str(e.get("variant", "default"))))
        d.reject_unknown()
        return c


def terrain_order(tiers):
    """[[a, b], [c]] -> 'a=b>c' (the ranking's text form used by rank/train-cost)."""
    return ">".join("=".join(t) for t in tiers)


def ranking_of(world, variant):
    if world.evaluation is None:
        raise ConfigError(world.path, "evaluation", "the world has no evaluation section (start, goal, preferences)")
    if variant not in world.evaluation.preferences:
        raise ConfigError(world.path, "evaluation.preferences",
                          f"no variant {variant!r} (has {', '.join(world.evaluation.preferences)})")
    return world.evaluation.preferences[variant]


def ground_truth_costs(world, tiers):
    """terrain id -> cost in [0, 1] (tier i of n -> i / (n - 1)); terrains not ranked cost 1."""
    n = len(tiers)
    rank = {name: i for i, tier in enumerate(tiers) for name in tier}
    return np.array([rank[name] / max(n - 1, 1) if name in rank else 1.0 for name in world.library.names], np.float32)


def planner_fields(robot):
    """The robot config's `planner` section (the planner nodelet's ~planner/* parameters) as a dict."""
    raw = load_yaml(robot.path).get("planner", {}) or {}
    if not isinstance(raw, dict):
        raise ConfigError(robot.path, "planner", "expected a mapping of planner parameters")
    return dict(raw)


def navigator_params(robot, use_terrain=None, overrides=None):
    """core.NavigatorParams from the robot YAML through the same field list as the nodelet's loader
    (unknown keys, wrong types and out-of-range values fail, naming the file); `overrides` (a dict of
    planner fields) is applied on top, as calibration does."""
    fields = planner_fields(robot)
    fields.update(overrides or {})
    if use_terrain is not None:
        fields["use_terrain"] = bool(use_terrain)
    try:
        return core.NavigatorParams.from_dict(fields)
    except ValueError as e:
        raise ConfigError(robot.path, "planner", str(e)) from None


def min_valid_fraction(robot):
    """The costmap nodelet's ~costmap/min_valid_fraction from the robot YAML."""
    section = load_yaml(robot.path).get("costmap", {}) or {}
    return float(section.get("min_valid_fraction", 0.5))


# --------------------------------------------------------------------------------------------------
# One trial


class CostSource:
    """Per camera frame: terrain costs of the tiled BEV cells (a TorchScript model or ground truth)."""

    def __init__(self, method, model_path=None, gt_costs=None, threads=1):
        self.method = method
        self.model = None
        self.gt = gt_costs
        self._centres = None
        if model_path is not None:
            import torch

            from .export import load_exported

            torch.set_num_threads(threads)
            self.model, self.meta = load_exported(model_path)
            self.torch = torch

    @property
    def uses_terrain(self):
        return self.model is not None or self.gt is not None

    def costs(self, chw, cells, tiler, world, true_pose):
        if self.model is not None:
            with self.torch.no_grad():
                return self.model(self.torch.from_numpy(chw)).numpy().astype(np.float32)
        # Ground truth: the terrain at each cell's centre, seen from the true pose at the frame.
        if self._centres is None:
            empty = tiler.assemble([], [])
            self._centres = np.array([empty.cell_centre(k // tiler.cols, k % tiler.cols)
                                      for k in range(tiler.rows * tiler.cols)])
        bx, by = self._centres[cells, 0], self._centres[cells, 1]
        x, y, yaw = true_pose
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([self.gt[world.label_at(px, py)]
                         for px, py in zip(x + c * bx - s * by, y + s * bx + c * by)], np.float32)


def _se2_inv(p):
    x, y, t = p
    c, s = math.cos(t), math.sin(t)
    return (-c * x - s * y, s * x - c * y, -t)


def _se2_mul(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], math.atan2(math.sin(a[2] + b[2]), math.cos(a[2] + b[2])))


def run_trial(world, robot, source, start, sim_seed, time_limit, overrides=None):
    """Drives one trial with the planner nodelet's core (core.Navigator) fed as the nodelets feed it:
    odometry at its rate, the costmap as the OccupancyGrid cells the costmap nodelet publishes
    (origin in base_link at the camera frame's stamp), scans in base_link, a goal re-read through
    localisation every period. Returns the outcome and the true trajectory."""
    ev = world.evaluation
    sim = Simulator(world, robot, seed=sim_seed, start=start, scan=bool(world.obstacles))
    projector = core.BevProjector(robot.camera.model(), robot.bev_spec())
    patch_px = source.meta["patch_px"] if source.model is not None else robot.patch["px"]
    tiler = core.CostmapTiler(robot.bev_spec(), patch_px, min_valid_fraction(robot))
    use_terrain = source.uses_terrain
    nav = core.Navigator(navigator_params(robot, use_terrain, overrides))
    dt = nav.params.planner.dt
    goal_world = (float(ev.goal[0]), float(ev.goal[1]), 0.0)
    v = w = 0.0
    t0 = sim.t
    next_tick = t0
    traj = [sim.pose[:2].copy()]
    per_terrain = np.zeros(len(world.library.names))
    reached, status, min_goal = False, "timeout", float("inf")
    frames = 0
    refused = {}

    def note(report):
        if not report["accepted"]:
            refused[report["result"]] = refused.get(report["result"], 0) + 1

    while sim.t - t0 < time_limit:
        prev = sim.pose[:2].copy()
        for e in sim.step(v, w):
            if e.kind == "odom":
                pose, twist = e.data
                note(nav.odometry(e.stamp, tuple(pose), float(twist[0]), sim.t))
            elif e.kind == "camera" and use_terrain:
                jpeg = np.frombuffer(sim.camera.encode(e.data), np.uint8)
                img = cv2.imdecode(jpeg, cv2.IMREAD_COLOR)
                bev, valid = projector.warp(img)
                chw, cells = tiler.tile(bev, valid, True)
                costs = source.costs(chw, cells, tiler, world, sim.pose) if len(cells) else np.zeros(0, np.float32)
                grid = core.to_occupancy(tiler.assemble(cells.tolist(), costs.tolist()))
                note(nav.costmap_from_occupancy(grid["origin"], False, grid["resolution"], grid["width"],
                                                grid["height"], grid["data"], e.stamp, sim.t))
                frames += 1
            elif e.kind == "scan":
                r = np.asarray(e.data["ranges"])
                a = e.data["angle_min"] + np.arange(len(r)) * e.data["angle_increment"]
                ok = np.isfinite(r)
                note(nav.obstacles_in_base(e.stamp, np.stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])], axis=1),
                                           sim.t))
        step = float(np.hypot(*(sim.pose[:2] - prev)))
        per_terrain[sim.terrain_id] += step
        traj.append(sim.pose[:2].copy())
        min_goal = min(min_goal, float(np.hypot(*(sim.pose[:2] - ev.goal))))
        if min_goal <= ev.goal_tolerance:
            reached = True
        if sim.t + 1e-9 < next_tick:
            continue
        next_tick += dt
        # The goal comes through localisation (world -> odom from the true pose, as the simulator's
        # world -> odom transform gives the planner nodelet, which re-reads the goal every period).
        odom = tuple(sim.odom_pose())
        goal_odom = _se2_mul(odom, _se2_mul(_se2_inv(tuple(sim.pose)), goal_world))
        nav.set_goal(np.array(goal_odom[:2]))
        cmd = nav.step(sim.t)
        v, w = cmd["linear"], cmd["angular"]
        if cmd["status"] == "goal_reached":
            status = "goal_reached"
            break
    names = world.library.names
    distance_on = {names[i]: float(d) for i, d in enumerate(per_terrain) if d >= 0.05}
    return {"reached": reached, "status": status, "time": sim.t - t0, "length": float(sim.distance),
            "min_goal_distance": min_goal, "distance_on": distance_on, "collisions": sim.collisions,
            "frames": frames, "refused_inputs": refused, "trajectory": np.array(traj, np.float32)}


def trial_start(world, seed, env_index, trial):
    """Start pose of a trial: the evaluation start with Gaussian noise (x, y m; yaw deg), and the
    simulator seed (sensor noise, odometry drift, lighting) of the trial; same for every method."""
    ev = world.evaluation
    rng = np.random.default_rng([seed, env_index, trial])
    n = ev.start_noise
    start = ev.start + rng.standard_normal(3) * np.array([n[0], n[1], math.radians(n[2])])
    return start, int(rng.integers(0, 2**31 - 1))


def traversed(result, min_traverse):
    """Terrains driven on for at least `min_traverse` m."""
    return {t: d for t, d in result["distance_on"].items() if d >= min_traverse}


def best_tier(demonstration, rank, min_traverse):
    """Tier of the most preferred terrain the demonstration drove on (at least `min_traverse` m; the
    start pad always counts when nothing does)."""
    tiers = [rank.get(t, len(rank)) for t in traversed(demonstration, min_traverse)]
    if not tiers:
        tiers = [rank.get(t, len(rank)) for t in demonstration["distance_on"]] or [0]
    return min(tiers)


def judge(result, demonstration, rank, min_traverse):
    """A trial's success: the goal reached and, on every terrain ranked below the best tier of the
    demonstration's route, at most the demonstration's metres there plus `min_traverse`. Returns
    (success, [terrains driven too much])."""
    best = best_tier(demonstration, rank, min_traverse)
    demo = demonstration["distance_on"]
    bad = sorted(t for t, d in result["distance_on"].items()
                 if rank.get(t, len(rank)) > best and d > demo.get(t, 0.0) + min_traverse)
    return result["reached"] and not bad, bad


def off_best_metres(result, rank, best):
    """Metres driven on terrains ranked below tier `best`."""
    return float(sum(d for t, d in result["distance_on"].items() if rank.get(t, len(rank)) > best))


# --------------------------------------------------------------------------------------------------
# Preparation: the learned methods' models, trained once


def export_tier_model(model_pt, clusters_dir, prefs_path, data_paths, out):
    """Ablation `sterling-tiers`: the STERLING encoder, and as cost the operator's tier of the nearest
    cluster centre, linear in the tier (i / (n - 1), like the ground truth and the supervised
    baseline) instead of the fitted utility's exp(-u). Separates what the features know from what the
    utility's cost shape does."""
    import torch

    from .cluster import load_clusters
    from .data.dataset import Dataset
    from .export import export_model
    from .rank import load_preferences
    from .train import load_model

    model, info = load_model(model_pt)
    clusters = load_clusters(clusters_dir)
    prefs = load_preferences(prefs_path, clusters["k"])
    n = len(prefs["tiers"])
    cost = np.zeros(clusters["k"], np.float32)
    for i, tier in enumerate(prefs["tiers"]):
        cost[tier] = i / max(n - 1, 1)
    head = TierHead(torch.tensor(clusters["centers"], dtype=torch.float32), torch.from_numpy(cost))
    data = Dataset.load(data_paths)
    rng = np.random.default_rng(0)
    samples = data.best_patch(np.sort(rng.permutation(len(data))[:64]))
    meta = {"patch_px": info["patch_px"], "patch_m": info["patch_m"], "method": "sterling-tiers",
            "objective": info["config"]["objective"], "training": info["config"], "preference_order": prefs["order"],
            "streams": info["streams"]}
    export_model(model.visual, head, out, meta, samples)


try:
    import torch as _torch

    class TierHead(_torch.nn.Module):
        def __init__(self, centers, costs):
            super().__init__()
            self.register_buffer("centers", centers)
            self.register_buffer("costs", costs)

        def forward(self, phi):
            return self.costs[_torch.cdist(phi, self.centers).argmin(dim=1)]
except ImportError:  # pragma: no cover - python3-torch is a dependency
    TierHead = None


def prepare_models(cfg, train_paths, val_paths, work, rankings, reuse=None):
    """Trains / clusters / ranks / fits / exports what the methods need, once per seed of cfg.seeds
    (in work/seed<k>); returns {(method, ranking_text, seed): model path}. Reuses what is already
    there (the steps are the CLI's); `reuse` {method: run folder} applies to the first seed."""
    models = {}
    for i, seed in enumerate(cfg.seeds):
        got = _prepare_seed(cfg, train_paths, val_paths, os.path.join(work, f"seed{seed}"), rankings, seed,
                            (reuse or {}) if i == 0 else {})
        models.update({(m, order, seed): path for (m, order), path in got.items()})
    return models


def _prepare_seed(cfg, train_paths, val_paths, work, rankings, seed, reuse):
    models = {}

    def run(argv, out):
        # Each step is the user's command, run as they would run it (a separate process: the same
        # defaults, messages and exit codes, and no import of the CLI from here).
        if os.path.exists(out):
            log.info("benchmark: reusing %s", out)
            return
        log.info("benchmark: sterling %s", " ".join(argv))
        rc = subprocess.run([sys.executable, "-m", "sterling", *argv]).returncode
        if rc != 0 or not os.path.exists(out):
            raise RuntimeError(f"benchmark: `python3 -m sterling {' '.join(argv)}` failed (exit {rc})")

    data = list(train_paths)
    for method in cfg.methods:
        if method == "geometric":
            continue
        if method in ("sterling", "ser"):
            run_dir = reuse.get(method) or os.path.join(work, "runs", method)
            model_pt = os.path.join(run_dir, "model.pt")
            run(["train", *data, *(["--val", *val_paths] if val_paths else []), "--out", run_dir, "--method", method,
                 "--epochs", str(cfg.epochs), "--seed", str(seed)], model_pt)
            cl = os.path.join(work, "clusters", method)
            run(["cluster", "--model", model_pt, "--data", *data, "--out", cl], os.path.join(cl, "clusters.yaml"))
            for rid, order in rankings.items():
                prefs = os.path.join(cl, f"preferences_{rid}.yaml")
                run(["rank", "--clusters", cl, "--order-terrains", order, "--out", prefs], prefs)
                util = os.path.join(work, "utility", f"{method}_{rid}.pt")
                # The baseline is benchmarked even when its clusters cannot separate the tiers (SE-R-like
                # often merges terrains); STERLING is held to fit-utility's check like a user would be.
                gap = ["--min-tier-gap", "0"] if method == "ser" else []
                run(["fit-utility", "--model", model_pt, "--clusters", cl, "--preferences", prefs, "--data", *data,
                     *(["--val", *val_paths] if val_paths else []), *gap, "--out", util], util)
                out = os.path.join(work, "models", f"{method}_{rid}.pt")
                run(["export", "--model", model_pt, "--utility", util, "--data", *data, "--out", out], out)
                models[(method, order)] = out
        elif method == "sterling-tiers":
            run_dir = reuse.get("sterling") or os.path.join(work, "runs", "sterling")
            cl = os.path.join(work, "clusters", "sterling")
            if not os.path.exists(os.path.join(cl, "clusters.yaml")):
                raise RuntimeError("benchmark: sterling-tiers needs the sterling method's run and clusters (list it first)")
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"sterling-tiers_{rid}.pt")
                if not os.path.exists(out):
                    export_tier_model(os.path.join(run_dir, "model.pt"), cl, os.path.join(cl, f"preferences_{rid}.yaml"),
                                      data, out)
                models[(method, order)] = out
        elif method == "supervised":
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"supervised_{rid}.pt")
                run(["train-cost", *data, *(["--val", *val_paths] if val_paths else []), "--method", "supervised",
                     "--order-terrains", order, "--out", out, "--epochs", str(cfg.cost_epochs), "--seed", str(seed)], out)
                models[(method, order)] = out
        elif method == "rca":
            out = os.path.join(work, "models", "rca.pt")
            run(["train-cost", *data, *(["--val", *val_paths] if val_paths else []), "--method", "rca", "--out", out,
                 "--epochs", str(cfg.cost_epochs),
                 "--seed", str(seed)], out)
            for order in rankings.values():
                models[(method, order)] = out
    return models


# --------------------------------------------------------------------------------------------------
# The run


def _job(args):
    env_index, env, trial, seed, cfg, models, threads = args
    cv2.setNumThreads(1)
    world = World(env.world)
    robot = load_robot(cfg.robot)
    tiers = ranking_of(world, env.variant)
    order = terrain_order(tiers)
    start, sim_seed = trial_start(world, seed, env_index, trial)
    limit = cfg.time_extra + cfg.time_per_metre * float(np.hypot(*(world.evaluation.goal - start[:2])))
    out = {}
    for method in ["demonstration", *cfg.methods]:
        if method == "demonstration":
            source = CostSource(method, gt_costs=ground_truth_costs(world, tiers))
        elif method == "geometric":
            source = CostSource(method)
        else:
            source = CostSource(method, model_path=models[(method, order, seed)], threads=threads)
        t = time.monotonic()
        res = run_trial(world, robot, source, start, sim_seed, limit)
        res["wall"] = time.monotonic() - t
        out[method] = res
    return env_index, trial, seed, start, sim_seed, out


def run_benchmark(cfg, models, out_dir, workers=None, progress=None):
    os.makedirs(out_dir, exist_ok=True)
    workers = workers or min(os.cpu_count() or 1, 2)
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

    if workers > 1 and len(jobs) > 1:
        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap_unordered(_job, jobs):
                done(r)
    else:
        for j in jobs:
            done(_job(j))
    wall = time.monotonic() - t0
    return write_report(cfg, results, out_dir, wall)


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


def _demonstration_md(cfg, rows):
    """Mean metres of the demonstration per terrain and environment (what the judging allows)."""
    md = ["| Env. | demonstration: mean m per terrain | mean m off the best tier |", "|---|---|---|"]
    for env in cfg.envs:
        demo = [r for r in rows if r["env"] == env.name and r["method"] == "demonstration"]
        per = {}
        for r in demo:
            for item in filter(None, r["distance_on"].split(";")):
                t, d = item.split(":")
                per[t] = per.get(t, 0.0) + float(d) / len(demo)
        off = sum(r["off_best_m"] for r in demo) / max(len(demo), 1)
        md.append(f"| {env.name} | " + ", ".join(f"{t} {d:.1f}" for t, d in sorted(per.items(), key=lambda x: -x[1]))
                  + f" | {off:.2f} |")
    return md


def write_report(cfg, results, out_dir, wall, sensitivity=(1.0, 2.0)):
    table, rows = success_table(cfg, results, cfg.min_traverse)
    for i, env in enumerate(cfg.envs):
        world = World(env.world)
        trajs = {}
        for seed in cfg.seeds:
            for k in range(cfg.trials):
                for method, res in results[(i, k, seed)][5].items():
                    trajs.setdefault(method, []).append(res["trajectory"])
        plot_env(world, env, ranking_of(world, env.variant), trajs, os.path.join(out_dir, f"env_{_slug(env.name)}.png"))
    with atomic_path(os.path.join(out_dir, "trials.csv")) as tmp:
        with open(tmp, "w", newline="") as f:
            wr = csv.DictWriter(f, fieldnames=list(rows[0]))
            wr.writeheader()
            wr.writerows(rows)
    names = [e.name for e in cfg.envs]
    with atomic_path(os.path.join(out_dir, "table.csv")) as tmp:
        with open(tmp, "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(["approach", *names])
            for m in cfg.methods:
                wr.writerow([LABELS[m], *(_cell(table[m][n]) for n in names)])
    md = _markdown(cfg, table)
    md += ["", f"{cfg.trials} trials per cell and seed, seeds {', '.join(map(str, cfg.seeds))} (training and "
               f"trial starts); a trial fails when it drives more than the demonstration plus {cfg.min_traverse} m on "
               f"a terrain less preferred than the best of the demonstration's route; robot {cfg.robot}; wall time "
               f"{wall / 60:.1f} min.", "", "The demonstration (the planner on ground-truth costs):", ""]
    md += _demonstration_md(cfg, rows)
    for thr in sensitivity:
        md += ["", f"Same trials judged with a terrain counted as traversed after {thr} m:", ""]
        md += _markdown(cfg, success_table(cfg, results, thr)[0])
    atomic_write_text(os.path.join(out_dir, "table.md"), "\n".join(md) + "\n")
    summary = {"wall_s": wall, "trials": cfg.trials, "seeds": cfg.seeds, "robot": cfg.robot,
               "min_traverse": cfg.min_traverse,
               "table": {m: {n: {str(k): sum(v) for k, v in per.items()} for n, per in table[m].items()}
                         for m in cfg.methods}}
    atomic_write_text(os.path.join(out_dir, "summary.json"), json.dumps(summary, indent=1))
    return table, wall


def _slug(name):
    return "".join(c if c.isalnum() else "_" for c in name).strip("_").replace("__", "_")


# --------------------------------------------------------------------------------------------------
# Calibration of the planner's terrain weight, on worlds that are not in Table 1

CALIBRATION_WORLDS = ["calib_a", "calib_b", "calib_c"]
CALIBRATION_WEIGHTS = [12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0]


def _calibration_job(args):
    world_name, trial, weight, robot_name, seed, time_per_metre, time_extra = args
    cv2.setNumThreads(1)
    world = World(world_name)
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
    jobs = [(w, k, wt, robot, seed, time_per_metre, time_extra) for w in worlds for k in range(trials) for wt in weights]
    results = []
    t0 = time.monotonic()
    workers = workers or min(os.cpu_count() or 1, 2)
    if workers > 1:
        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap_unordered(_calibration_job, jobs):
                results.append(r)
                if progress:
                    progress(len(results), len(jobs))
    else:
        for j in jobs:
            results.append(_calibration_job(j))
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
