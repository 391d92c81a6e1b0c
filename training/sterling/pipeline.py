"""The offline steps after `train`, typed: cluster -> rank -> fit-utility -> export, the cost-model
baselines' train-cost, and the benchmark's sterling-tiers export.

The steps' settings and their defaults live here (ClusterConfig, UtilityConfig; `train` and
`train-cost` use train.TrainConfig), read from a section of the training YAML (default
config/training.yaml) which the command-line options override; ExportMetadata is the one place an
exported model's metadata.json is assembled. The CLI handlers (sterling.cli) call these functions;
the benchmark (sterling.bench.prepare) runs the same steps as `python3 -m sterling <step>`
processes and calls export_tiers. torch, sklearn and the step modules are imported inside the
functions: importing this module (as `--help` does) stays cheap.
"""
import dataclasses
import logging
import os
from typing import Optional

from .config import ConfigError, dataclass_from_dict, load_section

log = logging.getLogger("sterling.pipeline")


@dataclasses.dataclass
class ClusterConfig:
    """`cluster` settings: the `cluster` section of the training YAML over these defaults."""
    k_max: int = 19  # k-means for k = 2..k_max (the authors), the best silhouette wins
    n_init: int = 20
    examples: int = 16  # example patches per cluster in the PNG grids
    seed: int = 0

    @classmethod
    def load(cls, config=None, **overrides):
        """From the training YAML `config` (None: config/training.yaml) and the `overrides` that are not
        None; a typo'd key or a value of the wrong type is a ConfigError (config.load_section)."""
        path, cfg = load_section(config, "cluster", lambda d: dataclass_from_dict(cls, d, "cluster"), overrides)
        if cfg.k_max < 2 or cfg.n_init < 1 or cfg.examples < 1:
            raise ConfigError(path, "cluster", f"cluster.k_max must be >= 2 (got {cfg.k_max}), n_init and examples "
                                               f">= 1 (got {cfg.n_init}, {cfg.examples})")
        return cfg


@dataclasses.dataclass
class UtilityConfig:
    """`fit-utility` settings: the `utility` section of the training YAML over these defaults."""
    head: str = "rank"  # rank (the authors' code) | paper (exp(-u), calibrated through the tier means)
    epochs: int = 300
    lr: float = 1e-3
    margin: float = 1.0  # paper head: utility gap between adjacent tiers
    agreement_weight: float = 1.0  # rank head: weight of the two viewpoints' squared cost difference
    min_tier_gap: Optional[float] = None  # None: half the linear targets' spacing, 0.5 / (n - 1)
    holdout: float = 0.2  # without validation shards: the last fraction of each training shard
    seed: int = 0
    max_samples: int = 20000  # fitted and held-out samples, each at most

    @classmethod
    def load(cls, config=None, **overrides):
        """From the training YAML `config` (None: config/training.yaml) and the `overrides` that are not
        None; a typo'd key or a value of the wrong type is a ConfigError (config.load_section)."""
        return load_section(config, "utility", lambda d: dataclass_from_dict(cls, d, "utility"), overrides)[1]


@dataclasses.dataclass(kw_only=True)
class ExportMetadata:
    """What an exported cost model's metadata.json says about it (export.export_model adds the
    format's fields: format_version, input, output, embedding_dim, px_per_m)."""
    patch_px: int
    patch_m: float
    method: str
    objective: str  # the encoder's training objective ("" for the cost baselines)
    training: dict  # the training configuration
    preference_order: str  # the ranking the costs follow ("" for RCA-like)
    preference_terrains: Optional[list] = None  # the majority terrain of each tier's clusters, when known
    utility_report: Optional[dict] = None  # fit-utility's report (utility exports only)
    streams: dict  # the IPT streams of the training data
    cost_normalisation: Optional[dict] = None  # the cost baselines' map of raw costs to [0, 1]
    held_out: Optional[dict] = None  # the cost baselines' held-out epoch choice and tier report
    clusters: Optional[dict] = None  # the feature clusters the ranking was of: runtime re-ranking (feature_clusters)
    novelty: Optional[dict] = None  # novelty scoring: k, threshold, calibration (novelty_of; the bank is in the model)

    OPTIONAL = ("utility_report", "cost_normalisation", "held_out", "clusters", "novelty")  # written only when set

    @classmethod
    def of_run(cls, info, method, preference_order, **fields):
        """For an encoder of a training run (`info` from train.load_model)."""
        return cls(patch_px=info["patch_px"], patch_m=info["patch_m"], method=method,
                   objective=info["config"]["objective"], training=info["config"], preference_order=preference_order,
                   streams=info["streams"], **fields)

    def to_dict(self):
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name not in self.OPTIONAL or getattr(self, f.name) is not None}


def feature_clusters(clusters):
    """The export metadata's `clusters` (a clusters.yaml dict): the centres in the visual feature space
    and each cluster's majority terrain where the training data had labels, so that the costmap nodelet
    can take a new preference order at runtime (~set_preference_order) without retraining."""
    names = [c.get("majority_terrain") for c in sorted(clusters["clusters"], key=lambda c: c["id"])]
    return {"centers": [[float(v) for v in row] for row in clusters["centers"]],
            "terrains": names if names and all(names) else None}


NOVELTY_QUANTILE = 0.99  # held-out known patches scored novel: 1 %, fixed before any novel terrain was seen
NOVELTY_K = 5            # the k-th nearest bank feature (k / bank size ~ 0.1 %, as Sun et al. for small banks)
NOVELTY_BANK = 4096      # training features the exported model carries (1 MB)


def novelty_of(model, train, held_out, calibration_paths, quantile=NOVELTY_QUANTILE, k=NOVELTY_K, bank_size=NOVELTY_BANK,
               max_held_out=20000, seed=0):
    """(bank [bank_size, D] of training features, the export metadata's `novelty`): `bank_size` training
    patches of the Dataset `train` drawn with `seed` (one random viewpoint each), and the threshold as the `quantile` of the k-th
    neighbour distances in that bank of up to `max_held_out` patches of the Dataset `held_out`
    (core.calibrate_novelty_threshold, the nodelet's code). Without held-out data (None), the training
    patches the bank does not hold: a bank-excluded but not held-out calibration, tighter, more false novelty.
    `calibration_paths`: the shards the calibration patches came from, as given (the metadata's `data`)."""
    import numpy as np

    import sterling._core as core

    from .train import encode

    rng = np.random.default_rng(seed)
    order = rng.permutation(len(train))
    same = held_out is None
    n_bank = min(bank_size, len(train) // 2 if same else len(train))  # small data: half bank, half calibration
    # One viewpoint per sample drawn at random, not the best one: the costmap sees terrain from every
    # distance of its view.
    bank = encode(model, train.random_patch(np.sort(order[:n_bank]), rng)).astype(np.float32)
    if same:  # the training patches the bank does not hold
        held = encode(model, train.random_patch(np.sort(order[n_bank:n_bank + max_held_out]), rng))
    else:
        held = encode(model, held_out.random_patch(np.sort(rng.permutation(len(held_out))[:max_held_out]), rng))
    if len(held) < 50 or len(bank) <= k:
        raise ValueError(f"novelty: {len(bank)} bank and {len(held)} held-out patches are too few to calibrate")
    th = core.calibrate_novelty_threshold(bank, k, held, quantile)
    log.info("novelty: %d training features, k = %d, threshold %.4f at the %.3f quantile of %d %s patches", len(bank),
             k, th, quantile, len(held), "training (not in the bank)" if same else "held-out")
    return bank, {"k": k, "threshold": float(th), "quantile": quantile, "bank_size": int(len(bank)),
                  "calibration_patches": int(len(held)), "held_out": not same,
                  "data": [os.path.abspath(p) for p in calibration_paths],
                  "score": "distance to the k-th nearest bank feature over the threshold (> 1: novel)"}


def verification_patches(data):
    """64 samples' best patches, drawn with seed 0: what an export is verified on."""
    import numpy as np

    rng = np.random.default_rng(0)
    return data.best_patch(np.sort(rng.permutation(len(data))[:64]))


def cluster(model_path, data_paths, out_dir, cfg=None):
    """`cluster`: k-means on the run's features of the training patches, k by silhouette, one PNG grid
    per cluster; writes out_dir/clusters.yaml and returns its dict."""
    from .cluster import run_cluster

    cfg = cfg or ClusterConfig()
    return run_cluster(model_path, data_paths, out_dir, **dataclasses.asdict(cfg))


def rank(clusters_path, out=None, order=None, order_terrains=None, port=0):
    """`rank`: the operator's ranking of the clusters, from `order` ("2>0=3>1"), from `order_terrains`
    (the simulated operator: each cluster by its majority terrain) or, with neither, from the page
    served on 127.0.0.1:`port`. Writes `out` (default: preferences.yaml next to clusters.yaml);
    returns (out, its data). An empty or blank order is a RankError, not a request for the page."""
    from .cluster import load_clusters
    from .rank import order_from_terrains, parse_order, save_preferences, serve

    clusters = load_clusters(clusters_path)
    out = out or os.path.join(os.path.dirname(clusters["path"]), "preferences.yaml")
    if order is not None:
        return out, save_preferences(out, clusters, parse_order(order, clusters["k"], "--order"), "cli")
    if order_terrains is not None:
        return out, save_preferences(out, clusters, order_from_terrains(clusters, order_terrains),
                                     f"simulated operator: {order_terrains}")
    return out, serve(clusters, out, port=port)


def fit_utility(model_path, clusters_path, prefs_path, data_paths, out, cfg=None, val_paths=None):
    """`fit-utility`: a cost head on the run's frozen features fitted to the ranking, checked on held-out
    costs; writes `out` and returns (report, table), or raises utility.TierSeparationError."""
    from .utility import run_fit_utility

    cfg = cfg or UtilityConfig()
    return run_fit_utility(model_path, clusters_path, prefs_path, data_paths, out, val_paths=val_paths,
                           **dataclasses.asdict(cfg))


def export(model_path, utility_path, data_paths, out, novelty_data=None):
    """`export`: the run's encoder and the fitted utility as one TorchScript file, verified against
    the eager model; returns the largest difference. With the clusters, a bank of training features
    goes in for novelty, its threshold calibrated on `novelty_data` (held-out shards; default the
    `data_paths` patches outside the bank, with a warning). Every
    input is checked before anything is written: a fault is one line naming the file."""
    from .data.dataset import Dataset
    from .export import check_utility, export_model
    from .io import InputError
    from .train import load_model

    model, info = load_model(model_path)
    head, udata = check_utility(utility_path, model, model_path)
    data = Dataset.load(data_paths)
    # Held-out shards are loaded (and so checked, a corrupt one refused by name) before the work;
    # the training shards given again are no held-out data.
    held_out = None
    if novelty_data and [os.path.abspath(p) for p in novelty_data] != [os.path.abspath(p) for p in data_paths]:
        held_out = Dataset.load(novelty_data)
    if data.patch_px != info["patch_px"]:
        raise InputError(model_path, f"trained on {info['patch_px']} px patches, but the --data shards have "
                                     f"{data.patch_px} px patches ({data.shards[0].path})")
    if os.path.isdir(out):
        raise InputError(out, "is a folder; --out is the model file to write")
    from .cluster import load_clusters

    clusters = None
    if isinstance(udata.get("clusters"), str) and os.path.exists(udata["clusters"]):
        clusters = feature_clusters(load_clusters(udata["clusters"]))
    else:
        log.warning("%s: its clusters file %s is gone: the export cannot be re-ranked at runtime", utility_path,
                    udata.get("clusters"))
    bank, novelty = None, None
    if clusters is not None:
        if not novelty_data:
            log.warning("export: no --novelty-data (held-out shards): novelty is calibrated on --data patches "
                        "outside the bank")
        try:
            bank, novelty = novelty_of(model, data, held_out, data_paths if held_out is None else novelty_data)
        except ValueError as e:  # too little data: the export stands, without novelty scoring
            log.warning("export: %s; the model scores no novelty", e)
    meta = ExportMetadata.of_run(info, info["config"]["method"], udata["order"],
                                 preference_terrains=udata.get("tiers_majority_terrain"),
                                 utility_report=udata.get("report", {}), clusters=clusters, novelty=novelty)
    return export_model(model.visual, head, out, meta.to_dict(), verification_patches(data), novelty_bank=bank)


def export_tiers(model_path, clusters_path, prefs_path, data_paths, out):
    """The benchmark's ablation `sterling-tiers`: the run's encoder, and as cost the operator's tier of
    the nearest cluster centre, linear in the tier (i / (n - 1), like the ground truth and the
    supervised baseline) instead of the fitted utility's. Separates what the features know from what
    the utility's cost shape does. Returns the export's largest difference to the eager model."""
    import numpy as np
    import torch

    import sterling._core as core

    from .cluster import load_clusters
    from .data.dataset import Dataset
    from .export import export_model
    from .models import TierHead
    from .rank import load_preferences
    from .train import load_model

    model, info = load_model(model_path)
    clusters = load_clusters(clusters_path)
    prefs = load_preferences(prefs_path, clusters["k"])
    # The cluster costs of this order as the costmap nodelet's runtime re-ranking computes them.
    order = core.PreferenceOrder(prefs["order"], np.asarray(clusters["centers"], np.float32))
    cost = np.asarray(order.cluster_costs, np.float32)
    head = TierHead(torch.tensor(clusters["centers"], dtype=torch.float32), torch.from_numpy(cost))
    data = Dataset.load(data_paths)
    meta = ExportMetadata.of_run(info, "sterling-tiers", prefs["order"], clusters=feature_clusters(clusters))
    return export_model(model.visual, head, out, meta.to_dict(), verification_patches(data))


def train_cost(data_paths, out, method, order, cfg, val_paths=None):
    """`train-cost`: a cost-model baseline (`supervised` on ground-truth labels with costs linear in
    the terrain ranking `order`, or `rca` from IMU roughness) trained end to end with `cfg`
    (train.TrainConfig) and exported; returns the export's largest difference to the eager model."""
    from .baselines import fit_cost_baseline, terrain_tiers
    from .export import export_model

    if method in ("supervised", "ganav"):
        terrain_tiers(order)  # a malformed --order-terrains is refused before the data is read
    # GA-Nav-like is the fully-supervised model trained on another domain's labels (README): the same fit.
    fit = fit_cost_baseline(data_paths, "supervised" if method == "ganav" else method, order, cfg, val_paths=val_paths)
    meta = ExportMetadata(patch_px=fit.data.patch_px, patch_m=fit.data.patch_m, method=method, objective="",
                          training=dataclasses.asdict(cfg), preference_order=order if method in ("supervised", "ganav") else "",
                          streams=fit.data.streams, cost_normalisation=fit.normalisation, held_out=fit.held_out)
    return export_model(fit.visual, fit.head, out, meta.to_dict(), fit.samples)
