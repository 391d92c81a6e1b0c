"""`cluster`: k-means on STERLING features of the training patches, k = 2..k_max by silhouette, and
a PNG grid of example patches per cluster for the operator to rank (the paper's Sec. 3.3)."""
import logging
import math
import os
import shutil

import cv2
import numpy as np
import yaml

from .data.dataset import Dataset
from .io import InputError, atomic_path, atomic_write_text, folder_beside, publish_folder
from .train import encode, load_model

log = logging.getLogger("sterling.cluster")


def run_cluster(model_path, data_paths, out_dir, *, k_max, n_init, examples, seed, max_samples=20000):
    """The `cluster` step (settings and defaults: sterling.pipeline.ClusterConfig); returns clusters.yaml's dict."""
    model, info = load_model(model_path)
    data = Dataset.load(data_paths)
    _check_cluster_out(out_dir)
    if len(data) < 3:
        raise InputError(data_paths[0] if len(data_paths) == 1 else ", ".join(data_paths),
                         f"{len(data)} sample{'s' if len(data) != 1 else ''}: k-means needs at least 3 "
                         "(two clusters and a silhouette)")
    # Everything is written into a temporary folder beside --out and moved in when complete
    # (clusters.yaml last): an interrupted or failed run leaves no cluster images without their
    # clusters.yaml, and nothing of an earlier run is mixed in.
    try:
        tmp = folder_beside(out_dir)
    except OSError as exc:
        raise InputError(os.path.dirname(os.path.abspath(out_dir)), f"cannot write there ({exc.strerror or exc})") from None
    try:
        result = _cluster_into(tmp, model_path, data_paths, data, model, k_max=k_max, n_init=n_init,
                               examples=examples, seed=seed, max_samples=max_samples)
        _move_in(tmp, out_dir)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    log.info("chose k=%d (silhouette %.3f); grids in %s", result["k"], result["silhouette"], out_dir)
    return result


def _check_cluster_out(out_dir):
    """InputError when --out is a file, or holds the result of an earlier `cluster` (its clusters.yaml):
    its cluster ids, and the rankings made of them beside it, would not be those of a new clustering."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputError(out_dir, "is a file; --out is the folder to write the clusters into")
    if os.path.isfile(os.path.join(out_dir, "clusters.yaml")):
        raise InputError(out_dir, "holds the clusters of an earlier run (clusters.yaml; rankings of them may be beside "
                                  "it): a new clustering numbers its clusters anew, so give another --out or remove it")


def _move_in(tmp, out_dir):
    """The finished files of `tmp` into `out_dir`: a rename of the folder when --out does not exist,
    else file by file with clusters.yaml last (the result is complete once it is there), after
    removing cluster images left by an interrupted earlier run."""
    publish_folder(tmp)
    if not os.path.exists(out_dir):
        os.rename(tmp, out_dir)
        return
    for name in os.listdir(out_dir):
        if name == "clusters.png" or name == "tsne.png" or (name.startswith("cluster_") and name.endswith(".png")):
            os.unlink(os.path.join(out_dir, name))
    names = sorted(os.listdir(tmp), key=lambda n: n == "clusters.yaml")
    for name in names:
        os.replace(os.path.join(tmp, name), os.path.join(out_dir, name))


def _cluster_into(out_dir, model_path, data_paths, data, model, *, k_max, n_init, examples, seed, max_samples):
    from sklearn.cluster import KMeans
    from sklearn.metrics import silhouette_score

    rng = np.random.default_rng(seed)
    idx = np.sort(rng.permutation(len(data))[:max_samples])
    patches = data.best_patch(idx)
    feats = encode(model, patches)
    scores = {}
    best = None
    for k in range(2, min(k_max, len(feats) - 1) + 1):
        km = KMeans(k, n_init=n_init, random_state=seed).fit(feats)
        s = float(silhouette_score(feats, km.labels_, sample_size=min(5000, len(feats)), random_state=seed))
        scores[k] = s
        log.info("k=%d silhouette %.4f", k, s)
        if best is None or s > best[0]:
            best = (s, k, km)
    score, k, km = best
    assign = km.labels_
    clusters = []
    grid_rows = []
    for c in range(k):
        members = np.nonzero(assign == c)[0]
        # Examples: the members nearest the centre first (typical), then random ones (variety).
        d = np.linalg.norm(feats[members] - km.cluster_centers_[c], axis=1)
        near = members[np.argsort(d)[: examples // 2]]
        rest = np.setdiff1d(members, near)
        far = rng.choice(rest, size=min(len(rest), examples - len(near)), replace=False) if len(rest) else np.array([], int)
        ex = np.concatenate([near, far]).astype(int)
        grid = make_grid(patches[ex], cols=examples // 2 if examples >= 4 else examples)
        path = os.path.join(out_dir, f"cluster_{c}.png")
        write_png(path, grid)
        entry = {"id": c, "size": int(len(members)), "image": os.path.basename(path),
                 "examples": [int(idx[e]) for e in ex]}
        labels = data.label[idx[members]]
        if (labels >= 0).any() and data.terrain_names:  # simulated data: what the cluster really is
            counts = np.bincount(labels[labels >= 0], minlength=len(data.terrain_names))
            entry["ground_truth"] = {data.terrain_names[i]: int(n) for i, n in enumerate(counts) if n}
            entry["majority_terrain"] = data.terrain_names[int(np.argmax(counts))]
        clusters.append(entry)
        grid_rows.append(_labelled(grid, f"cluster {c} ({len(members)})"))
    width = max(g.shape[1] for g in grid_rows)
    overview = np.vstack([np.pad(g, ((0, 0), (0, width - g.shape[1]), (0, 0))) for g in grid_rows])
    write_png(os.path.join(out_dir, "clusters.png"), overview)
    truth = data.label[idx] if data.terrain_names and (data.label[idx] >= 0).any() else None
    write_cluster_tsne(os.path.join(out_dir, "tsne.png"), feats, assign, truth, data.terrain_names, seed)
    result = {"model": os.path.abspath(model_path), "data": [os.path.abspath(p) for p in data_paths], "k": int(k),
              "silhouette": score, "silhouette_by_k": {int(a): b for a, b in scores.items()},
              "centers": km.cluster_centers_.astype(float).tolist(), "clusters": clusters, "seed": seed}
    atomic_write_text(os.path.join(out_dir, "clusters.yaml"), yaml.safe_dump(result, sort_keys=False))
    return result


def write_cluster_tsne(path, feats, assign, truth, names, seed, max_points=1500):
    """t-SNE of the features: coloured by cluster, and by true terrain when the data has labels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sklearn.manifold import TSNE

    from .io import atomic_path

    idx = np.random.default_rng(seed).permutation(len(feats))[:max_points]
    xy = TSNE(2, init="pca", random_state=seed, perplexity=min(30, max(2, len(idx) // 4)),
              learning_rate="auto").fit_transform(feats[idx])
    panels = [("k-means cluster", assign[idx], [f"cluster {c}" for c in range(int(assign.max()) + 1)])]
    if truth is not None:
        panels.append(("true terrain (simulator)", truth[idx], names))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.6), squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, (title, lab, lab_names) in zip(axes.ravel(), panels):
        for t in np.unique(lab):
            if t < 0:
                continue
            sel = lab == t
            ax.scatter(xy[sel, 0], xy[sel, 1], s=4, color=cmap(int(t) % 20), label=lab_names[int(t)])
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.legend(markerscale=3, fontsize=6, loc="best")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


def assign_clusters(feats, centers):
    centers = np.asarray(centers, np.float32)
    d = ((feats[:, None, :] - centers[None]) ** 2).sum(-1)
    return d.argmin(1)


def make_grid(patches_rgb, cols=8, pad=2):
    n = len(patches_rgb)
    rows = max(1, int(np.ceil(n / cols)))
    px = patches_rgb.shape[1] if n else 64
    grid = np.full((rows * (px + pad) + pad, cols * (px + pad) + pad, 3), 255, np.uint8)
    for i, p in enumerate(patches_rgb):
        r, c = divmod(i, cols)
        grid[pad + r * (px + pad): pad + r * (px + pad) + px, pad + c * (px + pad): pad + c * (px + pad) + px] = p
    return grid


def _labelled(grid_rgb, text):
    bar = np.full((22, grid_rgb.shape[1], 3), 255, np.uint8)
    cv2.putText(bar, text, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([bar, grid_rgb])


def write_png(path, rgb):
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"{path}: PNG encoding failed")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(buf.tobytes())


def load_clusters(path):
    from .config import ConfigError, load_yaml

    if os.path.isdir(path):
        path = os.path.join(path, "clusters.yaml")
    if not os.path.isfile(path):
        raise ConfigError(path, None, "file not found (run `python3 -m sterling cluster` first)")
    c = load_yaml(path)  # bad YAML, not UTF-8, not a mapping: ConfigError naming the file
    for key in ("k", "centers", "clusters"):
        if key not in c:
            raise ConfigError(path, key, "missing: not a clusters file")
    k = c["k"]
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ConfigError(path, "k", f"expected a positive integer (the number of clusters), got {k!r}")
    centers = c["centers"]
    if (not isinstance(centers, list) or len(centers) != k or not all(
            isinstance(row, list) and row and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                  and math.isfinite(x) for x in row) for row in centers)
            or len({len(row) for row in centers}) != 1):
        raise ConfigError(path, "centers", f"expected {k} rows of finite numbers of one length (one per cluster)")
    clusters = c["clusters"]
    if not isinstance(clusters, list) or not all(isinstance(e, dict) for e in clusters):
        raise ConfigError(path, "clusters", "expected a list of mappings, one per cluster")
    ids = [e.get("id") for e in clusters]
    if sorted(i for i in ids if isinstance(i, int) and not isinstance(i, bool)) != list(range(k)) or len(ids) != k:
        raise ConfigError(path, "clusters", f"expected one entry per cluster with ids 0..{k - 1}, got ids {ids!r}")
    c["path"] = path
    return c
