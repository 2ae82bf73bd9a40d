"""The generated house family (composite_nav.sim.house_gen, doc/HOUSE_FAMILY.md): determinism
per seed, every draw inside its documented range (checked on the loaded houses too, not only
on what the generator says it drew), routes inside the aisles and clear of the cages, each
kind with its effect, the family: scenario names, and the benchmark's verdicts."""
import copy
import math
import os

import numpy as np
import pytest

from composite_nav import _core  # noqa: F401  (required: routes are parsed by the core)
from composite_nav.sim import Simulator, load_scenario  # noqa: E402
from composite_nav.sim import house_gen as g  # noqa: E402
from composite_nav.sim.appearance import sun_visibility  # noqa: E402
from composite_nav.sim.params import SimConfigError  # noqa: E402
from composite_nav.sim.world import world_from_dict  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
SEEDS = range(40)
FOOTPRINT = 0.22  # m, the simulator's robot footprint radius (RobotParams)


def lo(name):
    return g.RANGES[name][0]


def hi(name):
    return g.RANGES[name][1]


def test_same_seed_same_house_and_scenario():
    for kind in g.KINDS:
        a = g.generate_scenario(7, kind)
        b = g.generate_scenario(7, kind)
        assert a == b
        assert g.draws(7, kind) == g.draws(7, kind)


def test_seeds_differ_and_the_house_does_not_depend_on_the_kind():
    houses = [g.generate_house(s) for s in range(10)]
    assert len({repr(h) for h in houses}) == 10
    for s in (0, 5):
        ref = g.generate_house(s)
        for kind in g.KINDS:
            h, _ = g.generate_scenario(s, kind)
            h = dict(h)
            h.pop("sun")
            r = dict(ref)
            r.pop("sun")
            assert h == r, kind


def test_every_draw_inside_its_documented_range():
    for s in SEEDS:
        for kind in g.KINDS:
            assert g.check_ranges(g.draws(s, kind)) == [], (s, kind)


def test_the_range_check_can_fail():
    v = g.draws(3, "wet")
    assert g.check_ranges(v) == []
    bad = copy.deepcopy(v)
    bad["aisle_width"].append(hi("aisle_width") + 0.01)
    bad["undocumented"] = [1.0]
    msgs = g.check_ranges(bad)
    assert len(msgs) == 2 and "aisle_width" in msgs[0] + msgs[1]


def test_loaded_houses_inside_the_ranges():
    """The World the simulator builds, measured, not the generator's record of its draws."""
    for s in SEEDS:
        h = g.generate_house(s)
        w = world_from_dict(h)
        bands = sorted({(r.y_min, r.y_max) for r in w.rows})
        assert lo("rows") <= len(bands) <= hi("rows")
        assert len(w.aisles) == len(bands) - 1
        for a in w.aisles:
            assert lo("aisle_width") - 1e-9 <= a.width <= hi("aisle_width") + 1e-9
        for y0, y1 in bands:
            assert lo("row_depth") - 1e-9 <= y1 - y0 <= hi("row_depth") + 1e-9
        assert lo("cross_aisles") <= len(w.cross_aisles) <= hi("cross_aisles")
        for c0, c1 in w.cross_aisles:
            assert lo("cross_aisle_width") - 1e-9 <= c1 - c0 <= hi("cross_aisle_width") + 1e-9
        for r in w.rows:
            assert r.x_max - r.x_min >= lo("row_segment_min") - 1e-9
            assert lo("cage_top_clearance") - 1e-9 <= w.ceiling_height - r.height <= hi("cage_top_clearance") + 1e-9
        assert lo("ceiling_height") <= w.ceiling_height <= hi("ceiling_height")
        assert lo("tiers") <= w.cage.tiers <= hi("tiers")
        assert lo("floor_albedo") <= w.floor.albedo <= hi("floor_albedo")
        assert lo("bird_density") <= w.cage.bird_density <= hi("bird_density")
        x_rows = min(r.x_min for r in w.rows), max(r.x_max for r in w.rows)
        assert lo("end_aisle") - 1e-9 <= x_rows[0] <= hi("end_aisle") + 1e-9
        assert lo("end_aisle") - 1e-9 <= w.length - x_rows[1] <= hi("end_aisle") + 1e-9
        assert lo("side_passage") - 1e-9 <= bands[0][0] <= hi("side_passage") + 1e-9
        assert lo("side_passage") - 1e-9 <= w.width - bands[-1][1] <= hi("side_passage") + 1e-9
        assert w.windows and all(w.windows[0].wall == x.wall for x in w.windows)
        for x in w.windows:
            assert lo("window_width") - 1e-9 <= x.x_max - x.x_min <= hi("window_width") + 1e-9
            assert 0 < x.x_min and x.x_max < w.length and x.z_max < w.ceiling_height
        assert w.lamps and all(l.z < w.ceiling_height for l in w.lamps)
        wet_aisles = {z.name.split("_")[0] for z in w.water_zones}
        assert lo("wet_aisles") <= len(wet_aisles) <= hi("wet_aisles")


def test_the_doc_prints_the_ranges_table():
    with open(os.path.join(ROOT, "doc", "HOUSE_FAMILY.md")) as f:
        doc = f.read()
    assert g.ranges_markdown() in doc


def _aisle_of(world, y):
    for a in world.aisles:
        if a.y_min < y < a.y_max:
            return a
    return None


def _clear_of_rows(world, x, y, r):
    """The simulator's own collision rule (World.circle_blocked), so a route it would crash on fails."""
    return not world.circle_blocked(x, y, r)


def _route_points(sc, step=0.05):
    """Points along the expanded route the navigator drives (navigation lines and transits)."""
    from composite_nav import _core
    pts = []
    for leg in _core.expand_route(sc.route_spec, 1.0 / 3.0):
        p = _core.leg_path(leg, 1.0 / 3.0)
        n = max(2, int(math.hypot(p.x1 - p.x0, p.y1 - p.y0) / step) + 1)
        for f in np.linspace(0.0, 1.0, n):
            pts.append((leg.kind, p.x0 + f * (p.x1 - p.x0), p.y0 + f * (p.y1 - p.y0)))
    return pts


def test_routes_stay_in_the_aisles_and_clear_of_the_cages():
    from composite_nav import _core
    for s in range(25):
        for kind in g.KINDS:
            sc = load_scenario(g.scenario_name(kind, s))
            w = sc.world
            for leg_kind, x, y in _route_points(sc):
                assert _clear_of_rows(w, x, y, FOOTPRINT), (s, kind, x, y)
                if leg_kind == _core.LegKind.Aisle:
                    a = _aisle_of(w, y)
                    assert a is not None, (s, kind, y)
                    assert a.y_min + FOOTPRINT < y < a.y_max - FOOTPRINT
                    # inside a row segment on both sides (not in a cross aisle or past the row end)
                    for yy in (a.y_min - 0.01, a.y_max + 0.01):
                        assert any(r.x_min <= x <= r.x_max and r.y_min <= yy <= r.y_max for r in w.rows), (s, kind, x)
            for leg in sc.route:
                assert lo("mixed_leg_length") - 1e-6 <= leg.length <= hi("leg_length") + 1e-6


def test_the_route_checker_catches_a_leg_through_a_cage_row():
    sc = load_scenario(g.scenario_name("dry", 2))
    w = sc.world
    r = w.rows[0]
    assert not _clear_of_rows(w, 0.5 * (r.x_min + r.x_max), 0.5 * (r.y_min + r.y_max), FOOTPRINT)
    assert not _clear_of_rows(w, 0.5 * (r.x_min + r.x_max), r.y_max + 0.1, FOOTPRINT)


def _leg_floor(sc, leg, n=200):
    a = sc.world.aisle(leg.aisle)
    xs = np.linspace(min(leg.start[0], leg.end[0]), max(leg.start[0], leg.end[0]), n)
    ys = np.linspace(a.y_min + 0.05, a.y_max - 0.05, 9)
    X, Y = np.meshgrid(xs, ys)
    return np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)


def _sun_lit_fraction(sc, leg):
    pts = _leg_floor(sc, leg)
    lit, _ = sun_visibility(sc.world, pts, np.tile([0.0, 0.0, 1.0], (len(pts), 1)))
    return float((lit > 0).mean())


def _wet_fraction(sc, leg):
    m = sc.world.water_mask(0.05, sc.water.zones) if sc.water.enabled else None
    if m is None:
        return 0.0
    pts = _leg_floor(sc, leg)
    i = np.clip((pts[:, 1] / 0.05).astype(int), 0, m.shape[0] - 1)
    j = np.clip((pts[:, 0] / 0.05).astype(int), 0, m.shape[1] - 1)
    return float(m[i, j].mean())


def test_each_kind_has_its_effect():
    dry_lamps = []
    for s in range(12):
        sc = {k: load_scenario(g.scenario_name(k, s)) for k in g.KINDS}
        d, sl, wet, dim, mx = (sc[k] for k in g.KINDS)
        # dry: overcast, no water
        assert d.glare.intensity == 0 and not d.water.enabled and d.robot.wet_yaw_disturbance == 0
        assert _wet_fraction(d, d.route[0]) == 0
        dry_lamps.append(d.lighting.lamp_intensity)
        # strong light: sun on the floor of its aisle, which is the one beside the windows
        assert sl.glare.intensity >= lo("glare_intensity") and not sl.water.enabled
        frac = _sun_lit_fraction(sl, sl.route[0])
        assert frac > 0.1, (s, frac)
        wall = sl.world.windows[0].wall
        win_aisle = 0 if wall == "south" else len(sl.world.aisles) - 1
        assert sl.route[0].aisle == win_aisle
        # wet: water on the leg's aisle, odometry slip and yaw disturbance on water
        assert wet.water.enabled and wet.glare.intensity == 0
        assert _wet_fraction(wet, wet.route[0]) > 0.03, s
        assert wet.robot.wet_yaw_disturbance > 0 and wet.odom.wet_slip_scale >= lo("wet_slip_scale")
        # dim: weaker lamps and ambient than any day-time draw
        assert dim.lighting.lamp_intensity < lo("lamp_intensity")
        assert dim.lighting.ambient < lo("ambient")
        assert dim.glare.intensity == 0 and not dim.water.enabled
        # mixed: a sunny window aisle, a transit, a wet aisle
        assert len(mx.route) == 2 and len(mx.route_spec) == 3
        assert mx.route[0].aisle == win_aisle and _sun_lit_fraction(mx, mx.route[0]) > 0.1
        assert mx.route[1].aisle != win_aisle and _wet_fraction(mx, mx.route[1]) > 0.03
        assert _wet_fraction(mx, mx.route[0]) == 0
    assert min(dry_lamps) >= lo("lamp_intensity")


def test_the_effect_checks_can_fail():
    """The sun test of a dry scenario reads zero, the water test of a dry one too."""
    d = load_scenario(g.scenario_name("dry", 4))
    assert _wet_fraction(d, d.route[0]) == 0.0
    sl = load_scenario(g.scenario_name("strong_light", 4))
    assert _sun_lit_fraction(sl, sl.route[0]) > 0.1
    # the same house and sun, but the aisle farthest from the windows, behind every row
    far = sl.world.aisles[-1 if sl.world.windows[0].wall == "south" else 0]
    leg = copy.copy(sl.route[0])
    leg.aisle = far.index
    assert _sun_lit_fraction(sl, leg) < _sun_lit_fraction(sl, sl.route[0])


def test_wet_scans_are_corrupted_and_dry_ones_are_not():
    for s in (1, 2):
        wet = load_scenario(g.scenario_name("wet", s))
        dry = load_scenario(g.scenario_name("dry", s))
        for sc, expect in ((wet, True), (dry, False)):
            sim = Simulator(sc, seed=s, render=False)
            leg = sc.route[0]
            flagged = 0
            for f in np.linspace(0.1, 0.9, 9):
                x = leg.start[0] + f * (leg.end[0] - leg.start[0])
                sim.cast_scan((x, leg.line_y, leg.direction))
                flagged += int(np.isin(sim.laser_sim.last_flags, (2, 3)).sum())
            assert (flagged > 0) == expect, (s, expect, flagged)


def test_family_names_load_and_simulate():
    sc = load_scenario("family:wet:3")
    assert sc.name == "family_wet_3" and sc.route_source == "<inline>"
    sim = Simulator(sc, seed=0)
    s = sim.step(0.3, 0.0, 0.1)
    assert s.images and s.scans
    with pytest.raises(SimConfigError):
        load_scenario("family:flooded:3")
    with pytest.raises(SimConfigError):
        load_scenario("family:wet:x")
    with pytest.raises(SimConfigError):
        load_scenario("family:wet")


def test_written_files_are_the_same_scenario(tmp_path):
    p = g.write_files(5, "mixed", str(tmp_path))
    a = load_scenario(p["scenario"])
    b = load_scenario("family:mixed:5")
    assert a.world.length == b.world.length and a.world.width == b.world.width
    assert [(r.y_min, r.y_max, r.x_min, r.x_max) for r in a.world.rows] == \
        [(r.y_min, r.y_max, r.x_min, r.x_max) for r in b.world.rows]
    assert len(a.world.water_zones) == len(b.world.water_zones)
    assert np.allclose(a.world.sun_dir, b.world.sun_dir)
    assert [(l.start, l.end, l.line) for l in a.route] == [(l.start, l.end, l.line) for l in b.route]
    assert a.params_dict() == b.params_dict()


# ----------------------------------------------------------------------------- benchmark verdicts

def _row(kind, house, mode, rmse, finished=True, collisions=0):
    return {"kind": kind, "house": house, "mode": mode, "rmse_m": rmse, "finished": finished,
            "collisions": collisions}


def test_verdict_by_construction():
    from composite_nav.nav.family import aggregate, run_verdict
    v, l = _row("dry", 1, "vision_only", 0.020), _row("dry", 1, "laser_only", 0.010)
    # better single 0.010: the limit is 0.010 + max(0.0015, 0.0015) = 0.0115
    assert run_verdict(_row("dry", 1, "fusion", 0.0114), [v, l])[0]
    assert not run_verdict(_row("dry", 1, "fusion", 0.0116), [v, l])[0]
    # 15 % dominates above 1 cm: best 0.040 -> limit 0.046
    v2, l2 = _row("dry", 1, "vision_only", 0.040), _row("dry", 1, "laser_only", 0.050)
    assert run_verdict(_row("dry", 1, "fusion", 0.0459), [v2, l2])[0]
    assert not run_verdict(_row("dry", 1, "fusion", 0.0461), [v2, l2])[0]
    # an unfinished single mode is not the better one; an unfinished fusion fails
    v3 = _row("dry", 1, "vision_only", 0.001, finished=False)
    ok, best, _ = run_verdict(_row("dry", 1, "fusion", 0.011), [v3, l])
    assert ok and best == 0.010
    assert not run_verdict(_row("dry", 1, "fusion", 0.001, finished=False), [v, l])[0]
    assert not run_verdict(_row("dry", 1, "fusion", 0.001, collisions=3), [v, l])[0]
    rows = [_row("wet", 1, "fusion", 0.010), _row("wet", 1, "vision_only", 0.012), _row("wet", 1, "laser_only", 0.030),
            _row("wet", 2, "fusion", 0.030), _row("wet", 2, "vision_only", 0.020), _row("wet", 2, "laser_only", 0.031)]
    per, kinds = aggregate(rows)
    assert [p["pass"] for p in per] == [True, False]
    k = kinds[0]
    assert k["fusion_mean_rmse_m"] == pytest.approx(0.020) and k["vision_only_mean_rmse_m"] == pytest.approx(0.016)
    assert k["best_single_mean_rmse_m"] == pytest.approx(0.016)
    assert not k["mean_ok"] and not k["pass"] and k["houses_passed"] == 1


def test_merge_aggregates_separate_runs_as_one(tmp_path):
    """--merge: houses run in two outputs give the verdicts of one run over all of them."""
    from composite_nav.nav import family

    def full(r):
        r = dict(r, variant="improved", mae_m=r["rmse_m"], mdev_m=r["rmse_m"], ang_rmse_rad=0.001, route_done=True,
                 ended="done", end_short_m=0.1, samples=300, duration_s=20.0, wall_s=5.0, last_phase="Done",
                 last_reason="route complete")
        return r
    first = [full(_row("wet", 1, "fusion", 0.010)), full(_row("wet", 1, "vision_only", 0.012)),
             full(_row("wet", 1, "laser_only", 0.030))]
    second = [full(_row("wet", 2, "fusion", 0.030)), full(_row("wet", 2, "vision_only", 0.020)),
              full(_row("wet", 2, "laser_only", 0.031, finished=False))]
    for name, rows in (("a", first), ("b", second)):
        (tmp_path / name).mkdir()
        per, kinds = family.aggregate(rows)
        family._write_outputs(str(tmp_path / name), rows, per, kinds)
    assert family.main(["--merge", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "m")]) == 0
    merged = family.read_runs(str(tmp_path / "m" / "family_runs.csv"))
    assert len(merged) == 6 and merged[5]["finished"] is False and merged[5]["house"] == 2
    per, kinds = family.aggregate(first + second)
    import csv
    got = list(csv.DictReader(open(tmp_path / "m" / "family_kinds.csv")))
    assert len(got) == 1 and int(got[0]["houses"]) == 2 and int(got[0]["houses_passed"]) == kinds[0]["houses_passed"] == 1
    assert float(got[0]["fusion_mean_rmse_m"]) == pytest.approx(kinds[0]["fusion_mean_rmse_m"], abs=1e-6)
    assert got[0]["pass"] == "False"
    # the same run twice is refused
    with pytest.raises(SystemExit):
        family.main(["--merge", str(tmp_path / "a"), str(tmp_path / "a"), "--out", str(tmp_path / "m2")])


def test_worst_houses_by_construction():
    from composite_nav.nav.family import worst_houses
    per = [{"kind": "dry", "house": 1, "pass": True, "excess": 0.10},
           {"kind": "dry", "house": 2, "pass": False, "excess": 0.20},
           {"kind": "wet", "house": 1, "pass": False, "excess": float("nan")},  # fusion did not finish
           {"kind": "wet", "house": 2, "pass": True, "excess": 0.50}]
    assert [(p["kind"], p["house"]) for p in worst_houses(per, 3)] == [("wet", 1), ("dry", 2), ("wet", 2)]
    assert worst_houses(per, 0) == []


def test_family_overrides_are_checked(tmp_path):
    from composite_nav.nav import family
    for flag, good in (("--nav", "noise_estimation"), ("--vision", "decimation"), ("--loc", "likelihood_power")):
        for bad in ("no_such_parameter=1", good, good + "=on"):
            with pytest.raises(SystemExit):
                family.main([flag, bad, "--out", str(tmp_path), "--no-progress"])
    assert not (tmp_path / "family_runs.csv").exists()
    assert family.parse_overrides(["decimation=2", "track_band_px=24"], _core.VisionParams()) == \
        [("decimation", 2.0), ("track_band_px", 24.0)]
    with pytest.raises(ValueError, match="VisionParams has no parameter 'noise_estimation'"):
        family.parse_overrides(["noise_estimation=1"], _core.VisionParams())


def test_quick_benchmark_writes_its_tables(tmp_path):
    """`python -m composite_nav.nav.family --quick`: one house, dry and wet, three modes."""
    import csv
    from composite_nav.nav import family
    assert family.main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    runs = list(csv.DictReader(open(tmp_path / "family_runs.csv")))
    assert sorted((r["kind"], r["mode"]) for r in runs) == sorted((k, m) for k in ("dry", "wet") for m in family.MODES)
    for r in runs:
        assert math.isfinite(float(r["rmse_m"])) and int(r["samples"]) > 0
    kinds = list(csv.DictReader(open(tmp_path / "family_kinds.csv")))
    assert [k["kind"] for k in kinds] == ["dry", "wet"]
    # the per-kind means are the runs' means
    for k in kinds:
        for m in family.MODES:
            vals = [float(r["rmse_m"]) for r in runs if r["kind"] == k["kind"] and r["mode"] == m]
            assert float(k[m + "_mean_rmse_m"]) == pytest.approx(np.mean(vals), abs=1e-6)
    assert "criterion" in (tmp_path / "family.md").read_text()
    # two (kind, house) pairs, three pictures asked: both get a plot and a camera frame
    import cv2
    for kind in ("dry", "wet"):
        plot = cv2.imread(str(tmp_path / ("worst_%s_%d.png" % (kind, family.FIRST_HOUSE))))
        frame = cv2.imread(str(tmp_path / ("worst_%s_%d_frame.jpg" % (kind, family.FIRST_HOUSE))))
        assert plot is not None and plot.shape[0] > 300
        assert frame is not None and frame.shape[:2] == (480, 640) and frame.std() > 5
    assert "worst_dry_%d.png" % family.FIRST_HOUSE in (tmp_path / "family.md").read_text()
