"""`extract` on bags as real robots record them, not as the simulator writes them.

One short simulated Spot bag is rewritten with the rosbag API into what drivers actually publish
(spot_ros's joint names, an arm's JointState on the same topic, empty effort arrays, a camera on a
tf chain, late IMU messages, named feet in another order, distorted or rectified camera_info, ...).
Each variant either gives the shard the original gives, array for array, or fails with one line
naming the bag and the fault, and writes nothing. A variant that is only unusual (another rate,
another clock) is extracted with a warning naming the topic.
"""
import copy
import json
import logging
import math
import os
import subprocess

import cv2
import numpy as np
import pytest
import yaml

from sterling.data.extract import ExtractError, ExtractOptions, extract_bag, extract_bags, measured_rate
from sterling.robot import load_robot

PY = "/usr/bin/python3"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CAM = "/camera/image_raw/compressed"
SPOT_NAMES = [f"{leg}_{j}" for leg in ("front_left", "front_right", "rear_left", "rear_right")
              for j in ("hip_x", "hip_y", "knee")]


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    root = tmp_path_factory.mktemp("robot_bags")
    bag = root / "base.bag"
    subprocess.run([PY, "-m", "sterling", "simulate", "--world", "test_small", "--minutes", "0.35", "--seed", "1",
                    "--out", str(bag)], check=True, capture_output=True)
    import rosbag

    with rosbag.Bag(str(bag)) as b:
        msgs = list(b.read_messages())
    robot = load_robot("spot")
    meta = extract_bag(str(bag), robot, str(root / "base_out"))
    assert meta["samples"] >= 20 and meta["extrinsics_from"] == "/tf_static"
    return {"root": root, "msgs": msgs, "robot": robot, "shard": root / "base_out" / "base.shard"}


def write_variant(base, name, change):
    """base's messages through change(topic, msg, t) -> list of (topic, msg, t), as bags/<name>.bag."""
    import rosbag

    path = base["root"] / f"{name}.bag"
    out = []
    for topic, msg, t in base["msgs"]:
        out += change(topic, copy.deepcopy(msg), t)
    out.sort(key=lambda m: m[2].to_nsec())
    with rosbag.Bag(str(path), "w") as b:
        for topic, msg, t in out:
            b.write(topic, msg, t)
    return str(path)


def robot_yaml(base, name, edit):
    with open(os.path.join(ROOT, "config", "spot.yaml")) as f:
        d = yaml.safe_load(f)
    edit(d)
    path = base["root"] / f"{name}.yaml"
    path.write_text(yaml.safe_dump(d))
    return load_robot(str(path))


def arrays(shard):
    return {f[:-4]: np.load(os.path.join(shard, f)) for f in sorted(os.listdir(shard)) if f.endswith(".npy")}


def extract_same(base, bag, robot=None):
    """Extracts `bag` and asserts its shard equals the original bag's, array for array."""
    stem = os.path.basename(bag)[:-4]
    out = base["root"] / f"{stem}_out"
    meta = extract_bag(bag, robot or base["robot"], str(out))
    got, want = arrays(out / f"{stem}.shard"), arrays(base["shard"])
    assert sorted(got) == sorted(want)
    for k in want:
        assert np.array_equal(got[k], want[k]), k
    return meta


def refused(base, bag, robot=None):
    out = base["root"] / (os.path.basename(bag)[:-4] + "_out")
    with pytest.raises(ExtractError) as e:
        extract_bag(bag, robot or base["robot"], str(out))
    assert str(e.value).startswith(f"{bag}: ")
    assert not out.exists() or not os.listdir(out)  # nothing half-written
    return str(e.value)


def test_spot_ros_joint_names_need_ipt_joints_and_then_give_the_same_shard(base):
    def rename(topic, msg, t):
        if topic == "/joint_states":
            msg.name = [SPOT_NAMES[[f"{l}_{j}" for l in ("fl", "fr", "hl", "hr") for j in ("hip_x", "hip_y", "knee")].index(n)]
                        for n in msg.name]
        return [(topic, msg, t)]

    bag = write_variant(base, "spot_names", rename)
    why = refused(base, bag)
    assert "IPT stream 'legs' (/joint_states) has no usable message" in why and "front_left_hip_x" in why, why
    robot = robot_yaml(base, "spot_names", lambda d: d["ipt"].__setitem__("joints", SPOT_NAMES))
    extract_same(base, bag, robot)


def test_an_arms_joint_states_on_the_same_topic_are_skipped(base):
    from sensor_msgs.msg import JointState

    def arm_too(topic, msg, t):
        out = [(topic, msg, t)]
        if topic == "/joint_states":
            out.append((topic, JointState(header=msg.header, name=["arm0.sh0", "arm0.sh1"], position=[0.1, 0.2],
                                          velocity=[0.0, 0.0], effort=[0.0, 0.0]), t))
        return out

    meta = extract_same(base, write_variant(base, "arm", arm_too))
    assert meta["skipped"]["joints_other_publisher"] > 0


def test_joint_states_without_effort_are_refused_naming_the_empty_array(base):
    def no_effort(topic, msg, t):
        if topic == "/joint_states":
            msg.effort = []
        return [(topic, msg, t)]

    why = refused(base, write_variant(base, "no_effort", no_effort))
    assert "12 velocities and 0 efforts" in why, why


def test_an_unsupported_image_encoding_is_named(base):
    from sensor_msgs.msg import Image

    def depth(topic, msg, t):
        if topic == CAM:
            grey = cv2.cvtColor(cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2GRAY)
            a = grey.astype(np.uint16) * 20
            return [("/camera/image_raw", Image(header=msg.header, height=a.shape[0], width=a.shape[1], encoding="16UC1",
                                                step=a.shape[1] * 2, data=a.tobytes()), t)]
        return [(topic, msg, t)]

    why = refused(base, write_variant(base, "depth", depth))
    assert "unsupported encoding '16UC1'" in why, why


def test_raw_rgb8_images_give_the_same_shard_as_jpeg(base):
    from sensor_msgs.msg import Image

    def raw(topic, msg, t):
        if topic == CAM:
            rgb = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1].copy()
            return [("/camera/image_raw", Image(header=msg.header, height=rgb.shape[0], width=rgb.shape[1],
                                                encoding="rgb8", step=rgb.shape[1] * 3, data=rgb.tobytes()), t)]
        return [(topic, msg, t)]

    extract_same(base, write_variant(base, "rgb8", raw))


def test_truncated_jpegs_are_skipped_as_the_bev_nodelet_refuses_them(base):
    """OpenCV decodes half a JPEG into a full frame padded with grey; the robot's BEV nodelet refuses
    it (core inspect_compressed_image), and so does extract: such frames are counted, not trained on."""
    n = [0]

    def cut(topic, msg, t):
        if topic == CAM:
            n[0] += 1
            if n[0] % 5 == 0:
                half = msg.data[: len(msg.data) // 2]
                assert cv2.imdecode(np.frombuffer(half, np.uint8), cv2.IMREAD_COLOR) is not None  # "decodes"
                msg.data = half
        return [(topic, msg, t)]

    out = base["root"] / "truncated_out"
    meta = extract_bag(write_variant(base, "truncated", cut), base["robot"], str(out))
    assert meta["skipped"]["bad_image"] == n[0] // 5
    assert "JPEG data is truncated" in meta["skipped_first"]["bad_image"]


def test_mono8_images_give_grey_patches_as_the_bev_nodelet_passes_them_on(base):
    from sensor_msgs.msg import Image

    def mono(topic, msg, t):
        if topic == CAM:
            g = cv2.cvtColor(cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2GRAY)
            return [("/camera/image_raw", Image(header=msg.header, height=g.shape[0], width=g.shape[1], encoding="mono8",
                                                step=g.shape[1], data=g.tobytes()), t)]
        return [(topic, msg, t)]

    out = base["root"] / "mono_out"
    meta = extract_bag(write_variant(base, "mono", mono), base["robot"], str(out))
    p = np.load(out / "mono.shard" / "patches.npy")
    assert meta["samples"] >= 20 and (p[..., 0] == p[..., 1]).all() and (p[..., 1] == p[..., 2]).all()


def test_a_raw_image_shorter_than_its_step_says_is_refused_by_the_core_rule(base):
    from sensor_msgs.msg import Image

    def short(topic, msg, t):
        if topic == CAM:
            return [("/camera/image_raw", Image(header=msg.header, height=480, width=640, encoding="bgr8", step=1920,
                                                data=b"\0" * 1000), t)]
        return [(topic, msg, t)]

    why = refused(base, write_variant(base, "short_raw", short))
    assert "bgr8 image refused: image data (1000 bytes) is shorter than 480 rows of 1920 bytes" in why, why


def test_a_bag_without_a_sample_is_an_error_with_the_reason_and_writes_nothing(base):
    """A robot standing still, and a bag shorter than skip_start: exit 1, the reason on one line."""
    first = {}

    def standstill(topic, msg, t):
        if topic == "/odom":
            first.setdefault("pose", copy.deepcopy(msg.pose))
            msg.pose = first["pose"]
        return [(topic, msg, t)]

    bag = write_variant(base, "standstill", standstill)
    assert "the robot drove 0.0 m" in refused(base, bag)
    t0 = base["msgs"][0][2].to_sec()
    short = write_variant(base, "short", lambda topic, msg, t: [(topic, msg, t)] if t.to_sec() - t0 < 3.0 else [])
    out = base["root"] / "short_cli"
    p = subprocess.run([PY, "-m", "sterling", "extract", short, "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    assert f"{short}: no sample: the images span" in p.stderr and "extract.skip_start" in p.stderr, p.stderr
    assert not out.exists() or not os.listdir(out)


def test_stamps_of_zero_are_named(base):
    def imu_zero(topic, msg, t):
        if topic == "/imu/data":
            msg.header.stamp.secs = msg.header.stamp.nsecs = 0
        return [(topic, msg, t)]

    assert "IPT stream 'imu' (/imu/data) has no usable message: imu_stamp_0" in refused(
        base, write_variant(base, "imu_zero", imu_zero))


def test_a_topic_of_another_type_is_named_with_the_type_expected(base):
    robot = robot_yaml(base, "legs_on_imu", lambda d: d["ipt"]["streams"]["legs"].__setitem__("topic", "/imu/data"))
    bag = write_variant(base, "same", lambda topic, msg, t: [(topic, msg, t)])
    assert "/imu/data carries sensor_msgs/Imu, expected sensor_msgs/JointState" in refused(base, bag, robot)


def test_a_camera_on_a_tf_chain_is_placed_as_tf_would(base):
    """base_link -> camera_link -> camera_optical, as a URDF publishes it: the same camera pose."""
    def chain(topic, msg, t):
        if topic == "/tf_static":
            new = []
            for tf in msg.transforms:
                if tf.child_frame_id == base["robot"].camera.frame:
                    a = copy.deepcopy(tf)
                    a.child_frame_id = "camera_link"
                    b = copy.deepcopy(tf)
                    b.header.frame_id = "camera_link"
                    b.transform.translation.x = b.transform.translation.y = b.transform.translation.z = 0.0
                    a.transform.rotation.x = a.transform.rotation.y = a.transform.rotation.z = 0.0
                    a.transform.rotation.w = 1.0
                    new += [a, b]
                else:
                    new.append(tf)
            msg.transforms = new
        return [(topic, msg, t)]

    meta = extract_bag(write_variant(base, "chain", chain), base["robot"], str(base["root"] / "chain_out"))
    assert meta["extrinsics_from"] == "/tf_static"
    got, want = arrays(base["root"] / "chain_out" / "chain.shard"), arrays(base["shard"])
    np.testing.assert_array_equal(got["stamp"], want["stamp"])
    # The composed rotation differs from the direct one in the last bits: pixels may round apart.
    assert np.abs(got["patches"].astype(int) - want["patches"]).mean() < 0.5


def test_without_a_tf_path_the_config_pose_is_used_and_said(base, caplog):
    caplog.set_level(logging.WARNING, "sterling.extract")
    bag = write_variant(base, "no_tf", lambda topic, msg, t: [] if topic == "/tf_static" else [(topic, msg, t)])
    meta = extract_bag(bag, base["robot"], str(base["root"] / "no_tf_out"))
    assert meta["extrinsics_from"] == "robot config"
    assert any("neither /tf_static nor /tf connects base_link and camera_optical" in r.message for r in caplog.records)


def _mount_on_tf(base, pitch_drift_deg=0.0):
    """base's camera mounting moved from /tf_static to /tf, sent with every /tf message (odom ->
    base_link, which moves) as spot_ros sends the body's camera frames; its pitch turned by up to
    `pitch_drift_deg` over the bag."""
    cam_frame = base["robot"].camera.frame
    mount = next(tf for topic, msg, _ in base["msgs"] if topic == "/tf_static" for tf in msg.transforms
                 if tf.child_frame_id == cam_frame)
    stamps = [t.to_sec() for topic, _, t in base["msgs"] if topic == "/tf"]
    t0, t1 = stamps[0], stamps[-1]

    def change(topic, msg, t):
        if topic == "/tf_static":
            msg.transforms = [tf for tf in msg.transforms if tf.child_frame_id != cam_frame]
        elif topic == "/tf":
            tf = copy.deepcopy(mount)
            tf.header.stamp = msg.transforms[0].header.stamp
            if pitch_drift_deg:
                # about the optical frame's x axis (its horizontal): the camera tilts down
                a = math.radians(pitch_drift_deg) * (t.to_sec() - t0) / (t1 - t0) / 2.0
                r = tf.transform.rotation
                w, x, y, z = r.w, r.x, r.y, r.z
                c, s_ = math.cos(a), math.sin(a)
                r.w, r.x, r.y, r.z = w * c - x * s_, x * c + w * s_, y * c + z * s_, z * c - y * s_
            msg.transforms.append(tf)
        return [(topic, msg, t)]

    return change


def test_a_camera_mounting_on_tf_only_is_placed_as_tf_would(base):
    """spot_ros publishes the camera frames on /tf, not /tf_static: the mounting composed from /tf
    gives the shard the original gives, array for array; odom -> base_link moves, but it is not on the
    path from base_link to the camera (tf's lowest common ancestor is base_link)."""
    meta = extract_bag(write_variant(base, "tf_mount", _mount_on_tf(base)), base["robot"], str(base["root"] / "tf_mount_out"))
    assert meta["extrinsics_from"] == "/tf"
    got, want = arrays(base["root"] / "tf_mount_out" / "tf_mount.shard"), arrays(base["shard"])
    for key in want:
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)


def test_a_shard_placed_by_the_config_pose_before_tf_was_read_is_extracted_again(base, tmp_path, caplog):
    """A shard extracted before extract read /tf (meta.json without extrinsics_tried, camera pose from
    the robot config) of a bag with /tf is extracted again, once: the new shard says what was tried."""
    bag = write_variant(base, "tf_again", _mount_on_tf(base))
    out = tmp_path / "out"
    done, failed, _ = extract_bags([bag], base["robot"], str(out))
    shard = out / "tf_again.shard"
    meta = json.loads((shard / "meta.json").read_text())
    assert not failed and meta["extrinsics_from"] == "/tf" and meta["extrinsics_tried"] == ["/tf_static", "/tf"]
    meta["extrinsics_from"] = "robot config"  # as the extract before 2026-12-24 wrote it
    del meta["extrinsics_tried"]
    (shard / "meta.json").write_text(json.dumps(meta))
    caplog.set_level(logging.INFO, "sterling.extract")
    extract_bags([bag], base["robot"], str(out))
    assert any("the bag's /tf may give it: extracted again" in r.message for r in caplog.records)
    assert json.loads((shard / "meta.json").read_text())["extrinsics_from"] == "/tf"
    caplog.clear()
    extract_bags([bag], base["robot"], str(out))  # now it is done
    assert any("shard exists, skipped" in r.message for r in caplog.records)


def test_a_moving_camera_mounting_on_tf_is_warned_of(base, caplog):
    """A mounting that turns over the bag (a pan-tilt unit): extract places every image with the first
    pose and says so, naming how far it moves."""
    caplog.set_level(logging.WARNING, "sterling.extract")
    bag = write_variant(base, "tf_moving", _mount_on_tf(base, pitch_drift_deg=3.0))
    meta = extract_bag(bag, base["robot"], str(base["root"] / "tf_moving_out"))
    assert meta["extrinsics_from"] == "/tf (first pose of a moving mount)"
    line = next(r.message for r in caplog.records if "moves by up to" in r.message)
    import re

    m = re.search(r"moves by up to ([\d.]+) m and ([\d.]+) deg", line)
    assert bag in line and "base_link <- camera_optical" in line and m, line
    assert float(m[1]) == 0.0 and 2.9 <= float(m[2]) <= 3.0, line


def test_imu_recorded_late_gives_the_same_shard(base):
    """A driver that buffers: the IMU reaches the recorder 0.3 s after its stamps. Offline every
    sample is there; it used to be 'stale' at every image (0 samples)."""
    import rospy

    def late(topic, msg, t):
        return [(topic, msg, t + rospy.Duration(0.3) if topic == "/imu/data" else t)]

    extract_same(base, write_variant(base, "imu_late", late))


def test_camera_frames_slightly_out_of_order_give_the_same_shard(base):
    """Pairs of frames swapped in the recording: the reorder buffer sorts them (a step back cleared
    the viewpoint buffer, 0 samples)."""
    import rospy

    k = {"n": 0}

    def swap(topic, msg, t):
        if topic == CAM:
            k["n"] += 1
            if k["n"] % 2 == 0:
                t = t - rospy.Duration(0.15)
        return [(topic, msg, t)]

    extract_same(base, write_variant(base, "swapped", swap))


def test_named_feet_in_another_order_are_taken_by_name(base):
    perm = [3, 1, 0, 2]

    def shuffle(topic, msg, t):
        if topic == "/foot_states":
            for f in ("names", "contact", "position", "penetration_mean", "penetration_std"):
                v = list(getattr(msg, f))
                setattr(msg, f, [v[i] for i in perm])
        return [(topic, msg, t)]

    extract_same(base, write_variant(base, "feet", shuffle))


def test_intrinsics_come_from_p_for_a_rectified_topic_and_from_k_for_a_raw_one(base, caplog):
    """image_rect-like camera_info: K (the raw lens) differs from P (the rectified camera, which
    matches these images), D non-zero. Recorded as image_rect, P is used and the shard is the
    original's; recorded as image_raw (the robot YAML's topic), K is used and the distortion of a
    raw image is warned of."""
    caplog.set_level(logging.WARNING, "sterling.extract")

    def rect(topic, msg, t):
        if topic == "/camera/camera_info":
            K = list(msg.K)
            K[0] *= 1.25
            K[4] *= 1.25
            msg.K = K
            msg.D = [-0.3, 0.1, 0.0, 0.0, 0.0]
        elif topic == CAM:
            topic = "/camera/image_rect/compressed"
        return [(topic, msg, t)]

    robot = robot_yaml(base, "rect", lambda d: d["camera"].__setitem__("topic", "/camera/image_rect"))
    meta = extract_same(base, write_variant(base, "rect", rect), robot)
    assert meta["intrinsics_from"] == "/camera/camera_info (P)"
    assert not any("has lens distortion" in r.message for r in caplog.records)

    def raw_distorted(topic, msg, t):
        out = rect(topic, msg, t)
        return [(CAM if tp == "/camera/image_rect/compressed" else tp, m, tt) for tp, m, tt in out]

    meta = extract_bag(write_variant(base, "raw_distorted", raw_distorted), base["robot"],
                       str(base["root"] / "raw_distorted_out"))
    assert meta["intrinsics_from"] == "/camera/camera_info (K)"
    assert any("has lens distortion" in r.message and "is not rectified" in r.message for r in caplog.records)


def test_a_stream_slower_than_configured_is_warned_of(base, caplog):
    caplog.set_level(logging.WARNING, "sterling.extract")
    k = {"n": 0}

    def drop(topic, msg, t):
        if topic == "/joint_states":
            k["n"] += 1
            if k["n"] % 5 == 0:
                return []
        return [(topic, msg, t)]

    meta = extract_bag(write_variant(base, "slow_legs", drop), base["robot"], str(base["root"] / "slow_out"))
    assert meta["measured_rates"]["legs"] == pytest.approx(20.0, rel=0.02)
    assert any("/joint_states (legs) runs at 20.0 Hz, the robot config says 25.0 Hz" in r.message for r in caplog.records)


def test_measured_rate_does_not_count_pauses_as_a_lower_rate():
    t = np.concatenate([np.arange(0, 10, 0.01), 20 + np.arange(0, 10, 0.01)])  # 100 Hz with a 10 s pause
    assert measured_rate(t) == pytest.approx(100.0, rel=1e-6)
    assert measured_rate(np.arange(5) * 0.1) is None


def test_a_shard_of_another_robot_config_is_not_taken_as_done(base, tmp_path):
    bag = write_variant(base, "resume", lambda topic, msg, t: [(topic, msg, t)])
    out = str(tmp_path / "out")
    done, failed, _ = extract_bags([bag], base["robot"], out)
    assert len(done) == 1 and not failed
    other = robot_yaml(base, "other_spacing", lambda d: d["patch"].__setitem__("min_valid_fraction", 0.4))
    done, failed, _ = extract_bags([bag], other, out)
    assert not done and "extracted with another robot config or other options" in failed[0][1]
    done, failed, _ = extract_bags([bag], base["robot"], out, ExtractOptions(sample_spacing=0.3))
    assert not done and failed
    done, failed, _ = extract_bags([bag], base["robot"], out)  # what it was extracted with: done
    assert len(done) == 1 and not failed
    done, failed, _ = extract_bags([bag], other, out, overwrite=True)
    assert len(done) == 1 and not failed
    with open(os.path.join(done[0], "meta.json")) as f:
        assert json.load(f)["robot_config"] == other.path


def test_slower_odometry_is_bridged_over_four_periods_of_its_configured_rate(base, caplog):
    """Odometry at 5 Hz (every tenth message of 50 Hz). With the robot YAML's 50 Hz, gaps are
    bridged up to max(0.2 s, 4 periods) = 0.2 s, the poses' own spacing, so many images have no
    pose, and the rate is warned of; with odometry/rate 5 gaps up to 0.8 s are bridged."""
    caplog.set_level(logging.WARNING, "sterling.extract")
    k = {"n": 0}

    def decimate(topic, msg, t):
        if topic == "/odom":
            k["n"] += 1
            if k["n"] % 10:
                return []
        return [(topic, msg, t)]

    bag = write_variant(base, "odom_5hz", decimate)
    meta = extract_bag(bag, base["robot"], str(base["root"] / "odom_5hz_default"))
    assert meta["measured_rates"]["odometry"] == pytest.approx(5.0, rel=0.02)
    assert meta["skipped"].get("no_odometry", 0) > 0
    assert any("/odom (odometry) runs at 5.0 Hz, the robot config says 50.0 Hz" in r.message for r in caplog.records)
    robot = robot_yaml(base, "odom_5hz", lambda d: d["odometry"].__setitem__("rate", 5.0))
    meta5 = extract_bag(bag, robot, str(base["root"] / "odom_5hz_rate5"))
    assert meta5["skipped"].get("no_odometry", 0) <= 1  # at most the first image, before the first pose
    assert meta5["samples"] > meta["samples"]


def test_a_camera_stamped_ahead_of_its_recording_is_warned_of(base, caplog):
    """Camera stamps 0.3 s ahead of when the recorder got them: another clock (or a driver that
    stamps ahead). The patches are paired with the wrong poses and spectra: said, naming the topic."""
    import rospy

    caplog.set_level(logging.WARNING, "sterling.extract")

    def ahead(topic, msg, t):
        if topic == CAM:
            msg.header.stamp = msg.header.stamp + rospy.Duration(0.3)
        return [(topic, msg, t)]

    extract_bag(write_variant(base, "cam_ahead", ahead), base["robot"], str(base["root"] / "cam_ahead_out"))
    assert any(f"{CAM} is stamped 0.30 s ahead of when it was recorded" in r.message for r in caplog.records)
    caplog.clear()
    extract_bag(write_variant(base, "same_clock", lambda topic, msg, t: [(topic, msg, t)]), base["robot"],
                str(base["root"] / "same_clock_out"))
    assert not any("ahead of when it was recorded" in r.message for r in caplog.records)


def test_several_bags_where_one_gives_no_sample_warn_and_exit_0(base, tmp_path):
    """The short last piece of a split recording: a warning naming it, the others' shards, exit 0."""
    t0 = base["msgs"][0][2].to_sec()
    short = write_variant(base, "piece", lambda topic, msg, t: [(topic, msg, t)] if t.to_sec() - t0 < 3.0 else [])
    whole = write_variant(base, "whole", lambda topic, msg, t: [(topic, msg, t)])
    out = tmp_path / "out"
    p = subprocess.run([PY, "-m", "sterling", "extract", whole, short, "--out", str(out), "--workers", "1"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert f"WARNING sterling: {short}: no sample: the images span" in p.stderr, p.stderr
    assert "1 shard(s)" in p.stderr and "1 without a sample" in p.stderr
    assert sorted(os.listdir(out)) == ["whole.shard"]


def test_a_bag_failing_after_its_first_samples_leaves_the_old_shard_and_nothing_half_written(base, tmp_path):
    """Patches go to disk as they are cut (the shard's private `.part` folder): a fault found late in
    the bag (here the camera's resolution changes halfway) removes that folder, and a shard already
    there from an earlier run stays as it was."""
    from sensor_msgs.msg import CompressedImage

    stamps = sorted(m.header.stamp.to_sec() for topic, m, _ in base["msgs"] if topic == CAM)
    late = stamps[int(len(stamps) * 0.8)]

    def resized(topic, msg, t):
        if topic == CAM and msg.header.stamp.to_sec() >= late:
            img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
            ok, jpg = cv2.imencode(".jpg", cv2.resize(img, (img.shape[1] // 2, img.shape[0] // 2)))
            msg = CompressedImage(header=msg.header, format="jpeg", data=jpg.tobytes())
        return [(topic, msg, t)]

    bag = write_variant(base, "resized", resized)
    out = tmp_path / "out"
    old = out / "resized.shard"
    old.mkdir(parents=True)
    (old / "meta.json").write_text("{\"an earlier run\": true}")
    with pytest.raises(ExtractError, match="images are .* px, the camera model"):
        extract_bag(bag, base["robot"], str(out))
    assert sorted(os.listdir(out)) == ["resized.shard"]  # no .resized.shard.*.part left
    assert os.listdir(old) == ["meta.json"] and "earlier run" in (old / "meta.json").read_text()


def test_streamed_patches_file_is_a_plain_npy(tmp_path):
    from sterling.data.extract import NpyAppender

    rng = np.random.default_rng(0)
    parts = [rng.integers(0, 255, (n, 4, 4, 3), dtype=np.uint8) for n in (3, 0, 5, 1)]
    a = NpyAppender(str(tmp_path / "p.npy"), np.uint8, (4, 4, 3))
    for p in parts:
        a.append(p[..., ::-1])  # a view with negative strides, as extract appends
    a.close()
    want = np.concatenate([p[..., ::-1] for p in parts])
    for mmap in (None, "r"):
        got = np.load(str(tmp_path / "p.npy"), mmap_mode=mmap)
        assert got.shape == (9, 4, 4, 3) and got.dtype == np.uint8 and np.array_equal(got, want)
    with pytest.raises(ValueError, match="rows of shape"):
        NpyAppender(str(tmp_path / "q.npy"), np.uint8, (4, 4, 3)).append(np.zeros((1, 4, 4, 1), np.uint8))
    empty = NpyAppender(str(tmp_path / "e.npy"), np.uint8, (4, 4, 3))
    empty.close()
    assert np.load(str(tmp_path / "e.npy")).shape == (0, 4, 4, 3)


def test_odometry_with_a_non_unit_quaternion_is_skipped_as_the_planner_refuses_it(base):
    """A driver's zero or far-from-unit orientation is refused by the planner's rule (core
    yaw_from_quaternion), counted and bridged over; a slightly unnormalised one is normalised (the
    formula used here before read yaw 1.0 at norm 1.04 as 1.066 rad)."""
    import sterling._core as core

    assert core.yaw_from_quaternion(1.1, 0.0, 0.0, 0.0) == (None, "orientation quaternion has norm 1.1 (must be 1 +- 0.05)")
    yaw, why = core.yaw_from_quaternion(math.cos(0.5) * 1.04, 0.0, 0.0, math.sin(0.5) * 1.04)
    assert why == "" and yaw == pytest.approx(1.0)
    n = [0]

    def bad_q(topic, msg, t):
        if topic == "/odom":
            n[0] += 1
            if n[0] % 10 == 0:
                msg.pose.pose.orientation.w *= 2.0
        return [(topic, msg, t)]

    meta = extract_bag(write_variant(base, "bad_q", bad_q), base["robot"], str(base["root"] / "bad_q_out"))
    assert meta["skipped"]["odometry_invalid"] == n[0] // 10
    assert "quaternion has norm" in meta["skipped_first"]["odometry_invalid"]

    def zero_q(topic, msg, t):
        if topic == "/odom":
            msg.pose.pose.orientation.w = msg.pose.pose.orientation.z = 0.0
        return [(topic, msg, t)]

    why = refused(base, write_variant(base, "zero_q", zero_q))
    assert "/odom has no usable message: odometry_invalid" in why and "quaternion has norm 0" in why, why


def _split(base, folder, names):
    """base's messages cut at 55 % of its span into two pieces named `names`, /tf_static in the first only."""
    import rosbag

    t = [m[2].to_sec() for m in base["msgs"]]
    cut = t[0] + 0.55 * (t[-1] - t[0])
    folder.mkdir(exist_ok=True)
    with rosbag.Bag(str(folder / names[0]), "w") as a, rosbag.Bag(str(folder / names[1]), "w") as b:
        for topic, msg, stamp in base["msgs"]:
            if stamp.to_sec() < cut:
                a.write(topic, msg, stamp)
            elif topic != "/tf_static":
                b.write(topic, msg, stamp)
    return [str(folder / n) for n in names]


@pytest.mark.parametrize("names", [("rec_0.bag", "rec_1.bag"),  # rosbag record -O rec --split
                                   ("run_2026-12-24-10-00-00_0.bag", "run_2026-12-24-10-00-17_1.bag"),  # -o run
                                   ("2026-12-24-10-00-00_0.bag", "2026-12-24-10-00-17_1.bag")],  # neither
                         ids=["-O", "-o", "dated"])
def test_a_split_recording_continues_across_its_pieces(base, tmp_path, names):
    """`rosbag record --split` writes pieces with the latched /tf_static in the first only (each piece
    dated anew unless -O names them): a later piece that starts where the previous one ended takes the
    camera pose from the first piece's /tf_static (not the robot config's) and is sampled from its
    start (no skip_start again); a piece whose predecessor is missing is a recording of its own."""
    import rosbag

    first_bag, second_bag = _split(base, tmp_path / "split", names)
    out = tmp_path / "out"
    first = extract_bag(first_bag, base["robot"], str(out))
    second = extract_bag(second_bag, base["robot"], str(out))
    assert first["continues"] is None and first["extrinsics_from"] == "/tf_static" and first["skip_start"] == 5.0
    assert second["continues"] == names[0] and second["extrinsics_from"] == f"/tf_static of {names[0]}"
    assert second["skip_start"] == 0.0
    stamps = np.load(out / (names[1][:-4] + ".shard") / "stamp.npy")
    with rosbag.Bag(second_bag) as b:
        start = b.get_start_time()
    assert stamps[0] - start < 5.0  # sampled before skip_start
    if names[0] != "rec_0.bag":
        return
    # Alone (no rec_0.bag beside it) the same piece is a recording of its own; when its first piece
    # turns up, a re-run extracts it again instead of keeping the shard as done.
    alone = tmp_path / "alone"
    alone.mkdir()
    os.link(second_bag, alone / "rec_1.bag")
    meta = extract_bag(str(alone / "rec_1.bag"), base["robot"], str(tmp_path / "out_alone"))
    assert meta["continues"] is None and meta["extrinsics_from"] == "robot config" and meta["skip_start"] == 5.0
    done, failed, empty = extract_bags([str(alone / "rec_1.bag")], base["robot"], str(tmp_path / "out_alone"))
    assert len(done) == 1 and not failed  # unchanged: skipped as done
    os.link(first_bag, alone / "rec_0.bag")
    done, failed, empty = extract_bags([str(alone / "rec_1.bag")], base["robot"], str(tmp_path / "out_alone"))
    with open(tmp_path / "out_alone" / "rec_1.shard" / "meta.json") as f:
        assert json.load(f)["continues"] == "rec_0.bag"


def test_a_killed_runs_part_folder_is_removed_when_the_shard_is_written_again(base, tmp_path):
    """A run killed by SIGKILL or the OOM killer leaves its private `.NAME.shard.XXXX.PID.part`;
    the next extraction of that bag removes it (its PID is gone) and leaves a live process's alone."""
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = out / f".base.shard.abcd1234.{dead.pid}.part"
    live = out / f".base.shard.efgh5678.{os.getpid()}.part"
    for d in (stale, live):
        d.mkdir()
        (d / "patches.npy").write_bytes(b"\0" * 1000)
    bag = str(base["root"] / "base.bag")
    extract_bag(bag, base["robot"], str(out))
    assert not stale.exists() and live.exists()
    assert sorted(p.name for p in out.iterdir()) == sorted(["base.shard", live.name])
