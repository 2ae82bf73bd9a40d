"""Poultry-house geometry: cage rows, aisles, walls, windows, lamps, standing water.

The house is the box [0, length] x [0, width] x [0, ceiling_height] in ``map``
(CONVENTIONS.md: x along the aisles, y across, origin at the south-west floor
corner).  Cage rows are axis-aligned boxes standing on the floor, split by cross
aisles.  Everything the sensors see is a set of axis-aligned vertical *faces*
(rectangles x = c or y = c, from the floor up to a height) plus the floor and the
ceiling planes; that keeps camera and laser ray casting exact and cheap.

No ROS here; Python >= 3.8.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .params import SimConfigError

PKG_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
HOUSE_DIR = os.path.join(PKG_ROOT, "config", "houses")

# face kinds
KIND_CAGE = 0  # wire-mesh long face of a cage row (aisle side)
KIND_CAGE_END = 1  # sheet-metal end panel of a row (faces an end or cross aisle)
KIND_WALL = 2  # outer wall


@dataclass
class CageRow:
    name: str
    x_min: float
    x_max: float
    y_min: float
    y_max: float
    height: float


@dataclass
class Aisle:
    index: int
    y_min: float
    y_max: float
    x_min: float
    x_max: float
    left_row: str  # row at y_max (robot's left when driving +x)
    right_row: str

    @property
    def y_c(self) -> float:
        return 0.5 * (self.y_min + self.y_max)

    @property
    def width(self) -> float:
        return self.y_max - self.y_min


@dataclass
class Window:
    x_min: float
    x_max: float
    z_min: float
    z_max: float
    wall: str  # 'south' (y = 0) or 'north' (y = width)


@dataclass
class Lamp:
    x: float
    y: float
    z: float
    length: float  # m, tube length along x (for the emitter seen on the ceiling)


@dataclass
class WaterZone:
    name: str
    polygon: np.ndarray  # (N, 2) map xy


@dataclass
class CageLook:
    base_height: float = 0.22  # dark base strip / manure belt at the floor junction
    tiers: int = 3
    tier_height: float = 0.52
    trough_height: float = 0.09
    wire_spacing: float = 0.025
    post_spacing: float = 1.5
    bird_density: float = 0.6  # hens per 10 cm of tier front, roughly
    mesh_albedo: float = 0.42
    interior_albedo: float = 0.07
    trough_albedo: float = 0.5
    base_albedo: float = 0.06
    texture_seed: int = 11


@dataclass
class FloorLook:
    albedo: float = 0.56
    color_bgr: Tuple[float, float, float] = (0.97, 1.0, 1.03)
    texture_res: float = 0.02  # m per texel
    mottle: float = 0.10  # relative low-frequency variation
    grain: float = 0.04
    stains: int = 60  # dark stains per 100 m^2
    texture_seed: int = 7


@dataclass
class Faces:
    """Vertical faces packed in arrays. axis 0: plane x = c, axis 1: plane y = c."""

    axis: np.ndarray  # int8
    c: np.ndarray  # plane coordinate
    a0: np.ndarray  # span along the other horizontal axis
    a1: np.ndarray
    height: np.ndarray
    normal: np.ndarray  # +1 / -1 along the plane's axis (outward, towards the viewer)
    kind: np.ndarray
    row: np.ndarray  # index into World.rows, -1 for walls
    depth: np.ndarray  # m of solid behind the face (row depth; walls: 0)

    def __len__(self) -> int:
        return int(self.axis.shape[0])

    def subset(self, idx) -> "Faces":
        return Faces(*(getattr(self, n)[idx] for n in
                       ("axis", "c", "a0", "a1", "height", "normal", "kind", "row", "depth")))


@dataclass
class World:
    name: str
    length: float
    width: float
    ceiling_height: float
    rows: List[CageRow]
    aisles: List[Aisle]
    cross_aisles: List[Tuple[float, float]]
    windows: List[Window]
    sun_dir: np.ndarray  # unit vector towards the sun
    lamps: List[Lamp]
    water_zones: List[WaterZone]
    cage: CageLook
    floor: FloorLook
    source: str = ""
    faces: Faces = field(default=None, repr=False)

    def __post_init__(self):
        if self.faces is None:
            self.faces = build_faces(self)

    def aisle(self, index: int) -> Aisle:
        if not 0 <= index < len(self.aisles):
            raise SimConfigError("aisle %d does not exist (world has %d)" % (index, len(self.aisles)))
        return self.aisles[index]

    def water_mask(self, res: float, zones: Optional[Sequence[str]] = None) -> np.ndarray:
        """Boolean floor raster (ny, nx), cell (i, j) covers y in [i res, (i+1) res)."""
        import cv2

        nx = int(math.ceil(self.length / res))
        ny = int(math.ceil(self.width / res))
        mask = np.zeros((ny, nx), np.uint8)
        for z in select_water_zones(self, zones):
            pts = np.round(z.polygon / res * 16.0 - 8.0).astype(np.int32)  # cell centres, 4-bit subpixel
            cv2.fillPoly(mask, [pts.reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=4)
        return mask.astype(bool)

    def in_water(self, x: float, y: float, zones: Optional[Sequence[str]] = None) -> bool:
        for z in select_water_zones(self, zones):
            if point_in_polygon(x, y, z.polygon):
                return True
        return False

    def circle_blocked(self, x: float, y: float, r: float) -> bool:
        """Does a circle of radius r (m) at (x, y) overlap a cage row or leave the house?"""
        if x < r or y < r or x > self.length - r or y > self.width - r:
            return True
        for row in self.rows:
            dx = max(row.x_min - x, 0.0, x - row.x_max)
            dy = max(row.y_min - y, 0.0, y - row.y_max)
            if dx * dx + dy * dy < r * r:
                return True
        return False


def select_water_zones(world: World, zones: Optional[Sequence[str]]) -> List[WaterZone]:
    if zones is None or len(zones) == 0:
        return list(world.water_zones)
    return [z for z in world.water_zones if any(z.name.startswith(p) for p in zones)]


def point_in_polygon(x: float, y: float, poly: np.ndarray) -> bool:
    inside = False
    n = len(poly)
    j = n - 1
    for i in range(n):
        xi, yi = poly[i]
        xj, yj = poly[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi + 1e-300) + xi:
            inside = not inside
        j = i
    return inside


def build_faces(world: World) -> Faces:
    cols: Dict[str, list] = {k: [] for k in ("axis", "c", "a0", "a1", "height", "normal", "kind", "row",
                                             "depth")}

    def add(axis, c, a0, a1, h, n, kind, row, depth):
        for k, v in zip(cols, (axis, c, a0, a1, h, n, kind, row, depth)):
            cols[k].append(v)

    for i, r in enumerate(world.rows):
        d = r.y_max - r.y_min
        add(1, r.y_min, r.x_min, r.x_max, r.height, -1, KIND_CAGE, i, d)
        add(1, r.y_max, r.x_min, r.x_max, r.height, +1, KIND_CAGE, i, d)
        add(0, r.x_min, r.y_min, r.y_max, r.height, -1, KIND_CAGE_END, i, r.x_max - r.x_min)
        add(0, r.x_max, r.y_min, r.y_max, r.height, +1, KIND_CAGE_END, i, r.x_max - r.x_min)
    H, L, W = world.ceiling_height, world.length, world.width
    add(1, 0.0, 0.0, L, H, +1, KIND_WALL, -1, 0.0)
    add(1, W, 0.0, L, H, -1, KIND_WALL, -1, 0.0)
    add(0, 0.0, 0.0, W, H, +1, KIND_WALL, -1, 0.0)
    add(0, L, 0.0, W, H, -1, KIND_WALL, -1, 0.0)
    dt = {"axis": np.int8, "normal": np.int8, "kind": np.int8, "row": np.int32}
    return Faces(**{k: np.asarray(v, dtype=dt.get(k, np.float64)) for k, v in cols.items()})


def cast_2d(faces: Faces, ox: float, oy: float, angles: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Plan-view ray cast. Returns (range, face index) of the first face hit per angle.

    Exact for axis-aligned faces; faces are infinitely tall here (callers check the
    height).  A ray that hits nothing (cannot happen inside the closed house) gets
    range inf and face -1.
    """
    ca = np.cos(angles)[:, None]
    sa = np.sin(angles)[:, None]
    ax = faces.axis[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ax == 0, (faces.c[None, :] - ox) / ca, (faces.c[None, :] - oy) / sa)
        other = np.where(ax == 0, oy + t * sa, ox + t * ca)
    ok = (t > 1e-9) & (other >= faces.a0[None, :] - 1e-9) & (other <= faces.a1[None, :] + 1e-9)
    t = np.where(ok, t, np.inf)
    fid = np.argmin(t, axis=1)
    rng = t[np.arange(t.shape[0]), fid]
    fid = np.where(np.isfinite(rng), fid, -1)
    return rng, fid


# ----------------------------------------------------------------------------- loading

def _resolve_house(name_or_path: str) -> str:
    if os.path.isfile(name_or_path):
        return os.path.abspath(name_or_path)
    cand = os.path.join(HOUSE_DIR, name_or_path)
    for p in (cand, cand + ".yaml"):
        if os.path.isfile(p):
            return p
    raise SimConfigError("no house file %r (looked in %s)" % (name_or_path, HOUSE_DIR))


def _req(d: dict, key: str, where: str):
    if key not in d:
        raise SimConfigError("%s: missing key %r" % (where, key))
    return d[key]


def _strict(d: dict, allowed: Sequence[str], where: str) -> None:
    extra = sorted(set(d) - set(allowed))
    if extra:
        raise SimConfigError("%s: unknown key(s) %s" % (where, extra))


def load_world(name_or_path: str = "default_house") -> World:
    """Load a house from ``config/houses/<name>.yaml`` or a path."""
    path = _resolve_house(name_or_path)
    with open(path) as f:
        d = yaml.safe_load(f)
    return world_from_dict(d, source=path)


def world_from_dict(d: dict, source: str = "<dict>") -> World:
    w = source
    _strict(d, ("name", "length", "width", "ceiling_height", "row_defaults", "rows", "cross_aisles",
                "windows", "sun", "lights", "water_zones", "cage", "floor", "description"), w)
    L = float(_req(d, "length", w))
    W = float(_req(d, "width", w))
    H = float(_req(d, "ceiling_height", w))
    if not (L > 0 and W > 0 and H > 0):
        raise SimConfigError("%s: length, width, ceiling_height must be > 0" % w)
    rd = d.get("row_defaults", {}) or {}
    _strict(rd, ("x_min", "x_max", "height"), w + ".row_defaults")
    cross = [(float(c["x_min"]), float(c["x_max"])) for c in (d.get("cross_aisles") or [])]
    cross.sort()
    rows: List[CageRow] = []
    for i, r in enumerate(_req(d, "rows", w)):
        wr = "%s.rows[%d]" % (w, i)
        _strict(r, ("name", "y_min", "y_max", "x_min", "x_max", "height"), wr)
        x0 = float(r.get("x_min", rd.get("x_min", 0.0)))
        x1 = float(r.get("x_max", rd.get("x_max", L)))
        h = float(r.get("height", rd.get("height", 1.9)))
        y0, y1 = float(_req(r, "y_min", wr)), float(_req(r, "y_max", wr))
        if not (0 <= x0 < x1 <= L and 0 <= y0 < y1 <= W and 0 < h <= H):
            raise SimConfigError("%s: row outside the house or empty" % wr)
        name = str(r.get("name", "row%d" % i))
        # split by cross aisles
        segs = [(x0, x1)]
        for c0, c1 in cross:
            nsegs = []
            for a, b in segs:
                if c1 <= a or c0 >= b:
                    nsegs.append((a, b))
                    continue
                if c0 > a:
                    nsegs.append((a, c0))
                if c1 < b:
                    nsegs.append((c1, b))
            segs = nsegs
        for k, (a, b) in enumerate(segs):
            rows.append(CageRow("%s_%d" % (name, k), a, b, y0, y1, h))
    # aisles between consecutive distinct rows (by y)
    ybands = sorted({(r.y_min, r.y_max, r.name.rsplit("_", 1)[0]) for r in rows})
    for (a0, a1, _), (b0, b1, _) in zip(ybands, ybands[1:]):
        if b0 < a1 - 1e-9:
            raise SimConfigError("%s: cage rows overlap in y (%.3f-%.3f and %.3f-%.3f)" % (w, a0, a1, b0, b1))
    aisles: List[Aisle] = []
    for k, ((a0, a1, an), (b0, b1, bn)) in enumerate(zip(ybands, ybands[1:])):
        xs = [r for r in rows if r.name.startswith(an + "_") or r.name.startswith(bn + "_")]
        aisles.append(Aisle(k, a1, b0, min(r.x_min for r in xs), max(r.x_max for r in xs), bn, an))

    windows: List[Window] = []
    wd = d.get("windows") or {}
    if wd:
        _strict(wd, ("wall", "x_start", "x_end", "spacing", "width", "z_min", "z_max", "list"), w + ".windows")
        wall = wd.get("wall", "south")
        if wall not in ("south", "north"):
            raise SimConfigError("%s.windows.wall must be south or north" % w)
        if "list" in wd:
            for it in wd["list"]:
                windows.append(Window(float(it["x_min"]), float(it["x_max"]), float(it["z_min"]),
                                      float(it["z_max"]), wall))
        else:
            xw = float(wd["x_start"])
            while xw <= float(wd["x_end"]) + 1e-9:
                hw = 0.5 * float(wd["width"])
                windows.append(Window(xw - hw, xw + hw, float(wd["z_min"]), float(wd["z_max"]), wall))
                xw += float(wd["spacing"])
    sd = d.get("sun") or {"elevation_deg": 30.0, "azimuth_deg": 0.0}
    el, az = math.radians(float(sd["elevation_deg"])), math.radians(float(sd["azimuth_deg"]))
    wall_sign = -1.0 if (not windows or windows[0].wall == "south") else 1.0
    sun = np.array([math.sin(az) * math.cos(el), wall_sign * math.cos(az) * math.cos(el), math.sin(el)])

    lamps: List[Lamp] = []
    ld = d.get("lights") or {}
    if ld:
        _strict(ld, ("height", "spacing", "x_start", "x_end", "length", "over", "list"), w + ".lights")
        z = float(ld.get("height", H - 0.2))
        ln = float(ld.get("length", 1.2))
        ys: List[float] = []
        over = ld.get("over", ["aisles"])
        if "aisles" in over:
            ys += [a.y_c for a in aisles]
        if "passages" in over and rows:
            ys += [0.5 * min(r.y_min for r in rows), 0.5 * (max(r.y_max for r in rows) + W)]
        xl = float(ld.get("x_start", 2.0))
        while xl <= float(ld.get("x_end", L - 2.0)) + 1e-9:
            for y in ys:
                lamps.append(Lamp(xl, y, z, ln))
            xl += float(ld.get("spacing", 4.0))
        for it in ld.get("list", []) or []:
            lamps.append(Lamp(float(it["x"]), float(it["y"]), float(it.get("z", z)), float(it.get("length", ln))))

    zones = []
    for i, zd in enumerate(d.get("water_zones") or []):
        poly = np.asarray(zd["polygon"], dtype=np.float64)
        if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
            raise SimConfigError("%s.water_zones[%d]: polygon needs >= 3 xy points" % (w, i))
        zones.append(WaterZone(str(zd.get("name", "water%d" % i)), poly))

    cage = CageLook(**(d.get("cage") or {}))
    fd = dict(d.get("floor") or {})
    if "color_bgr" in fd:
        fd["color_bgr"] = tuple(float(v) for v in fd["color_bgr"])
    floor = FloorLook(**fd)
    return World(str(d.get("name", "house")), L, W, H, rows, aisles, cross, windows, sun, lamps, zones,
                 cage, floor, source=source)


# ----------------------------------------------------------------------------- map export

def occupancy_grid(world: World, res: float = 0.05, interior: str = "unknown") -> np.ndarray:
    """map_server-style grid, row 0 = lowest y (flip for the PGM). 0 free, 100 occ, -1 unknown.

    Walls and every face of a cage row are occupied: every cell whose centre lies within
    half a cell of the face (two cells when the face runs along a cell boundary, as all
    faces of the default house do). A likelihood field measures distances between cell
    centres, so a face rasterised only into the cell behind it reads res/2 too deep; a
    SLAM map built from scans of the face spreads its hits over the cells on both sides.
    That half cell (2.5 cm) used to bias the localizer towards the nearer cage row.
    A row's interior is ``interior`` ('unknown', 'occupied' or 'free'): a laser sees into
    wire-mesh rows only partly, so a real SLAM map leaves it unknown.
    """
    nx = int(round(world.length / res))
    ny = int(round(world.width / res))
    g = np.zeros((ny, nx), np.int8)

    def cells(a0, a1, n):
        i0 = int(math.floor(a0 / res + 1e-6))
        i1 = int(math.ceil(a1 / res - 1e-6))
        return max(0, i0), min(n, i1)

    def face_cells(a, n):
        """Indices of the cells whose centre is within res/2 of the coordinate a."""
        lo = int(math.ceil(a / res - 1.0 - 1e-6))
        hi = int(math.floor(a / res + 1e-6))
        return max(0, lo), min(n - 1, hi) + 1

    val = {"unknown": -1, "occupied": 100, "free": 0}[interior]
    for r in world.rows:
        i0, i1 = cells(r.y_min, r.y_max, ny)
        j0, j1 = cells(r.x_min, r.x_max, nx)
        g[i0:i1, j0:j1] = val
        for y in (r.y_min, r.y_max):
            a, b = face_cells(y, ny)
            g[a:b, j0:j1] = 100
        for x in (r.x_min, r.x_max):
            a, b = face_cells(x, nx)
            g[i0:i1, a:b] = 100
    g[0, :] = 100
    g[-1, :] = 100
    g[:, 0] = 100
    g[:, -1] = 100
    return g


def export_map(world: World, out_dir: str, name: Optional[str] = None, res: float = 0.05,
               interior: str = "unknown") -> str:
    """Write ``<name>.pgm`` + ``<name>.yaml`` (map_server format) into out_dir; return the yaml path.

    Origin (0, 0, 0) = the house's south-west floor corner (CONVENTIONS.md).
    """
    os.makedirs(out_dir, exist_ok=True)
    name = name or world.name
    g = occupancy_grid(world, res, interior)
    img = np.full(g.shape, 205, np.uint8)
    img[g == 0] = 254
    img[g == 100] = 0
    img = img[::-1]  # PGM row 0 is the top (largest y)
    pgm = os.path.join(out_dir, name + ".pgm")
    with open(pgm, "wb") as f:
        f.write(b"P5\n# composite_nav.sim %s\n%d %d\n255\n" % (world.name.encode(), img.shape[1], img.shape[0]))
        f.write(img.tobytes())
    yml = os.path.join(out_dir, name + ".yaml")
    with open(yml, "w") as f:
        f.write("image: %s.pgm\nresolution: %.3f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n" % (name, res))
    return yml
