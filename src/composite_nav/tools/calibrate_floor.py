"""calibrate_floor: camera pose over the floor and the floor homography (paper eq. 14-15).

A pattern of known size lies flat on the floor at a known pose in the floor frame
(base_link for the robot camera, map for the fixed overhead camera).  Its corners
are detected, cv2.solvePnP gives [R|t] (floor -> optical), and the homography
``H_img_from_floor = K [r1 r2 t]`` maps floor (x, y) in metres to (undistorted) pixels
as in doc/CONVENTIONS.md.  The camera_link mounting (cam_x, cam_y, cam_z,
cam_pitch, cam_roll; cam_yaw as a check) is recovered from [R|t].

Pattern frame (``--board-pose x,y,yaw`` places it in the floor frame): origin at
the pattern centre, z up.  Chessboard: x along the first (COLS) dimension.  The
detector cannot tell a chessboard from itself turned by 180 deg, so ``--flip auto``
picks the solution whose camera yaw is nearest ``--expect-yaw`` (the robot camera
looks along +x); use an ArUco grid, or --flip no/yes, when that is not enough.
ArUco grid (composite_nav.tools.aruco_compat.grid_board_layout): x to the right and
y up on the printed sheet, marker first_id + row*COLS + col, row 0 at the top.
"""

import math
import sys
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from .aruco_compat import MarkerDetector, get_dictionary, grid_board_layout
from .calibrate_camera import find_board, to_gray
from .camera import CameraInfo, FloorPose, apply_h, rot_z
from .common import AtomicOutputs, float_list_type, int_pair_type, make_parser, run_main, write_png
from .errors import CalibrationError, DetectionError, UsageError
from .metrics import wrap_angle
from .sources import open_source

PROG = "calibrate_floor"


@dataclass
class PatternSpec:
    kind: str = "chessboard"              # or "aruco"
    size: Tuple[int, int] = (9, 6)        # inner corners (chessboard) or markers (aruco), COLSxROWS
    square: float = 0.10                  # chessboard square (m)
    marker_side: float = 0.10             # aruco marker side (m)
    marker_sep: float = 0.02              # aruco gap between markers (m)
    dictionary: str = "4X4_50"
    first_id: int = 0


@dataclass
class FloorFit:
    pose: FloorPose
    image_points: np.ndarray
    floor_points: np.ndarray
    flipped: bool


def chessboard_local(spec: PatternSpec, mirror: bool, flip: bool) -> np.ndarray:
    cols, rows = spec.size
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(float)
    x = (g[:, 0] - (cols - 1) / 2.0) * spec.square
    y = ((rows - 1) / 2.0 - g[:, 1]) * spec.square * (-1.0 if mirror else 1.0)
    if flip:
        x, y = -x, -y
    return np.column_stack([x, y])


def to_floor(local_xy: np.ndarray, board_pose: Sequence[float]) -> np.ndarray:
    bx, by, byaw = board_pose
    return local_xy @ rot_z(byaw)[:2, :2].T + np.array([bx, by])


def _solve(floor_xy: np.ndarray, img: np.ndarray, K: np.ndarray, D: np.ndarray
           ) -> Optional[Tuple[np.ndarray, np.ndarray, float]]:
    """Best planar PnP solution with the camera above the floor: (R_oc, t_oc, rms px)."""
    obj = np.column_stack([floor_xy, np.zeros(len(floor_xy))]).astype(np.float64)
    img = img.reshape(-1, 1, 2).astype(np.float64)
    best = None
    n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, img, K, D, flags=cv2.SOLVEPNP_IPPE)
    for rv, tv in zip(rvecs[:n], tvecs[:n]):
        rv, tv = cv2.solvePnPRefineLM(obj, img, K, D, rv.copy(), tv.copy())
        R = cv2.Rodrigues(rv)[0]
        if (-R.T @ tv.ravel())[2] <= 0:
            continue  # camera under the floor: mirrored pattern frame
        proj, _ = cv2.projectPoints(obj, rv, tv, K, D)
        rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))
        if best is None or rms < best[2]:
            best = (R, tv.ravel(), rms)
    return best


def detect_pattern(gray: np.ndarray, spec: PatternSpec) -> Optional[Tuple[np.ndarray, List[np.ndarray]]]:
    """(image points Nx2, list of candidate local xy arrays) or None."""
    if spec.kind == "chessboard":
        corners = find_board(gray, spec.size)
        if corners is None:
            return None
        return corners.astype(float), [chessboard_local(spec, m, f) for m in (False, True) for f in (False, True)]
    layout = grid_board_layout(spec.size[0], spec.size[1], spec.marker_side, spec.marker_sep, spec.first_id)
    found = MarkerDetector(get_dictionary(spec.dictionary)).detect(gray)
    ids = [i for i in sorted(found) if i in layout]
    if len(ids) < 1:
        return None
    img = np.vstack([found[i] for i in ids])
    local = np.vstack([layout[i][:, :2] for i in ids])
    return img, [local]


def fit_floor(gray: np.ndarray, cam: CameraInfo, spec: PatternSpec, board_pose: Sequence[float],
              flip: str = "auto", expect_yaw: float = 0.0, frame: str = "base_link") -> FloorFit:
    det = detect_pattern(gray, spec)
    if det is None:
        raise DetectionError(f"{spec.kind} pattern {spec.size[0]}x{spec.size[1]} not found")
    img, candidates = det
    if spec.kind == "aruco" and len(img) < 8:
        raise DetectionError(f"only {len(img) // 4} ArUco marker(s) of the grid found, need >= 2")
    K, D = np.asarray(cam.K, float), np.asarray(cam.D, float)
    sols = []
    for k, local in enumerate(candidates):
        flipped = spec.kind == "chessboard" and k % 2 == 1
        if (flip == "no" and flipped) or (flip == "yes" and not flipped):
            continue
        floor_xy = to_floor(local, board_pose)
        s = _solve(floor_xy, img, K, D)
        if s is not None:
            sols.append((s, floor_xy, flipped))
    if not sols:
        raise CalibrationError("no pose with the camera above the floor fits the pattern")
    best_rms = min(s[0][2] for s in sols)
    fitting = [s for s in sols if s[0][2] <= 2.0 * best_rms + 0.5]
    if flip == "auto" and len(fitting) > 1:
        def yaw_gap(s):
            return abs(wrap_angle(FloorPose(K, cam.width, cam.height, s[0][0], s[0][1]).mounting.cam_yaw - expect_yaw))
        chosen = min(fitting, key=yaw_gap)
    else:
        chosen = min(fitting, key=lambda s: s[0][2])
    (R, t, rms), floor_xy, flipped = chosen
    return FloorFit(FloorPose(K, cam.width, cam.height, R, t, frame, rms), img, floor_xy, flipped)


def birds_eye(image: np.ndarray, cam: CameraInfo, H: np.ndarray, x_range: Tuple[float, float],
              y_range: Tuple[float, float], res: float) -> np.ndarray:
    """Bird's-eye view: rows go from x_max (top) to x_min, columns from y_max (left) to y_min."""
    und = cv2.undistort(image, np.asarray(cam.K, float), np.asarray(cam.D, float)) \
        if np.any(np.asarray(cam.D) != 0) else image
    W = int(math.ceil((y_range[1] - y_range[0]) / res))
    Hh = int(math.ceil((x_range[1] - x_range[0]) / res))
    if W * Hh > 4096 * 4096 or W < 2 or Hh < 2:
        raise UsageError(f"bird's-eye image would be {W}x{Hh} px: check --bev-range / --bev-res")
    # (col, row, 1) -> (x, y, 1) = (x_max - row*res, y_max - col*res, 1)
    S = np.array([[0.0, -res, x_range[1]], [-res, 0.0, y_range[1]], [0.0, 0.0, 1.0]])
    return cv2.warpPerspective(und, H @ S, (W, Hh), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)


def draw_check(bev: np.ndarray, floor_xy: np.ndarray, x_range, y_range, res: float) -> np.ndarray:
    out = bev if bev.ndim == 3 else cv2.cvtColor(bev, cv2.COLOR_GRAY2BGR)
    out = out.copy()
    for x, y in floor_xy:
        c, r = (y_range[1] - y) / res, (x_range[1] - x) / res
        cv2.circle(out, (int(round(c)), int(round(r))), 4, (0, 0, 255), 1, cv2.LINE_AA)
    return out


def build_parser():
    p = make_parser(PROG, __doc__.split("\n\n")[0])
    p.add_argument("input", help="image, image folder, video or .bag (first frame with the pattern is used)")
    p.add_argument("--camera", required=True, help="camera_info YAML (calibrate_camera)")
    p.add_argument("-o", "--out", required=True, help="floor YAML to write")
    p.add_argument("--topic", help="image topic of a bag")
    p.add_argument("--pattern", choices=("chessboard", "aruco"), default="chessboard")
    p.add_argument("--board", type=int_pair_type, default=(9, 6),
                   help="chessboard inner corners or ArUco grid markers, COLSxROWS")
    p.add_argument("--square", type=float, default=0.10, help="chessboard square (m)")
    p.add_argument("--marker-side", type=float, default=0.10, help="ArUco marker side (m)")
    p.add_argument("--marker-sep", type=float, default=0.02, help="ArUco gap between markers (m)")
    p.add_argument("--dictionary", default="4X4_50")
    p.add_argument("--first-id", type=int, default=0)
    p.add_argument("--board-pose", type=float_list_type(3), required=True,
                   help="pattern centre and yaw in the floor frame: x,y,yaw (m, m, rad)")
    p.add_argument("--flip", choices=("auto", "no", "yes"), default="auto",
                   help="chessboard 180-deg ambiguity")
    p.add_argument("--expect-yaw", type=float, default=0.0, help="camera yaw used by --flip auto (rad)")
    p.add_argument("--frame", default="base_link", help="name of the floor frame (base_link or map)")
    p.add_argument("--show-out", help="write the undistorted bird's-eye view (PNG) with the pattern corners")
    p.add_argument("--bev-range", type=float_list_type(4),
                   help="bird's-eye extent xmin,xmax,ymin,ymax (m); default: pattern +- 1 m")
    p.add_argument("--bev-res", type=float, default=0.005, help="bird's-eye resolution (m/px)")
    return p


def run(args) -> int:
    for name in ("square", "marker_side", "bev_res"):
        if getattr(args, name) <= 0:
            raise UsageError(f"--{name.replace('_', '-')} must be > 0")
    cam = CameraInfo.load(args.camera)
    spec = PatternSpec(args.pattern, args.board, args.square, args.marker_side, args.marker_sep,
                       args.dictionary, args.first_id)
    src = open_source(args.input, topic=args.topic)
    fit, image, tried = None, None, 0
    for _, label, img in src.frames:
        tried += 1
        if (img.shape[1], img.shape[0]) != (cam.width, cam.height):
            raise UsageError(f"{label} is {img.shape[1]}x{img.shape[0]}, camera_info says {cam.width}x{cam.height}")
        try:
            fit = fit_floor(to_gray(img), cam, spec, args.board_pose, args.flip, args.expect_yaw, args.frame)
            image = img
            break
        except DetectionError:
            continue
    if fit is None:
        raise DetectionError(f"{args.pattern} pattern {args.board[0]}x{args.board[1]} not found in "
                             f"{tried} frame(s) of {args.input}")
    m = fit.pose.mounting
    with AtomicOutputs() as outs:
        fit.pose.save(outs.path(args.out), header=f"calibrate_floor: {args.pattern} {args.board[0]}x{args.board[1]} "
                                                  f"at {args.board_pose} in {args.frame}, PnP RMS {fit.pose.rms_px:.3f} px")
        if args.show_out:
            if args.bev_range:
                xr, yr = tuple(args.bev_range[:2]), tuple(args.bev_range[2:])
            else:
                lo, hi = fit.floor_points.min(axis=0) - 1.0, fit.floor_points.max(axis=0) + 1.0
                xr, yr = (lo[0], hi[0]), (lo[1], hi[1])
            if xr[1] <= xr[0] or yr[1] <= yr[0]:
                raise UsageError("--bev-range needs xmin < xmax and ymin < ymax")
            bev = draw_check(birds_eye(image, cam, fit.pose.H, xr, yr, args.bev_res), fit.floor_points,
                             xr, yr, args.bev_res)
            write_png(outs.path(args.show_out), bev)
    print(f"PnP RMS reprojection error: {fit.pose.rms_px:.4f} px over {len(fit.image_points)} points"
          f"{' (flipped)' if fit.flipped else ''}")
    print(f"cam_x={m.cam_x:.4f} cam_y={m.cam_y:.4f} cam_z={m.cam_z:.4f} m  "
          f"cam_pitch={m.cam_pitch:.5f} cam_roll={m.cam_roll:.5f} cam_yaw={m.cam_yaw:.5f} rad")
    print("H_img_from_floor =", np.array2string(fit.pose.H, precision=5, suppress_small=True).replace("\n", ""))
    if abs(m.cam_yaw) > math.radians(5) and args.frame == "base_link":
        print(f"warning: camera yaw {math.degrees(m.cam_yaw):.1f} deg: check --board-pose / --flip")
    print(f"wrote {args.out}" + (f" and {args.show_out}" if args.show_out else ""))
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return run_main(PROG, lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
