"""Helpers (no tests) for the sim tests that need Debian's ROS tools (roscore, rosbag)."""
import contextlib
import os
import shutil
import socket
import subprocess
import time

ROS_PY = "/usr/bin/python3"


def ros_env(tmpdir, port=None):
    env = dict(os.environ)
    env["PATH"] = "/usr/bin:/bin:" + env.get("PATH", "")  # Debian's python3 first (pyenv has no rospy)
    env["ROS_HOME"] = str(tmpdir)
    env["ROS_LOG_DIR"] = os.path.join(str(tmpdir), "log")
    env["ROS_IP"] = "127.0.0.1"
    env.pop("ROS_HOSTNAME", None)
    if port:
        env["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % port
    env.pop("PYTHONHOME", None)
    return env


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


@contextlib.contextmanager
def roscore(tmpdir):
    exe = shutil.which("roscore", path="/usr/bin")
    if exe is None:
        raise FileNotFoundError("roscore")
    port = free_port()
    env = ros_env(tmpdir, port)
    p = subprocess.Popen([exe, "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t = time.time()
        while time.time() - t < 20:
            r = subprocess.run(["/usr/bin/rosparam", "list"], env=env, capture_output=True)
            if r.returncode == 0:
                break
            time.sleep(0.3)
        else:
            raise RuntimeError("roscore did not come up")
        yield env
    finally:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
