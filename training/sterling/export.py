"""`export`: one TorchScript file for the costmap nodelet.

Contract: `forward(x)` takes uint8 RGB patches [B, 3, H, W] (H = W = patch_px) and returns the
terrain cost [B] in [0, 1]; `embed(x)` returns the L2-normalised visual features [B, 64]. The
archive's extra file `metadata.json` carries patch_px, patch_m, px_per_m, the preference order,
the training configuration and the format version. The export is verified: the file is loaded back
and must match the eager model on sample patches.
"""
import json
import logging
import os

import numpy as np
import torch

from .io import atomic_path

log = logging.getLogger("sterling.export")

FORMAT_VERSION = 1
METADATA = "metadata.json"


class CostModel(torch.nn.Module):
    def __init__(self, visual, head):
        super().__init__()
        self.visual = visual
        self.head = head

    def _prep(self, x):
        # channels_last: about 1.5x faster on this CPU for the small channel counts (measured in
        # bench/runtime_bench.py); the frozen model still loads in Debian's libtorch.
        return x.float().div(255.0).contiguous(memory_format=torch.channels_last)

    def forward(self, x):
        return self.head(self.visual(self._prep(x)))

    @torch.jit.export
    def embed(self, x):
        return self.visual(self._prep(x))


class ConstantHead(torch.nn.Module):
    """Cost head of a direct regression baseline: a linear layer + sigmoid on the features."""

    def __init__(self, dim=64):
        super().__init__()
        self.linear = torch.nn.Linear(dim, 1)

    def forward(self, phi):
        return torch.sigmoid(self.linear(phi)).squeeze(1)


def export_model(visual, head, out_path, metadata, sample_patches, threads=0):
    """Scripts, freezes, saves and verifies; returns the max abs difference to the eager model."""
    if threads:
        torch.set_num_threads(threads)
    import copy

    model = CostModel(copy.deepcopy(visual).eval().to(memory_format=torch.channels_last), head).eval()
    scripted = torch.jit.script(model)
    frozen = torch.jit.freeze(scripted, preserved_attrs=["embed"])
    meta = {"format_version": FORMAT_VERSION, "input": "uint8 RGB [B, 3, H, W]", "output": "cost [B] in [0, 1]",
            "embedding_dim": 64, **metadata}
    meta["px_per_m"] = meta["patch_px"] / meta["patch_m"]
    x = torch.from_numpy(np.ascontiguousarray(sample_patches)).permute(0, 3, 1, 2).contiguous()
    with torch.no_grad():
        eager = model(x)
    with atomic_path(out_path) as tmp:
        torch.jit.save(frozen, tmp, _extra_files={METADATA: json.dumps(meta, indent=1)})
        extra = {METADATA: ""}
        loaded = torch.jit.load(tmp, _extra_files=extra)
        with torch.no_grad():
            out = loaded(x)
            emb = loaded.embed(x)
        diff = float((out - eager).abs().max()) if len(x) else 0.0
        if out.shape != (len(x),) or emb.shape != (len(x), 64):
            raise RuntimeError(f"{out_path}: exported model returned {tuple(out.shape)} / {tuple(emb.shape)}")
        if diff > 1e-4 or not torch.isfinite(out).all() or out.min() < 0 or out.max() > 1:
            raise RuntimeError(f"{out_path}: the TorchScript model differs from the eager one (max {diff:.2e}) "
                               f"or leaves [0, 1]")
        if json.loads(extra[METADATA])["format_version"] != FORMAT_VERSION:
            raise RuntimeError(f"{out_path}: metadata did not round-trip")
    log.info("exported %s (max |TorchScript - eager| = %.2e on %d patches)", out_path, diff, len(x))
    return diff


def load_exported(path):
    extra = {METADATA: ""}
    m = torch.jit.load(path, _extra_files=extra)
    return m, json.loads(extra[METADATA])
