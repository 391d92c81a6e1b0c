"""Procedural, periodic ground textures for the simulator's terrains.

Every generator returns a seamless (periodic) float32 BGR tile of `size` x `size` pixels at
`res` px/m, so a world texture is composed by indexing tiles modulo their size. Generators are
deterministic for a numpy Generator. Element sizes are in metres (Appearance.scale).
"""
import os

import cv2
import numpy as np
from scipy.spatial import cKDTree

SKIMAGE_IMAGES = ("brick", "grass", "gravel")


def fft_noise(rng, size, scale_px, beta=2.0):
    """Periodic Gaussian noise with a 1/f^beta spectrum cut below features of `scale_px` px.

    Zero mean, unit standard deviation, shape (size, size)."""
    f = np.fft.fftfreq(size)
    fx, fy = np.meshgrid(f, f)
    fr = np.sqrt(fx * fx + fy * fy)
    fr[0, 0] = 1.0
    cutoff = 1.0 / max(scale_px, 1.0)
    amp = fr ** (-beta / 2.0) * np.exp(-((fr / cutoff) ** 2) / 2.0) * (fr > 0.5 / size)
    spec = amp * (rng.normal(size=(size, size)) + 1j * rng.normal(size=(size, size)))
    n = np.real(np.fft.ifft2(spec))
    n -= n.mean()
    return (n / (n.std() + 1e-12)).astype(np.float32)


def band_noise(rng, size, scale_px):
    """Periodic noise concentrated at features of about `scale_px` px (band-pass)."""
    return fft_noise(rng, size, scale_px, beta=0.0)


def voronoi(rng, size, cell_px, stretch=(1.0, 1.0)):
    """Periodic Voronoi cells with about `cell_px` spacing.

    Returns (cell index (size, size) int, d1, d2) where d1/d2 are the distances (px) to the nearest
    and second-nearest seed; `stretch` (sx, sy) > 1 elongates cells along that axis."""
    sx, sy = stretch
    n = max(4, int(size * size / (cell_px * cell_px)))
    seeds = rng.uniform(0, size, size=(n, 2))
    box = np.array([size / sx, size / sy])
    tree = cKDTree(seeds / [sx, sy], boxsize=box)
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float32)
    pts = np.stack([(xs.ravel() + 0.5) / sx, (ys.ravel() + 0.5) / sy], axis=1)
    pts %= box
    d, i = tree.query(pts, k=2)
    shape = (size, size)
    return i[:, 0].reshape(shape), d[:, 0].reshape(shape).astype(np.float32), d[:, 1].reshape(shape).astype(np.float32)


def palette_pick(rng, colors, n):
    colors = np.asarray(colors, np.float32)
    return colors[rng.integers(0, len(colors), size=n)]


def skimage_detail(name, size, res, element_m):
    """A seamless luminance detail layer (zero mean, unit std) from skimage's sample photographs.

    The photo is mirror-tiled (which makes it periodic) and scaled so that its texture elements are
    about `element_m` metres."""
    import skimage

    path = os.path.join(os.path.dirname(skimage.__file__), "data", f"{name}.png")
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FileNotFoundError(f"{path}: skimage sample image not found (install python3-skimage)")
    img = img.astype(np.float32)
    # The photographs show elements of roughly 1/8 (brick), 1/40 (grass) or 1/30 (gravel) of their width.
    per_width = {"brick": 8.0, "grass": 40.0, "gravel": 30.0}[name]
    target_px = max(8, int(round(per_width * element_m * res)))
    img = cv2.resize(img, (target_px, target_px), interpolation=cv2.INTER_AREA)
    tile = np.block([[img, img[:, ::-1]], [img[::-1, :], img[::-1, ::-1]]])
    reps = int(np.ceil(size / tile.shape[0]))
    tile = np.tile(tile, (reps, reps))
    if tile.shape[0] != size:  # resample to keep periodicity at the tile size
        tile = cv2.resize(tile, (size, size), interpolation=cv2.INTER_LINEAR)
    tile = tile - tile.mean()
    return tile / (tile.std() + 1e-6)


def _cell_colors(rng, idx, colors, jitter):
    n = idx.max() + 1
    c = palette_pick(rng, colors, n) * rng.uniform(1 - jitter, 1 + jitter, size=(n, 1)).astype(np.float32)
    return c[idx]


def slabs(rng, size, res, a):
    s = max(4, int(round(a["scale"] * res)))
    s = size // max(1, round(size / s))  # keep the tile periodic
    ys, xs = np.mgrid[0:size, 0:size]
    slab = (ys // s) * (size // s + 1) + (xs // s)
    img = _cell_colors(rng, slab, a["colors"], 0.04)
    joint = ((xs % s) < max(1, res * 0.008)) | ((ys % s) < max(1, res * 0.008))
    img[joint] *= 0.55
    grain = band_noise(rng, size, 0.004 * res)
    stains = fft_noise(rng, size, 0.5 * res)
    img += (6.0 * grain + 8.0 * stains)[..., None] * a["contrast"]
    return img


def aggregate(rng, size, res, a):
    idx, d1, d2 = voronoi(rng, size, max(2.0, a["scale"] * res))
    img = _cell_colors(rng, idx, a["colors"], 0.10)
    rim = np.clip((d2 - d1) / max(1.0, 0.25 * a["scale"] * res), 0, 1)
    img *= (0.55 + 0.45 * rim)[..., None]
    s = size // max(1, round(size / (1.2 * res)))
    ys, xs = np.mgrid[0:size, 0:size]
    joint = ((xs % s) < max(1, res * 0.008)) | ((ys % s) < max(1, res * 0.008))
    img[joint] *= 0.6
    img += (8.0 * fft_noise(rng, size, 0.6 * res))[..., None] * a["contrast"]
    return img


def bricks(rng, size, res, a):
    length = a["scale"] * res
    nx = max(1, round(size / length))
    length = size / nx
    height = length / 2.0
    ny = max(1, round(size / height))
    height = size / ny
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float32)
    row = np.floor(ys / height).astype(int)
    shift = (row % 2) * 0.5 * length
    col = np.floor(((xs + shift) % size) / length).astype(int)
    brick = row * (nx + 1) + col
    img = _cell_colors(rng, brick, a["colors"], 0.08)
    fx = ((xs + shift) % size) % length
    fy = ys % height
    m = max(1.0, 0.01 * res)
    mortar = (fx < m) | (fy < m)
    img[mortar] = np.asarray(a.get("mortar", [140, 140, 140]), np.float32)
    edge = np.minimum(np.minimum(fx, length - fx), np.minimum(fy, height - fy))
    img *= (0.85 + 0.15 * np.clip(edge / (3 * m), 0, 1))[..., None]  # worn, darker edges
    img += (7.0 * band_noise(rng, size, 0.006 * res))[..., None] * a["contrast"]
    return img


def chips(rng, size, res, a):
    cell = max(2.0, a["scale"] * res * 0.5)
    i1, d1a, d2a = voronoi(rng, size, cell, stretch=(2.5, 1.0))
    i2, d1b, d2b = voronoi(rng, size, cell, stretch=(1.0, 2.5))
    pick = fft_noise(rng, size, 0.1 * res) > 0
    c1 = _cell_colors(rng, i1, a["colors"], 0.15)
    c2 = _cell_colors(rng, i2, a["colors"], 0.15)
    img = np.where(pick[..., None], c1, c2)
    rim = np.where(pick, d2a - d1a, d2b - d1b)
    img *= (0.45 + 0.55 * np.clip(rim / (0.5 * cell), 0, 1))[..., None]
    img += (10.0 * fft_noise(rng, size, 0.3 * res))[..., None] * a["contrast"]
    return img


def blades(rng, size, res, a):
    colors = np.asarray(a["colors"], np.float32)
    base = colors[0] * (1.0 + 0.12 * fft_noise(rng, size, 0.4 * res))[..., None]
    length = max(3, int(round(a["scale"] * res)))
    acc = np.zeros((size, size), np.float32)
    for angle in np.linspace(0, np.pi, 6, endpoint=False):
        k = np.zeros((2 * length + 1, 2 * length + 1), np.float32)
        c = length
        dx, dy = np.cos(angle) * length, np.sin(angle) * length
        cv2.line(k, (int(round(c - dx)), int(round(c - dy))), (int(round(c + dx)), int(round(c + dy))), 1.0, 1)
        k /= k.sum()
        sparse = (rng.random((size, size)) < 0.02).astype(np.float32) * rng.normal(size=(size, size)).astype(np.float32)
        padded = np.pad(sparse, length, mode="wrap")  # periodic convolution
        acc += cv2.filter2D(padded, -1, k)[length:-length, length:-length]
    acc /= acc.std() + 1e-6
    light = colors[2] - colors[0]
    dark = colors[1] - colors[0]
    img = base + np.clip(acc, 0, None)[..., None] * light * 0.6 + np.clip(-acc, 0, None)[..., None] * (-dark) * -0.6
    dry = np.clip(fft_noise(rng, size, 0.8 * res) - 1.0, 0, None)  # dry, yellowish patches
    img += dry[..., None] * (colors[3] - colors[0]) * a["contrast"]
    return img


def rocks(rng, size, res, a):
    idx, d1, d2 = voronoi(rng, size, max(3.0, a["scale"] * res))
    img = _cell_colors(rng, idx, a["colors"], 0.10)
    radius = np.clip((d2 - d1) / max(1.0, 0.5 * a["scale"] * res), 0, 1)
    img *= (0.25 + 0.75 * np.sqrt(radius))[..., None]  # rounded stones, deep shadows between them
    veins = np.abs(band_noise(rng, size, 0.01 * res)) < 0.08
    img[veins] *= 0.8
    img += (6.0 * band_noise(rng, size, 0.005 * res))[..., None] * a["contrast"]
    return img


def foliage(rng, size, res, a):
    idx, d1, d2 = voronoi(rng, size, max(2.0, a["scale"] * res * 0.6), stretch=(1.6, 1.0))
    img = _cell_colors(rng, idx, a["colors"], 0.2)
    leaf = np.clip((d2 - d1) / max(1.0, 0.2 * a["scale"] * res), 0, 1)
    depth = fft_noise(rng, size, 0.25 * res)  # clumps and deep gaps between branches
    shade = np.clip(0.85 + 0.25 * depth, 0.35, 1.25) * (0.75 + 0.25 * leaf)
    img *= shade[..., None] * a["contrast"]
    return img


def soil(rng, size, res, a):
    colors = np.asarray(a["colors"], np.float32)
    n = fft_noise(rng, size, 0.15 * res, beta=1.5)
    img = colors[0] + n[..., None] * (colors[2] - colors[1]) * 0.5 * a["contrast"]
    idx, d1, _ = voronoi(rng, size, max(3.0, a["scale"] * res * 3))
    stones = d1 < max(1.0, 0.3 * a["scale"] * res)
    img[stones] = _cell_colors(rng, idx, [[110, 120, 130], [90, 100, 110]], 0.1)[stones]
    img += (5.0 * band_noise(rng, size, 0.004 * res))[..., None]
    return img


def sand(rng, size, res, a):
    """Wind-rippled sand: fine grain over ripples `scale` m apart (crests run across a random
    direction, bent by low-frequency noise), periodic like every tile."""
    colors = np.asarray(a["colors"], np.float32)
    periods = max(1, int(round(size / max(2.0, a["scale"] * res))))
    ang = rng.uniform(0, np.pi)
    m, n = int(round(periods * np.cos(ang))), int(round(periods * np.sin(ang)))
    if m == 0 and n == 0:
        m = periods
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float32)
    phase = 2 * np.pi * (m * xs + n * ys) / size + 2.0 * fft_noise(rng, size, 0.5 * res)
    ripple = np.sin(phase) + 0.35 * np.sin(2 * phase + 1.0)  # asymmetric crests
    tone = fft_noise(rng, size, 0.3 * res, beta=1.5)
    img = colors[0] + tone[..., None] * (colors[2] - colors[1]) * 0.5
    img *= (1.0 + 0.08 * a["contrast"] * ripple)[..., None]
    grain = band_noise(rng, size, max(1.0, 0.002 * res))
    img += (6.0 * a["contrast"] * grain)[..., None]
    return img


GENERATORS = {
    "slabs": slabs,
    "aggregate": aggregate,
    "bricks": bricks,
    "chips": chips,
    "blades": blades,
    "rocks": rocks,
    "foliage": foliage,
    "soil": soil,
    "sand": sand,
}


# Colours a pattern's generator reads by index (the others pick from any non-empty palette).
MIN_COLORS = {"blades": 4, "soil": 3, "sand": 3}


def terrain_tile(appearance, size, res, seed):
    """A seamless uint8 BGR tile of one terrain (`appearance` is the terrain's appearance mapping)."""
    rng = np.random.default_rng(seed)
    img = GENERATORS[appearance["pattern"]](rng, size, res, appearance)
    if appearance.get("image"):
        detail = skimage_detail(appearance["image"], size, res, appearance["scale"])
        img *= (1.0 + 0.25 * appearance.get("image_weight", 0.3) * detail)[..., None]
    return np.clip(img, 0, 255).astype(np.uint8)


def leaves_tile(overlay, size, res, seed):
    """Fallen leaves: (colour tile uint8 BGR, rank tile float32 in [0, 1], 2 where no leaf).

    A region with leaf density d shows the leaves whose rank is below d, so one tile serves every
    density and denser regions contain the leaves of sparser ones."""
    rng = np.random.default_rng(seed)
    color = np.zeros((size, size, 3), np.uint8)
    rank = np.full((size, size), 2.0, np.float32)
    leaf_px = max(3.0, overlay["scale"] * res)
    n = int(1.6 * size * size / (leaf_px * leaf_px * 0.5))
    cols = palette_pick(rng, overlay["colors"], n) * rng.uniform(0.8, 1.15, size=(n, 1))
    ranks = np.sort(rng.random(n))[::-1]  # draw high ranks first so low-rank leaves stay on top
    centres = rng.uniform(0, size, size=(n, 2))
    axes = np.stack([rng.uniform(0.35, 0.6, n) * leaf_px, rng.uniform(0.15, 0.3, n) * leaf_px], axis=1)
    angles = rng.uniform(0, 180, n)
    for i in range(n):
        cx, cy = centres[i]
        ax = (int(round(axes[i, 0])), max(1, int(round(axes[i, 1]))))
        c = tuple(int(v) for v in np.clip(cols[i], 0, 255))
        # Draw wrapped copies near the edges so the tile stays seamless.
        for ox in (0, -size, size) if (cx < leaf_px or cx > size - leaf_px) else (0,):
            for oy in (0, -size, size) if (cy < leaf_px or cy > size - leaf_px) else (0,):
                centre = (int(round(cx + ox)), int(round(cy + oy)))
                cv2.ellipse(color, centre, ax, angles[i], 0, 360, c, -1)
                cv2.ellipse(rank, centre, ax, angles[i], 0, 360, float(ranks[i]), -1)
    return color, rank
