"""Simulated worlds (config/worlds/*.yaml): terrain regions, obstacles, evaluation set-up.

A world is flat. Its terrain label map and its ground texture are rasterised once; the camera
renders the texture through the core's ground-plane model, the IPT model reads the label under the
robot. Obstacles are boxes: the laser scanner sees them; the camera sees only their footprint (a
flat renderer cannot draw their sides: a documented limitation).
"""
import copy
import dataclasses
import os
from typing import Dict, List, Optional

import cv2
import numpy as np

import sterling._core as core

from ..config import ConfigError, Section, load_yaml, resolve_config
from .appearance import AppearanceShift
from .feel_shift import FeelShift
from .terrain import TerrainLibrary
from .textures import fft_noise


# Peak memory of building a world's rasters per texture pixel (texture, region index, edge noise,
# label map), measured: a 76 x 76 m texture at 100 px/m (58 Mpx) took 0.97 GB above the interpreter's
# 0.16 GB (`/usr/bin/time -f %M`, 2026-12-17).
BYTES_PER_TEXTURE_PIXEL = 17


def _physical_memory():
    """Bytes of RAM of this machine, 0 when unknown."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


@dataclasses.dataclass
class Region:
    name: str
    terrain: str
    polygon: np.ndarray  # (n, 2) m, world frame
    leaves: float  # fallen-leaf density in [0, 1]
    shadows: float  # static tree-shadow density in [0, 1]
    feel: FeelShift = FeelShift()  # how this region's ground differs from its terrain's usual feel

    @property
    def area(self):
        x, y = self.polygon[:, 0], self.polygon[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))

    def contains(self, x, y, margin=0.0):
        """Point inside the polygon and at least `margin` m from its edges."""
        poly = self.polygon.astype(np.float32).reshape(-1, 1, 2)
        d = cv2.pointPolygonTest(poly, (float(x), float(y)), margin > 0)
        return d >= margin if margin > 0 else d >= 0


@dataclasses.dataclass
class Obstacle:
    name: str
    center: np.ndarray  # m
    size: np.ndarray  # (length, width) m
    yaw: float  # rad

    def corners(self):
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        hx, hy = self.size / 2.0
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return self.center + local @ np.array([[c, s], [-s, c]])

    def distance(self, x, y):
        """Distance (m) from a point to the box, 0 inside."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx, dy = x - self.center[0], y - self.center[1]
        lx, ly = abs(c * dx + s * dy) - self.size[0] / 2, abs(-s * dx + c * dy) - self.size[1] / 2
        return float(np.hypot(max(lx, 0.0), max(ly, 0.0)))


@dataclasses.dataclass
class Evaluation:
    start: np.ndarray  # (x, y, yaw)
    goal: np.ndarray  # (x, y)
    goal_tolerance: float
    start_noise: np.ndarray  # (x, y, yaw) std
    preferences: Dict[str, List[List[str]]]  # variant -> tiers, most preferred first (a tier = a tie)

    def rank(self, variant="default"):
        """terrain name -> tier index (0 = most preferred)."""
        return {name: i for i, tier in enumerate(self.preferences[variant]) for name in tier}


class World:
    def __init__(self, path, library: Optional[TerrainLibrary] = None):
        self.path = resolve_config(path, "worlds")
        self.library = library or TerrainLibrary()
        merged = self._with_base(self.path)
        # What this World was built from (World.shared compares it): the world file with its base, and
        # the terrain library's file.
        self._source = (self.path, copy.deepcopy(merged), self.library.path, self.library.source)
        d = Section(merged, self.path)
        self.name = d.string("name")
        # The name names output files (gallery's NAME.png, a benchmark's env_NAME.png): one plain file name.
        if not self.name or self.name.startswith(".") or os.path.sep in self.name or "\0" in self.name:
            raise d.error("name", f"expected a plain file name (no '/', not starting with '.'), got {self.name!r}")
        self.base = d.raw("base", None)  # the world file whose layout this one shares, if any
        # An appearance domain (sterling.sim.appearance): the same terrains, looking different.
        self.appearance = AppearanceShift.parse(d.section("appearance")) if d.has("appearance") else AppearanceShift()
        # A feel domain (sterling.sim.feel_shift): the same terrains, feeling different (world-wide).
        self.feel_shift = FeelShift.parse(d.section("feel")) if d.has("feel") else FeelShift()
        ext = d.vector("extent", 4)
        if ext[2] <= ext[0] or ext[3] <= ext[1]:
            raise d.error("extent", f"expected [x_min, y_min, x_max, y_max] with max > min, got {ext}")
        self.x_min, self.y_min, self.x_max, self.y_max = ext
        self.texture_resolution = d.number("texture_resolution", 100.0, lo=5.0, hi=400.0)
        self.label_resolution = d.number("label_resolution", 20.0, lo=1.0, hi=200.0)
        self.tile_size = d.number("tile_size", 1024, lo=64, hi=4096, integer=True)
        self.seed = d.number("seed", 0, lo=0, integer=True)
        self.boundary_noise = d.number("boundary_noise", 0.05, lo=0.0, hi=2.0)
        # The default terrain continues this far beyond the extent in the camera's view, so the robot
        # never looks into a void near the world's edge (the label map covers the extent only).
        self.margin = d.number("margin", 8.0, lo=0.0, hi=100.0)
        default = d.string("default_terrain")
        if default not in self.library:
            raise d.error("default_terrain", f"unknown terrain {default!r} (known: {', '.join(self.library.names)})")
        self.default_terrain = default
        w = (self.x_max - self.x_min + 2 * self.margin) * self.texture_resolution
        h = (self.y_max - self.y_min + 2 * self.margin) * self.texture_resolution
        if max(w, h) > 32000:
            raise d.error("texture_resolution", f"the texture would be {w:.0f} x {h:.0f} px; at most 32000 per side")
        need, have = w * h * BYTES_PER_TEXTURE_PIXEL, _physical_memory()
        if have and need > have:  # cannot be built here (a 1 Gpx world ended in cv2's "Insufficient memory")
            raise d.error("texture_resolution",
                          f"the texture would be {w:.0f} x {h:.0f} px, about {need / 2**30:.1f} GiB to build, and "
                          f"this machine has {have / 2**30:.1f} GiB: lower texture_resolution or the extent")
        self.regions = [self._region(d, i, r) for i, r in enumerate(d.list("regions", []))]
        self.trail = None  # a procedural trail (sterling.sim.trail): its regions paint under the listed ones
        if d.has("trail"):
            from .trail import trail_regions

            generated, self.trail = trail_regions(self, d.section("trail"))
            self.regions = [Region(g["name"], g["terrain"], g["polygon"], 0.0, 0.0) for g in generated] + self.regions
        if len(self.regions) > 255:  # the region raster is uint8, 0 = the default terrain
            raise d.error("trail" if self.trail else "regions", f"{len(self.regions)} regions; at most 255" +
                          (" (shorter stretches or fewer forks)" if self.trail else ""))
        self.obstacles = [self._obstacle(d, i, o) for i, o in enumerate(d.list("obstacles", []))]
        self.evaluation = self._evaluation(d.section("evaluation")) if d.has("evaluation") else None
        d.reject_unknown()
        self._fine = None
        self._texture = None

    @classmethod
    def shared(cls, spec):
        """The World of `spec` (a name or a path), kept for the next call in this process while the
        files it is built from say the same: the jobs one worker process runs (a bag of `simulate`, a
        trial of `benchmark` or `calibrate`) reuse its ground texture and label raster instead of
        building them again per job (campus: 6.4 s per texture, measured 2026-12-18, 44 % of the CPU
        of a 75 s bag's simulation). A World does not change once built (texture and rasters are
        caches), so sharing it changes no result. One World is kept (the last asked for), so a
        process holds at most one texture between jobs, whatever number of worlds it goes through."""
        world = cls(spec)  # parsing only (the texture and rasters are built when first used)
        cached = World._shared_world
        if cached is not None and cached._source == world._source:
            return cached
        World._shared_world = world
        return world

    _shared_world = None

    # --- parsing ---------------------------------------------------------------------------------
    @staticmethod
    def _with_base(path):
        """The world file's mapping; with `base: WORLD`, the base world's mapping under this file's keys
        (the same regions, obstacles and evaluation unless this file gives its own)."""
        data = load_yaml(path)
        base = data.get("base")
        if base is None:
            return data
        if not isinstance(base, str):
            raise ConfigError(path, "base", f"expected a world name or file, got {base!r}")
        base_path = resolve_config(base, "worlds", relative_to=os.path.dirname(os.path.abspath(path)))
        try:
            merged = load_yaml(base_path)
        except ConfigError as e:
            raise ConfigError(path, "base", f"{base}: {e}") from None
        if "base" in merged:
            raise ConfigError(path, "base", f"{base} has a base of its own (one level only)")
        merged.update(data)
        return merged

    def _region(self, d, i, raw):
        r = Section(raw, self.path, f"regions[{i}]")
        terrain = r.string("terrain")
        if terrain not in self.library:
            raise r.error("terrain", f"unknown terrain {terrain!r} (known: {', '.join(self.library.names)})")
        pts = r.list("polygon")
        if len(pts) < 3 or not all(isinstance(p, list) and len(p) == 2 and
                                   all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p) for p in pts):
            raise r.error("polygon", "expected a list of at least 3 [x, y] points")
        # Finite and within 1000 km of the origin: the rasteriser works in int32 pixel units
        # (NaN drew nothing, 1e12 wrapped round), and no world is larger.
        if not all(abs(float(v)) <= 1e6 for p in pts for v in p):  # NaN fails too; float() takes any YAML int
            raise r.error("polygon", "coordinates must be finite numbers of at most 1e6 m")
        region = Region(r.string("name", f"region{i}"), terrain, np.array(pts, float),
                        r.number("leaves", 0.0, lo=0.0, hi=1.0), r.number("shadows", 0.0, lo=0.0, hi=1.0),
                        FeelShift.parse(r.section("feel")) if r.has("feel") else FeelShift())
        if region.area <= 0:
            raise r.error("polygon", "the polygon has zero area")
        if region.leaves > 0 and "leaves" not in self.library.overlays:
            raise r.error("leaves", f"{self.library.path} defines no 'leaves' overlay to draw them with")
        r.reject_unknown()
        return region

    def _obstacle(self, d, i, raw):
        o = Section(raw, self.path, f"obstacles[{i}]")
        ob = Obstacle(o.string("name", f"obstacle{i}"), np.array(o.vector("center", 2)),
                      np.array(o.vector("size", 2, lo=0.01)), np.deg2rad(o.number("yaw_deg", 0.0)))
        o.reject_unknown()
        return ob

    def _evaluation(self, e):
        start = np.array(e.vector("start", 3))
        goal = np.array(e.vector("goal", 2))
        for key, p in (("start", start), ("goal", goal)):  # the obstacles are parsed before the evaluation
            if not self.inside(p[0], p[1]):
                raise e.error(key, f"{p[:2].tolist()} is outside the world's extent")
            hit = next((o for o in self.obstacles if o.distance(p[0], p[1]) <= 0.0), None)
            if hit is not None:
                raise e.error(key, f"{p[:2].tolist()} is inside obstacle {hit.name!r}")
        start[2] = np.deg2rad(start[2])
        noise = np.array(e.vector("start_noise", 3, [0.3, 0.3, 10.0], lo=0.0))
        noise[2] = np.deg2rad(noise[2])
        raw = e.raw("preferences")
        variants = raw if isinstance(raw, dict) else {"default": raw}
        if not variants:
            raise e.error("preferences", "expected a list of terrain names or a mapping of variants, got {}")
        prefs = {}
        for variant, tiers in variants.items():
            key = "preferences" if not isinstance(raw, dict) else f"preferences.{variant}"
            if not isinstance(tiers, list) or not tiers:
                raise e.error(key, "expected a list of terrain names, most preferred first ([a, b] = a tie)")
            out, seen = [], set()
            for tier in tiers:
                tier = tier if isinstance(tier, list) else [tier]
                for name in tier:
                    if not isinstance(name, str):
                        raise e.error(key, f"expected terrain names (a tier is a list of names), got {name!r}")
                    if name not in self.library:
                        raise e.error(key, f"unknown terrain {name!r}")
                    if name in seen:
                        raise e.error(key, f"terrain {name!r} is ranked twice")
                    seen.add(name)
                out.append(list(tier))
            prefs[str(variant)] = out
        ev = Evaluation(start, goal, e.number("goal_tolerance", 0.5, lo=0.05), noise, prefs)
        e.reject_unknown()
        return ev

    # --- geometry --------------------------------------------------------------------------------
    @property
    def size(self):
        return self.x_max - self.x_min, self.y_max - self.y_min

    def inside(self, x, y, margin=0.0):
        return (self.x_min + margin <= x <= self.x_max - margin) and (self.y_min + margin <= y <= self.y_max - margin)

    def obstacle_distance(self, x, y):
        return min((o.distance(x, y) for o in self.obstacles), default=float("inf"))

    def is_free(self, x, y, margin=0.0):
        return self.inside(x, y, margin) and self.obstacle_distance(x, y) > margin

    def regions_of(self, terrain):
        return [r for r in self.regions if r.terrain == terrain]

    @property
    def terrains_present(self):
        names = {self.default_terrain} | {r.terrain for r in self.regions}
        return [n for n in self.library.names if n in names]

    # --- rasters ---------------------------------------------------------------------------------
    @property
    def tex_x_min(self):
        return self.x_min - self.margin

    @property
    def tex_y_max(self):
        return self.y_max + self.margin

    def _world_to_px(self, pts, res):
        """World points -> pixels of the texture raster (which includes the margin)."""
        pts = np.asarray(pts, float)
        return np.stack([(pts[:, 0] - self.tex_x_min) * res, (self.tex_y_max - pts[:, 1]) * res], axis=1)

    def _fine_regions(self):
        """Region index per texture pixel (0 = background, k + 1 = regions[k]), edges roughened."""
        if self._fine is not None:
            return self._fine
        res = self.texture_resolution
        h = int(round((self.y_max - self.y_min + 2 * self.margin) * res))
        w = int(round((self.x_max - self.x_min + 2 * self.margin) * res))
        idx = np.zeros((h, w), np.uint8)
        for k, r in enumerate(self.regions):
            px = np.round(self._world_to_px(r.polygon, res) * 16).astype(np.int32)  # 4 fractional bits
            cv2.fillPoly(idx, [px.reshape(-1, 1, 2)], k + 1, lineType=cv2.LINE_8, shift=4)
        if self.boundary_noise > 0 and self.regions:
            rng = np.random.default_rng(self.seed + 1000)
            n = 256  # low-resolution displacement field, smooth over about 1/40 of the world
            dx = cv2.resize(fft_noise(rng, n, max(2.0, n / 40)), (w, h), interpolation=cv2.INTER_CUBIC)
            dy = cv2.resize(fft_noise(rng, n, max(2.0, n / 40)), (w, h), interpolation=cv2.INTER_CUBIC)
            amp = self.boundary_noise * res
            # In bands of rows (the same pixels as one remap: nearest-neighbour lookups of one source),
            # so a large world does not hold four full-size float maps at once.
            out = np.empty_like(idx)
            gx = np.arange(w, dtype=np.float32)[None, :]
            for r0 in range(0, h, 1024):
                r1 = min(h, r0 + 1024)
                gy = np.arange(r0, r1, dtype=np.float32)[:, None]
                mx = np.ascontiguousarray(gx + amp * dx[r0:r1])
                my = np.ascontiguousarray(gy + amp * dy[r0:r1])
                out[r0:r1] = cv2.remap(idx, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
            idx = out
        self._fine = idx
        return idx

    def _region_terrain_lut(self):
        """Region index (0 = background) -> terrain id; built once (the simulator asks every step)."""
        if getattr(self, "_lut", None) is None:
            lut = np.zeros(256, np.uint8)
            lut[0] = self.library[self.default_terrain].id
            for k, r in enumerate(self.regions):
                lut[k + 1] = self.library[r.terrain].id
            self._lut = lut
        return self._lut

    def _region_index(self, x, y):
        """Region index of the (edge-roughened) raster at a world point; 0 outside the raster too."""
        fine = self._fine_regions()
        c = int((x - self.tex_x_min) * self.texture_resolution)
        r = int((self.tex_y_max - y) * self.texture_resolution)
        return int(fine[r, c]) if 0 <= r < fine.shape[0] and 0 <= c < fine.shape[1] else 0

    def label_at(self, x, y):
        """Terrain id under a world point (the default terrain outside the world)."""
        return int(self._region_terrain_lut()[self._region_index(x, y)])

    def labels_at(self, xy):
        """Terrain ids under world points (n, 2), vectorised label_at."""
        fine = self._fine_regions()
        xy = np.asarray(xy, float).reshape(-1, 2)
        c = ((xy[:, 0] - self.tex_x_min) * self.texture_resolution).astype(np.int64)
        r = ((self.tex_y_max - xy[:, 1]) * self.texture_resolution).astype(np.int64)
        ok = (r >= 0) & (r < fine.shape[0]) & (c >= 0) & (c < fine.shape[1])
        k = np.zeros(len(xy), np.int64)
        k[ok] = fine[r[ok], c[ok]]
        return self._region_terrain_lut()[k].astype(int)

    def ground_at(self, x, y):
        """(terrain id, Feel) under a world point: the terrain's feel under the world's and the
        region's feel shifts (built once per region: the simulator asks every step)."""
        k = self._region_index(x, y)
        feels = getattr(self, "_feels", None)
        if feels is None:
            feels = self._feels = {}
        if k not in feels:
            tid = int(self._region_terrain_lut()[k])
            shift = self.feel_shift.then(self.regions[k - 1].feel) if k > 0 else self.feel_shift
            feels[k] = (tid, shift.apply(self.library[tid].feel))
        return feels[k]

    def region_at(self, x, y):
        k = self._region_index(x, y)
        return self.regions[k - 1] if k > 0 else None

    def label_map(self, resolution=None):
        """(labels uint8 (h, w), resolution m/cell): terrain ids, north-up, row 0 at y_max."""
        res = resolution or self.label_resolution
        fine = self._fine_regions()
        step = self.texture_resolution / res
        h = int(round((self.y_max - self.y_min) * res))
        w = int(round((self.x_max - self.x_min) * res))
        off = int(round(self.margin * self.texture_resolution))
        rows = np.minimum(off + ((np.arange(h) + 0.5) * step).astype(int), fine.shape[0] - 1)
        cols = np.minimum(off + ((np.arange(w) + 0.5) * step).astype(int), fine.shape[1] - 1)
        return self._region_terrain_lut()[fine[np.ix_(rows, cols)]], 1.0 / res

    def texture(self):
        """The world's ground texture as a core.GroundTexture (built once, a few seconds)."""
        if self._texture is not None:
            return self._texture
        img = self.texture_image()
        self._texture = core.GroundTexture(img, self.texture_resolution, self.tex_x_min, self.tex_y_max)
        return self._texture

    def texture_image(self):
        """The ground texture (uint8 BGR) of the extent plus the margin, north-up."""
        res, T = self.texture_resolution, self.tile_size
        fine = self._fine_regions()
        h, w = fine.shape
        lut = self._region_terrain_lut()
        names = self.library.names
        present = sorted(set(lut[np.unique(fine)].tolist()))
        tiles = np.zeros((len(names), T, T, 3), np.uint8)
        for tid in present:
            tiles[tid] = self.library.tile(names[tid], T, res, seed=self.seed * 100 + tid,
                                           appearance=self.appearance.terrain_appearance(self.library[tid].appearance))
        rng = np.random.default_rng(self.seed + 7)
        offsets = rng.integers(0, T, size=(256, 2))  # per region: the same terrain differs between regions
        leaves = {r.leaves for r in self.regions if r.leaves > 0}
        leaf_color, leaf_rank = self.library.overlay_tile("leaves", T, res, seed=self.seed + 11) if leaves else (None, None)
        leaf_density = np.array([0.0] + [r.leaves for r in self.regions] + [0.0] * (255 - len(self.regions)), np.float32)
        shadow_density = np.array([0.0] + [r.shadows for r in self.regions] + [0.0] * (255 - len(self.regions)), np.float32)
        # Low-frequency albedo variation (wear, moisture) and static tree shadows, at low resolution.
        # (texture pixels are offset by the margin: tiles line up with world coordinates anyway)
        lo_w, lo_h = max(2, int(w / res * 2)), max(2, int(h / res * 2))
        n = 1 << int(np.ceil(np.log2(max(lo_w, lo_h, 8))))
        wear = cv2.resize(fft_noise(rng, n, n / 8)[:lo_h, :lo_w], (w, h), interpolation=cv2.INTER_LINEAR)
        n_s = 1 << int(np.ceil(np.log2(max(int(w / res * 4), int(h / res * 4), 8))))
        canopy = fft_noise(rng, n_s, n_s / 16)[: max(2, int(h / res * 4)), : max(2, int(w / res * 4))]
        canopy = cv2.resize(canopy, (w, h), interpolation=cv2.INTER_CUBIC)
        out = np.empty((h, w, 3), np.uint8)
        cols = np.arange(w)
        for r0 in range(0, h, 256):
            rows = np.arange(r0, min(h, r0 + 256))
            reg = fine[rows]
            tid = lut[reg]
            ty = (rows[:, None] + offsets[reg, 1]) % T
            tx = (cols[None, :] + offsets[reg, 0]) % T
            chunk = tiles[tid, ty, tx].astype(np.float32)
            if leaf_color is not None:
                ly, lx = rows[:, None] % T, cols[None, :] % T
                on = leaf_rank[ly, lx] < leaf_density[reg]
                chunk[on] = leaf_color[ly, lx][on]
            # Shadows cover a `density` fraction of the region: canopy noise above its quantile.
            sd, depth = self.appearance.shadows(shadow_density[reg], 0.55)  # (the sun: appearance.shadows)
            thr = np.where(sd > 0, _normal_quantile(1.0 - sd), np.inf)
            shade = 1.0 - depth * np.clip((canopy[rows] - thr) * 3.0, 0.0, 1.0)
            gain = (1.0 + 0.06 * wear[rows]) * shade
            out[rows] = np.clip(chunk * gain[..., None], 0, 255).astype(np.uint8)
        for ob in self.obstacles:  # footprint only (see the module docstring)
            px = np.round(self._world_to_px(ob.corners(), res)).astype(np.int32)
            cv2.fillPoly(out, [px.reshape(-1, 1, 2)], (45, 50, 55))
        return self.appearance.light(out, np.random.default_rng(self.seed + 13))


def _normal_quantile(p):
    from scipy.stats import norm

    return norm.ppf(np.clip(p, 1e-6, 1 - 1e-6)).astype(np.float32)
