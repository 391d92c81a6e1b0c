"""STERLING's networks: visual encoder, IPT encoder, projector, utility head, and the baselines' parts.

Sizes follow the paper: a 4-layer CNN with 3x3 kernels and stride 1 (max-pooling downsamples, so a
64x64 patch costs about 11 MFLOPs) and about 0.23 M parameters; a 4-layer IPT MLP (one branch per
modality, about 0.25 M parameters for the Spot); a 2-layer projector; encoder outputs are
L2-normalised (the paper: "on a hypersphere").
"""
import torch
import torch.nn as nn
import torch.nn.functional as F

EMBED_DIM = 64


class VisualEncoder(nn.Module):
    """uint8-free: takes float RGB in [0, 1], (B, 3, H, W) with H = W = patch_px (64)."""

    def __init__(self, patch_px=64, dim=EMBED_DIM, width=(16, 32, 64, 128), activation="relu"):
        super().__init__()
        act = {"relu": nn.ReLU, "mish": nn.Mish}[activation]
        c1, c2, c3, c4 = width
        pools = (4, 2, 2)  # 64 -> 16 -> 8 -> 4
        self.features = nn.Sequential(
            nn.Conv2d(3, c1, 3, stride=1, padding=1, bias=False), nn.BatchNorm2d(c1), act(), nn.MaxPool2d(pools[0]),
            nn.Conv2d(c1, c2, 3, stride=1, padding=1, bias=False), nn.BatchNorm2d(c2), act(), nn.MaxPool2d(pools[1]),
            nn.Conv2d(c2, c3, 3, stride=1, padding=1, bias=False), nn.BatchNorm2d(c3), act(), nn.MaxPool2d(pools[2]),
            nn.Conv2d(c3, c4, 3, stride=1, padding=1, bias=False), nn.BatchNorm2d(c4), act(),
        )
        side = patch_px // (pools[0] * pools[1] * pools[2])
        self.fc = nn.Linear(c4 * side * side, dim)
        self.patch_px = patch_px

    def forward(self, x):
        x = self.features(x)
        return F.normalize(self.fc(torch.flatten(x, 1)), dim=1)


class IptEncoder(nn.Module):
    """One MLP branch per modality (in -> 128 -> 32), concatenated, then 2 layers to 64."""

    def __init__(self, input_dims, dim=EMBED_DIM, hidden=128, branch=32, dropout=0.2):
        super().__init__()
        self.names = list(input_dims)
        self.dims = [int(input_dims[k]) for k in self.names]
        self.branches = nn.ModuleList([
            nn.Sequential(nn.Linear(d, hidden), nn.ReLU(), nn.Dropout(dropout), nn.Linear(hidden, branch))
            for d in self.dims])
        self.head = nn.Sequential(nn.Linear(branch * len(self.dims), dim), nn.ReLU(), nn.Linear(dim, dim))

    def forward(self, x):
        parts = torch.split(x, self.dims, dim=1)
        z = torch.cat([b(p) for b, p in zip(self.branches, parts)], dim=1)
        return F.normalize(self.head(z), dim=1)


class Projector(nn.Module):
    """Shared by both modalities: 64 -> 512 -> 512 (VICReg computes its terms here)."""

    def __init__(self, dim=EMBED_DIM, out=512):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dim, out), nn.BatchNorm1d(out), nn.ReLU(), nn.Linear(out, out))

    def forward(self, x):
        return self.net(x)


class UtilityHead(nn.Module):
    """u(phi) >= 0 (softplus of a 2-layer MLP); cost C = exp(-u) rescaled to [0, 1] by the
    utilities of the most and least preferred clusters (stored as buffers)."""

    def __init__(self, dim=EMBED_DIM, hidden=64):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dim, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.register_buffer("cost_lo", torch.tensor(0.0))
        self.register_buffer("cost_hi", torch.tensor(1.0))

    def utility(self, phi):
        return F.softplus(self.net(phi)).squeeze(1)

    def forward(self, phi):
        c = torch.exp(-self.utility(phi))
        return torch.clamp((c - self.cost_lo) / (self.cost_hi - self.cost_lo + 1e-9), 0.0, 1.0)


class Decoder(nn.Module):
    """RAE baseline: 64-d code -> 3 x 64 x 64 image (sigmoid)."""

    def __init__(self, dim=EMBED_DIM, patch_px=64):
        super().__init__()
        self.side = patch_px // 16
        self.fc = nn.Linear(dim, 128 * self.side * self.side)
        self.net = nn.Sequential(
            nn.ConvTranspose2d(128, 64, 4, 2, 1), nn.ReLU(),
            nn.ConvTranspose2d(64, 32, 4, 2, 1), nn.ReLU(),
            nn.ConvTranspose2d(32, 16, 4, 2, 1), nn.ReLU(),
            nn.ConvTranspose2d(16, 3, 4, 2, 1), nn.Sigmoid())

    def forward(self, z):
        return self.net(self.fc(z).view(len(z), 128, self.side, self.side))


def count_parameters(module):
    return sum(p.numel() for p in module.parameters())


def conv_mflops(encoder, patch_px=64):
    """Multiply-adds x 2 per patch of the visual encoder's conv and linear layers, in MFLOPs."""
    flops = 0
    hooks = []

    def conv_hook(m, inp, out):
        nonlocal flops
        flops += 2 * out.numel() // out.shape[0] * (m.in_channels // m.groups) * m.kernel_size[0] * m.kernel_size[1]

    def lin_hook(m, inp, out):
        nonlocal flops
        flops += 2 * m.in_features * m.out_features

    for m in encoder.modules():
        if isinstance(m, nn.Conv2d):
            hooks.append(m.register_forward_hook(conv_hook))
        elif isinstance(m, nn.Linear):
            hooks.append(m.register_forward_hook(lin_hook))
    was = encoder.training
    encoder.eval()
    with torch.no_grad():
        encoder(torch.zeros(1, 3, patch_px, patch_px))
    encoder.train(was)
    for h in hooks:
        h.remove()
    return flops / 1e6
