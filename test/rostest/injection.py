"""Shared pieces of the rostest input generators (fault_injector.py, fault_injector_localizer.py,
fusion_feeder.py): the fault schedule and the odometry message they all publish.

Imported from the scripts' own directory (rosrun runs them from test/rostest)."""
import math

from nav_msgs.msg import Odometry
import rospy


class Schedule:
    """Faults from a ~faults list: {what, at} (one event) or {what, from, to} (a window), in
    scenario seconds."""

    def __init__(self, faults):
        self.faults = faults
        self.fired = set()

    def active(self, what, s):
        """The window of kind `what` containing s, or None."""
        for f in self.faults:
            if f["what"] == what and "from" in f and f["from"] <= s < f["to"]:
                return f
        return None

    def due(self, s):
        """One-shot events whose time has come, each once."""
        out = []
        for i, f in enumerate(self.faults):
            if "at" in f and i not in self.fired and s >= f["at"]:
                self.fired.add(i)
                out.append(f)
        return out


def split_clock_jumps(faults):
    """(Schedule of every fault but the clock jumps, Schedule of the clock jumps)."""
    return (Schedule([f for f in faults if f["what"] != "clock_jump"]),
            Schedule([f for f in faults if f["what"] == "clock_jump"]))


def odom_msg(stamp, frame, x, y, yaw, v, w):
    """A planar nav_msgs/Odometry of base_link in `frame`, stamped `stamp` (s)."""
    m = Odometry()
    m.header.stamp = rospy.Time.from_sec(stamp)
    m.header.frame_id = frame
    m.child_frame_id = "base_link"
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    m.twist.twist.linear.x, m.twist.twist.angular.z = v, w
    return m
