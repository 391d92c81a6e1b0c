"""STERLING's networks: visual encoder, IPT encoder, projector, cost heads (rank regression and the
paper's utility, the benchmark's tier ablation), and the baselines' parts.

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
        self.stride_px = pools[0] * pools[1] * pools[2]  # 16: the features' total downsampling
        side = patch_px // self.stride_px
        self.side = side
        self.fc = nn.Linear(c4 * side * side, dim)
        self.patch_px = patch_px

    def forward(self, x):
        x = self.features(x)
        return F.normalize(self.fc(torch.flatten(x, 1)), dim=1)

    def dense(self, x):
        """Features of every patch_px square at stride_px over a larger image (B, 3, H, W): the final
        linear layer applied as a side x side convolution over the feature map, so (B, D, (H - patch_px)
        / stride_px + 1, ...). Exact on a patch-sized input; on a larger one the squares see their
        neighbours where per-patch evaluation sees the convolutions' zero padding (quantified in
        bench/dense_agreement.py)."""
        f = self.features(x)
        w = self.fc.weight.view(self.fc.out_features, -1, self.side, self.side)  # flatten order: C, row, col
        return F.normalize(F.conv2d(f, w, self.fc.bias), dim=1)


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


class CostCalibration(nn.Module):
    """A monotone piecewise-linear map fitted after training, stored as buffers (so TorchScript
    carries it): raw cost `knots_x[j]` -> `knots_y[j]`, linear in between, clamped to the end knots
    outside them and to [0, 1]. `knots_x` must be strictly monotone (two knots may also decrease)."""

    def __init__(self, n_knots=2):
        super().__init__()
        self.register_buffer("knots_x", torch.linspace(0.0, 1.0, n_knots))
        self.register_buffer("knots_y", torch.linspace(0.0, 1.0, n_knots))

    def set_knots(self, x, y):
        x, y = torch.as_tensor(x, dtype=torch.float32).flatten(), torch.as_tensor(y, dtype=torch.float32).flatten()
        if len(x) != len(y) or len(x) < 2 or not bool(torch.all(x[1:] != x[:-1])):
            raise ValueError(f"calibration needs >= 2 knots with distinct x, got x={x.tolist()} y={y.tolist()}")
        self.knots_x = x
        self.knots_y = y

    def forward(self, c):
        x, y = self.knots_x, self.knots_y
        t = torch.clamp((c.unsqueeze(1) - x[:-1]) / (x[1:] - x[:-1]), 0.0, 1.0)
        return torch.clamp(y[0] + (t * (y[1:] - y[:-1])).sum(1), 0.0, 1.0)


class RankHead(nn.Module):
    """The default cost head (the authors' code): a small MLP on the frozen, L2-normalised features,
    sigmoid output regressed to the operator tier's linear cost i / (n - 1), then a linear map
    (`calibration`) that sends the lowest and highest training tier means to 0 and 1."""

    def __init__(self, dim=EMBED_DIM, hidden=64, n_knots=2):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dim, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.calibration = CostCalibration(n_knots)

    def raw(self, phi):
        return torch.sigmoid(self.net(F.normalize(phi, dim=1))).squeeze(1)

    def forward(self, phi):
        return self.calibration(self.raw(phi))


class UtilityHead(nn.Module):
    """The paper's head (`fit-utility --head paper`): u(phi) >= 0 (softplus of a 2-layer MLP), raw
    cost exp(-u), then `calibration`: a monotone piecewise-linear map through the training tier
    means -> i / (n - 1), which fixes exp(-u)'s compressed scale."""

    def __init__(self, dim=EMBED_DIM, hidden=64, n_knots=2):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dim, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.calibration = CostCalibration(n_knots)

    def utility(self, phi):
        return F.softplus(self.net(F.normalize(phi, dim=1))).squeeze(1)

    def raw(self, phi):
        return torch.exp(-self.utility(phi))

    def forward(self, phi):
        return self.calibration(self.raw(phi))


class TierHead(nn.Module):
    """Cost head of the benchmark's `sterling-tiers` ablation: the cost of the nearest cluster centre
    (`centers` [k, D]), given per cluster in `costs` [k] (its operator tier, linear in the tier)."""

    def __init__(self, centers, costs):
        super().__init__()
        self.register_buffer("centers", centers)
        self.register_buffer("costs", costs)

    def forward(self, phi):
        # As core::costsByCluster: exact distances (cdist's matrix-product shortcut for larger batches
        # can break near-ties the other way), and a non-finite feature has no cost (NaN, which the
        # nodelet makes an unseen cell).
        d = torch.cdist(phi, self.centers, compute_mode="donot_use_mm_for_euclid_dist")
        cost = self.costs[d.argmin(dim=1)]
        return torch.where(torch.isfinite(phi).all(dim=1), cost, torch.full_like(cost, float("nan")))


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
