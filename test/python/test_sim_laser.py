"""LMS111 ray casting against hand-computed ranges in a small test world."""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator  # noqa: E402
from composite_nav.sim.scenario import scenario_from_dict  # noqa: E402
from composite_nav.sim.world import world_from_dict  # noqa: E402

BOX = {"name": "box", "length": 10.0, "width": 6.0, "ceiling_height": 3.0,
       "rows": [{"name": "r0", "y_min": 3.5, "y_max": 4.5, "x_min": 2.0, "x_max": 8.0, "height": 1.9},
                {"name": "r1", "y_min": 0.5, "y_max": 2.3, "x_min": 2.0, "x_max": 8.0, "height": 1.9}]}
# The aisle between the rows (y 2.3-3.5: centre 2.9, 1.2 m wide), x 3 -> 7, in the route format.
ROUTE = [{"kind": "aisle", "start": [3.0, 2.9], "end": [7.0, 2.9], "width": 1.2, "line": "left"}]


def make_sim(**laser):
    w = world_from_dict(BOX)
    lp = {"noise_std": 0.0, "bias": 0.0, "mesh_pass_prob": 0.0}
    lp.update(laser)
    sc = scenario_from_dict({"world": w, "route": ROUTE, "laser": lp})
    return Simulator(sc, seed=1, render=False)


def beam(sim, angle):
    a = np.array(sim.laser.angles)
    i = int(np.argmin(np.abs(a - angle)))
    assert abs(a[i] - angle) < 1e-9
    return i


def test_laser_model_matches_datasheet():
    sim = make_sim()
    las = sim.laser
    assert las.n_beams == 541
    assert las.angle_min == pytest.approx(-3 * math.pi / 4)
    assert las.angle_increment == pytest.approx(math.radians(0.5))
    assert las.angle_max == pytest.approx(3 * math.pi / 4)
    assert (las.range_min, las.range_max) == (0.5, 20.0)
    assert (las.x, las.y, las.z) == (0.12, 0.0, 0.38)


def test_hand_computed_ranges():
    sim = make_sim()
    # robot at (4, 3.0) facing +x: laser at (4.12, 3.0), aisle between y 2.3 and 3.5
    r = sim.cast_scan((4.0, 3.0, 0.0))
    assert r[beam(sim, 0.0)] == pytest.approx(10.0 - 4.12, abs=1e-5)  # end wall
    assert r[beam(sim, math.pi / 2)] == pytest.approx(0.5, abs=1e-5)  # left cage face y = 3.5
    assert r[beam(sim, -math.pi / 2)] == pytest.approx(0.7, abs=1e-5)  # right cage face y = 2.3
    assert r[beam(sim, math.pi / 4)] == pytest.approx(0.5 * math.sqrt(2), abs=1e-5)
    # 135 deg: left face y = 3.5 at x = 3.62 (inside the row); -135 deg: right face y = 2.3 at x = 3.42
    assert r[beam(sim, math.radians(135))] == pytest.approx(0.5 * math.sqrt(2), abs=1e-5)
    assert r[beam(sim, math.radians(-135))] == pytest.approx(0.7 * math.sqrt(2), abs=1e-5)
    # rotated robot: yaw = +90 deg at (1.0, 3.88) (west end aisle), laser at (1.0, 4.0)
    r = sim.cast_scan((1.0, 3.88, math.pi / 2))
    assert r[beam(sim, 0.0)] == pytest.approx(2.0, abs=1e-5)  # forward +y: north wall y = 6
    assert r[beam(sim, math.pi / 2)] == pytest.approx(1.0, abs=1e-5)  # to the left is -x: west wall
    assert r[beam(sim, -math.pi / 2)] == pytest.approx(1.0, abs=1e-5)  # right, +x: row end face at x = 2


def test_range_limits():
    sim = make_sim()
    r = sim.cast_scan((4.0, 3.0, 0.0))
    assert np.all(np.isinf(r) | ((r >= 0.5) & (r <= 20.0)))
    big = dict(BOX, length=30.0)
    w = world_from_dict(big)
    sc = scenario_from_dict({"world": w, "route": ROUTE,
                             "laser": {"noise_std": 0.0, "bias": 0.0, "mesh_pass_prob": 0.0}})
    s2 = Simulator(sc, seed=0, render=False)
    r = s2.cast_scan((4.0, 3.0, 0.0))
    assert np.isinf(r[beam(s2, 0.0)])  # end wall at 25.9 m > 20 m


def test_noise_and_bias_statistics():
    sim = make_sim(noise_std=0.012, bias=float("nan"), bias_max=0.03)
    pose = (4.0, 3.0, 0.0)
    true = sim.true_scan(pose)
    errs = np.array([sim.cast_scan(pose) - true for _ in range(40)])
    ok = (true > 0.6) & (true < 19.0)  # away from the range limits
    e = errs[:, ok]
    assert abs(e.mean() - sim.laser_sim.bias) < 0.002
    assert abs(sim.laser_sim.bias) <= 0.03
    assert e.std() == pytest.approx(0.012, rel=0.1)
    biases = [make_sim(noise_std=0.0, bias=float("nan"), bias_max=0.03) for _ in range(1)]
    assert all(abs(b.laser_sim.bias) <= 0.03 for b in biases)


def test_wire_mesh_lets_beams_into_the_cage():
    sim = make_sim(mesh_pass_prob=0.5, mesh_depth_mean=0.3)
    pose = (4.0, 3.0, 0.0)
    true = sim.true_scan(pose)
    left = [beam(sim, math.radians(a)) for a in np.arange(30, 135.1, 0.5)]  # beams on the r0 face
    d = np.array([sim.cast_scan(pose) - true for _ in range(20)])[:, left]
    passed = d > 1e-6
    assert 0.35 < passed.mean() < 0.65
    assert d.max() <= 1.0 + 1e-6 and d.min() >= -1e-6  # never beyond the row depth (1.0 m), never shorter
