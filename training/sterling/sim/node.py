"""Closed-loop simulator node: `cmd_vel` in, the robot's sensor topics out (same as the bags).

    rosrun sterling sim_node _world:=env1 _robot:=spot _speed:=1.0

Parameters (private):
  ~world (str, campus)      world name in config/worlds or a YAML path
  ~robot (str, spot)        spot, jackal or a robot YAML path
  ~seed (int, 0)            random seed (sensor noise, lighting, odometry error), in [0, 2**32 - 1]
  ~start (list, [])         start pose [x m, y m, yaw deg]; default: the world's evaluation start
  ~speed (float, 1.0)       simulated seconds per wall-clock second (> 1: faster than real time;
                            then set /use_sim_time true: this node publishes /clock)
  ~publish_clock (bool)     publish /clock (default: true when ~speed != 1)
  ~cmd_timeout (float, 0.5) s in [0.01, 60]; without a new cmd_vel for this long the robot is told to stop
  ~scan (bool, true)        publish the laser scan of the obstacles
  ~duration (float, 0)      s of simulated time after which the node exits (0 = run until shutdown)
Topics: subscribes cmd_vel (geometry_msgs/Twist); publishes the camera (JPEG + camera_info), IMU,
joint and foot states (legged), odometry + /tf, /tf_static, the laser scan, /sim/pose,
/sim/terrain, /sim/terrain_map (latched) and /sim/status (std_msgs/String, key=value pairs).
"""
import math
import threading
import time

import rospy
from geometry_msgs.msg import TransformStamped, Twist
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from ..config import SEED_MAX, Section
from ..robot import load_robot
from .rosio import POSE_TOPIC, TERRAIN_MAP_TOPIC, MessageFactory, stamp, yaw_quat
from .simulator import Simulator, world_start
from .world import World


def node_params(private, node_name):
    """The node's private parameters (`rospy.get_param("~")`), typed and bounded by config.Section as
    every YAML of the project is: a value of the wrong type or range, or an unknown key (a typo such
    as `~cmd_timout`), is a ConfigError naming the node and the parameter (bool("false") was True)."""
    s = Section(private if isinstance(private, dict) else {}, node_name)
    p = dict(world=s.string("world", "campus"), robot=s.string("robot", "spot"),
             seed=s.number("seed", 0, lo=0, hi=SEED_MAX, integer=True),
             speed=s.number("speed", 1.0, lo=0.01, hi=100.0))
    start = s.vector("start", default=[])
    if start and len(start) != 3:
        raise s.error("start", f"expected [x m, y m, yaw deg], got {start!r}")
    p["start"] = (start[0], start[1], math.radians(start[2])) if start else None
    p.update(publish_clock=s.boolean("publish_clock", p["speed"] != 1.0),
             cmd_timeout=s.number("cmd_timeout", 0.5, lo=0.01, hi=60.0),
             duration=s.number("duration", 0.0, lo=0.0), scan=s.boolean("scan", True))
    s.reject_unknown()
    return p


class SimNode:
    def __init__(self):
        p = node_params(rospy.get_param("~", {}), rospy.get_name())
        world = World(p["world"])
        robot = load_robot(p["robot"])
        start = p["start"] or tuple(world_start(world))
        self.speed, self.publish_clock = p["speed"], p["publish_clock"]
        self.cmd_timeout, self.duration = p["cmd_timeout"], p["duration"]
        self.sim = Simulator(world, robot, seed=p["seed"], start=start, t0=_start_time(self.publish_clock), scan=p["scan"])
        self.factory = MessageFactory(robot)
        self.pubs = {}
        self.lock = threading.Lock()
        self.cmd = (0.0, 0.0)
        self.cmd_stamp = -1e9
        self.bad_cmds = 0
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.publish_clock else None
        self.status_pub = rospy.Publisher("/sim/status", String, queue_size=1, latch=True)
        # Raw frames too, only while someone (rviz) listens: the bags carry JPEG only.
        self.raw_pub = rospy.Publisher(robot.camera.topic, Image, queue_size=2)
        rospy.Subscriber("cmd_vel", Twist, self.on_cmd, queue_size=1)
        t0 = self.sim.t
        self._publish("/tf_static", self.factory.static_tf(t0), latch=True)
        self._publish(TERRAIN_MAP_TOPIC, self.factory.terrain_map(world, t0), latch=True)
        rospy.loginfo("sim_node: world %s, robot %s, start (%.2f, %.2f, %.0f deg), %.2fx real time",
                      world.name, robot.name, start[0], start[1], math.degrees(start[2]), self.speed)

    def _publish(self, topic, msg, latch=False):
        pub = self.pubs.get(topic)
        if pub is None:
            pub = self.pubs[topic] = rospy.Publisher(topic, type(msg), queue_size=50, latch=latch)
        pub.publish(msg)

    def localisation_tf(self, sim):
        """world -> odom at 10 Hz: what a localiser would publish (here from the true pose), so a
        goal given in the world frame stays put while the odometry drifts."""
        x, y, t = sim.pose
        ox, oy, ot = sim.odom
        yaw = t - ot
        c, s = math.cos(yaw), math.sin(yaw)
        tf = TransformStamped()
        tf.header.stamp = stamp(sim.t)
        tf.header.frame_id, tf.child_frame_id = sim.robot.world_frame, sim.robot.odom_frame
        tf.transform.translation.x = x - (c * ox - s * oy)
        tf.transform.translation.y = y - (s * ox + c * oy)
        tf.transform.rotation = yaw_quat(yaw)
        return TFMessage([tf])

    def on_cmd(self, msg):
        v, w = msg.linear.x, msg.angular.z
        if not (math.isfinite(v) and math.isfinite(w)):
            self.bad_cmds += 1
            rospy.logerr_throttle(5.0, "sim_node: cmd_vel with a non-finite velocity (%r, %r) ignored" % (v, w))
            return
        with self.lock:
            self.cmd = (v, w)
            self.cmd_stamp = self.sim.t

    def run(self):
        sim = self.sim
        t_wall0, t_sim0 = time.monotonic(), sim.t
        steps = 0
        while not rospy.is_shutdown():
            with self.lock:
                v, w = self.cmd if sim.t - self.cmd_stamp <= self.cmd_timeout else (0.0, 0.0)
            events = sim.step(v, w)
            if self.clock_pub is not None:
                self.clock_pub.publish(Clock(stamp(sim.t)))
            for ev in events:
                jpeg = sim.camera.encode(ev.data) if ev.kind == "camera" else None
                if ev.kind == "camera" and self.raw_pub.get_num_connections() > 0:
                    raw = Image(height=ev.data.shape[0], width=ev.data.shape[1], encoding="bgr8",
                                step=ev.data.shape[1] * 3, data=ev.data.tobytes())
                    raw.header.stamp, raw.header.frame_id = stamp(ev.stamp), sim.robot.camera.frame
                    self.raw_pub.publish(raw)
                for topic, msg in self.factory.convert(ev, jpeg=jpeg):
                    self._publish(topic, msg)
            steps += 1
            if steps % max(1, int(sim.rate) // 10) == 0:
                self._publish("/tf", self.localisation_tf(sim))
            if steps % int(sim.rate) == 0:
                self.status_pub.publish(String(
                    f"t={sim.t:.2f} x={sim.pose[0]:.3f} y={sim.pose[1]:.3f} yaw={sim.pose[2]:.3f} "
                    f"terrain={sim.library[sim.terrain_id].name} distance={sim.distance:.2f} "
                    f"collisions={sim.collisions} bad_cmds={self.bad_cmds}"))
            if self.duration > 0 and sim.t - t_sim0 >= self.duration:
                rospy.loginfo("sim_node: %.1f s simulated, exiting", sim.t - t_sim0)
                break
            lag = (t_wall0 + (sim.t - t_sim0) / self.speed) - time.monotonic()
            if lag > 0:
                time.sleep(lag)


def _start_time(sim_clock):
    # With our own /clock, simulated time starts at 1000 s; otherwise stamps follow the wall clock.
    return 1000.0 if sim_clock else math.floor(time.time() * 50.0) / 50.0


def main():
    rospy.init_node("sterling_sim")
    try:
        node = SimNode()
    except (ValueError, OSError) as exc:
        rospy.logfatal("sim_node: %s", exc)
        raise SystemExit(1)
    node.run()
