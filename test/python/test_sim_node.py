"""The live node stays importable on Debian's interpreter and Python 3.8 syntax; optional live check."""
import ast
import glob
import os
import subprocess
import sys
import time

import pytest

sys.path.insert(0, os.path.dirname(__file__))
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
NODE = os.path.join(ROOT, "scripts", "sim_node.py")


def test_python38_syntax():
    files = [NODE] + [f for f in glob.glob(os.path.join(ROOT, "src", "composite_nav", "sim", "*.py"))
                      if not f.endswith(("bag.py", "overhead.py"))]
    for f in files:
        ast.parse(open(f).read(), filename=f, feature_version=(3, 8))


def test_node_imports_with_debian_python():
    if not os.path.exists("/usr/bin/python3"):
        pytest.skip("/usr/bin/python3 missing")
    code = ("import importlib.util, sys; s = importlib.util.spec_from_file_location('n', %r); "
            "m = importlib.util.module_from_spec(s); s.loader.exec_module(m); import rospy; "
            "from composite_nav.sim import Simulator, load_scenario; "
            "print(len(m.static_tf_list(Simulator(load_scenario('nominal'), render=False))))" % NODE)
    # The devel space first (the package with its bindings: the simulator reads routes through
    # the core's parser), the sources as a fallback, as scripts/sim_node.py itself does.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (os.environ.get("PYTHONPATH", ""),
                                                                 os.path.join(ROOT, "src")) if p))
    r = subprocess.run(["/usr/bin/python3", "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "3"


def test_node_live(tmp_path):
    if not os.path.exists("/usr/bin/roscore"):
        pytest.skip("roscore not installed")
    from test_sim_rosutil import roscore
    with roscore(tmp_path) as env:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.environ.get("PYTHONPATH", ""), os.path.join(ROOT, "src")) if p)
        node = subprocess.Popen(["/usr/bin/python3", NODE, "_scenario:=nominal", "_seed:=0", "_realtime_factor:=2.0"],
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        pub = subprocess.Popen(["/usr/bin/rostopic", "pub", "-r", "20", "/cmd_vel", "geometry_msgs/Twist",
                                "{linear: {x: 0.4}}"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            def echo(topic, field):
                r = subprocess.run(["/usr/bin/rostopic", "echo", "-n", "1", "%s/%s" % (topic, field)], env=env,
                                   capture_output=True, text=True, timeout=40)
                return r.stdout
            assert "laser" in echo("/scan", "header/frame_id")
            assert "camera_color_optical_frame" in echo("/camera/color/image_raw", "header/frame_id")
            x0 = float(echo("/ground_truth/odom", "pose/pose/position/x").split()[0])
            time.sleep(2.0)
            x1 = float(echo("/ground_truth/odom", "pose/pose/position/x").split()[0])
            assert x1 > x0 + 0.1  # cmd_vel drives the robot
        finally:
            pub.terminate()
            node.terminate()
            try:
                node.wait(10)
            except subprocess.TimeoutExpired:
                node.kill()
            pub.wait(10)
