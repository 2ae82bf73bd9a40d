"""track_aruco: ground-truth robot trajectory from a fixed overhead camera (paper Sec. IV-A).

An ArUco marker lies face up on the robot's top, ``--marker-height`` above the
floor, its printed x axis (top-left -> top-right corner) along base_link +x
(else give --marker-yaw-offset), its centre at --marker-offset in base_link.
The overhead camera is calibrated: intrinsics (camera_info YAML from
calibrate_camera) and its pose over the floor (YAML from calibrate_floor, floor
frame = map).  Per frame the marker corners are detected and mapped to the map:

* ``plane`` (default): corners are undistorted and back-projected onto the plane
  z = marker height through ``H_h = K [r1 r2 t + r3 h]``; a square of the known side
  is fitted (least squares, rigid) to the four points -> centre and yaw.
* ``pnp``: cv2.solvePnP (IPPE_SQUARE) on the four corners, composed with the
  camera pose; gives the marker height as a check.

Output: CSV ``t,x,y,yaw,quality,detected,reproj_px,area_px,z,frame`` (every
frame), TUM ``t x y z qx qy qz qw`` (detected frames) and optionally a bag with
geometry_msgs/PoseStamped.  quality = clamp(1 - reproj_px / --max-reproj, 0, 1),
0 when the marker is not detected.
"""

import math
import sys
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from . import bagio
from .aruco_compat import MarkerDetector, get_dictionary, marker_object_points
from .camera import CameraInfo, FloorPose, apply_h, homography
from .common import AtomicOutputs, float_list_type, make_parser, progress, run_main
from .errors import DetectionError, UsageError
from .metrics import wrap_angle
from .sources import open_source

PROG = "track_aruco"


@dataclass
class MarkerSpec:
    marker_id: int
    dictionary: str = "4X4_50"
    side: float = 0.20
    height: float = 0.30
    offset: Tuple[float, float] = (0.0, 0.0)
    yaw_offset: float = 0.0


@dataclass
class FramePose:
    t: float
    frame: str
    detected: bool
    x: float = float("nan")
    y: float = float("nan")
    yaw: float = float("nan")
    z: float = float("nan")
    reproj_px: float = float("nan")
    area_px: float = 0.0
    quality: float = 0.0


def fit_square(points: np.ndarray, side: float) -> Tuple[np.ndarray, float, np.ndarray]:
    """Rigid least-squares fit of the marker square to 4 plane points (TL, TR, BR, BL).

    Returns (centre xy, yaw of the marker x axis, fitted corners 4x2).
    """
    model = marker_object_points(side)[:, :2]
    c = points.mean(axis=0)
    p = points - c
    s = np.sum(model[:, 0] * p[:, 1] - model[:, 1] * p[:, 0])
    d = np.sum(model[:, 0] * p[:, 0] + model[:, 1] * p[:, 1])
    yaw = math.atan2(s, d)
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return c, yaw, model @ R.T + c


class MarkerTracker:
    """Locates one marker per image in the floor (map) frame."""

    def __init__(self, cam: CameraInfo, floor: FloorPose, spec: MarkerSpec, method: str = "plane",
                 max_reproj: float = 2.0) -> None:
        if method not in ("plane", "pnp"):
            raise UsageError(f"unknown method {method!r} (plane or pnp)")
        if spec.side <= 0:
            raise UsageError("--marker-side must be > 0")
        self.cam, self.floor, self.spec, self.method = cam, floor, spec, method
        self.max_reproj = max_reproj
        self.detector = MarkerDetector(get_dictionary(spec.dictionary))
        self.K, self.D = np.asarray(cam.K, float), np.asarray(cam.D, float)
        self.H_h = homography(self.K, floor.R_oc, floor.t_oc, spec.height)
        self.H_h_inv = np.linalg.inv(self.H_h)

    def locate(self, t: float, frame: str, img: np.ndarray) -> FramePose:
        corners = self.detector.detect(img).get(self.spec.marker_id)
        if corners is None:
            return FramePose(t, frame, False)
        area = float(abs(cv2.contourArea(corners.astype(np.float32))))
        if self.method == "plane":
            und = cv2.undistortPoints(corners.reshape(-1, 1, 2), self.K, self.D, P=self.K).reshape(-1, 2)
            pts = apply_h(self.H_h_inv, und)
            centre, myaw, fitted = fit_square(pts, self.spec.side)
            reproj = float(np.sqrt(np.mean(np.sum((apply_h(self.H_h, fitted) - und) ** 2, axis=1))))
            z = self.spec.height
        else:
            obj = marker_object_points(self.spec.side)
            ok, rvec, tvec = cv2.solvePnP(obj, corners, self.K, self.D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
            if not ok:
                return FramePose(t, frame, False, area_px=area)
            proj, _ = cv2.projectPoints(obj, rvec, tvec, self.K, self.D)
            reproj = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - corners) ** 2, axis=1))))
            R_cm = cv2.Rodrigues(rvec)[0]
            R_wm = self.floor.R_oc.T @ R_cm
            p = self.floor.R_oc.T @ (tvec.ravel() - self.floor.t_oc)
            centre, myaw, z = p[:2], math.atan2(R_wm[1, 0], R_wm[0, 0]), float(p[2])
        yaw = wrap_angle(myaw - self.spec.yaw_offset)
        ox, oy = self.spec.offset
        x = centre[0] - (ox * math.cos(yaw) - oy * math.sin(yaw))
        y = centre[1] - (ox * math.sin(yaw) + oy * math.cos(yaw))
        quality = float(np.clip(1.0 - reproj / self.max_reproj, 0.0, 1.0))
        return FramePose(t, frame, True, float(x), float(y), float(yaw), z, reproj, area, quality)


def write_csv(path, poses: Sequence[FramePose]) -> None:
    with open(path, "w") as f:
        f.write("t,x,y,yaw,quality,detected,reproj_px,area_px,z,frame\n")
        for p in poses:
            f.write(f"{p.t:.9f},{p.x:.6f},{p.y:.6f},{p.yaw:.6f},{p.quality:.4f},{int(p.detected)},"
                    f"{p.reproj_px:.4f},{p.area_px:.1f},{p.z:.4f},{p.frame}\n")


def write_tum(path, poses: Sequence[FramePose]) -> None:
    with open(path, "w") as f:
        f.write("# t x y z qx qy qz qw  (track_aruco, detected frames)\n")
        for p in poses:
            if p.detected:
                f.write(f"{p.t:.9f} {p.x:.6f} {p.y:.6f} 0 0 0 {math.sin(p.yaw / 2):.9f} {math.cos(p.yaw / 2):.9f}\n")


def build_parser():
    p = make_parser(PROG, __doc__.split("\n\n")[0])
    p.add_argument("input", help="image folder, video file, or .bag (with --topic)")
    p.add_argument("--floor", required=True, help="floor-pose YAML of the overhead camera (calibrate_floor)")
    p.add_argument("--camera", help="camera_info YAML (default: K of --floor, no distortion)")
    p.add_argument("--topic", help="image topic of a bag")
    p.add_argument("--rate", type=float, help="frame rate of an image folder (Hz); default 1, or the video's")
    p.add_argument("--names-as-time", action="store_true", help="folder: timestamps from the file names")
    p.add_argument("--step", type=int, default=1, help="use every N-th frame")
    p.add_argument("--marker-id", type=int, required=True)
    p.add_argument("--dictionary", default="4X4_50", help="ArUco dictionary, e.g. 4X4_50, 6X6_250")
    p.add_argument("--marker-side", type=float, required=True, help="black square side (m)")
    p.add_argument("--marker-height", type=float, required=True, help="marker plane above the floor (m)")
    p.add_argument("--marker-offset", type=float_list_type(2), default=[0.0, 0.0],
                   help="marker centre in base_link, dx,dy (m)")
    p.add_argument("--marker-yaw-offset", type=float, default=0.0,
                   help="marker x axis yaw relative to base_link x (rad)")
    p.add_argument("--method", choices=("plane", "pnp"), default="plane")
    p.add_argument("--max-reproj", type=float, default=2.0, help="reprojection error (px) at which quality is 0")
    p.add_argument("--csv", help="CSV output (all frames)")
    p.add_argument("--tum", help="TUM output (detected frames)")
    p.add_argument("--bag", help="bag output with geometry_msgs/PoseStamped (must not exist)")
    p.add_argument("--bag-topic", default="/ground_truth/aruco_pose")
    p.add_argument("--frame-id", default="map")
    p.add_argument("--no-progress", action="store_true")
    return p


def track(tracker: MarkerTracker, frames, total: int = 0, show_progress: bool = True) -> List[FramePose]:
    return [tracker.locate(t, label, img) for t, label, img in progress(frames, total, "frames", show_progress)]


def run(args) -> int:
    if not (args.csv or args.tum or args.bag):
        raise UsageError("give at least one output: --csv, --tum or --bag")
    floor = FloorPose.load(args.floor)
    cam = CameraInfo.load(args.camera) if args.camera else CameraInfo(K=floor.K, width=floor.width,
                                                                      height=floor.height)
    spec = MarkerSpec(args.marker_id, args.dictionary, args.marker_side, args.marker_height,
                      tuple(args.marker_offset), args.marker_yaw_offset)
    tracker = MarkerTracker(cam, floor, spec, args.method, args.max_reproj)
    src = open_source(args.input, topic=args.topic, rate=args.rate, names_as_time=args.names_as_time,
                      step=args.step)
    poses = track(tracker, src.frames, src.total, not args.no_progress)
    det = [p for p in poses if p.detected]
    if not det:
        raise DetectionError(f"marker {args.marker_id} ({args.dictionary}) not found in any of "
                             f"{len(poses)} frames of {args.input}")
    with AtomicOutputs() as outs:
        if args.csv:
            write_csv(outs.path(args.csv), poses)
        if args.tum:
            write_tum(outs.path(args.tum), poses)
        if args.bag:
            bagio.write_pose_stamped(outs.path(args.bag), args.bag_topic, [p.t for p in det],
                                     [p.x for p in det], [p.y for p in det], [p.yaw for p in det],
                                     [p.z for p in det], args.frame_id)
    err = np.array([p.reproj_px for p in det])
    print(f"detected {len(det)}/{len(poses)} frames; reprojection error median {np.median(err):.3f} px, "
          f"max {err.max():.3f} px; marker area median {np.median([p.area_px for p in det]):.0f} px")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return run_main(PROG, lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
