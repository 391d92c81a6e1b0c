"""Closed-loop subcommands: `benchmark` (Table 1, lockstep), `calibrate` (the planner's terrain weight),
`drive` (one run through the nodelets)."""
import logging
import math
import os
import time

from ..config import SEED_RANGE
from .common import CountProgress, count, method_run, parse_seeds, positive, progress_bar, seed_arg, seeds_problem

log = logging.getLogger("sterling")


def add_benchmark(sub):
    b = sub.add_parser("benchmark", help="closed-loop preference-alignment benchmark (the paper's Table 1)",
                       description="Trains every learned method once on --train (reusing what --work holds), then "
                                   "drives each environment of config/benchmark.yaml with every method.")
    b.add_argument("--train", nargs="+", help="training shards (campus); not needed for geometric-only")
    b.add_argument("--val", nargs="+", help="validation shards (loss curves, utility agreement)")
    b.add_argument("--other-train", dest="other_train", nargs="+",
                   help="the other domain's labelled training shards (GA-Nav-like: --methods ganav, e.g. offroad)")
    b.add_argument("--other-val", dest="other_val", nargs="+", help="the other domain's validation shards")
    b.add_argument("--work", required=True, help="folder for runs, clusters, utilities and exported models")
    b.add_argument("--out", help="results folder (default WORK/results)")
    b.add_argument("--config", help="benchmark YAML (default config/benchmark.yaml)")
    b.add_argument("--envs", help="comma-separated subset: names (1, '6 (a)') or worlds (env1, env6:b)")
    b.add_argument("--methods", help="comma-separated subset of geometric,rca,ser,supervised,sterling, and ganav "
                                     "(with --other-train); ablations: sterling-tiers, sterling-runtime, "
                                     "sterling-novelty (need sterling's run, listed first)")
    b.add_argument("--trials", type=count(1, 1000), help="trials per environment, method and seed, in [1, 1000] (default: the config's trials)")
    b.add_argument("--seed", type=seed_arg, help="one seed (training and trial starts) instead of the config's seeds")
    b.add_argument("--seeds", help="comma-separated seeds, e.g. 0,1,2 (each trains the learned methods again)")
    b.add_argument("--epochs", type=count(1), help="encoder training epochs (STERLING, SE-R-like)")
    b.add_argument("--cost-epochs", dest="cost_epochs", type=count(1), help="supervised / RCA-like epochs, >= 1 (default: the config's cost_epochs)")
    b.add_argument("--reuse-run", dest="reuse_run", action="append", metavar="METHOD=RUN_DIR", type=method_run,
                   help="use an existing training run (e.g. from evaluate) instead of training again")
    b.add_argument("--workers", type=count(1), help="parallel trial processes (default: up to 2)")
    b.set_defaults(func=cmd_benchmark)


def select_envs(cfg, text, command):
    """Keeps the environments of `cfg` that --envs names (names such as 1 or '6 (a)', worlds such as
    env1, or env6:b); False (logged) when none matches."""
    if text:
        wanted = [e.strip() for e in text.split(",")]
        cfg.envs = [e for e in cfg.envs if e.name in wanted or e.world in wanted or f"{e.world}:{e.variant}" in wanted]
        if not cfg.envs:
            log.error("%s: no environment matches --envs %s", command, text)
            return False
    return True


def cmd_benchmark(args):
    from ..bench.config import BENCHMARK_METHODS, BenchmarkConfig, method_list_problem
    from ..bench.prepare import missing_models, prepare_models, rankings_of
    from ..bench.run import run_benchmark

    cfg = BenchmarkConfig.load(args.config)
    all_envs = list(cfg.envs)
    if not select_envs(cfg, args.envs, "benchmark"):
        return 2
    if args.methods:
        cfg.methods = [m.strip() for m in args.methods.split(",")]
        problem = method_list_problem(cfg.methods, BENCHMARK_METHODS)
        if problem:
            log.error("benchmark: --methods: %s", problem)
            return 2
    for key in ("trials", "epochs"):
        if getattr(args, key) is not None:
            setattr(cfg, key, getattr(args, key))
    if args.seed is not None:
        cfg.seeds = [args.seed]
    if args.seeds:
        cfg.seeds = parse_seeds(args.seeds)
        if cfg.seeds is None:
            log.error("benchmark: %s", seeds_problem(args.seeds))
            return 2
    if args.cost_epochs is not None:
        cfg.cost_epochs = args.cost_epochs
    rankings = rankings_of(cfg.envs, all_envs)
    reuse = dict(args.reuse_run or [])
    learned = [m for m in cfg.methods if m != "geometric"]
    if learned and not args.train:
        log.error("benchmark: --train shards are needed for %s", ", ".join(learned))
        return 2
    t0 = time.monotonic()
    if "ganav" in cfg.methods and not args.other_train:
        log.error("benchmark: ganav (GA-Nav-like) is trained on another domain: give its shards with --other-train")
        return 2
    models = prepare_models(cfg, args.train or [], args.val or [], args.work, rankings, reuse,
                            other_train=args.other_train, other_val=args.other_val) if learned else {}
    t_prep = time.monotonic() - t0
    out = args.out or os.path.join(args.work, "results")
    with CountProgress(len(cfg.envs) * cfg.trials * len(cfg.seeds), "benchmark") as progress:
        table, wall = run_benchmark(cfg, models, out, workers=args.workers, progress=progress)
    print(open(os.path.join(out, "table.md")).read())
    print(f"preparation {t_prep / 60:.1f} min, trials {wall / 60:.1f} min; results in {out} "
          f"(table.md, table.csv, trials.csv, env_*.png)")
    for m in missing_models(models):
        log.warning("benchmark: no model for %s seed %d, ranking %s (%s): its trials are failures in the table",
                    m.method, m.seed, m.ranking, m.reason)
    return 0


def add_hike(sub):
    h = sub.add_parser("hike", help="semi-autonomous hike on the long trail: interventions per km (issue 14)",
                       description="Prepares the methods' models as the benchmark does (reusing --work), then drives "
                                   "the trail of config/hike.yaml with a goal 6 m in front of the robot updated every second and a "
                                   "simulated operator who intervenes; writes hike.md, hike.csv, trajectory.png.")
    h.add_argument("--train", nargs="+", help="training shards (campus); not needed for geometric-only")
    h.add_argument("--val", nargs="+", help="validation shards")
    h.add_argument("--work", required=True, help="folder for runs and exported models (shared with benchmark)")
    h.add_argument("--out", required=True, help="results folder")
    h.add_argument("--config", help="hike YAML (default config/hike.yaml)")
    h.add_argument("--methods", help="comma-separated subset (default: the config's)")
    h.add_argument("--seeds", help="comma-separated training seeds (default: the config's)")
    h.add_argument("--length", type=positive, help="m of trail to drive from the start (default: all)")
    h.add_argument("--sim-seed", dest="sim_seed", type=seed_arg,
                   help="simulator seed of the hike: sensor noise, odometry drift, lighting (default: the config's sim_seed)")
    h.add_argument("--reuse-run", dest="reuse_run", action="append", metavar="METHOD=RUN_DIR", type=method_run,
                   help="use an existing training run instead of training again")
    h.set_defaults(func=cmd_hike)


def cmd_hike(args):
    from ..bench.config import BenchmarkConfig, EnvSpec
    from ..bench.hike import HikeConfig, check_hike_methods, per_km, run_hike, write_hike_report
    from ..bench.prepare import NoModel, missing_models, prepare_models, rankings_of
    from ..bench.trial import method_cost_source
    from ..robot import load_robot
    from ..sim.world import World

    cfg = HikeConfig.load(args.config)
    if args.methods:
        cfg.methods = [m.strip() for m in args.methods.split(",")]
        bad = check_hike_methods(cfg.methods)
        if bad:
            log.error("hike: --methods: %s", bad)
            return 2
    if args.seeds:
        cfg.seeds = parse_seeds(args.seeds)
        if cfg.seeds is None:
            log.error("hike: %s", seeds_problem(args.seeds))
            return 2
    if args.sim_seed is not None:
        cfg.sim_seed = args.sim_seed
    world = World(cfg.world)
    if world.trail is None:
        log.error("hike: world %s has no trail section", world.path)
        return 2
    robot = load_robot(cfg.robot)
    bench = BenchmarkConfig(robot=cfg.robot, seeds=cfg.seeds, methods=cfg.methods, epochs=cfg.epochs,
                            cost_epochs=cfg.cost_epochs, envs=[EnvSpec("trail", cfg.world, "default", 0)])
    rankings = rankings_of(bench.envs)
    order = next(iter(rankings.values()))
    learned = [m for m in cfg.methods if m != "geometric"]
    if learned and not args.train:
        log.error("hike: --train shards are needed for %s", ", ".join(learned))
        return 2
    reuse = dict(args.reuse_run or [])
    models = prepare_models(bench, args.train or [], args.val or [], args.work, rankings, reuse) if learned else {}
    t0 = time.monotonic()
    rows, trajs = [], {}
    total = (args.length or world.trail.length)
    for seed in cfg.seeds:
        for method in cfg.methods:
            model = models.get((method, order, seed))
            if isinstance(model, NoModel):
                log.error("hike: no model for %s seed %d (%s): not hiked", method, seed, model.reason)
                continue
            source = method_cost_source(method, robot, model_path=model, order=order)
            bar = progress_bar(int(total), f"hike {method} seed {seed}")
            if bar is not None:
                bar.unit = "m"
            last = [0]

            def progress(s, bar=bar, last=last):
                if bar is not None and int(s) > last[0]:
                    bar.update(int(s) - last[0])
                    last[0] = int(s)

            t = time.monotonic()
            res = run_hike(world, robot, source, cfg.sim_seed, cfg.params, length=args.length, progress=progress)
            if bar is not None:
                bar.close()
            reasons = [i[2] for i in res["interventions"]]
            rows.append(dict(method=method, seed=seed, covered_m=res["covered_m"], planned_m=res["planned_m"],
                             finished=res["finished"], interventions=len(reasons), per_km=per_km(res),
                             off_trail=reasons.count("off_trail"), hazard=reasons.count("hazard"),
                             wrong_fork=reasons.count("wrong_fork"), stuck=reasons.count("stuck"),
                             time_s=res["time"], wall_s=time.monotonic() - t, lookahead_m=cfg.params.lookahead,
                             goal_mode=cfg.params.goal_mode,
                             tolerance_m=cfg.params.tolerance, sim_seed=cfg.sim_seed,
                             distance_on=" ".join(f"{k}:{v:.1f}" for k, v in sorted(res["distance_on"].items()))))
            trajs[(method, seed)] = (res["trajectory"], res["interventions"])
            log.info("hike: %s seed %d: %d interventions in %.0f m (%.2f per km; %s), %.0f s simulated, %.1f min",
                     method, seed, len(reasons), res["covered_m"], per_km(res), ", ".join(reasons) or "none",
                     res["time"], rows[-1]["wall_s"] / 60)
    if not rows:
        log.error("hike: no method had a model to hike with")
        return 1
    write_hike_report(world, rows, trajs, args.out, time.monotonic() - t0, missing_models(models))
    print(open(os.path.join(args.out, "hike.md")).read())
    return 0


def add_calibrate(sub):
    cb = sub.add_parser("calibrate", help="choose the planner's terrain weight on the calibration worlds (not Table 1's)",
                        description="Drives the ground-truth demonstration on config/worlds/calib_*.yaml for a grid of "
                                    "terrain weights and picks the centre of the range where it keeps to the "
                                    "preferred terrain and reaches the goal (README: planner calibration).")
    cb.add_argument("--out", required=True, help="folder for calibration.md / calibration.json")
    cb.add_argument("--robot", default="spot", help="robot config (config/ROBOT.yaml)")
    cb.add_argument("--worlds", help="comma-separated calibration worlds (default calib_a,calib_b,calib_c)")
    cb.add_argument("--weights", help="comma-separated terrain weights (default 12.5 ... 1600, doubling)")
    cb.add_argument("--trials", type=count(1), default=3, help="trials per world and weight (default 3)")
    cb.add_argument("--seed", type=seed_arg, default=0, help="trial starts and simulator seeds")
    cb.add_argument("--workers", type=count(1), help="parallel trial processes (default: up to 2)")
    cb.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args):
    from ..bench.calibrate import CALIBRATION_WEIGHTS, CALIBRATION_WORLDS, calibrate

    try:
        weights = [float(w) for w in args.weights.split(",")] if args.weights else CALIBRATION_WEIGHTS
        worlds = [w.strip() for w in args.worlds.split(",")] if args.worlds else CALIBRATION_WORLDS
    except ValueError:
        log.error("calibrate: --weights must be comma-separated numbers, got %r", args.weights)
        return 2
    if not all(math.isfinite(w) and 0 < w <= 100000 for w in weights):  # the core's terrain_weight range
        log.error("calibrate: --weights must be in (0, 100000], got %r", args.weights)
        return 2
    try:
        with CountProgress(len(weights) * len(worlds) * args.trials, "calibrate") as progress:
            chosen, _ = calibrate(args.out, robot=args.robot, worlds=worlds, weights=weights, trials=args.trials,
                                  seed=args.seed, workers=args.workers, progress=progress)
    except ValueError as e:
        log.error("%s", e)
        return 2
    print(open(os.path.join(args.out, "calibration.md")).read())
    if chosen is None:
        log.error("calibrate: no terrain weight lets the demonstration keep to the preferred terrain")
        return 1
    print(f"set `planner: terrain_weight: {chosen:g}` in config/{args.robot}.yaml")
    return 0


def add_check_worlds(sub):
    c = sub.add_parser("check-worlds", help="check that each benchmark environment's demonstration keeps to the preferred terrain",
                       description="Drives only the demonstration (the planner on ground-truth costs) in every "
                                   "environment of the benchmark config, from the starts of seeds Table 1 does not use, "
                                   "and fails (exit 1) when one reaches no goal or drives more than min_traverse m "
                                   "below the best terrain of its route (README: Table 1, the environments).")
    c.add_argument("--out", required=True, help="folder for worldcheck.md / worldcheck.json")
    c.add_argument("--config", help="benchmark YAML (default config/benchmark.yaml)")
    c.add_argument("--envs", help="comma-separated subset: names (1, '6 (a)') or worlds (env1, env6:b)")
    c.add_argument("--seeds", help="comma-separated trial seeds (default 100,101,102, which Table 1 does not use)")
    c.add_argument("--trials", type=count(1, 1000), help="trials per environment and seed (default: the config's trials)")
    c.add_argument("--workers", type=count(1), help="parallel trial processes (default: up to 2)")
    c.set_defaults(func=cmd_check_worlds)


def cmd_check_worlds(args):
    from ..bench.config import BenchmarkConfig
    from ..bench.worldcheck import CHECK_SEEDS, check_worlds

    cfg = BenchmarkConfig.load(args.config)
    if not select_envs(cfg, args.envs, "check-worlds"):
        return 2
    if args.trials is not None:
        cfg.trials = args.trials
    seeds = parse_seeds(args.seeds) if args.seeds else CHECK_SEEDS
    if seeds is None:
        log.error("check-worlds: %s", seeds_problem(args.seeds))
        return 2
    with CountProgress(len(cfg.envs) * cfg.trials * len(seeds), "check-worlds") as progress:
        faults = check_worlds(cfg, args.out, seeds=seeds, workers=args.workers, progress=progress)
    print(open(os.path.join(args.out, "worldcheck.md")).read())
    bad = [n for n, f in faults.items() if f]
    if bad:
        log.error("check-worlds: the demonstration leaves the preferred terrain in Env. %s: fix the world "
                  "before any method is driven there", ", ".join(bad))
        return 1
    return 0


def add_drive(sub):
    dr = sub.add_parser("drive", help="one closed-loop run of the nodelet pipeline (roslaunch sim.launch) to the world's goal")
    dr.add_argument("--world", default="env1", help="a world with an evaluation section (default env1)")
    dr.add_argument("--variant", default="default", help="preference variant for the report (env6: a or b)")
    dr.add_argument("--model", help="exported TorchScript cost model (`export`); required unless --geometric")
    dr.add_argument("--geometric", action="store_true", help="planner without its terrain term")
    dr.add_argument("--robot", default="spot", help="spot or jackal (config/ROBOT.yaml; default spot)")
    dr.add_argument("--speed", type=positive, default=1.0, help="simulated seconds per wall second (default 1)")
    dr.add_argument("--timeout", type=positive, default=120.0, help="s of simulated time before giving up")
    dr.add_argument("--seed", type=seed_arg, default=0, help=f"simulator seed, in {SEED_RANGE} (default 0)")
    dr.add_argument("--preference-order", metavar="ORDER",
                    help="before the goal, set the costmap's preference order at runtime (~set_preference_order, no "
                         "retraining): terrain names or cluster ids ('a=b>c'), or 'env' for the --variant's ranking")
    dr.add_argument("--out", required=True, help="folder for trajectory.png, costmap.png, summary.json")
    dr.set_defaults(func=cmd_drive)


def cmd_drive(args):
    from ..drive import drive

    try:
        res = drive(args.world, args.model, args.out, robot=args.robot, speed=args.speed, timeout=args.timeout,
                    seed=args.seed, use_terrain=not args.geometric, variant=args.variant,
                    preference_order=args.preference_order)
    except RuntimeError as exc:  # the run failed (roslaunch did not come up, exited early); all stopped
        log.error("drive: %s", exc)
        return 1
    print(f"world {res['world']}: goal {'REACHED' if res['reached'] else 'NOT reached'} "
          f"(closest {res['min_goal_distance_m']:.2f} m, planner status {res['status']!r}) after {res['time_s']:.1f} s "
          f"simulated, {res['length_m']:.1f} m driven")
    if res.get("runtime_preference_order"):
        print(f"preference order set at runtime: {res['runtime_preference_order']['message']}")
    print("terrains traversed (m): " + ", ".join(f"{k} {v:.1f}" for k, v in res["traversed_m"].items()))
    print(f"{100 * res['fraction_on_preferred']:.1f} % of the {res['length_m']:.1f} m driven on the preferred terrain "
          f"({', '.join(res['preferred_terrains'])})")
    for k, v in res["pictures"].items():
        print(f"{k}: {v}")
    return 0 if res["reached"] else 1
