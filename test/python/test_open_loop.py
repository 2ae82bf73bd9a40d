"""Open-loop runs through the C++ bindings (composite_nav.nav.open_loop), a few metres only.

Bounds are measured values (doc/OPEN_LOOP.md, "Short runs") with a margin of about 2-3x.
"""
import pytest

from composite_nav import _core  # noqa: F401  (the bindings are required, not optional)
from composite_nav.nav import open_loop

LENGTH = 3.0  # m (about 7.5 s of sim time, ~20 s wall on 2 shared cores)


@pytest.fixture(scope="module")
def nominal():
    return open_loop.run_isolated("nominal", seed=0, length=LENGTH, variants=("improved",))


def test_nominal_vision_small_errors(nominal):
    r = nominal
    assert r["vision_improved_frames"] > 150
    assert r["vision_improved_valid_fraction"] >= 0.95
    assert r["vision_improved_yaw_rmse_deg"] < 0.2    # measured 0.070 (seed 0), 0.075 (seed 1)
    assert r["vision_improved_lateral_rmse_m"] < 0.005  # measured 0.0017, 0.0018
    assert r["vision_improved_rel_improved_mean"] > 0.8  # measured 0.947, 0.960


def test_nominal_laser_small_errors(nominal):
    r = nominal
    assert r["laser_scans"] > 150
    assert r["laser_tracking_fraction"] >= 0.9  # measured 0.984
    assert r["laser_yaw_rmse_deg"] < 1.5         # measured 0.69
    assert r["laser_cross_track_rmse_m"] < 0.05   # measured 0.023


def test_strong_light_degrades_vision(nominal):
    """Sun patches at the calibrated glare (intensity 10.25, doc/CALIBRATION.md), 3 m,
    seeds 0 / 1: the paper's edge rule takes sun-patch boundaries for aisle edges (yaw RMSE
    1.92 / 2.43 deg vs 0.07 nominal, lateral 0.037 / 0.048 m vs 0.0017) and eq. 8-10
    collapses (R_paper 0.003 / 0.006 vs 0.95); the paired edges stay right (0.065 deg,
    1.6 mm) and the geometric reliability says so (0.994)."""
    sl = open_loop.run_isolated("strong_light", seed=0, length=LENGTH, variants=("improved", "paper"), laser=False)
    n = nominal
    assert sl["vision_paper_yaw_rmse_deg"] > 10.0 * n["vision_improved_yaw_rmse_deg"]
    assert sl["vision_paper_lateral_rmse_m"] > 0.015
    assert sl["vision_improved_rel_paper_mean"] < 0.2 * n["vision_improved_rel_paper_mean"]
    assert sl["vision_improved_rel_improved_mean"] > 0.8
    assert sl["vision_improved_lateral_rmse_m"] < 0.005
    assert sl["vision_improved_yaw_rmse_deg"] < 0.2
