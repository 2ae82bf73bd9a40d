"""Write simulator runs as ROS 1 bags with ``rosbags`` (no ROS install needed; Python >= 3.10).

Topics and frames per CONVENTIONS.md.  Stamps are sim time + ``t0`` (default 1000 s);
the record time of each message equals its header stamp, except for the injected
out-of-order message (record time keeps increasing, header stamp jumps back).
The bag is written to a temporary name and renamed (rosbags refuses to overwrite).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import cv2
import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .camera import A_OPT_FROM_LINK, camera_info_fields
from .scenario import Scenario, load_scenario
from .simulator import Simulator, open_loop_run

TOPICS = {
    "tf": "/tf",
    "tf_static": "/tf_static",
    "scan": "/scan",
    "image": "/camera/color/image_raw",
    "compressed": "/camera/color/image_raw/compressed",
    "camera_info": "/camera/color/camera_info",
    "odom": "/odom",
    "gt": "/ground_truth/odom",
    "imu": "/imu/data",
}
FRAMES = {"map": "map", "odom": "odom", "base": "base_link", "laser": "laser", "camera": "camera_link",
          "optical": "camera_color_optical_frame"}

_TF_MSG = "geometry_msgs/TransformStamped[] transforms\n"


def typestore():
    ts = get_typestore(Stores.ROS1_NOETIC)
    if "tf2_msgs/msg/TFMessage" not in ts.types:
        ts.register(get_types_from_msg(_TF_MSG, "tf2_msgs/msg/TFMessage"))
    return ts


def quat_from_matrix(R: np.ndarray):
    """(x, y, z, w) of a rotation matrix."""
    m = R
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return (x, y, z, w) if w >= 0 else (-x, -y, -z, -w)


def static_transforms(sim: Simulator):
    """[(parent, child, (tx, ty, tz), (qx, qy, qz, qw))] of the sensor mounts."""
    cam, las = sim.camera, sim.laser
    return [
        (FRAMES["base"], FRAMES["laser"], (las.x, las.y, las.z), (0.0, 0.0, 0.0, 1.0)),
        (FRAMES["base"], FRAMES["camera"], (cam.cam_x, cam.cam_y, cam.cam_z), quat_from_matrix(cam.R_base_link)),
        (FRAMES["camera"], FRAMES["optical"], (0.0, 0.0, 0.0), quat_from_matrix(A_OPT_FROM_LINK.T)),
    ]


class Msgs:
    """Message builders over a rosbags typestore."""

    def __init__(self, ts):
        self.ts = ts
        T = ts.types
        self.Header = T["std_msgs/msg/Header"]
        self.Time = T["builtin_interfaces/msg/Time"]
        self.Image = T["sensor_msgs/msg/Image"]
        self.CImage = T["sensor_msgs/msg/CompressedImage"]
        self.Info = T["sensor_msgs/msg/CameraInfo"]
        self.ROI = T["sensor_msgs/msg/RegionOfInterest"]
        self.Scan = T["sensor_msgs/msg/LaserScan"]
        self.Odom = T["nav_msgs/msg/Odometry"]
        self.PoseCov = T["geometry_msgs/msg/PoseWithCovariance"]
        self.TwistCov = T["geometry_msgs/msg/TwistWithCovariance"]
        self.Pose = T["geometry_msgs/msg/Pose"]
        self.Twist = T["geometry_msgs/msg/Twist"]
        self.Point = T["geometry_msgs/msg/Point"]
        self.Quat = T["geometry_msgs/msg/Quaternion"]
        self.Vec = T["geometry_msgs/msg/Vector3"]
        self.TfS = T["geometry_msgs/msg/TransformStamped"]
        self.Tf = T["geometry_msgs/msg/Transform"]
        self.TFM = T["tf2_msgs/msg/TFMessage"]
        self.Imu = T["sensor_msgs/msg/Imu"]
        self.seq: Dict[str, int] = {}

    def stamp(self, t: float):
        sec = int(math.floor(t))
        ns = int(round((t - sec) * 1e9))
        if ns >= 1000000000:
            sec, ns = sec + 1, ns - 1000000000
        return self.Time(sec=sec, nanosec=ns)

    def header(self, t: float, frame: str, key: str = ""):
        s = self.seq.get(key, 0)
        self.seq[key] = s + 1
        return self.Header(seq=s, stamp=self.stamp(t), frame_id=frame)

    def image(self, t, img, frame=FRAMES["optical"], encoding="bgr8", step=None, data=None, width=None,
              height=None):
        h, w = img.shape[:2]
        return self.Image(header=self.header(t, frame, "img"), height=h if height is None else height,
                          width=w if width is None else width, encoding=encoding, is_bigendian=0,
                          step=w * 3 if step is None else step,
                          data=np.frombuffer(img.tobytes(), np.uint8) if data is None else data)

    def compressed(self, t, img, quality=90, frame=FRAMES["optical"]):
        ok, buf = cv2.imencode(".jpg", img, [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)])
        return self.CImage(header=self.header(t, frame, "cimg"), format="bgr8; jpeg compressed bgr8",
                           data=np.frombuffer(buf.tobytes(), np.uint8))

    def camera_info(self, t, cam, frame=FRAMES["optical"], K=None):
        f = camera_info_fields(cam, K)
        arr = {k: np.array(f[k], np.float64) for k in ("D", "K", "R", "P")}
        return self.Info(header=self.header(t, frame, "info"), height=f["height"], width=f["width"],
                         distortion_model=f["distortion_model"], **arr, binning_x=0, binning_y=0,
                         roi=self.ROI(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))

    def scan(self, t, ranges, las, frame=FRAMES["laser"], increment=None):
        inc = las.angle_increment if increment is None else increment
        return self.Scan(header=self.header(t, frame, "scan"), angle_min=float(las.angle_min),
                         angle_max=float(las.angle_max), angle_increment=float(inc),
                         time_increment=float(1.0 / las.rate / (2 * math.pi / las.angle_increment)),
                         scan_time=float(1.0 / las.rate), range_min=float(las.range_min),
                         range_max=float(las.range_max), ranges=np.asarray(ranges, np.float32),
                         intensities=np.zeros(0, np.float32))

    def odom(self, t, frame, child, pose, twist, pos_var=1e-4, yaw_var=1e-3, key="odom"):
        x, y, yaw = pose
        cov = np.zeros(36)
        cov[0] = cov[7] = pos_var
        cov[14] = cov[21] = cov[28] = 1e6  # z, roll, pitch not estimated
        cov[35] = yaw_var
        tcov = np.zeros(36)
        tcov[0] = 1e-3
        tcov[7] = tcov[14] = tcov[21] = tcov[28] = 1e6
        tcov[35] = 1e-3
        return self.Odom(
            header=self.header(t, frame, key), child_frame_id=child,
            pose=self.PoseCov(pose=self.Pose(position=self.Point(x=float(x), y=float(y), z=0.0),
                                             orientation=self.Quat(x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                                   w=math.cos(yaw / 2))), covariance=cov),
            twist=self.TwistCov(twist=self.Twist(linear=self.Vec(x=float(twist[0]), y=0.0, z=0.0),
                                                 angular=self.Vec(x=0.0, y=0.0, z=float(twist[1]))),
                                covariance=tcov))

    def tf(self, t, items, key="tf"):
        out = []
        for parent, child, tr, q in items:
            out.append(self.TfS(header=self.header(t, parent, key + child), child_frame_id=child,
                                transform=self.Tf(translation=self.Vec(x=float(tr[0]), y=float(tr[1]), z=float(tr[2])),
                                                  rotation=self.Quat(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                                                     w=float(q[3])))))
        return self.TFM(transforms=out)

    def imu(self, t, wz, frame=FRAMES["base"]):
        cov = np.zeros(9)
        cov[0] = -1.0  # orientation not provided (REP-145)
        return self.Imu(header=self.header(t, frame, "imu"), orientation=self.Quat(x=0.0, y=0.0, z=0.0, w=1.0),
                        orientation_covariance=cov,
                        angular_velocity=self.Vec(x=0.0, y=0.0, z=float(wz)),
                        angular_velocity_covariance=np.array([1e6, 0, 0, 0, 1e6, 0, 0, 0, 4e-6]),
                        linear_acceleration=self.Vec(x=0.0, y=0.0, z=9.81),
                        linear_acceleration_covariance=np.array([1e6, 0, 0, 0, 1e6, 0, 0, 0, 1e6]))


@dataclass
class BagResult:
    path: str
    duration: float
    counts: Dict[str, int]
    size_bytes: int
    wall_time: float
    malformed: List[dict] = field(default_factory=list)


def write_bag(sc, out_path: str, seed: int = 0, duration: float = 10.0, t0: float = 1000.0,
              compressed: bool = False, raw: bool = True, imu: bool = False, malformed: bool = False,
              compression: str = "none", progress=None) -> BagResult:
    """Run ``open_loop_run(sc, seed, duration)`` and write it as a ROS 1 bag at out_path."""
    if isinstance(sc, str):
        sc = load_scenario(sc)
    tic = time.time()
    ts = typestore()
    M = Msgs(ts)
    out_path = os.path.abspath(out_path)
    os.makedirs(os.path.dirname(out_path) or ".", exist_ok=True)
    tmp = "%s.tmp-%d.bag" % (out_path, os.getpid())
    if os.path.exists(tmp):
        os.remove(tmp)
    run = open_loop_run(sc, seed=seed, duration=duration)
    sim = run.sim
    counts: Dict[str, int] = {}
    bad: List[dict] = []
    odom_period = 1.0 / sc.odom.rate
    with Writer(tmp) as w:
        if compression != "none":
            w.set_compression({"bz2": Writer.CompressionFormat.BZ2, "lz4": Writer.CompressionFormat.LZ4}[compression])
        types = {"tf": "tf2_msgs/msg/TFMessage", "tf_static": "tf2_msgs/msg/TFMessage",
                 "scan": "sensor_msgs/msg/LaserScan", "image": "sensor_msgs/msg/Image",
                 "compressed": "sensor_msgs/msg/CompressedImage", "camera_info": "sensor_msgs/msg/CameraInfo",
                 "odom": "nav_msgs/msg/Odometry", "gt": "nav_msgs/msg/Odometry", "imu": "sensor_msgs/msg/Imu"}
        use = ["tf_static", "tf", "odom", "gt", "scan", "camera_info"] + (["image"] if raw else []) + \
            (["compressed"] if compressed else []) + (["imu"] if imu else [])
        conns = {}
        for k in use:
            conns[k] = w.add_connection(TOPICS[k], types[k], typestore=ts, callerid="/composite_nav_sim",
                                        latching=1 if k == "tf_static" else None)

        def put(key, t_rec, msg):
            w.write(conns[key], int(round(t_rec * 1e9)), ts.serialize_ros1(msg, types[key]))
            counts[TOPICS[key]] = counts.get(TOPICS[key], 0) + 1

        put("tf_static", t0, M.tf(t0, static_transforms(sim), key="tfs"))
        # malformed injections: (sim time, kind), spread over the middle of the run
        plan = []
        if malformed:
            kinds = ["image_bad_encoding", "image_bad_step", "image_zero_size", "camera_info_nan",
                     "scan_nan_negative", "scan_negative_increment", "scan_out_of_order"]
            for i, k in enumerate(kinds):
                plan.append([duration * (0.3 + 0.4 * i / len(kinds)), k])
        last_scan_stamp = None
        next_odom = odom_period
        for st in run:
            for (tsn, rng_) in st.scans:
                tt = t0 + tsn
                put("scan", tt, M.scan(tt, rng_, sim.laser))
                last_scan_stamp = tt
            for (tc, img) in st.images:
                tt = t0 + tc
                put("camera_info", tt, M.camera_info(tt, sim.camera))
                if raw:
                    put("image", tt, M.image(tt, img))
                if compressed:
                    put("compressed", tt, M.compressed(tt, img))
            tt = t0 + st.t
            if st.t >= next_odom - 1e-9:
                next_odom += odom_period
                put("odom", tt, M.odom(tt, FRAMES["odom"], FRAMES["base"], st.odom_pose, st.odom_twist))
                x, y, yaw = st.odom_pose
                put("tf", tt, M.tf(tt, [(FRAMES["odom"], FRAMES["base"], (x, y, 0.0),
                                         (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))]))
            put("gt", tt, M.odom(tt, FRAMES["map"], FRAMES["base"], st.gt_pose, st.gt_twist, 1e-8, 1e-8, key="gt"))
            if imu and st.imu_yaw_rate is not None:
                put("imu", tt, M.imu(tt, st.imu_yaw_rate))
            while plan and st.t >= plan[0][0]:
                _, kind = plan.pop(0)
                bad.append(_inject(kind, put, M, sim, tt, last_scan_stamp, raw))
            if progress is not None:
                progress(st.t)
    os.replace(tmp, out_path)
    res = BagResult(out_path, duration, counts, os.path.getsize(out_path), time.time() - tic, bad)
    if malformed:
        with open(out_path + ".malformed.json", "w") as f:
            json.dump(bad, f, indent=1)
    return res


def _inject(kind, put, M: Msgs, sim: Simulator, tt: float, last_scan_stamp, raw: bool) -> dict:
    cam, las = sim.camera, sim.laser
    img = np.full((cam.height, cam.width, 3), 128, np.uint8)
    rec = {"kind": kind, "record_time": tt}
    if kind == "image_bad_encoding":
        m = M.image(tt, img, encoding="xyz123")
        put("image", tt, m) if raw else None
        rec["topic"] = TOPICS["image"]
    elif kind == "image_bad_step":
        data = np.frombuffer(img.tobytes(), np.uint8)[: cam.width * 3 * (cam.height - 10)]
        put("image", tt, M.image(tt, img, data=data)) if raw else None
        rec["topic"] = TOPICS["image"]
    elif kind == "image_zero_size":
        put("image", tt, M.image(tt, img, width=0, height=0, step=0, data=np.zeros(0, np.uint8))) if raw else None
        rec["topic"] = TOPICS["image"]
    elif kind == "camera_info_nan":
        K = np.zeros(9)
        K[2] = float("nan")
        put("camera_info", tt, M.camera_info(tt, cam, K=K))
        rec["topic"] = TOPICS["camera_info"]
    elif kind == "scan_nan_negative":
        r = np.full(las.n_beams, 5.0, np.float32)
        r[::7] = np.nan
        r[3::11] = -1.0
        put("scan", tt, M.scan(tt, r, las))
        rec["topic"] = TOPICS["scan"]
    elif kind == "scan_negative_increment":
        r = np.full(las.n_beams, 5.0, np.float32)
        put("scan", tt, M.scan(tt, r, las, increment=-las.angle_increment))
        rec["topic"] = TOPICS["scan"]
    elif kind == "scan_out_of_order":
        st = (last_scan_stamp if last_scan_stamp is not None else tt) - 0.5
        r = np.full(las.n_beams, 5.0, np.float32)
        put("scan", tt, M.scan(st, r, las))
        rec["topic"] = TOPICS["scan"]
        rec["header_stamp"] = st
    if not raw and rec.get("topic") == TOPICS["image"]:
        rec["skipped"] = "no raw image topic"
    return rec
