"""The shared helpers: wrap_angle, the rotations, the floor homography through the C++
core against the simulator's own camera model, the Table I sample selection and the
paper's Table I figures."""

import math

import numpy as np
import pytest

from composite_nav import _core  # noqa: F401  (the tools' homography needs the bindings)
from composite_nav.sim import camera as sim_camera
from composite_nav.sim import robot as sim_robot
from composite_nav.sim.camera import CameraModel as SimCamera
from composite_nav.tools import camera as C
from composite_nav.tools import metrics as M
from composite_nav.tools import paper

# ---------------------------------------------------------------- wrap_angle


def test_wrap_angle_scalars_known_values_and_edges():
    assert M.wrap_angle(0.0) == 0.0
    assert M.wrap_angle(math.pi) == math.pi
    assert M.wrap_angle(-math.pi) == math.pi                 # the interval is (-pi, pi]
    assert M.wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert M.wrap_angle(-3 * math.pi) == pytest.approx(math.pi)
    assert M.wrap_angle(2 * math.pi) == pytest.approx(0.0, abs=1e-15)
    assert M.wrap_angle(math.pi + 0.1) == pytest.approx(-math.pi + 0.1)
    assert M.wrap_angle(-math.pi - 0.1) == pytest.approx(math.pi - 0.1)
    assert M.wrap_angle(7) == pytest.approx(7 - 2 * math.pi)  # ints too
    assert math.isnan(M.wrap_angle(math.nan)) and math.isnan(M.wrap_angle(math.inf))
    for a in (1.0, np.float64(1.0), np.float32(1.0), np.array(1.0), np.int64(1)):
        w = M.wrap_angle(a)
        assert type(w) is float and w == pytest.approx(1.0)


def test_wrap_angle_arrays_keep_shape_and_match_the_scalar_path_bit_for_bit():
    rng = np.random.default_rng(3)
    a = np.concatenate([rng.normal(0.0, 30.0, 5000), np.arange(-9, 10) * math.pi, [0.0, -0.0, 1e-300, 1e9]])
    w = M.wrap_angle(a)
    assert isinstance(w, np.ndarray) and w.shape == a.shape
    assert np.all((w > -math.pi) & (w <= math.pi))
    assert np.allclose(np.cos(w), np.cos(a), atol=1e-9) and np.allclose(np.sin(w), np.sin(a), atol=1e-9)
    assert np.array_equal(w, [M.wrap_angle(float(v)) for v in a])
    grid = M.wrap_angle(a[:12].reshape(3, 4))
    assert grid.shape == (3, 4) and np.array_equal(grid.ravel(), w[:12])
    assert M.wrap_angle([-math.pi, math.pi, math.nan]).tolist()[:2] == [math.pi, math.pi]


def test_one_wrap_function_everywhere():
    from composite_nav.nav import open_loop
    from composite_nav.sim import simulator
    from composite_nav.tools import calibrate_floor, track_aruco
    for mod in (sim_robot, simulator, open_loop, calibrate_floor, track_aruco):
        assert mod.wrap_angle is M.wrap_angle, mod.__name__
        assert not hasattr(mod, "wrap"), mod.__name__
    assert not hasattr(C, "wrap")


# ---------------------------------------------------------------- rotations


def test_one_copy_of_the_rotations():
    assert sim_camera.rot_x is C.rot_x and sim_camera.rot_y is C.rot_y
    a = 0.3
    assert np.allclose(C.rot_z(a) @ [1, 0, 0], [math.cos(a), math.sin(a), 0])     # x towards y
    assert np.allclose(C.rot_x(a) @ [0, 1, 0], [0, math.cos(a), math.sin(a)])     # y towards z
    assert np.allclose(C.rot_y(a) @ [1, 0, 0], [math.cos(a), 0, -math.sin(a)])    # positive pitch: x down
    for R in (C.rot_x(a), C.rot_y(-1.2), C.rot_z(2.5)):
        assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)


@pytest.mark.parametrize("yaw,pitch,roll", [(0.0, 0.4, 0.0), (0.3, -0.2, 0.1), (-2.9, 1.2, -3.0),
                                            (0.7, math.pi / 2, 0.2), (-1.0, -math.pi / 2, 0.0)])
def test_zyx_angles_recompose_the_rotation(yaw, pitch, roll):
    R = C.rot_z(yaw) @ C.rot_y(pitch) @ C.rot_x(roll)
    y, p, r = C.zyx_angles(R)
    assert np.allclose(C.rot_z(y) @ C.rot_y(p) @ C.rot_x(r), R, atol=1e-12)
    if abs(abs(pitch) - math.pi / 2) > 1e-6:
        assert (y, p, r) == pytest.approx((yaw, pitch, roll))


# ---------------------------------------------------------------- floor homography


def _up_to_scale(A, B):
    A, B = np.asarray(A, float), np.asarray(B, float)
    return A / np.linalg.norm(A) * np.sign(A[2, 2]), B / np.linalg.norm(B) * np.sign(B[2, 2])


MOUNTINGS = [  # cam_x, cam_y, cam_z, cam_pitch, cam_roll
    (0.20, 0.0, 0.50, 0.40, 0.0),                  # the conventions' defaults
    (0.35, -0.04, 0.62, 0.55, 0.03),
    (-0.10, 0.12, 0.30, 0.10, -0.05),
]


@pytest.mark.parametrize("m", MOUNTINGS)
def test_tools_homography_equals_the_simulators_independent_model(m):
    sim = SimCamera(554.3, 540.0, 321.0, 238.5, 640, 480, *m)
    H_sim = sim.floor_homography()
    mount = C.Mounting(*m)
    H_tools = C.homography(sim.K, *mount.extrinsics())
    a, b = _up_to_scale(H_tools, H_sim)
    assert np.allclose(a, b, atol=1e-12)
    assert np.allclose(mount.homography(sim.K), H_tools, atol=1e-12)
    # and floor points land where the simulator projects them
    pts = np.array([[1.0, 0.0, 0.0], [2.0, 0.4, 0.0], [3.5, -0.6, 0.0]])
    uv, front = sim.project_base(pts)
    assert front.all() and np.allclose(C.apply_h(H_tools, pts[:, :2]), uv, atol=1e-9)


def test_tools_homography_is_the_cores_floor_to_image():
    cam = _core.CameraModel()
    cam.fx, cam.fy, cam.cx, cam.cy = 600.0, 610.0, 330.0, 250.0
    cam.cam_x, cam.cam_y, cam.cam_z, cam.cam_pitch, cam.cam_roll = 0.25, 0.02, 0.55, 0.45, -0.02
    K = np.array([[600.0, 0.0, 330.0], [0.0, 610.0, 250.0], [0.0, 0.0, 1.0]])
    H = C.Mounting(0.25, 0.02, 0.55, 0.45, -0.02).homography(K)
    a, b = _up_to_scale(H, cam.floor_to_image())
    assert np.allclose(a, b, atol=1e-14)


@pytest.mark.parametrize("yaw,pitch,roll,skew,plane_z", [(0.0, 0.4, 0.0, 0.0, 0.0), (0.8, 0.3, 0.05, 0.0, 0.1),
                                                         (2.0, math.pi / 2, 0.0, 0.0, 0.05),   # overhead, down
                                                         (-0.4, 1.3, -0.1, 1.5, 0.0)])
def test_general_pose_homography_matches_k_r1_r2_t(yaw, pitch, roll, skew, plane_z):
    """Any camera pose (yaw, a camera looking straight down, skew, a raised plane) through
    the core equals eq. 14-15 written out, H = K [r1 r2 t + r3 z]."""
    K = np.array([[700.0, skew, 400.0], [0.0, 690.0, 300.0], [0.0, 0.0, 1.0]])
    m = C.Mounting(1.2, -0.7, 2.5, pitch, roll, yaw)
    R_oc, t_oc = m.extrinsics()
    ref = K @ np.column_stack([R_oc[:, 0], R_oc[:, 1], t_oc + R_oc[:, 2] * plane_z])
    H = C.homography(K, R_oc, t_oc, plane_z)
    assert H[2, 2] == pytest.approx(1.0)
    assert np.allclose(H, ref / ref[2, 2], rtol=1e-10, atol=1e-10)


def test_homography_rejects_a_bad_camera_matrix():
    R_oc, t_oc = C.Mounting().extrinsics()
    with pytest.raises(ValueError):
        C.homography(np.array([[500.0, 0, 320], [3.0, 500, 240], [0, 0, 1]]), R_oc, t_oc)
    with pytest.raises(ValueError):
        C.homography(np.eye(2), R_oc, t_oc)


def test_floor_pose_h_goes_through_the_core(monkeypatch):
    calls = []
    real = _core.CameraModel.floor_to_image

    class Spy(_core.CameraModel):
        def floor_to_image(self):
            calls.append(1)
            return real(self)

    monkeypatch.setattr(_core, "CameraModel", Spy)
    K = np.array([[554.3, 0.0, 319.5], [0.0, 554.3, 239.5], [0.0, 0.0, 1.0]])
    pose = C.FloorPose(K, 640, 480, *C.Mounting().extrinsics())
    H = pose.H
    assert calls and H.shape == (3, 3)


# ---------------------------------------------------------------- Table I selection


def test_table1_selection_known_answers():
    along = np.array([-0.5, 0.0, 0.99, 1.0, 2.5, 9.0, 9.01, 10.0, 10.5, np.nan])
    sel = M.table1_selection(along, 10.0, 1.0)                 # skip_start defaults to 1 m
    assert sel.tolist() == [False, False, False, True, True, True, False, False, False, False]
    assert M.table1_selection(along, 10.0, 0.0, skip_start=0.0).tolist() == \
        [False, True, True, True, True, True, True, True, False, False]
    assert M.table1_selection(along, 10.0, 2.0, skip_start=3.0).tolist() == [False] * 10
    assert M.table1_selection(np.array([]), 5.0, 1.0).shape == (0,)
    assert M.table1_selection(np.array([[1.0, 5.0], [4.0, 4.5]]), 5.0, 1.0).tolist() == [[True, False],
                                                                                       [True, False]]
    assert not M.table1_selection(along, 1.5, 1.0).any()       # shorter than the two margins


def test_table1_selection_rejects_negative_or_non_finite_margins():
    for args in ((10.0, -1.0), (10.0, 1.0, -0.1), (math.nan, 1.0), (10.0, math.inf)):
        with pytest.raises(ValueError):
            M.table1_selection(np.zeros(3), *args)


def test_table1_selection_on_a_driven_line():
    line = (2.0, 1.0, 2.0, 9.0)                                # 8 m along +y
    y = np.linspace(0.0, 10.0, 101)
    xy = np.column_stack([np.full_like(y, 2.03), y])
    sel = M.table1_selection(M.along_line(xy, line), M.line_length(line), 1.0)
    assert np.allclose(y[sel][[0, -1]], [2.0, 8.0]) and sel.sum() == 61


# ---------------------------------------------------------------- the paper's Table I


def test_one_paper_table_with_the_package_keys():
    from composite_nav.nav import calibrate_sim, table1
    from composite_nav.tools import evaluate
    assert set(paper.PAPER_TABLE_I) == {("strong_light", "fusion"), ("strong_light", "vision_only"),
                                        ("waterlogged", "fusion"), ("waterlogged", "laser_only")}
    assert paper.PAPER_TABLE_I[("strong_light", "fusion")] == (0.0082, 0.0073, 0.0115)
    assert paper.PAPER_TABLE_I[("strong_light", "vision_only")] == (0.0859, 0.0650, 0.1858)
    assert paper.PAPER_TABLE_I[("waterlogged", "fusion")] == (0.0454, 0.0425, 0.0679)
    assert paper.PAPER_TABLE_I[("waterlogged", "laser_only")] == (0.1983, 0.1742, 0.3250)
    assert table1.PAPER_TABLE_I is paper.PAPER_TABLE_I
    assert calibrate_sim.paper_row is paper.paper_row
    for mod in (table1, evaluate):
        assert not hasattr(mod, "PAPER")
    assert not hasattr(evaluate, "PAPER_TABLE_I")


@pytest.mark.parametrize("scenario,mode,row", [("strong light", "vision only", (0.0859, 0.0650, 0.1858)),
                                               ("Waterlogged", "Laser-Only", (0.1983, 0.1742, 0.3250)),
                                               ("waterlogged", "laser_only", (0.1983, 0.1742, 0.3250)),
                                               (" strong_light ", "fusion", (0.0082, 0.0073, 0.0115)),
                                               ("nominal", "fusion", None), ("waterlogged", "vision_only", None)])
def test_paper_row_normalises_labels(scenario, mode, row):
    assert paper.paper_row(scenario, mode) == row
