"""Bags from the simulator: readable by rosbags and by Debian's rosbag, replayable, deterministic."""
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
sys.path.insert(0, os.path.dirname(__file__))
from rosbags.rosbag1 import Reader  # noqa: E402

from composite_nav.sim import load_scenario  # noqa: E402
from composite_nav.sim.bag import typestore, write_bag  # noqa: E402

DUR = 1.5
CAM = 10.0
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    d = tmp_path_factory.mktemp("bags")
    sc = load_scenario("nominal", overrides={"camera.rate": CAM})
    out = {}
    for name, seed, mal in (("a", 0, False), ("b", 0, False), ("c", 1, False), ("m", 0, True)):
        out[name] = write_bag(sc, str(d / (name + ".bag")), seed=seed, duration=DUR, malformed=mal)
    return out


def sha(p):
    return hashlib.sha256(open(p, "rb").read()).hexdigest()


def test_bag_topics_counts_types(bags):
    r = bags["a"]
    expect = {"/scan": ("sensor_msgs/msg/LaserScan", int(DUR * 25)),
              "/camera/color/image_raw": ("sensor_msgs/msg/Image", int(DUR * CAM)),
              "/camera/color/camera_info": ("sensor_msgs/msg/CameraInfo", int(DUR * CAM)),
              "/odom": ("nav_msgs/msg/Odometry", int(DUR * 50)),
              "/tf": ("tf2_msgs/msg/TFMessage", int(DUR * 50)),
              "/ground_truth/odom": ("nav_msgs/msg/Odometry", int(DUR * 100)),
              "/tf_static": ("tf2_msgs/msg/TFMessage", 1)}
    ts = typestore()
    with Reader(r.path) as rd:
        got = {c.topic: c.msgtype for c in rd.connections}
        assert got == {k: v[0] for k, v in expect.items()}
        counts = {}
        last = {}
        for c in rd.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        for k, (_, n) in expect.items():
            assert counts[k] == n, k
        latched = [c for c in rd.connections if c.topic == "/tf_static"][0]
        assert str(latched.ext.latching) == "1"
        assert rd.start_time == int(1000.0 * 1e9) and abs(rd.end_time - (1000.0 + DUR) * 1e9) < 1e6
        for c, t, raw in rd.messages():
            m = ts.deserialize_ros1(raw, c.msgtype)
            if hasattr(m, "header"):
                st = m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
                assert st == t  # record time = header stamp
                assert st >= last.get(c.topic, 0)
                last[c.topic] = st
            if c.topic == "/camera/color/image_raw":
                assert (m.encoding, m.width, m.height, m.step) == ("bgr8", 640, 480, 1920)
                assert m.data.size == 640 * 480 * 3 and m.header.frame_id == "camera_color_optical_frame"
            elif c.topic == "/scan":
                assert m.ranges.size == 541 and m.header.frame_id == "laser"
            elif c.topic == "/tf_static":
                assert {x.child_frame_id for x in m.transforms} == {"laser", "camera_link",
                                                                    "camera_color_optical_frame"}
            elif c.topic == "/ground_truth/odom":
                assert m.header.frame_id == "map" and m.child_frame_id == "base_link"
            elif c.topic == "/odom":
                assert m.header.frame_id == "odom"


def test_bag_determinism(bags):
    assert sha(bags["a"].path) == sha(bags["b"].path)
    assert sha(bags["a"].path) != sha(bags["c"].path)


def test_malformed_bag(bags):
    r = bags["m"]
    kinds = {b["kind"] for b in r.malformed}
    assert kinds == {"image_bad_encoding", "image_bad_step", "image_zero_size", "camera_info_nan",
                     "scan_nan_negative", "scan_negative_increment", "scan_out_of_order"}
    assert json.load(open(r.path + ".malformed.json")) == r.malformed
    ts = typestore()
    seen = set()
    prev_scan = None
    with Reader(r.path) as rd:
        for c, t, raw in rd.messages():
            m = ts.deserialize_ros1(raw, c.msgtype)
            if c.msgtype == "sensor_msgs/msg/Image":
                if m.encoding != "bgr8":
                    seen.add("enc")
                elif m.width == 0:
                    seen.add("zero")
                elif m.step * m.height != m.data.size:
                    seen.add("step")
            elif c.msgtype == "sensor_msgs/msg/CameraInfo" and not np.all(np.isfinite(m.K)):
                seen.add("info")
            elif c.msgtype == "sensor_msgs/msg/LaserScan":
                if np.isnan(m.ranges).any() and (m.ranges < 0).any():
                    seen.add("nan")
                if m.angle_increment < 0:
                    seen.add("inc")
                st = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                if prev_scan is not None and st < prev_scan:
                    seen.add("order")
                prev_scan = st
    assert seen == {"enc", "zero", "step", "info", "nan", "inc", "order"}


def test_rosbag_info(bags, tmp_path):
    exe = "/usr/bin/rosbag"
    if not os.path.exists(exe):
        pytest.skip("Debian's /usr/bin/rosbag is not installed")
    from test_sim_rosutil import ros_env
    out = subprocess.run([exe, "info", "--yaml", bags["a"].path], env=ros_env(tmp_path), capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    import yaml
    info = yaml.safe_load(out.stdout)
    topics = {t["topic"]: t["messages"] for t in info["topics"]}
    assert topics["/scan"] == int(DUR * 25) and topics["/ground_truth/odom"] == int(DUR * 100)
    assert info["start"] == pytest.approx(1000.0)


def test_rosbag_play(bags, tmp_path):
    if not (os.path.exists("/usr/bin/roscore") and os.path.exists("/usr/bin/rosbag")):
        pytest.skip("roscore / rosbag not installed")
    from test_sim_rosutil import roscore
    with roscore(tmp_path) as env:
        echo = subprocess.Popen(["/usr/bin/rostopic", "echo", "-n", "1", "/scan/header/frame_id"], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(1.5)
        play = subprocess.run(["/usr/bin/rosbag", "play", "-q", "--clock", "-r", "2", bags["a"].path], env=env,
                              capture_output=True, text=True, timeout=60)
        assert play.returncode == 0, play.stderr
        try:
            o, e = echo.communicate(timeout=20)
        finally:
            echo.kill()
        assert "laser" in o, e


def test_make_bag_cli(tmp_path):
    out = tmp_path / "cli.bag"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "make_bag.py"), "--scenario", "waterlogged",
                        "--seed", "2", "--duration", "0.5", "--camera-rate", "6", "--out", str(out),
                        "--map-out", str(tmp_path / "maps")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert out.exists() and "size" in r.stdout and "generated in" in r.stdout
    assert (tmp_path / "maps" / "default_house.yaml").exists()
    with Reader(str(out)) as rd:
        n = {c.topic: c.msgcount for c in rd.connections}
    assert n["/camera/color/image_raw"] == 3 and n["/scan"] == 12
