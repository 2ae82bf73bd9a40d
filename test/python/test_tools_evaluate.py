"""metrics (hand-computed values) and the evaluate CLI (bags, CSV/TUM, table, plots, bad inputs)."""

import math

import cv2
import numpy as np
import pytest

from composite_nav.tools import evaluate
from composite_nav.tools import metrics as M


def test_lateral_deviation_signs_and_values():
    line = (1.0, 1.0, 5.0, 1.0)                       # along +x at y = 1
    xy = [[2.0, 1.5], [3.0, 0.8], [4.0, 1.0]]
    assert np.allclose(M.lateral_deviation(xy, line), [0.5, -0.2, 0.0])
    assert np.allclose(M.along_line(xy, line), [1.0, 2.0, 3.0])
    # reversed direction: left becomes right
    assert np.allclose(M.lateral_deviation(xy, (5.0, 1.0, 1.0, 1.0)), [-0.5, 0.2, 0.0])
    # 45 degree line through the origin: (1, 0) is 1/sqrt(2) to its right
    assert M.lateral_deviation([[1.0, 0.0]], (0, 0, 2, 2))[0] == pytest.approx(-1 / math.sqrt(2))


def test_summary_statistics_by_hand():
    e = [0.3, -0.4, 0.0, 0.1]
    assert M.rmse(e) == pytest.approx(math.sqrt((0.09 + 0.16 + 0.0 + 0.01) / 4))
    assert M.mae(e) == pytest.approx(0.2)
    assert M.mdev(e) == pytest.approx(0.4)
    assert math.isnan(M.rmse([]))


def test_angular_deviation_wraps():
    line = (0.0, 0.0, 0.0, 3.0)                       # pointing +y (pi/2)
    a = M.angular_deviation([math.pi / 2 + 0.1, -math.pi + 0.05, math.pi / 2], line)
    assert np.allclose(a, [0.1, -math.pi + 0.05 - math.pi / 2 + 2 * math.pi, 0.0])
    assert M.angular_deviation([-math.pi / 2], (0, 0, 1, 0))[0] == pytest.approx(-math.pi / 2)
    assert M.wrap_angle(-math.pi) == pytest.approx(math.pi)


def test_line_metrics_and_clip():
    line = (0.0, 0.0, 4.0, 0.0)
    xy = np.array([[-1.0, 9.0], [1.0, 0.1], [2.0, -0.2], [3.0, 0.1], [5.0, 9.0]])
    mask = M.on_segment(xy, line)
    assert mask.tolist() == [False, True, True, True, False]
    r = M.line_metrics(xy[mask], [0.0, 0.1, -0.1], line)
    assert r["rmse"] == pytest.approx(math.sqrt(0.06 / 3)) and r["mdev"] == pytest.approx(0.2)
    assert r["mae"] == pytest.approx(0.4 / 3) and r["ang_rmse"] == pytest.approx(math.sqrt(0.02 / 3))
    with pytest.raises(ValueError):
        M.as_line((1, 1, 1, 1))


def test_associate():
    i, j = M.associate([0.0, 1.0, 2.0, 3.5], [0.1, 0.95, 2.5, 10.0], 0.2)
    assert i.tolist() == [0, 1] and j.tolist() == [0, 1]


def _write_odom_bag(path, runs):
    """runs: {topic: (t, x, y, yaw, msgtype)}"""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    with Writer(str(path)) as w:
        for topic, (t, x, y, yaw, msgtype) in runs.items():
            conn = w.add_connection(topic, msgtype, typestore=store)
            for k in range(len(t)):
                sec = int(t[k]); nsec = int(round((t[k] - sec) * 1e9))
                hdr = T["std_msgs/msg/Header"](seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                                               frame_id="map")
                pose = T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=float(x[k]), y=float(y[k]), z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw[k] / 2),
                                                                  w=math.cos(yaw[k] / 2)))
                cov = T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36))
                if msgtype == "nav_msgs/msg/Odometry":
                    tw = T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                                                           angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
                        covariance=np.zeros(36))
                    msg = T[msgtype](header=hdr, child_frame_id="base_link", pose=cov, twist=tw)
                else:
                    msg = T[msgtype](header=hdr, pose=cov)
                w.write(conn, sec * 10**9 + nsec, store.serialize_ros1(msg, msgtype))


@pytest.fixture()
def run_files(tmp_path):
    t = np.arange(0.0, 20.0, 0.1)
    x = 1.0 + 0.4 * t                                 # drives along +x from x = 1
    y_gt = 2.0 + 0.03 * np.sin(t)                    # line y = 2
    yaw_gt = np.arctan2(0.03 * np.cos(t), 0.4)
    est_off = 0.01
    bag = tmp_path / "run.bag"
    _write_odom_bag(bag, {"/ground_truth/odom": (t, x, y_gt, yaw_gt, "nav_msgs/msg/Odometry"),
                          "/amcl_pose": (t, x + est_off, y_gt, yaw_gt, "geometry_msgs/msg/PoseWithCovarianceStamped")})
    tum = tmp_path / "laser.tum"
    y2 = 2.0 + 0.2 * np.sin(t / 4)
    q = np.arctan2(0.05 * np.cos(t / 4), 0.4)
    np.savetxt(tum, np.column_stack([t, x, y2, 0 * t, 0 * t, 0 * t, np.sin(q / 2), np.cos(q / 2)]))
    return tmp_path, t, x, y_gt, yaw_gt, y2, q


def test_cli_table_bag_and_tum(run_files, capsys):
    d, t, x, y_gt, yaw_gt, y2, q = run_files
    line = (1.0, 2.0, 8.0, 2.0)
    csv_out = d / "m.csv"
    plots = d / "plots"
    plots.mkdir()
    rc = evaluate.main(["--run", f"waterlogged/fusion={d / 'run.bag'}", "--run", f"waterlogged/laser only={d / 'laser.tum'}",
                        "--line", ",".join(map(str, line)), "--est-topic", "/amcl_pose", "--paper",
                        "--csv-out", str(csv_out), "--plot-dir", str(plots)])
    assert rc == 0
    out = capsys.readouterr().out
    along = x - 1.0                                   # the line starts at x = 1 and is 7 m long
    keep = (along >= 1.0) & (along <= 7.0 - 1.0)      # default Table I window: 1 m in, 1 m end zone
    e1, e2 = y_gt[keep] - 2.0, y2[keep] - 2.0
    row1 = next(ln for ln in out.splitlines() if "| fusion |" in ln).split("|")
    row2 = next(ln for ln in out.splitlines() if "| laser only |" in ln).split("|")
    assert float(row1[3]) == pytest.approx(math.sqrt(np.mean(e1 ** 2)), abs=1e-4)
    assert float(row1[4]) == pytest.approx(np.mean(np.abs(e1)), abs=1e-4)
    assert float(row1[5]) == pytest.approx(np.max(np.abs(e1)), abs=1e-4)
    assert float(row1[6]) == pytest.approx(math.sqrt(np.mean(yaw_gt[keep] ** 2)), abs=1e-4)
    assert float(row1[7]) == pytest.approx(0.01, abs=1e-4)       # the estimate is 1 cm ahead
    assert float(row2[3]) == pytest.approx(math.sqrt(np.mean(e2 ** 2)), abs=1e-4)
    assert row1[-4].strip() == "0.0454" and row2[-2].strip() == "0.3250"   # paper Table I columns
    assert csv_out.read_text().count("\n") == 3
    pngs = sorted(plots.glob("*.png"))
    assert [p.name for p in pngs] == ["waterlogged_angular.png", "waterlogged_distance.png", "waterlogged_trajectory.png"]
    for p in pngs:
        assert p.stat().st_size > 10_000
        img = cv2.imread(str(p))
        assert img is not None and img.std() > 5


def test_cli_selection_window_options(run_files, capsys):
    d, t, x, y_gt = run_files[:4]
    line = "1.0,2.0,8.0,2.0"
    spec = f"waterlogged/fusion={d / 'run.bag'}"

    def rmse_col(extra):
        assert evaluate.main(["--run", spec, "--line", line] + extra) == 0
        out = capsys.readouterr().out
        return float(next(ln for ln in out.splitlines() if "| fusion |" in ln).split("|")[3])

    for extra, keep in ((["--skip-start", "0", "--end-zone", "0"], (x >= 1.0) & (x <= 8.0)),
                        (["--skip-start", "2.5", "--end-zone", "3"], (x - 1.0 >= 2.5) & (x - 1.0 <= 4.0)),
                        (["--no-clip"], np.ones(len(x), bool))):
        assert rmse_col(extra) == pytest.approx(math.sqrt(np.mean((y_gt[keep] - 2.0) ** 2)), abs=1e-4), extra
    # an empty window is an input error naming the options; a negative one a usage error
    assert evaluate.main(["--run", spec, "--line", line, "--skip-start", "4", "--end-zone", "4"]) == 2
    assert "--skip-start" in capsys.readouterr().err
    assert evaluate.main(["--run", spec, "--line", line, "--end-zone", "-1"]) == 2
    assert "--end-zone" in capsys.readouterr().err


def test_missing_topic_is_an_error(run_files, capsys):
    d = run_files[0]
    out = d / "table.md"
    rc = evaluate.main(["--run", f"a/b={d / 'run.bag'}", "--topic", "/odometry/filtered", "--line", "0,0,1,0",
                        "--table-out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no topic /odometry/filtered" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("content,needle", [("t,x\n1,2\n", "needs columns"), ("1 2 3\n", "8 numbers"),
                                            ("", "no poses")])
def test_bad_trajectory_files(tmp_path, capsys, content, needle):
    bad = tmp_path / "bad.txt"
    bad.write_text(content)
    assert evaluate.main(["--run", f"a/b={bad}", "--line", "0,0,1,0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_bad_run_spec_and_line(tmp_path, capsys):
    assert evaluate.main(["--run", "nolabel.tum", "--line", "0,0,1,0"]) == 2
    assert "SCENARIO/MODE" in capsys.readouterr().err
    f = tmp_path / "a.tum"
    f.write_text("0 0 0 0 0 0 0 1\n")
    assert evaluate.main(["--run", f"a/b={f}", "--line", "1,1,1,1"]) == 2
    assert "coincide" in capsys.readouterr().err
