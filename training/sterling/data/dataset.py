"""Dataset shards (written by `extract`) loaded for training and evaluation.

Shards are memory-mapped: a sample's patches are read only when a batch needs them. IPT spectra
are normalised per bin and channel with min-max statistics of the training set (the authors'
choice), computed once and stored with every model.
"""
import glob
import json
import os

import numpy as np


class ShardError(ValueError):
    pass


class Shard:
    def __init__(self, path):
        self.path = path
        meta_path = os.path.join(path, "meta.json")
        if not os.path.isfile(meta_path):
            raise ShardError(f"{path}: not a dataset shard (no meta.json)")
        with open(meta_path) as f:
            self.meta = json.load(f)
        self.arrays = {}
        for name in os.listdir(path):
            if name.endswith(".npy"):
                self.arrays[name[:-4]] = np.load(os.path.join(path, name), mmap_mode="r")
        for key in ("patches", "patch_offsets", "label", "stamp"):
            if key not in self.arrays:
                raise ShardError(f"{path}: {key}.npy is missing")

    def __len__(self):
        return int(self.meta["samples"])

    @property
    def streams(self):
        return list(self.meta["streams"])


class Dataset:
    """The samples of several shards, concatenated (shards of one robot with the same streams)."""

    def __init__(self, shards):
        if not shards:
            raise ShardError("no dataset shards given")
        self.shards = shards
        streams = shards[0].streams
        for s in shards[1:]:
            if s.streams != streams:
                raise ShardError(f"{s.path}: streams {s.streams} differ from {shards[0].path}'s {streams}")
        self.streams = streams
        self.patch_px = int(shards[0].meta["patch_px"])
        self.patch_m = float(shards[0].meta["patch_m"])
        names = [s.meta.get("terrain_names") for s in shards if s.meta.get("terrain_names")]
        self.terrain_names = names[0] if names else None
        # Global sample index -> (shard, local index), and every sample's patch range.
        self.sizes = np.array([len(s) for s in shards])
        self.starts = np.concatenate([[0], np.cumsum(self.sizes)])
        self.label = np.concatenate([np.asarray(s.arrays["label"]) for s in shards]).astype(np.int64)
        self.overlay = np.concatenate([np.asarray(s.arrays.get("overlay", np.zeros(len(s), bool))) for s in shards])
        self.speed = np.concatenate([np.asarray(s.arrays.get("speed", np.zeros(len(s), np.float32))) for s in shards])
        self.n_patches = np.concatenate([np.diff(np.asarray(s.arrays["patch_offsets"])) for s in shards])
        self.psd = {k: np.concatenate([np.asarray(s.arrays[f"psd_{k}"]) for s in shards]).astype(np.float32)
                    for k in streams}

    @classmethod
    def load(cls, paths):
        """From shard folders, or folders containing shards (searched recursively)."""
        found = []
        for p in paths:
            if os.path.isfile(os.path.join(p, "meta.json")):
                found.append(p)
            elif os.path.isdir(p):
                found += sorted(glob.glob(os.path.join(p, "**", "*.shard"), recursive=True))
            else:
                raise ShardError(f"{p}: no such shard or folder")
        if not found:
            raise ShardError(f"no *.shard folders under {', '.join(paths)} (run `python3 -m sterling extract` first)")
        return cls([Shard(p) for p in found])

    def __len__(self):
        return int(self.starts[-1])

    def locate(self, i):
        s = int(np.searchsorted(self.starts, i, side="right") - 1)
        return self.shards[s], int(i - self.starts[s])

    def patches(self, i):
        shard, j = self.locate(i)
        off = shard.arrays["patch_offsets"]
        return shard.arrays["patches"][off[j]:off[j + 1]]

    def two_patches(self, indices, rng):
        """(2, B, px, px, 3) uint8: two distinct viewpoints of each sample, drawn at random."""
        out = np.empty((2, len(indices), self.patch_px, self.patch_px, 3), np.uint8)
        for b, i in enumerate(indices):
            p = self.patches(int(i))
            a, c = rng.choice(len(p), size=2, replace=False)
            out[0, b], out[1, b] = p[a], p[c]
        return out

    def first_patch(self, indices):
        """(B, px, px, 3): the newest viewpoint of each sample."""
        return np.stack([self.patches(int(i))[0] for i in indices]) if len(indices) else \
            np.zeros((0, self.patch_px, self.patch_px, 3), np.uint8)

    def best_patch(self, indices):
        """(B, px, px, 3): the most complete viewpoint of each sample (most seen pixels; the newest
        on ties). The newest one is often cut by the camera's field of view; the runtime costmap
        evaluates cells that are mostly seen, so evaluation and clustering use this one."""
        out = np.zeros((len(indices), self.patch_px, self.patch_px, 3), np.uint8)
        for b, i in enumerate(indices):
            p = np.asarray(self.patches(int(i)))
            out[b] = p[int(np.argmax(p.any(axis=3).sum(axis=(1, 2))))]
        return out

    def ipt_stats(self, indices=None):
        """Per stream (min, max) over bins and channels: the min-max normalisation statistics."""
        idx = slice(None) if indices is None else indices
        return {k: (self.psd[k][idx].min(axis=0), self.psd[k][idx].max(axis=0)) for k in self.streams}


def normalise_ipt(psd, stats, log=False):
    """Min-max per bin and channel with the training set's statistics (the authors' code), flattened
    and concatenated over streams: float32 (B, D). `log=True` compresses the PSD with log10 first
    (an option: PSDs span decades; neither the paper nor the code does it)."""
    parts = []
    for k, (lo, hi) in stats.items():
        x, l, h = np.asarray(psd[k], np.float32), np.asarray(lo, np.float32), np.asarray(hi, np.float32)
        if log:
            x, l, h = np.log10(x + 1e-10), np.log10(l + 1e-10), np.log10(h + 1e-10)
        parts.append(((x - l) / np.maximum(h - l, 1e-12)).reshape(len(x), -1))
    return np.concatenate(parts, axis=1).astype(np.float32)
