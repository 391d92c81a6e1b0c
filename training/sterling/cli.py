"""Command-line interface: `/usr/bin/python3 -m sterling <command> [options]`."""
import argparse
import logging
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
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,yaw_deg (m, m, deg), got {text!r}") from None
    import math

    return (x, y, math.radians(yaw))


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
    s.add_argument("--minutes", type=float, help="length of the trajectory, minutes")
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    s.add_argument("--out", required=True, help="output bag (a folder with --recipe)")
    s.add_argument("--terrain", help="confine the trajectory to the largest region of this terrain")
    s.add_argument("--start", type=_parse_pose, help="start pose x,y,yaw_deg (default: the world's evaluation start or centre)")
    s.add_argument("--recipe", choices=["paper"], help="paper: per terrain 8 trajectories (4 train, 4 val) of 5 min")
    s.add_argument("--scale", type=float, default=1.0, help="with --recipe: scale the 5-minute length (e.g. 0.1)")
    s.add_argument("--trajectories", type=int, default=8, help="with --recipe: trajectories per terrain (default 8)")
    s.add_argument("--terrains", help="with --recipe: comma-separated subset of terrains")
    s.add_argument("--overwrite", action="store_true", help="with --recipe: redo bags that exist")
    s.set_defaults(func=cmd_simulate)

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
    from .config import ConfigError

    try:
        return args.func(args)
    except ConfigError as exc:
        log.error("%s", exc)
        return 2
    except KeyboardInterrupt:
        log.error("interrupted")
        return 130
