"""A private ROS master for a benchmark: a free port, ROS_MASTER_URI / ROS_IP set for this
process and its children, the processes it starts stopped (SIGINT, then SIGKILL) at the end.

    with PrivateMaster(build_dir, logdir) as ros:
        ros.spawn(["nodelet", "manager"], log="manager.log")
        ...
"""
import os
import signal
import socket
import subprocess
import time


def free_port():
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PrivateMaster:
    def __init__(self, build, logdir=None):
        self.port = free_port()
        os.environ["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % self.port
        os.environ["ROS_IP"] = "127.0.0.1"
        os.environ.setdefault("ROS_HOME", os.path.join(build, "ros_home"))
        self.logdir = logdir
        if logdir:
            os.makedirs(logdir, exist_ok=True)
        self.started = []

    def spawn(self, args, log=None, stdout=None, env=None):
        """Starts args in its own process group; output to logdir/log, or `stdout`, or nowhere."""
        if log is not None:
            stdout, stderr = open(os.path.join(self.logdir, log), "w"), subprocess.STDOUT
        else:
            stdout, stderr = (stdout if stdout is not None else subprocess.DEVNULL), subprocess.DEVNULL
        p = subprocess.Popen(args, stdout=stdout, stderr=stderr, start_new_session=True, env=env)
        self.started.append(p)
        return p

    @staticmethod
    def stop(p):
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()

    def wait_ready(self, timeout=20.0):
        """Blocks until the master answers (or the timeout passes)."""
        import rosgraph
        t_end = time.time() + timeout
        while time.time() < t_end:
            try:
                rosgraph.Master("/bench").getPid()
                return True
            except Exception:
                time.sleep(0.1)
        return False

    def __enter__(self):
        self.spawn(["roscore", "-p", str(self.port)], log="roscore.log" if self.logdir else None)
        self.wait_ready()
        return self

    def __exit__(self, *exc):
        for p in reversed(self.started):
            self.stop(p)
        return False
