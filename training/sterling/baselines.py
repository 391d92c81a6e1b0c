"""Cost-model baselines for the closed-loop benchmark, exported in the same TorchScript contract
(`train-cost`: fitted here, exported by sterling.pipeline.train_cost).

- supervised: the visual encoder and a cost head trained end to end on ground-truth terrain labels,
  with costs linearly extrapolated from the preference order (tier i of n -> i / (n - 1)), as the
  paper's fully-supervised baseline.
- rca: cost regressed from the IMU's vibration as Castro et al. (RCA) compute it: the power of the
  vertical acceleration in the 1-30 Hz band divided by the speed (log10, min-max scaled over the
  training set; samples slower than RCA_MIN_SPEED carry no target), so it ignores the operator's
  ranking (RCA-like). The simulated vibration grows with speed, as a robot's does: without the speed
  normalisation a terrain driven fast looks rough.
The SE-R-like baseline needs no code here: its encoder (train --method ser) goes through the same
cluster -> rank -> fit-utility -> export path as STERLING.

As the paper did for every method, the exported costs are normalised to [0, 1] on the training data
after fitting (a linear map stored in the head, clamped): supervised maps the lowest / highest mean
cost of its preference tiers to 0 / 1 (the tier means are what the targets i / (n - 1) describe;
percentiles would depend on how many patches each terrain has); RCA-like, which has no tiers, maps
the 1st / 99th percentile of its training costs to 0 / 1 (as its targets were scaled).

Training (both baselines): the encoder and models.RankHead (fit-utility's default head: a 2-layer MLP,
sigmoid, and the calibration that stores the normalisation below) end to end,
Adam at the encoder's learning rate annealed to zero over the epoch budget by a cosine schedule (one
step per batch); supervised's squared error is weighted per preference tier (each tier's samples weigh
1 / its count, mean weight 1), as fit-utility's rank head is tier-balanced: the tier of four sidewalk
terrains would otherwise outweigh its neighbour dirt 4:1. Why (supervised, campus shards, seed 0,
20 epochs, judged on the validation split only): the earlier linear + sigmoid head at a constant rate
(one linear layer + sigmoid on the unit-norm features, which needs a weight norm of about 4 to reach
costs near 0 and 1: training tier means stayed at 0.13-0.21 ... 0.79-0.84) ended with held-out MSE 0.0116, still jumping 2-3x between epochs, and dirt at 0.095 against its
target 0.20, nearer the sidewalks than mulch (the gap check's warning); this procedure ends at
held-out MSE 0.0089 with every tier in order (dirt 0.147, smallest adjacent gap 0.099).

With validation shards (`--val`), the model kept is the epoch with the lowest held-out MSE (not the
last), and the held-out costs per preference tier (supervised) are reported: a baseline that cannot
tell two adjacent tiers apart is a result to see before any closed-loop trial, not after.
"""
import copy
import dataclasses
import logging

import numpy as np
import torch

from .augment import augment
from .data.dataset import Dataset
from .models import RankHead, VisualEncoder
from .threads import set_torch_threads
from .train import TrainConfig, _bar, pick_device, to_tensor
from .utility_report import cost_stats, default_min_gap, tier_gaps, tier_targets

log = logging.getLogger("sterling.baselines")


def terrain_tiers(order):
    """'a=b>c>d' -> {a: 0, b: 0, c: 1, d: 2}, number of tiers; a malformed order ('a>>b', a terrain
    twice) is a RankError (a ValueError), as `rank` refuses it."""
    from .rank import parse_terrain_order

    tiers = parse_terrain_order(order, "--order-terrains")
    return {t: i for i, tier in enumerate(tiers) for t in tier}, len(tiers)


RCA_BAND_HZ = (1.0, 30.0)  # Hz, the vibration band of Castro et al.
RCA_MIN_SPEED = 0.2        # m/s, slower samples (standing, turning in place) carry no vibration target


def imu_roughness(psd_imu, speed, rate=200.0, band=RCA_BAND_HZ, min_speed=RCA_MIN_SPEED, window_length=None):
    """log10 of the vertical acceleration's (channel 2) power in `band` per m/s of `speed`, per sample;
    NaN where the robot moved slower than `min_speed` (no vibration to normalise). Bin k is at
    k * rate / window_length Hz, as the core's periodogram puts it (the shard's streams.imu.
    window_length; a configured `bins` keeps the lowest bins of that axis); without it (shards before
    2026-12-24) the window is taken as the full spectrum's, 2 * (bins - 1) samples."""
    n_bins = psd_imu.shape[1]
    n = window_length if window_length else 2 * (n_bins - 1)
    freqs = np.arange(n_bins) * rate / n
    sel = (freqs >= band[0]) & (freqs <= band[1])
    speed = np.asarray(speed, np.float64)
    power = psd_imu[:, sel, 2].sum(axis=1) / np.maximum(speed, min_speed)
    return np.where(speed >= min_speed, np.log10(power + 1e-9), np.nan)


def targets(data, method, order, scale_from=None):
    """Per-sample regression targets in [0, 1]. RCA-like's roughness is min-max scaled on the 1st / 99th
    percentile of `scale_from` (the training set, so validation targets are scaled like training
    ones), by default of `data` itself."""
    if method == "supervised":
        if data.terrain_names is None or not (data.label >= 0).any():
            raise ValueError("supervised: the shards carry no ground-truth labels")
        rank, n = terrain_tiers(order)
        missing = sorted({data.terrain_names[l] for l in data.label if l >= 0} - set(rank))
        if missing:
            raise ValueError(f"supervised: terrains {missing} are not in the preference order {order!r}")
        y = np.array([rank[data.terrain_names[l]] / max(n - 1, 1) if l >= 0 else np.nan for l in data.label], np.float32)
        return y
    if method == "rca":
        def rough(d):
            imu = d.shards[0].meta["streams"]["imu"]
            return imu_roughness(d.psd["imu"], d.speed, float(imu["rate"]), window_length=imu.get("window_length"))
        r = rough(data)
        ref = r if scale_from is None else rough(scale_from)
        ref = ref[np.isfinite(ref)]
        if not len(ref):
            raise ValueError(f"rca: no sample moved at {RCA_MIN_SPEED} m/s or faster: no vibration to learn from")
        lo, hi = np.percentile(ref, 1), np.percentile(ref, 99)
        return np.clip((r - lo) / max(hi - lo, 1e-9), 0, 1).astype(np.float32)  # NaN stays NaN: no target
    raise ValueError(f"unknown baseline {method!r} (supervised, rca)")


def tier_weights(y, method, order):
    """Per-sample weights of the squared error: supervised, 1 / (samples of the sample's preference tier),
    scaled to mean 1 over the labelled samples (tier-balanced, see the module docstring); RCA-like, 1."""
    w = np.ones(len(y), np.float32)
    if method != "supervised":
        return w
    ok = np.isfinite(y)
    _, n = terrain_tiers(order)
    tiers = np.rint(np.where(ok, y, 0) * max(n - 1, 1)).astype(int)
    counts = np.bincount(tiers[ok], minlength=n).astype(np.float64)
    w[ok] = (1.0 / counts[tiers[ok]]).astype(np.float32)
    w[ok] *= ok.sum() / w[ok].sum()
    return w


@torch.no_grad()
def training_costs(visual, head, data, indices, chunk=512):
    """Costs by `head` (a RankHead's raw costs, before calibration) of each sample's most complete
    viewpoint (what the costmap evaluates), eval mode."""
    out = []
    for s in range(0, len(indices), chunk):
        x = to_tensor(data.best_patch(indices[s:s + chunk]), "cpu")
        out.append(head(visual(x)).numpy())
    return np.concatenate(out).astype(np.float64) if out else np.zeros(0)


def normalisation(costs, y, method, order):
    """(lo, hi, description): the raw costs that map to 0 and 1 (see the module docstring)."""
    if method == "supervised":
        _, n = terrain_tiers(order)
        tiers = np.rint(y * max(n - 1, 1)).astype(int)
        means = [costs[tiers == t].mean() for t in np.unique(tiers)]
        lo, hi, what = min(means), max(means), "min / max of the training tier means"
    else:
        lo, hi, what = np.percentile(costs, 1), np.percentile(costs, 99), "1st / 99th percentile of the training costs"
    return float(lo), float(max(hi, lo + 1e-6)), what


def held_out_mse(visual, head, data, y, indices):
    """MSE of the eval-mode costs of each sample's most complete viewpoint against its targets."""
    if not len(indices):
        return float("nan")
    c = training_costs(visual, head, data, indices)
    return float(np.mean((c - y[indices]) ** 2))


def tier_report(costs, y, order):
    """Lines 'tier k (names): mean +- std (n)' of normalised held-out costs, and the smallest gap
    between adjacent tiers' means (supervised); the statistics are fit-utility's (utility_report)."""
    rank, n = terrain_tiers(order)
    tiers = np.rint(y * max(n - 1, 1)).astype(int)
    names = {k: "=".join(t for t, r in rank.items() if r == k) for k in range(n)}
    target = tier_targets(n)
    rows = [{"tier": k, **cost_stats(costs[tiers == k])} for k in range(n)]
    lines = [f"tier {r['tier']} ({names[r['tier']]}): {r['mean']:.3f} +- {r['std']:.3f} ({r['n']} samples, "
             f"target {target[r['tier']]:.2f})" for r in rows if r["n"]]
    return lines, min((g["gap"] for g in tier_gaps(rows)), default=float("inf"))


@dataclasses.dataclass
class FittedCost:
    """A baseline fitted by fit_cost_baseline, ready to export."""
    visual: torch.nn.Module  # the visual encoder, eval mode, on the CPU
    head: torch.nn.Module  # its RankHead with the normalisation as calibration, eval mode
    data: Dataset  # the training shards (patch size and side, streams)
    samples: np.ndarray  # the export's verification patches
    normalisation: dict  # how the costs were normalised to [0, 1] (the metadata's cost_normalisation)
    held_out: dict  # with validation shards: the epoch kept, its MSE, the tier report (the metadata's held_out)


def fit_cost_baseline(data_paths, method, order, cfg: TrainConfig, val_paths=None):
    """Trains the `method` baseline (`order`: the terrain ranking, supervised) with `cfg` and
    normalises its costs to [0, 1]; returns the FittedCost that pipeline.train_cost exports."""
    device = pick_device(cfg.device)
    set_torch_threads(cfg.threads)
    torch.use_deterministic_algorithms(True, warn_only=True)
    data = Dataset.load(data_paths)
    y_all = targets(data, method, order)
    keep = np.nonzero(np.isfinite(y_all))[0]
    val = Dataset.load(val_paths) if val_paths else None
    if val is not None:
        y_val = targets(val, method, order, scale_from=data)
        val_idx = np.sort(np.nonzero(np.isfinite(y_val))[0])
    best = (np.inf, -1, None)
    torch.manual_seed(cfg.seed)
    visual = VisualEncoder(data.patch_px, activation=cfg.activation).to(device)
    head = RankHead().to(device)
    opt = torch.optim.Adam(list(visual.parameters()) + list(head.parameters()), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps = max(1, len(keep) // cfg.batch_size)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, cfg.epochs * steps))
    weight = tier_weights(y_all, method, order)
    for epoch in range(cfg.epochs):
        visual.train()
        rng = np.random.default_rng([cfg.seed, epoch])
        gen = torch.Generator(device=device).manual_seed(cfg.seed * 1000 + epoch)
        order_idx = keep[rng.permutation(len(keep))]
        total = 0.0
        bar = _bar(steps, f"{method} epoch {epoch + 1}/{cfg.epochs}")
        for s in range(steps):
            idx = order_idx[s * cfg.batch_size:(s + 1) * cfg.batch_size]
            pair = data.two_patches(idx, rng)
            x = torch.cat([to_tensor(pair[0], device), to_tensor(pair[1], device)])
            if cfg.augment:
                x = augment(x, gen)
            y = torch.from_numpy(np.concatenate([y_all[idx], y_all[idx]])).to(device)
            w = torch.from_numpy(np.concatenate([weight[idx], weight[idx]])).to(device)
            loss = (w * (head.raw(visual(x)) - y) ** 2).sum() / w.sum()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            schedule.step()
            total += float(loss)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        if val is None:
            log.info("%s epoch %d/%d: mse %.4f", method, epoch + 1, cfg.epochs, total / steps)
            continue
        visual.eval()
        head.eval()
        mse = held_out_mse(visual.cpu(), head.cpu().raw, val, y_val, val_idx)
        visual.to(device)
        head.to(device)
        log.info("%s epoch %d/%d: mse %.4f, val_mse %.4f", method, epoch + 1, cfg.epochs, total / steps, mse)
        if mse < best[0]:
            best = (mse, epoch + 1, (copy.deepcopy(visual.state_dict()), copy.deepcopy(head.state_dict())))
    if best[2] is not None:
        visual.load_state_dict(best[2][0])
        head.load_state_dict(best[2][1])
        log.info("%s: keeping epoch %d of %d (lowest held-out MSE %.4f)", method, best[1], cfg.epochs, best[0])
    visual.eval().cpu()
    head.eval().cpu()
    sub = np.sort(np.random.default_rng(cfg.seed).permutation(keep)[:20000])
    lo, hi, what = normalisation(training_costs(visual, head.raw, data, sub), y_all[sub], method, order)
    head.calibration.set_knots([lo, hi], [0.0, 1.0])
    log.info("%s: costs normalised to [0, 1] on %d training samples: %s %.3f / %.3f -> 0 / 1", method, len(sub),
             what, lo, hi)
    held_out = {}
    if val is not None and method == "supervised" and len(val_idx):
        c = training_costs(visual, head, val, val_idx)  # calibrated: (raw - lo) / (hi - lo), clamped
        lines, gap = tier_report(c, y_val[val_idx], order)
        for line in lines:
            log.info("%s held-out %s", method, line)
        need = default_min_gap(terrain_tiers(order)[1])
        if gap < need:
            log.warning("%s: adjacent preference tiers are within %.3f of each other on held-out data (half a "
                        "tier step is %.3f): the planner will not tell them apart", method, gap, need)
        held_out = {"tiers": lines, "min_adjacent_gap": gap}
    if val is not None and best[2] is not None:
        held_out.update({"epoch_kept": best[1], "val_mse": best[0]})
    return FittedCost(visual, head.eval(), data, data.best_patch(keep[:64]),
                      {"rule": what, "raw_lo": lo, "raw_hi": hi, "samples": int(len(sub))}, held_out)
