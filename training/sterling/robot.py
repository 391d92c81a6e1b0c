"""Robot configuration (config/spot.yaml, config/jackal.yaml), shared by simulation and training."""
import dataclasses
from typing import Dict

import numpy as np

import sterling._core as core

from .config import Section, load_yaml, resolve_config

# Channels of each IPT stream as the published STERLING code selects them, defined once in the core
# (core/ipt_channels.hpp) for the IPT nodelet and the extraction alike.
LEG_JOINTS = list(core.default_leg_joints())
FEET = list(core.FOOT_NAMES)
STREAM_CHANNELS = {name: core.ipt_channels(name) for name in ("imu", "legs", "feet")}


@dataclasses.dataclass
class CameraConfig:
    topic: str
    info_topic: str
    frame: str
    width: int
    height: int
    rate: float
    fx: float
    fy: float
    cx: float
    cy: float
    position: np.ndarray
    pitch: float  # rad
    yaw: float  # rad
    jpeg_quality: int

    @property
    def K(self):
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def T_base_camera(self, roll=0.0, pitch=0.0, dz=0.0):
        """Optical frame -> base_link; roll/pitch/dz perturb the body (simulated gait motion)."""
        level = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        T = np.eye(4)
        T[:3, :3] = _rz(self.yaw) @ _ry(self.pitch) @ level
        T[:3, 3] = self.position
        if roll or pitch or dz:
            B = np.eye(4)
            B[:3, :3] = _ry(pitch) @ _rx(roll)
            B[2, 3] = dz
            T = B @ T
        return T

    def model(self, **perturbation):
        return core.GroundPlaneCamera(self.K, self.T_base_camera(**perturbation), self.width, self.height)


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclasses.dataclass
class StreamConfig:
    name: str
    topic: str
    rate: float
    bins: int
    channels: int


@dataclasses.dataclass
class RobotConfig:
    path: str
    name: str
    kind: str
    footprint: np.ndarray
    base_frame: str
    odom_frame: str
    world_frame: str
    camera: CameraConfig
    bev: dict
    patch: dict
    viewpoints: dict
    ipt_window: float
    ipt_params: dict
    streams: Dict[str, StreamConfig]
    odom_topic: str
    odom_rate: float
    sim: dict
    costmap: dict  # the costmap nodelet's section, checked and defaulted (_costmap_section)
    # The 12 leg joints whose position, velocity and effort make the legs stream (ipt/joints, as the
    # IPT nodelet reads it): spot_ros names them front_left_hip_x ..., the simulator fl_hip_x ...
    joints: list = dataclasses.field(default_factory=lambda: list(LEG_JOINTS))

    @property
    def legged(self):
        return self.kind == "legged"

    def bev_spec(self):
        return core.BevSpec(**self.bev)

    def spectral_window(self):
        return core.SpectralWindow(
            [dict(name=s.name, rate=s.rate, channels=s.channels, bins=s.bins) for s in self.streams.values()],
            window=self.ipt_window, **self.ipt_params)

    def viewpoint_buffer(self):
        return core.ViewpointBuffer(self.bev_spec(), min_travel=self.viewpoints["min_travel"],
                                    max_frames=self.viewpoints["max_frames"],
                                    max_distance=self.viewpoints["max_distance"], patch_px=self.patch["px"],
                                    patch_m=self.patch["m"], min_valid_fraction=self.patch["min_valid_fraction"])


def _costmap_section(s, base_frame, odom_frame):
    """The robot YAML's `costmap` section (read by the costmap nodelet, whose ranges these are), every
    key checked and defaulted when the robot is loaded, as the plain dict the benchmark reads: a
    malformed key fails every command that loads the robot, naming the file, even one that never
    builds a costmap (geometric-only), as the nodelet would refuse it."""
    novelty, tiler = core.NoveltyParams(), core.TilerParams()  # the defaults live in the core structs
    out = dict(threads=s.number("threads", 2, lo=0, hi=64, integer=True),
               min_valid_fraction=s.number("min_valid_fraction", tiler.min_valid_fraction, lo=0.0, hi=1.0),
               stride_px=s.number("stride_px", tiler.stride_px, lo=0, hi=1024, integer=True),
               novelty=s.boolean("novelty", novelty.enabled),
               novel_cost=s.number("novel_cost", novelty.novel_cost, lo=0.0, hi=1.0),
               # "" = the BEV's own frame (the robot's base frame); the nodelet takes any tf frame,
               # these tools the two they can place a grid in
               frame=s.string("frame", "", choices={"", base_frame, odom_frame}),
               # checked against the model's clusters when the nodelet loads it
               preference_order=s.string("preference_order", ""))
    s.reject_unknown()
    return out


def _sim_section(s):
    """The robot YAML's `sim` section (the simulator's motion, odometry, IMU, lighting and laser
    models), every key checked and defaulted, as the plain dict the simulator reads."""
    def pair(name, default, lo=0.0):
        return s.vector(name, 2, default, lo=lo)

    out = dict(
        max_speed=s.number("max_speed", 1.6, lo=0.05, hi=20.0), max_yaw_rate=s.number("max_yaw_rate", 1.5, lo=0.05, hi=20.0),
        max_accel=s.number("max_accel", 1.0, lo=0.01, hi=100.0), max_decel=s.number("max_decel", 1.5, lo=0.01, hi=100.0),
        max_yaw_accel=s.number("max_yaw_accel", 3.0, lo=0.01, hi=100.0),
        odom_scale_std=s.number("odom_scale_std", 0.02, lo=0.0, hi=0.5),
        odom_yaw_bias_std=s.number("odom_yaw_bias_std", 0.01, lo=0.0, hi=1.0),
        odom_noise=pair("odom_noise", [0.02, 0.02]), imu_noise=pair("imu_noise", [0.03, 0.004]),
        body_resonance=s.number("body_resonance", 22.0, lo=0.5, hi=500.0),
        gait_frequency=pair("gait_frequency", [1.5, 0.5]))
    li = s.section("lighting", {})
    out["lighting"] = dict(
        exposure_std=li.number("exposure_std", 0.12, lo=0.0, hi=2.0),
        white_balance_std=li.number("white_balance_std", 0.03, lo=0.0, hi=1.0),
        cloud_shadow=li.number("cloud_shadow", 0.35, lo=0.0, hi=1.0), cloud_speed=li.number("cloud_speed", 0.8, lo=0.0, hi=50.0),
        sensor_noise=li.number("sensor_noise", 2.5, lo=0.0, hi=100.0), vignetting=li.number("vignetting", 0.25, lo=0.0, hi=1.0))
    li.reject_unknown()
    sc = s.section("scan", {})
    out["scan"] = dict(topic=sc.string("topic", "/scan"), frame=sc.string("frame", "laser"),
                       rate=sc.number("rate", 10.0, lo=0.5, hi=100.0), range_max=sc.number("range_max", 8.0, lo=0.1, hi=100.0),
                       fov_deg=sc.number("fov_deg", 270.0, lo=1.0, hi=360.0), beams=sc.number("beams", 271, lo=2, hi=10000, integer=True))
    for key in ("topic", "frame"):
        if not out["scan"][key]:
            raise sc.error(key, "must not be empty")
    sc.reject_unknown()
    s.reject_unknown()
    return out


def load_robot(name_or_path):
    path = resolve_config(name_or_path)
    d = Section(load_yaml(path), path)
    r = d.section("robot")
    kind = r.string("kind", choices={"legged", "wheeled"})
    robot = dict(name=r.string("name"), kind=kind, footprint=np.array(r.vector("footprint", 2, lo=0.05)),
                 base_frame=r.string("base_frame", "base_link"), odom_frame=r.string("odom_frame", "odom"),
                 world_frame=r.string("world_frame", "world"))
    r.reject_unknown()
    c = d.section("camera")
    cam = CameraConfig(
        topic=c.string("topic"), info_topic=c.string("info_topic"), frame=c.string("frame"),
        width=c.number("width", lo=16, hi=8192, integer=True), height=c.number("height", lo=16, hi=8192, integer=True),
        rate=c.number("rate", lo=0.1, hi=120.0), fx=c.number("fx", lo=1.0), fy=c.number("fy", lo=1.0),
        cx=c.number("cx"), cy=c.number("cy"), position=np.array(c.vector("position", 3)),
        pitch=np.deg2rad(c.number("pitch_deg", lo=-90.0, hi=90.0)), yaw=np.deg2rad(c.number("yaw_deg", 0.0)),
        jpeg_quality=c.number("jpeg_quality", 90, lo=1, hi=100, integer=True))
    c.reject_unknown()
    if cam.position[2] <= 0:
        raise c.error("position", "the camera must be above the ground (z > 0)")
    b = d.section("bev")
    # The BEV nodelet's ranges (ros_glue::loadBevSpec), so one robot file is accepted or refused by both.
    bev = dict(resolution=b.number("resolution", lo=1.0, hi=1000.0), x_min=b.number("x_min", lo=-50.0, hi=50.0),
               x_max=b.number("x_max", lo=-50.0, hi=100.0), half_width=b.number("half_width", lo=0.05, hi=50.0))
    b.reject_unknown()
    p = d.section("patch")
    patch = dict(px=p.number("px", lo=2, hi=1024, integer=True), m=p.number("m", lo=0.01, hi=10.0),
                 min_valid_fraction=p.number("min_valid_fraction", lo=0.0, hi=1.0))
    p.reject_unknown()
    v = d.section("viewpoints")
    vp = dict(min_travel=v.number("min_travel", lo=0.0), max_frames=v.number("max_frames", lo=1, integer=True),
              max_distance=v.number("max_distance", lo=0.01))
    v.reject_unknown()
    ipt = d.section("ipt")
    window = ipt.number("window", lo=0.1, hi=60.0)
    wp = core.SpectralWindowParams()  # the defaults live in the core struct
    window_params = {"max_latency": ipt.number("max_latency", wp.max_latency, lo=0.0, hi=10.0),
                     "max_gap_periods": ipt.number("max_gap_periods", wp.max_gap_periods, lo=1.0, hi=1000.0)}
    # The runtime nodelet's keys (src/nodelets/ipt_nodelet.cpp), checked here as there, so that one
    # robot file is accepted or refused by both.
    ipt.number("publish_rate", 10.0, lo=0.1, hi=200.0)
    ipt.number("max_future", wp.max_future, lo=0.0, hi=10.0)
    joints = ipt.raw("joints", None)
    if joints is not None and not (isinstance(joints, list) and all(isinstance(j, str) for j in joints)):
        raise ipt.error("joints", f"expected a list of {core.LEG_JOINT_COUNT} joint names")
    fault = core.check_leg_joints(joints) if joints is not None else ""
    if fault:
        raise ipt.error("joints", fault)
    joints = list(joints) if joints is not None else list(LEG_JOINTS)
    streams_sec = ipt.section("streams")
    streams = {}
    allowed = {"imu"} | ({"legs", "feet"} if kind == "legged" else set())
    for name in streams_sec.data:
        s = streams_sec.section(name)
        if name not in allowed:
            raise s.error("", f"unknown stream for a {kind} robot (known: {', '.join(sorted(allowed))})")
        streams[name] = StreamConfig(name, s.string("topic"), s.number("rate", lo=0.5, hi=10000.0),
                                     s.number("bins", 0, lo=0, hi=100000, integer=True), STREAM_CHANNELS[name])
        s.reject_unknown()
    streams_sec.used.update(streams)
    ipt.reject_unknown()
    o = d.section("odometry")
    odom_topic, odom_rate = o.string("topic"), o.number("rate", lo=1.0, hi=1000.0)
    o.reject_unknown()
    if "imu" not in streams:  # every robot has one; the simulator's IPT model starts from it
        raise streams_sec.error("imu", "missing (required)")
    sim = _sim_section(d.section("sim", {}))
    d.raw("planner", {})  # runtime-only (read by the planner nodelet; navigator_params checks every field)
    costmap = _costmap_section(d.section("costmap", {}), robot["base_frame"], robot["odom_frame"])
    d.reject_unknown()
    cfg = RobotConfig(path=path, camera=cam, bev=bev, patch=patch, viewpoints=vp, ipt_window=window,
                      ipt_params=window_params,
                      streams=streams, odom_topic=odom_topic, odom_rate=odom_rate, sim=sim, costmap=costmap,
                      joints=joints, **robot)
    try:  # the core validates what it will be given: fail here, naming the file
        cfg.bev_spec()
        cfg.spectral_window()
        cfg.viewpoint_buffer()
        core.BevProjector(cam.model(), cfg.bev_spec())
    except ValueError as exc:
        raise d.error("", str(exc)) from None
    return cfg
