"""Pictures of the simulator for people: one camera frame per terrain, a frame and its BEV, a world map.

    /usr/bin/python3 -m sterling gallery --out docs/sim --bev-pose 3,30.5,20
"""
import os

import cv2
import numpy as np

import sterling._core as core

from ..io import atomic_path
from ..robot import load_robot
from .camera import CameraSim
from .simulator import world_start
from .world import World


def _label(img, text, scale=0.6):
    out = img.copy()
    cv2.rectangle(out, (0, 0), (out.shape[1], 28), (0, 0, 0), -1)
    cv2.putText(out, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def _write_png(path, img):
    with atomic_path(path) as tmp:
        if not cv2.imwrite(tmp + ".png", img):
            raise OSError(f"{path}: cannot write the image")
        os.replace(tmp + ".png", tmp)


def terrain_frames(world, robot, seed=0):
    """{terrain: camera frame} from the centre of each terrain's largest region, looking along it."""
    cam = CameraSim(robot, np.random.default_rng(seed))
    frames = {}
    for name in world.terrains_present:
        regions = world.regions_of(name)
        if not regions:
            continue
        reg = max(regions, key=lambda r: r.area)
        lo, hi = reg.polygon.min(axis=0), reg.polygon.max(axis=0)
        # Stand near the region's low-y edge, look across it (+y), so the view stays on the terrain.
        pose = (0.5 * (lo[0] + hi[0]), lo[1] + 0.5, np.pi / 2)
        frames[name] = cam.render(world, pose, (0.0, 0.0, 0.0), 0.0, 0.1)
    if not frames:  # a world of its default terrain only
        frames[world.default_terrain] = cam.render(world, tuple(world_start(world)), (0.0, 0.0, 0.0), 0.0, 0.1)
    return frames


def make_gallery(out_dir, world="campus", robot_name="spot", seed=0, bev_pose=None):
    """Writes terrains.png, bev.png (the camera frame at `bev_pose` = (x, y, yaw rad), default
    the world's evaluation start or the centre of its extent, and its BEV) and WORLD.png; returns their paths."""
    world = world if isinstance(world, World) else World(world)  # a name, a path or a loaded World
    robot = load_robot(robot_name)
    os.makedirs(out_dir, exist_ok=True)
    written = []
    frames = terrain_frames(world, robot, seed)
    tiles = [_label(cv2.resize(f, (320, 240), interpolation=cv2.INTER_AREA), n) for n, f in frames.items()]
    while len(tiles) % 3:
        tiles.append(np.zeros_like(tiles[0]))
    grid = np.vstack([np.hstack(tiles[i:i + 3]) for i in range(0, len(tiles), 3)])
    path = os.path.join(out_dir, "terrains.png")
    _write_png(path, grid)
    written.append(path)

    # A frame and its BEV (the core's homography warp), with the patch under a pose 1.5 m ahead.
    cam = CameraSim(robot, np.random.default_rng(seed + 1))
    pose = tuple(world_start(world)) if bev_pose is None else bev_pose
    frame = cam.render(world, pose, (0.0, 0.0, 0.0), 0.0, 0.1)
    proj = core.BevProjector(robot.camera.model(), robot.bev_spec())
    bev, valid = proj.warp(frame)
    spec = robot.bev_spec()
    half = robot.patch["m"] / 2
    corners = np.array([[1.5 + half, half], [1.5 + half, -half], [1.5 - half, -half], [1.5 - half, half]])
    px = np.stack([(spec.half_width - corners[:, 1]) * spec.resolution, (spec.x_max - corners[:, 0]) * spec.resolution], 1)
    bev_vis = bev.copy()
    bev_vis[valid == 0] = (40, 0, 40)
    cv2.polylines(bev_vis, [np.round(px).astype(np.int32).reshape(-1, 1, 2)], True, (0, 255, 255), 2)
    h = frame.shape[0]
    bev_small = cv2.resize(bev_vis, (int(bev_vis.shape[1] * h / bev_vis.shape[0]), h), interpolation=cv2.INTER_AREA)
    pair = np.hstack([_label(frame, "camera (640x480)"), _label(bev_small, "BEV 5 m x 5 m, patch 1.5 m ahead")])
    path = os.path.join(out_dir, "bev.png")
    _write_png(path, pair)
    written.append(path)

    # The world: texture and label map side by side.
    tex = world.texture_image()
    m = int(round(world.margin * world.texture_resolution))
    tex = tex[m:tex.shape[0] - m, m:tex.shape[1] - m]
    side = 600
    tex_small = cv2.resize(tex, (side, int(side * tex.shape[0] / tex.shape[1])), interpolation=cv2.INTER_AREA)
    labels, _ = world.label_map()
    rng = np.random.default_rng(3)
    colors = rng.integers(40, 255, size=(256, 3)).astype(np.uint8)
    lab = cv2.resize(colors[labels], (tex_small.shape[1], tex_small.shape[0]), interpolation=cv2.INTER_NEAREST)
    for tid in np.unique(labels):
        ys, xs = np.nonzero(labels == tid)
        cy, cx = int(ys.mean() * tex_small.shape[0] / labels.shape[0]), int(xs.mean() * tex_small.shape[1] / labels.shape[1])
        cv2.putText(lab, world.library[int(tid)].name, (max(0, cx - 50), cy), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    path = os.path.join(out_dir, f"{world.name}.png")
    _write_png(path, np.hstack([tex_small, lab]))
    written.append(path)
    return written
