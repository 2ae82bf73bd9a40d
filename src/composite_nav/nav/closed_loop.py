"""Deterministic closed loop: the Python simulator drives the C++ core (vision pipeline,
MRPT localizer, navigator) through the bindings, step by step, with no ROS timing.

Everything between the sensor stages and the navigator is the core's, the same functions
the fusion nodelet calls: the variant presets (``_core.vision_preset``,
``_core.navigation_preset``), ``_core.vision_input``, ``_core.laser_input``, and the
scenario's route file read and expanded by the core. This module only schedules the
simulator, the stages and the control steps, and measures.

Same scenario + seed + config -> same numbers. The metrics are those of the paper's
Table I on the ground-truth trajectory: RMSE / MAE / MDev of the lateral deviation from
the expected navigation line, and the RMSE of the angular deviation (rad).
"""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable, Dict, List, Optional

import numpy as np

from composite_nav import _core
from composite_nav.sim import Simulator, load_scenario
from composite_nav.tools import metrics

# m: a run has finished when the navigator says so and the robot (ground truth) stands
# within this of the end of the route's last aisle (goal_tolerance 0.15 + the stopping run).
END_TOLERANCE = 0.3

MODES = {"fusion": _core.FusionMode.Fusion, "vision_only": _core.FusionMode.VisionOnly,
         "laser_only": _core.FusionMode.LaserOnly}


@dataclass
class RunConfig:
    scenario: str
    mode: str = "fusion"
    seed: int = 0
    length: Optional[float] = None   # m: truncate the route's first leg (tests)
    variant: str = "improved"        # "improved" or "paper" (paper's edge rule, eq. 7 vision yaw, eq. 13 on the
                                     # paper's reliabilities, no gating/smoothing)
    camera_rate: Optional[float] = None  # Hz override of the scenario's camera rate
    control_rate: float = 20.0
    sim_dt: float = 0.01
    max_time: float = 200.0          # s of simulated time before giving up
    stuck_time: float = 20.0         # s without moving 1 cm (stopped, or pushing against a cage row) before giving up
    nav_overrides: Dict[str, float] = field(default_factory=dict)
    sim_overrides: Dict[str, float] = field(default_factory=dict)  # e.g. {"glare.intensity": 20}
    loc_overrides: Dict[str, float] = field(default_factory=dict)  # LocalizerParams fields, e.g. {"likelihood_power": 1.0}
    vis_overrides: Dict[str, float] = field(default_factory=dict)  # VisionParams fields, e.g. {"decimation": 2}
    # The vision pairs edges for the width of the aisle the navigator is in or heading for
    # (as the vision nodelet with follow_route); False, or an expected_width in vis_overrides:
    # one width for the whole run (the first aisle's, or the override).
    follow_route: bool = True
    record: bool = False             # keep what the navigator consumed, in the fusion nodelet's terms (RunResult.records)


@dataclass
class RunResult:
    config: RunConfig
    t: np.ndarray
    gt: np.ndarray        # (N, 3) x, y, yaw in map at control ticks
    lateral: np.ndarray   # (N,) m, + left of the expected line
    angular: np.ndarray   # (N,) rad
    along: np.ndarray     # (N,) m along the expected line
    log: Dict[str, np.ndarray]
    metrics: Dict[str, float]
    line: np.ndarray      # (2, 2) expected line
    finished: bool        # route done by the navigator AND within END_TOLERANCE of its end (ground truth)
    route_done: bool = False  # the navigator's own word (its progress estimate), whatever the truth
    # With RunConfig.record: {"observations": {stamp: obs}, "statuses": {stamp: status}, "steps": [state],
    # "params": NavigationParams, "route": route spec}, shaped like the nodelets' AisleObservation,
    # LocalizerStatus and FusionState, for composite_nav.nav.replay.
    records: Optional[Dict[str, object]] = None
    # The navigator's last phase and reason (why it stopped, when it did not finish), and how
    # the loop ended: "done" (the navigator's word), "stuck" (no motion for stuck_time) or
    # "timeout" (max_time).
    last_phase: str = ""
    last_reason: str = ""
    ended: str = ""


def _variant(variant: str) -> "_core.Variant":
    try:
        return _core.variant_from_string(variant)
    except ValueError:
        raise ValueError(f"unknown variant {variant!r}") from None


def nav_params(mode: str, variant: str, overrides: Optional[Dict[str, float]] = None):
    """The navigator's parameters: the variant's preset (the core's), the mode, then overrides."""
    p = _core.navigation_preset(_variant(variant))
    p.mode = MODES[mode]
    for k, v in (overrides or {}).items():
        setattr(p, k, v)
    p.validate()
    return p


def vision_params(variant: str, leg) -> "_core.VisionParams":
    """The vision's parameters for an aisle leg: the variant's preset (the core's: the paper's
    edge rule and eq. 7 yaw, or edge pairing and the look-ahead yaw) with the leg's aisle width
    and navigation line."""
    p = _core.vision_preset(_variant(variant))
    p.expected_width = leg.aisle_width
    p.nav_line = _core.NavLine.Left if leg.line == "left" else _core.NavLine.Right
    p.validate()
    return p


def _camera(sim) -> "_core.CameraModel":
    c = _core.CameraModel()
    for k in ("fx", "fy", "cx", "cy", "width", "height", "cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll"):
        setattr(c, k, getattr(sim.camera, k))
    return c


def _observation_record(r, stamp: float, yaw_mode) -> SimpleNamespace:
    """The AisleObservation fields the fusion reads (composite_nav.nav.replay.vision_result)."""
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp), valid=r.valid, reason=r.reason, yaw=r.yaw,
                           yaw_line=r.yaw_line, yaw_lookahead=r.yaw_lookahead, lateral_offset=r.lateral_offset,
                           aisle_width=r.aisle_width, lateral_offsets=list(r.lateral_offsets),
                           yaw_lookaheads=list(r.yaw_lookaheads), reliability=r.reliability,
                           reliability_paper=r.reliability_paper, reliability_improved=r.reliability_improved,
                           yaw_mode=int(yaw_mode))


def _status_record(e, stamp: float) -> SimpleNamespace:
    """The LocalizerStatus fields the fusion reads (composite_nav.nav.replay.localizer_estimate)."""
    cov = np.asarray(e.covariance, dtype=float).reshape(-1)
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp), valid=e.valid, reason=e.reason, state=int(e.state),
                           pose=SimpleNamespace(x=e.x, y=e.y, theta=e.yaw), covariance=list(cov),
                           match_score=e.match_score, particles=e.particles)


def _truncated(spec, length: float):
    """The route's first aisle leg alone, cut to `length` metres (tests)."""
    leg = next(l for l in spec if l.kind == _core.LegKind.Aisle)
    L = math.hypot(leg.x1 - leg.x0, leg.y1 - leg.y0)
    f = min(1.0, length / L)
    leg.x1, leg.y1 = leg.x0 + f * (leg.x1 - leg.x0), leg.y0 + f * (leg.y1 - leg.y0)
    leg.stops = [s for s in leg.stops if s[0] <= f * L]
    return [leg]


def _override(params, overrides: Dict[str, float], what: str) -> None:
    """Sets the named fields of a core parameter struct, each cast to the field's type; an
    unknown name is an error (a typo would otherwise run the defaults silently)."""
    for k, v in overrides.items():
        if not hasattr(params, k):
            raise ValueError(f"{what}: {type(params).__name__} has no field {k!r}")
        setattr(params, k, type(getattr(params, k))(v))


def run(cfg: RunConfig, progress: Optional[Callable[[float], None]] = None) -> RunResult:
    """One closed-loop run. ``cfg.scenario``: a scenario name or path, or a generated one,
    ``family:<kind>:<seed>`` (composite_nav.sim.house_gen)."""
    sc = load_scenario(cfg.scenario, overrides=dict(cfg.sim_overrides) or None)
    if cfg.camera_rate:
        sc.camera.rate = cfg.camera_rate
    if cfg.length is not None:
        leg0 = sc.route[0]
        (sx, sy), (ex, ey) = leg0.start, leg0.end
        f = min(1.0, cfg.length / math.hypot(ex - sx, ey - sy))
        leg0.end = (sx + f * (ex - sx), sy + f * (ey - sy))
        sc.route = [leg0]
        sc.route_spec = _truncated(sc.route_spec, cfg.length)
    # laser_only never looks at the camera: skip rendering (same seed streams otherwise).
    sim = Simulator(sc, seed=cfg.seed, render=cfg.mode != "laser_only")
    s = sim.reset()
    route = sim.route
    line = np.array([route[0].start, route[0].end], dtype=float)

    vp = vision_params(cfg.variant, route[0])
    _override(vp, cfg.vis_overrides, "vis_overrides")
    vp.validate()
    vision = _core.VisionPipeline(vp, _camera(sim))
    lp = _core.LocalizerParams()
    lp.seed = cfg.seed + 1
    _override(lp, cfg.loc_overrides, "loc_overrides")
    loc = _core.Localizer(lp)
    with tempfile.TemporaryDirectory() as d:
        loc.load_map(sim.map_yaml(d))
    x0, y0, a0 = s.gt_pose
    loc.init_gaussian(x0, y0, a0, 0.1 ** 2, 0.1 ** 2, math.radians(3) ** 2)
    nav = _core.Navigator(nav_params(cfg.mode, cfg.variant, cfg.nav_overrides), sc.route_spec)
    nav_legs = nav.route  # expanded: transits with way points are straight legs now
    follow = cfg.follow_route and "expected_width" not in cfg.vis_overrides
    vision_aisle = -1

    def follow_aisle():
        # The vision nodelet's follow_route: a new aisle ahead -> its width and line.
        nonlocal vp, vision_aisle
        a = nav.aisle_ahead
        if follow and a >= 0 and a != vision_aisle:
            vp = _core.vision_params_for_aisle(vp, nav_legs[a].width, nav_legs[a].line)
            vision.set_params(vp)
            vision_aisle = a

    follow_aisle()  # the route's first aisle (its width as the route gives it)
    aisle_index = [i for i, leg in enumerate(nav_legs) if leg.kind == _core.LegKind.Aisle]
    assert len(aisle_index) == len(route), "the simulator's aisles are the route's aisles"
    las = sim.laser

    ctrl_dt = 1.0 / cfg.control_rate
    next_ctrl = 0.0
    v = w = 0.0
    rows = []
    t = 0.0
    route_len = sum(math.hypot(l.x1 - l.x0, l.y1 - l.y0) for l in nav_legs)
    max_time = min(cfg.max_time, 2.0 * route_len / nav.params.max_vel_x + 20.0)
    anchor = (0.0, s.gt_pose)  # (time, pose) of the last move of more than 1 cm
    rec = {"observations": {}, "statuses": {}, "steps": [], "params": nav.params, "route": list(sc.route_spec)} \
        if cfg.record else None
    last_vision = last_laser = 0.0
    ended = "timeout"
    last_out = None
    while t < max_time and not nav.done:
        s = sim.step(v, w, cfg.sim_dt)
        t = s.t
        for stamp, img in s.images:
            r = vision.process(img)
            nav.set_vision(_core.vision_input(r, stamp, vp.yaw_mode))
            last_vision = stamp
            if rec is not None:
                rec["observations"][stamp] = _observation_record(r, stamp, vp.yaw_mode)
        for stamp, ranges in s.scans:
            ox, oy, oa = s.odom_pose
            e = loc.update(ox, oy, oa, ranges, las.angle_min, las.angle_increment, las.range_min, las.range_max,
                           las.x, las.y, 0.0, stamp)
            if e.valid:  # a rejected scan is not published by the nodelet either
                nav.set_laser(_core.laser_input(e))
                last_laser = stamp
                if rec is not None:
                    rec["statuses"][stamp] = _status_record(e, stamp)
        if t + 1e-9 >= next_ctrl:
            next_ctrl += ctrl_dt
            nav.set_yaw_rate(s.odom_twist[1])
            nav.set_speed(s.odom_twist[0])
            o = nav.step(t, ctrl_dt)
            follow_aisle()
            v, w = o.v, o.w
            if math.hypot(s.gt_pose[0] - anchor[1][0], s.gt_pose[1] - anchor[1][1]) > 0.01:
                anchor = (t, s.gt_pose)
            elif t - anchor[0] > cfg.stuck_time:
                ended = "stuck"
                break  # stopped for good (a source that never comes back) or stuck at a row
            last_out = o
            rows.append((t, *s.gt_pose, o.v, o.w, o.yaw_vision, o.yaw_laser, o.yaw_fused, o.weight_vision,
                         o.weight_laser, float(o.fused_valid), float(int(o.phase)), float(o.vision_gated),
                         float(o.laser_gated), float(o.leg), o.share_vision, o.std_vision_yaw, o.std_laser_yaw, o.lateral_vision,
                         o.lateral_laser, o.lateral_fused, o.laser_excess_std, vp.expected_width))
            if rec is not None:
                rec["steps"].append(SimpleNamespace(now=t, dt=ctrl_dt, yaw_rate=s.odom_twist[1], speed=s.odom_twist[0],
                                                    vision_stamp=last_vision,
                                                    laser_stamp=last_laser, yaw_fused=o.yaw_fused, cmd_v=o.v,
                                                    cmd_w=o.w, valid=o.fused_valid))
            if progress is not None:
                progress(o.along)
    a = np.array(rows, dtype=float)
    names = ["t", "x", "y", "yaw", "v", "w", "yaw_vision", "yaw_laser", "yaw_fused", "weight_vision",
             "weight_laser", "fused_valid", "phase", "vision_gated", "laser_gated", "leg", "share_vision",
             "std_vision_yaw", "std_laser_yaw", "lateral_vision", "lateral_laser", "lateral_fused",
             "laser_excess_std", "vision_expected_width"]
    log = {n: a[:, i] for i, n in enumerate(names)}
    xy = a[:, 1:3]
    # Lateral / angular deviation of each sample from the aisle leg it belongs to; samples
    # on transits are not evaluated. Evaluate on the aisle itself (as the paper does):
    # from 1 m after the start, where the start transient has died out, to the start of
    # the aisle-end zone, where every mode drives on the laser alone.
    lat = np.full(len(a), np.nan)
    ang = np.full(len(a), np.nan)
    along = np.full(len(a), np.nan)
    sel = np.zeros(len(a), dtype=bool)
    for r, k in zip(route, aisle_index):
        ln = np.array([r.start, r.end], dtype=float)
        on = log["leg"] == k
        lat[on] = metrics.lateral_deviation(xy[on], ln)
        ang[on] = metrics.angular_deviation(a[on, 3], ln)
        along[on] = metrics.along_line(xy[on], ln)
        sel |= on & metrics.table1_selection(along, metrics.line_length(ln), nav.params.aisle_end_zone)
    m = {"rmse_m": metrics.rmse(lat[sel]), "mae_m": metrics.mae(lat[sel]), "mdev_m": metrics.mdev(lat[sel]),
         "ang_rmse_rad": metrics.rmse(ang[sel]), "samples": int(sel.sum()), "duration_s": float(a[-1, 0]),
         "stopped_fraction": float(np.mean(np.abs(a[sel, 4]) < 0.02)) if sel.any() else float("nan"),
         "collisions": int(s.collisions)}
    # Finished means at the end of the route on the ground truth, not only by the
    # navigator's own progress estimate (which a lost laser once ran 1.9 m ahead of).
    last = np.where(log["leg"] == aisle_index[-1])[0]
    end_len = metrics.line_length(np.array([route[-1].start, route[-1].end], dtype=float))
    m["end_short_m"] = float(end_len - along[last[-1]]) if len(last) else float("nan")
    finished = bool(nav.done) and np.isfinite(m["end_short_m"]) and m["end_short_m"] <= END_TOLERANCE
    if nav.done:
        ended = "done"
    phase = str(last_out.phase).rsplit(".", 1)[-1] if last_out is not None else ""
    reason = last_out.reason if last_out is not None else ""
    return RunResult(cfg, a[:, 0], a[:, 1:4], lat, ang, along, log, m, line, finished, bool(nav.done), rec,
                     phase, reason, ended)
