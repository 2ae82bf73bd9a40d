#!/usr/bin/env python3
"""Writes the vision rostest bag: aisle frames rendered by construction (C++ renderer
through the bindings), camera_info, ground truth, and a handful of malformed messages.

The robot drives +x along an aisle centred on y = 0 (width 1.2 m) in `map`, following
the left navigation line (y = +0.2 m) with a lateral and heading wobble. Usage:
    make_vision_bag.py OUT.bag [--duration 20] [--rate 10]
"""
import argparse
import math
import os
import sys
import time

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from composite_nav import _core
from composite_nav.sim.camera import camera_info_fields

T0 = 1000.0
WIDTH = 1.2
LINE_Y = WIDTH / 2 - WIDTH / 3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=10.0)
    args = ap.parse_args()
    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]

    def stamp(t):
        sec = int(math.floor(t))
        return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)))

    def header(t, frame):
        return T["std_msgs/msg/Header"](seq=0, stamp=stamp(t), frame_id=frame)

    cam = _core.CameraModel()
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)

    def info(t, k=None):
        f = camera_info_fields(cam, k)
        arr = {key: np.array(f[key], np.float64) for key in ("D", "K", "R", "P")}
        return T["sensor_msgs/msg/CameraInfo"](header=header(t, "camera_color_optical_frame"), height=f["height"],
                                               width=f["width"], distortion_model=f["distortion_model"], **arr,
                                               binning_x=0, binning_y=0, roi=roi)

    def image(t, data, w, h, enc, step):
        return T["sensor_msgs/msg/Image"](header=header(t, "camera_color_optical_frame"), height=h, width=w,
                                          encoding=enc, is_bigendian=0, step=step,
                                          data=np.frombuffer(data, dtype=np.uint8))

    def pose_at(t):
        s = t - T0
        y = LINE_Y + 0.05 * math.sin(2 * math.pi * s / 9.0)
        yaw = math.radians(3.0) * math.sin(2 * math.pi * s / 6.0)
        return 0.4 * s, y, yaw

    tmp = args.out + ".tmp"
    if os.path.exists(tmp):
        os.remove(tmp)
    t_start = time.time()
    n_frames = 0
    with Writer(tmp) as w:
        c_img = w.add_connection("/camera/color/image_raw", "sensor_msgs/msg/Image", typestore=ts)
        c_info = w.add_connection("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts)
        c_gt = w.add_connection("/ground_truth/odom", "nav_msgs/msg/Odometry", typestore=ts)

        def put(conn, t, msg, typ):
            w.write(conn, int(round(t * 1e9)), ts.serialize_ros1(msg, typ))

        # Ground truth at 100 Hz.
        for i in range(int(args.duration * 100) + 1):
            t = T0 + i / 100.0
            x, y, yaw = pose_at(t)
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))
            cov = np.zeros(36)
            odo = T["nav_msgs/msg/Odometry"](
                header=header(t, "map"), child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.4, y=0.0, z=0.0),
                                                       angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
                    covariance=cov))
            put(c_gt, t, odo, "nav_msgs/msg/Odometry")
        # Camera frames; malformed messages at fixed frame indices.
        n = int(args.duration * args.rate)
        bad = {n // 5: "encoding", n // 5 + 1: "step", n // 5 + 2: "zero", n // 5 + 3: "info_zero",
               n // 5 + 4: "info_nan", n // 5 + 5: "old_stamp"}
        for i in range(n):
            t = T0 + 0.5 + i / args.rate
            x, y, yaw = pose_at(t)
            a = _core.SyntheticAisle()
            a.width = WIDTH
            a.robot_y = y
            a.robot_yaw = yaw
            a.seed = i + 1
            frame = _core.render_synthetic_aisle(cam, a)
            put(c_info, t, info(t), "sensor_msgs/msg/CameraInfo")
            # Cycle the encodings the nodelet must accept; mono8 keeps the bag small.
            enc = ("bgr8", "mono8", "rgb8", "mono8")[i % 4]
            if enc == "mono8":
                data, step = np.ascontiguousarray(frame[:, :, 0]).tobytes(), cam.width
            elif enc == "rgb8":
                data, step = np.ascontiguousarray(frame[:, :, ::-1]).tobytes(), cam.width * 3
            else:
                data, step = frame.tobytes(), cam.width * 3
            put(c_img, t, image(t, data, cam.width, cam.height, enc, step), "sensor_msgs/msg/Image")
            n_frames += 1
            kind = bad.get(i)
            tb = t + 0.25 / args.rate
            if kind == "encoding":
                put(c_img, tb, image(tb, frame.tobytes(), cam.width, cam.height, "yuv422_weird", cam.width * 3),
                    "sensor_msgs/msg/Image")
            elif kind == "step":
                put(c_img, tb, image(tb, frame.tobytes()[:-100], cam.width, cam.height, "bgr8", cam.width * 3),
                    "sensor_msgs/msg/Image")
            elif kind == "zero":
                put(c_img, tb, image(tb, b"", 0, 0, "bgr8", 0), "sensor_msgs/msg/Image")
            elif kind == "info_zero":
                put(c_info, tb, info(tb, np.zeros(9)), "sensor_msgs/msg/CameraInfo")
            elif kind == "info_nan":
                put(c_info, tb, info(tb, np.full(9, np.nan)), "sensor_msgs/msg/CameraInfo")
            elif kind == "old_stamp":
                # Written in bag order now, stamped 2 s in the past.
                put(c_img, tb, image(t - 2.0, frame.tobytes(), cam.width, cam.height, "bgr8", cam.width * 3),
                    "sensor_msgs/msg/Image")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}: {n_frames} frames, {os.path.getsize(args.out) / 1e6:.1f} MB, "
          f"{time.time() - t_start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
