"""Subcommands from the simulator to the training data: `simulate` (rosbags), `extract` (shards),
`gallery` (pictures of the simulator)."""
import contextlib
import logging
import os
import time

from ..config import SEED_RANGE
from ..jobs import default_workers, map_jobs
from .common import CountProgress, count, find_bags, from_config, parse_pose, positive, progress_bar, seed_arg

log = logging.getLogger("sterling")


def add_simulate(sub):
    s = sub.add_parser("simulate", help="write simulated rosbags (camera, IMU, joints, feet, odometry, ground truth)",
                       description="Drive a simulated robot through a world with teleoperation-like random "
                                   "trajectories and write a rosbag. Deterministic for a seed.")
    s.add_argument("--world", default="campus", help="world name in config/worlds or a YAML path (default: campus)")
    s.add_argument("--robot", default="spot", help="spot, jackal or a robot YAML path (default: spot)")
    s.add_argument("--minutes", type=positive, help="length of the trajectory, minutes (> 0)")
    s.add_argument("--seed", type=seed_arg, default=0, help=f"random seed, in {SEED_RANGE} (default 0)")
    s.add_argument("--out", required=True, help="output bag (a folder with --recipe)")
    s.add_argument("--terrain", help="confine the trajectory to the largest region of this terrain")
    s.add_argument("--start", type=parse_pose, help="start pose x,y,yaw_deg (default: the world's evaluation start or centre)")
    s.add_argument("--recipe", choices=["paper"], help="paper: per terrain 8 trajectories (4 train, 4 val) of 5 min")
    s.add_argument("--scale", type=positive, default=1.0, help="with --recipe: scale the 5-minute length (e.g. 0.1)")
    s.add_argument("--trajectories", type=count(1), default=8, help="with --recipe: trajectories per terrain (default 8)")
    s.add_argument("--terrains", help="with --recipe: comma-separated subset of terrains")
    s.add_argument("--split", choices=["train", "val"],
                   help="with --recipe: write only this split (e.g. val bags of a separate world instance)")
    s.add_argument("--overwrite", action="store_true", help="with --recipe: redo bags that exist")
    s.add_argument("--workers", type=count(1), help="with --recipe: bags simulated in parallel processes (default: "
                                                     "up to 2); the bags are the same for any number")
    s.set_defaults(func=cmd_simulate)


def cmd_simulate(args):
    import numpy as np

    from ..robot import load_robot
    from ..sim.simulator import world_start
    from ..sim.world import World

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
                raise ValueError(f"world {world.path} has no region of terrain {name!r}")
            region = max(regions, key=lambda r: r.area)
            for k in range(args.trajectories):
                split = "train" if k < args.trajectories // 2 else "val"
                if args.split and split != args.split:
                    continue
                seed = args.seed * 100000 + world.library[name].id * 100 + k
                out = os.path.join(args.out, split, f"{name}_{k}.bag")
                jobs.append(dict(out=out, seed=seed, minutes=minutes, terrain=name, region=region, start=None))
    else:
        if args.minutes is None:
            raise ValueError("--minutes is required (or use --recipe paper)")
        if args.split:
            raise ValueError("--split needs --recipe paper (one bag has no splits)")
        region = None
        if args.terrain:
            regions = world.regions_of(args.terrain)
            if not regions:
                raise ValueError(f"world {world.path} has no region of terrain {args.terrain!r}")
            region = max(regions, key=lambda r: r.area)
        if args.start is not None and not world.is_free(*args.start[:2]):
            raise ValueError(f"--start {args.start[0]:g},{args.start[1]:g} is outside {world.path}'s "
                             "extent or inside an obstacle")
        jobs.append(dict(out=args.out, seed=args.seed, minutes=args.minutes, terrain=args.terrain, region=region,
                         start=args.start))

    for job in jobs:  # argparse refuses minutes <= 0; this is the tiny end (no simulation step at all)
        if job["minutes"] * 60.0 * robot.odom_rate < 1.0:
            log.error("simulate: %g minutes is shorter than one simulation step (%g s): nothing to record",
                      job["minutes"], 1.0 / robot.odom_rate)
            return 2
    log.info("world %s (%s), robot %s, %d bag(s)", world.name, world.path, robot.name, len(jobs))
    todo = []
    for job in jobs:
        if args.recipe and os.path.exists(job["out"]) and not args.overwrite:
            log.info("%s exists: skipped (use --overwrite to redo)", job["out"])
            continue
        start = job["start"]
        if start is None and job["region"] is not None:
            start = random_start(world, job["region"], np.random.default_rng(job["seed"]))
        elif start is None:
            start = world_start(world)
        # What a worker process needs, by value: the world and robot by path, the region by terrain.
        job.update(world=world.path, robot=robot.path, start=tuple(float(v) for v in start), region=None)
        todo.append(job)
    workers = args.workers or default_workers()
    t_start = time.time()
    total_sim = 0.0
    # One bag per process when there are several: each bag's seed fixes its bytes, so the bags are
    # the same for any --workers (one bag uses about 1.2 cores: the stepping and its render thread).
    parallel = workers > 1 and len(todo) > 1
    for i, job in enumerate(todo):
        job.update(bar=None if parallel else f"[{i + 1}/{len(todo)}] {os.path.basename(job['out'])}")
    with CountProgress(len(todo), "simulate", unit="bag") if parallel else contextlib.nullcontext() as bar:
        for k, info in enumerate(map_jobs(_simulate_bag, todo, workers)):
            total_sim += info["duration"]
            log.info("wrote %s: %.0f s simulated (%.1fx real time), %.1f m driven, seed %d%s", info["path"],
                     info["duration"], info["duration"] / max(info["wall"], 1e-9), info["distance"], info["seed"],
                     f", {info['collisions']} blocked steps" if info["collisions"] else "")
            if bar is not None:
                bar(k + 1, len(todo))
    log.info("done: %.0f s simulated in %.0f s (%d process%s)", total_sim, time.time() - t_start,
             min(workers, max(len(todo), 1)), "es" if parallel else "")
    return 0


def _simulate_bag(job):
    """One bag of `simulate` (a job of `map_jobs`: it loads its world and robot by path)."""
    import numpy as np

    from ..robot import load_robot
    from ..sim.rosio import write_bag
    from ..sim.simulator import Simulator, TeleopPolicy
    from ..sim.world import World

    world, robot = World.shared(job["world"]), load_robot(job["robot"])
    region = None
    if job["terrain"] is not None:  # the teleoperation keeps to the terrain's largest region
        region = max(world.regions_of(job["terrain"]), key=lambda r: r.area)
    sim = Simulator(world, robot, seed=job["seed"], start=job["start"], scan=False)
    policy = TeleopPolicy(world, np.random.default_rng([job["seed"], 1]), region=region)
    duration = job["minutes"] * 60.0
    bar = progress_bar(int(round(duration)), job["bar"]) if job["bar"] else None
    last = [0]

    def progress(done, steps):
        if bar is not None:
            sec = int(done / steps * duration)
            bar.update(sec - last[0])
            last[0] = sec

    t0 = time.time()
    try:
        info = write_bag(job["out"], sim, policy, duration, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    info.update(wall=time.time() - t0, seed=job["seed"])
    return info


def add_extract(sub):
    e = sub.add_parser("extract", help="rosbags -> dataset shards of multi-viewpoint patches and IPT spectra",
                       description="Extracts one shard per bag (resumable: finished shards are skipped) with the "
                                   "C++ core's BEV warp, viewpoint buffer and spectral window.")
    e.add_argument("bags", nargs="+", help="bag files or folders (searched recursively)")
    e.add_argument("--robot", default="spot", help="robot config (default spot)")
    e.add_argument("--out", required=True, help="output folder for the shards")
    e.add_argument("--config", help="training YAML (default config/training.yaml), section extract")
    e.add_argument("--sample-spacing", dest="sample_spacing", type=float, help="m between samples")
    e.add_argument("--skip-start", dest="skip_start", type=float, help="s skipped at the start of a bag")
    e.add_argument("--min-patches", dest="min_patches", type=count(1),
                   help="viewpoints a sample needs, >= 1 (default extract.min_patches: 2)")
    e.add_argument("--max-patches", dest="max_patches", type=count(1),
                   help="viewpoints stored per sample at most, >= min-patches (default extract.max_patches: 20)")
    e.add_argument("--overwrite", action="store_true", help="redo shards that exist")
    e.add_argument("--workers", type=count(1), help="bags extracted in parallel processes (default: up to 2); the "
                                                     "shards are the same for any number")
    e.set_defaults(func=cmd_extract)


def cmd_extract(args):
    from ..data.extract import ExtractOptions, extract_bags
    from ..robot import load_robot

    options = from_config(args, "extract", ExtractOptions.from_dict,
                          ("sample_spacing", "skip_start", "min_patches", "max_patches"))
    robot = load_robot(args.robot)
    bags = find_bags(args.bags)
    if not bags:
        log.error("extract: no .bag files in %s", ", ".join(args.bags))
        return 1
    missing = [b for b in bags if not os.path.isfile(b)]
    if missing:
        log.error("extract: no such bag: %s", ", ".join(missing))
        return 1

    def progress_factory(i, bag):
        from ..progress import progress_bar as bar_of

        bar = bar_of(100, f"[{i + 1}/{len(bags)}] {os.path.basename(bag)}", unit="%", leave=False)
        if bar is None:
            return None

        class P:
            def __call__(self, done, total):
                bar.n = int(100 * done / max(total, 1))
                bar.refresh()

            def close(self):
                bar.close()

        return P()

    with contextlib.ExitStack() as stack:
        count_bar = []  # in parallel, one bar over the bags (worker processes cannot share a terminal)

        def bag_done(done, total):
            if not count_bar:
                count_bar.append(stack.enter_context(CountProgress(total, "extract", unit="bag")))
            count_bar[0](done, total)

        done, failed, empty = extract_bags(bags, robot, args.out, options, overwrite=args.overwrite,
                                           progress_factory=progress_factory,
                                           workers=args.workers or default_workers(), bag_done=bag_done)
    log.info("extract: %d shard(s) in %s, %d bag(s) failed, %d without a sample", len(done), args.out, len(failed),
             len(empty))
    for bag, why in failed:
        log.error("failed: %s", why)
    for bag, why in empty:
        (log.error if not done else log.warning)("%s", why)
    # A bag without a sample beside bags with samples (the short last piece of a split recording)
    # is a warning; with no shard at all there is nothing to train on.
    return 1 if failed or not done else 0


def add_gallery(sub):
    g = sub.add_parser("gallery", help="pictures of the simulator: a camera frame per terrain, a BEV, the world map")
    g.add_argument("--world", default="campus", help="world name in config/worlds or a YAML path (default campus)")
    g.add_argument("--robot", default="spot", help="spot, jackal or a robot YAML path (default spot)")
    g.add_argument("--seed", type=seed_arg, default=0, help=f"simulator seed, in {SEED_RANGE} (default 0)")
    g.add_argument("--out", default="docs/sim", help="output folder (default docs/sim)")
    g.add_argument("--bev-pose", dest="bev_pose", type=parse_pose,
                   help="X,Y,YAW_DEG (m, m, deg, world frame) of bev.png's camera frame (default: the world's "
                        "evaluation start, else the centre of its extent facing +x); docs/sim: 3,30.5,20")
    g.set_defaults(func=cmd_gallery)


def cmd_gallery(args):
    from ..sim.gallery import make_gallery
    from ..sim.world import World

    world = World(args.world)
    if args.bev_pose is not None and not world.inside(*args.bev_pose[:2]):
        raise ValueError(f"--bev-pose {args.bev_pose[0]:g},{args.bev_pose[1]:g} is outside {world.path}'s extent")
    for path in make_gallery(args.out, world, args.robot, args.seed, args.bev_pose):
        print(path)
    return 0


def random_start(world, region, rng):
    import math

    lo, hi = region.polygon.min(axis=0), region.polygon.max(axis=0)
    # 1 m from the region's edges where it is wide enough; a narrow strip (a 1.7 m sidewalk) starts
    # nearer its edges rather than being refused.
    for margin in (1.0, 0.5, 0.2):
        for _ in range(1000):
            x, y = rng.uniform(lo, hi)
            if region.contains(x, y, margin=margin) and world.is_free(x, y, margin=margin):
                return (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    where = "" if world.inside(*lo) and world.inside(*hi) else " (it is not inside the world's extent)"
    raise ValueError(f"region {region.name!r} of {world.path} has no free start pose 0.2 m from its "
                     f"edges and from obstacles{where}")