"""The semi-autonomous hike on a long trail (issue 14, item 2; the paper's 3-mile trail): the
robot's navigator (Lockstep, as Table 1's trials) follows a moving goal `lookahead` m in front of
the robot, updated every `goal_period` s, with no global map (so only terrain costs keep it on the
trail); the simulated operator (sim.trail.TrailOperator)
intervenes when the footprint leaves the trail, touches the hazard, takes a fork, or when the robot
makes no progress for `stuck_time` s, puts it back on the trail and hands control back after
`handback` s. Reported: interventions per km of trail, by reason."""
import dataclasses

import numpy as np

from ..sim.trail import TrailOperator
from .config import method_list_problem
from .trial import Lockstep


@dataclasses.dataclass
class HikeParams:
    lookahead: float = 6.0       # m ahead of the robot (the paper's operator)
    goal_mode: str = "heading"   # heading: ahead along the robot's heading (the paper); trail: ahead on the trail
    goal_period: float = 1.0     # s between goal updates
    tolerance: float = 0.5       # m the footprint may leave the trail
    check_period: float = 0.1    # s between the operator's looks
    handback: float = 1.0        # s the robot stands after being put back
    stuck_time: float = 30.0     # s without 1 m of progress: the operator carries it 2 m on
    time_per_metre: float = 3.0  # s of time limit per metre of trail
    end_margin: float = 1.0      # m before the trail's end that count as arrived


def run_hike(world, robot, source, sim_seed, params: HikeParams = HikeParams(), start_s=0.0, length=None,
             progress=None):
    """Drives the trail from `start_s` m for `length` m (default: to the end). Returns interventions
    [(t s, progress m, reason, x, y)], the trail metres covered, metres per terrain and the trajectory."""
    layout = world.trail
    if layout is None:
        raise ValueError(f"world {world.name} has no trail section")
    op = TrailOperator(world, layout, robot.footprint, params.lookahead, params.tolerance, goal_mode=params.goal_mode)
    end = min(layout.length - params.end_margin, start_s + (length if length is not None else layout.length))
    p, h = layout.point_at(start_s)
    drive = Lockstep(world, robot, source, (p[0], p[1], h), sim_seed)
    sim = drive.sim
    t0 = sim.t
    limit = params.time_per_metre * (end - start_s) + 60.0
    s = op.progress(sim.pose)
    goal = op.goal(sim.pose)
    next_goal = next_check = t0
    hold_until = -1.0
    best_s, best_t = s, t0
    interventions, traj = [], [sim.pose[:2].copy()]
    while sim.t - t0 < limit:
        drive.step()
        traj.append(sim.pose[:2].copy())
        if sim.t + 1e-9 >= next_check:
            next_check += params.check_period
            s = op.progress(sim.pose)
            if s >= end:
                break
            reason = op.check(sim.pose)
            if reason is None and s < best_s + 1.0 and sim.t - best_t > params.stuck_time:
                reason = "stuck"
            if reason is not None:
                interventions.append((float(sim.t - t0), float(s), reason, float(sim.pose[0]), float(sim.pose[1])))
                sim.place(op.reset_pose(sim.pose, ahead=2.0 if reason == "stuck" else 0.0))
                drive.v = drive.w = 0.0
                hold_until = sim.t + params.handback
                traj.append(np.array([np.nan, np.nan], np.float32))  # a carried robot leaves no track
                traj.append(sim.pose[:2].copy())
                s = op.progress(sim.pose)
                goal = op.goal(sim.pose)
                best_s, best_t = s, sim.t
            elif s >= best_s + 1.0:
                best_s, best_t = s, sim.t
            if progress:
                progress(s)
        if sim.t + 1e-9 >= next_goal:
            next_goal += params.goal_period
            goal = op.goal(sim.pose)
        if drive.plan_due():
            if sim.t < hold_until:
                drive.next_tick += drive.dt
                drive.v = drive.w = 0.0
            else:
                drive.plan(goal)
    # The operator's carries past a stuck robot are not driven: they do not count as trail covered.
    carried = 2.0 * sum(1 for i in interventions if i[2] == "stuck")
    covered = max(0.0, min(op.progress(sim.pose), end) - start_s - carried)
    return {"interventions": interventions, "covered_m": covered, "planned_m": end - start_s,
            "finished": op.progress(sim.pose) >= end - 1e-6, "time": sim.t - t0, "length": float(sim.distance),
            "distance_on": drive.distance_on(), "frames": drive.frames, "refused_inputs": drive.refused,
            "collisions": sim.collisions, "trajectory": np.array(traj, np.float32)}


def per_km(result):
    km = result["covered_m"] / 1000.0
    return len(result["interventions"]) / km if km > 0 else float("nan")


# Methods that drive the hike on models exported for the trail's one ranking (as Table 1's trials,
# through trial.method_cost_source); sterling-novelty drives STERLING's exports with novelty scoring
# on (list sterling first). Not here: sterling-runtime (re-ranks per environment, the trail has one
# ranking) and ganav (another domain's data).
HIKE_METHODS = ["geometric", "rca", "ser", "supervised", "sterling", "sterling-tiers", "sterling-novelty"]


def check_hike_methods(methods):
    """None, or what is wrong with a list of hike methods (as the benchmark's, among HIKE_METHODS)."""
    return method_list_problem(methods, HIKE_METHODS)


@dataclasses.dataclass
class HikeConfig:
    """config/hike.yaml: the trail world, the robot, the methods and seeds, and the operator."""
    world: str = "trail_km"
    robot: str = "spot"
    seeds: list = dataclasses.field(default_factory=lambda: [0])
    methods: list = dataclasses.field(default_factory=lambda: ["geometric", "supervised", "sterling", "sterling-novelty"])
    epochs: int = 20
    cost_epochs: int = 20
    sim_seed: int = 0
    params: HikeParams = dataclasses.field(default_factory=HikeParams)

    @classmethod
    def load(cls, path=None):
        from ..config import Section, load_yaml, resolve_config
        from .config import seed_list

        path = resolve_config(path or "hike")
        d = Section(load_yaml(path), path)
        seeds = seed_list(d, [0])
        methods = d.raw("methods", cls().methods)
        if methods == []:
            raise d.error("methods", f"a non-empty list of methods is required (of: {', '.join(HIKE_METHODS)})")
        bad = check_hike_methods(methods)
        if bad:
            raise d.error("methods", bad)
        o = d.section("operator", {})
        p = HikeParams(lookahead=o.number("lookahead", 6.0, lo=0.5),
                       goal_mode=o.string("goal_mode", "heading", choices={"heading", "trail"}), goal_period=o.number("goal_period", 1.0, lo=0.05),
                       tolerance=o.number("tolerance", 0.5, lo=0.0), check_period=o.number("check_period", 0.1, lo=0.01),
                       handback=o.number("handback", 1.0, lo=0.0), stuck_time=o.number("stuck_time", 30.0, lo=1.0),
                       time_per_metre=o.number("time_per_metre", 3.0, lo=0.5), end_margin=o.number("end_margin", 1.0, lo=0.0))
        o.reject_unknown()
        c = cls(world=d.string("world", "trail_km"), robot=d.string("robot", "spot"), seeds=seeds,
                methods=list(methods), epochs=d.number("epochs", 20, lo=1, integer=True),
                cost_epochs=d.number("cost_epochs", 20, lo=1, integer=True),
                sim_seed=d.number("sim_seed", 0, lo=0, integer=True), params=p)
        d.reject_unknown()
        return c


def write_hike_report(world, rows, trajs, out_dir, wall, missing=()):
    """hike.csv (one row per method and seed), hike.md (the table) and trajectory.png; `missing`: the
    prepare.NoModel entries of methods not hiked, named under the table."""
    import os

    from ..io import atomic_write_csv, atomic_write_text

    os.makedirs(out_dir, exist_ok=True)
    atomic_write_csv(os.path.join(out_dir, "hike.csv"), rows)
    from .plots import LABELS

    lines = [f"Trail `{world.name}` ({world.trail.length:.0f} m), goal {rows[0]['lookahead_m']:g} m ahead "
             f"({'of the robot along its heading' if rows[0]['goal_mode'] == 'heading' else 'on the trail'}), "
             f"interventions by the simulated operator (off the trail by > {rows[0]['tolerance_m']:g} m, hazard, "
             "wrong fork, stuck); the paper: 2 interventions in 3 miles (0.41 per km).", "",
             "| method | seed | trail covered (m) | interventions | per km | off trail | hazard | wrong fork | stuck | "
             "simulated time (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {LABELS.get(r['method'], r['method'])} | {r['seed']} | {r['covered_m']:.0f} | {r['interventions']} | "
                     f"{r['per_km']:.2f} | {r['off_trail']} | {r['hazard']} | {r['wrong_fork']} | {r['stuck']} | "
                     f"{r['time_s']:.0f} |")
    if missing:
        lines += ["", "Not hiked (no model):"]
        lines += [f"- {LABELS.get(m.method, m.method)} seed {m.seed}: {m.reason}" for m in missing]
    lines += ["", f"Wall time {wall / 60:.1f} min. Pictures: trajectory.png (red crosses: interventions)."]
    atomic_write_text(os.path.join(out_dir, "hike.md"), "\n".join(lines) + "\n")
    plot_hike(world, trajs, os.path.join(out_dir, "trajectory.png"))


def plot_hike(world, trajs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots import COLOURS, LABELS, draw_terrain, save_figure

    labels, _ = world.label_map()
    fig, axes = plt.subplots(len(trajs), 1, figsize=(14, 5.6 * len(trajs)), squeeze=False)
    for ax, ((method, seed), (traj, interventions)) in zip(axes[:, 0], trajs.items()):
        draw_terrain(ax, world, alpha=0.85, labels=labels)
        ax.plot(traj[:, 0], traj[:, 1], color=COLOURS.get(method, "k"), lw=1.0)
        for _, _, reason, x, y in interventions:
            ax.plot(x, y, "x", color="red", ms=9, mew=2)
        ax.set_title(f"{LABELS.get(method, method)}, seed {seed}: {len(interventions)} interventions", fontsize=10)
    save_figure(fig, path, 80)
