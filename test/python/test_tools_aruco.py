"""track_aruco on frames rendered by composite_nav.sim.overhead at known robot poses."""

import math

import cv2
import numpy as np
import pytest

from composite_nav.sim.overhead import Layer, OverheadScene, RobotTop, floor_pose
from composite_nav.tools import calibrate_floor, track_aruco
from composite_nav.tools.aruco_compat import draw_grid_board, get_dictionary
from composite_nav.tools.metrics import wrap_angle
from composite_nav.tools.trajio import read_trajectory

ROBOT = RobotTop(marker_id=7, dictionary="4X4_50", marker_side=0.20, marker_height=0.30,
                 marker_offset=(-0.05, 0.02))


def spec(**kw) -> track_aruco.MarkerSpec:
    return track_aruco.MarkerSpec(7, "4X4_50", 0.20, 0.30, (-0.05, 0.02), **kw)


@pytest.fixture(scope="module")
def scene():
    return OverheadScene(robot=ROBOT, noise_sigma=1.5, seed=4)


@pytest.fixture(scope="module")
def poses():
    rng = np.random.default_rng(11)
    return [(rng.uniform(1.6, 5.0), rng.uniform(0.2, 4.2), rng.uniform(-math.pi, math.pi)) for _ in range(10)]


@pytest.mark.parametrize("method,pos_tol,yaw_tol_deg", [("plane", 0.005, 0.5), ("pnp", 0.01, 0.5)])
def test_pose_error_on_rendered_frames(scene, poses, method, pos_tol, yaw_tol_deg):
    tracker = track_aruco.MarkerTracker(scene.view.camera_info(), scene.view.floor_pose(), spec(), method)
    for x, y, yaw in poses:
        p = tracker.locate(0.0, "", scene.render(x, y, yaw))
        assert p.detected, (x, y, yaw)
        assert math.hypot(p.x - x, p.y - y) < pos_tol, (x, y, yaw, p)
        assert math.degrees(abs(wrap_angle(p.yaw - yaw))) < yaw_tol_deg, (x, y, yaw, p)
        assert 0.0 < p.reproj_px < 1.0 and p.area_px > 500 and p.quality > 0.5


def test_height_matters(scene, poses):
    """Ignoring the marker height (plane z = 0) shifts the position by centimetres away from the nadir."""
    flat = track_aruco.MarkerTracker(scene.view.camera_info(), scene.view.floor_pose(),
                                     track_aruco.MarkerSpec(7, "4X4_50", 0.20, 0.0, (-0.05, 0.02)))
    x, y, yaw = 1.8, 0.5, 0.3
    p = flat.locate(0.0, "", scene.render(x, y, yaw))
    assert math.hypot(p.x - x, p.y - y) > 0.05


def test_cli_outputs_csv_tum_and_bag(scene, tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    truth = [(100.0 + 0.1 * k, 2.0 + 0.3 * k, 2.2 + 0.05 * k, 0.1 * k) for k in range(5)]
    for t, x, y, yaw in truth:
        cv2.imwrite(str(frames / f"frame_{t:.3f}.png"), scene.render(x, y, yaw))
    cv2.imwrite(str(frames / "frame_100.500.png"), scene.render(20.0, 20.0, 0.0))  # robot out of view
    scene.view.floor_pose().save(tmp_path / "floor.yaml")
    scene.view.camera_info().save(tmp_path / "cam.yaml")
    out_csv, out_tum, out_bag = tmp_path / "gt.csv", tmp_path / "gt.tum", tmp_path / "gt.bag"
    rc = track_aruco.main([str(frames), "--floor", str(tmp_path / "floor.yaml"), "--camera", str(tmp_path / "cam.yaml"),
                           "--names-as-time", "--marker-id", "7", "--marker-side", "0.2", "--marker-height", "0.3",
                           "--marker-offset=-0.05,0.02", "--csv", str(out_csv), "--tum", str(out_tum),
                           "--bag", str(out_bag), "--no-progress"])
    assert rc == 0
    rows = out_csv.read_text().splitlines()
    assert rows[0].startswith("t,x,y,yaw,quality") and len(rows) == 7
    assert rows[-1].split(",")[5] == "0"                                 # the out-of-view frame
    for series in (read_trajectory(out_csv), read_trajectory(out_tum), read_trajectory(out_bag, "/ground_truth/aruco_pose")):
        assert len(series.t) == 5
        assert np.allclose(series.t, [tt for tt, *_ in truth], atol=1e-6)
        assert np.allclose(series.x, [x for _, x, _, _ in truth], atol=0.005)
        assert np.allclose(series.y, [y for _, _, y, _ in truth], atol=0.005)
        assert np.allclose(series.yaw, [a for *_, a in truth], atol=0.01)


def test_end_to_end_with_calibrated_overhead_camera(scene, poses, tmp_path):
    """Floor pose from calibrate_floor (ArUco grid on the floor), then tracking."""
    board, mpp = draw_grid_board(get_dictionary("4X4_50"), 5, 4, 0.15, 0.05, 1000.0, first_id=10, margin=0.03)
    img = scene.render_floor([Layer(cv2.cvtColor(board, cv2.COLOR_GRAY2BGR), mpp, floor_pose(3.2, 2.1, 0.3))])
    spec_f = calibrate_floor.PatternSpec("aruco", (5, 4), marker_side=0.15, marker_sep=0.05, first_id=10)
    fit = calibrate_floor.fit_floor(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), scene.view.camera_info(), spec_f,
                                    (3.2, 2.1, 0.3), frame="map")
    tracker = track_aruco.MarkerTracker(scene.view.camera_info(), fit.pose, spec())
    errs = []
    for x, y, yaw in poses:
        p = tracker.locate(0.0, "", scene.render(x, y, yaw))
        errs.append((math.hypot(p.x - x, p.y - y), math.degrees(abs(wrap_angle(p.yaw - yaw)))))
    errs = np.array(errs)
    assert errs[:, 0].max() < 0.01 and errs[:, 1].max() < 1.0


def test_marker_never_seen_is_an_error(scene, tmp_path, capsys):
    frames = tmp_path / "frames"
    frames.mkdir()
    cv2.imwrite(str(frames / "a.png"), scene.render(3.0, 2.0, 0.0))
    scene.view.floor_pose().save(tmp_path / "floor.yaml")
    out = tmp_path / "gt.csv"
    rc = track_aruco.main([str(frames), "--floor", str(tmp_path / "floor.yaml"), "--marker-id", "3",
                           "--marker-side", "0.2", "--marker-height", "0.3", "--csv", str(out), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["floor.yaml", "frames"]


def test_bag_without_the_topic_is_an_error(scene, tmp_path, capsys):
    from composite_nav.tools.bagio import write_pose_stamped
    bag = tmp_path / "in.bag"
    write_pose_stamped(bag, "/some/pose", [1.0], [0.0], [0.0], [0.0])
    scene.view.floor_pose().save(tmp_path / "floor.yaml")
    out = tmp_path / "gt.tum"
    rc = track_aruco.main([str(bag), "--topic", "/overhead/image_raw", "--floor", str(tmp_path / "floor.yaml"),
                           "--marker-id", "7", "--marker-side", "0.2", "--marker-height", "0.3",
                           "--tum", str(out), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no topic /overhead/image_raw" in err[0]
    assert not out.exists()


def test_reads_images_from_a_bag(scene, tmp_path):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    bag = tmp_path / "cam.bag"
    with Writer(str(bag)) as w:
        c_raw = w.add_connection("/overhead/image_raw", "sensor_msgs/msg/Image", typestore=store)
        c_cmp = w.add_connection("/overhead/image_raw/compressed", "sensor_msgs/msg/CompressedImage", typestore=store)
        for k in range(2):
            img = scene.render(3.0 + 0.5 * k, 2.0, 0.2)
            hdr = T["std_msgs/msg/Header"](seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=50 + k, nanosec=0),
                                           frame_id="overhead")
            rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
            msg = T["sensor_msgs/msg/Image"](header=hdr, height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8",
                                             is_bigendian=0, step=rgb.shape[1] * 3, data=rgb.reshape(-1))
            w.write(c_raw, (50 + k) * 10**9, store.serialize_ros1(msg, "sensor_msgs/msg/Image"))
            png = np.frombuffer(cv2.imencode(".png", img)[1].tobytes(), np.uint8)
            cmsg = T["sensor_msgs/msg/CompressedImage"](header=hdr, format="png", data=png)
            w.write(c_cmp, (50 + k) * 10**9, store.serialize_ros1(cmsg, "sensor_msgs/msg/CompressedImage"))
    scene.view.floor_pose().save(tmp_path / "floor.yaml")
    for topic in ("/overhead/image_raw", "/overhead/image_raw/compressed"):
        out = tmp_path / (topic.replace("/", "_") + ".csv")
        assert track_aruco.main([str(bag), "--topic", topic, "--floor", str(tmp_path / "floor.yaml"),
                                 "--marker-id", "7", "--marker-side", "0.2", "--marker-height", "0.3",
                                 "--marker-offset=-0.05,0.02", "--csv", str(out), "--no-progress"]) == 0
        s = read_trajectory(out)
        assert np.allclose(s.t, [50.0, 51.0]) and np.allclose(s.x, [3.0, 3.5], atol=0.005)
