"""VICReg (Bardes et al. 2022) and STERLING's objective (the paper's Eq. 1).

vicreg(Z, Z') = lambda * s(Z, Z') + mu * [v(Z) + v(Z')] + nu * [c(Z) + c(Z')] with
  s: mean squared error between the two projections,
  v: mean over dimensions of relu(gamma - sqrt(var + eps)), gamma = 1, eps = 1e-4 (per branch),
  c: sum of the squared off-diagonal entries of the (N - 1)-normalised covariance, divided by D.
lambda, mu, nu = 25, 25, 1. STERLING: L = L_VI(v1, v2) + [vicreg(v1, i) + vicreg(v2, i)] / 2.
The authors' code weighs 0.5 L_VI + 0.5 L_MM (option `weights="code"`).
"""
import torch
import torch.nn.functional as F


def variance_term(z, gamma=1.0, eps=1e-4):
    std = torch.sqrt(z.var(dim=0) + eps)
    return F.relu(gamma - std).mean()


def covariance_term(z):
    n, d = z.shape
    z = z - z.mean(dim=0)
    cov = (z.T @ z) / (n - 1)
    off = cov - torch.diag(torch.diag(cov))
    return off.pow(2).sum() / d


def vicreg(z1, z2, lam=25.0, mu=25.0, nu=1.0):
    """Returns (total, parts dict) for two (N, D) projections."""
    inv = F.mse_loss(z1, z2)
    var = variance_term(z1) + variance_term(z2)
    cov = covariance_term(z1) + covariance_term(z2)
    return lam * inv + mu * var + nu * cov, {"inv": inv.detach(), "var": var.detach(), "cov": cov.detach()}


def sterling_loss(p_v1, p_v2, p_i, objective="vi+mm", weights="paper"):
    """STERLING objective on projected features of two viewpoints and the IPT (each (N, D))."""
    parts = {}
    total = p_v1.new_zeros(())
    w_vi, w_mm = (1.0, 1.0) if weights == "paper" else (0.5, 0.5)
    if "vi" in objective.split("+"):
        l_vi, d = vicreg(p_v1, p_v2)
        total = total + w_vi * l_vi
        parts["vi"] = l_vi.detach()
    if "mm" in objective.split("+"):
        l1, _ = vicreg(p_v1, p_i)
        l2, _ = vicreg(p_v2, p_i)
        l_mm = 0.5 * (l1 + l2)
        total = total + w_mm * l_mm
        parts["mm"] = l_mm.detach()
    return total, parts
