"""Camera frames of the simulated world: the core's ground renderer plus lighting and sensor effects.

Per frame: the ground texture is rendered through the camera's *actual* pose (nominal extrinsics
moved by the body's roll, pitch and sinkage, so the runtime's static homography sees the same
artifacts a real robot's does), then multiplied by a low-resolution shading layer (moving cloud
shadows, exposure, white balance, vignetting) and given sensor noise.
"""
import math

import cv2
import numpy as np

import sterling._core as core

from .textures import fft_noise


class CameraSim:
    def __init__(self, robot, rng, shade_scale=8):
        self.cfg = robot.camera
        light = robot.sim.get("lighting", {})
        self.exposure_std = float(light.get("exposure_std", 0.12))
        self.wb_std = float(light.get("white_balance_std", 0.03))
        self.cloud_depth = float(light.get("cloud_shadow", 0.35))
        self.cloud_speed = float(light.get("cloud_speed", 0.8))
        self.noise_std = float(light.get("sensor_noise", 2.5))
        self.vignetting = float(light.get("vignetting", 0.25))
        self.rng = rng
        self.renderer = core.GroundRenderer()
        self.shade_renderer = core.GroundRenderer(sky_zenith=(255, 255, 255), sky_horizon=(255, 255, 255),
                                                  outside=(255, 255, 255), max_range=0.0)
        w, h = self.cfg.width, self.cfg.height
        self.small = (max(8, w // shade_scale), max(6, h // shade_scale))
        s = self.small[0] / w
        K = self.cfg.K.copy()
        K[0, :] *= s
        K[1, :] *= self.small[1] / h
        K[0, 2] += 0.5 * s - 0.5  # keep pixel centres aligned after scaling
        K[1, 2] += 0.5 * self.small[1] / h - 0.5
        self.K_small = K
        # Cloud shadows: a periodic 200 m x 200 m field at 2 px/m, drifting with the wind.
        field = fft_noise(rng, 400, 25.0)
        clouds = np.clip(1.0 - self.cloud_depth * np.clip(field - 0.2, 0.0, 1.5) / 1.5, 0.0, 1.0)
        clouds = np.tile((clouds * 255.0).astype(np.uint8)[..., None], (3, 3, 3))  # 3 x 3 periods
        self.cloud_texture = core.GroundTexture(clouds, 2.0, -300.0, 300.0)
        self.wind = rng.uniform(0, 2 * math.pi)
        xs = (np.arange(self.small[0]) + 0.5) / self.small[0] - 0.5
        ys = (np.arange(self.small[1]) + 0.5) / self.small[1] - 0.5
        r2 = (xs[None, :] ** 2 + ys[:, None] ** 2) / 0.5
        self.vignette = (1.0 - self.vignetting * r2).astype(np.float32)
        self.noise_bank = [np.round(rng.normal(0, self.noise_std, (h, w, 3))).astype(np.int16) for _ in range(8)]
        self.log_exposure = 0.0
        self.wb = np.zeros(3)

    def _advance_lighting(self, dt):
        tau = 20.0  # s: clouds and auto-exposure drift slowly
        a = math.exp(-dt / tau)
        s = math.sqrt(1 - a * a)
        self.log_exposure = a * self.log_exposure + s * self.exposure_std * self.rng.standard_normal()
        self.wb = a * self.wb + s * self.wb_std * self.rng.standard_normal(3)

    def render(self, world, pose, body, t, dt):
        """A BGR uint8 frame of `world` from the robot's true pose (x, y, yaw) with body (roll, pitch, dz)."""
        self._advance_lighting(dt)
        roll, pitch, dz = body
        T = self.cfg.T_base_camera(roll=roll, pitch=pitch, dz=dz)
        cam = core.GroundPlaneCamera(self.cfg.K, T, self.cfg.width, self.cfg.height)
        img = self.renderer.render(cam, world.texture(), tuple(pose))
        # Shading at low resolution: cloud shadows on the ground, then exposure, white balance, vignetting.
        # The cloud field is periodic (200 m) and drifts with the wind: render it from the robot's
        # pose relative to the drifting field, wrapped into the field's central period.
        small_cam = core.GroundPlaneCamera(self.K_small, T, self.small[0], self.small[1])
        drift = self.cloud_speed * t
        cx = (pose[0] - drift * math.cos(self.wind) + 100.0) % 200.0 - 100.0
        cy = (pose[1] - drift * math.sin(self.wind) + 100.0) % 200.0 - 100.0
        shade = self.shade_renderer.render(small_cam, self.cloud_texture, (cx, cy, pose[2]))
        gain = math.exp(self.log_exposure) * (1.0 + self.wb)  # per channel
        shade = shade[..., 0].astype(np.float32) * (self.vignette / 255.0)
        layer = np.clip(shade[..., None] * gain[None, None, :] * 128.0, 0, 255).astype(np.uint8)
        layer = cv2.resize(layer, (self.cfg.width, self.cfg.height), interpolation=cv2.INTER_LINEAR)
        img = cv2.multiply(img, layer, scale=1.0 / 128.0)
        noise = self.noise_bank[int(self.rng.integers(len(self.noise_bank)))]
        return cv2.add(img, noise, dtype=cv2.CV_8U)

    def encode(self, img):
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, self.cfg.jpeg_quality])
        if not ok:
            raise RuntimeError("JPEG encoding failed")
        return buf.tobytes()
