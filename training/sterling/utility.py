"""`fit-utility`: the operator's ranking of clusters -> a cost head on the frozen visual features,
cost in [0, 1] (the export contract).

Heads (`--head`):
- `rank` (default; what the authors' code does): a 2-layer MLP on the L2-normalised features with a
  sigmoid output, regressed to the linear cost of the sample's operator tier, i / (n - 1) for tier
  i of n (0 = most preferred), on two viewpoints of each sample, plus a viewpoint-agreement term
  (the squared difference of the two viewpoints' costs). Batches are drawn so that every tier has
  the same weight, shared equally by its clusters: a rare tier is not ignored.
- `paper`: the paper's utility u >= 0 (2-layer MLP, Zucker et al. 2011), cost C = exp(-u), fitted
  with a margin ranking loss: patches of a more preferred tier get a utility at least `margin`
  higher (soft, logistic), tied clusters equal utilities, the least preferred tier u = 0. exp(-u)
  compresses the middle of the ranking (mid-ranked terrains get costs near 0), so its scale is fixed
  afterwards by a monotone piecewise-linear map through the tier means -> i / (n - 1).

Both heads end in a calibration stored in the head as buffers (so the TorchScript export carries
it): the rank head maps the lowest / highest training tier mean to 0 / 1 (clamped); the paper head
maps every training tier mean to its linear target. Tier means rather than the 1st / 99th
percentiles: the costs the planner is tuned on (the ground-truth demonstration) put the most
preferred tier at 0 and the least at 1, and percentiles would depend on how many patches each
terrain has.

Check: the held-out costs (`--val` shards, else the last `holdout` fraction of each training shard,
in time order) are summarised per operator tier and per true terrain (simulated shards), and the
fit fails, writing nothing, unless each tier's mean exceeds the previous tier's by `min_tier_gap`
(default half the linear targets' spacing, 0.5 / (n - 1)); the check and its table are
sterling.utility_report.
"""
import logging
import math
import os

import numpy as np
import torch

from .cluster import assign_clusters, load_clusters
from .data.dataset import Dataset
from .io import atomic_path
from .models import RankHead, UtilityHead
from .rank import load_preferences
from .train import encode, load_model
from .utility_report import (default_min_gap, format_cost, format_report, pairwise_agreement, separation_problems,
                             terrain_rows, tier_gaps, tier_rows, tier_targets)

log = logging.getLogger("sterling.utility")

HEADS = {"rank": RankHead, "paper": UtilityHead}
FILE_FORMAT = 2  # 1: paper head only, linear rescale in buffers cost_lo / cost_hi (no "head_type")
BATCH = 256  # rank head: samples per step (an epoch is ceil(N / BATCH) steps)
PAIRS = 1024  # paper head: pairs per step (an epoch is ceil(N / PAIRS) steps)


class TierSeparationError(ValueError):
    """The held-out costs do not separate adjacent operator tiers; carries the report and its table.
    `fit-utility` exits with EXIT_CODE on it (not 1, a failure, or 2, bad input), so that a caller such
    as the benchmark can tell "refused to make this model" from "broke"."""

    EXIT_CODE = 3

    def __init__(self, message, report, table):
        super().__init__(message)
        self.report, self.table = report, table

    def __reduce__(self):  # picklable, as ConfigError: a worker's error must reach the parent
        return type(self), (str(self), self.report, self.table)


def tier_of_clusters(tiers, k):
    t = np.zeros(k, np.int64)
    for i, tier in enumerate(tiers):
        for c in tier:
            t[c] = i
    return t


def balanced_weights(tiers, clusters):
    """Per-sample weights summing to 1: every tier present weighs the same, shared equally by its
    clusters, and within a cluster equally by its samples."""
    w = np.zeros(len(tiers))
    present = np.unique(tiers)
    for t in present:
        in_tier = tiers == t
        members = np.unique(clusters[in_tier])
        for c in members:
            sel = in_tier & (clusters == c)
            w[sel] = 1.0 / (len(present) * len(members) * sel.sum())
    return w


def _steps(n, epochs, batch=BATCH):
    return max(1, int(epochs) * max(1, math.ceil(n / batch)))


def fit_rank_head(feats_a, feats_b, tiers, clusters, n_tiers, epochs=300, lr=1e-3, agreement_weight=1.0, seed=0,
                  hidden=64, batch=BATCH):
    """The default head. `feats_a`, `feats_b`: features of two viewpoints of the same samples (N, D)
    (`feats_b` None: one viewpoint, no agreement term); `tiers`, `clusters`: each sample's operator
    tier and cluster. An epoch is ceil(N / batch) steps of `batch` samples drawn with
    `balanced_weights`; loss = mean of (c_a - y)^2 / 2 + (c_b - y)^2 / 2 + agreement_weight (c_a - c_b)^2
    with y = tier / (n - 1). Then calibrated on the training costs of `feats_a`."""
    torch.manual_seed(seed)
    head = RankHead(feats_a.shape[1], hidden)
    opt = torch.optim.Adam(head.net.parameters(), lr=lr)
    xa = torch.from_numpy(np.ascontiguousarray(feats_a, np.float32))
    xb = xa if feats_b is None else torch.from_numpy(np.ascontiguousarray(feats_b, np.float32))
    y = torch.from_numpy(tier_targets(n_tiers)[tiers].astype(np.float32))
    w = torch.from_numpy(balanced_weights(tiers, clusters))
    g = torch.Generator().manual_seed(seed)
    for _ in range(_steps(len(xa), epochs, batch)):
        i = torch.multinomial(w, batch, replacement=True, generator=g)
        ca, cb = head.raw(xa[i]), head.raw(xb[i])
        loss = 0.5 * ((ca - y[i]).pow(2) + (cb - y[i]).pow(2)).mean()
        if feats_b is not None and agreement_weight:
            loss = loss + agreement_weight * (ca - cb).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    head.eval()
    calibrate_span(head, _raw(head, feats_a), tiers, n_tiers)
    return head


def fit_paper_head(feats, tiers, clusters, n_tiers, epochs=300, lr=1e-3, margin=1.0, seed=0, hidden=64, batch=PAIRS):
    """The paper's utility (`--head paper`): margin ranking loss on random pairs of patches (an epoch
    is ceil(N / batch) steps of `batch` pairs), then calibrated through the tier means."""
    torch.manual_seed(seed)
    head = UtilityHead(feats.shape[1], hidden)
    opt = torch.optim.Adam(head.net.parameters(), lr=lr)
    x = torch.from_numpy(np.ascontiguousarray(feats, np.float32))
    tier = torch.from_numpy(tiers)
    clus = torch.from_numpy(clusters)
    g = torch.Generator().manual_seed(seed)
    n = len(x)
    bottom = tier == n_tiers - 1
    for _ in range(_steps(n, epochs, batch)):
        a = torch.randint(0, n, (batch,), generator=g)
        b = torch.randint(0, n, (batch,), generator=g)
        ua, ub = head.utility(x[a]), head.utility(x[b])
        better = tier[a] < tier[b]
        worse = tier[a] > tier[b]
        tie = (tier[a] == tier[b]) & (clus[a] != clus[b])
        diff = ua - ub
        gap = margin * (tier[b] - tier[a]).abs().float()
        loss = torch.zeros(())
        if better.any():
            loss = loss + torch.nn.functional.softplus(gap[better] - diff[better]).mean()
        if worse.any():
            loss = loss + torch.nn.functional.softplus(gap[worse] + diff[worse]).mean()
        if tie.any():
            loss = loss + diff[tie].pow(2).mean()
        if bottom.any():
            loss = loss + head.utility(x[bottom][:256]).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    head.eval()
    calibrate_tier_means(head, _raw(head, feats), tiers, n_tiers)
    return head


def tier_means(costs, tiers, n_tiers):
    """(means, counts) per tier; NaN mean for a tier without samples."""
    counts = np.bincount(tiers, minlength=n_tiers)[:n_tiers]
    sums = np.bincount(tiers, weights=costs, minlength=n_tiers)[:n_tiers]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan), counts


def isotonic(values, weights):
    """Pool-adjacent-violators: the weighted least-squares non-decreasing fit to `values`."""
    blocks = []  # [weighted sum, weight, length]
    for v, w in zip(values, weights):
        blocks.append([float(v) * float(w), float(w), 1])
        while len(blocks) > 1 and blocks[-2][0] / blocks[-2][1] > blocks[-1][0] / blocks[-1][1]:
            s, ww, n = blocks.pop()
            blocks[-1][0] += s
            blocks[-1][1] += ww
            blocks[-1][2] += n
    return np.array([s / w for s, w, n in blocks for _ in range(n)])


def calibrate_span(head, raw, tiers, n_tiers):
    """Linear map: the lowest / highest tier mean of the raw training costs -> 0 / 1 (clamped)."""
    means, _ = tier_means(raw, tiers, n_tiers)
    means = means[np.isfinite(means)]
    lo, hi = float(means.min()), float(means.max())
    head.calibration.set_knots([lo, max(hi, lo + 1e-6)], [0.0, 1.0])


def calibrate_tier_means(head, raw, tiers, n_tiers, rounds=20):
    """Monotone piecewise-linear map of the raw training costs onto the linear tier targets: knots
    start at the tier means -> i / (n - 1) (means out of tier order are pooled first, isotonic, so the
    map stays monotone; pooled tiers then get nearly the same cost, which the held-out check
    reports). A tier's costs are spread, so the mean of the mapped costs differs from the mapped
    mean; the inner knots are then moved (Gauss-Seidel, bisection between their neighbours) until
    each inner tier's mean mapped training cost is its target. The end knots stay at the lowest /
    highest tier mean (-> 0 / 1)."""
    means, counts = tier_means(raw, tiers, n_tiers)
    present = np.nonzero(counts > 0)[0]
    if len(present) < 2:
        raise ValueError(f"the training patches fall in only tier(s) {present.tolist()}: nothing to calibrate")
    x = isotonic(means[present], counts[present])
    for j in range(1, len(x)):
        x[j] = max(x[j], x[j - 1] + 1e-6)
    y = tier_targets(n_tiers)[present]
    members = [raw[tiers == t] for t in present]
    for _ in range(rounds if len(x) > 2 else 0):
        for j in range(1, len(x) - 1):
            lo, hi = x[j - 1], x[j + 1]
            for _ in range(30):  # mean(f(c)) falls as knot j moves right
                x[j] = 0.5 * (lo + hi)
                if np.interp(members[j], x, y).mean() > y[j]:
                    lo = x[j]
                else:
                    hi = x[j]
            x[j] = 0.5 * (lo + hi)
    for j in range(1, len(x)):  # strictly increasing, also in float32
        x[j] = max(x[j], x[j - 1] + 1e-6)
    head.calibration.set_knots(x, y)


def split_holdout(data, fraction):
    """(fit, held-out) sample indices: the last `fraction` of each shard's samples (samples are in time
    order, so held-out patches overlap fitted ones only at the cut)."""
    fit, held = [], []
    for start, n in zip(data.starts[:-1], data.sizes):
        cut = int(round(n * (1.0 - fraction)))
        fit.append(np.arange(start, start + cut))
        held.append(np.arange(start + cut, start + n))
    return np.concatenate(fit).astype(np.int64), np.concatenate(held).astype(np.int64)


def encode_views(model, data, indices, seed, chunk=2048):
    """Features of each sample's most complete viewpoint (as Dataset.best_patch picks it: most seen
    pixels, the newest on ties) and of another viewpoint drawn at random (the same one when the
    sample has a single patch): two (N, 64) arrays."""
    rng = np.random.default_rng(seed)
    px = data.patch_px
    fa, fb = [], []
    for s in range(0, len(indices), chunk):
        part = indices[s:s + chunk]
        a = np.zeros((len(part), px, px, 3), np.uint8)
        b = np.zeros_like(a)
        for j, i in enumerate(part):
            p = np.asarray(data.patches(int(i)))
            best = int(np.argmax(p.any(axis=3).sum(axis=(1, 2))))
            others = [k for k in range(len(p)) if k != best]
            a[j], b[j] = p[best], p[others[int(rng.integers(len(others)))]] if others else p[best]
        fa.append(encode(model, a))
        fb.append(encode(model, b))
    if not fa:
        return np.zeros((0, 64), np.float32), np.zeros((0, 64), np.float32)
    return np.concatenate(fa), np.concatenate(fb)


def _subsample(indices, max_samples, rng):
    return np.sort(rng.permutation(indices)[:max_samples]) if len(indices) > max_samples else indices


def _clean(v):
    """JSON-safe (the report goes into the export's metadata.json): NaN -> None."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_fit_utility(model_path, clusters_path, prefs_path, data_paths, out_path, *, val_paths=None, head, epochs, lr,
                    margin, agreement_weight, min_tier_gap, holdout, seed, max_samples):
    """Fits the head, checks and reports its held-out costs, writes `out_path`; returns (report, table).
    Raises TierSeparationError (nothing written) when adjacent tiers are not separated. The settings
    and their defaults are sterling.pipeline.UtilityConfig's (pipeline.fit_utility calls this)."""
    if head not in HEADS:
        raise ValueError(f"unknown head {head!r} (one of {', '.join(HEADS)})")
    if not val_paths and not 0.0 < holdout < 1.0:
        raise ValueError(f"holdout must be in (0, 1) without --val, got {holdout}")
    if int(epochs) < 1 or not lr > 0:
        raise ValueError(f"epochs must be >= 1 and lr > 0, got {epochs}, {lr}")
    if not (agreement_weight >= 0 and margin > 0 and (min_tier_gap is None or min_tier_gap <= 1)):
        raise ValueError(f"agreement_weight must be >= 0, margin > 0 and min_tier_gap <= 1, got {agreement_weight}, "
                         f"{margin}, {min_tier_gap}")
    model, info = load_model(model_path)
    clusters = load_clusters(clusters_path)
    centers = clusters["centers"]
    prefs = load_preferences(prefs_path, clusters["k"])
    tiers = prefs["tiers"]
    n_tiers = len(tiers)
    if n_tiers < 2:
        raise ValueError(f"{prefs_path}: all clusters are tied; a utility needs at least two tiers")
    min_gap = default_min_gap(n_tiers) if min_tier_gap is None else float(min_tier_gap)
    tier_of = tier_of_clusters(tiers, clusters["k"])
    data = Dataset.load(data_paths)
    rng = np.random.default_rng(seed)
    if val_paths:
        held_data = Dataset.load(val_paths)
        fit_idx, held_idx = np.arange(len(data)), np.arange(len(held_data))
        where = "--val " + " ".join(val_paths)
    else:
        held_data = data
        fit_idx, held_idx = split_holdout(data, holdout)
        where = f"the last {holdout:.0%} of each training shard"
    fit_idx, held_idx = _subsample(fit_idx, max_samples, rng), _subsample(held_idx, max_samples, rng)
    if len(fit_idx) == 0 or len(held_idx) == 0:
        raise ValueError(f"no samples to fit ({len(fit_idx)}) or to check on ({len(held_idx)})")

    fa, fb = encode_views(model, data, fit_idx, seed)
    assign = assign_clusters(fa, centers)
    t_fit = tier_of[assign]
    if head == "rank":
        h = fit_rank_head(fa, fb, t_fit, assign, n_tiers, epochs, lr, agreement_weight, seed)
    else:
        h = fit_paper_head(fa, t_fit, assign, n_tiers, epochs, lr, margin, seed)

    ha, hb = encode_views(model, held_data, held_idx, seed + 1)
    t_held = tier_of[assign_clusters(ha, centers)]
    costs, costs_b = _costs(h, ha), _costs(h, hb)
    report = {"train_agreement": pairwise_agreement(_costs(h, fa), t_fit, seed=seed),
              "heldout_agreement_cluster_tiers": pairwise_agreement(costs, t_held, seed=seed)}
    labels = held_data.label[held_idx]
    terrains = []
    if held_data.terrain_names is not None and (labels >= 0).any():
        terrains = terrain_rows(costs, labels, held_data.terrain_names, prefs)
        # The order agreement against the terrains' true preference (majority mapping).
        rank_t = {r["terrain"]: r["tier"] for r in terrains if r["tier"] is not None}
        known = np.array([rank_t.get(held_data.terrain_names[l], -1) if l >= 0 else -1 for l in labels])
        if (known >= 0).any():
            report["heldout_agreement_true_terrain"] = pairwise_agreement(costs[known >= 0], known[known >= 0], seed=seed)
    report["heldout_viewpoint_disagreement"] = float(np.mean(np.abs(costs - costs_b)))
    rows = tier_rows(costs, t_held, prefs)
    gaps = tier_gaps(rows)
    report["min_tier_gap"] = min_gap
    report["smallest_tier_gap"] = min((g["gap"] for g in gaps), default=float("nan"))
    report.update({"head": head, "heldout": where, "heldout_samples": int(len(held_idx)), "tiers": rows,
                   "tier_gaps": gaps, "terrains": terrains,
                   "calibration": {"knots_x": h.calibration.knots_x.tolist(), "knots_y": h.calibration.knots_y.tolist()}})
    report = _clean(report)
    table = format_report(report)
    problems = separation_problems(report)
    if problems:
        means = ", ".join(f"tier {r['tier']} {format_cost(r['mean'], 0).strip()}" for r in rows)
        raise TierSeparationError(
            f"the {head} head's held-out costs do not separate adjacent operator tiers (needed: mean of tier i+1 "
            f"- mean of tier i >= {min_gap:.3f}, --min-tier-gap): " + "; ".join(problems) +
            f". Tier means: {means}. Nothing written to {out_path}.", report, table)
    for p in (r for r in rows if not r["n"]):
        log.warning("tier %d (clusters %s) has no held-out patches: not checked", p["tier"], p["clusters"])
    log.info("utility: %s", ", ".join(f"{k} {v:.3f}" for k, v in report.items() if isinstance(v, float)))
    with atomic_path(out_path) as tmp:
        torch.save({"format": FILE_FORMAT, "head_type": head,
                    "head_args": {"hidden": h.net[0].out_features, "n_knots": int(h.calibration.knots_x.numel())},
                    "head": h.state_dict(), "model": os.path.abspath(model_path), "clusters": os.path.abspath(clusters["path"]),
                    "preferences": os.path.abspath(prefs_path), "order": prefs["order"], "tiers": tiers,
                    "tiers_majority_terrain": prefs.get("tiers_majority_terrain"), "report": report,
                    "config": {"head": head, "epochs": epochs, "lr": lr, "margin": margin,
                               "agreement_weight": agreement_weight, "min_tier_gap": min_gap, "holdout": holdout,
                               "seed": seed}}, tmp)
    return report, table


@torch.no_grad()
def _costs(head, feats):
    return head(torch.from_numpy(np.ascontiguousarray(feats, np.float32))).numpy()


@torch.no_grad()
def _raw(head, feats):
    return head.raw(torch.from_numpy(np.ascontiguousarray(feats, np.float32))).numpy().astype(np.float64)


def load_utility(path):
    """(head in eval mode, the file's dict). Files written before the rank head (no `head_type`: the
    paper's exp(-u) head with a linear rescale in `cost_lo` / `cost_hi`) load as the paper head with
    the same two-knot calibration, so they give the same costs."""
    try:
        d = torch.load(path, map_location="cpu")
    except Exception as exc:  # noqa: BLE001 - torch raises several types for a file that is not its own
        raise ValueError(f"{path}: not a utility file ({exc}); run `python3 -m sterling fit-utility`") from None
    if not isinstance(d, dict) or not isinstance(d.get("head"), dict):
        raise ValueError(f"{path}: not a utility file (no 'head'); run `python3 -m sterling fit-utility`")
    state = d["head"]
    kind = d.get("head_type")
    if kind is None:
        if not {"cost_lo", "cost_hi", "net.0.weight"} <= set(state):
            raise ValueError(f"{path}: utility file of an unknown layout (keys {sorted(state)}); fit it again")
        head = UtilityHead(state["net.0.weight"].shape[1], state["net.0.weight"].shape[0])
        head.net.load_state_dict({k[len("net."):]: v for k, v in state.items() if k.startswith("net.")})
        lo, hi = float(state["cost_lo"]), float(state["cost_hi"])
        head.calibration.set_knots([lo, hi if hi != lo else lo + 1e-9], [0.0, 1.0])
        d["head_type"] = "paper"
        log.warning("%s: a utility file from before format %d (paper head, exp(-u) rescaled linearly): loaded as "
                    "such; fit it again for the rank head and the held-out tier check", path, FILE_FORMAT)
    elif kind in HEADS:
        head = HEADS[kind](state["net.0.weight"].shape[1], state["net.0.weight"].shape[0],
                           n_knots=int(state["calibration.knots_x"].numel()))
        head.load_state_dict(state)
    else:
        raise ValueError(f"{path}: unknown head type {kind!r} (this version reads {', '.join(HEADS)})")
    head.eval()
    return head, d
