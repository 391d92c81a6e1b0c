"""Inertial-proprioceptive-tactile (IPT) response of a robot to the terrain under it.

A streaming model: `IptModel.advance(...)` produces the IMU, joint and foot samples of one
simulation step, carrying its filter and gait state across steps, so the bag writer and the
closed-loop simulator share it. Everything is driven by the terrain's Feel (config/terrains.yaml)
and the robot's speed; see the README's "Simulator" section for the model.

What makes terrains distinguishable here is deliberately physical and confounded: vibration grows
with speed on every terrain, the legged robot's gait puts strong lines into every spectrum, and
each terrain's feel drifts slowly (patches of the same grass differ).
"""
import math

import numpy as np

from ..robot import FEET

G = 9.81


class Resonator:
    """Second-order band-pass (RBJ, 0 dB peak) with state; `noise_gain` = sum of h^2."""

    __slots__ = ("b0", "a1", "a2", "x1", "x2", "y1", "y2", "noise_gain")

    def __init__(self, f0, bandwidth, fs):
        w0 = 2.0 * math.pi * f0 / fs
        q = max(0.3, f0 / max(bandwidth, 1e-3))
        alpha = math.sin(w0) / (2.0 * q)
        a0 = 1.0 + alpha
        self.b0 = alpha / a0
        self.a1 = -2.0 * math.cos(w0) / a0
        self.a2 = (1.0 - alpha) / a0
        self.x1 = self.x2 = self.y1 = self.y2 = 0.0
        # Output power for unit white input, from the impulse response.
        x1 = x2 = y1 = y2 = 0.0
        acc = 0.0
        for n in range(int(20 * fs / max(bandwidth, 0.5)) + 64):
            x = 1.0 if n == 0 else 0.0
            y = self.b0 * (x - x2) - self.a1 * y1 - self.a2 * y2
            x2, x1, y2, y1 = x1, x, y1, y
            acc += y * y
        self.noise_gain = acc

    def __call__(self, x):
        y = self.b0 * (x - self.x2) - self.a1 * self.y1 - self.a2 * self.y2
        self.x2, self.x1, self.y2, self.y1 = self.x1, x, self.y1, y
        return y


class LowPass2:
    """Critically damped second-order low-pass (smooth random body motion)."""

    __slots__ = ("k", "y", "v")

    def __init__(self, f0, fs):
        self.k = 2.0 * math.pi * f0 / fs
        self.y = self.v = 0.0

    def __call__(self, x):
        k = self.k
        self.v += k * (k * (x - self.y) - 2.0 * self.v)
        self.y += self.v
        return self.y


class IptModel:
    """IPT sample generator for one robot (legged: IMU + joints + feet; wheeled: IMU)."""

    def __init__(self, robot, rng, t0):
        self.robot = robot
        self.legged = robot.legged
        self.rng = rng
        sim = robot.sim
        self.fs = robot.streams["imu"].rate
        self.leg_rate = robot.streams["legs"].rate if "legs" in robot.streams else 25.0
        self.acc_noise, self.gyro_noise = sim.get("imu_noise", [0.03, 0.004])
        self.gait_a, self.gait_b = sim.get("gait_frequency", [1.5, 0.5])
        self.structure = Resonator(sim.get("body_resonance", 22.0), 5.0, self.fs)
        self.roll_lp = LowPass2(1.2, self.fs)
        self.pitch_lp = LowPass2(1.0, self.fs)
        self.bands = {}
        self.k_imu = int(math.floor(t0 * self.fs)) + 1  # next IMU tick index (stamp = k / fs)
        self.k_leg = int(math.floor(t0 * self.leg_rate)) + 1
        self.phase = float(rng.uniform(0, 2 * math.pi))
        self.distance = 0.0
        self.jitter = 0.0  # log-gain of the slowly drifting feel
        self.roll = self.pitch = 0.0
        self.dz = 0.0
        # Wheeled robots have no legs to soak up vibration: the chassis feels more of it.
        self.vib_scale = 1.0 if self.legged else 2.0
        self.uneven_scale = 1.0 if self.legged else 1.5

    def _band(self, f0, bw):
        key = (f0, bw)
        if key not in self.bands:
            self.bands[key] = Resonator(f0, bw, self.fs)
        return self.bands[key]

    def gait_frequency(self, v, w):
        if not self.legged or (v < 0.05 and abs(w) < 0.1):
            return 0.0
        return self.gait_a + self.gait_b * max(v, 0.0)

    def advance(self, t_end, v, w, accel, yaw, feel):
        """Samples with stamps in (previous t_end, t_end] for speed v (m/s), yaw rate w (rad/s),
        forward acceleration (m/s^2), true yaw (rad) and the Feel under the robot."""
        rng = self.rng
        fs = self.fs
        dt = 1.0 / fs
        v = max(0.0, v)
        out = {"imu": [], "legs": [], "feet": []}
        speed = v ** feel.speed_exponent
        fg = self.gait_frequency(v, w)
        comp = feel.compliance
        vib_bands = [(self._band(f0, bw), rms) for f0, bw, rms in feel.vibration if f0 < 0.45 * fs]
        uneven = feel.unevenness * self.uneven_scale * (0.3 + v)
        n_imu = int(math.floor(t_end * fs + 1e-9)) - self.k_imu + 1
        # Random numbers for this step, drawn in one go (deterministic order).
        noise = rng.standard_normal((max(n_imu, 0), 8 + len(vib_bands)))
        uni = rng.random((max(n_imu, 0), 3))
        for i in range(max(n_imu, 0)):
            nz = noise[i]
            stamp = self.k_imu / fs
            self.k_imu += 1
            self.jitter += (-self.jitter / 5.0) * dt + 0.15 * math.sqrt(2.0 * dt / 5.0) * nz[0]
            gain = math.exp(self.jitter)
            # Impacts into the body's structural mode: footfalls, terrain impulses, periodic joints.
            impulse = 0.0
            old_phase = self.phase
            self.phase += 2.0 * math.pi * fg * dt
            if fg > 0.0 and math.floor(self.phase / math.pi) != math.floor(old_phase / math.pi):
                impulse += (0.5 + 0.8 * v) * (1.0 - 0.8 * comp) * (0.8 + 0.4 * uni[i, 0])
            if uni[i, 1] < feel.impulse_rate * v * dt:
                impulse += feel.impulse_gain * v * gain * (0.3 - math.log(max(uni[i, 2], 1e-9)))
            old_d = self.distance
            self.distance += v * dt
            if feel.periodic_spacing > 0 and math.floor(self.distance / feel.periodic_spacing) != math.floor(old_d / feel.periodic_spacing):
                impulse += feel.periodic_gain * v * (0.7 + 0.6 * uni[i, 0])
            ring = self.structure(impulse * fs * 0.05)
            vib = 0.0
            for k, (res, rms) in enumerate(vib_bands):
                vib += res(nz[8 + k] * rms * self.vib_scale * speed * gain / math.sqrt(res.noise_gain))
            # Body attitude: gait rocking plus the surface's low-frequency unevenness.
            roll_u = self.roll_lp(nz[1] * uneven * 12.0)
            pitch_u = self.pitch_lp(nz[2] * uneven * 12.0)
            rock = (1.0 + comp) if fg > 0 else 0.0
            roll = 0.02 * rock * math.sin(self.phase) + roll_u
            pitch = 0.012 * rock * math.sin(2.0 * self.phase + 0.5) + pitch_u
            gx = (roll - self.roll) * fs + 0.02 * ring + self.gyro_noise * nz[3]
            gy = (pitch - self.pitch) * fs + 0.015 * vib + self.gyro_noise * nz[4]
            self.roll, self.pitch = roll, pitch
            bounce = 0.8 * v * (1.0 + comp) * math.sin(2.0 * self.phase) if fg > 0 else 0.0
            az = G + bounce + ring + vib + self.acc_noise * nz[5]
            ax = accel + 0.3 * ring + 0.2 * vib + self.acc_noise * nz[6]
            ay = v * w + 0.2 * ring + self.acc_noise * nz[7]
            gz = w + 0.05 * rock * math.sin(self.phase) + self.gyro_noise * nz[3] * 0.7
            self.dz = -feel.sinkage_mean + (0.01 * math.sin(2.0 * self.phase) if fg > 0 else 0.0)
            out["imu"].append((stamp, (ax, ay, az), (gx, gy, gz), _quat(roll, pitch, yaw)))
        if self.legged:
            while self.k_leg / self.leg_rate <= t_end + 1e-9:
                stamp = self.k_leg / self.leg_rate
                self.k_leg += 1
                legs, feet = self._legs(stamp, v, w, feel, fg)
                out["legs"].append(legs)
                out["feet"].append(feet)
        return out

    def _legs(self, stamp, v, w, feel, fg):
        rng = self.rng
        comp = feel.compliance
        n = rng.standard_normal((4, 8))
        contact_draw = rng.random(4)
        wg = 2.0 * math.pi * fg
        stride = 0.12 + 0.2 * v
        lift_height = 0.25 + 0.3 * comp + 2.0 * feel.unevenness
        track = 0.01 + 0.1 * feel.unevenness + 0.003 * feel.resistance
        pos, vel, eff = [], [], []
        contact, fpos, pen_m, pen_s = [], [], [], []
        for leg in range(4):
            front = leg < 2
            side = 1.0 if leg in (0, 2) else -1.0  # left legs positive y
            theta = self.phase + (0.0 if leg in (0, 3) else math.pi)
            s, c = math.sin(theta), math.cos(theta)
            lift = max(0.0, s) if fg > 0 else 0.0
            dlift = c if (fg > 0 and s > 0) else 0.0
            stance = lift <= 0.0
            hx = side * 0.05 + 0.02 * w * side + track * n[leg, 0]
            hy = 0.75 + (stride * c if fg > 0 else 0.0) + track * n[leg, 1]
            kn = -1.5 - lift_height * lift + (3.0 * feel.sinkage_mean if stance else 0.0) + track * n[leg, 2]
            pos += [hx, hy, kn]
            vel += [0.1 * n[leg, 3] * track * 10,
                    -stride * s * wg + (0.05 + 0.02 * feel.resistance) * n[leg, 4],
                    -lift_height * dlift * wg + (0.05 + 0.02 * feel.resistance) * n[leg, 5]]
            rough = 1.0 + 2.0 * (feel.unevenness * 20.0 + feel.impulse_rate * 0.1)
            if stance:
                e_knee = 25.0 + 8.0 * v + 10.0 * (1.0 - comp) * v
                e_hip = 8.0 + 3.0 * v
            else:
                e_knee = 5.0 + feel.resistance * v
                e_hip = 2.0 + 0.6 * feel.resistance * v
            eff += [3.0 + rough * 0.5 * n[leg, 6], e_hip + rough * n[leg, 7], e_knee + rough * n[leg, 6] * 1.5]
            in_contact = stance and contact_draw[leg] >= feel.contact_loss
            contact.append(bool(in_contact))
            fx = (0.3 if front else -0.3) - 0.5 * (0.1 + 0.15 * v) * (c if fg > 0 else 0.0)
            fy = side * 0.17
            fz = -0.52 + 0.08 * lift * (1.0 + comp) - (feel.sinkage_mean if stance else 0.0)
            slip = feel.slip if stance else 0.0
            fpos.append((fx + slip * n[leg, 3], fy + slip * n[leg, 4], fz + 0.003 * n[leg, 5]))
            if in_contact:
                pen_m.append(max(0.0, feel.sinkage_mean * (1.0 + 0.2 * n[leg, 7]) + 0.002 * abs(n[leg, 2])))
                pen_s.append(max(0.0, feel.sinkage_std * (1.0 + 0.3 * abs(n[leg, 6]))))
            else:
                pen_m.append(-1.0)
                pen_s.append(-1.0)
        legs = (stamp, self.robot.joints, pos, [x for x in vel], eff)  # named as the robot config says
        feet = (stamp, FEET, contact, fpos, pen_m, pen_s)
        return legs, feet


def _quat(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)
