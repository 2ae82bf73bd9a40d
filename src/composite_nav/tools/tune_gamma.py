"""tune_gamma: sweep the vision pipeline's gamma / Canny / Hough settings over recorded images.

Runs the runtime C++ pipeline (composite_nav._core bindings) over an image folder,
video or bag topic for every combination of the given settings and reports per
setting: detection rate (valid results), yaw jitter (std of frame-to-frame yaw
differences between consecutive valid frames, rad), the reliability distribution
and the width-variance distribution.  The best setting maximises
``detection_rate * exp(-jitter / --jitter-scale)``.  For it, the reliability
bounds are suggested from the data: D_min / D_max = the --dmin-pct / --dmax-pct
percentiles of the width variance on frames with a detection.  Writes a flat
YAML of the best VisionParams (loadable by ``rosrun dynamic_reconfigure dynparam
load /node best.yaml``), a per-setting CSV, and a contact sheet PNG of overlays.
"""

import csv
import io
import itertools
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np
import yaml

from .camera import CameraInfo, FloorPose
from .common import AtomicOutputs, make_parser, progress, run_main, write_png
from .errors import DependencyError, InputError, UsageError
from .sources import open_source

PROG = "tune_gamma"
CAMERA_FIELDS = ("fx", "fy", "cx", "cy", "width", "height", "cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll")


def load_core():
    try:
        from composite_nav import _core
    except ImportError as exc:
        raise DependencyError(f"the C++ bindings composite_nav._core are not importable ({exc}); "
                              "build the package and put devel/lib/python3/dist-packages on PYTHONPATH") from None
    return _core


def param_names(params) -> List[str]:
    """The tunables of a parameter struct, in its table's order (include/composite_nav/params/*.def)."""
    return list(type(params).fields)


def _is_enum(v) -> bool:
    return hasattr(type(v), "__members__")   # pybind11 enums (NavLine, YawMode, ...)


def params_to_dict(params) -> Dict[str, object]:
    """Flat {name: bool | int | float}; enums become their integer value (as in Vision.cfg)."""
    out: Dict[str, object] = {}
    for n in param_names(params):
        v = getattr(params, n)
        if isinstance(v, bool):
            out[n] = bool(v)
        elif isinstance(v, int) or _is_enum(v):
            out[n] = int(v)
        else:
            out[n] = float(v)
    return out


def set_params(params, values: Dict[str, object]) -> None:
    names = set(param_names(params))
    for k, v in values.items():
        if k not in names:
            raise UsageError(f"unknown vision parameter {k!r}")
        cur = getattr(params, k)
        try:
            if isinstance(cur, bool):
                v = bool(v)
            elif _is_enum(cur):
                v = type(cur)(int(v))
            elif isinstance(cur, int):
                v = int(v)
            else:
                v = float(v)
            setattr(params, k, v)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"vision parameter {k}: bad value {v!r} ({exc})") from None


@dataclass
class SettingResult:
    setting: Dict[str, object]
    n: int
    valid: np.ndarray
    yaw: np.ndarray
    reliability: np.ndarray
    width_variance: np.ndarray
    reasons: Dict[str, int] = field(default_factory=dict)

    @property
    def detection_rate(self) -> float:
        return float(self.valid.mean()) if self.n else 0.0

    @property
    def jitter(self) -> float:
        """std of yaw differences between consecutive frames that both have a detection."""
        ok = self.valid[1:] & self.valid[:-1]
        d = np.diff(self.yaw)[ok]
        d = (d + np.pi) % (2 * np.pi) - np.pi
        return float(np.std(d)) if d.size >= 2 else float("nan")

    def score(self, jitter_scale: float) -> float:
        j = self.jitter
        return self.detection_rate * (math.exp(-j / jitter_scale) if np.isfinite(j) else 0.0)

    def percentiles(self, values: np.ndarray, qs=(5, 25, 50, 75, 95)) -> List[float]:
        v = values[self.valid & np.isfinite(values)]
        return [float(np.percentile(v, q)) for q in qs] if v.size else [float("nan")] * len(qs)


def sweep_grid(gammas: Sequence[bool], cannies: Sequence[Tuple[float, float]], thresholds: Sequence[int],
               min_lengths: Sequence[float], max_gaps: Sequence[float]) -> List[Dict[str, object]]:
    grid = []
    for g, (lo, hi), th, ml, mg in itertools.product(gammas, cannies, thresholds, min_lengths, max_gaps):
        grid.append({"gamma_enabled": bool(g), "canny_low": float(lo), "canny_high": float(hi),
                     "hough_threshold": int(th), "hough_min_length": float(ml), "hough_max_gap": float(mg)})
    return grid


def make_camera(core, cam: Optional[CameraInfo], floor: Optional[FloorPose], size: Tuple[int, int]):
    c = core.CameraModel()
    c.width, c.height = int(size[0]), int(size[1])
    if cam is not None:
        c.fx, c.fy, c.cx, c.cy = (float(cam.K[0, 0]), float(cam.K[1, 1]), float(cam.K[0, 2]), float(cam.K[1, 2]))
    if floor is not None:
        m = floor.mounting
        c.cam_x, c.cam_y, c.cam_z, c.cam_pitch, c.cam_roll = m.cam_x, m.cam_y, m.cam_z, m.cam_pitch, m.cam_roll
    return c


def run_setting(core, base: Dict[str, object], setting: Dict[str, object], camera, frames: Sequence[np.ndarray]
                ) -> Tuple[SettingResult, object]:
    p = core.VisionParams()
    set_params(p, base)
    set_params(p, setting)
    try:
        p.validate()
    except ValueError as exc:
        raise UsageError(f"invalid setting {setting}: {exc}") from None
    pipe = core.VisionPipeline(p, camera)
    n = len(frames)
    valid = np.zeros(n, bool)
    yaw, rel, wv = (np.full(n, np.nan) for _ in range(3))
    reasons: Dict[str, int] = {}
    for k, img in enumerate(frames):
        r = pipe.process(img)
        valid[k] = bool(r.valid)
        if r.valid:
            yaw[k], rel[k], wv[k] = r.yaw, r.reliability, r.width_variance
        else:
            reasons[str(r.reason)] = reasons.get(str(r.reason), 0) + 1
    return SettingResult(dict(setting), n, valid, yaw, rel, wv, reasons), pipe


def contact_sheet(core, base, camera, ranked: Sequence[SettingResult], frames: Sequence[np.ndarray],
                  cols: int = 4, thumb_w: int = 320) -> np.ndarray:
    picks = np.linspace(0, len(frames) - 1, min(cols, len(frames))).round().astype(int)
    rows = []
    for res in ranked:
        _, pipe = run_setting(core, base, res.setting, camera, [])
        tiles = []
        for k in picks:
            img = frames[k]
            ov = pipe.render_overlay(img, pipe.process(img))
            h = int(round(ov.shape[0] * thumb_w / ov.shape[1]))
            tiles.append(cv2.resize(ov, (thumb_w, h), interpolation=cv2.INTER_AREA))
        row = np.hstack(tiles)
        band = np.full((22, row.shape[1], 3), 255, np.uint8)
        s = res.setting
        text = (f"gamma={'on' if s['gamma_enabled'] else 'off'} canny={s['canny_low']:g}/{s['canny_high']:g} "
                f"hough={s['hough_threshold']}/{s['hough_min_length']:g}/{s['hough_max_gap']:g}  "
                f"det={res.detection_rate:.2f} jitter={res.jitter:.4f}")
        cv2.putText(band, text, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        rows.append(np.vstack([band, row]))
    return np.vstack(rows)


def report_csv(results: Sequence[SettingResult], jitter_scale: float) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    keys = list(results[0].setting) if results else []
    w.writerow(keys + ["frames", "detection_rate", "yaw_jitter", "score", "rel_p5", "rel_p25", "rel_p50", "rel_p75",
                       "rel_p95", "wvar_p5", "wvar_p50", "wvar_p95", "failures"])
    for r in results:
        rel = r.percentiles(r.reliability)
        wv = r.percentiles(r.width_variance, (5, 50, 95))
        fails = ";".join(f"{k}:{v}" for k, v in sorted(r.reasons.items()))
        w.writerow([r.setting[k] for k in keys] + [r.n, f"{r.detection_rate:.4f}", f"{r.jitter:.6f}",
                                                   f"{r.score(jitter_scale):.4f}"] +
                   [f"{v:.4f}" for v in rel] + [f"{v:.6g}" for v in wv] + [fails])
    return buf.getvalue()


def _bools(text: str) -> List[bool]:
    out = []
    for v in text.split(","):
        v = v.strip().lower()
        if v in ("on", "true", "1", "yes"):
            out.append(True)
        elif v in ("off", "false", "0", "no"):
            out.append(False)
        else:
            raise UsageError(f"--gamma: expected on/off values, got {v!r}")
    return out


def _nums(text: str, name: str, conv=float) -> list:
    try:
        return [conv(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}") from None


def _pairs(text: str) -> List[Tuple[float, float]]:
    out = []
    for item in text.split(","):
        try:
            lo, hi = (float(v) for v in item.split(":"))
        except ValueError:
            raise UsageError(f"--canny: expected LOW:HIGH pairs, got {item!r}") from None
        if lo >= hi:
            raise UsageError(f"--canny: LOW must be < HIGH in {item!r}")
        out.append((lo, hi))
    return out


def build_parser():
    p = make_parser(PROG, __doc__.split("\n\n")[0])
    p.add_argument("input", help="image folder, video file, or .bag (with --topic)")
    p.add_argument("--topic", help="image topic of a bag")
    p.add_argument("--camera", help="camera_info YAML (default: the bindings' CameraModel defaults)")
    p.add_argument("--floor", help="floor YAML of calibrate_floor, for the camera mounting")
    p.add_argument("--base", help="flat YAML of VisionParams to start from (e.g. a dynparam dump)")
    p.add_argument("--gamma", default="on,off", help="gamma_enabled values")
    p.add_argument("--canny", default="30:90,40:120,60:180", help="canny_low:canny_high pairs")
    p.add_argument("--hough-threshold", default="30,40,60")
    p.add_argument("--hough-min-length", default="40")
    p.add_argument("--hough-max-gap", default="10")
    p.add_argument("--step", type=int, default=1, help="use every N-th frame")
    p.add_argument("--max-frames", type=int, default=400, help="at most this many frames (evenly spread)")
    p.add_argument("--jitter-scale", type=float, default=0.02, help="rad; score = rate * exp(-jitter/scale)")
    p.add_argument("--dmin-pct", type=float, default=5.0, help="percentile of the width variance for d_min")
    p.add_argument("--dmax-pct", type=float, default=95.0, help="percentile of the width variance for d_max")
    p.add_argument("-o", "--out", required=True, help="YAML of the best setting (dynparam load)")
    p.add_argument("--report", help="CSV with one row per setting")
    p.add_argument("--sheet", help="contact sheet PNG (overlays of the best settings)")
    p.add_argument("--sheet-rows", type=int, default=6, help="settings on the contact sheet")
    p.add_argument("--sheet-cols", type=int, default=4, help="frames per setting on the contact sheet")
    p.add_argument("--no-progress", action="store_true")
    return p


def run(args) -> int:
    core = load_core()
    if not 0 <= args.dmin_pct < args.dmax_pct <= 100:
        raise UsageError("need 0 <= --dmin-pct < --dmax-pct <= 100")
    if args.jitter_scale <= 0 or args.max_frames < 2:
        raise UsageError("--jitter-scale must be > 0 and --max-frames >= 2")
    grid = sweep_grid(_bools(args.gamma), _pairs(args.canny), _nums(args.hough_threshold, "--hough-threshold", int),
                      _nums(args.hough_min_length, "--hough-min-length"), _nums(args.hough_max_gap, "--hough-max-gap"))
    if not grid:
        raise UsageError("empty sweep")
    base: Dict[str, object] = {}
    if args.base:
        try:
            base = yaml.safe_load(Path(args.base).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise InputError(f"cannot read --base {args.base}: {exc}") from None
        if not isinstance(base, dict):
            raise InputError(f"--base {args.base}: expected a flat mapping")
        known = set(param_names(core.VisionParams()))
        base = {k: v for k, v in base.items() if k in known}   # a dynparam dump also holds groups etc.
    cam = CameraInfo.load(args.camera) if args.camera else None
    floor = FloorPose.load(args.floor) if args.floor else None
    src = open_source(args.input, topic=args.topic, step=args.step)
    frames = [img for _, _, img in progress(src.frames, src.total, "load", not args.no_progress)]
    if len(frames) > args.max_frames:
        frames = [frames[k] for k in np.linspace(0, len(frames) - 1, args.max_frames).round().astype(int)]
    size = (frames[0].shape[1], frames[0].shape[0])
    if any((f.shape[1], f.shape[0]) != size for f in frames):
        raise InputError(f"{args.input}: images of different sizes")
    if cam is not None and (cam.width, cam.height) != size:
        raise InputError(f"images are {size[0]}x{size[1]}, camera_info says {cam.width}x{cam.height}")
    camera = make_camera(core, cam, floor, size)
    results = [run_setting(core, base, s, camera, frames)[0]
               for s in progress(grid, len(grid), "settings", not args.no_progress)]
    ranked = sorted(results, key=lambda r: -r.score(args.jitter_scale))
    best = ranked[0]
    if best.detection_rate == 0:
        raise InputError(f"no setting detected the aisle in any of {len(frames)} frames")
    wv = best.width_variance[best.valid & np.isfinite(best.width_variance)]
    d_min, d_max = (float(np.percentile(wv, q)) for q in (args.dmin_pct, args.dmax_pct))
    if not d_max > d_min:
        d_max = d_min + max(1e-6, abs(d_min) * 0.1)
    p = core.VisionParams()
    set_params(p, base)
    set_params(p, best.setting)
    p.d_min, p.d_max = d_min, d_max
    p.validate()
    best_yaml = params_to_dict(p)
    with AtomicOutputs() as outs:
        with open(outs.path(args.out), "w") as f:
            f.write(f"# tune_gamma: best of {len(grid)} settings on {len(frames)} frames of {args.input}: "
                    f"detection {best.detection_rate:.3f}, yaw jitter {best.jitter:.4f} rad; "
                    f"d_min/d_max = p{args.dmin_pct:g}/p{args.dmax_pct:g} of the width variance\n")
            yaml.safe_dump(best_yaml, f, default_flow_style=False, sort_keys=True)
        if args.report:
            Path(outs.path(args.report)).write_text(report_csv(results, args.jitter_scale))
        if args.sheet:
            write_png(outs.path(args.sheet), contact_sheet(core, base, camera, ranked[:max(1, args.sheet_rows)],
                                                           frames, max(1, args.sheet_cols)))
    print(f"{'gamma':>5} {'canny':>9} {'hough':>11} {'det':>5} {'jitter':>8} {'rel p5/p50/p95':>18}")
    for r in ranked:
        s = r.setting
        rel = r.percentiles(r.reliability, (5, 50, 95))
        print(f"{'on' if s['gamma_enabled'] else 'off':>5} {s['canny_low']:>4g}/{s['canny_high']:<4g} "
              f"{s['hough_threshold']:>3}/{s['hough_min_length']:g}/{s['hough_max_gap']:g} "
              f"{r.detection_rate:5.2f} {r.jitter:8.4f}   {rel[0]:.2f}/{rel[1]:.2f}/{rel[2]:.2f}")
    print(f"best: {best.setting}; suggested d_min={d_min:.6g} d_max={d_max:.6g}; wrote {args.out}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return run_main(PROG, lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
