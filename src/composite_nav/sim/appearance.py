"""Static appearance of a house: albedo textures and precomputed irradiance.

Everything here depends only on the world (and, for sunlight, on the scenario's
glare parameters), never on the robot pose, so it is computed once per Simulator
(and cached per process): the per-frame renderer only looks things up.

Light model (linear radiance, arbitrary units; 1.0 = irradiance right under a lamp):
  radiance = albedo * (ambient + lamps + sun)          diffuse (Lambert) surfaces
  lamps:  sum_i I * cos(theta_surface) * cos(theta_lamp)^0 / r^2 * T^k,  with k the number
          of cage rows the segment surface->lamp crosses and T = LAMP_CAGE_TRANSMITTANCE
  sun:    glare.intensity * max(0, n.s) * window(p) * cage_transmittance^k * dapple(p)
          window(p) = 1 if the ray p + t s meets the window wall inside a window pane.
Emitters: lamp tubes are drawn on the ceiling plane above their position; window
panes on the wall are drawn with glare.sky_radiance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Tuple

import cv2
import numpy as np

from .params import GlareParams, LightingParams
from .world import KIND_CAGE, KIND_CAGE_END, KIND_WALL, World

LAMP_CAGE_TRANSMITTANCE = 0.3  # lamp light through one cage row (open wire cages, birds)
FACE_RES = 0.05  # m, irradiance atlas resolution (u and z)
TEX_RES = 0.005  # m per texel of the vertical-surface albedo textures
CEIL_RES = 0.05
N_LEVELS = 4  # texture pre-filter levels (anti-aliasing by distance)
LEVEL_SIGMA = (0.0, 2.0, 5.0, 14.0)  # texels
LEVEL_MAX_FOOTPRINT = (0.008, 0.025, 0.07)  # m per pixel on the surface, upper bounds of levels 0..2


def smooth_noise(rng: np.random.Generator, shape, sigma: float) -> np.ndarray:
    """Zero-mean, unit-std Gaussian random field with correlation length ~sigma cells."""
    n = rng.standard_normal(shape).astype(np.float32)
    if sigma > 0:
        n = cv2.GaussianBlur(n, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    s = float(n.std())
    return n / s if s > 0 else n


# ----------------------------------------------------------------------------- geometry helpers

def _boxes(world: World) -> np.ndarray:
    return np.array([[r.x_min, r.y_min, 0.0, r.x_max, r.y_max, r.height] for r in world.rows], np.float64)


def _count_crossings(p: np.ndarray, q: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Number of boxes the open segments p->q cross. p, q: (N, 3)."""
    k = np.zeros(p.shape[0], np.int32)
    if p.shape[0] == 0:
        return k
    P = [np.ascontiguousarray(p[:, i]) for i in range(3)]
    with np.errstate(divide="ignore", invalid="ignore"):
        D = [q[:, i] - P[i] for i in range(3)]
        INV = [1.0 / np.where(np.abs(d) < 1e-12, 1e-12, d) for d in D]
        lo = [np.minimum(P[i], q[:, i]) for i in range(3)]
        hi = [np.maximum(P[i], q[:, i]) for i in range(3)]
        for b in boxes:
            # segments whose bounding box misses the box cannot cross it
            cand = np.flatnonzero((hi[0] > b[0]) & (lo[0] < b[3]) & (hi[1] > b[1]) & (lo[1] < b[4]) & (lo[2] < b[5]))
            if cand.size == 0:
                continue
            tmin = np.full(cand.size, -np.inf)
            tmax = np.full(cand.size, np.inf)
            for i in range(3):
                t1 = (b[i] - P[i][cand]) * INV[i][cand]
                t2 = (b[i + 3] - P[i][cand]) * INV[i][cand]
                tmin = np.maximum(tmin, np.minimum(t1, t2))
                tmax = np.minimum(tmax, np.maximum(t1, t2))
            k[cand] += ((tmax > np.maximum(tmin, 1e-6)) & (tmin < 1.0 - 1e-6)).astype(np.int32)
    return k


LAMP_CUTOFF = 14.0  # m, lamps farther away (horizontally) contribute < 1 % and are skipped


def lamp_irradiance(world: World, pts: np.ndarray, normals: np.ndarray, chunk: int = 200000) -> np.ndarray:
    """Unit-intensity lamp irradiance at points with normals (N, 3)."""
    boxes = _boxes(world)
    out = np.zeros(pts.shape[0])
    if not world.lamps:
        return out
    lamps = np.array([[l.x, l.y, l.z] for l in world.lamps])
    # normalisation: 1.0 right under a lamp, on the floor
    h0 = float(np.median(lamps[:, 2]))
    for s in range(0, pts.shape[0], chunk):
        p = pts[s:s + chunk]
        n = normals[s:s + chunk]
        acc = np.zeros(p.shape[0])
        for L in lamps:
            v = L[None, :] - p
            r2 = np.maximum((v * v).sum(axis=1), 0.04)
            cos_s = np.maximum((v * n).sum(axis=1), 0.0) / np.sqrt(r2)
            near = (cos_s > 0) & (np.abs(v[:, 0]) < LAMP_CUTOFF)
            if not near.any():
                continue
            k = np.zeros(p.shape[0], np.int32)
            k[near] = _count_crossings(p[near] + 0.01 * n[near], np.broadcast_to(L, (int(near.sum()), 3)), boxes)
            acc += cos_s / r2 * (LAMP_CAGE_TRANSMITTANCE ** k)
        out[s:s + chunk] = acc * h0 * h0
    return out


def sun_visibility(world: World, pts: np.ndarray, normals: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(lambert*window factor, number of cage rows crossed) for sunlight at the points."""
    s = world.sun_dir
    lam = np.maximum(normals @ s, 0.0)
    if not world.windows or s[2] <= 0:
        return np.zeros(pts.shape[0]), np.zeros(pts.shape[0], np.int32)
    wall_y = 0.0 if world.windows[0].wall == "south" else world.width
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wall_y - pts[:, 1]) / s[1]
    hit = pts + t[:, None] * s[None, :]
    inwin = np.zeros(pts.shape[0], bool)
    for w in world.windows:
        inwin |= (hit[:, 0] >= w.x_min) & (hit[:, 0] <= w.x_max) & (hit[:, 2] >= w.z_min) & (hit[:, 2] <= w.z_max)
    inwin &= (t > 0) & (lam > 0)
    k = np.zeros(pts.shape[0], np.int32)
    if inwin.any():
        p = pts[inwin] + 0.01 * normals[inwin]
        k[inwin] = _count_crossings(p, hit[inwin], _boxes(world))
    return lam * inwin, k


# ----------------------------------------------------------------------------- textures

def floor_albedo(world: World) -> np.ndarray:
    """(ny, nx, 3) float32 BGR albedo of the concrete floor at world.floor.texture_res."""
    f = world.floor
    res = f.texture_res
    nx = int(math.ceil(world.length / res))
    ny = int(math.ceil(world.width / res))
    rng = np.random.default_rng(f.texture_seed)
    base = 1.0 + f.mottle * (0.7 * smooth_noise(rng, (ny, nx), 0.6 / res) + 0.3 * smooth_noise(rng, (ny, nx), 0.12 / res))
    base += f.grain * smooth_noise(rng, (ny, nx), 2.5)
    # dark stains and worn tracks
    stains = np.zeros((ny, nx), np.float32)
    n_st = int(f.stains * world.length * world.width / 100.0)
    for _ in range(n_st):
        cx, cy = rng.uniform(0, nx), rng.uniform(0, ny)
        ax, ay = rng.uniform(0.05, 0.35) / res, rng.uniform(0.05, 0.25) / res
        cv2.ellipse(stains, (int(cx), int(cy)), (int(ax), int(ay)), float(rng.uniform(0, 180)), 0, 360,
                    float(rng.uniform(0.1, 0.35)), -1)
    stains = cv2.GaussianBlur(stains, (0, 0), 0.04 / res)
    # expansion joints every 6 m across the house
    joints = np.ones((ny, nx), np.float32)
    for xj in np.arange(6.0, world.length, 6.0):
        j = int(xj / res)
        joints[:, max(0, j - 1):j + 1] = 0.75
    a = (f.albedo * base * (1.0 - stains) * joints).astype(np.float32)
    a = np.clip(a, 0.02, 0.95)
    col = np.asarray(f.color_bgr, np.float32)
    return a[:, :, None] * col[None, None, :]


def _prefilter(tex: np.ndarray) -> np.ndarray:
    """Gaussian pre-filter levels, periodic along u (axis 1)."""
    levels = []
    for sig in LEVEL_SIGMA:
        if sig <= 0:
            levels.append(tex)
            continue
        pad = int(3 * sig) + 1
        p = np.pad(tex, ((0, 0), (pad, pad), (0, 0)), mode="wrap")
        levels.append(cv2.GaussianBlur(p, (0, 0), sig, borderType=cv2.BORDER_REFLECT)[:, pad:-pad])
    return np.stack(levels, axis=0)


def cage_texture(world: World, period: float = 3.0) -> np.ndarray:
    """(nz, nu, 3) float32 albedo of a wire-mesh cage row front, u periodic with ``period``."""
    c = world.cage
    rng = np.random.default_rng(c.texture_seed)
    h = max(r.height for r in world.rows) if world.rows else 2.0
    nz = int(math.ceil(h / TEX_RES)) + 1
    nu = int(round(period / TEX_RES))
    z = (np.arange(nz) + 0.5) * TEX_RES
    u = (np.arange(nu) + 0.5) * TEX_RES
    tex = np.empty((nz, nu, 3), np.float32)
    interior = c.interior_albedo * (1.0 + 0.4 * smooth_noise(rng, (nz, nu), 6))
    tex[:] = np.clip(interior, 0.01, 1)[:, :, None] * np.array([1.0, 1.0, 1.05], np.float32)
    top = c.base_height + c.tiers * c.tier_height
    # hens behind the mesh (mostly white, some brown), heads above the troughs
    for k in range(c.tiers):
        z0 = c.base_height + k * c.tier_height + c.trough_height
        n_birds = int(c.bird_density * period / 0.1)
        for _ in range(n_birds):
            cu = rng.uniform(0, nu)
            cz = (z0 + rng.uniform(0.05, 0.3)) / TEX_RES
            au, az = rng.uniform(0.04, 0.09) / TEX_RES, rng.uniform(0.03, 0.07) / TEX_RES
            if rng.uniform() < 0.7:
                col = np.array([0.55, 0.58, 0.62]) * rng.uniform(0.55, 1.0)  # white hen (BGR)
            else:
                col = np.array([0.10, 0.18, 0.30]) * rng.uniform(0.6, 1.0)  # brown hen
            for shift in (-nu, 0, nu):  # keep the texture periodic
                cv2.ellipse(tex, (int(cu + shift), int(cz)), (int(au), int(az)), float(rng.uniform(-40, 40)), 0,
                            360, tuple(float(v) for v in col), -1)
            if rng.uniform() < 0.25:  # a head poking out over the trough (red comb)
                hz = (z0 + rng.uniform(0.0, 0.04)) / TEX_RES
                hu = cu + rng.uniform(-0.5, 0.5) * au
                for shift in (-nu, 0, nu):
                    cv2.circle(tex, (int(hu + shift), int(hz)), int(0.018 / TEX_RES), (0.10, 0.10, 0.42), -1)
    tex = cv2.GaussianBlur(tex, (0, 0), 1.0)
    shade = 1.0 - 0.35 * np.clip((z[:, None] - 0.0) / max(h, 1e-3), 0, 1)  # interior darker higher up
    tex *= shade[:, :, None]
    # wire mesh: vertical wires every wire_spacing, horizontal every 2x
    ws = max(1, int(round(c.wire_spacing / TEX_RES)))
    vw = (np.arange(nu) % ws) == 0
    hw = (np.arange(nz) % (2 * ws)) == 0
    mesh = vw[None, :] | hw[:, None]
    in_mesh_zone = (z >= c.base_height) & (z < top)
    m = mesh & in_mesh_zone[:, None]
    tex[m] = c.mesh_albedo * np.array([1.0, 1.0, 0.98], np.float32)
    # troughs (galvanised, bright top lip, dark shadow below)
    for k in range(c.tiers):
        z0 = c.base_height + k * c.tier_height
        i0, i1 = int(z0 / TEX_RES), int((z0 + c.trough_height) / TEX_RES)
        tr = c.trough_albedo * (1.0 + 0.08 * smooth_noise(rng, (max(1, i1 - i0), nu), 8))
        tex[i0:i1] = tr[:, :, None] * np.array([1.02, 1.0, 0.96], np.float32)
        tex[max(0, i1 - 2):i1] *= 1.25  # rolled lip catches the light
        tex[i0:i0 + 2] *= 0.5
    # vertical posts
    pw = int(0.04 / TEX_RES)
    ps = int(round(c.post_spacing / TEX_RES))
    for j in range(0, nu, max(ps, 1)):
        tex[:, j:j + pw] = 0.36
    # base strip (manure belt / plinth) and top frame
    ib = int(c.base_height / TEX_RES)
    base = c.base_albedo * (1.0 + 0.5 * smooth_noise(rng, (ib, nu), 3))
    tex[:ib] = np.clip(base, 0.01, 1)[:, :, None]
    it = int(top / TEX_RES)
    tex[it:] = 0.18
    return np.clip(tex, 0.0, 1.0)


def end_texture(world: World, nz: int, period: float = 1.5) -> np.ndarray:
    rng = np.random.default_rng(world.cage.texture_seed + 1)
    nu = int(round(period / TEX_RES))
    a = 0.36 * (1.0 + 0.05 * smooth_noise(rng, (nz, nu), 20))
    a[:, :3] *= 0.6  # panel seam
    tex = np.repeat(a[:, :, None], 3, axis=2).astype(np.float32)
    tex[: int(world.cage.base_height / TEX_RES)] = world.cage.base_albedo
    return tex


def wall_texture(world: World, nz: int, period: float = 3.0) -> np.ndarray:
    rng = np.random.default_rng(world.floor.texture_seed + 2)
    nu = int(round(period / TEX_RES))
    a = 0.62 * (1.0 + 0.06 * smooth_noise(rng, (nz, nu), 30) + 0.02 * smooth_noise(rng, (nz, nu), 1))
    tex = (a[:, :, None] * np.array([0.95, 1.0, 1.02], np.float32)).astype(np.float32)
    tex[: int(0.4 / TEX_RES)] *= 0.6  # dirty plinth
    return tex


@dataclass
class TextureAtlas:
    """All vertical-surface albedo textures side by side, N_LEVELS pre-filter levels, uint8."""

    data: np.ndarray  # (N_LEVELS, nz, ncols, 3) uint8 (albedo * 255)
    col_off: np.ndarray  # per face kind
    period_cols: np.ndarray  # per face kind


def build_texture_atlas(world: World) -> TextureAtlas:
    cage = cage_texture(world)
    nz = int(math.ceil(world.ceiling_height / TEX_RES)) + 1
    cage_full = np.full((nz, cage.shape[1], 3), 0.18, np.float32)
    cage_full[: cage.shape[0]] = cage
    texs = [None, None, None]
    texs[KIND_CAGE] = cage_full
    texs[KIND_CAGE_END] = end_texture(world, nz)
    texs[KIND_WALL] = wall_texture(world, nz)
    off = np.cumsum([0] + [t.shape[1] for t in texs[:-1]])
    lv = np.concatenate([_prefilter(t) for t in texs], axis=2)
    return TextureAtlas(np.clip(lv * 255.0 + 0.5, 0, 255).astype(np.uint8), off.astype(np.int64),
                        np.array([t.shape[1] for t in texs], np.int64))


# ----------------------------------------------------------------------------- irradiance maps

@dataclass
class StaticLight:
    """Precomputed light maps of a world. Floor maps (ny, nx) on the floor texture grid;
    face atlas (nz, ncols) with per-face column offsets; unit lamp intensity / unit sun."""

    floor_lamp: np.ndarray
    floor_sun_lit: np.ndarray  # lambert*window factor
    floor_sun_k: np.ndarray  # rows crossed
    face_lamp: np.ndarray
    face_sun_lit: np.ndarray
    face_sun_k: np.ndarray
    face_off: np.ndarray  # per face: first column
    face_ncol: np.ndarray
    face_nz: int
    window_mask: np.ndarray  # face atlas cells that are window panes (emitters)


_LIGHT_CACHE: Dict[str, StaticLight] = {}


def _world_key(world: World) -> str:
    """Content hash of everything the static appearance depends on."""
    import hashlib

    parts = [world.length, world.width, world.ceiling_height, world.rows, world.windows, world.lamps,
             world.cage, world.floor, np.round(world.sun_dir, 9).tolist(),
             [(z.name, z.polygon.tolist()) for z in world.water_zones]]
    return hashlib.sha1(repr(parts).encode()).hexdigest()



_CACHE: Dict[str, object] = {}


def cached(world: World, what: str, fn):
    """Per-process cache of static world data (read-only arrays; callers must not modify them)."""
    key = _world_key(world) + "|" + what
    if key not in _CACHE:
        _CACHE[key] = fn(world)
    return _CACHE[key]


def static_light(world: World) -> StaticLight:
    key = _world_key(world)
    if key in _LIGHT_CACHE:
        return _LIGHT_CACHE[key]
    res = world.floor.texture_res
    nx = int(math.ceil(world.length / res))
    ny = int(math.ceil(world.width / res))
    # lamps: smooth, computed on a coarse grid and interpolated
    cres = 0.1
    cnx, cny = int(math.ceil(world.length / cres)) + 1, int(math.ceil(world.width / cres)) + 1
    gx, gy = np.meshgrid(np.arange(cnx) * cres, np.arange(cny) * cres)
    pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    nrm = np.tile([0.0, 0.0, 1.0], (pts.shape[0], 1))
    coarse = lamp_irradiance(world, pts, nrm).reshape(cny, cnx).astype(np.float32)
    # resample the coarse grid (node at i*cres) to fine cell centres
    fx = ((np.arange(nx) + 0.5) * res / cres).astype(np.float32)
    fy = ((np.arange(ny) + 0.5) * res / cres).astype(np.float32)
    mx, my = np.meshgrid(fx, fy)
    floor_lamp = cv2.remap(coarse, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    # sun: sharp, computed at 2x the texture cell and upsampled
    sres = 2 * res
    snx, sny = int(math.ceil(world.length / sres)), int(math.ceil(world.width / sres))
    gx, gy = np.meshgrid((np.arange(snx) + 0.5) * sres, (np.arange(sny) + 0.5) * sres)
    pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    nrm = np.tile([0.0, 0.0, 1.0], (pts.shape[0], 1))
    lit, k = sun_visibility(world, pts, nrm)
    floor_sun_lit = cv2.resize(lit.reshape(sny, snx).astype(np.float32), (nx, ny), interpolation=cv2.INTER_LINEAR)
    floor_sun_k = cv2.resize(k.reshape(sny, snx).astype(np.uint8), (nx, ny), interpolation=cv2.INTER_NEAREST)

    # faces
    F = world.faces
    nz = int(math.ceil(world.ceiling_height / FACE_RES)) + 1
    ncol = np.array([int(math.ceil((F.a1[i] - F.a0[i]) / FACE_RES)) + 1 for i in range(len(F))], np.int64)
    off = np.concatenate([[0], np.cumsum(ncol)[:-1]]).astype(np.int64)
    total = int(ncol.sum())
    face_lamp = np.zeros((nz, total), np.float32)
    face_lit = np.zeros((nz, total), np.float32)
    face_k = np.zeros((nz, total), np.uint8)
    win = np.zeros((nz, total), bool)
    zc = np.arange(nz) * FACE_RES
    for i in range(len(F)):
        uc = F.a0[i] + np.arange(ncol[i]) * FACE_RES
        U, Z = np.meshgrid(uc, zc)
        P = np.zeros((U.size, 3))
        N = np.zeros((U.size, 3))
        ax = int(F.axis[i])
        P[:, ax] = F.c[i]
        P[:, 1 - ax] = U.ravel()
        P[:, 2] = Z.ravel()
        N[:, ax] = F.normal[i]
        below = Z.ravel() <= F.height[i]
        # lamps on a coarser sub-grid (every 4th column, every 2nd row), then interpolated
        sub_u = np.arange(0, ncol[i], 4)
        sub_z = np.arange(0, nz, 2)
        Us, Zs = np.meshgrid(uc[sub_u], zc[sub_z])
        Ps = np.zeros((Us.size, 3))
        Ps[:, ax] = F.c[i]
        Ps[:, 1 - ax] = Us.ravel()
        Ps[:, 2] = Zs.ravel()
        Ns = np.zeros_like(Ps)
        Ns[:, ax] = F.normal[i]
        ls = lamp_irradiance(world, Ps, Ns).reshape(len(sub_z), len(sub_u)).astype(np.float32)
        mu = (np.arange(ncol[i]) / 4.0).astype(np.float32)
        mz = (np.arange(nz) / 2.0).astype(np.float32)
        MU, MZ = np.meshgrid(mu, mz)
        face_lamp[:, off[i]:off[i] + ncol[i]] = cv2.remap(ls, MU, MZ, cv2.INTER_LINEAR,
                                                          borderMode=cv2.BORDER_REPLICATE)
        lit, k = sun_visibility(world, P, N)
        lit = np.where(below, lit, 0.0)
        face_lit[:, off[i]:off[i] + ncol[i]] = lit.reshape(nz, ncol[i])
        face_k[:, off[i]:off[i] + ncol[i]] = np.minimum(k, 255).reshape(nz, ncol[i])
        if int(F.kind[i]) == KIND_WALL and int(F.axis[i]) == 1 and world.windows:
            wall_y = 0.0 if world.windows[0].wall == "south" else world.width
            if abs(F.c[i] - wall_y) < 1e-9:
                m = np.zeros(U.shape, bool)
                for w in world.windows:
                    m |= (U >= w.x_min) & (U <= w.x_max) & (Z >= w.z_min) & (Z <= w.z_max)
                win[:, off[i]:off[i] + ncol[i]] = m
    sl = StaticLight(floor_lamp, floor_sun_lit, floor_sun_k, face_lamp, face_lit, face_k, off, ncol, nz, win)
    _LIGHT_CACHE[key] = sl
    return sl


def combine_irradiance(world: World, sl: StaticLight, lighting: LightingParams, glare: GlareParams,
                       dapple_seed: int = 5) -> Tuple[np.ndarray, np.ndarray]:
    """Scenario irradiance: (floor (ny, nx, 3), faces (nz, ncols, 3)) float32, BGR-tinted."""
    lamp_col = np.array([0.92, 1.0, 1.08], np.float32)  # warm-white lamps (BGR)
    sun_col = np.array([0.85, 1.0, 1.12], np.float32)  # sunlight a bit warmer still
    rng = np.random.default_rng(dapple_seed)
    res = world.floor.texture_res

    def sun_term(lit, k, shape_sigma):
        tr = np.power(np.float32(glare.cage_transmittance), k.astype(np.float32))
        s = lit * tr
        if glare.dapple > 0:
            d = 1.0 + glare.dapple * np.clip(smooth_noise(rng, lit.shape, shape_sigma), -2.5, 2.5) / 2.5
            s = s * np.where(k > 0, d, 1.0)  # only light that came through cages is dappled
        return s * glare.intensity

    fsun = sun_term(sl.floor_sun_lit, sl.floor_sun_k, 0.06 / res)
    if glare.penumbra > 0:
        fsun = cv2.GaussianBlur(fsun.astype(np.float32), (0, 0), max(0.5, glare.penumbra / res))
    floor = (lighting.ambient + lighting.lamp_intensity * sl.floor_lamp)[:, :, None] * lamp_col + \
        fsun.astype(np.float32)[:, :, None] * sun_col
    csun = sun_term(sl.face_sun_lit, sl.face_sun_k, 0.06 / FACE_RES)
    if glare.penumbra > 0:
        csun = cv2.GaussianBlur(csun.astype(np.float32), (0, 0), max(0.5, glare.penumbra / FACE_RES))
    faces = (lighting.ambient + lighting.lamp_intensity * sl.face_lamp)[:, :, None] * lamp_col + \
        csun.astype(np.float32)[:, :, None] * sun_col
    # window panes: emitters (albedo in the wall texture ~0.6, so divide it out roughly)
    faces[sl.window_mask] = glare.sky_radiance / 0.6 * np.array([1.05, 1.0, 0.95], np.float32)
    return floor.astype(np.float32), faces.astype(np.float32)


def ceiling_radiance(world: World, lighting: LightingParams) -> np.ndarray:
    """(ny, nx, 3) float32 radiance of the ceiling seen from below (lamp tubes as emitters)."""
    nx = int(math.ceil(world.length / CEIL_RES))
    ny = int(math.ceil(world.width / CEIL_RES))
    base = np.full((ny, nx), 0.5 * (lighting.ambient + 0.25 * lighting.lamp_intensity), np.float32)
    for xr in np.arange(0.0, world.length, 3.0):  # roof trusses
        j = int(xr / CEIL_RES)
        base[:, j:j + 2] *= 0.5
    img = np.repeat(base[:, :, None], 3, axis=2)
    for l in world.lamps:
        x0, x1 = int((l.x - 0.5 * l.length) / CEIL_RES), int((l.x + 0.5 * l.length) / CEIL_RES)
        y0, y1 = int((l.y - 0.06) / CEIL_RES), int((l.y + 0.06) / CEIL_RES) + 1
        img[max(0, y0):y1, max(0, x0):x1] = lighting.lamp_radiance * lighting.lamp_intensity * \
            np.array([0.92, 1.0, 1.08], np.float32)
    return img
