"""Pinhole camera model (CONVENTIONS.md) and the per-pixel ray-casting renderer.

Renderer idea (why it is fast): the camera is rigidly mounted on a robot that only
translates and yaws on a flat floor, so in ``base_link`` every pixel's ray direction is
a constant; in ``map`` only its horizontal heading rotates with the yaw.  Per pixel we
precompute once: the horizontal unit direction, the slope dz/ds (s = horizontal
distance along the ray), the horizontal distance to the floor hit, and which
plan-view angle sample it belongs to.  Per frame we cast one plan-view fan of rays
(``horizontal_samples`` angles) against the vertical faces of the house; each pixel then
picks its face from the fan and gets its exact hit from the face's plane equation.
Puddles mirror the ray at the floor: the mirrored ray has the same horizontal path with
z(s) = -cam_z - slope*s, so it reuses the same fan.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Optional, Tuple

import cv2
import numpy as np

from composite_nav.tools.camera import rot_x, rot_y

from . import appearance as ap
from . import render_kernel as _rk
from .params import CameraParams, GlareParams, LightingParams, WaterParams
from .world import World, cast_2d


def camera_info_fields(cam, K=None) -> dict:
    """sensor_msgs/CameraInfo fields of an undistorted pinhole camera (any object with fx,
    fy, cx, cy, width, height), as plain lists: shared by the bag writer, the live node and
    the latency benchmark. K (9 values) overrides the intrinsics (e.g. a corrupt one)."""
    k = [cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0] if K is None else [float(v) for v in K]
    return dict(height=int(cam.height), width=int(cam.width), distortion_model="plumb_bob", D=[0.0] * 5, K=k,
                R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                P=[k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0])


# optical <- camera_link: (X, Y, Z)_opt = (-y, -z, x)
A_OPT_FROM_LINK = np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]], np.float64)


@dataclass
class CameraModel:
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    cam_x: float
    cam_y: float
    cam_z: float
    cam_pitch: float
    cam_roll: float
    rate: float = 30.0

    @classmethod
    def from_params(cls, p: CameraParams) -> "CameraModel":
        return cls(p.fx, p.fy, p.cx, p.cy, int(p.width), int(p.height), p.cam_x, p.cam_y, p.cam_z,
                   p.cam_pitch, p.cam_roll, p.rate)

    def __getitem__(self, key):  # dict-style access, as the API allows either
        return getattr(self, key)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], np.float64)

    @property
    def R_base_link(self) -> np.ndarray:
        """Rotation camera_link -> base_link: R = Ry(pitch) Rx(roll)."""
        return rot_y(self.cam_pitch) @ rot_x(self.cam_roll)

    @property
    def t_base_link(self) -> np.ndarray:
        return np.array([self.cam_x, self.cam_y, self.cam_z], np.float64)

    def project_base(self, pts: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of points (N, 3) in base_link, and a mask of points in front."""
        pts = np.atleast_2d(np.asarray(pts, np.float64))
        pc = (pts - self.t_base_link) @ self.R_base_link  # R^T (p - t), row vectors
        po = pc @ A_OPT_FROM_LINK.T
        z = po[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.fx * po[:, 0] / z + self.cx, self.fy * po[:, 1] / z + self.cy], axis=1)
        return uv, z > 1e-9

    def floor_homography(self) -> np.ndarray:
        """H_img_from_floor: [u v 1]^T ~ H [x y 1]^T for floor points in base_link."""
        M = A_OPT_FROM_LINK @ self.R_base_link.T
        t = self.t_base_link
        B = np.column_stack([M[:, 0], M[:, 1], -M @ t])
        return self.K @ B

    def rays_base(self) -> np.ndarray:
        """(H, W, 3) unit ray directions in base_link for every pixel centre."""
        u = np.arange(self.width, dtype=np.float64)
        v = np.arange(self.height, dtype=np.float64)
        U, V = np.meshgrid(u, v)
        X = (U - self.cx) / self.fx
        Y = (V - self.cy) / self.fy
        pc = np.stack([np.ones_like(X), -X, -Y], axis=-1)  # camera_link
        d = pc @ self.R_base_link.T
        return d / np.linalg.norm(d, axis=-1, keepdims=True)


class Renderer:
    """Renders BGR frames of a world for robot poses (x, y, yaw) in ``map``."""

    def __init__(self, world: World, cam: CameraParams, lighting: LightingParams, glare: GlareParams,
                 water: WaterParams, rng: np.random.Generator):
        self.world = world
        self.p = cam
        self.model = CameraModel.from_params(cam)
        self.rng = rng
        H, W = self.model.height, self.model.width
        self.N = H * W
        d = self.model.rays_base().reshape(-1, 3)
        nh = np.hypot(d[:, 0], d[:, 1])
        nh = np.maximum(nh, 1e-9)
        self.hx = (d[:, 0] / nh).astype(np.float32)
        self.hy = (d[:, 1] / nh).astype(np.float32)
        self.slope = (d[:, 2] / nh).astype(np.float32)
        cz = self.model.cam_z
        with np.errstate(divide="ignore"):
            self.s_floor = np.where(self.slope < -1e-7, cz / -self.slope.astype(np.float64), np.inf).astype(np.float32)
        alpha = np.arctan2(d[:, 1], d[:, 0])
        self.amin, self.amax = float(alpha.min()), float(alpha.max())
        K = int(cam.horizontal_samples)
        self.angles = np.linspace(self.amin, self.amax, K)
        self.aidx = np.round((alpha - self.amin) / max(self.amax - self.amin, 1e-12) * (K - 1)).astype(np.int32)
        self.rising = np.flatnonzero(self.slope >= -1e-7)
        self.fresnel = None
        cos_i = (-self.slope / np.sqrt(1.0 + self.slope.astype(np.float64) ** 2))
        self.fresnel = (0.02 + 0.98 * (1.0 - np.clip(cos_i, 0, 1)) ** 5).astype(np.float32)
        self.fp_scale = ((1.0 + self.slope.astype(np.float64) ** 2) / self.model.fx).astype(np.float32)
        # vignetting (cos^4-like, normalised to 1 in the centre)
        r2 = ((np.arange(W) - self.model.cx)[None, :] ** 2 + (np.arange(H) - self.model.cy)[:, None] ** 2)
        r2 /= float(self.model.cx ** 2 + self.model.cy ** 2)
        self.vignette = (1.0 - cam.vignetting * r2).astype(np.float32)[:, :, None]
        # static appearance
        self.faces = world.faces
        self.walls = world.faces.subset(np.flatnonzero(world.faces.kind == 2))
        self.wall_ids = np.flatnonzero(world.faces.kind == 2)
        sl = ap.static_light(world)
        self.sl = sl
        floor_irr, face_irr = ap.combine_irradiance(world, sl, lighting, glare)
        self.floor_alb = ap.cached(world, "floor_albedo", ap.floor_albedo)
        self.floor_rad_img = (self.floor_alb * floor_irr).astype(np.float32)
        self.floor_ny, self.floor_nx = self.floor_rad_img.shape[:2]
        self.floor_rad = self.floor_rad_img.reshape(-1, 3)
        self.floor_inv_res = 1.0 / world.floor.texture_res
        self.face_irr = face_irr.reshape(-1, 3)
        self.face_total = face_irr.shape[1]
        self.face_nz = face_irr.shape[0]
        tex = ap.cached(world, "texture_atlas", ap.build_texture_atlas)
        self.tex = tex.data.reshape(-1, 3)
        self.tex_nz = tex.data.shape[1]
        self.tex_ncols = tex.data.shape[2]
        self.tex_col_off = tex.col_off
        self.tex_period = tex.period_cols
        self.ceiling = ap.ceiling_radiance(world, lighting)
        self.ceil_ny, self.ceil_nx = self.ceiling.shape[:2]
        self.ceiling_flat = self.ceiling.reshape(-1, 3)
        self.water = water
        if water.enabled:
            self.water_fine = world.water_mask(world.floor.texture_res, water.zones).ravel()
            self.any_water = bool(self.water_fine.any())
        else:
            self.water_fine = None
            self.any_water = False
        # per-face lookup tables (float32 / int64 for the gathers)
        F = self.faces
        self.f_axis = F.axis.astype(np.int8)
        self.f_c = F.c.astype(np.float32)
        self.f_a0 = F.a0.astype(np.float32)
        self.f_h = F.height.astype(np.float32)
        self.f_kind = F.kind.astype(np.int64)
        self.f_uoff = np.where(F.row >= 0, 7.31 * F.row, 0.0).astype(np.float32)
        self.f_off = sl.face_off
        self.f_ncol = sl.face_ncol
        # sensor noise bank (deterministic by seed): a long white-noise vector sliced at random offsets
        self._noise_pad = 1 << 16
        self._noise = rng.standard_normal(self.N * 3 + self._noise_pad, dtype=np.float32)
        self.gain: Optional[float] = None
        self.last_stats = {}
        # Compiled kernel (bit-identical to radiance_numpy); CN_SIM_RENDER=numpy forces numpy.
        self.use_kernel = os.environ.get("CN_SIM_RENDER", "kernel") != "numpy"
        self.kernel_consts = None

    # ------------------------------------------------------------------ geometry per frame
    def _origin(self, pose):
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        m = self.model
        return x + c * m.cam_x - s * m.cam_y, y + s * m.cam_x + c * m.cam_y, c, s

    def _exact_s(self, f, dx, dy, ox, oy):
        ax = self.f_axis[f]
        c = self.f_c[f]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(ax == 0, (c - np.float32(ox)) / dx, (c - np.float32(oy)) / dy)
        return s

    def _shade_faces(self, sel, f, s, z, dx, dy, ox, oy):
        ax = self.f_axis[f]
        x = np.float32(ox) + s * dx
        y = np.float32(oy) + s * dy
        u = np.where(ax == 1, x, y)
        col = self.f_off[f] + np.clip(((u - self.f_a0[f]) * (1.0 / ap.FACE_RES) + 0.5).astype(np.int64), 0,
                                      self.f_ncol[f] - 1)
        row = np.clip((z * (1.0 / ap.FACE_RES) + 0.5).astype(np.int64), 0, self.face_nz - 1)
        irr = self.face_irr[row * self.face_total + col]
        kind = self.f_kind[f]
        tu = ((u + self.f_uoff[f]) * (1.0 / ap.TEX_RES)).astype(np.int64) % self.tex_period[kind] + self.tex_col_off[kind]
        tz = np.clip((z * (1.0 / ap.TEX_RES)).astype(np.int64), 0, self.tex_nz - 1)
        hn = np.abs(np.where(ax == 0, dx, dy))
        fp = s * self.fp_scale[sel] / np.maximum(hn, 0.02)
        lvl = np.searchsorted(np.asarray(ap.LEVEL_MAX_FOOTPRINT, np.float32), fp).astype(np.int64)
        alb = self.tex[(lvl * self.tex_nz + tz) * self.tex_ncols + tu]
        return alb * irr * np.float32(1.0 / 255.0)

    def _shade_ceiling(self, x, y):
        ix = np.clip((x * (1.0 / ap.CEIL_RES)).astype(np.int64), 0, self.ceil_nx - 1)
        iy = np.clip((y * (1.0 / ap.CEIL_RES)).astype(np.int64), 0, self.ceil_ny - 1)
        return self.ceiling_flat[iy * self.ceil_nx + ix]

    def _shade_rising(self, sel, z0, k, rg, fg, wall_fan, dx, dy, ox, oy):
        """Rays z(s) = z0 + k s (k > 0) that reached the horizontal distance rg of face fg."""
        out = np.empty((sel.size, 3), np.float32)
        zf = z0 + k * rg
        onface = zf <= self.f_h[fg]
        i = np.flatnonzero(onface)
        if i.size:
            s = self._exact_s(fg[i], dx[i], dy[i], ox, oy)
            out[i] = self._shade_faces(sel[i], fg[i], s, z0 + k[i] * s, dx[i], dy[i], ox, oy)
        j = np.flatnonzero(~onface)
        if j.size:
            rw_all, fw_all = wall_fan()
            a = self.aidx[sel[j]]
            rw, fw = rw_all[a], fw_all[a]
            sc = (self.world.ceiling_height - z0) / k[j]
            ceil = sc < rw
            jc = np.flatnonzero(ceil)
            if jc.size:
                out[j[jc]] = self._shade_ceiling(np.float32(ox) + sc[jc] * dx[j[jc]], np.float32(oy) + sc[jc] * dy[j[jc]])
            jw = np.flatnonzero(~ceil)
            if jw.size:
                jj = j[jw]
                s = self._exact_s(fw[jw], dx[jj], dy[jj], ox, oy)
                out[jj] = self._shade_faces(sel[jj], fw[jw], s, z0 + k[jj] * s, dx[jj], dy[jj], ox, oy)
        return out

    def radiance(self, pose) -> np.ndarray:
        """Linear scene radiance (H, W, 3) float32 for a robot pose (x, y, yaw) in map.

        Compiled per-pixel kernel (render_kernel.py, numba) when available and
        ``use_kernel`` is set, else the numpy reference; the two are bit-identical."""
        if not (self.use_kernel and _rk.available()):
            return self.radiance_numpy(pose)
        ox, oy, c, s = self._origin(pose)
        yaw = float(pose[2])
        r_fan, f_fan = cast_2d(self.faces, ox, oy, self.angles + yaw)
        rw, fw = cast_2d(self.walls, ox, oy, self.angles + yaw)
        out = _rk.radiance(self, ox, oy, c, s, r_fan.astype(np.float32), f_fan.astype(np.int64),
                           rw.astype(np.float32), self.wall_ids[np.maximum(fw, 0)].astype(np.int64))
        return out.reshape(self.model.height, self.model.width, 3)

    def radiance_numpy(self, pose) -> np.ndarray:
        """The numpy reference of :meth:`radiance` (whole pixel sets per branch)."""
        ox, oy, c, s = self._origin(pose)
        yaw = float(pose[2])
        r_fan, f_fan = cast_2d(self.faces, ox, oy, self.angles + yaw)
        r_fan = r_fan.astype(np.float32)
        cache = {}

        def wall_fan():
            if "w" not in cache:
                r, f = cast_2d(self.walls, ox, oy, self.angles + yaw)
                cache["w"] = (r.astype(np.float32), self.wall_ids[np.maximum(f, 0)])
            return cache["w"]

        cf, sf_ = np.float32(c), np.float32(s)
        rg = r_fan[self.aidx]
        out = np.empty((self.N, 3), np.float32)
        floor = self.s_floor < rg
        # --- floor
        fi = np.flatnonzero(floor)
        hx, hy = self.hx[fi], self.hy[fi]
        dx = cf * hx - sf_ * hy
        dy = sf_ * hx + cf * hy
        sfl = self.s_floor[fi]
        x = np.float32(ox) + sfl * dx
        y = np.float32(oy) + sfl * dy
        ix = np.clip((x * self.floor_inv_res).astype(np.int64), 0, self.floor_nx - 1)
        iy = np.clip((y * self.floor_inv_res).astype(np.int64), 0, self.floor_ny - 1)
        flat = iy * self.floor_nx + ix
        frad = self.floor_rad[flat]
        if self.any_water:
            wet = np.flatnonzero(self.water_fine[flat])
            if wet.size:
                sel = fi[wet]
                k = -self.slope[sel]
                refl = self._shade_rising(sel, -self.model.cam_z, k, rg[sel], f_fan[self.aidx[sel]], wall_fan,
                                          dx[wet], dy[wet], ox, oy)
                R = np.clip(self.fresnel[sel] * self.water.reflectance_scale, 0, 1)[:, None]
                frad[wet] = (1.0 - R) * frad[wet] * self.water.wet_albedo_scale + R * refl
        out[fi] = frad
        # --- vertical faces hit by descending rays, and rising rays
        oi = np.flatnonzero(~floor)
        hx, hy = self.hx[oi], self.hy[oi]
        dx = cf * hx - sf_ * hy
        dy = sf_ * hx + cf * hy
        fg = f_fan[self.aidx[oi]]
        desc = self.slope[oi] < -1e-7
        di = np.flatnonzero(desc)
        if di.size:
            sel = oi[di]
            sx = self._exact_s(fg[di], dx[di], dy[di], ox, oy)
            z = np.float32(self.model.cam_z) + self.slope[sel] * sx
            out[sel] = self._shade_faces(sel, fg[di], sx, z, dx[di], dy[di], ox, oy)
        ri = np.flatnonzero(~desc)
        if ri.size:
            sel = oi[ri]
            out[sel] = self._shade_rising(sel, self.model.cam_z, self.slope[sel], rg[sel], fg[ri], wall_fan,
                                          dx[ri], dy[ri], ox, oy)
        return out.reshape(self.model.height, self.model.width, 3)

    # ------------------------------------------------------------------ sensor model
    def expose(self, lin: np.ndarray, dt: float) -> np.ndarray:
        """Vignetting, auto exposure (with lag), bloom, noise, 8-bit quantisation."""
        p = self.p
        H, W = lin.shape[:2]
        img = lin * self.vignette
        if self.gain is None:  # first frame: converged exposure
            m = float(img[::4, ::4].mean())
            self.gain = float(np.clip(p.ae_target / max(m, 1e-6), p.ae_min_gain, p.ae_max_gain))
        img *= np.float32(self.gain)
        bloom = None
        if p.bloom_strength > 0:
            small = cv2.resize(img, (W // 4, H // 4), interpolation=cv2.INTER_AREA)
            excess = np.maximum(small - np.float32(p.bloom_threshold), 0)
            if float(excess.max()) > 0:
                b = cv2.GaussianBlur(excess, (0, 0), max(p.bloom_sigma / 4.0, 0.5))
                bloom = cv2.resize(b, (W, H), interpolation=cv2.INTER_LINEAR)
        n = None
        if p.noise_std > 0 or p.shot_noise > 0:
            off = int(self.rng.integers(0, self._noise_pad))
            n = self._noise[off:off + H * W * 3].reshape(H, W, 3)
        if self.use_kernel and _rk.available():
            out = _rk.expose_finish(img, bloom, p.bloom_strength, n, p.noise_std, p.shot_noise)
        else:
            out = self._expose_finish_numpy(img, bloom, n)
        # AE metering on the delivered frame; takes effect from the next frame on
        meas = float(out[::4, ::4].mean())
        desired = self.gain * p.ae_target / max(meas, 1.0)
        a = 1.0 if p.ae_tau <= 0 else 1.0 - math.exp(-max(dt, 0.0) / p.ae_tau)
        g = math.exp(math.log(self.gain) + a * (math.log(desired) - math.log(self.gain)))
        self.gain = float(np.clip(g, p.ae_min_gain, p.ae_max_gain))
        self.last_stats = {"mean": meas, "gain": self.gain}
        return out

    def _expose_finish_numpy(self, img, bloom, n):
        """The numpy reference of render_kernel.expose_finish (modifies img)."""
        p = self.p
        if bloom is not None:
            img += np.float32(p.bloom_strength) * bloom
        if n is not None:
            if p.shot_noise > 0:
                sd = np.sqrt(np.float32(p.noise_std ** 2) + np.float32(p.shot_noise) * np.clip(img, 0, 255))
                img += sd * n
            else:
                img += np.float32(p.noise_std) * n
        img += 0.5
        np.clip(img, 0, 255, out=img)
        return img.astype(np.uint8)

    def render(self, pose, dt: Optional[float] = None) -> np.ndarray:
        if dt is None:
            dt = 1.0 / self.p.rate
        return self.expose(self.radiance(pose), dt)
