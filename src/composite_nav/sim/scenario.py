"""Scenarios: a world, a route and disturbance parameters.

A scenario file (``config/scenarios/<name>.yaml``) names the house, the route and
overrides any parameter group of ``params.py`` by field name. The route is a route file in
the package's one route format (doc/ROUTES.md; ``route_file``, looked up beside the scenario
or in ``config/routes/``), or the same list of legs inline (``route``); either way it is read
by the C++ core's parser (``_core.parse_route``), so the simulator, the closed loop and the
nodelets drive the very same legs. Navigation lines follow CONVENTIONS.md: for a leg driving
+x in an aisle of width w and centre y_c, the left line is y_c + w * (1/2 - nav_fraction) =
y_c + w/6 and the right line y_c - w/6; for a leg driving -x, "left" is the robot's left,
i.e. y_c - w/6.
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
ROUTE_DIR = os.path.join(PKG_ROOT, "config", "routes")
NAV_FRACTION = 1.0 / 3.0  # the navigator's default (geometry.def): where the expected lines lie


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
    route_spec: list = field(default_factory=list)  # the core's RouteLeg specification (drive these)
    route_source: str = ""                          # route file path, or "<inline>"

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


def aisle_leg(world: World, leg, where: str, nav_fraction: float = NAV_FRACTION) -> RouteLeg:
    """The simulator's view of one aisle leg of a route (a core ``RouteLeg``): its expected
    navigation line (``_core.leg_path``) and the house aisle it lies in. The house's aisles run
    along x, so a leg must too, and its width must be the aisle's."""
    from composite_nav import _core
    if abs(leg.y1 - leg.y0) > 1e-6:
        raise SimConfigError("%s: aisle legs of this house run along x (start y %.3f, end y %.3f)" % (where, leg.y0,
                                                                                                       leg.y1))
    yc = 0.5 * (leg.y0 + leg.y1)
    a = min(world.aisles, key=lambda a: abs(a.y_c - yc))
    if abs(a.y_c - yc) > 1e-3:
        raise SimConfigError("%s: centre line y = %.3f is no aisle's centre (aisles: %s)" % (
            where, yc, ", ".join("%d at %.3f" % (x.index, x.y_c) for x in world.aisles)))
    if abs(a.width - leg.width) > 1e-6:
        raise SimConfigError("%s: width %.3f m, but aisle %d is %.3f m wide" % (where, leg.width, a.index, a.width))
    for x in (leg.x0, leg.x1):
        if not a.x_min - 2.5 <= x <= a.x_max + 2.5:
            raise SimConfigError("%s: x=%.2f is far outside aisle %d (%.1f-%.1f)" % (where, x, a.index, a.x_min,
                                                                                       a.x_max))
    p = _core.leg_path(leg, nav_fraction)
    line = "left" if leg.line == _core.NavLine.Left else "right"
    return RouteLeg(a.index, line, (p.x0, p.y0), (p.x1, p.y1), a.width, a.y_c, p.y0, nav_fraction)


def _route_path(name: str, source: str) -> str:
    """A route file named by a scenario: an absolute path, a name in config/routes/, or a path
    relative to the scenario file."""
    cands = [name] if os.path.isabs(name) else (
        [os.path.join(ROUTE_DIR, name)] + ([os.path.join(os.path.dirname(source), name)] if os.path.isfile(source) else []))
    for p in cands:
        if os.path.isfile(p):
            return os.path.abspath(p)
    raise SimConfigError("%s: route_file %r not found (looked in %s)" % (source, name, ", ".join(cands)))


def load_route(d: Dict[str, Any], source: str):
    """(spec, route source) of a scenario dict: ``route_file`` or an inline ``route`` list,
    both read by the core's route parser."""
    from composite_nav import _core
    if ("route_file" in d) == ("route" in d):
        raise SimConfigError("%s: give exactly one of route_file and route" % source)
    try:
        if "route_file" in d:
            path = _route_path(str(d["route_file"]), source)
            return list(_core.load_route_file(path)), path
        return list(_core.parse_route(yaml.safe_dump({"route": d["route"]}), "%s (inline route)" % source)), "<inline>"
    except ValueError as e:  # _core.RouteError
        raise SimConfigError(str(e)) from e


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
    allowed = {"name", "description", "world", "route", "route_file"} | set(GROUPS)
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
    from composite_nav import _core
    spec, route_source = load_route(d, source)
    legs = [aisle_leg(world, leg, "%s: leg %d" % (route_source, i)) for i, leg in enumerate(spec)
            if leg.kind == _core.LegKind.Aisle]
    if not legs:
        raise SimConfigError("%s: the route has no aisle leg" % route_source)
    groups = {g: cls.from_dict(d.get(g) or {}, "%s.%s" % (source, g)) for g, cls in GROUPS.items()}
    return Scenario(str(d.get("name", os.path.splitext(os.path.basename(source))[0])),
                    str(d.get("description", "")), world, legs, source=source, route_spec=spec,
                    route_source=route_source, **groups)


def load_scenario(name_or_path: str, overrides: Optional[Dict[str, Any]] = None) -> Scenario:
    """Load ``config/scenarios/<name>.yaml`` (or a path). ``overrides``: {"glare.intensity": 20.0, ...}.

    A name ``family:<kind>:<seed>`` is a generated house and scenario (``house_gen``,
    doc/HOUSE_FAMILY.md) instead of a file."""
    from . import house_gen
    if house_gen.parse_name(name_or_path) is not None:
        return house_gen.load_family_scenario(name_or_path, overrides)
    path = _resolve(name_or_path)
    with open(path) as f:
        d = yaml.safe_load(f) or {}
    return scenario_from_dict(d, source=path, overrides=overrides)
