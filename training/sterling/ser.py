"""The SE-R-like baseline's pieces (Zurn et al., T-RO 2020, adapted: IPT for sound, our patch
encoder for their segmentation network), used by `train --method ser`: a non-visual embedding
learned from time alone, its k-means pseudo-labels, and the soft-margin triplet loss that trains
the visual encoder on them. See the README's "Training" section for what is kept and changed."""
import logging

import numpy as np
import torch

from .models import EMBED_DIM, IptEncoder

log = logging.getLogger("sterling.train")


def ser_pseudo_labels(features, k, seed):
    """SE-R: cluster the IPT features (as Zurn et al. cluster acoustic features) into pseudo-labels."""
    from sklearn.cluster import KMeans
    from sklearn.metrics import silhouette_score

    rng = np.random.default_rng(seed)
    sub = features if len(features) <= 4000 else features[rng.choice(len(features), 4000, replace=False)]
    if k <= 0:
        best = None
        for kk in range(2, min(12, len(sub) - 1) + 1):
            km = KMeans(kk, n_init=5, random_state=seed).fit(sub)
            score = silhouette_score(sub, km.labels_, sample_size=min(2000, len(sub)), random_state=seed)
            if best is None or score > best[0]:
                best = (score, kk)
        k = best[1]
    km = KMeans(k, n_init=10, random_state=seed).fit(sub)
    return km.predict(features), k


def ser_ipt_embedding(data, ipt_all, ipt_dims, cfg, device, epochs=30, batch=256, near_s=1.5, far_s=10.0):
    """SE-R's non-visual embedding, learned as Zurn et al. learn theirs from sound: an MLP on the
    normalised IPT spectra (the IPT encoder's architecture, 64-d, unit norm) trained with the
    soft-margin triplet loss on time, no labels: the positive is a sample of the same bag within
    `near_s` seconds of the anchor, the negative any sample at least `far_s` away (or of another bag),
    since terrain changes slowly along a drive. Returns the (N, 64) embedding of every sample."""
    stamp = np.concatenate([np.asarray(s.arrays["stamp"], np.float64) for s in data.shards])
    bag = np.repeat(np.arange(len(data.shards)), data.sizes)
    order = np.lexsort((stamp, bag))  # samples by bag, then time
    key = bag[order] * 1e7 + stamp[order]  # sortable (bag, time), bags > 1e7 s apart
    lo = np.searchsorted(key, key - near_s, side="left")
    hi = np.searchsorted(key, key + near_s, side="right")
    has_pos = (hi - lo) > 1
    anchors = np.nonzero(has_pos)[0]  # positions in `order`
    if len(anchors) < batch:
        raise ValueError(f"SE-R: only {len(anchors)} samples have a neighbour within {near_s} s of the same bag")
    net = IptEncoder(ipt_dims).to(device)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=cfg.weight_decay)
    x_sorted = torch.from_numpy(ipt_all[order]).to(device)
    rng = np.random.default_rng([cfg.seed, 7])
    steps = max(1, len(anchors) // batch)
    net.train()
    for epoch in range(epochs):
        total = 0.0
        perm = anchors[rng.permutation(len(anchors))]
        for s in range(steps):
            a = perm[s * batch:(s + 1) * batch]
            p = lo[a] + (rng.random(len(a)) * (hi[a] - lo[a] - 1)).astype(np.int64)
            p = np.where(p >= a, p + 1, p)  # a neighbour other than the anchor itself
            n = rng.integers(0, len(order), len(a))
            ok = np.abs(key[n] - key[a]) >= far_s
            if not ok.any():
                continue
            a, p, n = a[ok], p[ok], n[ok]
            z = net(x_sorted[np.concatenate([a, p, n])])
            za, zp, zn = z[:len(a)], z[len(a):2 * len(a)], z[2 * len(a):]
            loss = torch.nn.functional.softplus((za - zp).norm(dim=1) - (za - zn).norm(dim=1)).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += float(loss)
        if (epoch + 1) % 10 == 0 or epoch == 0:
            log.info("SE-R IPT embedding epoch %d/%d: triplet loss %.4f", epoch + 1, epochs, total / steps)
    net.eval()
    out = np.empty((len(order), EMBED_DIM), np.float32)
    with torch.no_grad():
        for s in range(0, len(order), 4096):
            out[order[s:s + 4096]] = net(x_sorted[s:s + 4096]).cpu().numpy()
    return out


def soft_triplet_loss(z, labels, generator):
    """Soft-margin triplet loss log(1 + exp(d(a, p) - d(a, n))) with in-batch positives/negatives."""
    n = len(z)
    d = torch.cdist(z, z)
    same = labels[:, None] == labels[None, :]
    eye = torch.eye(n, dtype=torch.bool, device=z.device)
    pos_mask, neg_mask = same & ~eye, ~same
    valid = pos_mask.any(1) & neg_mask.any(1)
    if not valid.any():
        return z.sum() * 0.0
    r = torch.rand(n, n, generator=generator, device=z.device)
    pos = torch.where(pos_mask, r, -1.0).argmax(1)
    neg = torch.where(neg_mask, r, -1.0).argmax(1)
    idx = torch.arange(n, device=z.device)
    return torch.nn.functional.softplus(d[idx, pos] - d[idx, neg])[valid].mean()
