"""Shared fixtures for the training package's tests (run with /usr/bin/python3 -m pytest)."""
import numpy as np
import pytest


def camera_pose(x, y, z, pitch, yaw=0.0):
    """T_base_camera for a forward camera at (x, y, z) pitched down by `pitch` and turned by `yaw` (rad)."""
    level = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical x, y, z as columns
    cp, sp, cy, sy = np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    t = np.eye(4)
    t[:3, :3] = rz @ ry @ level
    t[:3, 3] = [x, y, z]
    return t


@pytest.fixture
def spot_camera():
    """The Spot front camera scaled to 640x480, 0.73 m high, 15 deg down (reference.md)."""
    s = 640.0 / 2048.0
    K = np.array([[984.8 * s, 0, 1020.6 * s], [0, 984.7 * s, 780.6 * s], [0, 0, 1.0]])
    return K, camera_pose(0.35, 0.0, 0.73, np.deg2rad(15.0)), 640, 480


def project(K, T_base_camera, points_base):
    """Independent numpy pinhole projection of base_link points (n, 3) -> pixels (n, 2)."""
    R, t = T_base_camera[:3, :3], T_base_camera[:3, 3]
    p_cam = (np.asarray(points_base) - t) @ R  # R^T (p - t), row-wise
    uvw = p_cam @ K.T
    return uvw[:, :2] / uvw[:, 2:3]


def smooth_texture(width, height, seed=0):
    """A smooth random colour image (low-frequency noise), uint8 (h, w, 3)."""
    import cv2

    rng = np.random.default_rng(seed)
    small = rng.uniform(0, 255, size=(max(2, height // 16), max(2, width // 16), 3)).astype(np.float32)
    return np.clip(cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC), 0, 255).astype(np.uint8)
