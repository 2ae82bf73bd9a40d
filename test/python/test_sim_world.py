"""World geometry, scenarios and the map_server export (composite_nav.sim)."""
import os
import sys

import numpy as np
import pytest
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import SimConfigError, export_map, list_scenarios, load_scenario, load_world  # noqa: E402
from composite_nav.sim.world import occupancy_grid  # noqa: E402


def test_default_house_layout():
    w = load_world("default_house")
    assert 30.0 <= w.length <= 40.0
    assert len(w.aisles) >= 3
    for a in w.aisles:
        assert 1.0 - 1e-9 <= a.width <= 1.4 + 1e-9
    assert w.cross_aisles and w.windows and w.lamps and w.water_zones
    # rows are split by the cross aisle, and the faces of every row segment exist
    assert len(w.rows) == 2 * len({r.name.rsplit("_", 1)[0] for r in w.rows})
    assert len(w.faces) == 4 * len(w.rows) + 4


def test_nav_lines_follow_conventions():
    for name in list_scenarios():
        sc = load_scenario(name)
        for leg in sc.route:
            sign = 1.0 if leg.end[0] > leg.start[0] else -1.0
            side = 1.0 if leg.line == "left" else -1.0
            assert leg.line_y == pytest.approx(leg.aisle_y_c + sign * side * leg.aisle_width / 6.0)
            # the scenario start pose is on the first line, facing along it
    sc = load_scenario("nominal")
    x, y, yaw = sc.start_pose
    assert y == pytest.approx(sc.route[0].line_y) and yaw == pytest.approx(0.0)
    assert sc.route[0].lateral_offset(x, y + 0.1) == pytest.approx(0.1)  # + = left of the line


def test_required_scenarios_exist_and_scale():
    names = list_scenarios()
    for n in ("nominal", "strong_light", "waterlogged", "mixed_house"):
        assert n in names
    assert load_scenario("strong_light").glare.intensity > 0 == load_scenario("nominal").glare.intensity
    assert load_scenario("waterlogged").water.enabled and not load_scenario("nominal").water.enabled
    assert len(load_scenario("mixed_house").route) >= 2
    sc = load_scenario("strong_light", overrides={"glare.intensity": 3.5, "water.phantom_prob": 0.2})
    assert sc.glare.intensity == 3.5 and sc.water.phantom_prob == 0.2


def test_bad_config_is_rejected(tmp_path):
    with pytest.raises(SimConfigError):
        load_scenario("nominal", overrides={"glare.intensityy": 1.0})
    with pytest.raises(SimConfigError):
        load_scenario("nominal", overrides={"water.dropout_prob": 1.5})
    with pytest.raises(SimConfigError):
        load_scenario("no_such_scenario")


def _read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = []
    i = 0
    while len(parts) < 4:
        j = data.index(b"\n", i)
        line = data[i:j]
        i = j + 1
        if line.startswith(b"#"):
            continue
        parts += line.split()
    w, h = int(parts[1]), int(parts[2])
    return np.frombuffer(data[i:i + w * h], np.uint8).reshape(h, w)


def test_export_map(tmp_path):
    w = load_world("default_house")
    yml = export_map(w, str(tmp_path))
    meta = yaml.safe_load(open(yml))
    assert meta["resolution"] == pytest.approx(0.05)
    assert meta["origin"] == [0.0, 0.0, 0.0]
    img = _read_pgm(os.path.join(str(tmp_path), meta["image"]))
    assert img.shape == (int(round(w.width / 0.05)), int(round(w.length / 0.05)))
    assert os.path.getsize(os.path.join(str(tmp_path), meta["image"])) < 300000

    def px(x, y):  # PGM row 0 = top = largest y
        return img[img.shape[0] - 1 - int(y / 0.05), int(x / 0.05)]

    a = w.aisles[1]
    assert px(10.0, a.y_c) == 254  # aisle free
    assert px(10.0, a.y_min - 0.025) == 0  # right row's aisle face occupied
    assert px(10.0, a.y_max + 0.025) == 0  # left row's aisle face occupied
    # The faces run along cell boundaries: both cells next to a face are occupied, so the
    # occupied band is centred on the face (a likelihood field measures from cell centres).
    assert px(10.0, a.y_min + 0.025) == 0 and px(10.0, a.y_max - 0.025) == 0
    assert px(10.0, a.y_min + 0.075) == 254 and px(10.0, a.y_max - 0.075) == 254
    assert px(18.0, a.y_c) == 254 and px(18.0, a.y_min - 0.5) == 254  # cross aisle
    assert px(0.01, 5.0) == 0 and px(35.99, 5.0) == 0  # end walls
    g = occupancy_grid(w, interior="occupied")
    assert g[int((a.y_min - 0.5) / 0.05), int(10.0 / 0.05)] == 100


def test_occupied_band_centred_on_faces():
    """The centre of the occupied cells of each cage-row face lies on the face: exactly for
    a face on a cell boundary (the old export put it half a cell, 2.5 cm, behind the face),
    within half a cell for a face inside a cell (rows moved by a third of a cell)."""
    import dataclasses
    w = load_world("default_house")
    res = 0.05
    for shift in (0.0, res / 3.0):
        rows = [dataclasses.replace(r, y_min=r.y_min + shift, y_max=r.y_max + shift) for r in w.rows]
        g = occupancy_grid(dataclasses.replace(w, rows=rows), res, interior="free")
        col = g[:, int(10.0 / res)] == 100
        for r in rows:
            for face in (r.y_min, r.y_max):
                i = int(face / res)
                idx = [k for k in range(i - 2, i + 3) if col[k]]
                centre = float(np.mean((np.array(idx) + 0.5) * res))
                if shift == 0.0:
                    assert centre == pytest.approx(face, abs=1e-9), (face, idx)
                else:
                    assert abs(centre - face) < res / 2, (face, idx)


def test_waterlogged_wide_stages_the_paper_row_in_a_wide_aisle():
    """Table I's waterlogged row: aisle 1 of its own house, 2.2 m wide, the same water shapes
    under the right navigation line, and clearance for the paper's laser-only MDev (0.325 m)
    plus the Jackal's half width between that line and either cage row."""
    wide, narrow = load_scenario("waterlogged_wide"), load_scenario("waterlogged")
    leg = wide.route[0]
    a = wide.world.aisle(leg.aisle)
    assert a.width == pytest.approx(2.2) and leg.aisle_width == pytest.approx(2.2)
    assert min(leg.line_y - a.y_min, a.y_max - leg.line_y) >= 0.325 + 0.22
    nleg = narrow.route[0]
    na = narrow.world.aisle(nleg.aisle)
    assert min(nleg.line_y - na.y_min, na.y_max - nleg.line_y) < 0.325 + 0.22  # why it needed one
    # the water lies where the robot drives, as much of the line as in the narrow aisle
    def wet_share(sc, leg):
        xs = np.linspace(leg.start[0], leg.end[0], 400)
        return np.mean([sc.world.in_water(x, leg.line_y + dy, sc.water.zones) for x in xs for dy in (-0.2, 0.0, 0.2)])
    ws, ns = wet_share(wide, leg), wet_share(narrow, nleg)
    assert ws > 0.1 and ws == pytest.approx(ns, abs=0.1)
    assert wide.robot.wet_yaw_disturbance > narrow.robot.wet_yaw_disturbance > 0
