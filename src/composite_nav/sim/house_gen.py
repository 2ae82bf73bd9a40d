"""A seeded family of layer houses and scenarios for the simulator (doc/HOUSE_FAMILY.md).

One house seed fixes a house: its cage rows (number, depth, tiers), aisle widths, length,
cross aisles, the look of floor, cages and birds, the lamp layout and the windows, and
where drinkers leak (water zones). A scenario is a house seed plus a *kind*:

    dry           overcast day, dry floor
    strong_light  low sun through the windows onto the aisle beside them (sun patches, glare)
    wet           standing water in a wet aisle: laser dropouts / phantoms, puddle reflections,
                  odometry slip on water
    dim           night: weak lamps, low ambient light
    mixed         sun in the window aisle, then through a cross aisle (or round the row end)
                  into a wet aisle

Every quantity is drawn uniformly inside a documented physical range (``RANGES``: name ->
(low, high, unit, why); doc/HOUSE_FAMILY.md is that table), from a ``numpy`` stream seeded
by ``SeedSequence([seed])`` (house) or ``SeedSequence([seed, kind])`` (scenario), so the
same seed gives the same house in every kind and the same scenario on every machine.

The output has the shapes the simulator already reads: a house dict (``world_from_dict``),
a scenario dict (``scenario_from_dict``) with an inline route in the route format
(doc/ROUTES.md). ``load_scenario("family:<kind>:<seed>")`` builds one, so the closed loop,
``scripts/make_bag.py`` and the bag writer take a generated scenario by that name;
``python -m composite_nav.sim.house_gen --seed 3 --kind wet --out DIR`` writes the three
YAML files (house, route, scenario) for inspection or for tools that want files.

No ROS here; Python >= 3.8.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import yaml

from .params import SimConfigError

KINDS = ("dry", "strong_light", "wet", "dim", "mixed")
PREFIX = "family:"

# name -> (low, high, unit, why). Every draw of the generator is checked against this table
# (``check_ranges``) and doc/HOUSE_FAMILY.md prints it (``ranges_markdown``).
RANGES: Dict[str, Tuple[float, float, str, str]] = {
    # --- geometry
    "rows": (3, 6, "count", "3-6 cage rows (2-5 aisles): small to mid-size layer houses; more rows only repeat aisles"),
    "row_depth": (1.2, 2.2, "m", "across one row: a single A-frame / H-frame battery is 1.2-1.5 m, a back-to-back pair up to 2.2 m"),
    "aisle_width": (0.9, 2.2, "m", "feeding / inspection aisles of battery houses are 0.9-1.3 m, newer and welfare-oriented houses up to 2.2 m; a 0.43 m wide Jackal fits the narrowest"),
    "row_length": (22.0, 60.0, "m", "cage-row length of one house section; long enough for a >= 9 m inspection leg on each side of a cross aisle"),
    "end_aisle": (1.6, 3.0, "m", "end aisle between the row ends and the gable wall (the robot turns there)"),
    "side_passage": (0.7, 1.2, "m", "service passage between the outer rows and the side walls"),
    "cross_aisles": (0, 2, "count", "0-2 cross aisles splitting the rows"),
    "cross_aisle_width": (1.5, 2.5, "m", "cross aisle width (feed carts, people)"),
    "row_segment_min": (9.5, 60.0, "m", "shortest row piece between cross aisles / ends: every aisle segment holds an inspection leg"),
    "ceiling_height": (2.8, 3.8, "m", "eaves height of a single-storey layer house"),
    # --- cages and birds
    "tiers": (2, 5, "count", "2-5 tiers of cages (stacked battery / enriched colony systems)"),
    "tier_height": (0.45, 0.60, "m", "cage tier pitch: 0.45 m hen cage + trough"),
    "base_height": (0.10, 0.30, "m", "manure belt / base strip below the lowest tier"),
    "cage_top_clearance": (0.4, 2.6, "m", "ceiling height minus cage height: lamps and ventilation need room; low cage systems in tall houses leave up to 2.6 m"),
    "wire_spacing": (0.02, 0.035, "m", "mesh pitch of the cage front"),
    "post_spacing": (1.2, 2.4, "m", "upright posts of the cage frame"),
    "bird_density": (0.3, 1.0, "per 10 cm", "hens seen per 10 cm of tier front: partly empty to fully stocked"),
    "mesh_albedo": (0.30, 0.60, "1", "galvanised wire, clean to dusty"),
    "interior_albedo": (0.05, 0.15, "1", "dark cage interior (shadow, birds' backs)"),
    "trough_albedo": (0.35, 0.65, "1", "galvanised feed trough"),
    "base_albedo": (0.05, 0.15, "1", "manure belt / base strip"),
    # --- floor
    "floor_albedo": (0.35, 0.70, "1", "concrete floor: dark dirty to clean light concrete"),
    "floor_tint": (0.93, 1.07, "1", "per-channel tint of the concrete (BGR factors)"),
    "floor_mottle": (0.04, 0.18, "1", "relative low-frequency variation of the floor albedo"),
    "floor_grain": (0.02, 0.07, "1", "relative fine grain"),
    "floor_stains": (10, 150, "per 100 m^2", "dark stains (manure, feed, old water)"),
    # --- lamps
    "lamp_spacing": (3.0, 6.0, "m", "lamp pitch along an aisle"),
    "lamp_drop": (0.15, 0.5, "m", "lamp below the ceiling"),
    "lamp_length": (0.6, 1.5, "m", "tube / fitting length"),
    "lamp_intensity": (0.7, 1.4, "1", "lamp power relative to the default house's, by day (kinds dry, strong_light, wet, mixed)"),
    "ambient": (0.15, 0.30, "1", "inter-reflected light relative to a lamp's peak, by day"),
    "dim_lamp_intensity": (0.20, 0.45, "1", "kind dim: dimmed night lighting (layer houses dim to a few lux)"),
    "dim_ambient": (0.05, 0.12, "1", "kind dim: little inter-reflected light"),
    # --- windows and sun
    "window_spacing": (2.5, 4.5, "m", "window pitch along the side wall"),
    "window_width": (0.8, 1.6, "m", "window width"),
    "window_sill": (0.9, 1.4, "m", "window bottom above the floor"),
    "window_height": (0.8, 1.4, "m", "window height (top = sill + this, below the ceiling)"),
    "sun_azimuth": (-40.0, 40.0, "deg", "sun azimuth from the window wall's normal towards +x (morning / evening sun on a long wall)"),
    "sun_elevation": (8.0, 45.0, "deg", "low sun: only a sun below ~45 deg reaches the floor of an aisle through side windows"),
    "glare_intensity": (6.0, 16.0, "1", "sun irradiance through the glass relative to a lamp's peak floor irradiance (the calibrated strong_light value is 10.25)"),
    "cage_transmittance": (0.35, 0.55, "1", "share of sunlight passing through one cage row (mesh, birds, feed pipes)"),
    "dapple": (0.2, 0.45, "1", "modulation of the sun patches by mesh and birds"),
    "sky_radiance_sun": (4.0, 8.0, "1", "radiance of a window seen directly on a sunny day"),
    "sky_radiance_overcast": (1.0, 2.5, "1", "radiance of a window seen directly on an overcast day or at dusk"),
    # --- water
    "wet_aisles": (1, 2, "count", "aisles with drinker leaks (standing water)"),
    "water_strip_length": (2.0, 5.0, "m", "water strip along a cage base (leaking nipple line)"),
    "water_strip_gap": (0.4, 1.5, "m", "dry floor between two strips"),
    "water_strip_reach": (0.25, 0.45, "aisle widths", "how far a strip reaches into the aisle from the cage base"),
    "puddles_per_10m": (0.0, 3.0, "count", "puddles in the aisle's low spots per 10 m"),
    "puddle_length": (0.6, 1.5, "m", "puddle extent along the aisle"),
    "puddle_width": (0.3, 0.6, "aisle widths", "puddle extent across the aisle"),
    "dropout_prob": (0.10, 0.35, "1", "P(no return) for a laser beam whose ground track crosses water"),
    "phantom_prob": (0.25, 0.50, "1", "P(longer mirrored return) for such a beam"),
    "phantom_extra_mean": (0.15, 0.45, "m", "extra path of a mirrored return"),
    "reflectance_scale": (0.2, 0.5, "1", "water-surface reflectance factor: low-contrast puddles, as the paper's vision reliability on the wet floor (0.84) implies"),
    "wet_albedo_scale": (0.80, 0.95, "1", "wet concrete is darker"),
    "wet_slip_scale": (2.0, 6.0, "1", "odometry error terms multiplied on water"),
    "wet_v_slip": (0.01, 0.05, "1", "extra over-report of v on water (wheel spin)"),
    "wet_yaw_disturbance": (0.005, 0.02, "rad/s", "random yaw disturbance of the real motion on water (skid steer on a film of water)"),
    # --- odometry (every kind)
    "odom_v_scale_std": (0.005, 0.02, "1", "per-run scale error of v (tyre wear, pressure)"),
    "odom_w_scale_std": (0.02, 0.05, "1", "per-run scale error of w (skid steer over-reports turns)"),
    "odom_yaw_drift_std": (0.001, 0.004, "rad/s", "per-run yaw-rate bias"),
    # --- route
    "leg_length": (8.0, 12.0, "m", "inspection leg driven per aisle (one row segment)"),
    "mixed_leg_length": (6.0, 9.0, "m", "each of the two aisle legs of kind mixed"),
}

_INT_RANGES = {"rows", "cross_aisles", "tiers", "floor_stains", "wet_aisles"}


class _Draw:
    """A numpy stream that records every draw against RANGES (``values[name]`` = list)."""

    def __init__(self, seq):
        self.rng = np.random.default_rng(np.random.SeedSequence(seq))
        self.values: Dict[str, List[float]] = {}

    def _rec(self, name, v):
        self.values.setdefault(name, []).append(v)
        return v

    def u(self, name: str, lo: Optional[float] = None, hi: Optional[float] = None, nd: int = 3) -> float:
        """Uniform in RANGES[name] (or a sub-interval of it), rounded to nd decimals."""
        a, b = RANGES[name][:2]
        lo = a if lo is None else max(a, lo)
        hi = b if hi is None else min(b, hi)
        if hi < lo:
            raise SimConfigError("house generator: empty interval for %s (%.3f > %.3f)" % (name, lo, hi))
        v = float(self.rng.uniform(lo, hi))
        v = min(max(round(v, nd), lo), hi) if nd is not None else v
        return self._rec(name, v)

    def i(self, name: str, lo: Optional[int] = None, hi: Optional[int] = None) -> int:
        a, b = RANGES[name][:2]
        lo = int(a if lo is None else max(a, lo))
        hi = int(b if hi is None else min(b, hi))
        return self._rec(name, int(self.rng.integers(lo, hi + 1)))

    def choice(self, seq):
        return seq[int(self.rng.integers(0, len(seq)))]

    def record(self, name: str, v: float) -> float:
        """A derived quantity that must lie in its range too (checked, not drawn)."""
        return self._rec(name, v)


def _r(v: float) -> float:
    return round(float(v), 3)


# ----------------------------------------------------------------------------- houses

def _house(seed: int) -> Tuple[Dict[str, Any], Dict[str, Any], _Draw]:
    """(house dict for world_from_dict, layout facts for the scenarios, the draws)."""
    d = _Draw([int(seed)])
    n_rows = d.i("rows")
    depths = [d.u("row_depth", nd=2) for _ in range(n_rows)]
    widths = [d.u("aisle_width", nd=2) for _ in range(n_rows - 1)]
    side = d.u("side_passage", nd=2)
    side2 = d.u("side_passage", nd=2)
    end0, end1 = d.u("end_aisle", nd=2), d.u("end_aisle", nd=2)
    n_cross = d.i("cross_aisles")
    seg_min = RANGES["row_segment_min"][0]
    cw = [d.u("cross_aisle_width", nd=2) for _ in range(n_cross)]
    # the rows must hold every segment of at least seg_min
    row_len = d.u("row_length", lo=(n_cross + 1) * seg_min + sum(cw) + 0.5, nd=1)
    # cross aisles: split the row into n_cross + 1 segments, each >= seg_min
    free = row_len - sum(cw) - (n_cross + 1) * seg_min
    cuts = sorted(float(x) for x in d.rng.uniform(0.0, free, n_cross))
    x0 = end0
    cross = []
    segs = []
    a = x0
    prev_cut = 0.0
    for k in range(n_cross):
        a_seg_end = a + seg_min + (cuts[k] - prev_cut)
        segs.append((a, a_seg_end))
        cross.append((a_seg_end, a_seg_end + cw[k]))
        a = a_seg_end + cw[k]
        prev_cut = cuts[k]
    segs.append((a, x0 + row_len))
    for s0, s1 in segs:
        d.record("row_segment_min", s1 - s0)
    length = x0 + row_len + end1

    ceiling = d.u("ceiling_height", nd=2)
    tier_h = d.u("tier_height", nd=3)
    base_h = d.u("base_height", nd=3)
    top_rail = 0.12  # top rail / feed pipe above the last tier
    tiers = d.i("tiers", hi=int(math.floor((ceiling - RANGES["cage_top_clearance"][0] - top_rail - base_h) / tier_h)))
    cage_h = base_h + tiers * tier_h + top_rail
    d.record("cage_top_clearance", ceiling - cage_h)

    # rows south to north
    rows = []
    y = side
    aisles = []
    for k in range(n_rows):
        rows.append({"name": "row%d" % k, "y_min": _r(y), "y_max": _r(y + depths[k])})
        y += depths[k]
        if k < n_rows - 1:
            aisles.append((_r(y), _r(y + widths[k])))
            y += widths[k]
    width = _r(y + side2)

    # windows on one side wall
    wall = d.choice(["south", "north"])
    w_sp = d.u("window_spacing", nd=2)
    w_w = d.u("window_width", lo=None, hi=w_sp - 0.5, nd=2)
    sill = d.u("window_sill", nd=2)
    w_h = d.u("window_height", hi=ceiling - 0.2 - sill, nd=2)
    n_win = int((length - 2.0) // w_sp)
    first = 0.5 * (length - (n_win - 1) * w_sp)
    windows = {"wall": wall, "x_start": _r(first), "x_end": _r(first + (n_win - 1) * w_sp + 1e-6),
               "spacing": w_sp, "width": w_w, "z_min": sill, "z_max": _r(sill + w_h)}

    lights = {"height": _r(ceiling - d.u("lamp_drop", nd=2)), "spacing": d.u("lamp_spacing", nd=2),
              "length": d.u("lamp_length", nd=2), "over": d.choice([["aisles"], ["aisles", "passages"]])}
    lights["x_start"] = _r(x0 + 0.5)
    lights["x_end"] = _r(x0 + row_len - 0.5)

    cage = {"base_height": base_h, "tiers": tiers, "tier_height": tier_h, "trough_height": 0.09,
            "wire_spacing": d.u("wire_spacing", nd=4), "post_spacing": d.u("post_spacing", nd=2),
            "bird_density": d.u("bird_density", nd=2), "mesh_albedo": d.u("mesh_albedo", nd=3),
            "interior_albedo": d.u("interior_albedo", nd=3), "trough_albedo": d.u("trough_albedo", nd=3),
            "base_albedo": d.u("base_albedo", nd=3), "texture_seed": int(d.rng.integers(1, 2 ** 31 - 1))}
    floor = {"albedo": d.u("floor_albedo", nd=3),
             "color_bgr": [d.u("floor_tint", nd=3) for _ in range(3)], "texture_res": 0.02,
             "mottle": d.u("floor_mottle", nd=3), "grain": d.u("floor_grain", nd=3),
             "stains": d.i("floor_stains"), "texture_seed": int(d.rng.integers(1, 2 ** 31 - 1))}

    # standing water: strips along one cage base of each wet aisle, and puddles
    # the first wet aisle is never the window aisle, so that kind mixed always has a wet
    # aisle besides its sunny one
    window_aisle = 0 if wall == "south" else len(aisles) - 1
    n_wet = d.i("wet_aisles", hi=len(aisles))
    pool = [k for k in range(len(aisles)) if k != window_aisle]
    wet = [int(d.choice(pool))]
    if n_wet > 1:
        rest = [k for k in range(len(aisles)) if k not in wet]
        wet.append(int(d.choice(rest)))
    wet.sort()
    zones = []
    for k in wet:
        ya, yb = aisles[k]
        aw = yb - ya
        side_south = bool(d.rng.integers(0, 2))  # strip along the south (y_min) or north base
        for si, (s0, s1) in enumerate(segs):
            x = s0 + float(d.rng.uniform(0.0, 1.0))
            n = 0
            while True:
                ln = d.u("water_strip_length", nd=2)
                if x + ln > s1 - 0.3:
                    break
                reach = d.u("water_strip_reach", nd=3) * aw
                yb0 = ya if side_south else yb
                sg = 1.0 if side_south else -1.0
                wob = [float(v) for v in d.rng.uniform(0.6, 1.0, 3)]
                poly = [[x, yb0], [x + ln, yb0], [x + ln - 0.2, yb0 + sg * reach * wob[0]],
                        [x + 0.5 * ln, yb0 + sg * reach], [x + 0.2, yb0 + sg * reach * wob[1]]]
                zones.append({"name": "w%d_s%d_strip_%d" % (k, si, n), "polygon": [[_r(p), _r(q)] for p, q in poly]})
                n += 1
                x += ln + d.u("water_strip_gap", nd=2)
            n_p = int(round(d.u("puddles_per_10m", nd=2) * (s1 - s0) / 10.0))
            for j in range(n_p):
                pl = d.u("puddle_length", nd=2)
                pw = d.u("puddle_width", nd=3) * aw
                px = float(d.rng.uniform(s0 + 0.3, max(s0 + 0.3, s1 - 0.3 - pl)))
                pyc = float(d.rng.uniform(ya + 0.5 * pw, yb - 0.5 * pw))
                poly = [[px, pyc - 0.4 * pw], [px + 0.6 * pl, pyc - 0.5 * pw], [px + pl, pyc - 0.1 * pw],
                        [px + 0.7 * pl, pyc + 0.5 * pw], [px + 0.1 * pl, pyc + 0.35 * pw]]
                zones.append({"name": "w%d_s%d_puddle_%d" % (k, si, j), "polygon": [[_r(p), _r(q)] for p, q in poly]})

    house = {
        "name": "family_%d" % seed,
        "description": "generated layer house (seed %d): %d rows, aisles %s m, %d cross aisle(s)" % (
            seed, n_rows, "/".join("%.2f" % w for w in widths), n_cross),
        "length": _r(length), "width": width, "ceiling_height": ceiling,
        "row_defaults": {"x_min": _r(x0), "x_max": _r(x0 + row_len), "height": _r(cage_h)},
        "rows": rows,
        "cross_aisles": [{"x_min": _r(a), "x_max": _r(b)} for a, b in cross],
        "windows": windows,
        "sun": {"elevation_deg": 30.0, "azimuth_deg": 0.0},  # set per scenario
        "lights": lights, "cage": cage, "floor": floor, "water_zones": zones,
    }
    layout = {"aisles": aisles, "segments": [(_r(a), _r(b)) for a, b in segs], "wet_aisles": wet,
              "window_aisle": window_aisle, "wall": wall, "width": width,
              "windows": windows, "end": (_r(x0), _r(x0 + row_len)), "length": _r(length)}
    return house, layout, d


def generate_house(seed: int) -> Dict[str, Any]:
    """The house dict of a seed (``world_from_dict`` format), sun at its neutral default."""
    return _house(seed)[0]


# ----------------------------------------------------------------------------- scenarios

def _aisle_leg(d: _Draw, layout, k: int, seg: Tuple[float, float], length_name: str,
               direction: Optional[int] = None, line: Optional[str] = None) -> Dict[str, Any]:
    ya, yb = layout["aisles"][k]
    yc, w = _r(0.5 * (ya + yb)), _r(yb - ya)
    s0, s1 = seg
    ln = d.u(length_name, hi=(s1 - s0) - 1.5, nd=2)
    direction = direction if direction is not None else d.choice([1, -1])
    line = line or d.choice(["left", "right"])
    if direction > 0:
        a = _r(s0 + 0.75 + float(d.rng.uniform(0.0, (s1 - s0) - 1.5 - ln)))
        xs, xe = a, _r(a + ln)
    else:
        a = _r(s1 - 0.75 - float(d.rng.uniform(0.0, (s1 - s0) - 1.5 - ln)))
        xs, xe = a, _r(a - ln)
    return {"kind": "aisle", "start": [xs, yc], "end": [xe, yc], "width": w, "line": line}


def _nav_y(leg: Dict[str, Any], nav_fraction: float = 1.0 / 3.0) -> float:
    dirx = 1.0 if leg["end"][0] > leg["start"][0] else -1.0
    off = leg["width"] * (0.5 - nav_fraction)
    left = leg["line"] == "left"
    return leg["start"][1] + (off if left == (dirx > 0) else -off)


def _sun_for_aisle(d: _Draw, layout, k: int) -> Dict[str, float]:
    """A low sun whose light through the windows lands on the floor of aisle k."""
    az = d.u("sun_azimuth", nd=1)
    ya, yb = layout["aisles"][k]
    dist = (0.5 * (ya + yb)) if layout["wall"] == "south" else layout["width"] - 0.5 * (ya + yb)
    win = layout["windows"]
    c = math.cos(math.radians(az))
    # the floor point at the aisle centre sees the window band [z_min, z_max] when
    # dist * tan(el) / cos(az) lies inside it; keep a margin so most of the aisle does
    lo = math.degrees(math.atan((win["z_min"] + 0.15) * c / dist))
    hi = math.degrees(math.atan((win["z_max"] - 0.15) * c / dist))
    el = d.u("sun_elevation", lo=lo, hi=max(lo, hi), nd=1)
    return {"elevation_deg": el, "azimuth_deg": az}


def _scenario(seed: int, kind: str):
    if kind not in KINDS:
        raise SimConfigError("unknown family kind %r (kinds: %s)" % (kind, ", ".join(KINDS)))
    house, layout, hd = _house(seed)
    d = _Draw([int(seed), KINDS.index(kind) + 1])
    aisles, segs = layout["aisles"], layout["segments"]
    sunny = kind in ("strong_light", "mixed")
    wet = kind in ("wet", "mixed")
    night = kind == "dim"

    # route
    if kind == "strong_light":
        k = layout["window_aisle"]
        route = [_aisle_leg(d, layout, k, d.choice(segs), "leg_length")]
    elif kind == "wet":
        k = d.choice(layout["wet_aisles"])
        route = [_aisle_leg(d, layout, k, d.choice(segs), "leg_length")]
    elif kind == "mixed":
        ka = layout["window_aisle"]
        others = [k for k in layout["wet_aisles"] if k != ka] or layout["wet_aisles"]
        kb = d.choice(others)
        if len(segs) >= 2:
            # window aisle east in the first segment, through the first cross aisle, wet aisle
            # east in the second
            leg_a = _aisle_leg(d, layout, ka, segs[0], "mixed_leg_length", direction=1)
            leg_b = _aisle_leg(d, layout, kb, segs[1], "mixed_leg_length", direction=1)
            # enter the first aisle's segment late and the second's early: the transit is short
            ln_a = leg_a["end"][0] - leg_a["start"][0]
            leg_a["end"][0] = _r(segs[0][1] - 0.75)
            leg_a["start"][0] = _r(leg_a["end"][0] - ln_a)
            ln_b = leg_b["end"][0] - leg_b["start"][0]
            leg_b["start"][0] = _r(segs[1][0] + 0.75)
            leg_b["end"][0] = _r(leg_b["start"][0] + ln_b)
            xm = _r(0.5 * (segs[0][1] + segs[1][0]))
        else:
            # round the east row end: window aisle east, wet aisle west
            leg_a = _aisle_leg(d, layout, ka, segs[-1], "mixed_leg_length", direction=1)
            leg_b = _aisle_leg(d, layout, kb, segs[-1], "mixed_leg_length", direction=-1)
            ln_a = leg_a["end"][0] - leg_a["start"][0]
            leg_a["end"][0] = _r(segs[-1][1] - 0.75)
            leg_a["start"][0] = _r(leg_a["end"][0] - ln_a)
            ln_b = leg_b["start"][0] - leg_b["end"][0]
            leg_b["start"][0] = _r(segs[-1][1] - 0.75)
            leg_b["end"][0] = _r(leg_b["start"][0] - ln_b)
            xm = _r(0.5 * (layout["end"][1] + layout["length"]))
        transit = {"kind": "transit", "via": [[xm, _r(_nav_y(leg_a))], [xm, _r(_nav_y(leg_b))]]}
        route = [leg_a, transit, leg_b]
        k = ka
    else:
        k = d.choice(list(range(len(aisles))))
        route = [_aisle_leg(d, layout, k, d.choice(segs), "leg_length")]

    house = dict(house)
    if sunny:
        house["sun"] = _sun_for_aisle(d, layout, layout["window_aisle"])
    else:
        house["sun"] = {"elevation_deg": d.u("sun_elevation", nd=1), "azimuth_deg": d.u("sun_azimuth", nd=1)}

    if night:
        lighting = {"ambient": d.u("dim_ambient"), "lamp_intensity": d.u("dim_lamp_intensity"), "lamp_radiance": 6.0}
    else:
        lighting = {"ambient": d.u("ambient"), "lamp_intensity": d.u("lamp_intensity"), "lamp_radiance": 6.0}
    glare = {"intensity": d.u("glare_intensity", nd=2) if sunny else 0.0,
             "cage_transmittance": d.u("cage_transmittance"), "dapple": d.u("dapple"), "penumbra": 0.05,
             "sky_radiance": d.u("sky_radiance_sun" if sunny else "sky_radiance_overcast", nd=2)}
    if wet:
        drop = d.u("dropout_prob")
        # the water of the wet leg's aisle only (mixed: its sunny first aisle stays dry, even
        # when the house has water there too)
        wet_leg = route[-1]
        water = {"enabled": True, "zones": ["w%d_" % _aisle_of(layout, wet_leg)],
                 "dropout_prob": drop, "phantom_prob": d.u("phantom_prob"),
                 "phantom_extra_mean": d.u("phantom_extra_mean"), "phantom_extra_std": 0.08,
                 "footprint_length": 0.8, "footprint_min": 0.3, "max_affect_range": 10.0,
                 "reflectance_scale": d.u("reflectance_scale"), "wet_albedo_scale": d.u("wet_albedo_scale")}
    else:
        water = {"enabled": False, "dropout_prob": 0.0, "phantom_prob": 0.0}
    odom = {"v_scale_std": d.u("odom_v_scale_std", nd=4), "w_scale_std": d.u("odom_w_scale_std", nd=4),
            "yaw_drift_std": d.u("odom_yaw_drift_std", nd=4), "v_noise": 0.01, "w_noise": 0.01,
            "wet_slip_scale": d.u("wet_slip_scale", nd=2) if wet else 4.0,
            "wet_v_slip": d.u("wet_v_slip") if wet else 0.03}
    robot = {"wet_yaw_disturbance": d.u("wet_yaw_disturbance", nd=4) if wet else 0.0}
    name = "family_%s_%d" % (kind, seed)
    sc = {"name": name,
          "description": "generated %s scenario in house %d (aisle %d)" % (kind, seed, k),
          "route": route,
          "trajectory": {"speed": 0.4, "lateral_amplitude": 0.05, "wavelength": 6.0, "max_heading_deg": 3.0,
                         "random_fraction": 0.5},
          "lighting": lighting, "glare": glare, "water": water,
          "laser": {"rate": 25.0, "noise_std": 0.012, "bias_max": 0.03, "mesh_pass_prob": 0.12,
                    "mesh_depth_mean": 0.35},
          "odom": odom, "robot": robot,
          "camera": {"rate": 30.0, "noise_std": 2.0, "shot_noise": 0.08, "ae_target": 105.0, "ae_tau": 0.6,
                     "bloom_threshold": 230.0, "bloom_strength": 0.7}}
    return house, sc, layout, (hd, d)


def _aisle_of(layout, leg) -> int:
    yc = leg["start"][1]
    return min(range(len(layout["aisles"])), key=lambda k: abs(0.5 * sum(layout["aisles"][k]) - yc))


def generate_scenario(seed: int, kind: str) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """(house dict, scenario dict) of a seed and kind; the scenario dict's ``world`` is
    left out (pass the house to ``scenario_from_dict`` as a World, or write both files)."""
    house, sc, _, _ = _scenario(seed, kind)
    return house, sc


def draws(seed: int, kind: str) -> Dict[str, List[float]]:
    """Every value drawn (or derived and bounded) for a seed and kind, by RANGES name."""
    _, _, _, (hd, d) = _scenario(seed, kind)
    out: Dict[str, List[float]] = {}
    for src in (hd.values, d.values):
        for n, v in src.items():
            out.setdefault(n, []).extend(v)
    return out


def check_ranges(values: Dict[str, List[float]]) -> List[str]:
    """Problems (empty: none): a value outside its RANGES entry, or a name not in RANGES."""
    bad = []
    for n, vs in values.items():
        if n not in RANGES:
            bad.append("%s: not a documented range" % n)
            continue
        lo, hi = RANGES[n][:2]
        for v in vs:
            if not (lo - 1e-9 <= v <= hi + 1e-9):
                bad.append("%s = %g outside [%g, %g]" % (n, v, lo, hi))
    return bad


def parse_name(name: str) -> Optional[Tuple[str, int]]:
    """("wet", 3) for "family:wet:3"; None for a name that is not a family scenario."""
    if not isinstance(name, str) or not name.startswith(PREFIX):
        return None
    parts = name[len(PREFIX):].split(":")
    if len(parts) != 2 or parts[0] not in KINDS:
        raise SimConfigError("family scenario names are family:<kind>:<seed>, kind one of %s; got %r"
                             % ("/".join(KINDS), name))
    try:
        seed = int(parts[1])
    except ValueError:
        raise SimConfigError("family scenario %r: seed must be an integer" % name) from None
    if seed < 0:
        raise SimConfigError("family scenario %r: seed must be >= 0" % name)
    return parts[0], seed


def scenario_name(kind: str, seed: int) -> str:
    return "%s%s:%d" % (PREFIX, kind, seed)


def load_family_scenario(name: str, overrides: Optional[Dict[str, Any]] = None):
    """The Scenario of "family:<kind>:<seed>" (what ``load_scenario`` calls for such names)."""
    from .scenario import scenario_from_dict
    from .world import world_from_dict
    kind, seed = parse_name(name)
    house, sc = generate_scenario(seed, kind)
    ov = dict(overrides or {})
    # world-level overrides ("world.<key>") are not supported: the house is the seed's
    world = world_from_dict(house, source=name)
    sc = dict(sc)
    sc["world"] = world
    return scenario_from_dict(sc, source=name, overrides=ov)


def write_files(seed: int, kind: str, out_dir: str) -> Dict[str, str]:
    """Write <name>_house.yaml, <name>_route.yaml and <name>.yaml (scenario) into out_dir."""
    house, sc = generate_scenario(seed, kind)
    os.makedirs(out_dir, exist_ok=True)
    name = sc["name"]
    paths = {"house": os.path.join(out_dir, name + "_house.yaml"),
             "route": os.path.join(out_dir, name + "_route.yaml"),
             "scenario": os.path.join(out_dir, name + ".yaml")}
    with open(paths["house"], "w") as f:
        f.write("# generated by composite_nav.sim.house_gen (seed %d); doc/HOUSE_FAMILY.md\n" % seed)
        yaml.safe_dump(house, f, sort_keys=False, default_flow_style=None)
    with open(paths["route"], "w") as f:
        f.write("# generated by composite_nav.sim.house_gen (seed %d, kind %s); format: doc/ROUTES.md\n" % (seed, kind))
        yaml.safe_dump({"route": sc["route"]}, f, sort_keys=False, default_flow_style=None)
    scd = {k: v for k, v in sc.items() if k != "route"}
    scd = {"name": scd.pop("name"), "description": scd.pop("description"),
           "world": os.path.abspath(paths["house"]), "route_file": os.path.abspath(paths["route"]), **scd}
    with open(paths["scenario"], "w") as f:
        f.write("# generated by composite_nav.sim.house_gen (seed %d, kind %s); doc/HOUSE_FAMILY.md\n" % (seed, kind))
        yaml.safe_dump(scd, f, sort_keys=False, default_flow_style=None)
    return paths


def ranges_markdown() -> str:
    out = ["| quantity | low | high | unit | why |", "|---|---|---|---|---|"]
    for n, (lo, hi, unit, why) in RANGES.items():
        fmt = "%d" if n in _INT_RANGES else "%g"
        out.append("| `%s` | %s | %s | %s | %s |" % (n, fmt % lo, fmt % hi, unit, why))
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kind", choices=KINDS, default="dry")
    ap.add_argument("--out", help="write the house, route and scenario YAML files here")
    ap.add_argument("--ranges-md", action="store_true", help="print the table of ranges (doc/HOUSE_FAMILY.md)")
    a = ap.parse_args(argv)
    if a.ranges_md:
        print(ranges_markdown())
        return 0
    if a.out:
        for k, p in write_files(a.seed, a.kind, a.out).items():
            print("%s: %s" % (k, p))
    else:
        house, sc = generate_scenario(a.seed, a.kind)
        print(house["description"])
        print(sc["description"])
        print(yaml.safe_dump({"route": sc["route"]}, default_flow_style=None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
