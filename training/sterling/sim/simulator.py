"""The robot simulator: motion, odometry, IPT, camera, laser and ground truth, one step at a time.

`Simulator.step(v_cmd, w_cmd)` advances by one odometry period and returns the events (sensor
samples) of that step in stamp order. Events are plain Python/numpy data; `rosio` turns them into
ROS messages, for a bag (`simulate`) or live topics (the closed-loop node).
"""
import dataclasses
import math
from typing import Any, List, Optional

import numpy as np

from .camera import CameraSim
from .ipt import IptModel

RANGE_MIN = 0.05  # m, the simulated scanner's sensor_msgs/LaserScan range_min


@dataclasses.dataclass
class Event:
    kind: str  # imu, legs, feet, odom, camera, terrain, pose, scan
    stamp: float
    data: Any


class Simulator:
    def __init__(self, world, robot, seed, start=None, t0=1000.0, camera=True, scan=False):
        self.world, self.robot = world, robot
        self.library = world.library
        seeds = np.random.SeedSequence(seed).spawn(6)
        self.rng_motion, rng_ipt, rng_cam, self.rng_odom, self.rng_teleop, self.rng_misc = (
            np.random.default_rng(s) for s in seeds)
        sim = robot.sim
        self.max_speed = float(sim.get("max_speed", 1.6))
        self.max_yaw_rate = float(sim.get("max_yaw_rate", 1.5))
        self.max_accel = float(sim.get("max_accel", 1.0))
        self.max_decel = float(sim.get("max_decel", 1.5))
        self.max_yaw_accel = float(sim.get("max_yaw_accel", 3.0))
        self.odom_scale = 1.0 + float(sim.get("odom_scale_std", 0.02)) * self.rng_odom.standard_normal()
        self.yaw_bias = float(sim.get("odom_yaw_bias_std", 0.01)) * self.rng_odom.standard_normal()
        self.odom_noise = sim.get("odom_noise", [0.02, 0.02])
        self.rate = robot.odom_rate
        self.dt = 1.0 / self.rate
        self.n = int(round(t0 * self.rate))  # step counter: t = n / rate (exact grid)
        self.t = self.n / self.rate
        self.pose = np.array(start if start is not None else world_start(world), float)  # true, world frame
        self.v = self.w = 0.0
        self.odom = np.zeros(3)  # odom frame = the start pose
        self.odom_twist = (0.0, 0.0)
        self.ipt = IptModel(robot, rng_ipt, self.t)
        self.camera = CameraSim(robot, rng_cam) if camera else None
        self.cam_rate = robot.camera.rate
        self.k_cam = int(math.floor(self.t * self.cam_rate)) + 1
        self.terrain_rate = 25.0
        self.k_terrain = int(math.floor(self.t * self.terrain_rate)) + 1
        scan_cfg = sim.get("scan", {})
        self.scan_cfg = scan_cfg if scan else None
        self.scan_rate = float(scan_cfg.get("rate", 10.0))
        self.k_scan = int(math.floor(self.t * self.scan_rate)) + 1
        self.radius = 0.5 * float(min(robot.footprint))
        self.collisions = 0
        self.distance = 0.0
        self.terrain_id, self._feel = world.ground_at(*self.pose[:2])

    # --- state -----------------------------------------------------------------------------------
    @property
    def feel(self):
        """The Feel under the robot: its terrain's, shifted by the world's and the region's `feel`."""
        return self._feel

    def place(self, pose):
        """Carry the robot to a world pose and stand it still (an operator's intervention). The
        odometry does not see it: its estimate continues, so world -> odom jumps, as after a
        relocalisation."""
        self.pose = np.array(pose, float)
        self.v = self.w = 0.0
        self.terrain_id, self._feel = self.world.ground_at(*self.pose[:2])

    def odom_pose(self):
        return self.odom.copy()

    # --- one step --------------------------------------------------------------------------------
    def step(self, v_cmd, w_cmd, render=True) -> List[Event]:
        dt = self.dt
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            v_cmd, w_cmd = 0.0, 0.0
        v_target = min(max(v_cmd, -0.5), self.max_speed)
        w_target = min(max(w_cmd, -self.max_yaw_rate), self.max_yaw_rate)
        dv = v_target - self.v
        lim = (self.max_accel if abs(v_target) > abs(self.v) else self.max_decel) * dt
        dv = min(max(dv, -lim), lim)
        self.v += dv
        dw = min(max(w_target - self.w, -self.max_yaw_accel * dt), self.max_yaw_accel * dt)
        self.w += dw
        feel = self.feel
        v_true = self.v * (1.0 - feel.drag)
        x, y, yaw = self.pose
        mid = yaw + 0.5 * self.w * dt
        nx, ny = x + v_true * dt * math.cos(mid), y + v_true * dt * math.sin(mid)
        if self.world.obstacle_distance(nx, ny) < self.radius:
            self.collisions += 1  # blocked: the robot stops against the obstacle
            self.v = v_true = 0.0
            nx, ny = x, y
        self.pose = np.array([nx, ny, _wrap(yaw + self.w * dt)])
        self.distance += abs(v_true) * dt
        self.terrain_id, self._feel = self.world.ground_at(nx, ny)
        # Odometry: scale error, terrain slip and a yaw-rate bias make it drift from the truth.
        slip = feel.wheel_slip if not self.robot.legged else 0.5 * feel.slip * 10.0
        vm = v_true * self.odom_scale * (1.0 + slip * abs(self.rng_odom.standard_normal())) \
            + self.odom_noise[0] * self.rng_odom.standard_normal()
        wm = self.w + self.yaw_bias + self.odom_noise[1] * self.rng_odom.standard_normal()
        ox, oy, oyaw = self.odom
        omid = oyaw + 0.5 * wm * dt
        self.odom = np.array([ox + vm * dt * math.cos(omid), oy + vm * dt * math.sin(omid), _wrap(oyaw + wm * dt)])
        self.odom_twist = (vm, wm)

        self.n += 1
        self.t = self.n / self.rate
        events: List[Event] = []
        ipt = self.ipt.advance(self.t, v_true, self.w, dv / dt, self.pose[2], feel)
        events += [Event("imu", s[0], s) for s in ipt["imu"]]
        events += [Event("legs", s[0], s) for s in ipt["legs"]]
        events += [Event("feet", s[0], s) for s in ipt["feet"]]
        events.append(Event("odom", self.t, (self.odom.copy(), self.odom_twist)))
        events.append(Event("pose", self.t, self.pose.copy()))
        while self.k_terrain / self.terrain_rate <= self.t + 1e-9:
            stamp = self.k_terrain / self.terrain_rate
            self.k_terrain += 1
            region = self.world.region_at(*self.pose[:2])
            overlay = "leaves" if region is not None and region.leaves > 0 else ""
            events.append(Event("terrain", stamp, (self.terrain_id, self.library[self.terrain_id].name, overlay)))
        while self.camera is not None and self.k_cam / self.cam_rate <= self.t + 1e-9:
            stamp = self.k_cam / self.cam_rate
            self.k_cam += 1
            body = (self.ipt.roll, self.ipt.pitch, self.ipt.dz)
            if render:
                events.append(Event("camera", stamp, self.camera.render(self.world, self.pose.copy(), body, stamp, 1.0 / self.cam_rate)))
            else:  # the caller renders (e.g. in a worker thread): hand it what it needs
                events.append(Event("camera_job", stamp, (self.pose.copy(), body)))
        while self.scan_cfg is not None and self.k_scan / self.scan_rate <= self.t + 1e-9:
            stamp = self.k_scan / self.scan_rate
            self.k_scan += 1
            events.append(Event("scan", stamp, self.scan()))
        events.sort(key=lambda e: e.stamp)
        return events

    def scan(self):
        """Planar laser ranges (m) to the obstacle boxes; inf where nothing is within range."""
        cfg = self.scan_cfg
        fov = math.radians(float(cfg.get("fov_deg", 270.0)))
        beams = int(cfg.get("beams", 271))
        rmax = float(cfg.get("range_max", 8.0))
        angles = np.linspace(-fov / 2, fov / 2, beams)
        ranges = np.full(beams, np.inf)
        x, y, yaw = self.pose
        d = np.stack([np.cos(angles + yaw), np.sin(angles + yaw)], axis=1)
        for ob in self.world.obstacles:
            c = ob.corners()
            for i in range(4):
                a, b = c[i], c[(i + 1) % 4]
                e = b - a
                denom = d[:, 0] * e[1] - d[:, 1] * e[0]
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = ((a[0] - x) * e[1] - (a[1] - y) * e[0]) / denom
                    u = ((a[0] - x) * d[:, 1] - (a[1] - y) * d[:, 0]) / denom
                hit = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
                ranges = np.where(hit & (t < ranges), t, ranges)
        ranges[ranges > rmax] = np.inf
        return {"angle_min": -fov / 2, "angle_max": fov / 2, "angle_increment": fov / (beams - 1),
                "range_min": RANGE_MIN, "range_max": rmax, "ranges": ranges}


def world_start(world):
    if world.evaluation is not None:
        return world.evaluation.start.copy()
    return np.array([0.5 * (world.x_min + world.x_max), 0.5 * (world.y_min + world.y_max), 0.0])


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class TeleopPolicy:
    """Teleoperation-like random driving: smooth random speed (0.3-1.5 m/s) and curvature.

    With a `region`, the robot stays inside it (as in the paper's one-terrain trajectories): when
    the point it will reach in about 1.5 m leaves the region (or comes near an obstacle or the
    world's edge), it steers back toward the region's interior."""

    def __init__(self, world, rng, region=None, speed_range=(0.3, 1.5)):
        self.world, self.rng, self.region = world, rng, region
        self.vmin, self.vmax = speed_range
        self.speed = float(rng.uniform(self.vmin, self.vmax))
        self.curv = 0.0
        self.target = None
        if region is not None:
            self.centre = region.polygon.mean(axis=0)
        else:
            self.centre = np.array([0.5 * (world.x_min + world.x_max), 0.5 * (world.y_min + world.y_max)])
        self.recovering = 0.0

    def allowed(self, x, y):
        if self.region is not None and not self.region.contains(x, y, margin=0.4):
            return False
        return self.world.is_free(x, y, margin=0.8)

    def __call__(self, pose, dt):
        rng = self.rng
        a_s, a_c = math.exp(-dt / 6.0), math.exp(-dt / 3.0)
        mean_v = 0.5 * (self.vmin + self.vmax)
        self.speed = mean_v + a_s * (self.speed - mean_v) + math.sqrt(1 - a_s * a_s) * 0.35 * rng.standard_normal()
        self.speed = min(max(self.speed, self.vmin), self.vmax)
        self.curv = a_c * self.curv + math.sqrt(1 - a_c * a_c) * 0.5 * rng.standard_normal()
        self.curv = min(max(self.curv, -1.2), 1.2)
        x, y, yaw = pose
        look = 1.0 + self.speed
        lx, ly = x + look * math.cos(yaw), y + look * math.sin(yaw)
        if not self.allowed(lx, ly):
            self.recovering += dt
            err = _wrap(math.atan2(self.centre[1] - y, self.centre[0] - x) - yaw)
            curv = min(max(2.0 * err, -1.5), 1.5)
            v = self.vmin if self.recovering < 8.0 else 0.1  # stuck: turn nearly in place
            return v, v * curv if self.recovering < 8.0 else 1.0 * math.copysign(1.0, err)
        self.recovering = 0.0
        return self.speed, self.speed * self.curv
