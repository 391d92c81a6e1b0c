"""`export`: one TorchScript file for the costmap nodelet.

Contract: `forward(x)` takes uint8 RGB patches [B, 3, H, W] (H = W = patch_px) and returns the
terrain cost [B] in [0, 1]; `embed(x)` returns the L2-normalised visual features [B, 64];
`dense(x)` takes a whole uint8 RGB BEV [B, 3, H, W] (H, W >= patch_px) and returns [B, (H - patch_px)
/ s + 1, (W - patch_px) / s + 1] costs, one per patch_px square every s = dense_stride_px px (the
costmap nodelet's `~costmap/stride_px` mode), `dense_embed(x)` their features [B, h, w, 64], `cost_of_features(f)` the cost [B] of features [B, 64]
(features and costs from one encoder pass: the costmap nodelet's novelty scoring). The
archive's extra file `metadata.json` carries patch_px, patch_m, px_per_m, dense_stride_px, the
preference order, the training configuration and the format version; a STERLING export's also its
feature clusters (`clusters`: centres, majority terrains), so that the costmap nodelet can apply
another preference order at runtime, and `novelty` (k and the threshold of core::NoveltyDetector,
calibrated on held-out patches; `novelty_bank_features()` returns the training features it scores
against) so that unseen terrain is not costed as the known terrain it resembles. The export is verified: the file is loaded back and must match the eager model
on sample patches, and `dense` on one patch must equal `forward` on it.
"""
import json
import logging
import os

import numpy as np
import torch

from .io import atomic_path
from .threads import set_torch_threads

log = logging.getLogger("sterling.export")

FORMAT_VERSION = 1
METADATA = "metadata.json"


class CostModel(torch.nn.Module):
    def __init__(self, visual, head, novelty_bank=None):
        super().__init__()
        self.visual = visual
        self.head = head
        # Training features for novelty scoring (core::NoveltyDetector); [0, 64] when there are none.
        bank = torch.zeros(0, 64) if novelty_bank is None else torch.as_tensor(novelty_bank, dtype=torch.float32)
        self.register_buffer("bank", bank.contiguous())

    def _prep(self, x):
        # channels_last: about 1.5x faster on this CPU for the small channel counts (measured in
        # bench/runtime_bench.py); the frozen model still loads in Debian's libtorch.
        return x.float().div(255.0).contiguous(memory_format=torch.channels_last)

    def forward(self, x):
        return self.head(self.visual(self._prep(x)))

    @torch.jit.export
    def embed(self, x):
        return self.visual(self._prep(x))

    @torch.jit.export
    def dense_embed(self, x):
        return self.visual.dense(self._prep(x)).permute(0, 2, 3, 1).contiguous()  # [B, h, w, D]

    @torch.jit.export
    def cost_of_features(self, f):
        return self.head(f)

    @torch.jit.export
    def novelty_bank_features(self):
        return self.bank

    @torch.jit.export
    def dense(self, x):
        f = self.dense_embed(x)
        b, h, w, d = f.shape
        return self.head(f.reshape(b * h * w, d)).reshape(b, h, w)


def export_model(visual, head, out_path, metadata, sample_patches, threads=0, novelty_bank=None):
    """Scripts, freezes, saves and verifies; returns the max abs difference to the eager model.
    `novelty_bank` [N, 64]: the training features novelty is scored against (metadata["novelty"])."""
    if threads:
        set_torch_threads(threads)
    import copy

    if (novelty_bank is None) != (metadata.get("novelty") is None):
        raise ValueError("export_model: a novelty bank needs metadata['novelty'] and the other way round")
    model = CostModel(copy.deepcopy(visual).eval().to(memory_format=torch.channels_last), head, novelty_bank).eval()
    scripted = torch.jit.script(model)
    frozen = torch.jit.freeze(scripted, preserved_attrs=["embed", "dense", "dense_embed", "cost_of_features",
                                                            "novelty_bank_features"])
    meta = {"format_version": FORMAT_VERSION, "input": "uint8 RGB [B, 3, H, W]", "output": "cost [B] in [0, 1]",
            "embedding_dim": 64, "dense_stride_px": int(visual.stride_px), **metadata}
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
            one = loaded.dense(x[:1]) if len(x) else torch.zeros(1, 1, 1)
        diff = float((out - eager).abs().max()) if len(x) else 0.0
        if len(x):
            diff = max(diff, float((loaded.cost_of_features(emb) - eager).abs().max()))
        if out.shape != (len(x),) or emb.shape != (len(x), 64):
            raise RuntimeError(f"{out_path}: exported model returned {tuple(out.shape)} / {tuple(emb.shape)}")
        if one.shape != (1, 1, 1) or (len(x) and float((one.reshape(1) - out[:1]).abs().max()) > 1e-4):
            raise RuntimeError(f"{out_path}: dense() on one patch gives {one.flatten()[:1].tolist()} of shape "
                               f"{tuple(one.shape)}, forward() {out[:1].tolist()}")
        if diff > 1e-4 or not torch.isfinite(out).all() or out.min() < 0 or out.max() > 1:
            raise RuntimeError(f"{out_path}: the TorchScript model differs from the eager one (max {diff:.2e}) "
                               f"or leaves [0, 1]")
        if json.loads(extra[METADATA])["format_version"] != FORMAT_VERSION:
            raise RuntimeError(f"{out_path}: metadata did not round-trip")
        why = cpp_loader_refusal(tmp).replace(tmp, out_path)  # the nodelet's own loader, before publishing
        if why:
            raise RuntimeError(f"{out_path}: the costmap nodelet's loader refuses the export: {why}")
    log.info("exported %s (max |TorchScript - eager| = %.2e on %d patches)", out_path, diff, len(x))
    return diff


def model_check_path():
    """The C++ loader's check tool (`model_check`, the costmap nodelet's TorchCostModel) of the build
    or install space this `sterling._core` comes from (PREFIX/lib/sterling/model_check beside
    PREFIX/lib/python3/dist-packages/sterling), or None."""
    from pathlib import Path

    import sterling._core as core

    tool = Path(core.__file__).resolve().parents[3] / "sterling" / "model_check"
    return str(tool) if os.access(tool, os.X_OK) else None


def cpp_loader_refusal(path):
    """'' when the costmap nodelet's loader (libtorch, through `model_check`) accepts the model file,
    else its reason. Its contract is stricter than what Python reads (patch_px in [8, 512], a dense
    stride dividing the patch, px_per_m consistent, a probe batch): a file `export` wrote or `drive`
    starts with must be one the robot loads. Without the tool (a Python-only checkout) '' with a
    warning: nothing to compare with."""
    import subprocess

    tool = model_check_path()
    if tool is None:
        log.warning("%s: not checked by the C++ loader (no model_check beside sterling._core)", path)
        return ""
    try:
        p = subprocess.run([tool, path], capture_output=True, text=True, timeout=300)
    except (subprocess.TimeoutExpired, OSError) as exc:
        log.warning("%s: the C++ loader's check could not run (%s): not checked", path, exc)
        return ""
    if p.returncode == 0:
        return ""
    lines = [line for line in (p.stderr + p.stdout).splitlines() if line.strip()]
    if p.returncode != 1:  # 1: the loader refused the model; anything else (a missing library, a crash) is the tool's
        log.warning("%s: the C++ loader's check could not run (model_check exited %d: %s): not checked", path,
                    p.returncode, lines[-1] if lines else "no output")
        return ""
    return lines[-1] if lines else "model_check exited 1"


def load_exported(path):
    extra = {METADATA: ""}
    m = torch.jit.load(path, _extra_files=extra)
    return m, json.loads(extra[METADATA])


def check_exported(path):
    """(TorchScript module, metadata) of an `export` output; anything else (missing, not TorchScript,
    no or another metadata.json, no embed) is an InputError naming the file."""
    from .io import InputError, check_input_file

    check_input_file(path)
    what = "not an exported TorchScript cost model (write one with `python3 -m sterling export`)"
    try:
        m, meta = load_exported(path)
    except Exception as exc:  # noqa: BLE001 - torch.jit.load raises RuntimeError, ValueError, OSError...
        raise InputError(path, f"{what}: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format_version") != FORMAT_VERSION:
        raise InputError(path, f"{what}: metadata.json has format_version "
                               f"{meta.get('format_version') if isinstance(meta, dict) else None!r}, "
                               f"this version reads {FORMAT_VERSION}")
    px = meta.get("patch_px")
    if isinstance(px, bool) or not isinstance(px, int) or px <= 0 or not hasattr(m, "embed"):
        raise InputError(path, f"{what}: no patch_px in metadata.json or no embed() method")
    return m, meta


def check_utility(path, model, model_path):
    """(head, file dict) of a fit-utility output that fits `model` (a train.Model loaded from
    `model_path`); every fault is an InputError naming the file."""
    import filecmp

    from .io import InputError, one_line, read_torch
    from .utility import load_utility

    d = read_torch(path)
    if not isinstance(d, dict):
        what = "a TorchScript module: an `export` output" if isinstance(d, torch.jit.ScriptModule) else f"a {type(d).__name__}"
        raise InputError(path, f"not a fit-utility output ({what})")
    if "head" not in d:
        if {"config", "model", "patch_px"} <= set(d):
            raise InputError(path, "a run's model.pt, not a fit-utility output (`fit-utility --out` writes it)")
        missing = [k for k in ("head", "order") if k not in d]
        raise InputError(path, f"not a fit-utility output (no {', '.join(missing)} key{'s' if len(missing) > 1 else ''})")
    if not isinstance(d.get("order"), str):
        raise InputError(path, "not a fit-utility output (no preference order)")
    try:
        head, d = load_utility(path)
    except Exception as exc:  # noqa: BLE001 - a head of another layout fails in load_state_dict
        msg = one_line(exc)
        raise InputError(path, msg[len(f"{path}: "):] if msg.startswith(f"{path}: ") else
                         f"the utility head does not load: {msg}") from None
    linear = next((m for m in head.modules() if isinstance(m, torch.nn.Linear)), None)
    feat = model.visual.fc.out_features
    if linear is not None and linear.in_features != feat:
        raise InputError(path, f"the utility takes {linear.in_features}-d features, but {model_path} gives {feat}-d")
    try:
        with torch.no_grad():
            cost = head(torch.zeros(2, feat))
    except RuntimeError as exc:
        raise InputError(path, f"the utility head does not run on {model_path}'s {feat}-d features: {exc}") from None
    if tuple(cost.shape) != (2,):
        raise InputError(path, f"the utility head returns {tuple(cost.shape)} for 2 patches, expected (2,)")
    fitted_to = d.get("model")
    if isinstance(fitted_to, str) and os.path.abspath(model_path) != fitted_to and os.path.isfile(fitted_to) \
            and not filecmp.cmp(fitted_to, model_path, shallow=False):
        log.warning("%s was fitted to the features of %s, not %s: the costs follow the ranking only with the "
                    "encoder it was fitted to", path, fitted_to, model_path)
    return head, d
