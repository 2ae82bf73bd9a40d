#!/usr/bin/env python3
"""Live poultry-house simulator node: publishes /clock and the same topics as the bags.

Params: ~scenario (name or path, default nominal), ~seed (0), ~realtime_factor (1.0),
~t0 (1000.0, stamp of sim time 0), ~cmd_timeout (0.5 s: stop when cmd_vel goes stale).
Subscribes cmd_vel (geometry_msgs/Twist).  Set /use_sim_time true for the other nodes.
Importable on Python 3.8 (ROS Noetic); ROS imports happen in main() only.
"""
from __future__ import annotations

import math
import os
import sys
import time

try:
    import composite_nav._core  # noqa: F401  (catkin devel space or installed: the package with its bindings)
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))

STEP = 0.01  # s of sim time per physics step (ground truth at 100 Hz)


def _quat(yaw):
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def static_tf_list(sim):
    """Same mounts as composite_nav.sim.bag.static_transforms, without rosbags."""
    import numpy as np
    from composite_nav.sim.camera import A_OPT_FROM_LINK

    def quat_from_matrix(R):
        w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
        x = math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0
        y = math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0
        z = math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0
        x = math.copysign(x, R[2, 1] - R[1, 2])
        y = math.copysign(y, R[0, 2] - R[2, 0])
        z = math.copysign(z, R[1, 0] - R[0, 1])
        return (x, y, z, w)

    cam, las = sim.camera, sim.laser
    return [("base_link", "laser", (las.x, las.y, las.z), (0.0, 0.0, 0.0, 1.0)),
            ("base_link", "camera_link", (cam.cam_x, cam.cam_y, cam.cam_z), quat_from_matrix(cam.R_base_link)),
            ("camera_link", "camera_color_optical_frame", (0.0, 0.0, 0.0),
             quat_from_matrix(np.asarray(A_OPT_FROM_LINK).T))]


def main(argv=None):
    import rospy
    from geometry_msgs.msg import TransformStamped, Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, Image, LaserScan
    from tf2_msgs.msg import TFMessage

    from composite_nav.sim import Simulator, load_scenario
    from composite_nav.sim.camera import camera_info_fields

    rospy.init_node("composite_nav_sim", argv=argv)
    scenario = rospy.get_param("~scenario", "nominal")
    seed = int(rospy.get_param("~seed", 0))
    rtf = float(rospy.get_param("~realtime_factor", 1.0))
    t0 = float(rospy.get_param("~t0", 1000.0))
    cmd_timeout = float(rospy.get_param("~cmd_timeout", 0.5))
    sc = load_scenario(scenario)
    sim = Simulator(sc, seed=seed)
    state = {"cmd": (0.0, 0.0), "t": -1e9}

    def on_cmd(msg):
        state["cmd"] = (msg.linear.x, msg.angular.z)
        state["t"] = sim.t

    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
    pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=50)
    pub_tfs = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
    pub_scan = rospy.Publisher("scan", LaserScan, queue_size=5)
    pub_img = rospy.Publisher("camera/color/image_raw", Image, queue_size=2)
    pub_info = rospy.Publisher("camera/color/camera_info", CameraInfo, queue_size=2)
    pub_odom = rospy.Publisher("odom", Odometry, queue_size=20)
    pub_gt = rospy.Publisher("ground_truth/odom", Odometry, queue_size=20)
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=5)

    def stamp(t):
        return rospy.Time.from_sec(t0 + t)

    def tfmsg(t, parent, child, tr, q):
        m = TransformStamped()
        m.header.stamp = stamp(t)
        m.header.frame_id = parent
        m.child_frame_id = child
        m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = tr
        (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z,
         m.transform.rotation.w) = q
        return m

    def odom(t, frame, pose, twist):
        m = Odometry()
        m.header.stamp = stamp(t)
        m.header.frame_id = frame
        m.child_frame_id = "base_link"
        m.pose.pose.position.x, m.pose.pose.position.y = pose[0], pose[1]
        q = _quat(pose[2])
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = q[2], q[3]
        m.twist.twist.linear.x, m.twist.twist.angular.z = twist
        return m

    cam, las = sim.camera, sim.laser
    pub_clock.publish(Clock(clock=stamp(0.0)))
    pub_tfs.publish(TFMessage(transforms=[tfmsg(0.0, *it) for it in static_tf_list(sim)]))
    odom_period = 1.0 / sc.odom.rate
    next_odom = odom_period
    wall0 = time.time()
    rospy.loginfo("composite_nav sim: scenario %s seed %d rtf %.2f", sc.name, seed, rtf)
    while not rospy.is_shutdown():
        v, w = state["cmd"] if sim.t - state["t"] <= cmd_timeout else (0.0, 0.0)
        st = sim.step(v, w, STEP)
        pub_clock.publish(Clock(clock=stamp(st.t)))
        for ts, r in st.scans:
            m = LaserScan()
            m.header.stamp = stamp(ts)
            m.header.frame_id = "laser"
            m.angle_min, m.angle_max, m.angle_increment = las.angle_min, las.angle_max, las.angle_increment
            m.scan_time = 1.0 / las.rate
            m.time_increment = m.scan_time / (2 * math.pi / las.angle_increment)
            m.range_min, m.range_max = las.range_min, las.range_max
            m.ranges = r.tolist()
            pub_scan.publish(m)
        for tc, img in st.images:
            im = Image()
            im.header.stamp = stamp(tc)
            im.header.frame_id = "camera_color_optical_frame"
            im.height, im.width = img.shape[:2]
            im.encoding = "bgr8"
            im.step = im.width * 3
            im.data = img.tobytes()
            pub_img.publish(im)
            ci = CameraInfo(header=im.header, **camera_info_fields(cam))
            pub_info.publish(ci)
        if st.t >= next_odom - 1e-9:
            next_odom += odom_period
            pub_odom.publish(odom(st.t, "odom", st.odom_pose, st.odom_twist))
            x, y, yaw = st.odom_pose
            pub_tf.publish(TFMessage(transforms=[tfmsg(st.t, "odom", "base_link", (x, y, 0.0), _quat(yaw))]))
        pub_gt.publish(odom(st.t, "map", st.gt_pose, st.gt_twist))
        if rtf > 0:
            lag = wall0 + st.t / rtf - time.time()
            if lag > 0:
                time.sleep(lag)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
