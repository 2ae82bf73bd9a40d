"""Scenarios: a world, a route (legs along navigation lines) and disturbance parameters.

A scenario file (``config/scenarios/<name>.yaml``) names the house, the route and
overrides any parameter group of ``params.py`` by field name.  Navigation lines follow
CONVENTIONS.md: for a leg driving +x in an aisle of width w and centre y_c, the left
line is y_c + w * (1/2 - line_fraction) = y_c + w/6 and the right line y_c - w/6; for a
leg driving -x, "left" is the robot's left, i.e. y_c - w/6.
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import yaml

from .params import (GROUPS, CameraParams, GlareParams, ImuParams, LaserParams, LightingParams, OdomParams,
                     RobotParams, SimConfigError, TrajectoryParams, WaterParams)
from .world import PKG_ROOT, World, load_world

SCENARIO_DIR = os.path.join(PKG_ROOT, "config", "scenarios")


@dataclass
class RouteLeg:
    aisle: int
    line: str  # 'left' or 'right' (robot's side while driving the leg)
    start: Tuple[float, float]
    end: Tuple[float, float]
    aisle_width: float
    aisle_y_c: float
    line_y: float
    line_fraction: float = 1.0 / 3.0

    @property
    def points(self) -> np.ndarray:
        """(2, 2) start and end of the expected navigation line in map."""
        return np.array([[self.start[0], self.line_y], [self.end[0], self.line_y]], np.float64)

    @property
    def direction(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    def lateral_offset(self, x: float, y: float) -> float:
        """Signed distance from the nav line, + when left of it (looking along the leg)."""
        d = self.direction
        return -(x - self.start[0]) * math.sin(d) + (y - self.line_y) * math.cos(d)

    def __getitem__(self, key):
        return getattr(self, key)


@dataclass
class Scenario:
    name: str
    description: str
    world: World
    route: List[RouteLeg]
    robot: RobotParams = field(default_factory=RobotParams)
    odom: OdomParams = field(default_factory=OdomParams)
    imu: ImuParams = field(default_factory=ImuParams)
    laser: LaserParams = field(default_factory=LaserParams)
    camera: CameraParams = field(default_factory=CameraParams)
    lighting: LightingParams = field(default_factory=LightingParams)
    glare: GlareParams = field(default_factory=GlareParams)
    water: WaterParams = field(default_factory=WaterParams)
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    source: str = ""

    @property
    def start_pose(self) -> Tuple[float, float, float]:
        leg = self.route[0]
        return (leg.start[0], leg.start[1], leg.direction)

    def params_dict(self) -> Dict[str, Any]:
        return {g: getattr(self, g).to_dict() for g in GROUPS}


def _resolve(name_or_path: str) -> str:
    if os.path.isfile(name_or_path):
        return os.path.abspath(name_or_path)
    for p in (os.path.join(SCENARIO_DIR, name_or_path), os.path.join(SCENARIO_DIR, name_or_path + ".yaml")):
        if os.path.isfile(p):
            return p
    avail = sorted(f[:-5] for f in os.listdir(SCENARIO_DIR) if f.endswith(".yaml")) if os.path.isdir(SCENARIO_DIR) else []
    raise SimConfigError("unknown scenario %r (available: %s)" % (name_or_path, avail))


def list_scenarios() -> List[str]:
    return sorted(f[:-5] for f in os.listdir(SCENARIO_DIR) if f.endswith(".yaml"))


def make_leg(world: World, d: Dict[str, Any], where: str) -> RouteLeg:
    allowed = {"aisle", "line", "start_x", "end_x", "start", "end", "line_fraction"}
    extra = sorted(set(d) - allowed)
    if extra:
        raise SimConfigError("%s: unknown key(s) %s" % (where, extra))
    if "aisle" not in d or "line" not in d:
        raise SimConfigError("%s: a leg needs 'aisle' and 'line'" % where)
    a = world.aisle(int(d["aisle"]))
    line = str(d["line"])
    if line not in ("left", "right"):
        raise SimConfigError("%s: line must be 'left' or 'right'" % where)
    frac = float(d.get("line_fraction", 1.0 / 3.0))
    if not 0.0 < frac < 0.5:
        raise SimConfigError("%s: line_fraction must be in (0, 0.5)" % where)
    if "start" in d:
        x0 = float(d["start"][0])
    else:
        x0 = float(d["start_x"])
    if "end" in d:
        x1 = float(d["end"][0])
    else:
        x1 = float(d["end_x"])
    if abs(x1 - x0) < 0.5:
        raise SimConfigError("%s: leg shorter than 0.5 m" % where)
    sign = 1.0 if x1 > x0 else -1.0  # +x: robot's left is +y
    side = 1.0 if line == "left" else -1.0
    line_y = a.y_c + sign * side * a.width * (0.5 - frac)
    for x in (x0, x1):
        if not a.x_min - 2.5 <= x <= a.x_max + 2.5:
            raise SimConfigError("%s: x=%.2f is far outside aisle %d (%.1f-%.1f)" % (where, x, a.index, a.x_min,
                                                                                       a.x_max))
    y0 = float(d["start"][1]) if "start" in d else line_y
    y1 = float(d["end"][1]) if "end" in d else line_y
    return RouteLeg(a.index, line, (x0, y0), (x1, y1), a.width, a.y_c, line_y, frac)


def _set_dotted(d: Dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    cur = d
    for p in parts[:-1]:
        cur = cur.setdefault(p, {})
    cur[parts[-1]] = value


def scenario_from_dict(d: Dict[str, Any], source: str = "<dict>",
                       overrides: Optional[Dict[str, Any]] = None) -> Scenario:
    d = copy.deepcopy(d)
    for k, v in (overrides or {}).items():
        _set_dotted(d, k, v)
    allowed = {"name", "description", "world", "route"} | set(GROUPS)
    extra = sorted(set(d) - allowed)
    if extra:
        raise SimConfigError("%s: unknown key(s) %s" % (source, extra))
    wname = d.get("world", "default_house")
    if isinstance(wname, World):
        world = wname
    else:
        wpath = wname
        if not os.path.isabs(wpath) and source not in ("<dict>",) and os.path.isfile(
                os.path.join(os.path.dirname(source), wpath)):
            wpath = os.path.join(os.path.dirname(source), wpath)
        world = load_world(wpath)
    legs_d = (d.get("route") or {}).get("legs") or []
    if not legs_d:
        raise SimConfigError("%s: route.legs is empty" % source)
    legs = [make_leg(world, ld, "%s.route.legs[%d]" % (source, i)) for i, ld in enumerate(legs_d)]
    groups = {g: cls.from_dict(d.get(g) or {}, "%s.%s" % (source, g)) for g, cls in GROUPS.items()}
    return Scenario(str(d.get("name", os.path.splitext(os.path.basename(source))[0])),
                    str(d.get("description", "")), world, legs, source=source, **groups)


def load_scenario(name_or_path: str, overrides: Optional[Dict[str, Any]] = None) -> Scenario:
    """Load ``config/scenarios/<name>.yaml`` (or a path). ``overrides``: {"glare.intensity": 20.0, ...}."""
    path = _resolve(name_or_path)
    with open(path) as f:
        d = yaml.safe_load(f) or {}
    return scenario_from_dict(d, source=path, overrides=overrides)
