"""Replays what the fusion nodelet consumed through the bound core, step by step, and compares.

The fusion nodelet publishes, with every control step (composite_nav/FusionState), the step's
time, its dt, the odometry yaw rate it used and the stamps of the vision observation and the
localizer estimate in use. Given the recorded observations and estimates, this module rebuilds
the navigator's inputs with the core's own functions (``_core.vision_input``,
``_core.laser_input``), steps a fresh ``_core.Navigator`` with the nodelet's parameters and
route, and reports the largest difference of the fused yaw and the command. The nodelet runs
the same functions after its message conversions, so the differences must be zero up to the
float64 round trip (none): that is the evidence that the measured system is the deployed one.

ROS-free: records are plain objects with the fields named below (rospy messages qualify).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Iterable, List, Mapping, Optional

from composite_nav import _core


def stamp_key(t):
    """An exact dict key of a stamp: a rospy Time-like (secs, nsecs) as integer nanoseconds;
    a float (the closed loop's records) as itself. 0 means "none"."""
    if isinstance(t, float):
        return t
    return int(t.secs) * 1_000_000_000 + int(t.nsecs)


def stamp_sec(t) -> float:
    """The stamp in seconds exactly as roscpp's Time::toSec() computes it (a float as itself)."""
    if isinstance(t, float):
        return t
    return float(t.secs) + 1e-9 * float(t.nsecs)


def vision_result(obs):
    """AisleObservation -> (_core.VisionResult, _core.YawMode), the fields the navigator uses."""
    r = _core.VisionResult()
    r.valid = bool(obs.valid)
    r.reason = obs.reason
    r.yaw = obs.yaw
    r.yaw_line = obs.yaw_line
    r.yaw_lookahead = obs.yaw_lookahead
    r.lateral_offset = obs.lateral_offset
    r.aisle_width = obs.aisle_width
    r.lateral_offsets = [obs.lateral_offsets[0], obs.lateral_offsets[1]]
    r.yaw_lookaheads = [obs.yaw_lookaheads[0], obs.yaw_lookaheads[1]]
    r.reliability = obs.reliability
    r.reliability_paper = obs.reliability_paper
    r.reliability_improved = obs.reliability_improved
    mode = _core.YawMode.Line if obs.yaw_mode == 1 else _core.YawMode.LookAhead
    return r, mode


def localizer_estimate(st):
    """LocalizerStatus -> _core.LocalizerEstimate (pose, covariance, state, match score)."""
    e = _core.LocalizerEstimate()
    e.valid = bool(st.valid)
    e.reason = st.reason
    e.state = _core.LocalizerState(min(int(st.state), 3))
    e.stamp = stamp_sec(st.header.stamp)
    e.x, e.y, e.yaw = st.pose.x, st.pose.y, st.pose.theta
    c = list(st.covariance)
    e.covariance = [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]]
    e.match_score = st.match_score
    e.particles = int(st.particles)
    return e


def navigation_params(config: Mapping[str, object]):
    """_core.NavigationParams from a parameter dictionary (e.g. the fusion nodelet's private
    namespace, where its reconfigure server keeps every value); every table field must be there."""
    p = _core.NavigationParams()
    missing = [n for n in _core.NavigationParams.fields if n not in config]
    if missing:
        raise KeyError("parameters missing: %s" % ", ".join(missing))
    for name in _core.NavigationParams.fields:
        cur = getattr(p, name)
        val = config[name]
        if isinstance(cur, bool):
            val = bool(val)
        elif isinstance(cur, float):
            val = float(val)
        elif not isinstance(cur, int):  # an enum: built from its value
            val = type(cur)(int(val))
        setattr(p, name, val)
    p.validate()
    return p


@dataclass
class ReplayResult:
    steps: int = 0
    max_diff: Dict[str, float] = field(default_factory=lambda: {"yaw_fused": 0.0, "cmd_v": 0.0, "cmd_w": 0.0})
    first_mismatch: Optional[str] = None   # description of the first step beyond the tolerance
    missing_inputs: int = 0                # steps whose input message was not among the records
    valid_steps: int = 0                   # steps with a fused value (the replay compared real fusion)

    def summary(self) -> str:
        return ("%d steps (%d with a fused value), max |diff| yaw_fused %.3g rad, cmd_v %.3g m/s, cmd_w %.3g rad/s, "
                "%d missing inputs" % (self.steps, self.valid_steps, self.max_diff["yaw_fused"],
                                       self.max_diff["cmd_v"], self.max_diff["cmd_w"], self.missing_inputs))


def replay(params, route_spec, observations: Mapping[int, object], statuses: Mapping[int, object],
           steps: Iterable[object], tolerance: float = 1e-9) -> ReplayResult:
    """Steps a fresh navigator through `steps` (FusionState-like, in publication order) with
    the inputs they name (`observations` / `statuses` keyed by stamp_key of their header
    stamp). The state's cmd_v/cmd_w are compared with the navigator's command, so the nodelet
    must run in line-following mode (not wrapper mode)."""
    nav = _core.Navigator(params, list(route_spec))
    res = ReplayResult()
    cur_v = cur_l = None
    for st in steps:
        vk, lk = stamp_key(st.vision_stamp), stamp_key(st.laser_stamp)
        if vk and vk != cur_v:
            obs = observations.get(vk)
            if obs is None:
                res.missing_inputs += 1
            else:
                r, mode = vision_result(obs)
                nav.set_vision(_core.vision_input(r, stamp_sec(obs.header.stamp), mode))
                cur_v = vk
        if lk and lk != cur_l:
            s = statuses.get(lk)
            if s is None:
                res.missing_inputs += 1
            else:
                nav.set_laser(_core.laser_input(localizer_estimate(s)))
                cur_l = lk
        nav.set_yaw_rate(st.yaw_rate)
        nav.set_speed(getattr(st, "speed", math.nan))
        o = nav.step(st.now, st.dt)
        res.steps += 1
        res.valid_steps += int(bool(st.valid))
        for name, mine, theirs in (("yaw_fused", o.yaw_fused, st.yaw_fused), ("cmd_v", o.v, st.cmd_v),
                                   ("cmd_w", o.w, st.cmd_w)):
            d = abs(mine - theirs) if math.isfinite(mine) and math.isfinite(theirs) else (
                0.0 if mine == theirs or (math.isnan(mine) and math.isnan(theirs)) else math.inf)
            res.max_diff[name] = max(res.max_diff[name], d)
            if d > tolerance and res.first_mismatch is None:
                res.first_mismatch = "step %d (t %.6f): %s replay %.12g vs nodelet %.12g" % (
                    res.steps - 1, st.now, name, mine, theirs)
    return res
