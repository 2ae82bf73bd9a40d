"""Open-loop table: each sensor chain on its own along the scripted wobble trajectory.

For every scenario the simulator drives `composite_nav.sim.open_loop_run` (a pure-pursuit
driver on the true pose follows the nav line plus a lateral wobble; it never sees the
sensors). Every camera frame goes to the C++ vision pipeline and every scan + odometry
to the C++ MRPT localizer, through the bindings (no ROS). Errors are taken against the
ground truth at the sensor stamp:

* vision: `yaw_line` vs wrap(true yaw - line direction); `lateral_offsets[line]` vs the
  true signed offset from the leg's nav line (valid frames only), the valid fraction and
  the mean reliability (paper eq. and improved) over all frames; both pipeline variants
  (improved = edge pairing, paper = extreme-slope rule), see closed_loop.vision_params;
* laser: eq. 5 `laser_yaw` of the filter pose vs the same quantity of the true pose
  (path = the leg's nav line, look-ahead 1.5 m), cross-track of the filter pose vs truth,
  mean reliability (improved; paper eq. 11-12 on the error ellipse).

Only frames/scans taken while the robot is on an aisle leg are evaluated (transits
through the cross aisle are skipped); each leg has its own vision pipeline (line, width).

    python -m composite_nav.nav.open_loop [--seed 0] [--duration S | --length M]
        [--scenarios a,b] [--camera-rate HZ] [--out doc/OPEN_LOOP.md]
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from composite_nav import _core
from composite_nav.nav.closed_loop import _camera, vision_params
from composite_nav.sim import load_scenario, open_loop_run
from composite_nav.tools.metrics import wrap_angle

SCENARIOS = ("nominal", "strong_light", "waterlogged", "mixed_house")
LOOKAHEAD = 1.5
NAV = _core.NavigationParams()  # default reliability models
VARIANTS = ("improved", "paper")


def _rmse(v) -> float:
    v = np.asarray(v, dtype=float)
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def _mean(v) -> float:
    v = np.asarray(v, dtype=float)
    return float(np.mean(v)) if v.size else float("nan")


@dataclass
class _VisionAcc:
    frames: int = 0
    valid: int = 0
    yaw_err: List[float] = field(default_factory=list)
    lat_err: List[float] = field(default_factory=list)
    rel_paper: List[float] = field(default_factory=list)
    rel_improved: List[float] = field(default_factory=list)


@dataclass
class _LaserAcc:
    scans: int = 0
    tracking: int = 0
    yaw_err: List[float] = field(default_factory=list)
    ct_err: List[float] = field(default_factory=list)
    rel: List[float] = field(default_factory=list)
    rel_paper: List[float] = field(default_factory=list)
    t: List[float] = field(default_factory=list)
    state: List[int] = field(default_factory=list)


def _leg_of(route, x: float, y: float) -> int:
    """Index of the aisle leg the position lies on (along in [0, L], inside the aisle), else -1."""
    for i, leg in enumerate(route):
        (sx, sy), (ex, ey) = leg.start, leg.end
        L = math.hypot(ex - sx, ey - sy)
        dx, dy = (ex - sx) / L, (ey - sy) / L
        along = dx * (x - sx) + dy * (y - sy)
        if 0.0 <= along <= L and abs(leg.lateral_offset(x, y)) < 0.5 * leg.aisle_width:
            return i
    return -1


def run_scenario(name: str, seed: int = 0, duration: Optional[float] = None, length: Optional[float] = None,
                 camera_rate: Optional[float] = None, variants=VARIANTS, laser: bool = True,
                 vision: bool = True, series: Optional[dict] = None) -> Dict[str, float]:
    """One open-loop run; returns the metrics (see the module doc) as a flat dict."""
    sc = load_scenario(name)
    if camera_rate:
        sc.camera.rate = camera_rate
    run = open_loop_run(sc, seed=seed, duration=duration, length=length, render=vision)
    sim = run.sim
    route = sim.route
    cam = _camera(sim)
    pipes = {v: [_core.VisionPipeline(vision_params(v, leg), cam) for leg in route] for v in variants} if vision else {}
    vacc = {v: _VisionAcc() for v in pipes}
    lacc = _LaserAcc()

    loc = None
    if laser:
        lp = _core.LocalizerParams()
        lp.seed = seed + 1
        loc = _core.Localizer(lp)
        with tempfile.TemporaryDirectory() as d:
            loc.load_map(sim.map_yaml(d))
        x0, y0, a0 = sim.robot.pose
        loc.init_gaussian(x0, y0, a0, 0.1 ** 2, 0.1 ** 2, math.radians(3) ** 2)
    las = sim.laser

    prev = tuple(sim.robot.pose)
    t_prev = 0.0
    t0 = time.time()
    steps = 0
    for s in run:
        steps += 1
        gt = tuple(s.gt_pose)

        def truth_at(stamp, prev=prev, t_prev=t_prev, gt=gt, t=s.t):
            # linear interpolation inside the substep (sensor stamps fall inside it)
            f = 0.0 if t <= t_prev else min(1.0, max(0.0, (stamp - t_prev) / (t - t_prev)))
            return (prev[0] + f * (gt[0] - prev[0]), prev[1] + f * (gt[1] - prev[1]),
                    prev[2] + f * wrap_angle(gt[2] - prev[2]))

        for stamp, img in (s.images if vision else ()):
            x, y, th = truth_at(stamp)
            k = _leg_of(route, x, y)
            if k < 0:
                continue
            leg = route[k]
            d = math.atan2(leg.end[1] - leg.start[1], leg.end[0] - leg.start[0])
            yaw_true = wrap_angle(th - d)
            lat_true = leg.lateral_offset(x, y)
            li = 0 if leg.line == "left" else 1
            for v, pl in pipes.items():
                r = pl[k].process(img)
                a = vacc[v]
                a.frames += 1
                a.rel_paper.append(r.reliability_paper)
                a.rel_improved.append(r.reliability_improved)
                if r.valid:
                    a.valid += 1
                    a.yaw_err.append(wrap_angle(r.yaw_line - yaw_true))
                    a.lat_err.append(r.lateral_offsets[li] - lat_true)
        if loc is not None:
            for stamp, ranges in s.scans:
                ox, oy, oa = s.odom_pose
                e = loc.update(ox, oy, oa, ranges, las.angle_min, las.angle_increment, las.range_min,
                               las.range_max, las.x, las.y, 0.0, stamp)
                x, y, th = truth_at(stamp)
                k = _leg_of(route, x, y)
                if k < 0 or not e.valid or e.state == _core.LocalizerState.Uninitialized:
                    continue
                leg = route[k]
                p = (leg.start[0], leg.start[1], leg.end[0], leg.end[1])
                est = _core.laser_yaw(e.x, e.y, e.yaw, *p, LOOKAHEAD)
                tru = _core.laser_yaw(x, y, th, *p, LOOKAHEAD)
                lacc.scans += 1
                lacc.tracking += int(e.state == _core.LocalizerState.Tracking)
                lacc.t.append(stamp)
                lacc.state.append(int(e.state))
                lacc.yaw_err.append(wrap_angle(est.yaw - tru.yaw))
                lacc.ct_err.append(est.cross_track - tru.cross_track)
                # The navigator's own reliability models, on the leg's path.
                li, path = _core.laser_input(e), _core.PathSegment()
                path.x0, path.y0, path.x1, path.y1 = p
                lacc.rel.append(_core.laser_reliability_improved(li, path, NAV)[0])
                lacc.rel_paper.append(_core.laser_reliability_paper(li, NAV))
        prev, t_prev = gt, s.t

    out: Dict[str, float] = {"scenario": name, "seed": seed, "sim_time_s": t_prev, "wall_s": time.time() - t0}
    for v, a in vacc.items():
        out[f"vision_{v}_frames"] = a.frames
        out[f"vision_{v}_valid_fraction"] = a.valid / a.frames if a.frames else float("nan")
        out[f"vision_{v}_yaw_rmse_deg"] = math.degrees(_rmse(a.yaw_err))
        out[f"vision_{v}_lateral_rmse_m"] = _rmse(a.lat_err)
        out[f"vision_{v}_rel_paper_mean"] = _mean(a.rel_paper)
        out[f"vision_{v}_rel_improved_mean"] = _mean(a.rel_improved)
    if loc is not None:
        out["laser_scans"] = lacc.scans
        out["laser_tracking_fraction"] = lacc.tracking / lacc.scans if lacc.scans else float("nan")
        out["laser_yaw_rmse_deg"] = math.degrees(_rmse(lacc.yaw_err))
        out["laser_cross_track_rmse_m"] = _rmse(lacc.ct_err)
        out["laser_rel_mean"] = _mean(lacc.rel)
        out["laser_rel_paper_mean"] = _mean(lacc.rel_paper)
    if series is not None:  # per-scan laser errors, for diagnosis
        series.update(t=np.array(lacc.t), state=np.array(lacc.state), yaw_err=np.array(lacc.yaw_err),
                      ct_err=np.array(lacc.ct_err), rel=np.array(lacc.rel))
    return out


def run_isolated(name: str, **kw) -> Dict[str, float]:
    """run_scenario in a fresh (spawned) process.

    The C++ localizer is not reproducible across instances within one process: the same
    scenario + seed run after another Localizer instance gave a different filter history
    (waterlogged, seed 0: laser yaw RMSE 1.34 deg as the first run of a process, 32.7 deg
    as the second; the simulator's scans and odometry are byte-identical). Until that is
    fixed in src/core/localizer.cpp, every scenario runs in its own process."""
    import json
    import subprocess
    code = ("import json, sys; from composite_nav.nav.open_loop import run_scenario; "
            "a = json.loads(sys.argv[1]); print(json.dumps(run_scenario(a['name'], **a['kw'])))")
    kw = dict(kw)
    if "variants" in kw:
        kw["variants"] = list(kw["variants"])
    p = subprocess.run([sys.executable, "-c", code, json.dumps({"name": name, "kw": kw})], check=True,
                       stdout=subprocess.PIPE, text=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def _header(cols: List[str]) -> List[str]:
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]


def markdown(rows: List[Dict[str, float]]) -> str:
    lines = []
    hdr = ["scenario", "variant", "vision yaw RMSE (deg)", "vision lateral RMSE (m)", "valid", "R_v paper",
           "R_v improved"]
    lines += _header(hdr)
    for r in rows:
        for v in VARIANTS:
            if f"vision_{v}_frames" not in r:
                continue
            lines.append(f"| {r['scenario']} | {v} | {r[f'vision_{v}_yaw_rmse_deg']:.3f} | "
                         f"{r[f'vision_{v}_lateral_rmse_m']:.4f} | {r[f'vision_{v}_valid_fraction']:.3f} | "
                         f"{r[f'vision_{v}_rel_paper_mean']:.3f} | {r[f'vision_{v}_rel_improved_mean']:.3f} |")
    lines.append("")
    hdr = ["scenario", "laser yaw RMSE (deg)", "cross-track RMSE (m)", "tracking", "R_l improved", "R_l paper",
           "scans", "frames", "sim s", "wall s"]
    lines += _header(hdr)
    for r in rows:
        if "laser_scans" not in r:
            continue
        fr = r.get("vision_improved_frames", r.get("vision_paper_frames", 0))
        lines.append(f"| {r['scenario']} | {r['laser_yaw_rmse_deg']:.3f} | {r['laser_cross_track_rmse_m']:.4f} | "
                     f"{r['laser_tracking_fraction']:.3f} | {r['laser_rel_mean']:.3f} | "
                     f"{r['laser_rel_paper_mean']:.3f} | {r['laser_scans']} | {fr} | {r['sim_time_s']:.1f} | "
                     f"{r['wall_s']:.0f} |")
    return "\n".join(lines) + "\n"


def degradation(rows: List[Dict[str, float]]) -> str:
    """Plain statement of whether the paper's degradation pattern holds in these numbers."""
    by = {r["scenario"]: r for r in rows}
    out = []
    if "nominal" in by and "strong_light" in by and "vision_improved_frames" in by["nominal"]:
        n, s = by["nominal"], by["strong_light"]
        checks = {
            "yaw RMSE higher": s["vision_improved_yaw_rmse_deg"] > n["vision_improved_yaw_rmse_deg"],
            "lateral RMSE higher": s["vision_improved_lateral_rmse_m"] > n["vision_improved_lateral_rmse_m"],
            "R_v (paper) lower": s["vision_improved_rel_paper_mean"] < n["vision_improved_rel_paper_mean"],
            "R_v (improved) lower": s["vision_improved_rel_improved_mean"] < n["vision_improved_rel_improved_mean"],
        }
        out.append("- strong_light vs nominal, vision (improved pipeline): " +
                   ", ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in checks.items()))
    if "nominal" in by and "waterlogged" in by and "laser_scans" in by["nominal"]:
        n, w = by["nominal"], by["waterlogged"]
        checks = {
            "yaw RMSE higher": w["laser_yaw_rmse_deg"] > n["laser_yaw_rmse_deg"],
            "cross-track RMSE higher": w["laser_cross_track_rmse_m"] > n["laser_cross_track_rmse_m"],
            "R_l (improved) lower": w["laser_rel_mean"] < n["laser_rel_mean"],
            "R_l (paper) lower": w["laser_rel_paper_mean"] < n["laser_rel_paper_mean"],
        }
        out.append("- waterlogged vs nominal, laser: " +
                   ", ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in checks.items()))
    return "\n".join(out) + ("\n" if out else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=None, help="sim s per scenario (default: whole route)")
    ap.add_argument("--length", type=float, default=None, help="m driven per scenario")
    ap.add_argument("--camera-rate", type=float, default=None, help="Hz override of the scenario's camera rate")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--out", default=None, help="also write the table (markdown) to this file")
    a = ap.parse_args(argv)
    rows = []
    for name in a.scenarios.split(","):
        r = run_isolated(name, seed=a.seed, duration=a.duration, length=a.length, camera_rate=a.camera_rate)
        print(f"# {name}: {r['sim_time_s']:.1f} s sim, {r['wall_s']:.0f} s wall", file=sys.stderr, flush=True)
        rows.append(r)
    text = markdown(rows) + "\n" + degradation(rows)
    print(text)
    if a.out:
        cmd = "python -m composite_nav.nav.open_loop " + " ".join(argv if argv is not None else sys.argv[1:])
        with open(a.out, "w") as f:
            f.write(f"<!-- generated by: {cmd} -->\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
