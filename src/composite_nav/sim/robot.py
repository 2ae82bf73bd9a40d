"""Jackal-like differential drive, wheel odometry and IMU yaw rate (no ROS).

True motion: commanded (v, w) limited in magnitude and acceleration; on water the real
yaw rate gets a slow random-walk disturbance (``robot.wet_yaw_disturbance``).
Odometry: measured v_m = v (1 + kv) + n_v,  w_m = w (1 + kw) + b_w + n_w with per-run
constants kv ~ N(0, v_scale_std), kw ~ N(0, w_scale_std), b_w ~ N(0, yaw_drift_std);
on water every error term is multiplied by ``odom.wet_slip_scale`` and v is over-
reported by a further ``odom.wet_v_slip`` (wheel spin).  The odom pose integrates
(v_m, w_m) with the midpoint rule, starting at (0, 0, 0) at reset (REP-105).
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from composite_nav.tools.metrics import wrap_angle

from .params import ImuParams, OdomParams, RobotParams


def integrate(pose, v: float, w: float, dt: float):
    x, y, th = pose
    thm = th + 0.5 * w * dt
    return (x + v * dt * math.cos(thm), y + v * dt * math.sin(thm), wrap_angle(th + w * dt))


class DiffDrive:
    def __init__(self, p: RobotParams, rng: np.random.Generator):
        self.p = p
        self.rng = rng
        self.pose = (0.0, 0.0, 0.0)
        self.v = 0.0
        self.w = 0.0
        self.wet_dist = 0.0

    def reset(self, pose) -> None:
        self.pose = (float(pose[0]), float(pose[1]), wrap_angle(float(pose[2])))
        self.v = self.w = self.wet_dist = 0.0

    def stop(self, pose) -> None:
        """Bumper hit: back to ``pose`` (the last free one), at rest."""
        self.pose = (float(pose[0]), float(pose[1]), wrap_angle(float(pose[2])))
        self.v = self.w = 0.0

    def step(self, v_cmd: float, w_cmd: float, dt: float, wet: bool) -> Tuple[float, float]:
        p = self.p
        vc = min(max(float(v_cmd), -p.max_v), p.max_v)
        wc = min(max(float(w_cmd), -p.max_w), p.max_w)
        dv = min(max(vc - self.v, -p.max_acc * dt), p.max_acc * dt)
        dw = min(max(wc - self.w, -p.max_w_acc * dt), p.max_w_acc * dt)
        self.v += dv
        self.w += dw
        # slow random-walk yaw disturbance on water (decays on dry floor). The sample is drawn
        # at every step, wet or not, so step k gets the same draw whatever the trajectory: two
        # runs of one seed in different modes then meet the same disturbance at the same time
        # instead of a stream shifted by the time each spent on dry floor (which made the
        # mode comparison in mixed_house's waterlogged aisle a comparison of realisations).
        n = float(self.rng.standard_normal())
        if wet and p.wet_yaw_disturbance > 0:
            self.wet_dist += -self.wet_dist * dt / 0.5 + p.wet_yaw_disturbance * math.sqrt(2 * dt / 0.5) * n
        else:
            self.wet_dist *= math.exp(-dt / 0.5)
        w_true = self.w + self.wet_dist
        self.pose = integrate(self.pose, self.v, w_true, dt)
        return self.v, w_true


class Odometry:
    def __init__(self, p: OdomParams, rng: np.random.Generator):
        self.p = p
        self.rng = rng
        self.kv = float(rng.normal(0.0, p.v_scale_std))
        self.kw = float(rng.normal(0.0, p.w_scale_std))
        self.bw = float(rng.normal(0.0, p.yaw_drift_std))
        self.pose = (0.0, 0.0, 0.0)
        self.twist = (0.0, 0.0)

    def reset(self) -> None:
        self.pose = (0.0, 0.0, 0.0)
        self.twist = (0.0, 0.0)

    def step(self, v: float, w: float, dt: float, wet: bool) -> Tuple[float, float]:
        p = self.p
        m = p.wet_slip_scale if wet else 1.0
        nv, nw = self.rng.standard_normal(2)
        vm = v * (1.0 + m * self.kv + (p.wet_v_slip if wet else 0.0)) + m * p.v_noise * float(nv) * (abs(v) > 1e-4)
        moving = abs(v) + abs(w) > 1e-4  # a standing robot's wheel odometry does not drift
        wm = w * (1.0 + m * self.kw) + (m * self.bw + m * p.w_noise * float(nw)) * moving
        self.pose = integrate(self.pose, vm, wm, dt)
        self.twist = (vm, wm)
        return vm, wm


class Imu:
    def __init__(self, p: ImuParams, rng: np.random.Generator):
        self.p = p
        self.rng = rng
        self.bias = float(rng.normal(0.0, p.bias_std))

    def yaw_rate(self, w_true: float) -> float:
        return w_true + self.bias + self.p.noise_std * float(self.rng.standard_normal())
