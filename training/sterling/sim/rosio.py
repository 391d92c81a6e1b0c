"""Simulator events -> ROS 1 messages, and the rosbag writer of `python3 -m sterling simulate`."""
import concurrent.futures
import io
import math
import os

import numpy as np
import rospy
from geometry_msgs.msg import Point, PoseStamped, Quaternion, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, CompressedImage, Imu, JointState, LaserScan
from tf2_msgs.msg import TFMessage

from sterling.msg import FootStates, TerrainLabel, TerrainMap

from .ipt import _quat

TERRAIN_TOPIC = "/sim/terrain"
TERRAIN_MAP_TOPIC = "/sim/terrain_map"
POSE_TOPIC = "/sim/pose"


def stamp(t, kind=rospy.Time):
    """rospy.Time (or `kind`) of t seconds, rounded to the nanosecond (from_sec truncates: 1000.04 ->
    ...039999999)."""
    return kind(0, int(round(t * 1e9)))


class BagStamp(rospy.Time):
    """The receive time a message is written to a bag with. rosbag inserts each one into sorted
    indexes (`bisect.insort`), and genpy's `<` goes through `__cmp__` and two `to_nsec` calls: half
    of that sorting's time in `simulate`. The (secs, nsecs) pair compares the same (genpy keeps
    0 <= nsecs < 1e9); it serialises as rospy.Time."""

    __slots__ = ()

    def __lt__(self, other):
        if type(other) is BagStamp:
            return (self.secs, self.nsecs) < (other.secs, other.nsecs)
        return super().__lt__(other)


def yaw_quat(yaw):
    x, y, z, w = _quat(0.0, 0.0, yaw)
    return Quaternion(x, y, z, w)


class MessageFactory:
    """Builds the ROS messages of one robot's simulated sensors."""

    def __init__(self, robot):
        self.robot = robot
        self.base, self.odom_frame, self.world_frame = robot.base_frame, robot.odom_frame, robot.world_frame
        cam = robot.camera
        info = CameraInfo()
        info.header.frame_id = cam.frame
        info.width, info.height = cam.width, cam.height
        info.distortion_model = "plumb_bob"
        info.D = [0.0] * 5
        info.K = cam.K.ravel().tolist()
        info.R = np.eye(3).ravel().tolist()
        info.P = np.hstack([cam.K, np.zeros((3, 1))]).ravel().tolist()
        self.camera_info = info
        self.topics = {
            "imu": robot.streams["imu"].topic,
            "legs": robot.streams["legs"].topic if "legs" in robot.streams else None,
            "feet": robot.streams["feet"].topic if "feet" in robot.streams else None,
            "odom": robot.odom_topic,
            "camera": cam.topic + "/compressed",
            "camera_info": cam.info_topic,
            "terrain": TERRAIN_TOPIC,
            "pose": POSE_TOPIC,
            "scan": robot.sim.get("scan", {}).get("topic", "/scan"),
        }

    def static_tf(self, t):
        T = self.robot.camera.T_base_camera()
        tf = TransformStamped()
        tf.header.stamp = stamp(t)
        tf.header.frame_id = self.base
        tf.child_frame_id = self.robot.camera.frame
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = T[:3, 3]
        tf.transform.rotation = _rot_quat(T[:3, :3])
        laser = TransformStamped()  # the simulated scanner sits above base_link, level
        laser.header.stamp = stamp(t)
        laser.header.frame_id = self.base
        laser.child_frame_id = self.robot.sim.get("scan", {}).get("frame", "laser")
        laser.transform.translation.z = 0.3
        laser.transform.rotation.w = 1.0
        return TFMessage([tf, laser])

    def terrain_map(self, world, t):
        labels, res = world.label_map()
        m = TerrainMap()
        m.header.stamp = stamp(t)
        m.header.frame_id = self.world_frame
        m.resolution = res
        m.origin_x, m.origin_y = world.x_min, world.y_min
        m.height, m.width = labels.shape
        m.labels = labels.tobytes()
        m.names = world.library.names
        return m

    def convert(self, ev, jpeg=None):
        """[(topic, message)] for one simulator event."""
        t = stamp(ev.stamp)
        k = ev.kind
        if k == "imu":
            _, acc, gyro, q = ev.data
            m = Imu()
            m.header.stamp, m.header.frame_id = t, self.base
            m.orientation = Quaternion(*q)
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro
            m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = acc
            m.orientation_covariance[0] = m.orientation_covariance[4] = m.orientation_covariance[8] = 1e-4
            m.angular_velocity_covariance[0] = m.angular_velocity_covariance[4] = m.angular_velocity_covariance[8] = 1.6e-5
            m.linear_acceleration_covariance[0] = m.linear_acceleration_covariance[4] = m.linear_acceleration_covariance[8] = 1e-3
            return [(self.topics["imu"], m)]
        if k == "legs":
            _, names, pos, vel, eff = ev.data
            m = JointState()
            m.header.stamp = t
            m.name, m.position, m.velocity, m.effort = list(names), pos, vel, eff
            return [(self.topics["legs"], m)]
        if k == "feet":
            _, names, contact, fpos, pm, ps = ev.data
            m = FootStates()
            m.header.stamp, m.header.frame_id = t, self.base
            m.names, m.contact = list(names), contact
            m.position = [Point(*p) for p in fpos]
            m.penetration_mean, m.penetration_std = pm, ps
            return [(self.topics["feet"], m)]
        if k == "odom":
            pose, (vm, wm) = ev.data
            m = Odometry()
            m.header.stamp, m.header.frame_id, m.child_frame_id = t, self.odom_frame, self.base
            m.pose.pose.position.x, m.pose.pose.position.y = pose[0], pose[1]
            m.pose.pose.orientation = yaw_quat(pose[2])
            m.twist.twist.linear.x, m.twist.twist.angular.z = vm, wm
            tf = TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = t, self.odom_frame, self.base
            tf.transform.translation.x, tf.transform.translation.y = pose[0], pose[1]
            tf.transform.rotation = m.pose.pose.orientation
            return [(self.topics["odom"], m), ("/tf", TFMessage([tf]))]
        if k == "pose":
            p = PoseStamped()
            p.header.stamp, p.header.frame_id = t, self.world_frame
            p.pose.position.x, p.pose.position.y = ev.data[0], ev.data[1]
            p.pose.orientation = yaw_quat(ev.data[2])
            return [(self.topics["pose"], p)]
        if k == "terrain":
            tid, name, overlay = ev.data
            m = TerrainLabel()
            m.header.stamp, m.header.frame_id = t, self.base
            m.id, m.name, m.overlay = tid, name, overlay
            return [(self.topics["terrain"], m)]
        if k == "camera":
            img = CompressedImage()
            img.header.stamp, img.header.frame_id = t, self.robot.camera.frame
            img.format = "jpeg"
            img.data = jpeg
            info = CameraInfo()
            info.header.stamp, info.header.frame_id = t, self.robot.camera.frame
            for f in ("width", "height", "distortion_model", "D", "K", "R", "P"):
                setattr(info, f, getattr(self.camera_info, f))
            return [(self.topics["camera"], img), (self.topics["camera_info"], info)]
        if k == "scan":
            s = ev.data
            m = LaserScan()
            m.header.stamp = t
            m.header.frame_id = self.robot.sim.get("scan", {}).get("frame", "laser")
            m.angle_min, m.angle_max, m.angle_increment = s["angle_min"], s["angle_max"], s["angle_increment"]
            m.range_min, m.range_max = s["range_min"], s["range_max"]
            m.scan_time = 1.0 / 10.0
            m.ranges = s["ranges"].astype(float).tolist()
            return [(self.topics["scan"], m)]
        raise ValueError(f"unknown simulator event kind {k!r}")


def _rot_quat(R):
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0, R[1, 0] - R[0, 1])
    return Quaternion(x, y, z, w)


def latched_header(topic, msg):
    """A bag connection header for `msg` on `topic` that marks the connection as latched."""
    return {"topic": topic, "type": msg._type, "md5sum": msg._md5sum, "message_definition": msg._full_text,
            "latching": "1"}


class BagFile(io.RawIOBase):
    """The file under a `rosbag.Bag` being written. rosbag seeks to the end before every message;
    on Python's buffered file that flushes the buffer (a write and an lseek system call per message,
    about a tenth of `simulate`'s time). Here that seek is free when the position is already the
    end, and writes are gathered into 1 MiB blocks; the bytes written are the same."""

    mode = "w+b"  # rosbag checks for binary mode

    def __init__(self, path, block=1 << 20):
        super().__init__()
        self._f = open(path, "w+b", buffering=0)
        self._buf = bytearray()
        self._block = block
        self._pos = self._end = 0  # logical position and size
        self._buf_at = 0  # file offset of the buffer's first byte

    def _flush_buf(self):
        if self._buf:
            self._f.seek(self._buf_at)
            self._f.write(self._buf)
            self._buf.clear()

    def writable(self):
        return True

    def readable(self):
        return True

    def seekable(self):
        return True

    def write(self, b):
        n = len(b)
        if not self._buf or self._buf_at + len(self._buf) != self._pos:
            self._flush_buf()
            self._buf_at = self._pos
        self._buf += b
        self._pos += n
        self._end = max(self._end, self._pos)
        if len(self._buf) >= self._block:
            self._flush_buf()
        return n

    def tell(self):
        return self._pos

    def seek(self, offset, whence=os.SEEK_SET):
        if whence == os.SEEK_END:
            target = self._end + offset
        elif whence == os.SEEK_CUR:
            target = self._pos + offset
        elif whence == os.SEEK_SET:
            target = offset
        else:
            raise ValueError(f"invalid whence {whence}")
        if target < 0:
            raise ValueError(f"negative seek position {target}")
        self._pos = target
        return target

    def _read_with(self, reader, n):
        """`reader(n)` of the file at the logical position, after the pending writes."""
        self._flush_buf()
        self._f.seek(self._pos)
        data = reader(n)
        self._pos += len(data)
        return data

    def read(self, n=-1):
        return self._read_with(self._f.read, n)

    def readline(self, limit=-1):
        return self._read_with(self._f.readline, limit)

    def truncate(self, size=None):
        self._flush_buf()
        size = self._pos if size is None else size
        self._f.truncate(size)
        self._end = min(self._end, size)
        return size

    def flush(self):
        self._flush_buf()

    def fileno(self):
        return self._f.fileno()

    def close(self):
        if not self.closed:
            try:
                self._flush_buf()
            finally:
                self._f.close()
                super().close()


def write_bag(path, sim, policy, duration, progress=None, description=""):
    """Drives `sim` with `policy` for `duration` s and writes every topic to the bag at `path`.

    The camera frames render in a worker thread (the renderer releases the GIL); they are written
    one camera period late, in a fixed order, so a seed always gives the same bytes."""
    import rosbag

    from ..io import atomic_path

    factory = MessageFactory(sim.robot)
    steps = int(round(duration * sim.rate))
    t0 = sim.t
    with atomic_path(path) as tmp:
        bag = rosbag.Bag(BagFile(tmp), "w")
        try:
            # Written once, so recorded as latched (as sim_node and a robot publish them): `rosbag play`
            # then latches them too, and a tf listener that connects after the first message still
            # gets the camera's mounting (pipeline.test lost it for a whole replay when it did not).
            for topic, msg in (("/tf_static", factory.static_tf(t0)), (TERRAIN_MAP_TOPIC, factory.terrain_map(sim.world, t0))):
                bag.write(topic, msg, stamp(t0, BagStamp), connection_header=latched_header(topic, msg))
            pending = []
            with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
                def render_job(ev):
                    pose, body = ev.data
                    img = sim.camera.render(sim.world, pose, body, ev.stamp, 1.0 / sim.cam_rate)
                    return sim.camera.encode(img)

                def flush(upto):
                    while pending and pending[0][0].stamp <= upto:
                        ev, fut = pending.pop(0)
                        for topic, msg in factory.convert(ev, jpeg=fut.result()):
                            bag.write(topic, msg, stamp(ev.stamp, BagStamp))

                for i in range(steps):
                    v, w = policy(sim.pose, sim.dt)
                    for ev in sim.step(v, w, render=False):
                        if ev.kind == "camera_job":
                            ev.kind = "camera"
                            pending.append((ev, pool.submit(render_job, ev)))
                            continue
                        for topic, msg in factory.convert(ev):
                            bag.write(topic, msg, stamp(ev.stamp, BagStamp))
                    flush(sim.t - 1.0 / sim.cam_rate)
                    if progress is not None:
                        progress(i + 1, steps)
                flush(float("inf"))
        finally:
            bag.close()
    return {"path": path, "duration": steps * sim.dt, "distance": sim.distance, "collisions": sim.collisions}
