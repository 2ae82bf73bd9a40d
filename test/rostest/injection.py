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


def load_map_msg(yaml_path):
    """A map_server YAML + 8-bit image as nav_msgs/OccupancyGrid (trinary: occupied 100 above
    occupied_thresh, free 0 below free_thresh, else -1; grid row 0 at the image's bottom).
    Pure Python, so a test can publish a map without the package's compiled bindings (the
    sanitizer job has none)."""
    import os

    import cv2
    import numpy as np
    from nav_msgs.msg import OccupancyGrid
    import yaml

    with open(yaml_path) as f:
        y = yaml.safe_load(f)
    img_path = y["image"] if os.path.isabs(y["image"]) else os.path.join(os.path.dirname(yaml_path), y["image"])
    img = cv2.imread(img_path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise IOError("cannot read map image %s" % img_path)
    if img.ndim == 3:  # map_server averages the colour channels
        img = img[:, :, :3].astype(np.float64).mean(axis=2)
    v = img.astype(np.float64)
    p = v / 255.0 if int(y.get("negate", 0)) else (255.0 - v) / 255.0
    data = np.full(v.shape, -1, dtype=np.int8)
    data[p > float(y["occupied_thresh"])] = 100
    data[p < float(y["free_thresh"])] = 0
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.resolution = float(y["resolution"])
    m.info.height, m.info.width = data.shape
    m.info.origin.position.x, m.info.origin.position.y = float(y["origin"][0]), float(y["origin"][1])
    yaw = float(y["origin"][2]) if len(y["origin"]) > 2 else 0.0
    m.info.origin.orientation.z, m.info.origin.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    m.data = data[::-1].reshape(-1).tolist()
    return m
