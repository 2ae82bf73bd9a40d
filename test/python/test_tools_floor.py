"""calibrate_floor: known camera pose -> rendered floor pattern -> recovered pose and H."""

import math

import cv2
import numpy as np
import pytest
import yaml

from composite_nav.sim.overhead import (Layer, OverheadScene, PinholeView, chessboard_texture, floor_pose,
                                        floor_texture, render)
from composite_nav.tools import calibrate_floor
from composite_nav.tools.aruco_compat import draw_grid_board, get_dictionary
from composite_nav.tools.camera import FloorPose, Mounting, apply_h, homography

K = np.array([[554.3, 0.0, 319.5], [0.0, 554.3, 239.5], [0.0, 0.0, 1.0]])
TRUE = Mounting(cam_x=0.21, cam_y=0.03, cam_z=0.50, cam_pitch=0.40, cam_roll=0.02)
SQUARE, PX = 0.08, 50
BOARD_POSE = (1.30, 0.05, math.pi / 2 + 0.1)   # board centre in base_link, long side across


@pytest.fixture(scope="module")
def robot_view(tmp_path_factory):
    d = tmp_path_factory.mktemp("floor")
    R, t = TRUE.extrinsics()
    view = PinholeView(K, 640, 480, R, t)
    layers = [Layer(floor_texture((4, 4), 0.01), 0.01, floor_pose(1.5, 0.0, 0.0)),
              Layer(chessboard_texture(9, 6, PX, PX), SQUARE / PX, floor_pose(*BOARD_POSE))]
    img = render(view, layers, ss=3, noise_sigma=1.0)
    cv2.imwrite(str(d / "floor.png"), img)
    view.camera_info("astra").save(d / "camera.yaml")
    return d, view


def test_conventions_homography_matches_formula():
    # CONVENTIONS.md: H ~ K A R^T [e1 e2 -t]
    A = np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]], float)
    R = TRUE.rotation()
    t = np.array([TRUE.cam_x, TRUE.cam_y, TRUE.cam_z])
    H_doc = K @ A @ R.T @ np.column_stack([[1, 0, 0], [0, 1, 0], -t])
    R_oc, t_oc = TRUE.extrinsics()
    H = homography(K, R_oc, t_oc)
    assert np.allclose(H, H_doc / H_doc[2, 2])
    # a floor point 1 m straight ahead lands in the lower image half, centred in u (cam_y ~ 0)
    u, v = apply_h(H, [[1.0 + TRUE.cam_x, TRUE.cam_y]])[0]
    assert abs(u - K[0, 2]) < 1.0 and v > K[1, 2]
    back = Mounting.from_extrinsics(R_oc, t_oc)
    assert np.allclose([back.cam_x, back.cam_y, back.cam_z, back.cam_pitch, back.cam_roll, back.cam_yaw],
                       [TRUE.cam_x, TRUE.cam_y, TRUE.cam_z, TRUE.cam_pitch, TRUE.cam_roll, 0.0])


def test_round_trip_recovers_pose_and_h(robot_view, tmp_path):
    d, view = robot_view
    out, bev = tmp_path / "floor.yaml", tmp_path / "warped.png"
    rc = calibrate_floor.main([str(d / "floor.png"), "--camera", str(d / "camera.yaml"), "-o", str(out),
                               "--board", "9x6", "--square", str(SQUARE),
                               "--board-pose", ",".join(map(str, BOARD_POSE)), "--show-out", str(bev)])
    assert rc == 0
    data = yaml.safe_load(out.read_text())
    for key in ("image_width", "image_height", "camera_matrix", "H_img_from_floor", "cam_z", "cam_pitch",
                "cam_roll", "cam_x", "cam_y"):
        assert key in data
    assert data["cam_z"] == pytest.approx(TRUE.cam_z, abs=0.01)
    assert math.degrees(abs(data["cam_pitch"] - TRUE.cam_pitch)) < 0.5
    assert math.degrees(abs(data["cam_roll"] - TRUE.cam_roll)) < 0.5
    assert data["cam_x"] == pytest.approx(TRUE.cam_x, abs=0.01)
    assert data["cam_y"] == pytest.approx(TRUE.cam_y, abs=0.01)
    H = np.reshape(data["H_img_from_floor"], (3, 3))
    H_true = homography(K, *TRUE.extrinsics())
    grid = np.array([[x, y] for x in np.linspace(0.8, 3.0, 6) for y in np.linspace(-0.6, 0.6, 5)])
    assert np.max(np.linalg.norm(apply_h(H, grid) - apply_h(H_true, grid), axis=1)) < 0.5  # px
    img = cv2.imread(str(bev))
    assert img is not None and img.shape[0] > 100 and img.std() > 10


def test_flip_auto_picks_the_forward_solution(robot_view):
    d, view = robot_view
    gray = cv2.imread(str(d / "floor.png"), cv2.IMREAD_GRAYSCALE)
    spec = calibrate_floor.PatternSpec("chessboard", (9, 6), SQUARE)
    fits = {f: calibrate_floor.fit_floor(gray, view.camera_info(), spec, BOARD_POSE, flip=f) for f in ("no", "yes")}
    yaws = {f: abs(fit.pose.mounting.cam_yaw) for f, fit in fits.items()}
    auto = calibrate_floor.fit_floor(gray, view.camera_info(), spec, BOARD_POSE, flip="auto")
    assert max(yaws.values()) > 3.0                      # one of the two looks backwards
    assert abs(auto.pose.mounting.cam_yaw) == pytest.approx(min(yaws.values()))
    assert auto.pose.mounting.cam_z == pytest.approx(TRUE.cam_z, abs=0.01)


def test_overhead_camera_with_aruco_grid(tmp_path):
    scene = OverheadScene(noise_sigma=1.0)
    board, mpp = draw_grid_board(get_dictionary("4X4_50"), 5, 4, 0.15, 0.05, 1000.0, first_id=10, margin=0.03)
    pose = (3.2, 2.1, 0.3)
    img = scene.render_floor([Layer(cv2.cvtColor(board, cv2.COLOR_GRAY2BGR), mpp, floor_pose(*pose))])
    cv2.imwrite(str(tmp_path / "overhead.png"), img)
    scene.view.camera_info().save(tmp_path / "cam.yaml")
    out = tmp_path / "floor.yaml"
    rc = calibrate_floor.main([str(tmp_path / "overhead.png"), "--camera", str(tmp_path / "cam.yaml"),
                               "-o", str(out), "--pattern", "aruco", "--board", "5x4", "--marker-side", "0.15",
                               "--marker-sep", "0.05", "--first-id", "10", "--frame", "map",
                               "--board-pose", ",".join(map(str, pose))])
    assert rc == 0
    fp = FloorPose.load(out)
    C_est = -fp.R_oc.T @ fp.t_oc
    C_true = -scene.view.R_oc.T @ scene.view.t_oc
    # seen from 5 m, a 1 m board pins the floor mapping much better than the camera centre
    assert np.linalg.norm(C_est - C_true) < 0.03
    uv = np.array([[u, v] for u in np.linspace(100, 1180, 7) for v in np.linspace(100, 860, 5)])
    H_true = homography(scene.view.K, scene.view.R_oc, scene.view.t_oc)
    floor_err = np.linalg.norm(apply_h(np.linalg.inv(fp.H), uv) - apply_h(np.linalg.inv(H_true), uv), axis=1)
    assert floor_err.max() < 0.005                    # m, over the whole image


def test_pattern_not_found_is_an_error(robot_view, tmp_path, capsys):
    d, _ = robot_view
    out = tmp_path / "floor.yaml"
    rc = calibrate_floor.main([str(d / "floor.png"), "--camera", str(d / "camera.yaml"), "-o", str(out),
                               "--board", "8x5", "--board-pose", "1,0,0", "--show-out", str(tmp_path / "w.png")])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_bad_camera_yaml_is_an_error(robot_view, tmp_path, capsys):
    d, _ = robot_view
    bad = tmp_path / "cam.yaml"
    bad.write_text("image_width: 640\n")
    rc = calibrate_floor.main([str(d / "floor.png"), "--camera", str(bad), "-o", str(tmp_path / "f.yaml"),
                               "--board-pose", "1,0,0"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "camera_info" in err[0]
    assert not (tmp_path / "f.yaml").exists()
