"""tune_gamma over rendered aisle images (needs the C++ bindings composite_nav._core)."""

import math

import cv2
import numpy as np
import pytest
import yaml

from composite_nav import _core
from composite_nav.sim.overhead import Layer, PinholeView, floor_pose, render
from composite_nav.tools import tune_gamma
from composite_nav.tools.camera import Mounting

K = np.array([[554.3, 0.0, 319.5], [0.0, 554.3, 239.5], [0.0, 0.0, 1.0]])


def aisle_frame(lateral: float, yaw: float, rng, width: float = 1.2) -> np.ndarray:
    """Robot camera (CONVENTIONS defaults) in an aisle: light floor between dark cage rows."""
    R, t = Mounting().extrinsics()
    view = PinholeView(K, 640, 480, R, t)
    mpp = 0.01
    c, s = math.cos(-yaw), math.sin(-yaw)

    def strip(y_centre: float, w: float, mean: float, sd: float) -> Layer:
        tex = np.clip(rng.normal(mean, sd, (int(w / mpp), int(12.0 / mpp))), 0, 255).astype(np.uint8)
        ax, ay = 5.0, y_centre - lateral                 # aisle frame -> base_link
        return Layer(cv2.GaussianBlur(tex, (0, 0), 1.0), mpp, floor_pose(c * ax - s * ay, s * ax + c * ay, -yaw))

    layers = [strip(width / 2 + 0.75, 1.5, 45, 12), strip(-width / 2 - 0.75, 1.5, 45, 12),
              strip(0.0, width, 175, 10)]
    return render(view, layers, ss=2, background=60, noise_sigma=2.0, rng=rng)


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    d = tmp_path_factory.mktemp("aisle")
    rng = np.random.default_rng(5)
    for k in range(8):
        img = aisle_frame(0.05 * math.sin(k / 2), 0.03 * math.cos(k / 3), rng)
        cv2.imwrite(str(d / f"f{k:02d}.png"), img)
    return d


def test_sweep_writes_loadable_best_yaml_report_and_sheet(frames, tmp_path, capsys):
    out, rep, sheet = tmp_path / "best.yaml", tmp_path / "report.csv", tmp_path / "sheet.png"
    rc = tune_gamma.main([str(frames), "-o", str(out), "--report", str(rep), "--sheet", str(sheet),
                          "--gamma", "on,off", "--canny", "40:120,500:1000", "--hough-threshold", "40",
                          "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    best = yaml.safe_load(out.read_text())
    names = set(tune_gamma.param_names(_core.VisionParams()))
    assert set(best) == names                                     # flat dict of VisionParams = Vision.cfg names
    assert best["canny_low"] == 40.0 and best["canny_high"] == 120.0   # the absurd Canny setting sees nothing
    assert 0 <= best["d_min"] < best["d_max"]
    p = _core.VisionParams()
    tune_gamma.set_params(p, best)
    p.validate()
    lines = rep.read_text().splitlines()
    assert len(lines) == 1 + 4
    rows = [dict(zip(lines[0].split(","), ln.split(","))) for ln in lines[1:]]
    assert all(float(r["detection_rate"]) == 0.0 for r in rows if r["canny_low"] == "500.0")
    assert max(float(r["detection_rate"]) for r in rows) > 0.5
    img = cv2.imread(str(sheet))
    assert img is not None and img.shape[1] >= 4 * 320 and img.std() > 10


def test_d_bounds_are_percentiles_of_width_variance(frames):
    frames_l = [cv2.imread(str(p)) for p in sorted(frames.glob("*.png"))]
    cam = tune_gamma.make_camera(_core, None, None, (640, 480))
    res, _ = tune_gamma.run_setting(_core, {}, tune_gamma.sweep_grid([True], [(40, 120)], [40], [40], [10])[0],
                                    cam, frames_l)
    wv = res.width_variance[res.valid]
    assert res.percentiles(res.width_variance, (5, 95)) == pytest.approx([np.percentile(wv, 5), np.percentile(wv, 95)])
    d = np.diff(res.yaw)[res.valid[1:] & res.valid[:-1]]
    assert res.jitter == pytest.approx(np.std(d))


def test_bad_canny_argument(frames, tmp_path, capsys):
    out = tmp_path / "best.yaml"
    assert tune_gamma.main([str(frames), "-o", str(out), "--canny", "120:40", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "LOW must be < HIGH" in err[0]
    assert not out.exists()
