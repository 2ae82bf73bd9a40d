#!/usr/bin/python3
"""Fault injector for faults_localizer.test: replays a bag (tf, tf_static, scan, ground truth)
at 1x, owning /clock, publishes the map on /map, and replaces or adds hostile input on a
schedule.

Setup: waits for the localizer's subscriptions, then publishes ~map_yaml on /map (latched)
~map_repeats times, 1 s apart, before the first scan.

Time: s = bag time - the bag's first stamp (scenario seconds). /clock and every stamp follow
the bag until a `clock_jump`, which sets both back by `back` s (a simulator restart whose world
goes on: the odometry is continuous). /ground_truth/odom keeps the bag's monotonic stamps, so
the checker's schedule (its start, its end) survives the jump; /ground_truth/odom_clock is the
same truth stamped on /clock, for comparing with the localizer's stamps.

~faults: a list of {what, at} (one event) or {what, from, to} (a window), s in scenario time:
  initialpose_absurd   at: three initialposes: covariance[0] 1e300, covariance[7] 1.7e308,
                       position.x 1e300
  scan_frames          at: the last scan again, in frame `map` and in frame `odom`
  odom_x               window: odom -> base_link translation x set to `value`
  odom_offset          window: odom -> base_link translated by [dx, dy] (a teleport of the
                       odometry source; the robot does not move)
  tf_delay             window: odom -> base_link published `delay` s (wall) late, in order
  clock_jump           at: /clock and every later stamp go back by `back` s
Python 3.8-compatible.
"""
import collections
import time

import rosbag
import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from injection import load_map_msg, split_clock_jumps

CLASSES = {"/tf": TFMessage, "/tf_static": TFMessage, "/scan": LaserScan, "/ground_truth/odom": Odometry}


def load_bag(path):
    """[(bag time s, topic, message)] in time order, deserialised into the installed classes."""
    out = []
    with rosbag.Bag(path) as bag:
        for topic, raw, t in bag.read_messages(topics=list(CLASSES), raw=True):
            m = CLASSES[topic]()
            m.deserialize(raw[1])
            out.append((t.to_sec(), topic, m))
    out.sort(key=lambda e: e[0])
    return out


def initialpose(x, y, cxx, cyy, caa):
    p = PoseWithCovarianceStamped()
    p.header.frame_id = "map"
    p.pose.pose.position.x, p.pose.pose.position.y = x, y
    p.pose.pose.orientation.w = 1.0
    c = [0.0] * 36
    c[0], c[7], c[35] = cxx, cyy, caa
    p.pose.covariance = c
    return p


def main():
    rospy.init_node("fault_injector_localizer")
    events = load_bag(rospy.get_param("~bag"))
    faults = rospy.get_param("~faults", [])
    schedule, jumps = split_clock_jumps(faults)
    repeats = int(rospy.get_param("~map_repeats", 2))
    grid = load_map_msg(rospy.get_param("~map_yaml"))

    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
    pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=100)
    pub_tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
    pub_scan = rospy.Publisher("/scan", LaserScan, queue_size=20)
    pub_gt = rospy.Publisher("/ground_truth/odom", Odometry, queue_size=100)
    pub_gt_clock = rospy.Publisher("/ground_truth/odom_clock", Odometry, queue_size=100)
    pub_map = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
    pub_init = rospy.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=5)

    t_bag0 = events[0][0]
    clock0 = rospy.Time.from_sec(t_bag0 - 0.5)
    # Setup: the localizer subscribed to everything it reads (and the checker to the truth).
    wall = time.time()
    while not rospy.is_shutdown() and time.time() - wall < 30 and (
            pub_scan.get_num_connections() < 1 or pub_map.get_num_connections() < 1
            or pub_init.get_num_connections() < 1 or pub_tf.get_num_connections() < 1
            or pub_gt.get_num_connections() < 1):
        pub_clock.publish(Clock(clock=clock0))
        time.sleep(0.05)
    for e in events:
        if e[1] == "/tf_static":
            pub_tf_static.publish(e[2])
            break
    for k in range(repeats):
        grid.header.stamp = clock0
        pub_map.publish(grid)
        rospy.loginfo("fault_injector_localizer: map %d of %d published", k + 1, repeats)
        end = time.time() + 1.0
        while time.time() < end and not rospy.is_shutdown():
            pub_clock.publish(Clock(clock=clock0))
            time.sleep(0.05)

    back = 0.0            # total clock jump so far
    delayed = collections.deque()  # (release wall time, TFMessage): the tf delay line, in order
    last_scan = None
    last_clock = None
    wall0 = time.time()

    def shift(stamp):
        return rospy.Time.from_sec(stamp.to_sec() - back)

    def flush_delayed(now_wall):
        while delayed and delayed[0][0] <= now_wall:
            pub_tf.publish(delayed.popleft()[1])

    for (t, topic, m) in events:
        if rospy.is_shutdown():
            break
        s = t - t_bag0
        lag = wall0 + s - time.time()
        while lag > 0:
            flush_delayed(time.time())
            time.sleep(min(lag, 0.005))
            lag = wall0 + s - time.time()
        flush_delayed(time.time())
        for f in jumps.due(s):
            back += f["back"]
            rospy.logwarn("fault_injector_localizer: /clock goes back by %.1f s at %.2f s", f["back"], s)
        clock = rospy.Time.from_sec(t - back)
        if last_clock is None or clock != last_clock:
            pub_clock.publish(Clock(clock=clock))
            last_clock = clock
        for f in schedule.due(s):
            if f["what"] == "initialpose_absurd":
                pub_init.publish(initialpose(3.0, 5.53, 1e300, 0.25, 0.07))
                pub_init.publish(initialpose(3.0, 5.53, 0.25, 1.7e308, 0.07))
                pub_init.publish(initialpose(1e300, 5.53, 0.25, 0.25, 0.07))
                rospy.logwarn("fault_injector_localizer: absurd initial poses at %.2f s", s)
            elif f["what"] == "scan_frames" and last_scan is not None:
                for frame in ("map", "odom"):
                    bad = LaserScan()
                    bad.deserialize(last_scan)
                    bad.header.frame_id = frame
                    pub_scan.publish(bad)
                rospy.logwarn("fault_injector_localizer: scans in frames map and odom at %.2f s", s)
        if topic == "/tf_static":
            continue
        if topic == "/ground_truth/odom":
            pub_gt.publish(m)  # monotonic bag stamps: the checker's schedule
            c = Odometry()
            c.deserialize(_ser(m))
            c.header.stamp = shift(m.header.stamp)
            pub_gt_clock.publish(c)
            continue
        if topic == "/scan":
            m.header.stamp = shift(m.header.stamp)
            pub_scan.publish(m)
            last_scan = _ser(m)
            continue
        # /tf: odom -> base_link at 50 Hz.
        delay = 0.0
        for tr in m.transforms:
            tr.header.stamp = shift(tr.header.stamp)
            if tr.child_frame_id.lstrip("/") != "base_link":
                continue
            st = s
            f = schedule.active("odom_x", st)
            if f:
                tr.transform.translation.x = f["value"]
            f = schedule.active("odom_offset", st)
            if f:
                tr.transform.translation.x += f["dx"]
                tr.transform.translation.y += f["dy"]
            f = schedule.active("tf_delay", st)
            if f:
                delay = f["delay"]
        if delay > 0.0 or delayed:
            # In order behind anything still delayed.
            release = max(time.time() + delay, delayed[-1][0] if delayed else 0.0)
            delayed.append((release, m))
        else:
            pub_tf.publish(m)
    end = time.time() + 1.0
    while delayed and time.time() < end:
        flush_delayed(time.time())
        time.sleep(0.005)
    rospy.loginfo("fault_injector_localizer: done")
    rospy.spin()


def _ser(m):
    from io import BytesIO
    b = BytesIO()
    m.serialize(b)
    return b.getvalue()


if __name__ == "__main__":
    main()
