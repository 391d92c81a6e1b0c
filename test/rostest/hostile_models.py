"""TorchScript cost models for hostile_inputs.test, written in the export contract that
src/model/torch_cost_model.cpp checks (training/sterling/export.py writes it):

  forward(x): uint8 RGB patches [B, 3, H, W] (H = W = patch_px) -> cost [B] in [0, 1]
  embed(x):   [B, 64] features
  extra file metadata.json: format_version 1, patch_px, patch_m, px_per_m, embedding_dim, ...

The load-time probe feeds two uniform patches (all 0 and all 255) and requires finite costs in
[0, 1] and [2, 64] features. `over` and `nan` pass that probe (a uniform patch has zero spread) and
then return costs of 1.5-6 or NaN on every textured patch, which is what real BEV cells are.
Self-contained (torch only), so the fixture does not depend on the training code being edited.
"""
import json
import os

import torch
import torch.nn.functional as F

PATCH_PX = 64
PATCH_M = 0.5


def _meta(**over):
    m = {"format_version": 1, "patch_px": PATCH_PX, "patch_m": PATCH_M, "px_per_m": PATCH_PX / PATCH_M,
         "embedding_dim": 64, "method": "rostest-hostile", "preference_order": "0>1",
         "input": "uint8 RGB [B, 3, H, W]", "output": "cost [B] in [0, 1]"}
    m.update(over)
    return m


class Good(torch.nn.Module):
    """A small random conv net: costs in (0, 1) that differ between cells, like a trained model's."""

    def __init__(self):
        super().__init__()
        self.conv = torch.nn.Conv2d(3, 8, 5, stride=4)
        self.fc = torch.nn.Linear(8, 64)
        self.head = torch.nn.Linear(64, 1)

    @torch.jit.export
    def embed(self, x):
        f = F.relu(self.conv(x.float() / 255.0)).mean(dim=(2, 3))
        return F.normalize(self.fc(f), dim=1)

    def forward(self, x):
        return torch.sigmoid(4.0 * self.head(self.embed(x))).squeeze(1)


def _spread(x):
    return (x.float() / 255.0).flatten(1).std(dim=1)


class Over(Good):
    """0.5 on uniform patches (the probe), 1.5 .. 6 on textured ones."""

    def forward(self, x):
        s = _spread(x)
        return torch.where(s < 1e-6, torch.full_like(s, 0.5), torch.clamp(1.5 + 40.0 * s, max=6.0))


class Nan(Good):
    """0.5 on uniform patches (the probe), NaN on textured ones."""

    def forward(self, x):
        s = _spread(x)
        return torch.where(s < 1e-6, torch.full_like(s, 0.5), torch.full_like(s, float("nan")))


class ProbeOut(Good):
    """Fails the probe: a cost of 2 everywhere."""

    def forward(self, x):
        return torch.full((x.shape[0],), 2.0)


class WrongShape(Good):
    """forward returns [B, 2] instead of [B]."""

    def forward(self, x):
        c = torch.sigmoid(4.0 * self.head(self.embed(x))).squeeze(1)
        return torch.stack([c, c], dim=1)


class NoEmbed(torch.nn.Module):
    def forward(self, x):
        return torch.full((x.shape[0],), 0.5)


def _save(module, path, meta):
    torch.manual_seed(0)
    scripted = torch.jit.script(module.eval())
    extra = {} if meta is None else {"metadata.json": meta if isinstance(meta, str) else json.dumps(meta)}
    torch.jit.save(scripted, path, _extra_files=extra)


def build_all(directory):
    """Writes every fixture model into `directory`; returns {name: path} (also for the ones that
    are not files: `missing`)."""
    os.makedirs(directory, exist_ok=True)
    torch.manual_seed(0)
    paths = {k: os.path.join(directory, k + ".pt") for k in (
        "good", "over", "nan", "probe_out", "wrong_shape", "no_embed", "no_metadata", "format_2", "bad_json",
        "wrong_resolution", "bad_px_per_m", "corrupt", "truncated", "missing")}
    good = Good()
    _save(good, paths["good"], _meta())
    over, nan, shape = Over(), Nan(), WrongShape()
    for m in (over, nan, shape):
        m.load_state_dict(good.state_dict())
    _save(over, paths["over"], _meta())
    _save(nan, paths["nan"], _meta())
    _save(ProbeOut(), paths["probe_out"], _meta())
    _save(shape, paths["wrong_shape"], _meta())
    _save(NoEmbed(), paths["no_embed"], _meta())
    _save(good, paths["no_metadata"], None)
    _save(good, paths["format_2"], _meta(format_version=2))
    _save(good, paths["bad_json"], "{ not json")
    # The authors' 150 px/m (patch 0.4267 m): loads, but the 128 px/m BEVs do not fit it.
    _save(good, paths["wrong_resolution"], _meta(patch_m=0.4267, px_per_m=PATCH_PX / 0.4267))
    _save(good, paths["bad_px_per_m"], _meta(px_per_m=-128.0))
    with open(paths["corrupt"], "wb") as f:
        f.write(os.urandom(4096))
    with open(paths["good"], "rb") as f:
        data = f.read()
    with open(paths["truncated"], "wb") as f:
        f.write(data[: len(data) // 2])
    if os.path.exists(paths["missing"]):
        os.remove(paths["missing"])
    return paths
