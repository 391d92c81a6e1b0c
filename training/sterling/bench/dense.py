"""The dense costmap's agreement with per-patch costs (bench/dense_agreement.py, and its test): each
0.5 m square the dense mode costs (the model's dense() over the whole BEV) is also cut out and costed
alone by forward(), as tiling does. The difference is the convolutions' zero padding: a patch costed
alone sees zeros around its border, the same square inside the whole BEV sees its neighbours."""
import numpy as np

import sterling._core as core

from .trial import min_valid_fraction


def square_terrains(world, pose, centres, half):
    """The terrain id of each square (base_link centres [N, 2], `half` m from centre to just inside its
    corners) seen from `pose`, or -1 where its centre and corners are not all on one terrain."""
    offsets = [(0.0, 0.0), (half, half), (half, -half), (-half, half), (-half, -half)]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    ids = np.array([[world.label_at(pose[0] + c * (bx + ox) - s * (by + oy), pose[1] + s * (bx + ox) + c * (by + oy))
                     for ox, oy in offsets] for bx, by in centres])
    return np.where((ids == ids[:, :1]).all(axis=1), ids[:, 0], -1)


def _stats(x):
    if not len(x):
        return {"squares": 0, "mean": None, "p99": None, "max": None, "share_above_0.1": None}
    return {"squares": int(len(x)), "mean": float(x.mean()), "p99": float(np.percentile(x, 99)),
            "max": float(x.max()), "share_above_0.1": float((x > 0.1).mean())}


def dense_agreement(model, meta, robot, world, frames, seed, stride=16, progress=None):
    """Statistics of |dense - per-patch| over `frames` BEVs rendered at seeded random poses of `world`
    (6 m, or a quarter of a small world, inside its extent), for every square seen at least min_valid_fraction: all squares, those seen
    whole and those at the edge of the camera's view, and per terrain (squares on one terrain)."""
    import torch

    from ..sim.camera import CameraSim

    cam = CameraSim(robot, np.random.default_rng(seed))
    rng = np.random.default_rng(seed + 1)
    projector = core.BevProjector(robot.camera.model(), robot.bev_spec())
    px = meta["patch_px"]
    tiler = core.CostmapTiler(robot.bev_spec(), px, min_valid_fraction(robot), stride)  # the costmap nodelet's, not the training patches'
    empty = tiler.assemble([], [])
    centres = np.array([empty.cell_centre(k // tiler.cols, k % tiler.cols) for k in range(tiler.rows * tiler.cols)])
    half = 0.5 * px / robot.bev_spec().resolution - 0.05  # m, the square's corners, just inside
    step = px // tiler.stride_px  # cells per patch width
    m = min(6.0, 0.25 * (world.x_max - world.x_min), 0.25 * (world.y_max - world.y_min))  # m, small worlds too
    lo, hi = (world.x_min + m, world.y_min + m), (world.x_max - m, world.y_max - m)
    diffs, whole, terrain, dense_all, patch_all, shifted = [], [], [], [], [], []
    for k in range(frames):
        pose = (rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(-np.pi, np.pi))
        bev, valid = projector.warp(cam.render(world, pose, (0, 0, 0), 1.0 * k, 0.1))
        with torch.no_grad():
            dense = tiler.assemble_dense(model.dense(torch.from_numpy(tiler.whole_image(bev, True)))[0].numpy(),
                                         int(meta["dense_stride_px"]), valid).cost.ravel()
            chw, cells = tiler.tile(bev, valid, True)
            per_patch = model(torch.from_numpy(chw)).numpy() if len(cells) else np.zeros(0, np.float32)
        if progress:
            progress(k + 1, frames)
        if not len(cells):
            continue
        diffs.append(np.abs(dense[cells] - per_patch))
        # The reference a misaligned grid would give: each square against the per-patch cost of the
        # square one patch to its right (a patch width apart: no pixel in common).
        pos = {int(cell): i for i, cell in enumerate(cells)}
        pairs = [(i, pos[int(cell) + step]) for i, cell in enumerate(cells)
                 if int(cell) % tiler.cols + step < tiler.cols and int(cell) + step in pos]
        if pairs:
            a, b = np.array(pairs).T
            shifted.append(np.abs(dense[cells[a]] - per_patch[b]))
        dense_all.append(dense[cells])
        patch_all.append(per_patch)
        whole.append((chw.reshape(len(cells), 3, -1).max(axis=1) > 0).mean(axis=1) >= 0.999)  # no black pixel
        terrain.append(square_terrains(world, pose, centres[cells], half))
    d, w = np.concatenate(diffs), np.concatenate(whole)
    t, dn, pp = np.concatenate(terrain), np.concatenate(dense_all), np.concatenate(patch_all)
    names = world.library.names
    per_terrain = {names[i]: {"squares": int((t == i).sum()), "per_patch_mean": float(pp[t == i].mean()),
                              "dense_mean": float(dn[t == i].mean()), "mean_abs_diff": float(d[t == i].mean())}
                   for i in sorted(set(t.tolist()) - {-1}) if (t == i).sum() >= 20}
    return {"world": world.name, "frames": frames, "seed": seed, "stride_px": stride, "patch_px": px,
            "all": _stats(d), "seen_whole": _stats(d[w]), "edge_of_view": _stats(d[~w]), "per_terrain": per_terrain,
            "terrain_order_per_patch": sorted(per_terrain, key=lambda n: per_terrain[n]["per_patch_mean"]),
            "terrain_order_dense": sorted(per_terrain, key=lambda n: per_terrain[n]["dense_mean"]),
            "pearson": float(np.corrcoef(dn, pp)[0, 1]) if len(dn) > 1 else None,
            "neighbour_mean": float(np.concatenate(shifted).mean()) if shifted else None}  # vs the square a patch over
