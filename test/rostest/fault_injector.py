#!/usr/bin/python3
"""Fault injector for faults_fusion.test and faults_vision.test: publishes /clock and the inputs
of the fusion nodelet (~mode: fusion) or of the vision nodelet (~mode: vision), and replaces
or adds hostile messages on a schedule.

Time: /clock runs at T0 + s (s: scenario seconds since the start) until a `clock_jump`, which
sets it back by `back` seconds (a bag loop, a simulator restart); every message is stamped
with /clock. /ground_truth/odom is stamped on the scenario's own monotonic time T0 + s instead,
so the checker's schedule (its start, its reconfigure times, its end) survives the jump.

~faults: a list of {what, at} (one event) or {what, from, to} (a window), s in scenario time.
  fusion mode (a unicycle integrated from cmd_vel, on the left navigation line of an aisle
  along +x centred on y = 0, so both sources say yaw ~0):
    odom_rate_hostile    window: odom angular.z cycles 50, 1e6, 1e300, -50 rad/s (finite)
    observation_future   one observation stamped 1e6 s ahead
    observation_older    one observation stamped 1 s before the last one
    status_future        one localizer_status stamped 1e6 s ahead
    status_hostile       window: every status has a bad covariance, cycling: a negative variance
                         with match_score 0, not positive semi-definite, not symmetric, a
                         variance of 1e6 m^2
    observation_hostile  window: every observation is valid with yaw +-1e300 or a lateral offset
                         of 1e300 / -50 m, cycling
    cut_sources          window: no observation and no status
    cmd_in               window: cmd_vel_in is (v, w) instead of ~cmd_in
    clock_jump           at: /clock goes back by `back` s
  vision mode (one rendered aisle frame, mono8, with its camera_info, at ~rate):
    image_duplicate      the next frame published 3 times with the same stamp
    image_bad_encoding   one extra image with encoding 16UC1
    image_bad_size       one extra image whose data is shorter than step x height
    image_future         one frame stamped 1e6 s ahead
    camera_info          window: camera_info with `field` (fx, fy, cx, cy) set to `value`
    aisle_ahead          one composite_nav/AisleAhead with `width` and `nav_line` (as the fusion
                         nodelet announces the next aisle; the frame's aisle is 1.2 m wide)
    clock_jump           as above
~cmd_in [v, w]: the wrapper's cmd_vel_in outside `cmd_in` windows (fusion mode), 20 Hz.
~duration: then exit. Python 3.8-compatible.
"""
import math
import time

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from injection import odom_msg, split_clock_jumps

T0 = 1000.0
DT = 0.01


def run(step, setup_wait, duration, clock, pub_clock):
    """Drives the scenario: step(s, now) every DT of scenario time, /clock = T0 + s - the jumps."""
    setup_wait()
    jumped = 0.0
    n = 0
    wall0 = time.time()
    while not rospy.is_shutdown():
        s = n * DT
        if s > duration:
            break
        for f in clock.due(s):
            if f["what"] == "clock_jump":
                jumped += f["back"]
                rospy.logwarn("fault_injector: /clock goes back by %.1f s at %.2f s", f["back"], s)
        now = T0 + s - jumped
        pub_clock.publish(Clock(clock=rospy.Time.from_sec(now)))
        step(s, now)
        n += 1
        lag = wall0 + s - time.time()
        if lag > 0:
            time.sleep(lag)
    rospy.loginfo("fault_injector: done")


def fusion_mode(schedule, clock, duration, pub_clock, pub_gt):
    from composite_nav.msg import AisleObservation, LocalizerStatus
    width, look = 1.2, 1.5
    lines = (width / 2 - width / 3, -width / 2 + width / 3)
    st = {"x": 0.5, "y": lines[0], "yaw": 0.0, "v": 0.0, "w": 0.0, "n": 0}
    cmd_in = rospy.get_param("~cmd_in", [0.3, 0.0])

    def on_cmd(m):
        st["v"], st["w"] = m.linear.x, m.angular.z

    pub_odom = rospy.Publisher("odom", Odometry, queue_size=20)
    pub_obs = rospy.Publisher("aisle_observation", AisleObservation, queue_size=20)
    pub_las = rospy.Publisher("localizer_status", LocalizerStatus, queue_size=20)
    pub_cmd_in = rospy.Publisher("cmd_vel_in", Twist, queue_size=20)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=5)

    def observation(t):
        o = AisleObservation()
        o.header.stamp = rospy.Time.from_sec(t)
        o.header.frame_id = "base_link"
        o.valid = True
        o.reason = "ok"
        o.aisle_width = width
        for k in range(2):
            e = st["y"] - lines[k]
            o.lateral_offsets[k] = e
            o.yaw_lookaheads[k] = math.atan2(math.sin(st["yaw"] - math.atan2(-e, look)),
                                             math.cos(st["yaw"] - math.atan2(-e, look)))
        o.yaw = o.yaw_lookahead = o.yaw_lookaheads[0]
        o.yaw_line = st["yaw"]
        o.lateral_offset = o.lateral_offsets[0]
        o.reliability = o.reliability_improved = 0.8
        o.reliability_paper = 0.7
        return o

    def status(t):
        m = LocalizerStatus()
        m.header.stamp = rospy.Time.from_sec(t)
        m.header.frame_id = "map"
        m.valid = True
        m.reason = "ok"
        m.state = LocalizerStatus.STATE_TRACKING
        m.pose.x, m.pose.y, m.pose.theta = st["x"], st["y"], st["yaw"]
        m.covariance = [0.033 ** 2, 0, 0, 0, 0.033 ** 2, 0, 0, 0, 0.01]
        m.match_score = 0.9
        return m

    hostile_cov = [
        ([0.001, 0, 0, 0, -0.001, 0, 0, 0, 0.01], 0.0),        # a negative variance, match 0
        ([0.001, 0.5, 0, 0.5, 0.001, 0, 0, 0, 0.01], 0.9),     # not positive semi-definite
        ([0.001, 0.0005, 0, -0.0005, 0.001, 0, 0, 0, 0.01], 0.9),  # not symmetric
        ([1e6, 0, 0, 0, 1e6, 0, 0, 0, 0.01], 0.9),             # 1000 m standard deviation
    ]
    odom_hostile = [50.0, 1e6, 1e300, -50.0]

    def hostile_observation(t, i):
        o = observation(t)
        k = i % 4
        if k == 0:
            o.yaw_lookaheads[0] = o.yaw = o.yaw_lookahead = 1e300
        elif k == 1:
            o.yaw_lookaheads[1] = -1e300
        elif k == 2:
            o.lateral_offsets[0] = o.lateral_offset = 1e300
        else:
            o.lateral_offsets[1] = -50.0
        return o

    def step(s, now):
        n = st["n"]
        st["n"] += 1
        v, w = st["v"], st["w"]
        st["x"] += v * math.cos(st["yaw"]) * DT
        st["y"] += v * math.sin(st["yaw"]) * DT
        st["yaw"] = math.atan2(math.sin(st["yaw"] + w * DT), math.cos(st["yaw"] + w * DT))
        pub_gt.publish(odom_msg(T0 + s, "map", st["x"], st["y"], st["yaw"], v, w))
        if n % 2 == 0:
            w_odom = odom_hostile[(n // 2) % 4] if schedule.active("odom_rate_hostile", s) else w
            pub_odom.publish(odom_msg(now, "odom", st["x"], st["y"], st["yaw"], v, w_odom))
        cut = schedule.active("cut_sources", s) is not None
        if n % 3 == 0 and not cut:
            if schedule.active("observation_hostile", s):
                pub_obs.publish(hostile_observation(now, n // 3))
            else:
                pub_obs.publish(observation(now))
        if n % 4 == 0 and not cut:
            m = status(now)
            if schedule.active("status_hostile", s):
                m.covariance, m.match_score = hostile_cov[(n // 4) % len(hostile_cov)]
            pub_las.publish(m)
        if n % 5 == 0:
            f = schedule.active("cmd_in", s)
            c = Twist()
            c.linear.x, c.angular.z = (f["v"], f["w"]) if f else (cmd_in[0], cmd_in[1])
            pub_cmd_in.publish(c)
        for f in schedule.due(s):
            if f["what"] == "observation_future":
                pub_obs.publish(observation(now + 1e6))
            elif f["what"] == "observation_older":
                pub_obs.publish(observation(now - 1.0))
            elif f["what"] == "status_future":
                pub_las.publish(status(now + 1e6))

    def wait():
        wall = time.time()
        while not rospy.is_shutdown() and time.time() - wall < 20 and (
                pub_obs.get_num_connections() < 1 or pub_las.get_num_connections() < 1
                or pub_cmd_in.get_num_connections() < 1 or pub_odom.get_num_connections() < 2):
            pub_clock.publish(Clock(clock=rospy.Time.from_sec(T0)))
            time.sleep(0.05)

    run(step, wait, duration, clock, pub_clock)


def vision_mode(schedule, clock, duration, pub_clock, pub_gt):
    import numpy as np
    from sensor_msgs.msg import CameraInfo, Image

    from composite_nav import _core
    from composite_nav.msg import AisleAhead
    from composite_nav.sim.camera import camera_info_fields

    rate = rospy.get_param("~rate", 10.0)
    cam = _core.CameraModel()
    a = _core.SyntheticAisle()
    a.width = 1.2
    a.robot_y = 1.2 / 2 - 1.2 / 3  # on the left navigation line, heading along the aisle
    a.robot_yaw = 0.0
    a.seed = 1
    frame = np.ascontiguousarray(_core.render_synthetic_aisle(cam, a)[:, :, 0]).tobytes()
    pub_img = rospy.Publisher("image", Image, queue_size=20)
    pub_info = rospy.Publisher("camera_info", CameraInfo, queue_size=20)
    pub_aisle = rospy.Publisher("aisle_ahead", AisleAhead, queue_size=5)
    every = int(round(1.0 / (rate * DT)))
    st = {"n": 0, "duplicate": False}

    def image(t, data=frame, encoding="mono8", step=cam.width):
        m = Image()
        m.header.stamp = rospy.Time.from_sec(t)
        m.header.frame_id = "camera_color_optical_frame"
        m.width, m.height, m.encoding, m.step, m.data = cam.width, cam.height, encoding, step, data
        return m

    def info(t, field=None, value=None):
        f = camera_info_fields(cam)
        if field is not None:
            f["K"][{"fx": 0, "fy": 4, "cx": 2, "cy": 5}[field]] = value
        m = CameraInfo()
        m.header.stamp = rospy.Time.from_sec(t)
        m.header.frame_id = "camera_color_optical_frame"
        m.width, m.height, m.distortion_model = f["width"], f["height"], f["distortion_model"]
        m.D, m.K, m.R, m.P = f["D"], f["K"], f["R"], f["P"]
        return m

    def step(s, now):
        n = st["n"]
        st["n"] += 1
        pub_gt.publish(odom_msg(T0 + s, "map", 0.0, a.robot_y, 0.0, 0.0, 0.0))
        due = schedule.due(s)
        if any(e["what"] == "image_duplicate" for e in due):
            st["duplicate"] = True  # the next frame
        if n % every == 0:
            f = schedule.active("camera_info", s)
            pub_info.publish(info(now, f["field"], f["value"]) if f else info(now))
            copies = 3 if st["duplicate"] else 1
            st["duplicate"] = False
            for _ in range(copies):
                pub_img.publish(image(now))
        for e in due:
            if e["what"] == "image_bad_encoding":
                pub_img.publish(image(now + 0.001, encoding="16UC1", step=cam.width * 2,
                                      data=frame + frame))
            elif e["what"] == "image_bad_size":
                pub_img.publish(image(now + 0.001, data=frame[:-100]))
            elif e["what"] == "image_future":
                pub_img.publish(image(now + 1e6))
            elif e["what"] == "aisle_ahead":
                m = AisleAhead()
                m.header.stamp = rospy.Time.from_sec(now)
                m.leg, m.width, m.nav_line = int(e.get("leg", 0)), float(e["width"]), int(e["nav_line"])
                pub_aisle.publish(m)

    def wait():
        wall = time.time()
        while not rospy.is_shutdown() and time.time() - wall < 20 and (
                pub_img.get_num_connections() < 1 or pub_info.get_num_connections() < 1
                or pub_aisle.get_num_connections() < 1):
            pub_clock.publish(Clock(clock=rospy.Time.from_sec(T0)))
            time.sleep(0.05)
        time.sleep(0.5)  # image_transport's subscriber may connect a moment after the topic shows

    run(step, wait, duration, clock, pub_clock)


def main():
    rospy.init_node("fault_injector")
    mode = rospy.get_param("~mode", "fusion")
    faults = rospy.get_param("~faults", [])
    # The clock jump is run's; every other event is the mode's step's.
    schedule, clock = split_clock_jumps(faults)
    duration = rospy.get_param("~duration", 15.0)
    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
    pub_gt = rospy.Publisher("/ground_truth/odom", Odometry, queue_size=50)
    if mode == "fusion":
        fusion_mode(schedule, clock, duration, pub_clock, pub_gt)
    elif mode == "vision":
        vision_mode(schedule, clock, duration, pub_clock, pub_gt)
    else:
        raise SystemExit("fault_injector: ~mode must be fusion or vision, got %r" % mode)
    rospy.spin()


if __name__ == "__main__":
    main()
