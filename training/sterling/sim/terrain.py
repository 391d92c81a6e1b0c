"""The terrain library (config/terrains.yaml): appearance and feel of each terrain."""
import copy
import dataclasses
import hashlib
import json
import os
from typing import Dict, List, Tuple

import numpy as np

from ..config import ConfigError, Section, load_yaml, resolve_config
from . import textures

PATTERNS = set(textures.GENERATORS)


@dataclasses.dataclass(frozen=True)
class Feel:
    """How a terrain feels to the robot (see the comments in config/terrains.yaml for units)."""

    vibration: Tuple[Tuple[float, float, float], ...]  # (freq Hz, bandwidth Hz, rms m/s^2 at 1 m/s)
    impulse_rate: float
    impulse_gain: float
    periodic_spacing: float  # m, 0 = none
    periodic_gain: float
    unevenness: float
    compliance: float
    sinkage_mean: float
    sinkage_std: float
    resistance: float
    slip: float
    contact_loss: float
    drag: float
    wheel_slip: float
    speed_exponent: float = 1.0


@dataclasses.dataclass
class Terrain:
    id: int
    name: str
    appearance: dict
    feel: Feel


class TerrainLibrary:
    """Terrains by name and id (ids follow the file's order) plus visual overlays."""

    def __init__(self, path=None):
        self.path = resolve_config(path or "terrains")
        raw = load_yaml(self.path)
        self.source = copy.deepcopy(raw)  # the file's mapping, as read (World.shared compares it)
        data = Section(raw, self.path)
        terrains = data.section("terrains")
        if not terrains.data:
            raise terrains.error("terrains", "no terrain defined")
        self.terrains: List[Terrain] = []
        for i, name in enumerate(terrains.data):
            t = terrains.section(name)
            self.terrains.append(Terrain(i, name, _appearance(t.section("appearance")), _feel(t.section("feel"))))
            t.reject_unknown()
        if len(self.terrains) > 250:
            raise terrains.error("terrains", "at most 250 terrains (ids are uint8)")
        overlays = data.section("overlays", {})
        self.overlays: Dict[str, dict] = {}
        for name in overlays.data:
            o = overlays.section(name)
            self.overlays[name] = {
                "colors": _colors(o, "colors"),
                "scale": o.number("scale", lo=1e-3, hi=5.0),
            }
            o.reject_unknown()
        data.reject_unknown()
        self._by_name = {t.name: t for t in self.terrains}

    @property
    def names(self):
        return [t.name for t in self.terrains]

    def __getitem__(self, key):
        if isinstance(key, (int, np.integer)):
            return self.terrains[int(key)]
        if key not in self._by_name:
            raise KeyError(f"unknown terrain {key!r} (known: {', '.join(self.names)})")
        return self._by_name[key]

    def __contains__(self, name):
        return name in self._by_name

    def digest(self):
        """Hash of the library's content (keys texture caches)."""
        blob = json.dumps([[t.name, t.appearance, dataclasses.asdict(t.feel)] for t in self.terrains] +
                          [self.overlays], sort_keys=True)
        return hashlib.sha1(blob.encode()).hexdigest()[:16]

    def tile(self, name, size, res, seed, appearance=None):
        """A seamless texture tile of a terrain (uint8 BGR), cached on disk by content; `appearance`
        replaces the terrain's own (a world's appearance domain, sim.appearance)."""
        t = self[name]
        a = t.appearance if appearance is None else appearance
        return _cached(("tile", t.name, a, size, res, seed), lambda: textures.terrain_tile(a, size, res, seed))

    def overlay_tile(self, name, size, res, seed):
        if name not in self.overlays:
            raise KeyError(f"unknown overlay {name!r} (known: {', '.join(self.overlays) or 'none'})")
        o = self.overlays[name]
        return _cached(("overlay", name, o, size, res, seed), lambda: textures.leaves_tile(o, size, res, seed))


def _colors(sec, key):
    v = sec.raw(key)
    if (not isinstance(v, list) or not v or
            not all(isinstance(c, list) and len(c) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 <= x <= 255 for x in c)
                    for c in v)):
        raise sec.error(key, "expected a list of [b, g, r] colours with values in 0-255")
    return [[float(x) for x in c] for c in v]


def _appearance(a):
    out = {
        "pattern": a.string("pattern", choices=PATTERNS),
        "colors": _colors(a, "colors"),
        "scale": a.number("scale", lo=1e-3, hi=10.0),
        "contrast": a.number("contrast", 1.0, lo=0.0, hi=5.0),
    }
    need = textures.MIN_COLORS.get(out["pattern"], 1)
    if len(out["colors"]) < need:
        raise a.error("colors", f"pattern {out['pattern']!r} needs at least {need} colours, got {len(out['colors'])}")
    if a.has("mortar"):
        out["mortar"] = a.vector("mortar", 3, lo=0, hi=255)
    if a.has("image"):
        out["image"] = a.string("image", choices=set(textures.SKIMAGE_IMAGES))
        out["image_weight"] = a.number("image_weight", 0.3, lo=0.0, hi=1.0)
    a.reject_unknown()
    return out


def _feel(f):
    vib = f.list("vibration", [])
    bands = []
    for k, band in enumerate(vib):
        if (not isinstance(band, list) or len(band) != 3 or
                not all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 <= x < float("inf") for x in band)
                or band[0] <= 0 or band[1] <= 0):
            raise f.error(f"vibration[{k}]", "expected [freq Hz > 0, bandwidth Hz > 0, rms m/s^2 >= 0]")
        bands.append(tuple(float(x) for x in band))
    periodic = f.section("periodic", {})
    spacing = periodic.number("spacing", 0.0, lo=0.0, hi=100.0)
    pgain = periodic.number("gain", 0.0, lo=0.0, hi=100.0)
    periodic.reject_unknown()
    feel = Feel(
        vibration=tuple(bands),
        impulse_rate=f.number("impulse_rate", 0.0, lo=0.0, hi=100.0),
        impulse_gain=f.number("impulse_gain", 0.0, lo=0.0, hi=100.0),
        periodic_spacing=spacing,
        periodic_gain=pgain,
        unevenness=f.number("unevenness", 0.0, lo=0.0, hi=0.5),
        compliance=f.number("compliance", 0.0, lo=0.0, hi=1.0),
        sinkage_mean=f.number("sinkage_mean", 0.0, lo=0.0, hi=0.5),
        sinkage_std=f.number("sinkage_std", 0.0, lo=0.0, hi=0.5),
        resistance=f.number("resistance", 0.0, lo=0.0, hi=100.0),
        slip=f.number("slip", 0.0, lo=0.0, hi=0.5),
        contact_loss=f.number("contact_loss", 0.0, lo=0.0, hi=1.0),
        drag=f.number("drag", 0.0, lo=0.0, hi=0.9),
        wheel_slip=f.number("wheel_slip", 0.0, lo=0.0, hi=1.0),
        speed_exponent=f.number("speed_exponent", 1.0, lo=0.0, hi=4.0),
    )
    f.reject_unknown()
    return feel


_MEMORY_CACHE = {}


def cache_dir():
    return os.environ.get("STERLING_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "sterling"))


def _generator_version():
    """Hash of the texture generators' source: a changed generator never reuses old tiles."""
    with open(textures.__file__, "rb") as f:
        return hashlib.sha1(f.read()).hexdigest()[:12]


_VERSION = _generator_version()


def _cached(key, make):
    """Texture tiles are deterministic in their key: keep them in memory and on disk."""
    digest = hashlib.sha1(json.dumps([_VERSION, key], sort_keys=True, default=str).encode()).hexdigest()[:20]
    if digest in _MEMORY_CACHE:
        return _MEMORY_CACHE[digest]
    path = os.path.join(cache_dir(), "textures", f"{digest}.npz")
    value = None
    if os.path.exists(path):
        try:
            with np.load(path) as z:
                value = tuple(z[f"a{i}"] for i in range(len(z.files)))
            value = value[0] if len(value) == 1 else value
        except (OSError, ValueError, KeyError):
            value = None  # a damaged cache entry is regenerated
    if value is None:
        value = make()
        arrays = value if isinstance(value, tuple) else (value,)
        try:
            from ..io import atomic_path

            with atomic_path(path) as tmp:
                with open(tmp, "wb") as fh:
                    np.savez(fh, **{f"a{i}": a for i, a in enumerate(arrays)})
        except OSError:
            pass  # a read-only home is fine: the cache is only a speed-up
    _MEMORY_CACHE[digest] = value
    return value
