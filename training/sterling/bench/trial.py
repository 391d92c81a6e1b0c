"""One benchmark trial: the runtime's logic (core.Navigator fed as the nodelets feed it) in lockstep
with the simulator, from a start drawn per trial, and its judging against the demonstration."""
import math

import cv2
import numpy as np

import sterling._core as core

from ..config import ConfigError, load_yaml
from ..sim.simulator import Simulator

def planner_fields(robot):
    """The robot config's `planner` section (the planner nodelet's ~planner/* parameters) as a dict."""
    raw = load_yaml(robot.path).get("planner", {}) or {}
    if not isinstance(raw, dict):
        raise ConfigError(robot.path, "planner", "expected a mapping of planner parameters")
    return dict(raw)


def navigator_params(robot, use_terrain=None, overrides=None):
    """core.NavigatorParams from the robot YAML through the same field list as the nodelet's loader
    (unknown keys, wrong types and out-of-range values fail, naming the file); `overrides` (a dict of
    planner fields) is applied on top, as calibration does."""
    fields = planner_fields(robot)
    fields.update(overrides or {})
    if use_terrain is not None:
        fields["use_terrain"] = bool(use_terrain)
    try:
        return core.NavigatorParams.from_dict(fields)
    except ValueError as e:
        raise ConfigError(robot.path, "planner", str(e)) from None


def min_valid_fraction(robot):
    """The costmap nodelet's ~costmap/min_valid_fraction from the robot YAML (checked by load_robot)."""
    return robot.costmap["min_valid_fraction"]


def novelty_params(robot):
    """The costmap nodelet's ~costmap/novelty and ~costmap/novel_cost from the robot YAML (checked by
    load_robot, defaults from the core), as core.NoveltyParams."""
    try:
        return core.NoveltyParams(robot.costmap["novelty"], robot.costmap["novel_cost"])
    except ValueError as e:
        raise ConfigError(robot.path, "costmap.novel_cost", str(e)) from None


def load_cost_model(path, threads=1):
    """The exported model at `path` loaded by the costmap nodelet's own loader (model::TorchCostModel
    through sterling._model, its contract checks included); a file it refuses is an InputError naming
    the file and the loader's reason."""
    from .. import _model
    from ..io import InputError, check_input_file
    from ..threads import default_threads

    check_input_file(path)
    try:  # 0 threads: the training side's default for one process, not libtorch's (every core)
        return _model.CostModel(path, int(threads) if threads and threads > 0 else default_threads())
    except (RuntimeError, ValueError) as e:
        problem = str(e)
        problem = problem[len(f"{path}: "):] if problem.startswith(f"{path}: ") else problem
        raise InputError(path, "not an exported TorchScript cost model (write one with `python3 -m sterling "
                               f"export`): the costmap nodelet's loader refuses it: {problem}") from None


class CostSource:
    """Per camera frame: the terrain costmap of the BEV, from an exported model or from ground truth.

    A model is run by the costmap nodelet's own classes (model::TorchCostModel and model::Costmapper,
    through sterling._model): the same loader, tiling or dense mode, runtime preference order, novelty
    and invalid-cost handling as on the robot, so the benchmark measures the robot's costmap and not a
    copy of it. Ground truth (the demonstration) costs each cell by the terrain at its centre."""

    def __init__(self, method, model_path=None, gt_costs=None, threads=1, preference_order=None, novelty=None):
        self.method = method
        self.model, self.model_path = None, model_path  # the model: a sterling._model.CostModel
        self.gt = gt_costs
        self._centres = None
        self._mapper, self.tiler = None, None
        if model_path is not None:
            from .. import _model

            self.model = load_cost_model(model_path, threads)
            if preference_order is not None:  # checked now, as the nodelet checks a request before applying it
                try:
                    _model.parse_order(self.model, preference_order)
                except ValueError as e:
                    raise ValueError(f"{model_path}: {e}" if model_path not in str(e) else str(e)) from None
        # A preference order applied at runtime (the costmap nodelet's ~set_preference_order): each
        # square costs its nearest feature cluster's tier instead of the model's fitted head.
        self.preference_order = preference_order
        # Novel terrain (the costmap nodelet's ~costmap/novelty): when asked for (`novelty`, a
        # core.NoveltyParams) and the model carries a bank, novel squares cost novelty.novel_cost.
        self.novelty = novelty if novelty is not None else core.NoveltyParams()
        self.novel_cells = 0  # seen costmap cells costed as novel so far (as the nodelet's diagnostics count)
        self.invalid_cells = self.invalid_frames = 0  # model outputs not finite or outside [0, 1]: unseen
        self.last_frame = None  # the model's last CostmapFrame (map, evaluated, invalid, novel)

    @property
    def uses_terrain(self):
        return self.model is not None or self.gt is not None

    @property
    def scores_novelty(self):
        """Whether the bound costmap costs novel terrain (novelty asked for and a bank in the model)."""
        return self._mapper is not None and self._mapper.scores_novelty

    def bind(self, robot):
        """Sets the source up for `robot`'s costmap, as the costmap nodelet does when it loads the model,
        and returns the core.CostmapTiler it uses: a model through model::Costmapper (a stride below the
        patch needs the model's dense mode; tiling, with a warning saying why, otherwise; the YAML's
        costmap.preference_order unless the source has its own), ground truth through a tiler of the
        robot's patch size (overlapping tiles for a smaller stride). Not the YAML's costmap.threads:
        the benchmark gives each worker process its own (`threads` of the source)."""
        import logging

        log = logging.getLogger("sterling.bench")
        requested = robot.costmap["stride_px"]
        if self.model is not None:
            from .. import _model

            why = core.bev_matches_model_resolution(robot.bev_spec().resolution, self.model.px_per_m)
            if why:  # the robot would publish no costmap at all with this model
                raise ConfigError(robot.path, "bev.resolution", f"{why} ({self.model_path}): the costmap nodelet "
                                                                "refuses every BEV of this robot file with this model")
            try:
                mapper = _model.Costmapper(self.model, robot.bev_spec(), min_valid_fraction(robot), requested,
                                           self.novelty)
            except ValueError as e:  # the BEV does not split into the model's patches (the rest robot.py checks)
                raise ConfigError(robot.path, "bev", f"{e} ({self.model_path})") from None
            if mapper.stride_refusal:
                log.warning("%s: costmap.stride_px %d: %s; tiling", robot.path, requested, mapper.stride_refusal)
            if self.novelty.enabled and mapper.novelty_refusal:
                log.warning("%s: costmap.novelty: %s", robot.path, mapper.novelty_refusal)
            if self.preference_order is not None:  # the run's own (sterling-runtime), checked at construction
                mapper.set_preference_order(self.preference_order)
            elif robot.costmap["preference_order"]:  # the YAML's ~costmap/preference_order, as the nodelet applies it
                why = mapper.apply_order_or_own_costs(robot.costmap["preference_order"])
                if why:
                    log.error("%s: costmap.preference_order %r not applied: %s; using the model's own costs",
                              robot.path, robot.costmap["preference_order"], why)
            self._mapper, self.tiler = mapper, mapper.tiler
            return self.tiler
        # Ground truth costs any square: its cells are cut as overlapping tiles.
        patch_px = robot.patch["px"]
        try:
            stride, why = core.tiler_stride_for(requested, patch_px, requested or patch_px)
        except ValueError as e:
            raise ConfigError(robot.path, "costmap.stride_px", str(e)) from None
        if why:  # no model to fall back for: the robot file is wrong
            raise ConfigError(robot.path, "costmap.stride_px", f"{why} (patch.px {patch_px})")
        self._mapper, self._centres = None, None
        self.tiler = core.CostmapTiler(robot.bev_spec(), patch_px, min_valid_fraction(robot), stride)
        return self.tiler

    def costmap(self, bev, valid, world, true_pose):
        """The frame's core.TerrainCostmap as the costmap nodelet publishes it (bind() first): the
        model's through model::Costmapper, or ground truth seen from the true pose."""
        if self.tiler is None:
            raise RuntimeError("CostSource.costmap before bind(robot)")
        if self._mapper is not None:
            frame = self._mapper.compute(bev, valid, True)
            self.novel_cells += frame.novel
            if frame.invalid:  # as the nodelet's diagnostics: the cells are unseen, and it is counted
                self.invalid_cells += frame.invalid
                self.invalid_frames += 1
            self.last_frame = frame
            return frame.map
        chw, cells = self.tiler.tile(bev, valid, True)
        return self.tiler.assemble(cells.tolist(), self._true_costs(cells, world, true_pose).tolist())

    def _true_costs(self, cells, world, true_pose):
        """Ground truth: the terrain at each cell's centre, seen from the true pose at the frame."""
        tiler = self.tiler
        if self._centres is None:
            empty = tiler.assemble([], [])
            self._centres = np.array([empty.cell_centre(k // tiler.cols, k % tiler.cols)
                                      for k in range(tiler.rows * tiler.cols)]).reshape(-1, 2)
        bx, by = self._centres[cells, 0], self._centres[cells, 1]
        x, y, yaw = true_pose
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([self.gt[world.label_at(px, py)]
                         for px, py in zip(x + c * bx - s * by, y + s * bx + c * by)], np.float32)


def method_cost_source(method, robot, model_path=None, order=None, gt_costs=None, threads=1):
    """The CostSource a method drives with, the same for Table 1's trials and the hike: the
    demonstration on ground-truth costs, geometric-only on none, every learned method on its exported
    model with the robot YAML's novelty setting; sterling-novelty on STERLING's model with novelty
    on (the YAML's novel_cost), sterling-runtime with `order` applied at runtime."""
    if method == "demonstration":
        return CostSource(method, gt_costs=gt_costs)
    if method == "geometric":
        return CostSource(method)
    if model_path is None:
        raise ValueError(f"{method}: no exported model to drive with")
    novelty = novelty_params(robot)  # the robot YAML's costmap.novelty / novel_cost, as the nodelet reads them
    if method == "sterling-novelty":
        novelty = core.NoveltyParams(True, novelty.novel_cost)
    return CostSource(method, model_path=model_path, threads=threads,
                      preference_order=order if method == "sterling-runtime" else None, novelty=novelty)


class Lockstep:
    """The runtime's logic (core.Navigator) in lockstep with the simulator, fed as the nodelets feed
    it: odometry at its rate, the costmap as the OccupancyGrid cells the costmap nodelet publishes
    (origin in base_link at the camera frame's stamp), scans in base_link, and a world goal re-read
    through localisation every planner period. Table 1's trials and the trail hike both drive it."""

    def __init__(self, world, robot, source, start, sim_seed, overrides=None):
        self.world, self.source = world, source
        self.sim = Simulator(world, robot, seed=sim_seed, start=start, scan=bool(world.obstacles))
        self.projector = core.BevProjector(robot.camera.model(), robot.bev_spec())
        self.tiler = source.bind(robot)
        self.use_terrain = source.uses_terrain
        self.nav = core.Navigator(navigator_params(robot, self.use_terrain, overrides))
        self.dt = self.nav.params.planner.dt
        self.v = self.w = 0.0
        self.next_tick = self.sim.t
        self.per_terrain = np.zeros(len(world.library.names))
        self.frames = 0
        self.refused = {}

    def _note(self, report):
        if not report["accepted"]:
            self.refused[report["result"]] = self.refused.get(report["result"], 0) + 1

    def step(self):
        """One simulator step with the last command; feeds its sensor events to the navigator and
        books the distance on the terrain under the robot. Returns the metres driven."""
        sim, nav = self.sim, self.nav
        prev = sim.pose[:2].copy()
        for e in sim.step(self.v, self.w):
            if e.kind == "odom":
                pose, twist = e.data
                self._note(nav.odometry(e.stamp, tuple(pose), float(twist[0]), sim.t))
            elif e.kind == "camera" and self.use_terrain:
                jpeg = np.frombuffer(sim.camera.encode(e.data), np.uint8)
                img = cv2.imdecode(jpeg, cv2.IMREAD_COLOR)
                bev, valid = self.projector.warp(img)
                grid = core.to_occupancy(self.source.costmap(bev, valid, self.world, sim.pose))
                self._note(nav.costmap_from_occupancy(grid["origin"], False, grid["resolution"], grid["width"],
                                                      grid["height"], grid["data"], e.stamp, sim.t))
                self.frames += 1
            elif e.kind == "scan":
                # As the nodelet takes a LaserScan (the simulated scanner sits level above base_link),
                # through the core's conversion: float32 ranges, REP 117's special values, the limits.
                d = e.data
                self._note(nav.laser_scan(e.stamp, d["angle_min"], d["angle_increment"], d["range_min"], d["range_max"],
                                          np.asarray(d["ranges"], np.float32), sim.t))
        step = float(np.hypot(*(sim.pose[:2] - prev)))
        self.per_terrain[sim.terrain_id] += step
        return step

    def plan_due(self):
        return self.sim.t + 1e-9 >= self.next_tick

    def plan(self, goal_world):
        """One planner period toward a world (x, y): the goal comes through localisation (world -> odom
        from the true pose, as the simulator's world -> odom transform gives the planner nodelet, which
        re-reads the goal every period). Returns the navigator's command."""
        sim = self.sim
        self.next_tick += self.dt
        odom = tuple(sim.odom_pose())
        goal_odom = core.se2_compose(odom, core.se2_compose(core.se2_inverse(tuple(sim.pose)),
                                                             (float(goal_world[0]), float(goal_world[1]), 0.0)))
        self.nav.set_goal(np.array(goal_odom[:2]))
        cmd = self.nav.step(sim.t)
        self.v, self.w = cmd["linear"], cmd["angular"]
        return cmd

    def distance_on(self):
        names = self.world.library.names
        return {names[i]: float(d) for i, d in enumerate(self.per_terrain) if d >= 0.05}


def run_trial(world, robot, source, start, sim_seed, time_limit, overrides=None):
    """Drives one trial (Lockstep) to the world's evaluation goal. Returns the outcome and the true
    trajectory."""
    ev = world.evaluation
    drive = Lockstep(world, robot, source, start, sim_seed, overrides)
    sim = drive.sim
    t0 = sim.t
    traj = [sim.pose[:2].copy()]
    reached, status, min_goal = False, "timeout", float("inf")
    while sim.t - t0 < time_limit:
        drive.step()
        traj.append(sim.pose[:2].copy())
        min_goal = min(min_goal, float(np.hypot(*(sim.pose[:2] - ev.goal))))
        if min_goal <= ev.goal_tolerance:
            reached = True
        if not drive.plan_due():
            continue
        if drive.plan(ev.goal)["status"] == "goal_reached":
            status = "goal_reached"
            break
    return {"reached": reached, "status": status, "time": sim.t - t0, "length": float(sim.distance),
            "min_goal_distance": min_goal, "distance_on": drive.distance_on(), "collisions": sim.collisions,
            "frames": drive.frames, "refused_inputs": drive.refused, "trajectory": np.array(traj, np.float32)}


def no_model_trial(world, start):
    """The outcome of a trial whose method has no model (prepare.NoModel): the robot never moves, and
    the trial fails like one that does not reach the goal."""
    return {"reached": False, "status": "no_model", "time": 0.0, "length": 0.0,
            "min_goal_distance": float(np.hypot(*(world.evaluation.goal - start[:2]))), "distance_on": {},
            "collisions": 0, "frames": 0, "refused_inputs": 0,
            "trajectory": np.array([start[:2]], np.float32)}


def trial_start(world, seed, env_index, trial):
    """Start pose of a trial: the evaluation start with Gaussian noise (the world's start_noise: x, y
    m and yaw, which the world file gives in degrees and World holds in radians), and the simulator
    seed (sensor noise, odometry drift, lighting) of the trial; same for every method."""
    ev = world.evaluation
    rng = np.random.default_rng([seed, env_index, trial])
    # ev.start_noise is (m, m, rad) already: converting its yaw again (before 2026-12-17) shrank an
    # 8 deg std to 0.14 deg. A draw outside the world or in an obstacle (a start near an edge) is
    # drawn again; the first draw is kept whenever it is free, so free starts never change.
    for _ in range(100):
        start = ev.start + rng.standard_normal(3) * ev.start_noise
        if world.is_free(start[0], start[1]):
            break
    else:
        start = ev.start.copy()  # World refuses a start that is not free itself
    return start, int(rng.integers(0, 2**31 - 1))


def traversed(result, min_traverse):
    """Terrains driven on for at least `min_traverse` m."""
    return {t: d for t, d in result["distance_on"].items() if d >= min_traverse}


def best_tier(demonstration, rank, min_traverse):
    """Tier of the most preferred terrain the demonstration drove on (at least `min_traverse` m; the
    start pad always counts when nothing does)."""
    tiers = [rank.get(t, len(rank)) for t in traversed(demonstration, min_traverse)]
    if not tiers:
        tiers = [rank.get(t, len(rank)) for t in demonstration["distance_on"]] or [0]
    return min(tiers)


def judge(result, demonstration, rank, min_traverse):
    """A trial's success: the goal reached and, on every terrain ranked below the best tier of the
    demonstration's route, at most the demonstration's metres there plus `min_traverse`. Returns
    (success, [terrains driven too much])."""
    best = best_tier(demonstration, rank, min_traverse)
    demo = demonstration["distance_on"]
    bad = sorted(t for t, d in result["distance_on"].items()
                 if rank.get(t, len(rank)) > best and d > demo.get(t, 0.0) + min_traverse)
    return result["reached"] and not bad, bad


def off_best_metres(result, rank, best):
    """Metres driven on terrains ranked below tier `best`."""
    return float(sum(d for t, d in result["distance_on"].items() if rank.get(t, len(rank)) > best))


def demonstration_fault(demo, rank, min_traverse):
    """(metres off the best tier of the demonstration's own route, fault or None): a demonstration
    that does not reach the goal, or drives more than `min_traverse` m below its route's best tier."""
    best = best_tier(demo, rank, min_traverse)
    off = off_best_metres(demo, rank, best)
    if not demo["reached"]:
        return off, f"goal not reached ({demo['status']})"
    if off > min_traverse:
        worse = {t: d for t, d in demo["distance_on"].items() if rank.get(t, len(rank)) > best and d > 0.05}
        return off, "off the preferred terrain: " + ", ".join(f"{t} {d:.1f} m" for t, d in sorted(worse.items()))
    return off, None
