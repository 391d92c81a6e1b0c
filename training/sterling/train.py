"""`train`: STERLING (and the self-supervised baselines) on dataset shards.

One run folder holds: config.yaml, checkpoint.pt (after every epoch; `--resume` continues from it),
model.pt (the final weights and everything needed to use them), losses.csv and losses.png, and
train.log. CPU by default here; CUDA when present. Deterministic on CPU for a seed.
"""
import csv
import dataclasses
import logging
import math
import os
import time

import numpy as np
import torch
import yaml

from .augment import augment, photometric
from .config import dataclass_from_dict
from .data.dataset import Dataset, normalise_ipt
from .distributed import Ranks
from .io import InputError, atomic_path, atomic_write_text, check_output_file, read_torch
from .losses import sterling_loss
from .models import Decoder, IptEncoder, Projector, VisualEncoder, conv_mflops, count_parameters
from .ser import ser_ipt_embedding, ser_pseudo_labels, soft_triplet_loss
from .threads import set_torch_threads

log = logging.getLogger("sterling.train")

METHODS = ("sterling", "rae", "ser", "random")
OBJECTIVES = ("vi+mm", "vi", "mm")


@dataclasses.dataclass
class TrainConfig:
    method: str = "sterling"  # sterling | rae | ser | random
    objective: str = "vi+mm"  # STERLING's objective: vi+mm | vi | mm
    loss_weights: str = "paper"  # paper: L_VI + L_MM (Eq. 1); code: 0.5 L_VI + 0.5 L_MM
    epochs: int = 50
    batch_size: int = 128
    lr: float = 3e-4
    weight_decay: float = 5e-5
    optimizer: str = "adam"  # adam (paper) | adamw (authors' code)
    seed: int = 0
    augment: bool = True
    # Lighting augmentation of each view (neither paper nor code; 0 = off): log-exposure and
    # per-channel white-balance standard deviations (augment.photometric).
    photometric_exposure: float = 0.0
    photometric_white_balance: float = 0.0
    ipt_log: bool = False  # log-compress PSDs before min-max (not in the paper or the code)
    activation: str = "relu"  # relu (paper's table) | mish (authors' code)
    threads: int = 0  # torch intra-op threads, 0 = all cores
    device: str = "auto"  # auto | cpu | cuda
    rae_beta: float = 1e-3  # RAE: weight of the latent L2 penalty
    ser_clusters: int = 0  # SE-R: IPT pseudo-label clusters, 0 = by silhouette over 2..12
    ser_embedding: str = "learned"  # SE-R: cluster a learned IPT embedding (Zurn et al.) | raw (the normalised spectra)

    def validate(self):
        if self.method not in METHODS:
            raise ValueError(f"train.method must be one of {METHODS}, got {self.method!r}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"train.objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.loss_weights not in ("paper", "code"):
            raise ValueError("train.loss_weights must be paper or code")
        if self.optimizer not in ("adam", "adamw"):
            raise ValueError("train.optimizer must be adam or adamw")
        if self.epochs < 0 or self.batch_size < 4:
            raise ValueError("train.epochs must be >= 0 and train.batch_size >= 4")
        if not (self.lr > 0):
            raise ValueError("train.lr must be > 0")
        for key in ("weight_decay", "rae_beta", "threads", "ser_clusters"):
            if getattr(self, key) < 0:
                raise ValueError(f"train.{key} must be >= 0, got {getattr(self, key)!r}")
        if self.activation not in ("relu", "mish"):
            raise ValueError(f"train.activation must be relu or mish, got {self.activation!r}")
        if self.device not in ("auto", "cpu", "cuda") and not self.device.startswith("cuda:"):
            raise ValueError(f"train.device must be auto, cpu, cuda or cuda:N, got {self.device!r}")
        for key in ("photometric_exposure", "photometric_white_balance"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 <= v <= 1.0):
                raise ValueError(f"train.{key} must be in [0, 1], got {v!r}")
        if self.ser_embedding not in ("learned", "raw"):
            raise ValueError("train.ser_embedding must be learned or raw")

    @classmethod
    def from_dict(cls, d):
        cfg = dataclass_from_dict(cls, d, "train")
        cfg.validate()
        return cfg

    @property
    def name(self):
        return f"sterling_{self.objective}" if self.method == "sterling" else self.method


def pick_device(name):
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def to_tensor(patches_uint8, device):
    """(B, h, w, 3) uint8 RGB -> (B, 3, h, w) float in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(patches_uint8)).to(device).permute(0, 3, 1, 2).float().div_(255.0)


class Model(torch.nn.Module):
    """Everything a method trains, plus what is needed to use it (IPT statistics)."""

    def __init__(self, cfg, patch_px, ipt_dims):
        super().__init__()
        self.visual = VisualEncoder(patch_px, activation=cfg.activation)
        self.ipt = IptEncoder(ipt_dims) if cfg.method == "sterling" and "mm" in cfg.objective else None
        self.projector = Projector() if cfg.method == "sterling" else None
        self.decoder = Decoder(patch_px=patch_px) if cfg.method == "rae" else None

    def forward(self, v1, v2, ipt):
        """STERLING's projected embeddings of two views and the IPT (zi None without the mm term); a
        forward of its own so that DistributedDataParallel sees every parameter used in a step."""
        z1, z2 = self.projector(self.visual(v1)), self.projector(self.visual(v2))
        return z1, z2, (self.projector(self.ipt(ipt)) if self.ipt is not None else None)


def train(dataset_paths, run_dir, cfg: TrainConfig, resume=False, val_paths=None, progress=True):
    """Trains `cfg.method` on the shards; under `torchrun` every rank runs this on its share of the
    shards (sterling.distributed) and rank 0 writes the run folder. Returns model.pt's path."""
    cfg.validate()
    ranks = Ranks()
    if ranks.distributed and cfg.method != "sterling":
        raise ValueError(f"train: --method {cfg.method} does not run under torchrun (only sterling does; SE-R-like's "
                         "pseudo-labels need all the data in one process); run it as one process")
    if ranks.distributed and cfg.batch_size % ranks.world:
        raise ValueError(f"train: batch_size {cfg.batch_size} is not divisible by the {ranks.world} ranks")
    device = ranks.start(pick_device(cfg.device))
    try:
        return _train(dataset_paths, run_dir, cfg, resume, val_paths, progress, ranks, device)
    finally:
        ranks.stop()


def check_run_folder(run_dir, resume):
    """InputError, before any work, when --out cannot hold this run: a file, or a folder holding an
    earlier run that this one would replace (its model.pt or checkpoint.pt; a fresh run there would
    sit beside them until it overwrote them, and an interrupted one would have destroyed them)."""
    if os.path.exists(run_dir) and not os.path.isdir(run_dir):
        raise InputError(run_dir, "is a file; --out is the run folder to write")
    earlier = [f for f in ("model.pt", "checkpoint.pt") if os.path.exists(os.path.join(run_dir, f))]
    if not resume and earlier:
        raise InputError(run_dir, f"holds an earlier run ({', '.join(earlier)}): --resume continues it from its "
                                  "checkpoint; for a new run give another --out, or remove that folder first")
    if resume and earlier == ["model.pt"]:
        raise InputError(run_dir, "holds a finished run's model.pt and no checkpoint.pt to resume from; "
                                  "for a new run give another --out, or remove that folder first")
    check_output_file(os.path.join(run_dir, "config.yaml"))  # the folder (or the nearest parent) is writable


def _train(dataset_paths, run_dir, cfg, resume, val_paths, progress, ranks, device):
    if cfg.threads > 0 or device.type == "cpu":  # Debian's torch starts with 1 thread
        set_torch_threads(cfg.threads, ranks.world)
    torch.use_deterministic_algorithms(True, warn_only=True)
    check_run_folder(run_dir, resume)
    data = Dataset.load(ranks.share(dataset_paths))
    val = Dataset.load(val_paths) if val_paths and ranks.main else None
    if ranks.main:
        os.makedirs(run_dir, exist_ok=True)  # after the inputs are known good: a refused run leaves nothing
    stats = ranks.reduce_stats(data.ipt_stats())
    ipt_all = normalise_ipt(data.psd, stats, cfg.ipt_log)
    ipt_dims = {k: int(np.prod(data.psd[k].shape[1:])) for k in data.streams}
    torch.manual_seed(cfg.seed)
    model = Model(cfg, data.patch_px, ipt_dims).to(device)
    n_vis = count_parameters(model.visual)
    mflops = conv_mflops(model.visual, data.patch_px)
    log.info("%s on %d samples (%d patches) from %d shards%s; visual encoder %d parameters, %.1f MFLOPs per %dx%d patch%s",
             cfg.name, len(data), int(data.n_patches.sum()), len(data.shards),
             f" (rank {ranks.rank} of {ranks.world}, {ranks.backend})" if ranks.distributed else "", n_vis, mflops,
             data.patch_px, data.patch_px, f"; IPT encoder {count_parameters(model.ipt)} parameters" if model.ipt is not None else "")
    extra = {}
    if cfg.method == "ser":
        feats = ser_ipt_embedding(data, ipt_all, ipt_dims, cfg, device) if cfg.ser_embedding == "learned" else ipt_all
        labels, k = ser_pseudo_labels(feats, cfg.ser_clusters, cfg.seed)
        extra["ser_clusters"] = int(k)
        pseudo = torch.from_numpy(labels.astype(np.int64))
        log.info("SE-R pseudo-labels: %d clusters of the %s", k,
                 "learned IPT embedding" if cfg.ser_embedding == "learned" else "normalised IPT spectra")
    params = [p for p in model.parameters()]
    opt_cls = torch.optim.Adam if cfg.optimizer == "adam" else torch.optim.AdamW
    optimizer = opt_cls(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    ckpt_path = os.path.join(run_dir, "checkpoint.pt")
    start_epoch, history = 0, []
    if resume and os.path.exists(ckpt_path):
        ck = read_torch(ckpt_path, map_location=device)
        if not isinstance(ck, dict) or not {"config", "model", "optimizer", "epoch", "history"} <= set(ck):
            raise InputError(ckpt_path, "not a training checkpoint (expected config, model, optimizer, epoch, history)")
        # Options added since a checkpoint was written take their defaults (which keep the old behaviour).
        if {**dataclasses.asdict(TrainConfig()), **ck["config"]} != dataclasses.asdict(cfg):
            raise ValueError(f"{ckpt_path}: the checkpoint was trained with another configuration; "
                             "use a new run folder or the same options")
        try:
            model.load_state_dict(ck["model"])
            optimizer.load_state_dict(ck["optimizer"])
        except (RuntimeError, KeyError, ValueError) as exc:  # other shapes (patch size, IPT streams)
            raise InputError(ckpt_path, f"does not fit this run's model (other data?): {exc}") from None
        start_epoch, history = ck["epoch"], ck["history"]
        log.info("resumed %s after epoch %d", ckpt_path, start_epoch)
    if ranks.main:
        atomic_write_text(os.path.join(run_dir, "config.yaml"), yaml.safe_dump(
            {"train": dataclasses.asdict(cfg), "data": [os.path.abspath(p) for p in dataset_paths],
             "val": [os.path.abspath(p) for p in (val_paths or [])], "world_size": ranks.world}, sort_keys=False))
    net = ranks.wrap(model, device)  # the model itself in one process

    n = len(data)
    batch = cfg.batch_size // ranks.world  # each rank's part of the global batch
    # An epoch is all the samples once, in global batches, as one process would take them.
    steps = max(1, ranks.sum_int(n) // cfg.batch_size) if cfg.method != "random" else 0
    for epoch in range(start_epoch, cfg.epochs if cfg.method != "random" else 0):
        t0 = time.time()
        model.train()
        # Every random stream is seeded by (seed, epoch), so a resumed run continues exactly as an
        # uninterrupted one (batches, patch draws, augmentations, dropout).
        # Under torchrun each rank draws its own (rank 0 as one process would).
        rng = np.random.default_rng([cfg.seed, epoch] + ([ranks.rank] if ranks.rank else []))
        gen = torch.Generator(device=device).manual_seed(cfg.seed * 1000 + epoch + 1_000_003 * ranks.rank)
        torch.manual_seed(cfg.seed * 7919 + epoch + 1_000_003 * ranks.rank)
        order = rng.permutation(n)  # one process: steps * batch <= n; a rank short of its share repeats
        while len(order) < steps * batch:
            order = np.concatenate([order, rng.permutation(n)])
        sums = {}
        bar = _bar(steps, f"epoch {epoch + 1}/{cfg.epochs}") if progress and ranks.main else None
        for s in range(steps):
            idx = order[s * batch:(s + 1) * batch]
            pair = data.two_patches(idx, rng)
            v1, v2 = to_tensor(pair[0], device), to_tensor(pair[1], device)
            if cfg.augment:
                v1, v2 = augment(v1, gen), augment(v2, gen)
            if cfg.photometric_exposure > 0 or cfg.photometric_white_balance > 0:
                v1 = photometric(v1, gen, cfg.photometric_exposure, cfg.photometric_white_balance)
                v2 = photometric(v2, gen, cfg.photometric_exposure, cfg.photometric_white_balance)
            if cfg.method == "sterling":
                z1, z2, zi = net(v1, v2, torch.from_numpy(ipt_all[idx]).to(device))
                # On the global batch: VICReg's variance and covariance over batch_size samples, as one process.
                loss, parts = sterling_loss(ranks.gather(z1), ranks.gather(z2), ranks.gather(zi), cfg.objective,
                                            cfg.loss_weights)
            elif cfg.method == "rae":
                code = model.visual.fc(torch.flatten(model.visual.features(v1), 1))
                rec = model.decoder(code)
                l_rec = torch.nn.functional.mse_loss(rec, v1)
                loss = l_rec + cfg.rae_beta * code.pow(2).sum(1).mean()
                parts = {"reconstruction": l_rec.detach()}
            else:  # ser
                z = torch.cat([model.visual(v1), model.visual(v2)])
                lab = torch.cat([pseudo[idx], pseudo[idx]]).to(device)
                loss = soft_triplet_loss(z, lab, gen)
                parts = {}
            if not torch.isfinite(loss):  # diverged: a NaN model written as if trained would mislead every later step
                raise ValueError(f"train: the loss is {float(loss)} at epoch {epoch + 1}, step {s + 1} (diverged; "
                                 f"try a lower --lr than {cfg.lr}); nothing written to {os.path.join(run_dir, 'model.pt')}")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            sums["loss"] = sums.get("loss", 0.0) + float(loss)
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + float(v)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(loss=f"{sums['loss'] / (s + 1):.3f}")
        if bar is not None:
            bar.close()
        row = {"epoch": epoch + 1, **{k: v / steps for k, v in sums.items()}, "seconds": time.time() - t0}
        if val is not None and cfg.method == "sterling":
            row["val_loss"] = validation_loss(model, val, stats, cfg, device)
        history.append(row)
        if not ranks.main:
            continue
        log.info("epoch %d/%d: %s", epoch + 1, cfg.epochs, ", ".join(f"{k} {v:.4g}" for k, v in row.items() if k != "epoch"))
        with atomic_path(ckpt_path) as tmp:
            torch.save({"config": dataclasses.asdict(cfg), "model": model.state_dict(), "optimizer": optimizer.state_dict(),
                        "epoch": epoch + 1, "history": history}, tmp)
        write_curves(run_dir, history)
    result = {"config": dataclasses.asdict(cfg), "patch_px": data.patch_px, "patch_m": data.patch_m,
              "streams": data.streams, "ipt_dims": ipt_dims, "ipt_stats": {k: (lo.tolist(), hi.tolist()) for k, (lo, hi) in stats.items()},
              "terrain_names": data.terrain_names, "visual_parameters": n_vis, "visual_mflops": mflops,
              "model": model.state_dict(), "history": history, **extra}
    if ranks.main:
        with atomic_path(os.path.join(run_dir, "model.pt")) as tmp:
            torch.save(result, tmp)
        write_curves(run_dir, history)
    return os.path.join(run_dir, "model.pt")


@torch.no_grad()
def validation_loss(model, val, stats, cfg, device, max_samples=1024):
    model.eval()
    rng = np.random.default_rng(12345)
    idx = rng.permutation(len(val))[:max_samples]
    ipt = normalise_ipt({k: v[idx] for k, v in val.psd.items()}, stats, cfg.ipt_log)
    pair = val.two_patches(idx, rng)
    z1 = model.projector(model.visual(to_tensor(pair[0], device)))
    z2 = model.projector(model.visual(to_tensor(pair[1], device)))
    zi = model.projector(model.ipt(torch.from_numpy(ipt).to(device))) if model.ipt is not None else None
    loss, _ = sterling_loss(z1, z2, zi, cfg.objective, cfg.loss_weights)
    return float(loss)


def write_curves(run_dir, history):
    if not history:
        return
    keys = list(dict.fromkeys(k for row in history for k in row))
    with atomic_path(os.path.join(run_dir, "losses.csv")) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(history)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ep = [r["epoch"] for r in history]
    for k in keys:
        if k in ("epoch", "seconds"):
            continue
        ax.plot(ep, [r.get(k, math.nan) for r in history], label=k)
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss")
    ax.set_yscale("log")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(os.path.join(run_dir, "losses.png")) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def _bar(total, desc):
    from .progress import progress_bar

    return progress_bar(total, desc, unit="step", leave=False)


MODEL_KEYS = ("config", "model", "patch_px", "patch_m", "streams", "ipt_dims", "ipt_stats")


def load_model(path, device="cpu"):
    """(Model, info dict) from a run's model.pt. A file that is not one (missing, not a torch file,
    truncated, another kind of file, weights of another shape) is an InputError naming it."""
    from .io import InputError, read_torch

    info = read_torch(path, map_location=device)
    if not isinstance(info, dict):
        what = ("a TorchScript module: an `export` output" if isinstance(info, torch.jit.ScriptModule)
                else f"a {type(info).__name__}")
        raise InputError(path, f"not a run's model.pt ({what}; expected what `train` writes)")
    if "head" in info:
        raise InputError(path, "a fit-utility output, not a run's model.pt (`train` writes model.pt)")
    if "optimizer" in info and "epoch" in info and "patch_px" not in info:
        raise InputError(path, "a training checkpoint, not a run's model.pt (written when `train` finishes)")
    missing = [k for k in MODEL_KEYS if k not in info]
    if missing:
        raise InputError(path, f"not a run's model.pt (no {', '.join(missing)} key{'s' if len(missing) > 1 else ''})")
    try:
        cfg = TrainConfig.from_dict(info["config"])
        px = info["patch_px"]
        if isinstance(px, bool) or not isinstance(px, int) or px < 16 or px % 16:
            raise ValueError(f"patch_px must be a positive multiple of 16, got {px!r}")
        ipt_dims = {str(k): int(v) for k, v in dict(info["ipt_dims"]).items()}
        model = Model(cfg, px, ipt_dims)
    except (TypeError, ValueError, KeyError) as exc:
        raise InputError(path, f"not a usable run's model.pt: {exc}") from None
    state = info["model"]
    if not isinstance(state, dict):
        raise InputError(path, f"not a run's model.pt (its weights are a {type(state).__name__})")
    expected = model.state_dict()

    def names(keys):
        return ", ".join(keys[:4]) + (f" and {len(keys) - 4} more" if len(keys) > 4 else "")

    problems = []
    absent = [k for k in expected if k not in state]
    extra = [k for k in state if k not in expected]
    shape = {k: tuple(getattr(v, "shape", ("not a tensor",))) for k, v in state.items()}
    wrong = [f"{k} {shape[k]} instead of {tuple(v.shape)}" for k, v in expected.items()
             if k in state and shape[k] != tuple(v.shape)]
    if absent:
        problems.append(f"missing {names(absent)}")
    if extra:
        problems.append(f"unexpected {names(extra)}")
    if wrong:
        problems.append(f"shapes {names(wrong)}")
    if problems:
        raise InputError(path, f"the weights do not fit a {cfg.name} model of {px} px patches: {'; '.join(problems)}")
    try:
        model.load_state_dict(state)
        info["stats"] = {k: (np.array(lo, np.float32), np.array(hi, np.float32))
                         for k, (lo, hi) in info["ipt_stats"].items()}
    except (RuntimeError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(path, f"not a usable run's model.pt: {exc}") from None
    model.eval()
    return model, info


@torch.no_grad()
def encode(model, patches_uint8, batch=512, device="cpu"):
    model.eval()
    out = []
    for i in range(0, len(patches_uint8), batch):
        out.append(model.visual(to_tensor(patches_uint8[i:i + batch], device)).cpu().numpy())
    return np.concatenate(out) if out else np.zeros((0, 64), np.float32)
