"""Patch augmentations on batches (torch): flips, small shift-scale-rotate and perspective jitter,
as the authors' training script applies them, done as one random homography per patch."""
import math

import torch
import torch.nn.functional as F


def random_homographies(n, generator, flip=True, max_rot_deg=15.0, scale=(0.9, 1.1), max_shift=0.08,
                        max_perspective=0.06, device="cpu"):
    """(n, 3, 3) maps from output to input normalised coordinates ([-1, 1])."""
    g = generator
    u = lambda *shape: torch.rand(*shape, generator=g, device=device)
    ang = (u(n) * 2 - 1) * math.radians(max_rot_deg)
    s = scale[0] + u(n) * (scale[1] - scale[0])
    tx, ty = (u(n) * 2 - 1) * max_shift, (u(n) * 2 - 1) * max_shift
    fx = torch.where(u(n) < 0.5, -1.0, 1.0) if flip else torch.ones(n, device=device)
    fy = torch.where(u(n) < 0.5, -1.0, 1.0) if flip else torch.ones(n, device=device)
    c, si = torch.cos(ang), torch.sin(ang)
    H = torch.zeros(n, 3, 3, device=device)
    H[:, 0, 0], H[:, 0, 1], H[:, 0, 2] = c * s * fx, -si * s * fy, tx
    H[:, 1, 0], H[:, 1, 1], H[:, 1, 2] = si * s * fx, c * s * fy, ty
    H[:, 2, 0], H[:, 2, 1] = (u(n) * 2 - 1) * max_perspective, (u(n) * 2 - 1) * max_perspective
    H[:, 2, 2] = 1.0
    return H


def warp(x, H):
    """Resamples images x (n, C, h, w) through homographies H (n, 3, 3), reflecting at the borders."""
    n, _, h, w = x.shape
    ys, xs = torch.meshgrid(torch.linspace(-1, 1, h, device=x.device), torch.linspace(-1, 1, w, device=x.device), indexing="ij")
    base = torch.stack([xs, ys, torch.ones_like(xs)], dim=-1).view(1, -1, 3)  # (1, hw, 3)
    p = base @ H.transpose(1, 2)
    grid = (p[..., :2] / p[..., 2:3]).view(n, h, w, 2)
    return F.grid_sample(x, grid, mode="bilinear", padding_mode="reflection", align_corners=True)


def augment(x, generator):
    return warp(x, random_homographies(len(x), generator, device=x.device))


def photometric(x, generator, exposure_std, white_balance_std):
    """Per patch, a lighting change as a camera's auto-exposure and white balance drift: the image
    times exp(N(0, exposure_std)) and, per channel, times 1 + N(0, white_balance_std), clipped to
    [0, 1] (x: (n, C, h, w) floats in [0, 1]). Not in the paper or the authors' code (their
    augmentations are geometric only): the two viewpoints of a sample are seen seconds apart, under
    nearly the same light, so viewpoint invariance alone does not ask features to ignore lighting."""
    n, c = x.shape[:2]
    exposure = torch.exp(torch.randn(n, 1, 1, 1, generator=generator, device=x.device) * exposure_std)
    balance = 1.0 + torch.randn(n, c, 1, 1, generator=generator, device=x.device) * white_balance_std
    return (x * (exposure * balance)).clamp_(0.0, 1.0)
