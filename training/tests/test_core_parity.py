"""C++ core (sterling._core) against independent Python implementations on the same inputs."""
import os
import subprocess

import cv2
import numpy as np
import pytest
import scipy.signal

import sterling._core as core
from conftest import camera_pose, project, smooth_texture


# --- periodogram: scipy.signal.periodogram(x, fs, axis=0) with default arguments -------------------

@pytest.mark.parametrize("n", [2, 3, 50, 51, 400, 401, 1000])
@pytest.mark.parametrize("channels", [1, 3, 36])
def test_periodogram_matches_scipy(n, channels):
    rng = np.random.default_rng(n * 100 + channels)
    x = rng.normal(size=(n, channels)) * rng.uniform(0.1, 10.0, size=channels) + rng.normal(size=channels) * 5
    fs = 200.0 if n >= 400 else 25.0
    freqs, psd = core.periodogram(x, fs)
    ref_f, ref_p = scipy.signal.periodogram(x, fs, axis=0)
    assert freqs.shape == ref_f.shape and psd.shape == ref_p.shape
    assert freqs.dtype == np.float64 and psd.dtype == np.float64
    np.testing.assert_allclose(freqs, ref_f, rtol=1e-12, atol=0)
    # Relative error below 1e-9, with an absolute floor far below the signal for the ~0 DC bin.
    np.testing.assert_allclose(psd, ref_p, rtol=1e-9, atol=1e-13 * ref_p.max())


def test_periodogram_one_dimensional_input_keeps_its_shape():
    x = np.sin(np.linspace(0, 40, 333))
    freqs, psd = core.periodogram(x, 100.0)
    ref_f, ref_p = scipy.signal.periodogram(x, 100.0)
    assert psd.shape == ref_p.shape == (167,)
    np.testing.assert_allclose(psd, ref_p, rtol=1e-9, atol=1e-13 * ref_p.max())


@pytest.mark.parametrize(
    "x, fs, match",
    [
        (np.zeros((0, 3)), 100.0, "empty"),
        (np.zeros(0), 100.0, "empty"),
        (np.array([1.0, np.nan, 2.0]), 100.0, "NaN"),
        (np.array([1.0, np.inf, 2.0]), 100.0, "NaN or infinity"),
        (np.ones((4, 2)), 0.0, "fs"),
        (np.ones((4, 2)), float("nan"), "fs"),
        (np.ones((2, 2, 2)), 10.0, "shape"),
    ],
)
def test_periodogram_bad_input_raises(x, fs, match):
    with pytest.raises(ValueError, match=match):
        core.periodogram(x, fs)


# --- BEV homography against cv2.getPerspectiveTransform on projected points -------------------------

@pytest.mark.parametrize(
    "pose",
    [
        camera_pose(0.35, 0.0, 0.73, np.deg2rad(15.0)),  # Spot-like
        camera_pose(0.1, 0.05, 0.45, np.deg2rad(25.0), np.deg2rad(4.0)),  # Jackal-like, slightly turned
        camera_pose(-0.2, 0.0, 1.6, np.deg2rad(40.0)),
    ],
)
def test_bev_homography_matches_get_perspective_transform(pose):
    K = np.array([[615.0, 0.0, 326.0], [0.0, 612.0, 238.0], [0.0, 0.0, 1.0]])
    res, x_min, x_max, hw = 150.0, 0.0, 5.0, 2.5
    H = core.bev_homography(K, pose, res, x_min, x_max, hw)
    ground = np.array([[1.5, -0.6, 0.0], [1.5, 0.7, 0.0], [4.0, 1.2, 0.0], [4.0, -1.0, 0.0]])
    cam_px = project(K, pose, ground).astype(np.float32)
    bev_px = np.stack([(hw - ground[:, 1]) * res, (x_max - ground[:, 0]) * res], axis=1).astype(np.float32)
    ref = cv2.getPerspectiveTransform(cam_px, bev_px)
    np.testing.assert_allclose(H / H[2, 2], ref / ref[2, 2], rtol=2e-4, atol=2e-5 * np.abs(ref).max())
    # And it maps other ground points where the convention says.
    more = np.array([[2.0, 0.0, 0.0], [3.3, -0.4, 0.0]])
    uv1 = np.c_[project(K, pose, more), np.ones(2)]
    b = uv1 @ H.T
    np.testing.assert_allclose(b[:, 0] / b[:, 2], (hw - more[:, 1]) * res, atol=1e-6)
    np.testing.assert_allclose(b[:, 1] / b[:, 2], (x_max - more[:, 0]) * res, atol=1e-6)


def test_bev_warp_matches_cv2_warp_perspective(spot_camera):
    K, T, w, h = spot_camera
    spec = core.BevSpec(resolution=100.0, x_min=0.0, x_max=5.0, half_width=2.5)
    proj = core.BevProjector(core.GroundPlaneCamera(K, T, w, h), spec)
    image = smooth_texture(w, h, seed=4)
    bev, valid = proj.warp(image)
    assert bev.shape == (spec.height, spec.width, 3) and valid.shape == (spec.height, spec.width)
    assert bev.dtype == np.uint8 and valid.dtype == np.uint8
    ref = cv2.warpPerspective(image, proj.homography, (spec.width, spec.height), flags=cv2.INTER_LINEAR)
    inner = cv2.erode(valid, np.ones((5, 5), np.uint8)) > 0  # away from the image border
    assert inner.sum() > 0.2 * inner.size
    diff = np.abs(bev.astype(int) - ref.astype(int))[inner]
    assert diff.mean() < 0.5 and diff.max() <= 3
    assert (bev[valid == 0] == 0).all()


def test_render_then_warp_reproduces_texture(spot_camera):
    K, T, w, h = spot_camera
    cam = core.GroundPlaneCamera(K, T, w, h)
    tex_img = cv2.GaussianBlur(smooth_texture(2000, 2000, seed=1), (0, 0), 3)
    tex = core.GroundTexture(tex_img, resolution=100.0, x_min=-10.0, y_max=10.0)
    pose = (1.0, -2.0, 0.7)
    frame = core.GroundRenderer().render(cam, tex, pose)
    assert frame.shape == (h, w, 3) and frame.dtype == np.uint8
    spec = core.BevSpec(resolution=50.0, x_min=0.0, x_max=4.0, half_width=2.0)
    bev, valid = core.BevProjector(cam, spec).warp(frame)
    # Expected BEV: texture sampled at each BEV pixel's world point (independent numpy geometry).
    rows, cols = np.nonzero(valid)
    xb, yb = spec.x_max - rows / spec.resolution, spec.half_width - cols / spec.resolution
    c, s = np.cos(pose[2]), np.sin(pose[2])
    xw, yw = pose[0] + c * xb - s * yb, pose[1] + s * xb + c * yb
    map_x = ((xw - tex.x_min) * tex.resolution).astype(np.float32)[None]
    map_y = ((tex.y_max - yw) * tex.resolution).astype(np.float32)[None]
    want = cv2.remap(tex_img, map_x, map_y, cv2.INTER_LINEAR)[0]
    err = np.abs(want.astype(float) - bev[rows, cols].astype(float))
    assert err.mean() < 3.0, err.mean()


# --- viewpoint buffer and patches --------------------------------------------------------------------

def test_viewpoint_buffer_patches_match_direct_warp():
    spec = core.BevSpec(resolution=128.0, x_min=0.0, x_max=4.0, half_width=2.0)
    buf = core.ViewpointBuffer(spec)
    frames = []
    for i in range(12):
        bev = smooth_texture(spec.width, spec.height, seed=i)
        valid = np.full((spec.height, spec.width), 255, np.uint8)
        pose = (0.15 * i, 0.02 * i, 0.05 * i)
        assert buf.add(0.1 * i, pose, bev, valid) == "added"
        frames.append((pose, bev))
    assert buf.add(1.25, (0.15 * 11 + 0.01, 0.22, 0.55), frames[0][1], valid) == "too_close"
    assert len(buf) == 12
    query = (1.9, 0.25, 0.6)
    out = buf.patches_at(query)
    k = len(out["patches"])
    assert k >= 2 and out["patches"].shape == (k, 64, 64, 3) and out["patches"].dtype == np.uint8
    assert np.all(np.diff(out["source_stamp"]) < 0)  # newest first
    assert np.all(out["distance"] <= 2.0) and np.all(out["valid_fraction"] >= 0.5)
    # Each patch equals OpenCV's warp of its source frame with the documented patch -> BEV matrix.
    by_stamp = {round(0.1 * i, 6): f for i, f in enumerate(frames)}
    for j in range(k):
        pose, bev = by_stamp[round(out["source_stamp"][j], 6)]
        np.testing.assert_allclose(out["source_pose"][j], pose, atol=1e-12)
        M = buf.patch_to_frame_bev(pose, query)
        ref = cv2.warpPerspective(bev, M, (64, 64), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        got = out["patches"][j]
        seen = got.any(axis=2)  # the core zeroes pixels its validity mask rejects
        assert abs(seen.mean() - out["valid_fraction"][j]) < 0.02
        diff = np.abs(ref.astype(int) - got.astype(int))[seen]
        assert diff.max() <= 1


def test_viewpoint_buffer_bad_input():
    spec = core.BevSpec(resolution=64.0, x_min=0.0, x_max=2.0, half_width=1.0)
    buf = core.ViewpointBuffer(spec)
    good = np.zeros((spec.height, spec.width, 3), np.uint8)
    mask = np.full((spec.height, spec.width), 255, np.uint8)
    with pytest.raises(ValueError, match="BEV spec"):
        buf.add(0.0, (0, 0, 0), np.zeros((10, 10, 3), np.uint8), mask)
    with pytest.raises(ValueError, match="mask"):
        buf.add(0.0, (0, 0, 0), good, mask[:, :-1])
    with pytest.raises(ValueError, match="uint8, uint16 or float32"):
        buf.add(0.0, (0, 0, 0), good.astype(np.int64), mask)
    with pytest.raises(ValueError, match="not finite"):
        buf.add(float("nan"), (0, 0, 0), good, mask)
    with pytest.raises(ValueError, match="not finite"):
        buf.patches_at((0.0, float("inf"), 0.0))
    with pytest.raises(ValueError, match="min_valid_fraction"):
        core.ViewpointBuffer(spec, min_valid_fraction=2.0)
    with pytest.raises(TypeError):
        buf.patches_at((0.0, 1.0))  # not a pose
    assert len(buf) == 0
    assert buf.patches_at((0.0, 0.0, 0.0))["patches"].shape == (0, 64, 64, 3)
    swapped = np.zeros((spec.height, spec.width, 3), np.dtype(">u2"))  # big-endian: not what cv::Mat reads
    with pytest.raises(ValueError, match="uint8, uint16 or float32"):
        buf.add(0.0, (0, 0, 0), swapped, mask)
    tagged = good.astype(np.dtype(np.uint8, metadata={"source": "camera"}))  # uint8 all the same
    assert buf.add(0.0, (0, 0, 0), tagged, mask) == "added"
    # Frames of one buffer share their channels (a sample's patches are one array): a grey frame
    # after an RGB one was read past its end.
    buf = core.ViewpointBuffer(spec)
    assert buf.add(0.0, (0, 0, 0), good, mask) == "added"
    with pytest.raises(ValueError, match="1 channel.*buffered frames 3"):
        buf.add(1.0, (0.5, 0, 0), good[:, :, 0].copy(), mask)
    assert len(buf) == 1


def test_spectral_window_reads_strided_and_reversed_values_as_they_are():
    win = core.SpectralWindow([dict(name="imu", rate=200.0, channels=3)])
    x = np.random.default_rng(3).normal(size=(400, 6))
    t = 10.0 + np.arange(400) / 200.0
    for k in range(400):  # every other value of a row, and the first three reversed
        view = x[k, ::2] if k % 2 else x[k, 2::-1]
        assert not view.flags.c_contiguous and win.push("imu", t[k], view) == "accepted"
    want = np.where((np.arange(400) % 2)[:, None] == 1, x[:, ::2], x[:, 2::-1])
    np.testing.assert_array_equal(win.window("imu", t[-1])["samples"], want)


def test_costs_by_cluster_gives_a_non_finite_feature_no_cost():
    centers = np.eye(2, dtype=np.float32)
    feats = np.array([[np.nan, np.nan], [np.inf, 0.0], [0.0, 1.0]], np.float32)
    got = core.costs_by_cluster(feats, centers, [0.1, 0.9])
    assert np.isnan(got[0]) and np.isnan(got[1]) and got[2] == pytest.approx(0.9)


@pytest.mark.parametrize("data", [np.full(4, np.nan), np.full(4, 356), np.full(4, 50.0), [0, 0, 0, 0]])
def test_navigator_takes_occupancy_cells_as_int8_only(data):
    nav = core.Navigator(core.NavigatorParams())
    with pytest.raises(ValueError, match="must be an int8 array"):
        nav.costmap_from_occupancy((0.0, 0.0, 0.0), False, 0.1, 2, 2, np.asarray(data), 0.0, 0.0)
    r = nav.costmap_from_occupancy((0.0, 0.0, 0.0), False, 0.1, 2, 2, np.full(4, 50, np.int8), 0.0, 0.0)
    assert isinstance(r, dict)


def test_navigator_params_are_a_copy_that_cannot_bypass_validation():
    nav = core.Navigator(core.NavigatorParams.from_dict({"use_terrain": False}))
    nav.params.planner.max_yaw_rate = 1e6  # changes a copy, not the navigator (it used to)
    assert nav.params.planner.max_yaw_rate == core.NavigatorParams().planner.max_yaw_rate
    nav.set_goal(np.array([-3.0, 0.0]))  # behind: a turn in place at the yaw-rate limit
    assert nav.odometry(1.0, (0.0, 0.0, 0.0), 0.0, 1.0)["result"] == "accepted"
    assert abs(nav.step(1.0)["angular"]) == core.NavigatorParams().planner.max_yaw_rate


def test_navigator_laser_scan_is_the_nodelets_conversion():
    """REP 117 through the binding the benchmark drives: +inf free, -inf an obstacle at range_min,
    a scan of nothing but NaN refused (the obstacles seen before are kept)."""
    nav = core.Navigator(core.NavigatorParams.from_dict({"use_terrain": False}))
    nav.set_goal(np.array([6.0, 0.0]))
    assert nav.odometry(1.0, (0.0, 0.0, 0.0), 0.0, 1.0)["result"] == "accepted"
    n = 181
    a0, da = -np.pi / 2, np.pi / (n - 1)
    assert nav.laser_scan(1.0, a0, da, 0.1, 8.0, np.full(n, -np.inf), 1.0)["result"] == "accepted"
    assert nav.obstacles == n and nav.step(1.0)["status"] == "no_free_arc"
    r = nav.laser_scan(1.02, a0, da, 0.1, 8.0, np.full(n, np.nan), 1.02)
    assert r["result"] == "invalid" and "no usable range" in r["message"]
    assert nav.obstacles == n
    assert nav.laser_scan(1.04, a0, da, 0.1, 8.0, np.full(n, np.inf), 1.04)["result"] == "accepted"
    assert nav.obstacles == 0 and nav.step(1.04)["status"] == "driving"
    with pytest.raises(ValueError, match="1-D"):
        nav.laser_scan(1.06, a0, da, 0.1, 8.0, np.ones((2, 2)), 1.06)


# --- IPT channels: extract packs bag messages through the nodelet's functions -----------------------

def test_extract_packs_ipt_messages_with_the_core_rules():
    """extract's IMU, legs and feet channels from ROS messages, and its refusals, are the core's
    (core/ipt_channels.hpp, the IPT nodelet's): values by name, statuses and reasons."""
    from geometry_msgs.msg import Point
    from sensor_msgs.msg import Imu, JointState

    from sterling.data import extract
    from sterling.msg import FootStates
    from sterling.robot import FEET, LEG_JOINTS, STREAM_CHANNELS

    assert LEG_JOINTS[0] == "fl_hip_x" and len(LEG_JOINTS) == core.LEG_JOINT_COUNT == 12
    assert FEET == ["front_left", "front_right", "rear_left", "rear_right"]
    assert STREAM_CHANNELS == {"imu": core.IMU_CHANNELS, "legs": core.LEG_CHANNELS, "feet": core.FOOT_CHANNELS}
    imu = Imu()
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = 0.1, -0.2, 9.0
    imu.linear_acceleration.x, imu.linear_acceleration.z = 9.0, 9.81
    assert list(extract.imu_channels(imu)) == [0.1, -0.2, 9.81]

    rev = list(reversed(LEG_JOINTS))
    js = JointState(name=["arm_sh0"] + rev, position=[-9.0] + [11.0 - j for j in range(12)],
                    velocity=[-9.0] + [111.0 - j for j in range(12)], effort=[-9.0] + [211.0 - j for j in range(12)])
    values, status, why = extract.joint_channels(js, LEG_JOINTS)
    assert status == "ok" and why == ""
    assert values == [float(j) for j in range(12)] + [100.0 + j for j in range(12)] + [200.0 + j for j in range(12)]
    arm = JointState(name=["arm0.sh0"], position=[0.3])  # no velocity or effort: legal for another publisher
    assert extract.joint_channels(arm, LEG_JOINTS)[:2] == (None, "other_publisher")
    js.effort = js.effort[:-1]
    values, status, why = extract.joint_channels(js, LEG_JOINTS)
    assert (values, status) == (None, "size_mismatch") and "13 velocities and 12 efforts" in why
    js.name[1] = "renamed"
    assert extract.joint_channels(js, LEG_JOINTS)[1:] == (
        "missing_joint", "joint 'hr_knee' is missing (1 of 12 configured joints; the message names 'arm_sh0', "
        "'renamed', 'hr_hip_y', 'hr_hip_x', ... (13 names))")

    feet = FootStates(names=["rear_right", "front_left", "front_right", "rear_left"],
                      position=[Point(10.0 * k + 1, 10.0 * k + 2, 10.0 * k + 3) for k in range(4)],
                      penetration_mean=[0.25 * k for k in range(4)], penetration_std=[0.125 * k for k in range(4)])
    values, why = extract.feet_channels(feet)
    first = [11.0, 12.0, 13.0, 0.25, 0.125]  # front_left is the message's entry 1
    assert why == "" and len(values) == core.FOOT_CHANNELS and values[:5] == first
    feet.names[0] = "hind_right"
    assert extract.feet_channels(feet) == (None, "feet named hind_right, front_left, front_right, rear_left; expected "
                                                 "front_left, front_right, rear_left, rear_right")


def test_robot_joint_list_is_checked_by_the_core_rule(tmp_path):
    from sterling.robot import load_robot

    src = open(os.path.join(os.path.dirname(__file__), "..", "..", "config", "spot.yaml")).read()
    for joints, match in ((["a"] * 12, "joint 'a' is named twice"), (["a", "b"], "expected 12 distinct joint names, got 2"),
                          ("a b c", "expected a list of 12 joint names")):
        y = tmp_path / "robot.yaml"
        y.write_text(src.replace("ipt:\n", f"ipt:\n  joints: {joints!r}\n".replace("'", '"'), 1))
        with pytest.raises(Exception, match=match):
            load_robot(str(y))


# --- spectral window ---------------------------------------------------------------------------------

def test_spectral_window_equals_scipy_on_the_last_window():
    win = core.SpectralWindow(
        [dict(name="imu", rate=200.0, channels=3), dict(name="legs", rate=25.0, channels=36, bins=25)], window=2.0
    )
    rng = np.random.default_rng(5)
    t_imu = 50.0 + np.arange(1000) / 200.0
    x_imu = rng.normal(size=(1000, 3))
    t_legs = 50.0 + np.arange(125) / 25.0
    x_legs = rng.normal(size=(125, 36))
    assert win.push_many("imu", t_imu, x_imu) == 1000
    assert win.push_many("legs", t_legs, x_legs) == 125
    out = win.windows(t_imu[-1])
    assert out["imu"]["status"] == "ok" and out["legs"]["status"] == "ok"
    np.testing.assert_array_equal(out["imu"]["samples"], x_imu[-400:])
    _, ref = scipy.signal.periodogram(x_imu[-400:], 200.0, axis=0)
    np.testing.assert_allclose(out["imu"]["psd"], ref, rtol=1e-9, atol=1e-13 * ref.max())
    assert out["imu"]["psd"].shape == (201, 3)
    np.testing.assert_array_equal(out["legs"]["samples"], x_legs[-50:])
    _, ref_l = scipy.signal.periodogram(x_legs[-50:], 25.0, axis=0)
    np.testing.assert_allclose(out["legs"]["psd"], ref_l[:25], rtol=1e-9, atol=1e-13 * ref_l.max())
    assert win.window_length("imu") == 400 and win.bin_count("legs") == 25


def test_spectral_window_statuses_and_bad_input():
    win = core.SpectralWindow([dict(name="imu", rate=200.0, channels=3)])
    assert win.window("imu", 1.0)["status"] == "no_data"
    assert win.push("imu", 1.0, [1.0, 2.0]) == "rejected"  # wrong channel count
    assert win.push("imu", 1.0, [1.0, np.nan, 2.0]) == "rejected"
    assert win.push("imu", 1.0, np.ones((3, 1))) == "rejected"
    assert win.push("imu", 1.0, [1.0, 2.0, 3.0]) == "accepted"
    w = win.window("imu", 1.0)
    assert w["status"] == "not_enough_history" and w["psd"] is None and "imu" in w["message"]
    with pytest.raises(IndexError, match="feet"):
        win.push("feet", 1.0, [1.0])
    with pytest.raises(ValueError, match="lacks 'rate'"):
        core.SpectralWindow([dict(name="imu", channels=3)])
    with pytest.raises(ValueError, match="duplicate"):
        core.SpectralWindow([dict(name="a", rate=10.0, channels=1), dict(name="a", rate=10.0, channels=1)])
    with pytest.raises(ValueError, match="push_many"):
        win.push_many("imu", np.arange(3.0), np.ones((4, 3)))


# --- bad camera input --------------------------------------------------------------------------------

def test_camera_bad_input_raises(spot_camera):
    K, T, w, h = spot_camera
    bad_k = K.copy()
    bad_k[0, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        core.bev_homography(bad_k, T, 100.0, 0.0, 5.0, 2.5)
    with pytest.raises(ValueError, match="3x3"):
        core.bev_homography(K[:2], T, 100.0, 0.0, 5.0, 2.5)
    with pytest.raises(ValueError, match="4x4"):
        core.bev_homography(K, T[:3, :3], 100.0, 0.0, 5.0, 2.5)
    with pytest.raises(ValueError, match="x_max"):
        core.bev_homography(K, T, 100.0, 5.0, 1.0, 2.5)
    sky = camera_pose(0.0, 0.0, 1.0, -np.pi / 2)  # optical axis straight up
    with pytest.raises(ValueError, match="sky"):
        core.bev_homography(K, sky, 100.0, 0.0, 5.0, 2.5)
    with pytest.raises(ValueError, match="sky"):
        core.BevProjector(core.GroundPlaneCamera(K, camera_pose(0, 0, 1.0, -0.6), w, h), core.BevSpec())
    below = camera_pose(0.0, 0.0, -0.5, 0.3)
    with pytest.raises(ValueError, match="above the ground"):
        core.GroundPlaneCamera(K, below, w, h)
    proj = core.BevProjector(core.GroundPlaneCamera(K, T, w, h), core.BevSpec(resolution=50.0))
    with pytest.raises(ValueError, match="320 x 240"):
        proj.warp(np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ValueError, match="empty"):
        proj.warp(np.zeros((0, 0, 3), np.uint8))
    with pytest.raises(ValueError, match="dimensions"):
        proj.warp(np.zeros(10, np.uint8))
    with pytest.raises(ValueError, match="uint8, uint16 or float32"):
        proj.warp(np.zeros((h, w, 3), np.float64))
    cam = core.GroundPlaneCamera(K, T, w, h)
    assert cam.project(np.array([-3.0, 0.0, 0.0])) is None  # behind the camera
    assert cam.ground_point_of_pixel(320.0, 0.0) is None  # sky


def test_import_from_any_directory(tmp_path):
    out = subprocess.run(
        ["/usr/bin/python3", "-c", "import sterling._core as c; print(c.periodogram)"],
        cwd=tmp_path, env=os.environ.copy(), capture_output=True, text=True, check=True,
    )
    assert "periodogram" in out.stdout


def test_robot_yaml_defaults_are_the_core_structs(tmp_path):
    """A robot YAML that omits a key gets the core struct's default, as the nodelets do."""
    import yaml

    from sterling.robot import load_robot

    d = yaml.safe_load(open(os.path.join(os.path.dirname(__file__), "..", "..", "config", "spot.yaml")))
    for key in ("max_latency", "max_gap_periods", "max_future"):
        d["ipt"].pop(key, None)
    for key in ("min_valid_fraction", "stride_px", "novelty", "novel_cost"):
        d["costmap"].pop(key, None)
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(d))
    r = load_robot(str(tmp_path / "r.yaml"))
    wp, tp, nv = core.SpectralWindowParams(), core.TilerParams(), core.NoveltyParams()
    assert (r.ipt_params["max_latency"], r.ipt_params["max_gap_periods"]) == (wp.max_latency, wp.max_gap_periods)
    assert (r.costmap["min_valid_fraction"], r.costmap["stride_px"]) == (tp.min_valid_fraction, tp.stride_px)
    assert (r.costmap["novelty"], r.costmap["novel_cost"]) == (nv.enabled, nv.novel_cost)


def test_se2_compose_and_inverse_are_the_cores_pose2d():
    """The benchmark places a world goal in odom through these (tf's composition on the robot)."""
    import math

    a, b = (1.0, 2.0, math.pi / 2), (1.0, 0.0, 0.3)
    assert core.se2_compose(a, b) == pytest.approx((1.0, 3.0, math.pi / 2 + 0.3))
    assert core.se2_compose(a, core.se2_inverse(a)) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert core.se2_compose((0.0, 0.0, 3.0), (0.0, 0.0, 0.5))[2] == pytest.approx(3.5 - 2 * math.pi)  # wrapped


# --- the operator's order: `rank --order` / preferences.yaml (Python) and the costmap nodelet's
# runtime order (core::PreferenceOrder) must take and refuse the same strings, with the same tiers,
# so an order saved at training time is one the robot accepts at runtime.

@pytest.mark.parametrize("order", [
    "2>0=3>1", " 2 > 0 = 3 > 1 ", "0>1>2>3", "0=1=2=3", "3=0>2>1", "0>1>2>3\n", "\t1=0 > 3=2",
    "", "  ", "2>>0=1", "0>1>", "=0>1>2>3", "a>b>c", "0,1,2,3", "0>1>2", "0>1>2>3>3", "4>0>1>2",
    "0>=1>2>3", "0 1>2>3", "+1>0>2>3", "0000001>0>2>3", "\u0661>0>2>3", "0\u00a0>1>2>3",
])
def test_rank_order_is_read_as_the_costmap_nodelet_reads_it(order):
    from sterling.rank import RankError, parse_order

    k = 4
    try:
        python = [sorted(t) for t in parse_order(order, k)]
    except RankError:
        python = None
    try:
        o = core.PreferenceOrder(order, np.zeros((k, 1), np.float32))
        cpp = [[c for c in range(k) if o.tier_of_cluster[c] == t] for t in range(o.tiers)]
    except ValueError:
        cpp = None
    assert python == cpp
