"""A long procedural trail (issue 14, item 2: the paper's 3-mile semi-autonomous hike).

A world file's `trail` section lays out a serpentine trail (rows joined by half-circle turns,
gently winding) and paints it as regions: the trail surface in stretches of alternating terrains,
edge bands on both sides in alternating terrains, a hazard strip along the left side (seen in the
direction of travel) at a gap from the trail, and dead-end forks branching off to the right in the
trail's own surface. `TrailLayout` keeps the centreline and the forks, which the simulated operator
(`TrailOperator`) uses: the moving goal ahead on the trail, and the interventions.

Regions are painted in this order (later over earlier): edges, hazard, forks, trail surface, so the
main trail wins where a fork joins it.
"""
import dataclasses
import math
from typing import List, Optional

import numpy as np


@dataclasses.dataclass
class TrailSpec:
    origin: tuple            # m, start of the first row (x, y)
    rows: int                # straight-ish rows, alternating +x and -x
    row_length: float        # m, each row's length along x
    row_spacing: float       # m between rows (turn diameter)
    wiggle: float            # m, amplitude of the winding across each row
    wavelength: float        # m, wavelength of the winding
    width: float             # m, trail surface width
    surfaces: List[str]      # terrains of the trail surface, alternating by stretch
    stretch: tuple           # m, [min, max] length of a surface or edge stretch
    edges: List[str]         # terrains of the edge bands, alternating by stretch
    edge_width: float        # m
    hazard: str              # terrain of the hazard strip
    hazard_gap: float        # m from the trail's edge to the hazard strip
    hazard_width: float      # m
    forks: int               # dead-end branches to the right
    fork_length: float       # m
    fork_angle_deg: float    # deg between the branch and the trail
    seed: int

    @classmethod
    def parse(cls, t, library):
        def terrains(key, default):
            names = t.raw(key, default)
            names = names if isinstance(names, list) else [names]
            if not names:
                raise t.error(key, "expected at least one terrain name")
            for n in names:
                if not isinstance(n, str):
                    raise t.error(key, f"expected terrain names, got {n!r}")
                if n not in library:
                    raise t.error(key, f"unknown terrain {n!r} (known: {', '.join(library.names)})")
            return list(names)

        stretch = t.vector("stretch", 2, [40.0, 120.0], lo=2.0)
        if stretch[1] < stretch[0]:
            raise t.error("stretch", f"expected [min, max] with max >= min, got {stretch}")
        spec = cls(origin=tuple(t.vector("origin", 2)), rows=t.number("rows", 4, lo=1, hi=50, integer=True),
                   row_length=t.number("row_length", 240.0, lo=5.0), row_spacing=t.number("row_spacing", 30.0, lo=8.0),
                   wiggle=t.number("wiggle", 3.0, lo=0.0), wavelength=t.number("wavelength", 45.0, lo=5.0),
                   width=t.number("width", 2.2, lo=0.5, hi=10.0), surfaces=terrains("surfaces", ["dirt"]),
                   stretch=tuple(stretch), edges=terrains("edges", ["grass"]),
                   edge_width=t.number("edge_width", 1.5, lo=0.0, hi=10.0),
                   hazard=terrains("hazard", ["bush"])[0], hazard_gap=t.number("hazard_gap", 1.5, lo=0.0, hi=10.0),
                   hazard_width=t.number("hazard_width", 2.0, lo=0.1, hi=20.0),
                   forks=t.number("forks", 4, lo=0, hi=100, integer=True),
                   fork_length=t.number("fork_length", 20.0, lo=1.0), fork_angle_deg=t.number("fork_angle_deg", 35.0, lo=10.0, hi=80.0),
                   seed=t.number("seed", 0, lo=0, integer=True))
        if spec.wiggle * 2 + spec.width + 2 * (spec.edge_width + spec.hazard_gap + spec.hazard_width) >= spec.row_spacing:
            raise t.error("row_spacing", f"{spec.row_spacing} m is too small for the trail, its edges, wiggle and hazard")
        reach = spec.fork_length * math.sin(math.radians(spec.fork_angle_deg)) + spec.width
        if spec.forks and reach >= spec.row_spacing / 2.0:
            raise t.error("fork_length", f"a fork reaches {reach:.1f} m across, at least half the row spacing "
                                         f"({spec.row_spacing} m): it would join the next row (a shortcut)")
        if spec.forks and 4.0 * spec.width > spec.rows * spec.row_length:
            raise t.error("forks", "the trail is too short for forks")
        t.reject_unknown()
        return spec


@dataclasses.dataclass
class TrailLayout:
    centreline: np.ndarray   # (n, 2) m, every `step` m along the trail
    heading: np.ndarray      # (n,) rad
    step: float
    width: float
    forks: List[np.ndarray]  # each (m, 2): centreline of a branch from its junction
    fork_at: List[float]     # m along the trail of each junction
    hazard: str

    @property
    def length(self):
        return self.step * (len(self.centreline) - 1)

    def point_at(self, s):
        i = int(np.clip(round(s / self.step), 0, len(self.centreline) - 1))
        return self.centreline[i], float(self.heading[i])


def centreline(spec: TrailSpec, step=0.25):
    """(points (n, 2), heading (n,)): rows along +-x with a tapered sinusoidal winding, joined by
    half circles (diameter = row spacing) on alternate ends."""
    x0, y0 = spec.origin
    r = spec.row_spacing / 2.0
    pts = []
    for k in range(spec.rows):
        forward = k % 2 == 0
        u = np.arange(0.0, spec.row_length, step)
        taper = np.clip(np.minimum(u, spec.row_length - u) / 15.0, 0.0, 1.0) ** 2  # straight into the turns
        phase = 2.0 * np.pi * (u / spec.wavelength) + 1.3 * k
        y = y0 + k * spec.row_spacing + spec.wiggle * taper * np.sin(phase)
        x = x0 + (u if forward else spec.row_length - u)
        pts.append(np.stack([x, y], axis=1))
        if k + 1 < spec.rows:  # half circle to the next row, outward of this row's end
            xe = x0 + (spec.row_length if forward else 0.0)
            a = np.arange(0.0, np.pi, step / r)
            sign = 1.0 if forward else -1.0
            cx, cy = xe, y0 + k * spec.row_spacing + r
            pts.append(np.stack([cx + sign * r * np.sin(a), cy - r * np.cos(a)], axis=1))
    p = np.concatenate(pts)
    # Resample at a uniform step along the curve.
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    si = np.arange(0.0, s[-1], step)
    out = np.stack([np.interp(si, s, p[:, 0]), np.interp(si, s, p[:, 1])], axis=1)
    d = np.gradient(out, axis=0)
    return out, np.arctan2(d[:, 1], d[:, 0])


def _band(points, heading, lo, hi):
    """Polygon of the band between lateral offsets lo and hi (m, left positive) along a polyline."""
    n = np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    return np.concatenate([points + lo * n, (points + hi * n)[::-1]])


def _stretches(n_points, step, rng, lo, hi):
    """[(i0, i1), ...] covering 0..n-1 in stretches of random length in [lo, hi] m."""
    out, i = [], 0
    while i < n_points - 1:
        j = min(n_points - 1, i + max(2, int(rng.uniform(lo, hi) / step)))
        if n_points - 1 - j < int(lo / step):  # no short stub at the end
            j = n_points - 1
        out.append((i, j))
        i = j
    return out


def build(spec: TrailSpec, step=0.25):
    """(regions as dicts {name, terrain, polygon}, TrailLayout)."""
    rng = np.random.default_rng(spec.seed)
    pts, hd = centreline(spec, step)
    w2 = spec.width / 2.0
    regions = []
    for k, (i0, i1) in enumerate(_stretches(len(pts), step, rng, *spec.stretch)):
        sl = slice(i0, i1 + 1)
        terrain = spec.edges[k % len(spec.edges)]
        if spec.edge_width > 0:
            regions.append(dict(name=f"edge_left_{k}", terrain=terrain, polygon=_band(pts[sl], hd[sl], w2, w2 + spec.edge_width)))
            regions.append(dict(name=f"edge_right_{k}", terrain=spec.edges[(k + 1) % len(spec.edges)],
                                polygon=_band(pts[sl], hd[sl], -w2 - spec.edge_width, -w2)))
    # The hazard strip along the left side, all the way (a long band in pieces: polygons stay simple).
    h0 = w2 + spec.hazard_gap
    piece = int(50.0 / step)
    for k, i0 in enumerate(range(0, len(pts) - 1, piece)):
        sl = slice(i0, min(len(pts), i0 + piece + 1))
        regions.append(dict(name=f"hazard_{k}", terrain=spec.hazard, polygon=_band(pts[sl], hd[sl], h0, h0 + spec.hazard_width)))
    surfaces = _stretches(len(pts), step, rng, *spec.stretch)
    surface_at = np.zeros(len(pts), int)
    for k, (i0, i1) in enumerate(surfaces):
        surface_at[i0:i1 + 1] = k % len(spec.surfaces)
    # Forks: evenly spread over the trail's middle, branching to the right (away from the hazard).
    forks, fork_at = [], []
    if spec.forks:
        s_total = step * (len(pts) - 1)
        for k in range(spec.forks):
            s = s_total * (k + 1) / (spec.forks + 1) + rng.uniform(-10.0, 10.0)
            s = min(max(s, 2.0 * spec.width), s_total - 2.0 * spec.width)  # never off the trail's ends
            i = int(round(s / step))
            a = hd[i] - math.radians(spec.fork_angle_deg)
            u = np.arange(0.0, spec.fork_length + step, step)[:, None]
            branch = pts[i] + u * np.array([math.cos(a), math.sin(a)])
            forks.append(branch)
            fork_at.append(i * step)
            regions.append(dict(name=f"fork_{k}", terrain=spec.surfaces[surface_at[i]],
                                polygon=_band(branch, np.full(len(branch), a), -w2, w2)))
    for k, (i0, i1) in enumerate(surfaces):
        sl = slice(i0, i1 + 1)
        regions.append(dict(name=f"trail_{k}", terrain=spec.surfaces[k % len(spec.surfaces)],
                            polygon=_band(pts[sl], hd[sl], -w2, w2)))
    return regions, TrailLayout(pts, hd, step, spec.width, forks, fork_at, spec.hazard)


def trail_regions(world, section):
    """(regions as dicts, TrailLayout) of a world file's `trail` Section, checked against the world:
    the centreline inside the extent (refused otherwise), every region inside the texture (extent
    plus margin; logged otherwise: trail_km was measured with its last fork cut at the edge)."""
    import logging

    generated, layout = build(TrailSpec.parse(section, world.library))
    lo, hi = layout.centreline.min(axis=0), layout.centreline.max(axis=0)
    if not (world.inside(*lo) and world.inside(*hi)):
        raise section.error(None, f"the trail spans {lo.round(1).tolist()} to {hi.round(1).tolist()}, "
                                  "outside the world's extent")
    pts = np.concatenate([g["polygon"] for g in generated])
    plo, phi = pts.min(axis=0), pts.max(axis=0)
    if (plo[0] < world.x_min - world.margin or plo[1] < world.y_min - world.margin
            or phi[0] > world.x_max + world.margin or phi[1] > world.y_max + world.margin):
        logging.getLogger("sterling.sim").warning(
            "%s: trail: the trail's regions span %s to %s, beyond the extent and its %g m margin: they are cut at "
            "the texture's edge", world.path, plo.round(1).tolist(), phi.round(1).tolist(), world.margin)
    return generated, layout


class TrailOperator:
    """The simulated operator of the semi-autonomous hike: a moving goal `lookahead` m ahead (see
    `goal`; updated every `goal_period` s by the caller), and interventions when the robot's footprint leaves
    every trail surface (main trail or a fork) by more than `tolerance` m, when the footprint touches
    the hazard terrain, or when the robot's centre is on a fork more than `fork_depth` m from the main
    trail (the wrong branch). After an intervention the robot is put back on the centreline at its
    progress, heading along the trail."""

    REASONS = ("off_trail", "hazard", "wrong_fork")

    GOAL_MODES = ("heading", "trail")

    def __init__(self, world, layout: TrailLayout, footprint, lookahead=6.0, tolerance=0.5, fork_depth=None,
                 footprint_step=0.1, goal_mode="heading"):
        from scipy.spatial import cKDTree

        if goal_mode not in self.GOAL_MODES:
            raise ValueError(f"goal_mode must be one of {self.GOAL_MODES}, got {goal_mode!r}")
        self.goal_mode = goal_mode
        self.world, self.layout = world, layout
        self.lookahead, self.tolerance = lookahead, tolerance
        self.fork_depth = fork_depth if fork_depth is not None else layout.width
        self.main = cKDTree(layout.centreline)
        self.fork_trees = [cKDTree(f) for f in layout.forks]
        self.hazard_id = world.library[layout.hazard].id
        length, width = float(footprint[0]), float(footprint[1])
        gx = np.linspace(-length / 2, length / 2, max(2, int(math.ceil(length / footprint_step)) + 1))
        gy = np.linspace(-width / 2, width / 2, max(2, int(math.ceil(width / footprint_step)) + 1))
        fx, fy = np.meshgrid(gx, gy)
        self.body = np.stack([fx.ravel(), fy.ravel()], axis=1)  # footprint sample points, base frame
        edge = (np.abs(fx) == gx[-1]) | (np.abs(fy) == gy[-1])
        self.outline = np.stack([fx[edge], fy[edge]], axis=1)
        self.last_s = 0.0

    @staticmethod
    def in_world(pose, pts):
        """(n, 2) points of the robot's frame (x forward, y left) in the world at pose (x, y, yaw)."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return np.asarray(pose[:2]) + pts @ np.array([[c, s], [-s, c]])

    def progress(self, pose):
        """m along the trail of the centreline point nearest the robot."""
        _, i = self.main.query(np.asarray(pose[:2], float))
        self.last_s = float(i) * self.layout.step
        return self.last_s

    def goal(self, pose):
        """The moving goal, world (x, y). `heading` (the paper: "a moving goal of six meters in front of
        the robot, updated every second", no global map): `lookahead` m ahead along the robot's
        heading, so the terrain costs alone keep it on the trail. `trail`: the trail `lookahead` m
        ahead of the robot's progress (the end at most), an operator who points along the trail."""
        if self.goal_mode == "heading":
            return (float(pose[0] + self.lookahead * math.cos(pose[2])),
                    float(pose[1] + self.lookahead * math.sin(pose[2])))
        p, _ = self.layout.point_at(self.progress(pose) + self.lookahead)
        return float(p[0]), float(p[1])

    def _trail_distance(self, pts):
        """Per point, metres outside the nearest trail surface (main or fork; <= 0 on it)."""
        d = self.main.query(pts)[0]
        for tree in self.fork_trees:
            d = np.minimum(d, tree.query(pts)[0])
        return d - self.layout.width / 2.0

    def outline_off_trail(self, pose):
        """The footprint's outline points in the world at `pose` and, per point, metres outside the
        nearest trail surface (<= 0 on it): what `check` judges `off_trail` by."""
        pts = self.in_world(pose, self.outline)
        return pts, self._trail_distance(pts)

    def check(self, pose) -> Optional[str]:
        """The intervention this pose calls for, or None."""
        body = self.in_world(pose, self.body)
        if np.any(self.world.labels_at(body) == self.hazard_id):
            return "hazard"
        if np.max(self.outline_off_trail(pose)[1]) > self.tolerance:
            return "off_trail"
        centre = np.asarray(pose[:2], float)
        main_d = self.main.query(centre)[0] - self.layout.width / 2.0
        if main_d > self.fork_depth and any(t.query(centre)[0] <= self.layout.width / 2.0 for t in self.fork_trees):
            return "wrong_fork"
        return None

    def reset_pose(self, pose, ahead=0.0):
        """Where the operator puts the robot back: the centreline `ahead` m past its progress, along
        the trail."""
        p, h = self.layout.point_at(self.progress(pose) + ahead)
        return np.array([p[0], p[1], h])
