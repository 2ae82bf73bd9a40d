#!/usr/bin/python3
"""Closed-loop stand-in for the robot, the vision nodelet and the localizer, for
fusion_inputs.test: publishes /clock, ground truth, odom, aisle_observation and localizer_status
computed from a unicycle integrated from the fusion nodelet's cmd_vel, and cuts the sources
on a schedule (sim seconds from start):

  ~vision_cut [t0, t1]   no aisle_observation in [t0, t1)
  ~laser_cut  [t0, t1]   no localizer_status in [t0, t1)
  ~bad_at     t          a burst of malformed inputs (NaN yaw, NaN pose, future stamp,
                         out-of-order stamp, out-of-range reliability, invalid observation)
  ~duration   s          then exit
  ~cmd_in     [v, w, t_stop]  also publish cmd_vel_in (v, w) at 20 Hz until t_stop (wrapper mode)
  ~laser_as_amcl  bool   publish the laser as amcl would (geometry_msgs/PoseWithCovarianceStamped
                         on amcl_pose) instead of localizer_status

The aisle: centre line y = 0 along +x, width ~aisle_width, left navigation line at
y = w/2 - w/3; the robot starts at (~x0, ~y0, ~yaw0). Python 3.8-compatible.
"""
import math

import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from composite_nav.msg import AisleObservation, LocalizerStatus
from injection import odom_msg

T0 = 1000.0
DT = 0.01


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def main():
    rospy.init_node("fusion_feeder")
    width = rospy.get_param("~aisle_width", 1.2)
    look = rospy.get_param("~lookahead", 1.5)
    vcut = rospy.get_param("~vision_cut", [6.0, 10.0])
    lcut = rospy.get_param("~laser_cut", [10.0, 14.0])
    bad_at = rospy.get_param("~bad_at", 3.0)
    duration = rospy.get_param("~duration", 22.0)
    rtf = rospy.get_param("~realtime_factor", 1.0)
    x, y, yaw = rospy.get_param("~x0", 0.5), rospy.get_param("~y0", 0.3), rospy.get_param("~yaw0", 0.05)
    lines = (width / 2 - width / 3, -width / 2 + width / 3)  # left, right nav line y
    cmd = {"v": 0.0, "w": 0.0}

    def on_cmd(m):
        cmd["v"], cmd["w"] = m.linear.x, m.angular.z

    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
    pub_gt = rospy.Publisher("/ground_truth/odom", Odometry, queue_size=20)
    pub_odom = rospy.Publisher("odom", Odometry, queue_size=20)
    pub_obs = rospy.Publisher("aisle_observation", AisleObservation, queue_size=10)
    as_amcl = rospy.get_param("~laser_as_amcl", False)
    pub_las = rospy.Publisher("amcl_pose", PoseWithCovarianceStamped, queue_size=10) if as_amcl else \
        rospy.Publisher("localizer_status", LocalizerStatus, queue_size=10)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=5)
    cmd_in = rospy.get_param("~cmd_in", None)
    pub_cmd_in = rospy.Publisher("cmd_vel_in", Twist, queue_size=5)

    import time
    wall_start = time.time()
    # Wait for the fusion nodelet to connect to our topics (wall time: no clock yet).
    while not rospy.is_shutdown() and time.time() - wall_start < 20 and (
            pub_obs.get_num_connections() == 0 or pub_las.get_num_connections() == 0):
        pub_clock.publish(Clock(clock=rospy.Time.from_sec(T0)))
        time.sleep(0.05)

    def observation(t, px, py, pyaw, valid=True):
        o = AisleObservation()
        o.header.stamp = rospy.Time.from_sec(t)
        o.header.frame_id = "base_link"
        o.valid = valid
        o.reason = "ok" if valid else "no_left_edge"
        o.aisle_width = width
        for k in range(2):
            e = py - lines[k]
            o.lateral_offsets[k] = e
            o.yaw_lookaheads[k] = wrap(pyaw - math.atan2(-e, look))
        o.nav_line = 0
        o.yaw = o.yaw_lookahead = o.yaw_lookaheads[0]
        o.yaw_line = pyaw
        o.lateral_offset = o.lateral_offsets[0]
        o.reliability = o.reliability_improved = 0.8
        o.reliability_paper = 0.7
        return o

    def laser(t, px, py, pyaw):
        m = LocalizerStatus()
        m.header.stamp = rospy.Time.from_sec(t)
        m.header.frame_id = "map"
        m.valid = True
        m.reason = "ok"
        m.state = LocalizerStatus.STATE_TRACKING
        m.pose.x, m.pose.y, m.pose.theta = px, py, pyaw
        # 3.3 cm std across the path: the improved laser reliability is ~0.9
        m.covariance = [0.033 ** 2, 0, 0, 0, 0.033 ** 2, 0, 0, 0, 0.01]
        m.match_score = 0.9
        return m

    def amcl(m):
        """The same estimate as amcl publishes it: pose + the 6x6 covariance (x, y, yaw block)."""
        a = PoseWithCovarianceStamped()
        a.header = m.header
        a.pose.pose.position.x, a.pose.pose.position.y = m.pose.x, m.pose.y
        a.pose.pose.orientation.z, a.pose.pose.orientation.w = math.sin(m.pose.theta / 2), math.cos(m.pose.theta / 2)
        cov = [0.0] * 36
        for i, r in enumerate((0, 1, 5)):
            for j, c in enumerate((0, 1, 5)):
                cov[r * 6 + c] = m.covariance[i * 3 + j]
        a.pose.covariance = cov
        return a

    n = 0
    bad_done = False
    wall0 = time.time()
    while not rospy.is_shutdown():
        s = n * DT
        t = T0 + s
        if s > duration:
            break
        # Integrate the last command (the fusion nodelet's cmd_vel).
        v, w = cmd["v"], cmd["w"]
        x += v * math.cos(yaw) * DT
        y += v * math.sin(yaw) * DT
        yaw = wrap(yaw + w * DT)
        pub_clock.publish(Clock(clock=rospy.Time.from_sec(t)))
        pub_gt.publish(odom_msg(t, "map", x, y, yaw, v, w))
        if n % 2 == 0:
            pub_odom.publish(odom_msg(t, "odom", x, y, yaw, v, w))
        if n % 3 == 0 and not (vcut[0] <= s < vcut[1]):
            pub_obs.publish(observation(t, x, y, yaw))
        if n % 4 == 0 and not (lcut[0] <= s < lcut[1]):
            pub_las.publish(amcl(laser(t, x, y, yaw)) if as_amcl else laser(t, x, y, yaw))
        if cmd_in and n % 5 == 0 and s < cmd_in[2]:
            ci = Twist()
            ci.linear.x, ci.angular.z = cmd_in[0], cmd_in[1]
            pub_cmd_in.publish(ci)
        if not bad_done and s >= bad_at:
            bad_done = True
            o = observation(t, x, y, yaw)
            o.yaw_lookaheads[0] = float("nan")
            pub_obs.publish(o)
            o = observation(t + 5.0, x, y, yaw)  # future stamp
            pub_obs.publish(o)
            o = observation(t - 1.0, x, y, yaw)  # older than the last one
            pub_obs.publish(o)
            o = observation(t, x, y, yaw)
            o.reliability_improved = 3.0
            pub_obs.publish(o)
            pub_obs.publish(observation(t, x, y, yaw, valid=False))
            m = laser(t, x, y, yaw)
            m.pose.x = float("nan")
            pub_las.publish(amcl(m) if as_amcl else m)
            m = laser(t + 5.0, x, y, yaw)
            pub_las.publish(amcl(m) if as_amcl else m)
            m = laser(t, x, y, yaw)
            m.covariance = [float("inf")] + list(m.covariance[1:])
            pub_las.publish(amcl(m) if as_amcl else m)
            bad = Twist()
            bad.linear.x = float("nan")
            pub_cmd_in.publish(bad)
        n += 1
        lag = wall0 + s / rtf - time.time()
        if lag > 0:
            time.sleep(lag)
    rospy.loginfo("fusion_feeder: done at x=%.2f y=%.3f yaw=%.3f", x, y, yaw)
    rospy.spin()


if __name__ == "__main__":
    main()
