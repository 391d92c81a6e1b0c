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

from ..config import SEED_MAX
from ..robot import load_robot
from .rosio import POSE_TOPIC, TERRAIN_MAP_TOPIC, MessageFactory, stamp, yaw_quat
from .simulator import Simulator, world_start
from .world import World


def _param(name, default, kind, lo=None, hi=None):
    """~name as `kind` (bool, int or float) within [lo, hi]: a ValueError naming it otherwise (bool("false")
    was True; float("fast") a bare traceback)."""
    value = rospy.get_param(name, default)
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if kind is int and value != int(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        bound = f">= {lo}" if hi is None else f"<= {hi}" if lo is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be {bound}, got {value!r}")
    return kind(value)


class SimNode:
    def __init__(self):
        world = World(rospy.get_param("~world", "campus"))
        robot = load_robot(rospy.get_param("~robot", "spot"))
        start = rospy.get_param("~start", [])
        if start:
            if len(start) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in start):
                raise ValueError(f"~start must be [x m, y m, yaw deg], got {start!r}")
            start = (float(start[0]), float(start[1]), math.radians(float(start[2])))
        else:
            start = tuple(world_start(world))
        self.speed = _param("~speed", 1.0, float, 0.01, 100.0)
        self.publish_clock = _param("~publish_clock", self.speed != 1.0, bool)
        self.cmd_timeout = _param("~cmd_timeout", 0.5, float, 0.01, 60.0)
        self.duration = _param("~duration", 0.0, float, 0.0, None)
        self.sim = Simulator(world, robot, seed=_param("~seed", 0, int, 0, SEED_MAX), start=start,
                             t0=_start_time(self.publish_clock), scan=_param("~scan", True, bool))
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
