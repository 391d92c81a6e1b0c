"""`evaluate`: the paper's unsupervised-classification study ("Evaluating Self-Supervision Objectives").

Every method's visual encoder embeds the held-out validation patches (the most complete viewpoint
of each sample, Dataset.best_patch); k-means with k = the number of ground-truth terrains clusters
them; accuracy is measured after the Hungarian matching of clusters to terrains. Reported on all samples, on the leaf-covered
samples (the look-alike case the multi-modal objective is for), and on grass vs bush.
"""
import glob
import logging
import os

import dataclasses

import numpy as np
import torch

from .data.dataset import Dataset
from .io import InputError, atomic_path, atomic_write_csv, atomic_write_text, read_torch
from .train import TrainConfig, encode, load_model, train

log = logging.getLogger("sterling.evaluate")

METHODS = {
    "sterling": dict(method="sterling", objective="vi+mm"),
    "vi": dict(method="sterling", objective="vi"),
    "mm": dict(method="sterling", objective="mm"),
    "rae": dict(method="rae"),
    "ser": dict(method="ser"),
    "random": dict(method="random"),
}
LABELS = {"sterling": "STERLING (vi+mm)", "vi": "vi only", "mm": "mm only", "rae": "RAE",
          "ser": "SE-R-like", "random": "random init", "resnet50": "ResNet-50 ImageNet"}


def _saved_config(path):
    """The training configuration a run's model.pt or checkpoint.pt was made with (InputError naming
    the file when it is damaged or is not one of them)."""
    saved = read_torch(path)
    if not isinstance(saved, dict) or not isinstance(saved.get("config"), dict):
        raise InputError(path, "not a run's model.pt or checkpoint.pt (no training configuration)")
    return saved["config"]


def hungarian_accuracy(truth, pred, k):
    """(accuracy, mapping cluster -> label) maximising matched samples."""
    from scipy.optimize import linear_sum_assignment

    labels = np.unique(truth)
    cm = np.zeros((k, len(labels)), np.int64)
    li = {l: j for j, l in enumerate(labels)}
    for t, p in zip(truth, pred):
        cm[p, li[t]] += 1
    rows, cols = linear_sum_assignment(-cm)
    mapping = {int(r): int(labels[c]) for r, c in zip(rows, cols)}
    mapped = np.array([mapping.get(int(p), -1) for p in pred])
    return float(np.mean(mapped == truth)), mapped


def cluster_accuracy(emb, truth, seed):
    from sklearn.cluster import KMeans

    k = len(np.unique(truth))
    pred = KMeans(k, n_init=10, random_state=seed).fit_predict(emb)
    return hungarian_accuracy(truth, pred, k)


RESNET_MISSING = ("ResNet-50 (ImageNet) is not in the table: its weights must be downloaded and no local copy was "
                  "found (~/.cache/torch/hub/checkpoints/resnet50-*.pth); nothing is fetched at run time.")


def resnet50_weights():
    """A local ImageNet ResNet-50 checkpoint, or None (nothing is downloaded)."""
    for pattern in [os.path.expanduser("~/.cache/torch/hub/checkpoints/resnet50-*.pth"), "/usr/share/*/resnet50*.pth"]:
        found = glob.glob(pattern)
        if found:
            return found[0]
    return None


def evaluate(train_paths, val_paths, out_dir, methods, base_cfg: dict, seed=0, tsne=True):
    val = Dataset.load(val_paths)
    os.makedirs(out_dir, exist_ok=True)  # after the inputs are known good: a refused run leaves nothing
    keep = np.nonzero(val.label >= 0)[0]
    if len(keep) == 0:
        raise ValueError("the validation shards have no ground-truth labels (simulated bags carry /sim/terrain)")
    truth = val.label[keep]
    names = val.terrain_names or [str(i) for i in range(truth.max() + 1)]
    patches = val.best_patch(keep)
    leafy = val.overlay[keep]
    gb_ids = [names.index(n) for n in ("grass", "bush") if n in names]
    gb = np.isin(truth, gb_ids)
    rows, embeddings = [], {}
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r} (known: {', '.join(METHODS)})")
        cfg = TrainConfig.from_dict({**base_cfg, **METHODS[m], "seed": seed})
        run = os.path.join(out_dir, "runs", m)
        model_path = os.path.join(run, "model.pt")
        for path in (model_path, os.path.join(run, "checkpoint.pt")):
            # A run trained with other options is redone, not reused or resumed.
            if os.path.exists(path) and _saved_config(path) != dataclasses.asdict(cfg):
                log.info("%s: configuration changed, retraining", path)
                os.remove(path)
        if not os.path.exists(model_path):
            log.info("training %s -> %s", LABELS[m], run)
            train(train_paths, run, cfg, resume=True, val_paths=None)
        model, info = load_model(model_path)
        emb = encode(model, patches)
        embeddings[m] = emb
        acc, mapped = cluster_accuracy(emb, truth, seed)
        row = {"method": LABELS[m], "accuracy": acc,
               "accuracy_leaf_covered": float(np.mean(mapped[leafy] == truth[leafy])) if leafy.any() else float("nan"),
               "accuracy_grass_bush": float(np.mean(mapped[gb] == truth[gb])) if gb.any() else float("nan"),
               "epochs": cfg.epochs if m != "random" else 0}
        log.info("%s: accuracy %.3f (leaf-covered %.3f, grass/bush %.3f)", row["method"], acc,
                 row["accuracy_leaf_covered"], row["accuracy_grass_bush"])
        rows.append(row)
    note = RESNET_MISSING if resnet50_weights() is None else ""
    write_table(out_dir, rows, len(truth), int(leafy.sum()), len(np.unique(truth)), note)
    if tsne:
        write_tsne(os.path.join(out_dir, "tsne.png"), embeddings, truth, names, seed)
    return rows


SUBSETS = (("accuracy", "accuracy"), ("accuracy_leaf_covered", "leaf-covered"), ("accuracy_grass_bush", "grass vs bush"))


def evaluate_seeds(train_paths, val_paths, out_dir, methods, base_cfg: dict, seeds, tsne=True):
    """The study once per training seed (OUT/seed<N>/, models reused from OUT/seed<N>/runs), then
    OUT/evaluate.md and evaluate.csv: per method and subset the mean, the sample standard deviation
    and the range over the seeds, and each seed's rank of the methods by accuracy."""
    seeds = list(seeds)
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"expected distinct seeds, got {seeds}")
    per_seed = {}
    for s in seeds:
        log.info("seed %d of %s", s, seeds)
        per_seed[s] = evaluate(train_paths, val_paths, os.path.join(out_dir, f"seed{s}"), methods, base_cfg,
                               seed=s, tsne=tsne)
    val = Dataset.load(val_paths)
    keep = val.label >= 0
    summary = summarize(per_seed)
    write_summary(out_dir, summary, seeds, int(keep.sum()), int(val.overlay[keep].sum()),
                  len(np.unique(val.label[keep])), val_paths)
    return summary


def summarize(per_seed):
    """{seed: rows} -> one row per method: mean/sd/min/max of each subset, accuracies and ranks per seed."""
    seeds = list(per_seed)
    ranks = {}
    for s in seeds:  # rank 1 = the highest accuracy in that seed
        order = sorted(per_seed[s], key=lambda r: -r["accuracy"])
        ranks[s] = {r["method"]: i + 1 for i, r in enumerate(order)}
    out = []
    for first in per_seed[seeds[0]]:
        rows = [next(r for r in per_seed[s] if r["method"] == first["method"]) for s in seeds]
        row = {"method": first["method"], "seeds": len(seeds), "epochs": first["epochs"]}
        for key, _ in SUBSETS:
            v = np.array([r[key] for r in rows], float)
            row[f"{key}_mean"] = float(np.mean(v))
            row[f"{key}_sd"] = float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")  # one seed: no spread
            row[f"{key}_min"] = float(np.min(v))
            row[f"{key}_max"] = float(np.max(v))
        row["accuracy_per_seed"] = " ".join(f"{r['accuracy']:.3f}" for r in rows)
        row["rank_per_seed"] = " ".join(str(ranks[s][first["method"]]) for s in seeds)
        out.append(row)
    order = sorted(out, key=lambda r: -r["accuracy_mean"])
    for i, r in enumerate(order):
        r["rank_of_mean"] = i + 1
    return out


def _sd(v):
    return "n/a" if v != v else f"{v:.3f}"


def write_summary(out_dir, rows, seeds, n, n_leafy, k, val_paths):
    atomic_write_csv(os.path.join(out_dir, "evaluate.csv"), rows)
    lines = [f"Unsupervised classification over training seeds {', '.join(map(str, seeds))}: k-means (k = {k}) on "
             f"{n} held-out patches ({n_leafy} leaf-covered) of {', '.join(map(str, val_paths))}, accuracy after "
             "Hungarian matching; mean +- sample standard deviation [min, max] over the seeds.", "",
             "| method | accuracy | leaf-covered | grass vs bush | per seed | rank per seed | rank of the mean | epochs |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [f"{r[f'{key}_mean']:.3f} +- {_sd(r[f'{key}_sd'])} [{r[f'{key}_min']:.3f}, {r[f'{key}_max']:.3f}]"
                 for key, _ in SUBSETS]
        lines.append(f"| {r['method']} | {' | '.join(cells)} | {r['accuracy_per_seed']} | {r['rank_per_seed']} | "
                     f"{r['rank_of_mean']} | {r['epochs']} |")
    lines += ["", "Per seed: seed<N>/evaluate.md and seed<N>/tsne.png."]
    if resnet50_weights() is None:
        lines += ["", RESNET_MISSING]
    atomic_write_text(os.path.join(out_dir, "evaluate.md"), "\n".join(lines) + "\n")


def write_table(out_dir, rows, n, n_leafy, k, note):
    atomic_write_csv(os.path.join(out_dir, "evaluate.csv"), rows)
    lines = [f"Unsupervised classification: k-means (k = {k}) on {n} held-out patches ({n_leafy} leaf-covered), "
             "accuracy after Hungarian matching.", "",
             "| method | accuracy | leaf-covered | grass vs bush | epochs |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['accuracy']:.3f} | {r['accuracy_leaf_covered']:.3f} | "
                     f"{r['accuracy_grass_bush']:.3f} | {r['epochs']} |")
    if note:
        lines += ["", note]
    atomic_write_text(os.path.join(out_dir, "evaluate.md"), "\n".join(lines) + "\n")


def write_tsne(path, embeddings, truth, names, seed, max_points=1500):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sklearn.manifold import TSNE

    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(truth))[:max_points]
    cols = 3 if len(embeddings) > 2 else len(embeddings)
    rows = int(np.ceil(len(embeddings) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4 * rows), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for ax, (m, emb) in zip(axes.ravel(), embeddings.items()):
        xy = TSNE(2, init="pca", random_state=seed, perplexity=30, learning_rate="auto").fit_transform(emb[idx])
        for t in np.unique(truth[idx]):
            sel = truth[idx] == t
            ax.scatter(xy[sel, 0], xy[sel, 1], s=4, color=cmap(int(t) % 10), label=names[int(t)])
        ax.set_title(LABELS[m])
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes.ravel()[len(embeddings):]:
        ax.axis("off")
    axes.ravel()[0].legend(markerscale=3, fontsize=7, loc="best")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
