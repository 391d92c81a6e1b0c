"""`fit-utility`: the operator's ranking of clusters -> a utility u >= 0 on frozen visual features
(a 2-layer MLP, Zucker et al. 2011), terrain cost C = exp(-u) rescaled to [0, 1].

Ranked preferences become pairwise constraints between patches of different clusters: a patch of
a more preferred tier must have a utility at least `margin` higher (soft, logistic); patches of tied
clusters get equal utilities (squared difference); the least preferred tier is pinned at u = 0.
"""
import logging
import os

import numpy as np
import torch
import yaml

from .cluster import assign_clusters, load_clusters
from .data.dataset import Dataset
from .io import atomic_path
from .models import UtilityHead
from .rank import load_preferences
from .train import encode, load_model

log = logging.getLogger("sterling.utility")


def tier_of_clusters(tiers, k):
    t = np.zeros(k, np.int64)
    for i, tier in enumerate(tiers):
        for c in tier:
            t[c] = i
    return t


def fit_utility_head(feats, tiers_per_sample, clusters_per_sample, n_tiers, epochs=300, lr=1e-3, margin=1.0, seed=0):
    torch.manual_seed(seed)
    head = UtilityHead()
    opt = torch.optim.Adam(head.net.parameters(), lr=lr)
    x = torch.from_numpy(feats)
    tier = torch.from_numpy(tiers_per_sample)
    clus = torch.from_numpy(clusters_per_sample)
    g = torch.Generator().manual_seed(seed)
    n = len(x)
    for _ in range(epochs):
        a = torch.randint(0, n, (1024,), generator=g)
        b = torch.randint(0, n, (1024,), generator=g)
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
        bottom = tier == n_tiers - 1
        if bottom.any():
            loss = loss + head.utility(x[bottom][:256]).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    head.eval()
    with torch.no_grad():
        u = head.utility(x).numpy()
    c = np.exp(-u)
    head.cost_lo.fill_(float(np.mean(c[tiers_per_sample == 0])))
    head.cost_hi.fill_(float(np.mean(c[tiers_per_sample == n_tiers - 1])))
    return head


def pairwise_agreement(costs, tiers, max_pairs=200000, seed=0):
    """Fraction of patch pairs from different tiers whose costs are ordered like their tiers."""
    rng = np.random.default_rng(seed)
    n = len(costs)
    a, b = rng.integers(0, n, max_pairs), rng.integers(0, n, max_pairs)
    sel = tiers[a] != tiers[b]
    a, b = a[sel], b[sel]
    if len(a) == 0:
        return float("nan")
    return float(np.mean((costs[a] < costs[b]) == (tiers[a] < tiers[b])))


def run_fit_utility(model_path, clusters_path, prefs_path, data_paths, out_path, val_paths=None,
                    epochs=300, lr=1e-3, margin=1.0, seed=0, max_samples=20000):
    model, info = load_model(model_path)
    clusters = load_clusters(clusters_path)
    prefs = load_preferences(prefs_path, clusters["k"])
    tiers = prefs["tiers"]
    n_tiers = len(tiers)
    if n_tiers < 2:
        raise ValueError(f"{prefs_path}: all clusters are tied; a utility needs at least two tiers")
    tier_of = tier_of_clusters(tiers, clusters["k"])
    data = Dataset.load(data_paths)
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.permutation(len(data))[:max_samples])
    feats = encode(model, data.best_patch(idx))
    assign = assign_clusters(feats, clusters["centers"])
    head = fit_utility_head(feats, tier_of[assign], assign, n_tiers, epochs, lr, margin, seed)
    report = {"train_agreement": pairwise_agreement(_costs(head, feats), tier_of[assign], seed=seed)}
    if val_paths:
        val = Dataset.load(val_paths)
        vf = encode(model, val.best_patch(np.arange(len(val))))
        va = assign_clusters(vf, clusters["centers"])
        vc = _costs(head, vf)
        report["heldout_agreement_cluster_tiers"] = pairwise_agreement(vc, tier_of[va], seed=seed)
        # Simulated data: the same check against the terrains' true preference (majority mapping).
        maj = prefs.get("tiers_majority_terrain")
        if maj and val.terrain_names is not None and (val.label >= 0).any():
            rank_t = {}
            for i, tier in enumerate(maj):
                for name in tier:
                    rank_t[name] = min(rank_t.get(name, i), i)
            known = np.array([rank_t.get(val.terrain_names[l], -1) if l >= 0 else -1 for l in val.label])
            keep = known >= 0
            report["heldout_agreement_true_terrain"] = pairwise_agreement(vc[keep], known[keep], seed=seed)
    log.info("utility: %s", ", ".join(f"{k} {v:.3f}" for k, v in report.items()))
    with atomic_path(out_path) as tmp:
        torch.save({"head": head.state_dict(), "model": os.path.abspath(model_path), "clusters": clusters["path"],
                    "preferences": os.path.abspath(prefs_path), "order": prefs["order"], "tiers": tiers,
                    "tiers_majority_terrain": prefs.get("tiers_majority_terrain"), "report": report,
                    "config": {"epochs": epochs, "lr": lr, "margin": margin, "seed": seed}}, tmp)
    return report


@torch.no_grad()
def _costs(head, feats):
    return head(torch.from_numpy(feats)).numpy()


def load_utility(path):
    d = torch.load(path, map_location="cpu")
    head = UtilityHead()
    head.load_state_dict(d["head"])
    head.eval()
    return head, d
