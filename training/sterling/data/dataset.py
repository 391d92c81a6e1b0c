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
    """A shard (or a set of shards) cannot be used: the message names the shard and the fault, on one line."""


def _text(exc):
    return " ".join(str(exc).split()) or type(exc).__name__


class Shard:
    """One shard folder, checked when opened: every array `extract` writes has the shape its meta.json
    implies, so a truncated, foreign or damaged shard is an error naming it rather than a crash later."""

    def __init__(self, path):
        self.path = path
        meta_path = os.path.join(path, "meta.json")
        if not os.path.isdir(path):
            raise ShardError(f"{path}: not a dataset shard (not a folder)")
        if not os.path.isfile(meta_path):
            raise ShardError(f"{path}: not a dataset shard (no meta.json)")
        try:
            with open(meta_path, encoding="utf-8") as f:
                self.meta = json.load(f)
        except (ValueError, UnicodeDecodeError) as exc:
            raise ShardError(f"{path}: meta.json: not valid JSON ({_text(exc)})") from None
        except OSError as exc:
            raise ShardError(f"{path}: meta.json: cannot be read ({exc.strerror})") from None
        if not isinstance(self.meta, dict):
            raise ShardError(f"{path}: meta.json: expected a JSON object, got {type(self.meta).__name__}")
        self._check_meta()
        self.arrays = {}
        try:
            names = sorted(os.listdir(path))
        except OSError as exc:
            raise ShardError(f"{path}: cannot be listed ({exc.strerror})") from None
        for name in names:
            if name.endswith(".npy"):
                try:
                    self.arrays[name[:-4]] = np.load(os.path.join(path, name), mmap_mode="r")
                except (OSError, ValueError, EOFError) as exc:
                    raise ShardError(f"{path}: {name}: truncated or not a .npy file ({_text(exc)})") from None
        self._check_arrays()

    def _check_meta(self):
        m = self.meta
        for key, types in (("samples", int), ("patch_px", int), ("patch_m", (int, float)), ("streams", dict)):
            if key not in m:
                raise ShardError(f"{self.path}: meta.json: {key} is missing")
            if isinstance(m[key], bool) or not isinstance(m[key], types):
                raise ShardError(f"{self.path}: meta.json: {key} is {m[key]!r}, the wrong type")
        if m["samples"] < 0 or m["patch_px"] <= 0 or not m["patch_m"] > 0:
            raise ShardError(f"{self.path}: meta.json: samples {m['samples']}, patch_px {m['patch_px']}, "
                             f"patch_m {m['patch_m']}: expected samples >= 0, patch_px and patch_m > 0")
        names = m.get("terrain_names")
        if names is not None and not (isinstance(names, list) and all(isinstance(t, str) for t in names)):
            raise ShardError(f"{self.path}: meta.json: terrain_names must be a list of names")

    def _check_arrays(self):
        n, px = int(self.meta["samples"]), int(self.meta["patch_px"])
        required = ["patches", "patch_offsets", "label", "stamp"] + [f"psd_{s}" for s in self.meta["streams"]]
        for key in required:
            if key not in self.arrays:
                raise ShardError(f"{self.path}: {key}.npy is missing")
        a = self.arrays

        def bad(key, problem):
            return ShardError(f"{self.path}: {key}.npy: {problem}")

        p = a["patches"]
        if p.ndim != 4 or p.shape[1:] != (px, px, 3):
            raise bad("patches", f"shape {p.shape}, expected (P, {px}, {px}, 3) uint8")
        if p.dtype != np.uint8:
            raise bad("patches", f"dtype {p.dtype}, expected uint8")
        for key in ("label", "stamp", "overlay", "speed"):
            if key in a and a[key].shape != (n,):
                raise bad(key, f"shape {a[key].shape}, expected ({n},) for {n} samples")
        if not np.issubdtype(a["label"].dtype, np.integer):
            raise bad("label", f"dtype {a['label'].dtype}, expected integers")
        off = a["patch_offsets"]
        if off.shape != (n + 1,) or not np.issubdtype(off.dtype, np.integer):
            raise bad("patch_offsets", f"shape {off.shape} dtype {off.dtype}, expected ({n + 1},) integers")
        off = np.asarray(off)
        if n and (off[0] != 0 or off[-1] != len(p) or (np.diff(off) < 1).any()):
            raise bad("patch_offsets", f"must rise from 0 to {len(p)} (the number of patches) by at least 1 "
                                       f"per sample, got {off[0]}..{off[-1]}")
        for s, info in self.meta["streams"].items():
            x = a[f"psd_{s}"]
            dims = (info.get("bins"), info.get("channels")) if isinstance(info, dict) else (None, None)
            want = (n, *dims) if None not in dims else None
            if x.ndim != 3 or x.shape[0] != n or (want and x.shape != want):
                raise bad(f"psd_{s}", f"shape {x.shape}, expected {want or f'({n}, bins, channels)'}")
            if not np.issubdtype(x.dtype, np.floating):
                raise bad(f"psd_{s}", f"dtype {x.dtype}, expected floats")
            # A NaN spectrum would train to a NaN loss and a NaN model without a word (the shards
            # are small next to the patches: checked whole).
            finite = np.isfinite(x).all(axis=(1, 2))  # x is (n, bins, channels), n may be 0
            if not finite.all():
                raise bad(f"psd_{s}", f"{int((~finite).sum())} samples with NaN or infinite values "
                                      f"(the first: sample {int(np.argmin(finite))})")
        if "speed" in a and np.issubdtype(a["speed"].dtype, np.floating) and not np.isfinite(a["speed"]).all():
            raise bad("speed", f"{int((~np.isfinite(a['speed'])).sum())} NaN or infinite values")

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
        first = shards[0]
        streams = first.streams
        for s in shards[1:]:
            if s.streams != streams:
                raise ShardError(f"{s.path}: streams {s.streams} differ from {first.path}'s {streams}")
            if s.meta["patch_px"] != first.meta["patch_px"]:
                raise ShardError(f"{s.path}: {s.meta['patch_px']} px patches, but {first.path} has "
                                 f"{first.meta['patch_px']} px: shards of different robot configurations")
            for k in streams:
                a, b = s.arrays[f"psd_{k}"].shape[1:], first.arrays[f"psd_{k}"].shape[1:]
                if a != b:
                    raise ShardError(f"{s.path}: psd_{k}.npy holds {a} per sample, {first.path} {b}: "
                                     "shards of different robots or extraction settings")
        if not sum(len(s) for s in shards):
            raise ShardError(f"no samples in {', '.join(s.path for s in shards)} (bags too short to sample?)")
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
            if os.path.isfile(os.path.join(p, "meta.json")) or (os.path.isdir(p) and p.rstrip(os.sep).endswith(".shard")):
                found.append(p)
            elif os.path.isdir(p):
                found += sorted(glob.glob(os.path.join(p, "**", "*.shard"), recursive=True))
            elif os.path.exists(p):
                raise ShardError(f"{p}: not a shard folder (a file; shards are the *.shard folders `extract` writes)")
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

    def random_patch(self, indices, rng):
        """(B, px, px, 3): one viewpoint of each sample drawn at random (the views at every distance
        the runtime costmap sees terrain from, not only the best one)."""
        out = np.zeros((len(indices), self.patch_px, self.patch_px, 3), np.uint8)
        for b, i in enumerate(indices):
            p = self.patches(int(i))
            out[b] = p[int(rng.integers(len(p)))]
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
