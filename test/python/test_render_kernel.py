"""The compiled renderer (sim/render_kernel.py) gives the numpy reference's frames bit for bit.

Poses are taken along every scenario's route (floor, faces, puddle reflections, glare) and
at random headings (walls, ceiling, rays that hit the end walls), so every branch of the
per-pixel kernel meets its numpy counterpart.
"""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator, load_scenario  # noqa: E402
from composite_nav.sim import render_kernel  # noqa: E402

SCENARIOS = ["nominal", "strong_light", "waterlogged", "mixed_house"]


def poses_for(sc, n_random=6, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for leg in sc.route:
        (x0, _), (x1, _) = leg.start, leg.end
        heading = 0.0 if x1 >= x0 else math.pi
        for f in (0.1, 0.5, 0.9):
            out.append((x0 + f * (x1 - x0), leg.line_y, heading + 0.03))
    xs = [p for leg in sc.route for p in (leg.start[0], leg.end[0])]
    ys = [leg.aisle_y_c for leg in sc.route]
    for _ in range(n_random):
        out.append((rng.uniform(min(xs), max(xs)), rng.choice(ys) + rng.uniform(-0.3, 0.3), rng.uniform(-math.pi, math.pi)))
    return out


def test_numba_is_installed():
    # scripts/setup.sh installs python3-numba; without it the simulator falls back to numpy
    # (same frames, ~2x slower closed loop) and this says so.
    assert render_kernel.available()


@pytest.mark.parametrize("name", SCENARIOS)
def test_kernel_radiance_equals_numpy(name):
    sc = load_scenario(name)
    r = Simulator(sc, seed=3).renderer
    r.use_kernel = True
    n_diff = []
    for pose in poses_for(sc):
        a = r.radiance(pose)
        b = r.radiance_numpy(pose)
        assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
        n_diff.append(int((a != b).any(axis=-1).sum()))
    assert n_diff == [0] * len(n_diff), "pixels differing per pose: %s" % n_diff


@pytest.mark.parametrize("name", ["strong_light", "waterlogged"])
def test_kernel_frames_equal_numpy_frames(name):
    """Whole frames (exposure, bloom, noise, quantisation) over a sequence of poses, two
    renderers with the same seed, one on each path: identical bytes, frame after frame
    (the auto-exposure state carries from frame to frame)."""
    sc = load_scenario(name)
    rk = Simulator(sc, seed=5).renderer
    rn = Simulator(sc, seed=5).renderer
    rk.use_kernel, rn.use_kernel = True, False
    leg = sc.route[0]
    (x0, _), (x1, _) = leg.start, leg.end
    for k in range(12):
        pose = (x0 + (x1 - x0) * k / 12.0, leg.line_y + 0.02 * math.sin(k), 0.02 * math.cos(k))
        a, b = rk.render(pose), rn.render(pose)
        assert a.dtype == np.uint8 and np.array_equal(a, b), "frame %d differs in %d pixels" % (
            k, int((a != b).any(axis=-1).sum()))
        assert rk.gain == rn.gain


def test_kernel_reads_the_renderers_tables_not_a_copy():
    """A table changed in place after the first frame reaches both paths (the kernel caches
    references to the tables, not copies); the change is visible."""
    sc = load_scenario("nominal")
    r = Simulator(sc, seed=0).renderer
    pose = poses_for(sc, n_random=0)[1]
    a = r.radiance(pose)
    r.floor_rad[:] *= np.float32(1.0 + 2 ** -20)  # both paths read the table: both change
    b, c = r.radiance(pose), r.radiance_numpy(pose)
    assert np.array_equal(b, c) and not np.array_equal(a, b)
