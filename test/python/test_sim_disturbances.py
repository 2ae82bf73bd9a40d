"""Disturbance sanity: glare saturates frames, standing water corrupts scans (and biases a scan matcher)."""
import math
import os
import sys

import cv2
import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator, load_scenario  # noqa: E402
from composite_nav.sim.world import occupancy_grid, select_water_zones  # noqa: E402

XS = (4.0, 6.5, 9.0, 11.5, 14.0)


def saturated_fraction(name, **overrides):
    sim = Simulator(load_scenario(name, overrides=overrides or None), seed=0)
    leg = sim.route[0]
    fr = []
    for x in XS:
        img = sim.render_camera((x, leg.line_y, 0.0))
        fr.append(float((img.max(axis=2) >= 250).mean()))
    return float(np.mean(fr))


def test_strong_light_saturates():
    """Strong sun (intensity 30) overexposes a tenth of the frame; the calibrated scenario
    (10.25, doc/CALIBRATION.md) much less, but still far more than the lamp-lit nominal."""
    nom = saturated_fraction("nominal")
    strong = saturated_fraction("strong_light", **{"glare.intensity": 30.0})
    calibrated = saturated_fraction("strong_light")
    print("saturated fraction: nominal %.4f strong_light@30 %.4f calibrated %.4f" % (nom, strong, calibrated))
    assert strong > 0.10
    assert strong > 10.0 * nom + 0.01
    assert calibrated > 10.0 * nom


def test_glare_scales_with_intensity():
    a = Simulator(load_scenario("strong_light", overrides={"glare.intensity": 5.0}), seed=0)
    b = Simulator(load_scenario("strong_light", overrides={"glare.intensity": 40.0}), seed=0)
    leg = a.route[0]
    la = a.renderer.radiance((6.0, leg.line_y, 0.0))
    lb = b.renderer.radiance((6.0, leg.line_y, 0.0))
    assert lb.max() > 4.0 * la.max()  # sun patches scale, lamp-lit parts do not
    assert np.median(lb) < 3.0 * np.median(la) + 1e-3


def scan_effects(name, **ov):
    o = {"laser.mesh_pass_prob": 0.0}
    o.update(ov)
    sim = Simulator(load_scenario(name, overrides=o), seed=0, render=False)
    leg = sim.route[0]
    res = []
    for x in np.arange(3.5, 16.0, 0.5):
        pose = (float(x), leg.line_y, 0.0)
        true = sim.true_scan(pose)
        r = sim.cast_scan(pose)
        tol = 6 * sim.scenario.laser.noise_std + abs(sim.laser_sim.bias)
        lo, hi = sim.laser.range_min + tol, sim.laser.range_max - tol  # noise may push these out of range
        drop = np.isinf(r) & np.isfinite(true) & (true > lo) & (true < hi)
        with np.errstate(invalid="ignore"):
            phantom = np.isfinite(r) & np.isfinite(true) & (r - true > tol)
        res.append((pose, true, r, drop, phantom))
    return sim, res


def test_waterlogged_scans_have_dropouts_and_phantoms_where_water_is():
    sim, res = scan_effects("waterlogged")
    zones = select_water_zones(sim.world, sim.scenario.water.zones)
    n_drop = sum(int(d.sum()) for *_, d, p in res)
    n_ph = sum(int(p.sum()) for *_, d, p in res)
    n = sum(d.size for *_, d, p in res)
    print("waterlogged: dropouts %d phantoms %d of %d beams" % (n_drop, n_ph, n))
    assert n_drop > 0.03 * n and n_ph > 0.03 * n
    # every affected beam's ground track crosses a water polygon (checked on the polygons, not on the
    # simulator's 5 cm raster: within half a raster cell)
    polys = [z.polygon.astype(np.float32).reshape(-1, 1, 2) for z in zones]

    def near_water(px, py):
        return any(cv2.pointPolygonTest(pg, (float(px), float(py)), True) > -0.04 for pg in polys)

    wp = sim.scenario.water
    bad = 0
    tot = 0
    for pose, true, r, drop, ph in res:
        x, y, yaw = pose
        ox, oy = x + 0.12 * math.cos(yaw), y + 0.12 * math.sin(yaw)
        for i in np.flatnonzero(drop | ph):
            a = sim.laser.angles[i] + yaw
            d = np.arange(max(wp.footprint_min, true[i] - wp.footprint_length) - 0.05, true[i] + 0.05, 0.02)
            hit = any(near_water(ox + t * math.cos(a), oy + t * math.sin(a)) for t in d)
            tot += 1
            bad += not hit
    assert bad <= 0.02 * tot
    # phantoms are longer than the truth, by about the configured extra path
    ext = np.concatenate([(r - t)[p] for _, t, r, d, p in res])
    assert ext.min() > 0 and 0.5 * wp.phantom_extra_mean < np.median(ext) < 2.0 * wp.phantom_extra_mean


def test_nominal_scans_are_clean():
    sim, res = scan_effects("nominal")
    assert sum(int(d.sum()) + int(p.sum()) for *_, d, p in res) == 0
    # switching the waterlogged effects off gives clean scans as well (the test can fail)
    sim, res = scan_effects("waterlogged", **{"water.dropout_prob": 0.0, "water.phantom_prob": 0.0})
    assert sum(int(d.sum()) + int(p.sum()) for *_, d, p in res) == 0


def inlier_fraction(sim, res, tol=0.05):
    """Share of scan beams whose end point lies within tol of an occupied map cell at the true pose."""
    res_ = 0.01
    g = occupancy_grid(sim.world, res_, interior="occupied")
    dist = cv2.distanceTransform((g != 100).astype(np.uint8), cv2.DIST_L2, 5) * res_
    fr = []
    for pose, true, r, d, p in res:
        x, y, yaw = pose
        valid = np.isfinite(true)
        ok = np.isfinite(r) & valid
        a = sim.laser.angles[ok] + yaw
        ox, oy = x + 0.12 * math.cos(yaw), y + 0.12 * math.sin(yaw)
        px = np.clip(((ox + r[ok] * np.cos(a)) / res_).astype(int), 0, g.shape[1] - 1)
        py = np.clip(((oy + r[ok] * np.sin(a)) / res_).astype(int), 0, g.shape[0] - 1)
        fr.append(float((dist[py, px] <= tol).sum()) / max(1, int(valid.sum())))
    return float(np.mean(fr))


def test_water_removes_scan_support():
    """A likelihood-field localizer loses support (dropouts, phantoms) where the floor is wet."""
    sim, res = scan_effects("nominal", **{"laser.mesh_pass_prob": 0.12})
    nom = inlier_fraction(sim, res)
    sim, res = scan_effects("waterlogged", **{"laser.mesh_pass_prob": 0.12})
    wet = inlier_fraction(sim, res)
    print("map inlier fraction at the true pose: nominal %.3f waterlogged %.3f" % (nom, wet))
    assert nom > 0.8
    assert wet < nom - 0.08


def test_robot_stops_at_a_cage_row_instead_of_driving_through():
    """A robot commanded straight into the right cage row stops with its footprint outside
    the row (the sim used to let a lost robot drive through rows); one driving along the
    aisle never collides."""
    sim = Simulator(load_scenario("nominal"), seed=0, render=False)
    leg = sim.route[0]
    a = sim.world.aisles[1]
    r = sim.scenario.robot.footprint_radius
    s = sim.reset((6.0, leg.line_y, 0.0))
    for _ in range(300):
        s = sim.step(0.4, 0.0, 0.01)
    assert s.collisions == 0 and s.gt_pose[0] > 6.9
    s = sim.reset((6.0, a.y_c, -math.pi / 2))  # facing the row at y_min
    ys = []
    for _ in range(400):
        s = sim.step(0.5, 0.0, 0.01)
        ys.append(s.gt_pose[1])
    assert s.collisions > 0
    assert min(ys) >= a.y_min + r - 1e-9
    assert min(ys) < a.y_min + r + 0.01  # it got right up to the row, then stayed
    assert abs(s.gt_twist[0]) < 1e-9
