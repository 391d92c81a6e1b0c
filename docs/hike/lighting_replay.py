"""Why a hike's robot left the trail: drives the hike (bench.hike.run_hike, as `sterling hike` does),
records every camera frame's true pose and the exported model's mean cost per terrain (ground-truth
labels of the costmap's cells 0.5-4 m ahead), then renders the frames of the `--window` seconds before
each intervention again from the same simulator seed: once with the lighting the hike had (exposure
and white balance are a function of simulated time only: the camera's random stream advances once
per frame) and once with neutral lighting (exposure and white balance zero) at the same pose. If the
terrain the robot left onto costs less than the trail under the hike's lighting and more under
neutral lighting, the lighting, not the navigator or the odometry, made the costmap wrong.

    /usr/bin/python3 docs/hike/lighting_replay.py --model runs/hike_work/seed0/models/sterling_r0.pt \\
        --sim-seed 1 --out runs/hike/lighting_sim1

Writes OUT/frames.csv (every frame: simulated s, exposure, white balance, cost per terrain),
OUT/replay.csv (the replayed frames: cost of the trail's surface and of the terrain left onto,
hike lighting and neutral) and OUT/replay.md (a summary per intervention). The replay renders
without the body's roll, pitch and sinkage (not recorded), so its costs differ slightly from the
hike's; both are printed."""
import argparse
import os
import sys

import cv2
import numpy as np

from sterling.bench.hike import HikeConfig, run_hike
from sterling.bench.trial import CostSource, novelty_params
from sterling.io import atomic_write_csv, atomic_write_text
from sterling.robot import load_robot
from sterling.sim.simulator import Simulator
from sterling.sim.trail import TrailOperator
from sterling.sim.world import World
import sterling._core as core

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--model", required=True, help="exported TorchScript model (as the hike drives it)")
ap.add_argument("--sim-seed", type=int, default=0, help="simulator seed of the hike")
ap.add_argument("--config", help="hike YAML (default config/hike.yaml): world, robot and operator")
ap.add_argument("--length", type=float, help="m of trail (default: all)")
ap.add_argument("--window", type=float, default=10.0, help="s before each intervention to replay (replay.csv)")
ap.add_argument("--last", type=float, default=3.0, help="s before each intervention that the summary averages")
ap.add_argument("--out", required=True)
args = ap.parse_args()
if not os.path.isfile(args.model):
    sys.exit(f"lighting_replay: {args.model}: no such file")

hike = HikeConfig.load(args.config)
world, robot = World(hike.world), load_robot(hike.robot)
names = world.library.names
source = CostSource("sterling", model_path=args.model, threads=1, novelty=novelty_params(robot))
grid = np.stack([a.ravel() for a in np.meshgrid(np.arange(0.5, 4.01, 0.25), np.arange(-2.0, 2.01, 0.25))], 1)
operator = TrailOperator(world, world.trail, robot.footprint)  # the operator's own frames, outline and distances


def cost_per_terrain(cm, pose):
    """Mean cost of the costmap's points 0.5-4 m ahead, per ground-truth terrain (NaN: < 3 points)."""
    labs = world.labels_at(TrailOperator.in_world(pose, grid))
    costs = np.array([cm.at(float(a), float(b)) for a, b in grid])
    out = np.full(len(names), np.nan)
    for k in range(len(names)):
        m = (labs == k) & (costs >= 0)
        if m.sum() >= 3:
            out[k] = costs[m].mean()
    return out


frames = []  # (true pose, cost per terrain), one per camera frame, in order
drive_costmap = source.costmap


def recording(bev, valid, world_, true_pose):
    cm = drive_costmap(bev, valid, world_, true_pose)
    frames.append((np.array(true_pose, float), cost_per_terrain(cm, true_pose)))
    return cm


source.costmap = recording
res = run_hike(world, robot, source, args.sim_seed, hike.params, length=args.length)
print(f"hike: {len(res['interventions'])} interventions in {res['covered_m']:.0f} m, {len(frames)} frames",
      flush=True)

# The replay: a simulator of the same seed, whose camera renders every frame in the hike's order (so
# its random stream, hence exposure and white balance, advance exactly as the hike's did).
sim = Simulator(world, robot, seed=args.sim_seed, start=(0.0, 0.0, 0.0))
cam, rate = sim.camera, robot.camera.rate
t_first = sim.k_cam / rate  # the hike's first frame: both simulators start at the same t0
projector = core.BevProjector(robot.camera.model(), robot.bev_spec())  # the source: bound by run_hike
windows = [(i[0] - args.window, i[0], n, i) for n, i in enumerate(res["interventions"])]


def costs_of(img, pose):
    jpeg = np.frombuffer(cam.encode(img), np.uint8)
    bev, valid = projector.warp(cv2.imdecode(jpeg, cv2.IMREAD_COLOR))
    return cost_per_terrain(drive_costmap(bev, valid, world, tuple(pose)), pose)


def render_neutral(pose, stamp):
    """The frame as render draws it, but with exposure and white balance held at zero; the camera's
    state and random stream are put back afterwards."""
    saved = (cam.log_exposure, cam.wb.copy(), cam.rng.bit_generator.state, cam.exposure_std, cam.wb_std)
    cam.log_exposure, cam.wb, cam.exposure_std, cam.wb_std = 0.0, np.zeros(3), 0.0, 0.0
    img = cam.render(world, tuple(pose), (0.0, 0.0, 0.0), stamp, 1.0 / rate)
    cam.log_exposure, cam.wb, cam.rng.bit_generator.state, cam.exposure_std, cam.wb_std = saved
    return img


frame_rows, replay_rows = [], []
for k, (pose, costs) in enumerate(frames):
    stamp = t_first + k / rate
    t = stamp - t_first + 1.0 / rate  # s since the hike started (the first frame comes one period in)
    inside = [w for w in windows if w[0] <= t <= w[1]]
    neutral = render_neutral(pose, stamp) if inside else None
    img = cam.render(world, tuple(pose), (0.0, 0.0, 0.0), stamp, 1.0 / rate)
    frame_rows.append(dict(t_s=round(t, 2), log_exposure=cam.log_exposure, wb_r=cam.wb[2], wb_g=cam.wb[1],
                           wb_b=cam.wb[0], **{n: c for n, c in zip(names, costs)}))
    if inside:
        again, plain = costs_of(img, pose), costs_of(neutral, pose)
        for _, _, n, _ in inside:
            replay_rows.append(dict(intervention=n, t_s=round(t, 2), log_exposure=cam.log_exposure,
                                    **{f"hike_{m}": c for m, c in zip(names, costs)},
                                    **{f"replay_{m}": c for m, c in zip(names, again)},
                                    **{f"neutral_{m}": c for m, c in zip(names, plain)}))

os.makedirs(args.out, exist_ok=True)
atomic_write_csv(os.path.join(args.out, "frames.csv"), frame_rows)
if replay_rows:
    atomic_write_csv(os.path.join(args.out, "replay.csv"), replay_rows)
lines = [f"Model {args.model}, simulator seed {args.sim_seed}, world {hike.world}: {len(res['interventions'])} "
         f"interventions in {res['covered_m']:.0f} m. Mean cost per terrain in the {args.last:g} s before each "
         "(hike: as driven; replay: the same frame rendered again without body motion; neutral: the replay "
         "with exposure and white balance zero); the terrain left onto: under the footprint's outline point "
         "furthest from the trail's surfaces.", "",
         "| # | t (s) | reason | terrain left onto | mean exposure (log) | trail surface: hike / replay / neutral | "
         "left onto: hike / replay / neutral |", "|---|---|---|---|---|---|---|"]
for _, _, n, (t, s, reason, x, y) in windows:
    rows = [r for r in replay_rows if r["intervention"] == n and r["t_s"] >= t - args.last]
    if not rows:
        continue
    pose = frames[int(round(t * rate)) - 1][0] if int(round(t * rate)) - 1 < len(frames) else np.array([x, y, 0.0])
    pts, off = operator.outline_off_trail(pose)
    under = names[world.label_at(*map(float, pts[np.argmax(off)]))]
    p, _ = world.trail.point_at(s)
    surface = names[world.label_at(float(p[0]), float(p[1]))]
    mean = lambda key: np.nanmean([r[key] for r in rows]) if any(np.isfinite(r[key]) for r in rows) else float("nan")
    lines.append(f"| {n + 1} | {t:.1f} | {reason} | {under} | {np.mean([r['log_exposure'] for r in rows]):+.2f} | "
                 f"{surface} {mean('hike_' + surface):.2f} / {mean('replay_' + surface):.2f} / {mean('neutral_' + surface):.2f} | "
                 f"{under} {mean('hike_' + under):.2f} / {mean('replay_' + under):.2f} / {mean('neutral_' + under):.2f} |")
atomic_write_text(os.path.join(args.out, "replay.md"), "\n".join(lines) + "\n")
print("\n".join(lines))
