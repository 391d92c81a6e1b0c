"""Held-out costs under a camera lighting change, on calibration data (not a test world): each
validation sample's best patch (Dataset.best_patch, as fit-utility's held-out table) is costed by an
exported model as recorded and with its exposure multiplied by exp(e), e in -0.3 .. +0.3 (with a
per-channel white-balance gain 1 + N(0, 0.05), the same draws for every model and exposure), as a
camera's auto-exposure and white balance drift. Reported per model: each terrain's mean cost at
each e, and the pairwise order errors: of the pairs of patches of two terrains whose neutral mean
costs differ by more than 0.1, the fraction whose two costs come out in the other order.

    /usr/bin/python3 docs/hike/lighting_robustness.py data/campus/val --models A.pt B.pt --out OUT.md"""
import argparse
import sys

import numpy as np
import torch

from sterling.data.dataset import Dataset
from sterling.export import check_exported
from sterling.io import InputError, atomic_write_text

EXPOSURES = (-0.3, -0.15, 0.0, 0.15, 0.3)
ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("val", nargs="+", help="validation shards (with terrain labels)")
ap.add_argument("--models", nargs="+", required=True, help="exported TorchScript models")
ap.add_argument("--white-balance", type=float, default=0.05, help="std of the per-channel gain")
ap.add_argument("--pairs", type=int, default=200000, help="patch pairs drawn for the order errors")
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--out", required=True, help="the report (markdown)")
args = ap.parse_args()
try:
    models = [(p, *check_exported(p)) for p in args.models]
    val = Dataset.load(args.val)
except (InputError, ValueError) as e:
    sys.exit(f"lighting_robustness: {e}")
if val.terrain_names is None:
    sys.exit(f"lighting_robustness: {args.val}: the shards carry no terrain labels")
idx = np.arange(len(val))
patches = torch.from_numpy(np.ascontiguousarray(val.best_patch(idx))).permute(0, 3, 1, 2).float()  # RGB 0..255
labels = val.label[idx]
rng = np.random.default_rng(args.seed)
balance = torch.from_numpy(1.0 + args.white_balance * rng.standard_normal((len(idx), 3, 1, 1))).float()
present = [k for k in range(len(val.terrain_names)) if (labels == k).sum() >= 10]
first = rng.integers(0, len(idx), args.pairs)
second = rng.integers(0, len(idx), args.pairs)


def costs(model, e):
    gain = balance * float(np.exp(e)) if e != 0.0 else torch.ones_like(balance)
    x = (patches * gain).clamp_(0, 255).round_().to(torch.uint8)
    with torch.no_grad():
        return torch.cat([model(x[i:i + 512]) for i in range(0, len(x), 512)]).numpy()


lines = [f"Held-out patches: {len(idx)} ({', '.join(args.val)}); exposure gain exp(e), white balance "
         f"1 + N(0, {args.white_balance:g}) per channel (seed {args.seed}; none at e = 0).", ""]
for path, model, meta in models:
    per_e = {e: costs(model, e) for e in EXPOSURES}
    neutral = {k: per_e[0.0][labels == k].mean() for k in present}
    ta, tb = labels[first], labels[second]
    ok = np.isin(ta, present) & np.isin(tb, present)
    gap = np.array([neutral.get(a, np.nan) - neutral.get(b, np.nan) for a, b in zip(ta, tb)])
    use = ok & (np.abs(gap) > 0.1)
    errors = {e: float(np.mean(np.sign(per_e[e][first[use]] - per_e[e][second[use]]) != np.sign(gap[use])))
              for e in EXPOSURES}
    training = meta.get("training", {}) or {}
    light = {k: training.get(k, 0.0) for k in ("photometric_exposure", "photometric_white_balance")}
    lines += [f"### {path}", "", f"method {meta.get('method')}, training lighting augmentation {light}; "
              f"pairwise order errors ({int(use.sum())} pairs): " +
              ", ".join(f"e {e:+.2f}: {errors[e]:.3f}" for e in EXPOSURES), "",
              "| terrain | n | " + " | ".join(f"e {e:+.2f}" for e in EXPOSURES) + " |",
              "|---|---|" + "---|" * len(EXPOSURES)]
    for k in sorted(present, key=lambda k: neutral[k]):
        m = labels == k
        lines.append(f"| {val.terrain_names[k]} | {int(m.sum())} | " +
                     " | ".join(f"{per_e[e][m].mean():.2f}" for e in EXPOSURES) + " |")
    lines.append("")
atomic_write_text(args.out, "\n".join(lines))
print("\n".join(lines))
