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
import os
import signal
import socket
import subprocess
import time

import numpy as np

from .io import atomic_path, atomic_write_text

log = logging.getLogger("sterling.drive")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def drive(world_name, model, out_dir, robot="spot", speed=1.0, timeout=120.0, seed=0, use_terrain=True,
          variant="default"):
    from .sim.world import World

    os.makedirs(out_dir, exist_ok=True)
    world = World(world_name)
    if world.evaluation is None:
        raise ValueError(f"{world.path}: no evaluation section (start, goal) to drive to")
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1")
    os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME")})
    launch_log = open(os.path.join(out_dir, "roslaunch.log"), "w")
    cmd = ["roslaunch", "-p", str(port), "sterling", "sim.launch", f"world:={world_name}", f"robot:={robot}",
           f"model:={os.path.abspath(model) if model else ''}", f"speed:={speed}", f"seed:={seed}",
           f"use_terrain:={'true' if use_terrain else 'false'}", "sim_clock:=true"]
    log.info("drive: %s", " ".join(cmd))
    proc = subprocess.Popen(cmd, env=env, stdout=launch_log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        return _run(world, variant, proc, out_dir, timeout, speed)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
        launch_log.close()


def _run(world, variant, proc, out_dir, timeout, speed):
    import cv2
    import rospy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    from sterling.msg import TerrainLabel

    from .benchmark import EnvSpec, plot_env, ranking_of

    deadline = time.monotonic() + 60.0
    while True:  # the master comes up with roslaunch
        try:
            rospy.init_node("sterling_drive", anonymous=True, disable_signals=True)
            break
        except Exception:  # noqa: BLE001 - rospy raises several kinds while the master starts
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError(f"roslaunch did not come up (see {out_dir}/roslaunch.log)")
            time.sleep(0.5)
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
    # Terrains by distance driven on them (the /sim/terrain stream is 25 Hz; poses 50 Hz).
    per = {}
    for name in terrains:
        per[name] = per.get(name, 0) + 1
    total = max(sum(per.values()), 1)
    traversed = {k: round(length * v / total, 2) for k, v in sorted(per.items(), key=lambda kv: -kv[1])}
    tiers = ranking_of(world, variant)
    rank = world.evaluation.rank(variant)
    res = {"world": world.name, "reached": reached, "status": status[-1] if status else "", "time_s": float(traj[-1][0] - t_sim0),
           "length_m": length, "min_goal_distance_m": float(dist.min()), "traversed_m": traversed,
           "worst_traversed": max(traversed, key=lambda t: rank.get(t, len(tiers))) if traversed else None}
    pics = {"trajectory": os.path.join(out_dir, "trajectory.png")}
    plot_env(world, EnvSpec(world.name, world.name, variant), tiers, {"sterling": [xy]}, pics["trajectory"])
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
