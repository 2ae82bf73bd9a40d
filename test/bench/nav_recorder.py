#!/usr/bin/python3
"""Recorder of one navigation-benchmark run (nav_bench.launch): ground truth, /cmd_vel and the
CPU time of move_base, written as JSON to ~out once the robot's ground truth passes ~along_end
on ~line (or after ~timeout sim s); then it shuts the launch down (required node)."""
import json
import os
import subprocess
import time

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry


def cpu_seconds(pid):
    """utime + stime of a process, s (None when it is gone)."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def find_pid(pattern):
    r = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True)
    pids = [int(p) for p in r.stdout.split() if int(p) != os.getpid()]
    return pids[0] if pids else None


def main():
    rospy.init_node("nav_recorder")
    x0, y0, x1, y1 = rospy.get_param("~line")
    along_end = rospy.get_param("~along_end")
    timeout = rospy.get_param("~timeout", 120.0)
    out = rospy.get_param("~out")
    n = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
    d = ((x1 - x0) / n, (y1 - y0) / n)
    truth, cmds = [], []
    state = {"done": False}

    def on_truth(m):
        p = m.pose.pose.position
        along = d[0] * (p.x - x0) + d[1] * (p.y - y0)
        lateral = -d[1] * (p.x - x0) + d[0] * (p.y - y0)
        truth.append((m.header.stamp.to_sec(), along, lateral))
        if along >= along_end:
            state["done"] = True

    rospy.Subscriber("/ground_truth/odom", Odometry, on_truth, queue_size=1000)
    rospy.Subscriber("/cmd_vel", Twist, lambda m: cmds.append((rospy.get_rostime().to_sec(), m.linear.x, m.angular.z)),
                     queue_size=1000)
    while not rospy.is_shutdown() and rospy.get_rostime().to_sec() == 0.0:
        rospy.sleep(0.05)
    t0 = rospy.get_rostime().to_sec()
    pid, cpu0, wall0 = None, None, time.time()
    while not rospy.is_shutdown() and not state["done"] and rospy.get_rostime().to_sec() - t0 < timeout:
        if pid is None:
            pid = find_pid("move_base/move_base")
            if pid is not None:
                cpu0, wall0 = cpu_seconds(pid), time.time()
        rospy.sleep(0.1)
    cpu1 = cpu_seconds(pid) if pid is not None else None
    wall = time.time() - wall0
    res = {"finished": state["done"], "t0": t0, "truth": truth, "cmds": cmds,
           "move_base_cpu_s": None if cpu0 is None or cpu1 is None else cpu1 - cpu0, "move_base_wall_s": wall}
    with open(out, "w") as f:
        json.dump(res, f)
    rospy.loginfo("nav_recorder: %s, %d truth samples -> %s", "finished" if state["done"] else "timed out",
                  len(truth), out)
    rospy.signal_shutdown("recorded")


if __name__ == "__main__":
    main()
