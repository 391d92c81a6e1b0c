"""Novelty scores of an exported model per terrain (bench/novelty_scores.py, and its test): BEV
squares rendered by the simulator's camera at seeded random poses of a world, each tiled as the
costmap nodelet tiles it, embedded by the model and scored by core.NoveltyDetector against the
model's bank and calibrated threshold (score > 1: novel). Squares whose corners and centre lie on one terrain are
grouped by it."""
import numpy as np

import sterling._core as core

from .dense import square_terrains
from .trial import min_valid_fraction


def novelty_by_terrain(model, meta, robot, world, frames, seed, progress=None):
    """Per terrain of `world`: squares, mean and 99th-percentile score, the share scored novel, and
    the majority terrains of the clusters its squares are nearest to (what they are costed as)."""
    import torch

    from ..sim.camera import CameraSim

    nov = meta.get("novelty")
    if not nov:
        raise ValueError("the model carries no novelty bank (export it again with this version)")
    detector = core.NoveltyDetector(model.novelty_bank_features().numpy(), int(nov["k"]), float(nov["threshold"]))
    cam = CameraSim(robot, np.random.default_rng(seed))
    rng = np.random.default_rng(seed + 1)
    projector = core.BevProjector(robot.camera.model(), robot.bev_spec())
    px = meta["patch_px"]
    tiler = core.CostmapTiler(robot.bev_spec(), px, min_valid_fraction(robot), 0)  # the costmap nodelet's
    empty = tiler.assemble([], [])
    centres = np.array([empty.cell_centre(k // tiler.cols, k % tiler.cols) for k in range(tiler.rows * tiler.cols)])
    half = 0.5 * px / robot.bev_spec().resolution - 0.05
    m = min(6.0, 0.25 * (world.x_max - world.x_min), 0.25 * (world.y_max - world.y_min))
    lo, hi = (world.x_min + m, world.y_min + m), (world.x_max - m, world.y_max - m)
    clusters = meta.get("clusters") or {}
    centers = np.asarray(clusters.get("centers") or [], np.float32)
    names_of = clusters.get("terrains") or [str(c) for c in range(len(centers))]
    scores, terrain, nearest = [], [], []
    for k in range(frames):
        pose = (rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(-np.pi, np.pi))
        bev, valid = projector.warp(cam.render(world, pose, (0, 0, 0), 1.0 * k, 0.1))
        chw, cells = tiler.tile(bev, valid, True)
        if progress:
            progress(k + 1, frames)
        if not len(cells):
            continue
        with torch.no_grad():
            feats = model.embed(torch.from_numpy(chw)).numpy()
        scores.append(detector.scores(feats))
        if len(centers):  # the cluster each square would be costed as (the core's nearest centre)
            nearest.append(core.costs_by_cluster(feats, centers, [float(c) for c in range(len(centers))]).astype(int))
        terrain.append(square_terrains(world, pose, centres[cells], half))
    sc, t = np.concatenate(scores), np.concatenate(terrain)
    near = np.concatenate(nearest) if nearest else None
    names = world.library.names

    def clusters_of(sel):  # share of the squares per majority terrain of their nearest cluster
        if near is None:
            return {}
        got = {}
        for c in near[sel]:
            got[names_of[c]] = got.get(names_of[c], 0) + 1
        return {n: round(v / int(sel.sum()), 3) for n, v in sorted(got.items(), key=lambda kv: -kv[1])}

    per = {names[i]: {"squares": int((t == i).sum()), "mean_score": float(sc[t == i].mean()),
                      "p99_score": float(np.percentile(sc[t == i], 99)), "novel_share": float((sc[t == i] > 1).mean()),
                      "nearest_cluster_terrain": clusters_of(t == i)}
           for i in sorted(set(t.tolist()) - {-1})}
    return {"world": world.name, "frames": frames, "seed": seed, "quantile": nov.get("quantile"), "k": nov.get("k"),
            "per_terrain": per}
