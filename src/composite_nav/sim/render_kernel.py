"""Compiled per-pixel shading for :class:`composite_nav.sim.camera.Renderer` (numba).

The numpy path of ``Renderer.radiance`` works on whole pixel sets per branch (floor,
puddle reflection, faces, ceiling) and spends most of a closed-loop run in temporary
arrays and gathers (cProfile: ~70 % of a run). This kernel walks the pixels once and
does, per pixel, the same float32 operations in the same order, so its frame is
bit-for-bit the numpy one (``test_render_kernel.py`` asserts equality over poses in
every scenario): the closed-loop figures do not depend on which path ran.

Rules that keep it bit-exact (numpy 1.24 semantics):
- every scalar that numpy combined with a float32 array as a Python float is passed in
  already rounded to float32 (numba would otherwise promote the expression to float64);
- float -> int64 conversion as numpy's on x86-64 (truncation; NaN / out of range give
  INT64_MIN), ``%`` as Python's floor modulo, ``searchsorted`` side='left' with NaN last;
- ``error_model='numpy'``: a division by zero gives inf / NaN as in numpy, no exception;
- no fastmath (no reassociation, no fused multiply-add contraction).

``available()`` is False when numba cannot be imported; the renderer then uses numpy.
"""

from __future__ import annotations

import numpy as np

try:  # optional: Debian python3-numba (README: dependencies)
    import numba as _nb
except Exception:  # pragma: no cover - exercised only where numba is missing
    _nb = None

INT64_MIN = np.iinfo(np.int64).min


def available() -> bool:
    return _nb is not None


if _nb is not None:
    _jit = _nb.njit(cache=True, error_model="numpy", nogil=True)

    @_jit
    def _f2i(v):
        # numpy's float32 -> int64 cast on x86-64 (cvttss2si): truncation, and the
        # "integer indefinite" value for NaN and out-of-range inputs.
        if v != v or v >= 9.2233720368547758e18 or v < -9.2233720368547758e18:
            return INT64_MIN
        return np.int64(v)

    @_jit
    def _clip(i, lo, hi):
        if i < lo:
            return lo
        if i > hi:
            return hi
        return i

    @_jit
    def _radiance(out, ox, oy, cf, sf, r_fan, f_fan, rw, fw,
                  hx, hy, slope, s_floor, aidx, fresnel, fp_scale, floor_rad, floor_nx, floor_ny, floor_inv,
                  water_fine, any_water, refl_scale, wet_albedo,
                  cam_z, neg_cam_z, cz_over_up, cz_over_down, desc_limit, one, zero,
                  f_axis, f_c, f_a0, f_h, f_kind, f_uoff, f_off, f_ncol,
                  face_irr, face_total, face_nz, tex, tex_nz, tex_ncols, tex_col_off, tex_period, levels,
                  inv_face, inv_tex, half, min_hn, inv255, ceiling, ceil_nx, ceil_ny, inv_ceil):
        # The helpers are closures: numba inlines them, so the per-pixel calls cost nothing
        # (as separate jitted functions taking the tables, the face pixels cost ~400 ns each).
        n_lvl = levels.shape[0]

        def exact_s(f, dx, dy):
            if f_axis[f] == 0:
                return (f_c[f] - ox) / dx
            return (f_c[f] - oy) / dy

        def face_index(i, f, s, z, dx, dy):
            """(face_irr row, texture row) of the hit at distance s, height z on face f."""
            ax = f_axis[f]
            u = ox + s * dx if ax == 1 else oy + s * dy
            col = f_off[f] + _clip(_f2i((u - f_a0[f]) * inv_face + half), 0, f_ncol[f] - 1)
            row = _clip(_f2i(z * inv_face + half), 0, face_nz - 1)
            kind = f_kind[f]
            per = tex_period[kind]
            tu = _f2i((u + f_uoff[f]) * inv_tex) % per
            if tu < 0:
                tu += per
            tu += tex_col_off[kind]
            tz = _clip(_f2i(z * inv_tex), 0, tex_nz - 1)
            hn = abs(dx) if ax == 0 else abs(dy)
            if hn != hn:
                m = hn
            elif hn > min_hn:
                m = hn
            else:
                m = min_hn
            fp = s * fp_scale[i] / m
            lvl = 0
            if fp != fp:
                lvl = n_lvl
            else:
                while lvl < n_lvl and levels[lvl] < fp:
                    lvl += 1
            return row * face_total + col, (lvl * tex_nz + tz) * tex_ncols + tu

        def rising(i, z0, cz_over, k, rg, fg, dx, dy):
            """Ray z(s) = z0 + k s (k > 0) that reached horizontal distance rg of face fg,
            cz_over = float32(ceiling_height - z0). Returns (is_face, face/irr row, tex/ceiling row)."""
            zf = z0 + k * rg
            if zf <= f_h[fg]:
                s = exact_s(fg, dx, dy)
                a, b = face_index(i, fg, s, z0 + k * s, dx, dy)
                return True, a, b
            a = aidx[i]
            sc = cz_over / k
            if sc < rw[a]:
                ix = _clip(_f2i((ox + sc * dx) * inv_ceil), 0, ceil_nx - 1)
                iy = _clip(_f2i((oy + sc * dy) * inv_ceil), 0, ceil_ny - 1)
                return False, 0, iy * ceil_nx + ix
            f = fw[a]
            s = exact_s(f, dx, dy)
            a, b = face_index(i, f, s, z0 + k * s, dx, dy)
            return True, a, b

        n = hx.shape[0]
        for i in range(n):
            rg = r_fan[aidx[i]]
            dx = cf * hx[i] - sf * hy[i]
            dy = sf * hx[i] + cf * hy[i]
            sfl = s_floor[i]
            if sfl < rg:  # floor
                ix = _clip(_f2i((ox + sfl * dx) * floor_inv), 0, floor_nx - 1)
                iy = _clip(_f2i((oy + sfl * dy) * floor_inv), 0, floor_ny - 1)
                flat = iy * floor_nx + ix
                if any_water and water_fine[flat]:
                    # the mirrored ray z(s) = -cam_z + |slope| s, same horizontal path
                    is_face, a, b = rising(i, neg_cam_z, cz_over_down, -slope[i], rg, f_fan[aidx[i]], dx, dy)
                    R = fresnel[i] * refl_scale
                    if R < zero:
                        R = zero
                    elif R > one:
                        R = one
                    for c in range(3):
                        if is_face:
                            refl = np.float32(tex[b, c]) * face_irr[a, c] * inv255
                        else:
                            refl = ceiling[b, c]
                        out[i, c] = (one - R) * floor_rad[flat, c] * wet_albedo + R * refl
                else:
                    for c in range(3):
                        out[i, c] = floor_rad[flat, c]
                continue
            fg = f_fan[aidx[i]]
            if slope[i] < desc_limit:
                s = exact_s(fg, dx, dy)
                a, b = face_index(i, fg, s, cam_z + slope[i] * s, dx, dy)
                is_face = True
            else:
                is_face, a, b = rising(i, cam_z, cz_over_up, slope[i], rg, fg, dx, dy)
            for c in range(3):
                if is_face:
                    out[i, c] = np.float32(tex[b, c]) * face_irr[a, c] * inv255
                else:
                    out[i, c] = ceiling[b, c]


    @_jit
    def _expose_finish(img, bloom, has_bloom, strength, noise, noise_mode, ns2, shot, ns, half, lo, hi, out):
        # Renderer.expose after the gain, element by element: bloom added, noise
        # (noise_mode 0 none, 1 additive, 2 with shot noise), +0.5, clip, truncation to uint8.
        n = img.shape[0]
        for j in range(n):
            v = img[j]
            if has_bloom:
                v = v + strength * bloom[j]
            if noise_mode == 2:
                c = v
                if c < lo:
                    c = lo
                elif c > hi:
                    c = hi
                v = v + np.sqrt(ns2 + shot * c) * noise[j]
            elif noise_mode == 1:
                v = v + ns * noise[j]
            v = v + half
            if v < lo:
                v = lo
            elif v > hi:
                v = hi
            out[j] = 0 if v != v else np.uint8(v)


def radiance(r, ox: float, oy: float, c: float, s: float, r_fan: np.ndarray, f_fan: np.ndarray,
             rw: np.ndarray, fw: np.ndarray) -> np.ndarray:
    """The (N, 3) float32 radiance of Renderer ``r`` for the camera origin (ox, oy) in map,
    heading (c, s) = (cos, sin) of the yaw, and the plan-view fans of all faces
    (r_fan float32, f_fan int64) and of the walls (rw float32, fw face ids int64)."""
    f32 = np.float32
    if r.kernel_consts is None:
        r.kernel_consts = _constants(r)
    out = np.empty((r.N, 3), np.float32)
    _radiance(out, f32(ox), f32(oy), f32(c), f32(s), r_fan, f_fan, rw, fw, *r.kernel_consts)
    return out


def _constants(r) -> tuple:
    """The kernel's per-renderer arguments after the per-frame ones, in its order: the
    renderer's tables (by reference) and its scalars pre-rounded to float32."""
    from . import appearance as ap
    f32 = np.float32
    cz, ch = r.model.cam_z, r.world.ceiling_height
    return (r.hx, r.hy, r.slope, r.s_floor, r.aidx, r.fresnel, r.fp_scale, r.floor_rad, np.int64(r.floor_nx),
            np.int64(r.floor_ny), f32(r.floor_inv_res), r.water_fine if r.any_water else np.zeros(1, np.bool_),
            bool(r.any_water), f32(r.water.reflectance_scale), f32(r.water.wet_albedo_scale), f32(cz), f32(-cz),
            f32(ch - cz), f32(ch - (-cz)), f32(-1e-7), f32(1.0), f32(0.0),
            r.f_axis, r.f_c, r.f_a0, r.f_h, r.f_kind, r.f_uoff, r.f_off, r.f_ncol,
            r.face_irr, np.int64(r.face_total), np.int64(r.face_nz), r.tex, np.int64(r.tex_nz), np.int64(r.tex_ncols),
            r.tex_col_off, r.tex_period, np.asarray(ap.LEVEL_MAX_FOOTPRINT, np.float32),
            f32(1.0 / ap.FACE_RES), f32(1.0 / ap.TEX_RES), f32(0.5), f32(0.02), f32(1.0 / 255.0),
            r.ceiling_flat, np.int64(r.ceil_nx), np.int64(r.ceil_ny), f32(1.0 / ap.CEIL_RES))


def expose_finish(img: np.ndarray, bloom, strength: float, noise, noise_std: float, shot_noise: float) -> np.ndarray:
    """uint8 frame from the gained float32 image ``img`` (H, W, 3): ``img + strength * bloom``
    (bloom None: none), plus ``sqrt(noise_std^2 + shot_noise * clip(img, 0, 255)) * noise``
    (shot_noise 0: ``noise_std * noise``; noise None: none), +0.5, clipped, truncated;
    the same float32 operations as the numpy path of Renderer.expose."""
    f32 = np.float32
    flat = img.reshape(-1)
    out = np.empty(flat.shape[0], np.uint8)
    mode = 0 if noise is None else (2 if shot_noise > 0 else 1)
    empty = np.zeros(1, np.float32)
    _expose_finish(flat, empty if bloom is None else np.ascontiguousarray(bloom, np.float32).reshape(-1),
                   bloom is not None, f32(strength), empty if noise is None else noise.reshape(-1), mode,
                   f32(noise_std ** 2), f32(shot_noise), f32(noise_std), f32(0.5), f32(0.0), f32(255.0), out)
    return out.reshape(img.shape)
