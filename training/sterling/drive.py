"""`drive`: one closed-loop run of the full nodelet pipeline against the simulator, through ROS.

Starts `roslaunch sterling sim.launch` (simulator + the four nodelets in one manager) on a private
master, sends the world's evaluation goal in the world frame (the simulator publishes world -> odom
as a localiser would), records the true trajectory and the terrain under the robot, saves a
snapshot of the costmap image, and stops at the planner's `goal_reached` or the time limit.
Outputs (in --out): trajectory.png (over the world's terrain map), costmap.png, summary.json,
roslaunch.log.
"""
import json
import logging
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np

from .interrupt import STOP_SIGNALS, signals_interrupt
from .io import atomic_path, atomic_write_text

log = logging.getLogger("sterling.drive")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stat(pid):
    """(ppid, start time, state) of a process from /proc, or None when it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            text = f.read()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return int(fields[1]), fields[19], fields[0]


def _descendants(root, exclude=()):
    """{pid: start time} of every living descendant of `root` but the subtrees of `exclude` (the
    start time tells a reused pid)."""
    children = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            st = _stat(int(name))
            if st is not None and st[2] != "Z":
                children.setdefault(st[0], []).append((int(name), st[1]))
    found, todo = {}, [root]
    while todo:
        for pid, start in children.get(todo.pop(), []):
            if pid not in found and pid not in exclude:
                found[pid] = start
                todo.append(pid)
    return found


def _alive(procs):
    alive = {}
    for pid, start in procs.items():
        st = _stat(pid)
        if st is not None and st[1] == start and st[2] != "Z":
            alive[pid] = start
    return alive


def _names(procs):
    names = []
    for pid in sorted(procs):
        try:
            with open(f"/proc/{pid}/comm") as f:
                names.append(f"{f.read().strip()} ({pid})")
        except OSError:
            names.append(str(pid))
    return ", ".join(names)


def _signal_all(procs, sig):
    for pid in procs:
        for kill in (os.killpg, os.kill):  # roslaunch starts every node (and the master) in its own group
            try:
                kill(pid, sig)
            except OSError:
                pass


def _set_child_subreaper(on):
    """Linux PR_SET_CHILD_SUBREAPER: processes orphaned below this one (a node whose roslaunch died)
    are re-parented to it instead of init, so stop_launch still finds them. False when unavailable."""
    try:
        import ctypes

        return ctypes.CDLL(None, use_errno=True).prctl(36, 1 if on else 0, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def stop_launch(proc, grace=5.0, term_timeout=5.0, others=()):
    """Stops roslaunch `proc` and everything it started: SIGTERM to roslaunch (it stops its nodes
    and master), then SIGTERM to whatever of its process tree is left after `grace` s, then SIGKILL
    after `term_timeout` s more. roslaunch puts each node in a new process group, so the tree is
    followed through /proc rather than by one killpg; orphans re-parented to this process (see
    _set_child_subreaper) count too, except the children in `others` (there before roslaunch)."""
    me = os.getpid()
    tree = {proc.pid: (_stat(proc.pid) or (0, "", ""))[1]}

    def scan():
        for pid, start in _descendants(me, exclude=set(others) - {proc.pid}).items():
            tree.setdefault(pid, start)

    def wait(timeout):
        deadline = time.monotonic() + timeout
        while True:
            proc.poll()  # reaps roslaunch; its children are reaped by it, orphans below by us or init
            scan()
            for pid in list(tree):  # reap orphans re-parented to us (zombies are not counted as alive)
                if pid != proc.pid:
                    try:
                        os.waitpid(pid, os.WNOHANG)
                    except ChildProcessError:
                        pass
            left = _alive(tree)
            if not left or time.monotonic() > deadline:
                return left
            time.sleep(0.1)

    t0 = time.monotonic()
    if proc.poll() is None:
        try:
            os.kill(proc.pid, signal.SIGTERM)
        except OSError:
            pass
    left = wait(grace)
    if left:
        log.warning("drive: %s still running %.0f s after roslaunch was asked to stop: SIGTERM", _names(left), grace)
        _signal_all(left, signal.SIGTERM)
        left = wait(term_timeout)
    if left:
        log.warning("drive: SIGKILL to %s", _names(left))
        _signal_all(left, signal.SIGKILL)
        left = wait(5.0)
    try:
        proc.wait(5.0)
    except subprocess.TimeoutExpired:
        pass
    if left:
        log.error("drive: could not stop pid(s) %s", ", ".join(map(str, sorted(left))))
    else:
        log.debug("drive: roslaunch and its %d process(es) stopped in %.1f s", len(tree) - 1, time.monotonic() - t0)


def _restore_logging(saved):
    """rospy.init_node sends the root logger to its log file only: keep this package's messages
    (progress and errors, logger `sterling`) on the console as well."""
    root, ours = logging.getLogger(), logging.getLogger("sterling")
    handlers, level = saved
    for h in handlers:
        if h not in root.handlers and h not in ours.handlers:
            ours.addHandler(h)
    if root.level != level and ours.level == logging.NOTSET:
        ours.setLevel(level)


def check_model(model, use_terrain):
    """Refuses, before anything starts, a run whose planner would wait for costmaps forever; returns
    the method the trajectory picture names ("geometric", or the export's metadata `method`)."""
    if model:
        from .export import check_exported, cpp_loader_refusal
        from .io import InputError

        _, meta = check_exported(model)
        why = cpp_loader_refusal(model)
        if why:
            raise InputError(model, f"the costmap nodelet's loader refuses it: {why}")
        return str(meta.get("method") or "model") if use_terrain else "geometric"
    elif use_terrain:
        raise ValueError("drive: --model is required (an exported TorchScript cost model from `python3 -m sterling "
                         "export`), or --geometric for the planner without its terrain term")
    return "geometric"


def drive(world_name, model, out_dir, robot="spot", speed=1.0, timeout=120.0, seed=0, use_terrain=True,
          variant="default", preference_order=None):
    from .bench.config import ranking_of
    from .robot import load_robot
    from .sim.world import World

    if not (speed > 0 and timeout > 0 and math.isfinite(speed) and math.isfinite(timeout)):
        raise ValueError(f"drive: speed and timeout must be positive and finite, got {speed} and {timeout}")
    method = check_model(model, use_terrain)
    world = World(world_name)
    if world.evaluation is None:
        raise ValueError(f"{world.path}: no evaluation section (start, goal) to drive to")
    ranking_of(world, variant)  # an unknown variant is refused now, not after the drive
    # Both files are checked here and handed to roslaunch as absolute paths: the nodes run in
    # ROS_HOME, and a robot file roslaunch cannot find ends the launch before its master is up.
    robot_file = os.path.abspath(load_robot(robot).path)
    os.makedirs(out_dir, exist_ok=True)
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1")
    os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME")})
    cmd = ["roslaunch", "-p", str(port), "sterling", "sim.launch", f"world:={os.path.abspath(world.path)}", f"config:={robot_file}",
           f"model:={os.path.abspath(model) if model else ''}", f"speed:={speed}", f"seed:={seed}",
           f"use_terrain:={'true' if use_terrain else 'false'}", "sim_clock:=true"]
    log.info("drive: %s", " ".join(cmd))
    with signals_interrupt(), open(os.path.join(out_dir, "roslaunch.log"), "w") as launch_log:
        # Signals are held while roslaunch starts, so `proc` always exists when one is handled (the
        # child gets the default mask back before exec).
        others = set(_descendants(os.getpid()))
        reaper = _set_child_subreaper(True)
        signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            proc = subprocess.Popen(cmd, env=env, stdout=launch_log, stderr=subprocess.STDOUT, start_new_session=True,
                                    preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS))
        except BaseException:
            if reaper:
                _set_child_subreaper(False)
            raise
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
        saved = (list(logging.getLogger().handlers), logging.getLogger().level)
        try:
            return _run(world, variant, proc, out_dir, timeout, speed, saved, preference_order, method)
        finally:
            _restore_logging(saved)
            if "rospy" in sys.modules:  # unregister from the master before it stops
                sys.modules["rospy"].signal_shutdown("drive stops")
            stop_launch(proc, others=others)
            if reaper:
                _set_child_subreaper(False)


def _set_preference_order(order, out_dir):
    """One call of the costmap nodelet's ~set_preference_order (the operator changing their mind on the
    robot, no retraining); returns its response as a dict, raises if it was refused."""
    import rospy

    from sterling.srv import SetPreferenceOrder

    rospy.wait_for_service("costmap/set_preference_order", 30.0)
    res = rospy.ServiceProxy("costmap/set_preference_order", SetPreferenceOrder)(order)
    if not res.success:
        raise RuntimeError(f"costmap/set_preference_order refused {order!r}: {res.message} (see {out_dir}/roslaunch.log)")
    log.info("drive: preference order set at runtime: %s (clusters %s)", res.message, res.clusters)
    return {"order": order, "message": res.message, "clusters": res.clusters}


def _run(world, variant, proc, out_dir, timeout, speed, saved_logging, preference_order=None, method="sterling"):
    import cv2
    import rospy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    from sterling.msg import TerrainLabel

    from .bench.config import EnvSpec, ranking_of
    from .bench.plots import plot_env

    import rosgraph

    def master_online():
        # Not rosgraph.is_master_online: its bare `except:` swallowed the stop signal's
        # KeyboardInterrupt (Interrupted), so a Ctrl-C while the master started was lost.
        try:
            rosgraph.Master("/sterling_drive_probe").getPid()
            return True
        except Exception:  # noqa: BLE001 - refused connection, socket errors, XML-RPC faults
            return False

    deadline = time.monotonic() + 60.0
    # The master comes up with roslaunch. rospy.init_node retries registration forever, so it is
    # called only once the master answers: a launch that ends first (a missing file, a bad
    # argument) is reported instead of waited for.
    while not master_online():
        if proc.poll() is not None:
            raise RuntimeError(f"roslaunch ended (exit {proc.returncode}) before its master was up "
                               f"(see {out_dir}/roslaunch.log)")
        if time.monotonic() > deadline:
            raise RuntimeError(f"roslaunch's master did not come up in 60 s (see {out_dir}/roslaunch.log)")
        time.sleep(0.2)
    while True:
        try:
            rospy.init_node("sterling_drive", anonymous=True, disable_signals=True)
            break
        except Exception:  # noqa: BLE001 - rospy raises several kinds while the master starts
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"roslaunch did not come up (see {out_dir}/roslaunch.log)")
            time.sleep(0.5)
        finally:
            _restore_logging(saved_logging)
    traj, terrains, status, snapshot = [], [], [], {}

    def on_pose(m):
        traj.append((m.header.stamp.to_sec(), m.pose.position.x, m.pose.position.y))

    half = 0.5 * float(np.hypot(*(world.evaluation.goal - world.evaluation.start[:2])))

    def on_image(m):  # the cost overlay (BEV + costs), kept until the robot is half way
        if not traj or m.encoding != "bgr8" or np.hypot(*(np.array(traj[-1][1:]) - world.evaluation.start[:2])) > half:
            return
        snapshot["image"] = np.frombuffer(m.data, np.uint8).reshape(m.height, m.step // 3, 3)[:, : m.width].copy()

    rospy.Subscriber("/sim/pose", PoseStamped, on_pose, queue_size=100)
    rospy.Subscriber("/sim/terrain", TerrainLabel, lambda m: terrains.append(m.name), queue_size=100)
    rospy.Subscriber("planner/status", String, lambda m: status.append(m.data), queue_size=20)
    rospy.Subscriber("costmap/image", Image, on_image, queue_size=2)
    deadline = time.monotonic() + 90.0
    while not traj or "waiting_for_goal" not in status:
        if time.monotonic() > deadline or proc.poll() is not None:
            raise RuntimeError(f"the simulator or the planner did not start (see {out_dir}/roslaunch.log)")
        time.sleep(0.2)
    runtime_order = None
    if preference_order is not None:
        from .bench.config import terrain_order

        runtime_order = _set_preference_order(terrain_order(ranking_of(world, variant)) if preference_order == "env"
                                              else preference_order, out_dir)
    goal_pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
    goal = PoseStamped()
    goal.header.frame_id = "world"
    goal.pose.position.x, goal.pose.position.y = map(float, world.evaluation.goal)
    goal.pose.orientation.w = 1.0
    goal_pub.publish(goal)
    t_wall0 = time.monotonic()
    t_sim0 = traj[-1][0]
    while "goal_reached" not in status:
        if time.monotonic() - t_wall0 > timeout / speed + 30.0 or traj[-1][0] - t_sim0 > timeout:
            break
        if proc.poll() is not None:
            raise RuntimeError(f"roslaunch exited early (see {out_dir}/roslaunch.log)")
        time.sleep(0.2)
    time.sleep(0.5)
    xy = np.array([(x, y) for _, x, y in traj if _ >= t_sim0], np.float32)
    ev = world.evaluation
    dist = np.hypot(xy[:, 0] - ev.goal[0], xy[:, 1] - ev.goal[1])
    reached = bool(dist.min() <= ev.goal_tolerance)
    length = float(np.hypot(*np.diff(xy, axis=0).T).sum())
    # Metres on each terrain, by distance driven after the goal was sent: each step of the true
    # trajectory counts for the terrain under its midpoint (what the benchmark counts in lockstep).
    names = world.library.names
    per = {}
    if len(xy) > 1:
        mid = 0.5 * (xy[1:] + xy[:-1])
        steps = np.hypot(*np.diff(xy, axis=0).T)
        for (mx, my), d in zip(mid, steps):
            name = names[world.label_at(float(mx), float(my))]
            per[name] = per.get(name, 0.0) + float(d)
    traversed = {k: round(v, 2) for k, v in sorted(per.items(), key=lambda kv: -kv[1]) if v >= 0.05}
    tiers = ranking_of(world, variant)
    rank = world.evaluation.rank(variant)
    best = min((rank.get(t, len(tiers)) for t in per), default=0)
    preferred = [t for t in tiers[0]] if tiers else []
    on_best = sum(d for t, d in per.items() if rank.get(t, len(tiers)) == 0)
    res = {"world": world.name, "reached": reached, "status": status[-1] if status else "", "time_s": float(traj[-1][0] - t_sim0),
           "length_m": length, "min_goal_distance_m": float(dist.min()), "traversed_m": traversed,
           "preferred_terrains": preferred, "fraction_on_preferred": round(on_best / length, 3) if length > 0 else 0.0,
           "best_tier_traversed": best,
           "worst_traversed": max(traversed, key=lambda t: rank.get(t, len(tiers))) if traversed else None,
           "runtime_preference_order": runtime_order}
    pics = {"trajectory": os.path.join(out_dir, "trajectory.png")}
    plot_env(world, EnvSpec(world.name, world.name, "" if variant == "default" else variant), tiers, {method: [xy]},
             pics["trajectory"])
    if "image" in snapshot:
        pics["costmap"] = os.path.join(out_dir, "costmap.png")
        ok, buf = cv2.imencode(".png", snapshot["image"])
        with atomic_path(pics["costmap"]) as tmp:
            with open(tmp, "wb") as f:
                f.write(buf.tobytes())
    res["pictures"] = pics
    atomic_write_text(os.path.join(out_dir, "summary.json"), json.dumps(res, indent=1))
    rospy.signal_shutdown("done")
    return res
