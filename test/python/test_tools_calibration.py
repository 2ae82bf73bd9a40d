"""calibrate_camera: synthetic views with known intrinsics, the real OpenCV set, bad inputs."""

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from composite_nav.sim.overhead import Layer, PinholeView, chessboard_texture, pose_matrix, render
from composite_nav.tools import calibrate_camera
from composite_nav.tools.camera import CameraInfo, rot_x, rot_y, rot_z

OPENCV_DATA = Path("/usr/share/doc/opencv-doc/examples/data")
K_TRUE = np.array([[610.0, 0.0, 327.3], [0.0, 604.0, 236.8], [0.0, 0.0, 1.0]])


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "error:" in err[0]
    return err[0]


@pytest.fixture(scope="module")
def synthetic_views(tmp_path_factory) -> Path:
    """12 renders of a 9x6 board (3 cm squares) seen by K_TRUE from varied poses."""
    folder = tmp_path_factory.mktemp("views")
    view = PinholeView(K_TRUE, 640, 480)             # world = optical frame
    px = 40
    tex = chessboard_texture(9, 6, px, px)
    rng = np.random.default_rng(3)
    for k in range(12):
        ax, ay, az = rng.uniform(-0.45, 0.45), rng.uniform(-0.45, 0.45), rng.uniform(-0.3, 0.3)
        R = rot_x(np.pi + ax) @ rot_y(ay) @ rot_z(az)   # board face towards the camera
        t = (rng.uniform(-0.04, 0.04), rng.uniform(-0.03, 0.03), rng.uniform(0.42, 0.6))
        img = render(view, [Layer(tex, 0.03 / px, pose_matrix(R, t))], ss=3, background=120,
                     noise_sigma=1.0, rng=rng)
        cv2.imwrite(str(folder / f"view{k:02d}.png"), img)
    return folder


def test_synthetic_intrinsics_recovered(synthetic_views, tmp_path, capsys):
    out = tmp_path / "cam.yaml"
    rc = calibrate_camera.main([str(synthetic_views), "-o", str(out), "--square", "0.03", "--no-progress"])
    assert rc == 0
    info = CameraInfo.load(out)
    for (i, j) in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert info.K[i, j] == pytest.approx(K_TRUE[i, j], rel=0.005), (i, j)
    assert np.all(np.abs(info.D[:4]) < 0.02)
    printed = capsys.readouterr().out
    assert "RMS reprojection error" in printed and printed.count("view view") == 12


def test_output_is_ros_camera_info_yaml(synthetic_views, tmp_path):
    out = tmp_path / "cam.yaml"
    assert calibrate_camera.main([str(synthetic_views), "-o", str(out), "--square", "0.03", "--no-progress",
                                  "--camera-name", "astra"]) == 0
    data = yaml.safe_load(out.read_text())
    assert data["image_width"] == 640 and data["image_height"] == 480
    assert data["camera_name"] == "astra" and data["distortion_model"] == "plumb_bob"
    assert data["camera_matrix"]["rows"] == 3 and len(data["camera_matrix"]["data"]) == 9
    assert data["distortion_coefficients"]["rows"] == 1 and len(data["distortion_coefficients"]["data"]) == 5
    assert np.allclose(np.reshape(data["rectification_matrix"]["data"], (3, 3)), np.eye(3))
    assert data["projection_matrix"]["rows"] == 3 and data["projection_matrix"]["cols"] == 4


def test_blurred_and_partial_views_rejected_with_reason(synthetic_views):
    img = cv2.imread(str(synthetic_views / "view00.png"), cv2.IMREAD_GRAYSCALE)
    good = calibrate_camera.check_view("sharp", img, (9, 6), 100.0, 4.0)
    assert good.ok
    blurred = calibrate_camera.check_view("blur", cv2.GaussianBlur(img, (0, 0), 2.5), (9, 6),
                                          good.sharpness * 0.5, 4.0)
    assert not blurred.ok and blurred.reason.startswith("blurred")
    xs = good.corners[:, 0]
    cut = img.copy()
    cut[:, int((xs.min() + xs.max()) / 2):] = 255                     # half the board gone
    partial = calibrate_camera.check_view("cut", cut, (9, 6), 100.0, 4.0)
    assert not partial.ok and "not found" in partial.reason


@pytest.mark.skipif(not (OPENCV_DATA / "left01.jpg").exists() or not (OPENCV_DATA / "left_intrinsics.yml").exists(),
                    reason="opencv-doc's left01..14.jpg / left_intrinsics.yml are not installed")
def test_real_opencv_chessboard_set(tmp_path):
    out = tmp_path / "left.yaml"
    assert calibrate_camera.main([str(OPENCV_DATA), "--glob", "left[0-9]*.jpg", "-o", str(out),
                                  "--square", "0.025", "--fix-aspect", "--no-progress"]) == 0
    info = CameraInfo.load(out)
    ref = cv2.FileStorage(str(OPENCV_DATA / "left_intrinsics.yml"), cv2.FILE_STORAGE_READ)
    K_ref = ref.getNode("camera_matrix").mat()
    ref.release()
    assert info.K[0, 0] == pytest.approx(K_ref[0, 0], rel=0.02)
    assert info.K[1, 1] == pytest.approx(K_ref[1, 1], rel=0.02)
    assert info.K[0, 2] == pytest.approx(K_ref[0, 2], abs=5.0)
    assert info.K[1, 2] == pytest.approx(K_ref[1, 2], abs=5.0)
    header = out.read_text().splitlines()[0]
    rms = float(header.rsplit("RMS", 1)[1].split()[0])
    assert rms < 0.5


def test_empty_folder_is_an_error(tmp_path, capsys):
    out = tmp_path / "cam.yaml"
    (tmp_path / "empty").mkdir()
    assert calibrate_camera.main([str(tmp_path / "empty"), "-o", str(out), "--no-progress"]) == 2
    assert "no images" in one_line_error(capsys)
    assert not out.exists()


def test_unreadable_image_is_an_error(synthetic_views, tmp_path, capsys):
    folder = tmp_path / "bad"
    folder.mkdir()
    for p in list(synthetic_views.glob("*.png"))[:6]:
        (folder / p.name).write_bytes(p.read_bytes())
    (folder / "view99.png").write_bytes(b"this is not a png")
    out = tmp_path / "cam.yaml"
    assert calibrate_camera.main([str(folder), "-o", str(out), "--no-progress"]) == 2
    assert "cannot read image" in one_line_error(capsys)
    assert not out.exists() and not list(tmp_path.glob(".cam.yaml*"))


def test_wrong_board_size_is_an_error(synthetic_views, tmp_path, capsys):
    out = tmp_path / "cam.yaml"
    assert calibrate_camera.main([str(synthetic_views), "-o", str(out), "--board", "7x5", "--no-progress"]) == 2
    assert "usable views" in one_line_error(capsys)
    assert not out.exists()


def test_bad_argument_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        calibrate_camera.main([str(tmp_path), "-o", str(tmp_path / "c.yaml"), "--board", "nine"])
    assert exc.value.code == 2
    one_line_error(capsys)


def test_bag_without_the_topic_is_an_error(tmp_path, capsys):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS1_NOETIC)
    bag = tmp_path / "x.bag"
    String = store.types["std_msgs/msg/String"]
    with Writer(str(bag)) as w:
        c = w.add_connection("/chatter", String.__msgtype__, typestore=store)
        w.write(c, 1, store.serialize_ros1(String(data="hi"), String.__msgtype__))
    out = tmp_path / "cam.yaml"
    assert calibrate_camera.main([str(bag), "--topic", "/camera/image_raw", "-o", str(out), "--no-progress"]) == 2
    assert "no topic /camera/image_raw" in one_line_error(capsys)
    assert not out.exists()
