"""The Python bindings give the same numbers as the C++ tests (test_vision.cpp,
test_fusion.cpp): same renders, same tolerances."""
import math

import numpy as np
import pytest

from composite_nav import _core  # noqa: E402  (required: a run without the bindings fails)

DEG = math.pi / 180.0


def expected(width, robot_y, robot_yaw, line, frac, lookahead):
    edge = 0.5 * width if line == 0 else -0.5 * width
    line_y = edge - frac * width if line == 0 else edge + frac * width
    return robot_yaw, robot_yaw - math.atan2(line_y - robot_y, lookahead), robot_y - line_y


@pytest.mark.parametrize("width", [1.0, 1.4])
@pytest.mark.parametrize("robot_y", [-0.2, 0.15])
@pytest.mark.parametrize("yaw_deg", [-4.0, 0.0, 5.0])
@pytest.mark.parametrize("line", [0, 1])
def test_sweep_matches_construction(width, robot_y, yaw_deg, line):
    cam = _core.CameraModel()
    p = _core.VisionParams()
    p.nav_line = _core.NavLine.Left if line == 0 else _core.NavLine.Right
    pipe = _core.VisionPipeline(p, cam)
    a = _core.SyntheticAisle()
    a.width, a.robot_y, a.robot_yaw = width, robot_y, yaw_deg * DEG
    img = _core.render_synthetic_aisle(cam, a)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    r = pipe.process(img)
    assert r.valid, r.reason
    yl, yla, lat = expected(width, robot_y, a.robot_yaw, line, p.nav_fraction, p.lookahead)
    assert abs(r.yaw_line - yl) / DEG < 0.5
    assert abs(r.yaw_lookahead - yla) / DEG < 0.5
    assert abs(r.lateral_offset - lat) < 0.02
    assert abs(r.aisle_width - width) < 0.03


def test_mono_and_bgr_agree():
    cam = _core.CameraModel()
    pipe = _core.VisionPipeline(_core.VisionParams(), cam)
    img = _core.render_synthetic_aisle(cam, _core.SyntheticAisle())
    r3 = pipe.process(img)
    r1 = pipe.process(np.ascontiguousarray(img[:, :, 0]))
    assert r3.valid and r1.valid
    assert r1.yaw == pytest.approx(r3.yaw, abs=1e-3)


def test_timings_include_undistortion_only_for_a_distorted_lens():
    img = _core.render_synthetic_aisle(_core.CameraModel(), _core.SyntheticAisle())
    plain = _core.VisionPipeline(_core.VisionParams(), _core.CameraModel()).process(img)
    assert plain.timings.undistort == 0.0 and plain.timings.total > 0.0
    cam = _core.CameraModel()
    cam.distortion_model = "plumb_bob"
    cam.D = [-0.1, 0.01, 0.0, 0.0, 0.0]
    assert cam.has_distortion()
    r = _core.VisionPipeline(_core.VisionParams(), cam).process(img)
    assert r.timings.undistort > 0.0


def test_invalid_results_and_errors():
    cam = _core.CameraModel()
    pipe = _core.VisionPipeline(_core.VisionParams(), cam)
    a = _core.SyntheticAisle()
    a.draw_left = a.draw_right = False
    r = pipe.process(_core.render_synthetic_aisle(cam, a))
    assert not r.valid and r.reason == "no_edges"
    a.draw_left = True
    r = pipe.process(_core.render_synthetic_aisle(cam, a))
    assert not r.valid and r.reason == "no_right_edge"
    with pytest.raises(ValueError):
        pipe.process(np.zeros((10, 10, 3), np.uint8))
    bad = _core.VisionParams()
    bad.roi_top = 0.95
    bad.roi_bottom = 0.5
    with pytest.raises(ValueError):
        bad.validate()


def test_gamma_maps_mean_to_mid_grey():
    for mean in (20.0, 60.0, 180.0, 240.0):
        g = _core.adaptive_gamma(mean)
        assert 255.0 * (mean / 255.0) ** g == pytest.approx(127.5, abs=1e-9)
        lut = _core.gamma_lut(g)
        assert lut.shape == (256,)
        assert abs(int(lut[int(round(mean))]) - 127.5) <= 1.0 + 2.55


def test_overlay_draws_something():
    cam = _core.CameraModel()
    pipe = _core.VisionPipeline(_core.VisionParams(), cam)
    img = _core.render_synthetic_aisle(cam, _core.SyntheticAisle())
    r = pipe.process(img)
    ov = pipe.render_overlay(img, r)
    assert ov.shape == img.shape
    # Red edges (BGR 0,0,255) exist only in the overlay.
    red = (ov[:, :, 2] > 200) & (ov[:, :, 0] < 60) & (ov[:, :, 1] < 60)
    assert red.sum() > 200


def test_fusion_paper_examples():
    assert _core.fuse_eq13(-24.12, 0.045, 1.46, 0.95) == pytest.approx(0.30, abs=0.01)
    assert _core.fuse_eq13(3.50, 0.84, 2.64, 0.16) == pytest.approx(3.36, abs=0.005)
    p = _core.FusionParams()
    v = _core.YawSample(True, -24.12 * DEG, 0.0, 0.045, 10.0)
    l = _core.YawSample(True, 1.46 * DEG, 0.0, 0.95, 10.0)
    f = _core.fuse_yaw(v, l, 10.0, p)
    assert f.valid and f.yaw / DEG == pytest.approx(0.30, abs=0.01)
    assert f.dominant == _core.Source.Laser
    z = _core.fuse_yaw(_core.YawSample(True, 0.1, 0, 0.0, 10.0), _core.YawSample(True, 0.2, 0, 0.0, 10.0), 10.0, p)
    assert not z.valid and z.reason == "both_unreliable"
    with pytest.raises(ValueError):
        _core.fuse_eq13(1.0, 0.0, 2.0, 0.0)
