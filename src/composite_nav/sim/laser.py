"""SICK LMS111 model: exact plan-view ray cast plus the sensor's error model.

Per beam (in this order):
  1. true range r to the first vertical face (all faces are taller than the scan plane);
  2. wire mesh: a beam that hits a cage row's mesh face passes into the cage with
     probability ``mesh_pass_prob`` and returns from an exponential extra depth
     (mean ``mesh_depth_mean``, at most the row depth): hens, inner wires, back mesh;
  3. standing water: the floor just in front of the hit (the last ``footprint_length`` m of
     the beam's ground track, but not closer to the sensor than ``footprint_min``; hits
     beyond ``max_affect_range`` are not affected) is tested against the water mask every
     0.05 m: there the beam's lower edge meets the wet floor and multipath happens.  If it
     crosses water the beam drops out with probability
     ``dropout_prob`` or returns a mirrored phantom (specular floor -> obstacle -> floor
     path) r + |N(phantom_extra_mean, phantom_extra_std)| with probability ``phantom_prob``;
  4. noise N(0, noise_std) plus the per-run systematic bias;
  5. ranges outside [range_min, range_max] -> inf (no return).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import LaserParams, WaterParams
from .world import KIND_CAGE, World, cast_2d


@dataclass
class LaserModel:
    angle_min: float
    angle_increment: float
    n_beams: int
    range_min: float
    range_max: float
    x: float
    y: float
    z: float
    rate: float

    @property
    def angle_max(self) -> float:
        return self.angle_min + (self.n_beams - 1) * self.angle_increment

    @property
    def angles(self) -> np.ndarray:
        return self.angle_min + np.arange(self.n_beams) * self.angle_increment

    def __getitem__(self, key):
        return getattr(self, key)


class LaserSim:
    def __init__(self, world: World, p: LaserParams, water: WaterParams, rng: np.random.Generator):
        self.world = world
        self.p = p
        self.water = water
        self.rng = rng
        self.model = LaserModel(p.angle_min, math.radians(p.angle_increment_deg), int(p.n_beams), p.range_min,
                                p.range_max, p.x, p.y, p.z, p.rate)
        self.bias = float(p.bias) if math.isfinite(p.bias) else float(rng.uniform(-p.bias_max, p.bias_max))
        self.wres = 0.05
        if water.enabled:
            self.wmask = world.water_mask(self.wres, water.zones)
            if not self.wmask.any():
                self.wmask = None
        else:
            self.wmask = None
        self.last_flags = None  # per beam: 0 normal, 1 mesh pass, 2 water dropout, 3 water phantom

    def true_ranges(self, pose):
        """Exact plan-view ranges (no noise) and hit face per beam."""
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        ox = x + c * self.p.x - s * self.p.y
        oy = y + s * self.p.x + c * self.p.y
        r, f = cast_2d(self.world.faces, ox, oy, self.model.angles + yaw)
        return r, f, ox, oy, yaw

    def water_crossing(self, ox, oy, yaw, r) -> np.ndarray:
        if self.wmask is None:
            return np.zeros(r.shape, bool)
        w = self.water
        step = 0.05
        frac = np.arange(0.0, w.footprint_length + 1e-9, step)  # metres before the hit
        rr = np.where(np.isfinite(r), r, 0.0)
        d = rr[:, None] - frac[None, :]
        ok = (d >= w.footprint_min) & (rr[:, None] <= w.max_affect_range)
        a = self.model.angles + yaw
        px = ox + np.cos(a)[:, None] * d
        py = oy + np.sin(a)[:, None] * d
        ny, nx = self.wmask.shape
        ix = np.clip((px / self.wres).astype(np.int64), 0, nx - 1)
        iy = np.clip((py / self.wres).astype(np.int64), 0, ny - 1)
        return (self.wmask[iy, ix] & ok).any(axis=1)

    def scan(self, pose) -> np.ndarray:
        p = self.p
        r, f, ox, oy, yaw = self.true_ranges(pose)
        r_true = r
        n = r.shape[0]
        rng = self.rng
        flags = np.zeros(n, np.int8)
        F = self.world.faces
        fk = np.where(f >= 0, F.kind[np.maximum(f, 0)], -1)
        u_mesh = rng.random(n)
        mesh = (fk == KIND_CAGE) & (u_mesh < p.mesh_pass_prob)
        extra = rng.exponential(p.mesh_depth_mean, n)
        depth = F.depth[np.maximum(f, 0)]
        r = np.where(mesh, r + np.minimum(extra, depth), r)
        flags[mesh] = 1
        if self.wmask is not None:
            wet = self.water_crossing(ox, oy, yaw, r_true)
            u = rng.random(n)
            drop = wet & (u < self.water.dropout_prob)
            phantom = wet & ~drop & (u < self.water.dropout_prob + self.water.phantom_prob)
            ext = np.abs(rng.normal(self.water.phantom_extra_mean, self.water.phantom_extra_std, n))
            r = np.where(phantom, r + ext, r)
            r = np.where(drop, np.inf, r)
            flags[phantom] = 3
            flags[drop] = 2
        else:
            rng.random(n)  # keep the stream aligned whether or not there is water
            rng.normal(size=n)
        r = r + rng.normal(0.0, p.noise_std, n) + self.bias
        r = np.where((r < p.range_min) | (r > p.range_max) | ~np.isfinite(r), np.inf, r)
        self.last_flags = flags
        return r.astype(np.float32)
