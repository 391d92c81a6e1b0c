"""Command-line interface: `/usr/bin/python3 -m sterling <command> [options]`."""
import argparse
import logging
import math
import os
import sys
import time

log = logging.getLogger("sterling")


def _progress_bar(total, desc):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - python3-tqdm is installed by setup.sh
        return None
    return tqdm(total=total, desc=desc, unit="s", dynamic_ncols=True, leave=True, file=sys.stderr,
                disable=None)


def _parse_pose(text):
    import math

    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,yaw_deg (m, m, deg), got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise argparse.ArgumentTypeError(f"expected x,y,yaw_deg (m, m, deg) with finite numbers, got {text!r}")
    return (x, y, math.radians(yaw))


def _positive(text):
    """argparse type: a finite number > 0 (durations, scales, speeds)."""
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return v


def _count(lo):
    """argparse type: an integer >= lo."""

    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}, got {text!r}")
        return v

    parse.__name__ = f"integer >= {lo}"
    return parse


def cmd_simulate(args):
    import numpy as np

    from .robot import load_robot
    from .sim.rosio import write_bag
    from .sim.simulator import Simulator, TeleopPolicy, world_start
    from .sim.world import World

    world = World(args.world)
    robot = load_robot(args.robot)
    jobs = []
    if args.recipe == "paper":
        # The paper's collection: per terrain, 8 trajectories of 5 minutes on that terrain only,
        # 4 for training and 4 for validation.
        minutes = 5.0 * args.scale if args.minutes is None else args.minutes
        terrains = args.terrains.split(",") if args.terrains else [
            t for t in world.terrains_present if world.regions_of(t)]
        for name in terrains:
            regions = world.regions_of(name)
            if not regions:
                raise SystemExit(f"simulate: world {world.path} has no region of terrain {name!r}")
            region = max(regions, key=lambda r: r.area)
            for k in range(args.trajectories):
                split = "train" if k < args.trajectories // 2 else "val"
                seed = args.seed * 100000 + world.library[name].id * 100 + k
                out = os.path.join(args.out, split, f"{name}_{k}.bag")
                jobs.append(dict(out=out, seed=seed, minutes=minutes, region=region, start=None))
    else:
        if args.minutes is None:
            raise SystemExit("simulate: --minutes is required (or use --recipe paper)")
        region = None
        if args.terrain:
            regions = world.regions_of(args.terrain)
            if not regions:
                raise SystemExit(f"simulate: world {world.path} has no region of terrain {args.terrain!r}")
            region = max(regions, key=lambda r: r.area)
        jobs.append(dict(out=args.out, seed=args.seed, minutes=args.minutes, region=region, start=args.start))

    for job in jobs:  # argparse refuses minutes <= 0; this is the tiny end (no simulation step at all)
        if job["minutes"] * 60.0 * robot.odom_rate < 1.0:
            log.error("simulate: %g minutes is shorter than one simulation step (%g s): nothing to record",
                      job["minutes"], 1.0 / robot.odom_rate)
            return 2
    log.info("world %s (%s), robot %s, %d bag(s)", world.name, world.path, robot.name, len(jobs))
    t_start = time.time()
    total_sim = 0.0
    for i, job in enumerate(jobs):
        if args.recipe and os.path.exists(job["out"]) and not args.overwrite:
            log.info("%s exists: skipped (use --overwrite to redo)", job["out"])
            continue
        rng = np.random.default_rng(job["seed"])
        start = job["start"]
        if start is None and job["region"] is not None:
            start = _random_start(world, job["region"], rng)
        elif start is None:
            start = world_start(world)
        sim = Simulator(world, robot, seed=job["seed"], start=start, scan=False)
        policy = TeleopPolicy(world, np.random.default_rng([job["seed"], 1]), region=job["region"])
        duration = job["minutes"] * 60.0
        bar = _progress_bar(int(round(duration)), f"[{i + 1}/{len(jobs)}] {os.path.basename(job['out'])}")
        last = [0]

        def progress(done, steps, bar=bar, last=last, duration=duration):
            if bar is not None:
                sec = int(done / steps * duration)
                bar.update(sec - last[0])
                last[0] = sec

        t0 = time.time()
        info = write_bag(job["out"], sim, policy, duration, progress=progress)
        if bar is not None:
            bar.close()
        wall = time.time() - t0
        total_sim += info["duration"]
        log.info("wrote %s: %.0f s simulated (%.1fx real time), %.1f m driven, seed %d%s", job["out"], info["duration"],
                 info["duration"] / max(wall, 1e-9), info["distance"], job["seed"],
                 f", {info['collisions']} blocked steps" if info["collisions"] else "")
    log.info("done: %.0f s simulated in %.0f s", total_sim, time.time() - t_start)
    return 0


def _section(args, name):
    """The `name` section of --config (default config/training.yaml)."""
    from .config import CONFIG_DIR, ConfigError, load_yaml

    path = args.config or os.path.join(CONFIG_DIR, "training.yaml")
    data = load_yaml(path)
    sec = data.get(name, {}) or {}
    if not isinstance(sec, dict):
        raise ConfigError(path, name, "expected a mapping")
    return path, dict(sec)


def _options(args, name, build, overrides=()):
    """`build(section)` on the `name` section of --config with the command-line `overrides` applied
    (those not None); a bad value is a ConfigError naming the file and the section."""
    from .config import ConfigError

    path, sec = _section(args, name)
    for key in overrides:
        if getattr(args, key, None) is not None:
            sec[key] = getattr(args, key)
    try:
        return build(sec)
    except (TypeError, ValueError) as exc:
        raise ConfigError(path, name, str(exc)) from None


def _find_bags(paths):
    bags = []
    for p in paths:
        if os.path.isdir(p):
            for root, _, files in os.walk(p):
                bags += [os.path.join(root, f) for f in sorted(files) if f.endswith(".bag")]
        else:
            bags.append(p)
    return sorted(bags)


def cmd_extract(args):
    from .data.extract import ExtractOptions, extract_bags
    from .robot import load_robot

    options = _options(args, "extract", ExtractOptions.from_dict,
                       ("sample_spacing", "skip_start", "min_patches", "max_patches"))
    robot = load_robot(args.robot)
    bags = _find_bags(args.bags)
    if not bags:
        log.error("extract: no .bag files in %s", ", ".join(args.bags))
        return 1
    missing = [b for b in bags if not os.path.isfile(b)]
    if missing:
        log.error("extract: no such bag: %s", ", ".join(missing))
        return 1

    def progress_factory(i, bag):
        try:
            from tqdm import tqdm
        except ImportError:
            return None
        bar = tqdm(total=100, desc=f"[{i + 1}/{len(bags)}] {os.path.basename(bag)}", unit="%", file=sys.stderr,
                   leave=False, disable=None)

        class P:
            def __call__(self, done, total):
                bar.n = int(100 * done / max(total, 1))
                bar.refresh()

            def close(self):
                bar.close()

        return P()

    done, failed = extract_bags(bags, robot, args.out, options, overwrite=args.overwrite,
                                progress_factory=progress_factory)
    log.info("extract: %d shard(s) in %s, %d bag(s) failed", len(done), args.out, len(failed))
    for bag, why in failed:
        log.error("failed: %s", why)
    return 1 if failed else 0


def cmd_train(args):
    from .train import TrainConfig, train

    cfg = _options(args, "train", TrainConfig.from_dict,
                   ("objective", "method", "epochs", "batch_size", "seed", "lr", "device", "threads", "augment"))
    out = train(args.data, args.out, cfg, resume=args.resume, val_paths=args.val)
    log.info("train: wrote %s", out)
    return 0


def cmd_evaluate(args):
    from .evaluate import METHODS, evaluate

    _, sec = _section(args, "train")
    if args.epochs is not None:
        sec["epochs"] = args.epochs
    if args.batch_size is not None:
        sec["batch_size"] = args.batch_size
    methods = args.methods.split(",") if args.methods else list(METHODS)
    rows = evaluate(args.train, args.val, args.out, methods, sec, seed=args.seed, tsne=not args.no_tsne)
    print(open(os.path.join(args.out, "evaluate.md")).read())
    return 0 if rows else 1


def cmd_cluster(args):
    from .cluster import run_cluster

    _, sec = _section(args, "cluster")
    k_max = args.k_max or sec.get("k_max", 19)
    res = run_cluster(args.model, args.data, args.out, k_max=k_max, n_init=sec.get("n_init", 20),
                      examples=sec.get("examples", 16), seed=sec.get("seed", 0))
    print(f"k = {res['k']} clusters (silhouette {res['silhouette']:.3f}); grids: {args.out}/cluster_*.png, "
          f"{args.out}/clusters.png; t-SNE: {args.out}/tsne.png")
    return 0


def cmd_rank(args):
    from .cluster import load_clusters
    from .rank import RankError, order_from_terrains, parse_order, save_preferences, serve

    clusters = load_clusters(args.clusters)
    out = args.out or os.path.join(os.path.dirname(clusters["path"]), "preferences.yaml")
    try:
        # An empty or blank option is an error (parse_order says so), not a request for the page.
        if args.order is not None:
            tiers = parse_order(args.order, clusters["k"], "--order")
            data = save_preferences(out, clusters, tiers, "cli")
        elif args.order_terrains is not None:
            tiers = order_from_terrains(clusters, args.order_terrains)
            data = save_preferences(out, clusters, tiers, f"simulated operator: {args.order_terrains}")
        else:
            data = serve(clusters, out, port=args.port)
    except RankError as exc:
        log.error("rank: %s", exc)
        return 2
    print(f"saved {out}: {data['order']}")
    return 0


UTILITY_KEYS = ("head", "epochs", "lr", "margin", "agreement_weight", "min_tier_gap", "holdout", "seed", "max_samples")


def cmd_fit_utility(args):
    from .config import ConfigError
    from .utility import TierSeparationError, run_fit_utility

    path, sec = _section(args, "utility")
    unknown = sorted(set(sec) - set(UTILITY_KEYS))
    if unknown:
        raise ConfigError(path, "utility", f"unknown utility option(s): {', '.join(unknown)} "
                                           f"(known: {', '.join(UTILITY_KEYS)})")
    for key in UTILITY_KEYS:
        if getattr(args, key, None) is not None:
            sec[key] = getattr(args, key)
    try:
        report, table = run_fit_utility(args.model, args.clusters, args.preferences, args.data, args.out,
                                        val_paths=args.val, **sec)
    except TierSeparationError as exc:
        print(exc.table)
        log.error("fit-utility: %s", exc)
        return 1
    for k, v in report.items():
        if isinstance(v, float):
            print(f"{k}: {v:.3f}")
    print(table)
    return 0


def cmd_export(args):
    import numpy as np

    from .data.dataset import Dataset
    from .export import check_utility, export_model
    from .io import InputError
    from .train import load_model

    # Every input is checked before anything is written: a fault is one line naming the file.
    model, info = load_model(args.model)
    head, udata = check_utility(args.utility, model, args.model)
    data = Dataset.load(args.data)
    if data.patch_px != info["patch_px"]:
        raise InputError(args.model, f"trained on {info['patch_px']} px patches, but the --data shards have "
                                     f"{data.patch_px} px patches ({data.shards[0].path})")
    if os.path.isdir(args.out):
        raise InputError(args.out, "is a folder; --out is the model file to write")
    rng = np.random.default_rng(0)
    samples = data.best_patch(np.sort(rng.permutation(len(data))[:64]))
    meta = {"patch_px": info["patch_px"], "patch_m": info["patch_m"], "method": info["config"]["method"],
            "objective": info["config"]["objective"], "training": info["config"], "preference_order": udata["order"],
            "preference_terrains": udata.get("tiers_majority_terrain"), "utility_report": udata.get("report", {}),
            "streams": info["streams"]}
    diff = export_model(model.visual, head, args.out, meta, samples)
    print(f"wrote {args.out} (TorchScript matches eager to {diff:.1e})")
    return 0


def cmd_train_cost(args):
    from .baselines import train_cost_baseline
    from .train import TrainConfig

    cfg = _options(args, "train", TrainConfig.from_dict, ("epochs", "seed"))
    diff = train_cost_baseline(args.data, args.out, args.method, args.order_terrains or "", cfg,
                               val_paths=args.val or None)
    print(f"wrote {args.out} (TorchScript matches eager to {diff:.1e})")
    return 0


def cmd_benchmark(args):
    from .benchmark import BenchmarkConfig, prepare_models, ranking_of, run_benchmark, terrain_order
    from .sim.world import World

    cfg = BenchmarkConfig.load(args.config)
    if args.envs:
        wanted = [e.strip() for e in args.envs.split(",")]
        cfg.envs = [e for e in cfg.envs if e.name in wanted or e.world in wanted or f"{e.world}:{e.variant}" in wanted]
        if not cfg.envs:
            log.error("benchmark: no environment matches --envs %s", args.envs)
            return 2
    if args.methods:
        from .benchmark import ABLATIONS, METHODS

        cfg.methods = [m.strip() for m in args.methods.split(",")]
        bad = [m for m in cfg.methods if m not in METHODS + ABLATIONS]
        if bad:
            log.error("benchmark: unknown method %r (known: %s)", bad[0], ", ".join(METHODS + ABLATIONS))
            return 2
    for key in ("trials", "epochs"):
        if getattr(args, key) is not None:
            setattr(cfg, key, getattr(args, key))
    if args.seed is not None:
        cfg.seeds = [args.seed]
    if args.seeds:
        try:
            cfg.seeds = sorted({int(k) for k in args.seeds.split(",")})
        except ValueError:
            log.error("benchmark: --seeds must be comma-separated integers, got %r", args.seeds)
            return 2
    if args.cost_epochs is not None:
        cfg.cost_epochs = args.cost_epochs
    rankings = {}
    for env in cfg.envs:
        order = terrain_order(ranking_of(World(env.world), env.variant))
        if order not in rankings.values():
            rankings[f"r{len(rankings)}"] = order
    reuse = dict(kv.split("=", 1) for kv in args.reuse_run or [])
    learned = [m for m in cfg.methods if m != "geometric"]
    if learned and not args.train:
        log.error("benchmark: --train shards are needed for %s", ", ".join(learned))
        return 2
    t0 = time.monotonic()
    models = prepare_models(cfg, args.train or [], args.val or [], args.work, rankings, reuse) if learned else {}
    t_prep = time.monotonic() - t0
    out = args.out or os.path.join(args.work, "results")
    bar = _progress_bar(len(cfg.envs) * cfg.trials * len(cfg.seeds), "benchmark")
    if bar is not None:
        bar.unit = "trial"

    def progress(done, total):
        if bar is not None:
            bar.n = done
            bar.refresh()

    table, wall = run_benchmark(cfg, models, out, workers=args.workers, progress=progress)
    if bar is not None:
        bar.close()
    print(open(os.path.join(out, "table.md")).read())
    print(f"preparation {t_prep / 60:.1f} min, trials {wall / 60:.1f} min; results in {out} "
          f"(table.md, table.csv, trials.csv, env_*.png)")
    return 0


def cmd_calibrate(args):
    from .benchmark import CALIBRATION_WEIGHTS, CALIBRATION_WORLDS, calibrate

    try:
        weights = [float(w) for w in args.weights.split(",")] if args.weights else CALIBRATION_WEIGHTS
        worlds = [w.strip() for w in args.worlds.split(",")] if args.worlds else CALIBRATION_WORLDS
    except ValueError:
        log.error("calibrate: --weights must be comma-separated numbers, got %r", args.weights)
        return 2
    if not all(math.isfinite(w) and w > 0 for w in weights):
        log.error("calibrate: --weights must be positive")
        return 2
    bar = _progress_bar(len(weights) * len(worlds) * args.trials, "calibrate")

    def progress(done, total):
        if bar is not None:
            bar.n = done
            bar.refresh()

    try:
        chosen, _ = calibrate(args.out, robot=args.robot, worlds=worlds, weights=weights, trials=args.trials,
                              seed=args.seed, workers=args.workers, progress=progress)
    except ValueError as e:
        log.error("%s", e)
        return 2
    if bar is not None:
        bar.close()
    print(open(os.path.join(args.out, "calibration.md")).read())
    if chosen is None:
        log.error("calibrate: no terrain weight lets the demonstration keep to the preferred terrain")
        return 1
    print(f"set `planner: terrain_weight: {chosen:g}` in config/{args.robot}.yaml")
    return 0


def cmd_drive(args):
    from .drive import drive

    try:
        res = drive(args.world, args.model, args.out, robot=args.robot, speed=args.speed, timeout=args.timeout,
                    seed=args.seed, use_terrain=not args.geometric, variant=args.variant)
    except RuntimeError as exc:  # the run failed (roslaunch did not come up, exited early); all stopped
        log.error("drive: %s", exc)
        return 1
    print(f"world {res['world']}: goal {'REACHED' if res['reached'] else 'NOT reached'} "
          f"(closest {res['min_goal_distance_m']:.2f} m, planner status {res['status']!r}) after {res['time_s']:.1f} s "
          f"simulated, {res['length_m']:.1f} m driven")
    print("terrains traversed (m): " + ", ".join(f"{k} {v:.1f}" for k, v in res["traversed_m"].items()))
    print(f"{100 * res['fraction_on_preferred']:.1f} % of the {res['length_m']:.1f} m driven on the preferred terrain "
          f"({', '.join(res['preferred_terrains'])})")
    for k, v in res["pictures"].items():
        print(f"{k}: {v}")
    return 0 if res["reached"] else 1


def cmd_gallery(args):
    from .sim.gallery import make_gallery

    for path in make_gallery(args.out, args.world, args.robot, args.seed):
        print(path)
    return 0


def _random_start(world, region, rng):
    import math

    lo, hi = region.polygon.min(axis=0), region.polygon.max(axis=0)
    for _ in range(1000):
        x, y = rng.uniform(lo, hi)
        if region.contains(x, y, margin=1.0) and world.is_free(x, y, margin=1.0):
            return (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    raise SystemExit(f"simulate: region {region.name!r} has no free start pose 1 m from its edges")


def build_parser():
    p = argparse.ArgumentParser(prog="python3 -m sterling", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = p.add_subparsers(dest="command", metavar="command")
    s = sub.add_parser("simulate", help="write simulated rosbags (camera, IMU, joints, feet, odometry, ground truth)",
                       description="Drive a simulated robot through a world with teleoperation-like random "
                                   "trajectories and write a rosbag. Deterministic for a seed.")
    s.add_argument("--world", default="campus", help="world name in config/worlds or a YAML path (default: campus)")
    s.add_argument("--robot", default="spot", help="spot, jackal or a robot YAML path (default: spot)")
    s.add_argument("--minutes", type=_positive, help="length of the trajectory, minutes (> 0)")
    s.add_argument("--seed", type=_count(0), default=0, help="random seed, >= 0 (default 0)")
    s.add_argument("--out", required=True, help="output bag (a folder with --recipe)")
    s.add_argument("--terrain", help="confine the trajectory to the largest region of this terrain")
    s.add_argument("--start", type=_parse_pose, help="start pose x,y,yaw_deg (default: the world's evaluation start or centre)")
    s.add_argument("--recipe", choices=["paper"], help="paper: per terrain 8 trajectories (4 train, 4 val) of 5 min")
    s.add_argument("--scale", type=_positive, default=1.0, help="with --recipe: scale the 5-minute length (e.g. 0.1)")
    s.add_argument("--trajectories", type=_count(1), default=8, help="with --recipe: trajectories per terrain (default 8)")
    s.add_argument("--terrains", help="with --recipe: comma-separated subset of terrains")
    s.add_argument("--overwrite", action="store_true", help="with --recipe: redo bags that exist")
    s.set_defaults(func=cmd_simulate)

    e = sub.add_parser("extract", help="rosbags -> dataset shards of multi-viewpoint patches and IPT spectra",
                       description="Extracts one shard per bag (resumable: finished shards are skipped) with the "
                                   "C++ core's BEV warp, viewpoint buffer and spectral window.")
    e.add_argument("bags", nargs="+", help="bag files or folders (searched recursively)")
    e.add_argument("--robot", default="spot", help="robot config (default spot)")
    e.add_argument("--out", required=True, help="output folder for the shards")
    e.add_argument("--config", help="training YAML (default config/training.yaml), section extract")
    e.add_argument("--sample-spacing", dest="sample_spacing", type=float, help="m between samples")
    e.add_argument("--skip-start", dest="skip_start", type=float, help="s skipped at the start of a bag")
    e.add_argument("--min-patches", dest="min_patches", type=int)
    e.add_argument("--max-patches", dest="max_patches", type=int)
    e.add_argument("--overwrite", action="store_true", help="redo shards that exist")
    e.set_defaults(func=cmd_extract)

    t = sub.add_parser("train", help="train STERLING (or a self-supervised baseline) on shards",
                       description="Visual encoder + IPT encoder + projector with the VICReg-based STERLING "
                                   "objective (paper Eq. 1). A checkpoint after every epoch; --resume continues.")
    t.add_argument("data", nargs="+", help="training shards or folders of shards")
    t.add_argument("--val", nargs="+", help="validation shards (for the validation loss curve)")
    t.add_argument("--out", required=True, help="run folder")
    t.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    t.add_argument("--objective", choices=["vi+mm", "vi", "mm"])
    t.add_argument("--method", choices=["sterling", "rae", "ser", "random"])
    t.add_argument("--epochs", type=int)
    t.add_argument("--batch-size", dest="batch_size", type=int)
    t.add_argument("--lr", type=float)
    t.add_argument("--seed", type=int)
    t.add_argument("--device", choices=["auto", "cpu", "cuda"])
    t.add_argument("--threads", type=int)
    t.add_argument("--no-augment", dest="augment", action="store_false", default=None,
                   help="train without augmentations")
    t.add_argument("--resume", action="store_true", help="continue from the run folder's checkpoint")
    t.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="unsupervised classification study: STERLING vs ablations and baselines",
                        description="Trains (or reuses, in OUT/runs) every method on the training shards, then "
                                    "k-means on the validation encodings, accuracy after Hungarian matching; writes "
                                    "evaluate.md, evaluate.csv and tsne.png.")
    ev.add_argument("--train", nargs="+", required=True, help="training shards or folders")
    ev.add_argument("--val", nargs="+", required=True, help="validation shards or folders (with ground truth)")
    ev.add_argument("--out", required=True)
    ev.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    ev.add_argument("--methods", help="comma-separated subset of sterling,vi,mm,rae,ser,random")
    ev.add_argument("--epochs", type=int)
    ev.add_argument("--batch-size", dest="batch_size", type=int)
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--no-tsne", action="store_true")
    ev.set_defaults(func=cmd_evaluate)

    c = sub.add_parser("cluster", help="k-means on the learned features (k by silhouette) + example grids",
                       description="Clusters the training patches' features for k = 2..k_max, picks k by "
                                   "silhouette score, writes clusters.yaml and one PNG grid per cluster.")
    c.add_argument("--model", required=True, help="a run's model.pt")
    c.add_argument("--data", nargs="+", required=True, help="training shards or folders")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--k-max", dest="k_max", type=int)
    c.add_argument("--config", help="training YAML (default config/training.yaml), section cluster")
    c.set_defaults(func=cmd_cluster)

    r = sub.add_parser("rank", help="the operator ranks the clusters (web page on 127.0.0.1, or --order)",
                       description="Without --order, serves a page on 127.0.0.1 that shows each cluster's examples "
                                   "and saves the ranking (ties allowed) to preferences.yaml.")
    r.add_argument("--clusters", required=True, help="clusters.yaml or its folder")
    how = r.add_mutually_exclusive_group()
    how.add_argument("--order", help='e.g. "2>0=3>1": 2 preferred over 0 and 3 (tied), over 1')
    how.add_argument("--order-terrains", dest="order_terrains",
                     help='simulated operator: rank clusters by their true majority terrain, e.g. "cement_sidewalk>grass>bush"')
    r.add_argument("--port", type=int, default=0, help="web page port on 127.0.0.1 (0 = any free port)")
    r.add_argument("--out", help="preferences YAML (default: next to clusters.yaml)")
    r.set_defaults(func=cmd_rank)

    u = sub.add_parser(
        "fit-utility", help="fit the cost head to the operator's ranking (default: rank regression, costs in [0, 1])",
        description="Fits a cost head on the frozen features of --model: `rank` (default, the authors' code): a "
                    "2-layer MLP regressed to each tier's linear cost i/(n-1) on two viewpoints per sample, plus a "
                    "viewpoint-agreement term, tier-balanced; `paper`: the paper's utility u >= 0 with cost exp(-u) "
                    "(margin ranking loss), calibrated through the tier means onto i/(n-1). Prints the held-out "
                    "costs per operator tier (and per true terrain on simulated shards) and fails (exit 1, nothing "
                    "written) when adjacent tiers' mean costs differ by less than --min-tier-gap. Defaults from "
                    "the utility section of --config; options override it.")
    u.add_argument("--model", required=True, help="a run's model.pt (its visual encoder is frozen)")
    u.add_argument("--clusters", required=True, help="clusters.yaml or its folder")
    u.add_argument("--preferences", required=True, help="preferences.yaml (from `rank`)")
    u.add_argument("--data", nargs="+", required=True, help="training shards")
    u.add_argument("--val", nargs="+", help="held-out shards for the report and the tier check (default: the last "
                                            "--holdout of each training shard)")
    u.add_argument("--out", required=True, help="utility.pt")
    u.add_argument("--config", help="training YAML (default config/training.yaml), section utility")
    u.add_argument("--head", choices=["rank", "paper"], help="rank (default) | paper (exp(-u), calibrated)")
    u.add_argument("--epochs", type=int, help="passes over the samples (rank head: batches of 256 samples; "
                                              "paper head: 1024 pairs per step; default 300)")
    u.add_argument("--lr", type=float, help="Adam learning rate (default 1e-3)")
    u.add_argument("--margin", type=float, help="paper head: utility gap between adjacent tiers (default 1)")
    u.add_argument("--agreement-weight", dest="agreement_weight", type=float,
                   help="rank head: weight of the squared cost difference of two viewpoints (default 1)")
    u.add_argument("--min-tier-gap", dest="min_tier_gap", type=float,
                   help="cost units: required held-out mean(tier i+1) - mean(tier i) (default half the linear "
                        "targets' spacing, 0.5/(n-1) for n tiers: 0.1 for 6; 0 disables the check)")
    u.add_argument("--holdout", type=float, help="without --val: fraction of each training shard (its last "
                                                 "samples in time) held out (default 0.2)")
    u.add_argument("--seed", type=int, help="default 0")
    u.set_defaults(func=cmd_fit_utility)

    x = sub.add_parser("export", help="one TorchScript file for the costmap nodelet (verified against eager)")
    x.add_argument("--model", required=True)
    x.add_argument("--utility", required=True)
    x.add_argument("--data", nargs="+", required=True, help="shards for the verification patches")
    x.add_argument("--out", required=True, help="model file, e.g. sterling.pt")
    x.set_defaults(func=cmd_export)

    tc = sub.add_parser("train-cost", help="cost-model baselines: fully-supervised (ground truth) or RCA-like (IMU roughness)",
                        description="Trains a visual cost regressor end to end and exports it in the costmap contract.")
    tc.add_argument("data", nargs="+", help="training shards")
    tc.add_argument("--method", required=True, choices=["supervised", "rca"])
    tc.add_argument("--order-terrains", dest="order_terrains",
                    help='supervised: terrain preference, e.g. "cement_sidewalk>grass>bush" (costs linear in the tier)')
    tc.add_argument("--out", required=True, help="exported model file")
    tc.add_argument("--val", nargs="+", help="validation shards: keep the epoch of lowest held-out MSE and report "
                                            "held-out costs per preference tier")
    tc.add_argument("--epochs", type=int)
    tc.add_argument("--seed", type=int)
    tc.add_argument("--config", help="training YAML (default config/training.yaml), section train")
    tc.set_defaults(func=cmd_train_cost)

    b = sub.add_parser("benchmark", help="closed-loop preference-alignment benchmark (the paper's Table 1)",
                       description="Trains every learned method once on --train (reusing what --work holds), then "
                                   "drives each environment of config/benchmark.yaml with every method.")
    b.add_argument("--train", nargs="+", help="training shards (campus); not needed for geometric-only")
    b.add_argument("--val", nargs="+", help="validation shards (loss curves, utility agreement)")
    b.add_argument("--work", required=True, help="folder for runs, clusters, utilities and exported models")
    b.add_argument("--out", help="results folder (default WORK/results)")
    b.add_argument("--config", help="benchmark YAML (default config/benchmark.yaml)")
    b.add_argument("--envs", help="comma-separated subset: names (1, '6 (a)') or worlds (env1, env6:b)")
    b.add_argument("--methods", help="comma-separated subset of geometric,rca,ser,supervised,sterling "
                                     "(ablation: sterling-tiers, needs sterling's run)")
    b.add_argument("--trials", type=int, help="trials per environment, method and seed")
    b.add_argument("--seed", type=int, help="one seed (training and trial starts) instead of the config's seeds")
    b.add_argument("--seeds", help="comma-separated seeds, e.g. 0,1,2 (each trains the learned methods again)")
    b.add_argument("--epochs", type=int, help="encoder training epochs (STERLING, SE-R-like)")
    b.add_argument("--cost-epochs", dest="cost_epochs", type=int, help="supervised / RCA-like epochs")
    b.add_argument("--reuse-run", dest="reuse_run", action="append", metavar="METHOD=RUN_DIR",
                   help="use an existing training run (e.g. from evaluate) instead of training again")
    b.add_argument("--workers", type=int, help="parallel trial processes (default: up to 2)")
    b.set_defaults(func=cmd_benchmark)

    cb = sub.add_parser("calibrate", help="choose the planner's terrain weight on the calibration worlds (not Table 1's)",
                        description="Drives the ground-truth demonstration on config/worlds/calib_*.yaml for a grid of "
                                    "terrain weights and picks the centre of the range where it keeps to the "
                                    "preferred terrain and reaches the goal (README: planner calibration).")
    cb.add_argument("--out", required=True, help="folder for calibration.md / calibration.json")
    cb.add_argument("--robot", default="spot", help="robot config (config/ROBOT.yaml)")
    cb.add_argument("--worlds", help="comma-separated calibration worlds (default calib_a,calib_b,calib_c)")
    cb.add_argument("--weights", help="comma-separated terrain weights (default 12.5 ... 1600, doubling)")
    cb.add_argument("--trials", type=int, default=3, help="trials per world and weight (default 3)")
    cb.add_argument("--seed", type=int, default=0, help="trial starts and simulator seeds")
    cb.add_argument("--workers", type=int, help="parallel trial processes (default: up to 2)")
    cb.set_defaults(func=cmd_calibrate)

    dr = sub.add_parser("drive", help="one closed-loop run of the nodelet pipeline (roslaunch sim.launch) to the world's goal")
    dr.add_argument("--world", default="env1", help="a world with an evaluation section (default env1)")
    dr.add_argument("--variant", default="default", help="preference variant for the report (env6: a or b)")
    dr.add_argument("--model", help="exported TorchScript cost model (`export`); required unless --geometric")
    dr.add_argument("--geometric", action="store_true", help="planner without its terrain term")
    dr.add_argument("--robot", default="spot")
    dr.add_argument("--speed", type=_positive, default=1.0, help="simulated seconds per wall second (default 1)")
    dr.add_argument("--timeout", type=_positive, default=120.0, help="s of simulated time before giving up")
    dr.add_argument("--seed", type=int, default=0)
    dr.add_argument("--out", required=True, help="folder for trajectory.png, costmap.png, summary.json")
    dr.set_defaults(func=cmd_drive)

    g = sub.add_parser("gallery", help="pictures of the simulator: a camera frame per terrain, a BEV, the world map")
    g.add_argument("--world", default="campus")
    g.add_argument("--robot", default="spot")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--out", default="docs/sim", help="output folder (default docs/sim)")
    g.set_defaults(func=cmd_gallery)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import signal

    from .config import ConfigError
    from .io import one_line

    # Bad input is one line naming the file and the fault (the traceback only with -v), never a crash.
    try:
        return args.func(args)
    except ConfigError as exc:
        log.debug("traceback", exc_info=True)
        log.error("%s", one_line(exc, 2000))
        return 2
    except ValueError as exc:  # bad inputs the commands check (shards, options, checkpoints)
        log.debug("traceback", exc_info=True)
        log.error("%s: %s", args.command, one_line(exc, 2000))
        return 2
    except OSError as exc:  # a file that cannot be read or written
        log.debug("traceback", exc_info=True)
        where = f"{exc.filename}: " if exc.filename else ""
        log.error("%s: %s%s", args.command, where, one_line(exc.strerror or exc, 2000))
        return 2
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM / SIGHUP where a command handles them (drive)
        signum = getattr(exc, "signum", signal.SIGINT)
        log.error("interrupted (%s)", signal.Signals(signum).name)
        return 128 + signum
