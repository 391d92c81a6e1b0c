#!/usr/bin/python3
"""Soak bench: the full nodelet pipeline on the closed-loop simulator at real rates for a long run.

    /usr/bin/python3 bench/soak_bench.py [--minutes 10] [--world env1] [--model sterling.pt]
                                         [--warmup 1] [--max-growth-mb 25]

Starts `roslaunch sterling sim.launch` (simulator + the four nodelets in one manager) at speed 1
with the simulator's /clock (sim_clock:=true, as `drive` does: on a busy machine simulated time
slows down instead of the simulator's stamps falling behind the wall clock and every input going
stale) on a private master, drives the robot back and forth between the world's evaluation start
and goal (the next goal is sent on `goal_reached`, or after 90 s without one), and prints:

  - the manager's resident memory (VmRSS from /proc) at start, after the warm-up, at the end, its
    peak and its slope after the warm-up;
  - message counts and rates per second of ROS time (camera frames, costmaps, IPT features,
    cmd_vel), goals reached, and ROS time over wall time (1.0 = the simulator kept real time);
  - latencies in ROS time, p50 / p99 / max: camera stamp -> costmap received here (the costmap
    carries the camera stamp), costmap received -> the next cmd_vel received (the planner runs at
    20 Hz on its timer), camera stamp -> that cmd_vel;
  - every distinct ERROR/FATAL the manager and the simulator logged, with counts.

RSS is sampled every 5 s; it moves by +-20 MB from one sample to the next (libtorch's and glibc's
allocators), so growth is the median of the last minute minus the median of the first minute
after the warm-up. Exits 1 when that growth exceeds --max-growth-mb (memory must not grow), when
the manager died, or when no costmap or cmd_vel flowed.
Without --model an untrained model of the exported architecture is written (same inference cost).
It loads both cores of a 2-core machine; it is a bench, not a timed test.
"""
import argparse
import collections
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client

import numpy as np

MANAGER = "/sterling_manager"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def wait_for(cond, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


def percentiles(xs):
    if not xs:
        return "n/a"
    a = np.asarray(xs) * 1e3
    return f"p50 {np.percentile(a, 50):6.1f} ms  p99 {np.percentile(a, 99):6.1f} ms  max {a.max():6.1f} ms  (n={a.size})"


def export_default_model(path):
    import torch

    from sterling.export import export_model
    from sterling.models import UtilityHead, VisualEncoder

    torch.manual_seed(0)
    samples = np.random.default_rng(0).integers(0, 255, (4, 64, 64, 3), dtype=np.uint8)
    export_model(VisualEncoder().eval(), UtilityHead().eval(), path,
                 {"patch_px": 64, "patch_m": 0.5, "method": "soak-bench", "preference_order": "0>1"}, samples)


def stop(proc, pids):
    """SIGINT to roslaunch (it stops its nodes and master), then SIGTERM / SIGKILL to what is left."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
    for sig in (signal.SIGTERM, signal.SIGKILL):
        left = [p for p in pids if alive(p)]
        for p in left:
            try:
                os.kill(p, sig)
            except OSError:
                pass
        if left:
            time.sleep(3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="duration of the measured run (default 10)")
    ap.add_argument("--warmup", type=float, default=1.0, help="minutes before the RSS reference is taken (default 1)")
    ap.add_argument("--world", default="env1", help="a world with an evaluation start and goal (default env1)")
    ap.add_argument("--model", help="exported TorchScript model (default: an untrained one of the same architecture)")
    ap.add_argument("--max-growth-mb", type=float, default=25.0,
                    help="allowed growth of the manager's RSS after the warm-up, MB (default 25)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if not (args.minutes > 0 and 0 <= args.warmup < args.minutes):
        ap.error("need --minutes > 0 and 0 <= --warmup < --minutes")

    from sterling.sim.world import World

    world = World(args.world)
    if world.evaluation is None:
        ap.error(f"world {args.world} has no evaluation start and goal")
    tmp = tempfile.mkdtemp(prefix="sterling_soak_")
    model = args.model
    if not model:
        model = os.path.join(tmp, "model.pt")
        export_default_model(model)
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1")
    env.setdefault("ROS_HOME", os.path.join(tmp, "ros_home"))
    os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME", "ROS_HOME")})
    cmd = ["roslaunch", "-p", str(port), "sterling", "sim.launch", f"world:={args.world}", f"model:={os.path.abspath(model)}",
           "speed:=1.0", "sim_clock:=true", f"seed:={args.seed}"]
    print("soak:", " ".join(cmd), flush=True)
    log = open(os.path.join(tmp, "roslaunch.log"), "w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    pids = []
    rc = 0
    try:
        rc = run(args, world, proc, pids, tmp)
    finally:
        stop(proc, pids)
        log.close()
    print(f"roslaunch output: {os.path.join(tmp, 'roslaunch.log')}")
    sys.exit(rc)


def run(args, world, proc, pids, tmp):
    import rosgraph
    import rospy
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import OccupancyGrid
    from rosgraph_msgs.msg import Log
    from sensor_msgs.msg import CompressedImage
    from std_msgs.msg import String

    from sterling.msg import IptFeatures

    deadline = time.monotonic() + 60.0
    while True:
        try:
            # /use_sim_time must be set before init_node (rospy reads it once): wait for roslaunch to set it.
            if rosgraph.Master("/soak_bench").getParam("/use_sim_time") is not True:
                raise RuntimeError("no /use_sim_time yet")
            rospy.init_node("soak_bench", anonymous=True, disable_signals=True)
            break
        except Exception:  # noqa: BLE001 - rospy raises several kinds while the master starts
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"roslaunch did not come up (see {tmp}/roslaunch.log)")
            time.sleep(0.5)
    lock = threading.Lock()
    counts = collections.Counter()
    cam_to_grid, grid_to_cmd, cam_to_cmd = [], [], []
    pending = []  # (received wall time, camera stamp) of costmaps not yet followed by a cmd_vel
    errors = collections.Counter()
    status = []
    measuring = threading.Event()

    cam_stamps, grid_stamps = set(), set()

    def on_camera(m):
        if measuring.is_set():
            counts["camera"] += 1
            cam_stamps.add(m.header.stamp.to_nsec())

    def ros_now():
        return rospy.get_rostime().to_sec()

    def on_grid(m):
        now = ros_now()
        if not measuring.is_set():
            return
        with lock:
            counts["costmap"] += 1
            grid_stamps.add(m.header.stamp.to_nsec())
            cam_to_grid.append(now - m.header.stamp.to_sec())
            pending.append((now, m.header.stamp.to_sec()))

    def on_cmd(m):
        now = ros_now()
        if not measuring.is_set():
            return
        with lock:
            counts["cmd_vel"] += 1
            if m.linear.x > 0.01:
                counts["cmd_vel moving"] += 1
            for r, s in pending:
                grid_to_cmd.append(now - r)
                cam_to_cmd.append(now - s)
            pending.clear()

    def on_ipt(m):
        if measuring.is_set():
            counts["ipt"] += 1
            if all(m.present):
                counts["ipt complete"] += 1

    def on_log(m):
        if m.level >= Log.ERROR and m.name in (MANAGER, "/sim"):
            errors[f"{m.name}: {m.msg[:150]}"] += 1

    rospy.Subscriber("/camera/image_raw/compressed", CompressedImage, on_camera, queue_size=20)
    rospy.Subscriber("costmap", OccupancyGrid, on_grid, queue_size=20)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=50)
    rospy.Subscriber("ipt/features", IptFeatures, on_ipt, queue_size=20)
    rospy.Subscriber("planner/status", String, lambda m: status.append(m.data), queue_size=50)
    rospy.Subscriber("/rosout", Log, on_log, queue_size=500)
    sim_status = []
    rospy.Subscriber("/sim/status", String, lambda m: sim_status.append((time.monotonic(), m.data)), queue_size=5)

    master = rosgraph.Master("/soak_bench")
    deadline = time.monotonic() + 90.0
    while True:
        try:
            pid = xmlrpc.client.ServerProxy(master.lookupNode(MANAGER)).getPid("/soak_bench")[2]
            sim_pid = xmlrpc.client.ServerProxy(master.lookupNode("/sim")).getPid("/soak_bench")[2]
            if "waiting_for_goal" in status:
                break
        except Exception:  # noqa: BLE001 - not registered yet
            pass
        if time.monotonic() > deadline or proc.poll() is not None:
            raise RuntimeError(f"the pipeline did not start (see {tmp}/roslaunch.log)")
        time.sleep(0.5)
    pids += [pid, sim_pid]
    goals = [tuple(map(float, world.evaluation.goal)), tuple(map(float, world.evaluation.start[:2]))]
    goal_pub = rospy.Publisher("move_base_simple/goal", PoseStamped, queue_size=1, latch=True)

    def send(k):
        g = PoseStamped()
        g.header.frame_id = "world"
        g.header.stamp = rospy.Time.now()
        g.pose.position.x, g.pose.position.y = goals[k % 2]
        g.pose.orientation.w = 1.0
        goal_pub.publish(g)

    rss = [(0.0, rss_mb(pid))]
    print(f"soak: manager pid {pid}, RSS at start {rss[0][1]:.1f} MB; {args.minutes:g} min, warm-up {args.warmup:g} min",
          flush=True)
    if not wait_for(lambda: ros_now() > 0.0, 30.0):
        raise RuntimeError("no /clock from the simulator")
    t0 = time.monotonic()
    ros0 = ros_now()
    measuring.set()
    k, reached, last_goal, n_status = 0, 0, t0, 0
    send(k)
    accepted = False  # a goal sent before tf has world -> odom is dropped by the planner: resend until taken
    end = t0 + 60.0 * args.minutes
    next_sample = t0 + 5.0
    died = False
    while time.monotonic() < end:
        time.sleep(0.2)
        now = time.monotonic()
        new = status[n_status:]
        n_status = len(status)
        accepted = accepted or any(s != "waiting_for_goal" and s != "goal_reached" for s in new)
        if not accepted and now - last_goal > 2.0:
            send(k)
            last_goal = now
        elif "goal_reached" in new or now - last_goal > 90.0:
            accepted = False
            reached += "goal_reached" in new
            k += 1
            send(k)
            last_goal = now
        if now >= next_sample:
            next_sample += 5.0
            r = rss_mb(pid)
            if r is None or not alive(pid):
                died = True
                break
            rss.append((now - t0, r))
            if len(rss) % 12 == 1:
                with lock:
                    c = dict(counts)
                print(f"soak: {(now - t0) / 60:5.1f} min  RSS {r:7.1f} MB  costmaps {c.get('costmap', 0)}  "
                      f"cmd_vel {c.get('cmd_vel', 0)}  goals reached {reached}  errors {sum(errors.values())}",
                      flush=True)
        if proc.poll() is not None:
            died = True
            break
    measuring.clear()
    wall = time.monotonic() - t0
    ros_s = max(ros_now() - ros0, 1e-9)
    final = rss_mb(pid)
    if final is not None:
        rss.append((wall, final))
    w0 = 60.0 * args.warmup
    after = [(t, r) for t, r in rss if t >= w0] or list(rss)
    first = [r for t, r in after if t < w0 + 60.0] or [rss[-1][1]]
    last = [r for t, r in after if t >= wall - 60.0] or [rss[-1][1]]
    ref, fin = float(np.median(first)), float(np.median(last))
    growth = fin - ref
    slope = np.polyfit([t for t, _ in after], [r for _, r in after], 1)[0] * 60.0 if len(after) >= 3 else float("nan")

    print()
    print(f"== soak bench: {args.world}, {wall / 60:.1f} min wall, {ros_s / 60:.1f} min of ROS time "
          f"(simulator at {ros_s / wall:.2f}x real time)")
    print(f"manager RSS: start {rss[0][1]:.1f} MB, first minute after the {args.warmup:g} min warm-up {ref:.1f} MB "
          f"(median), last minute {fin:.1f} MB (median), end {rss[-1][1]:.1f} MB, min/max after the warm-up "
          f"{min(r for _, r in after):.1f}/{max(r for _, r in after):.1f} MB; growth {growth:+.1f} MB "
          f"(bound {args.max_growth_mb:g} MB), fitted slope {slope:+.2f} MB/min")
    for name in ("camera", "costmap", "ipt", "ipt complete", "cmd_vel", "cmd_vel moving"):
        print(f"  {name:15s} {counts.get(name, 0):7d}  ({counts.get(name, 0) / ros_s:5.1f} per s of ROS time)")
    print(f"  distinct stamps camera {len(cam_stamps)}, costmap {len(grid_stamps)} (frames without a costmap: "
          f"{len(cam_stamps - grid_stamps)})")
    print(f"  goals reached   {reached:7d}  (goals sent {k + 1})")
    if sim_status:
        print(f"  simulator       {sim_status[-1][1]}")
    per_min = [float(np.median([r for t, r in rss if m * 60.0 <= t < (m + 1) * 60.0]))
               for m in range(int(np.ceil(wall / 60.0))) if any(m * 60.0 <= t < (m + 1) * 60.0 for t, _ in rss)]
    print("manager RSS per minute, median (MB): " + ", ".join(f"{r:.0f}" for r in per_min))
    print(f"latency camera stamp -> costmap : {percentiles(cam_to_grid)}")
    print(f"latency costmap -> cmd_vel      : {percentiles(grid_to_cmd)}")
    print(f"latency camera stamp -> cmd_vel : {percentiles(cam_to_cmd)}")
    print(f"errors logged: {sum(errors.values())}" + ("" if errors else " (none)"))
    for text, n in errors.most_common(20):
        print(f"  {n:5d} x {text}")
    rospy.signal_shutdown("soak done")
    fail = []
    if died:
        fail.append("the manager or roslaunch died")
    if not counts.get("costmap") or not counts.get("cmd_vel"):
        fail.append("no costmap or no cmd_vel flowed")
    if not (growth <= args.max_growth_mb):
        fail.append(f"RSS grew by {growth:.1f} MB after the warm-up (bound {args.max_growth_mb:g} MB)")
    print("RESULT:", "FAIL: " + "; ".join(fail) if fail else "PASS")
    return 1 if fail else 0


if __name__ == "__main__":
    main()
