"""calibrate_camera: chessboard intrinsics -> ROS camera_info YAML.

Views come from an image folder, a video or a bag image topic.  Each view is
checked: the whole board must be found (else it is a partial/occluded view or the
wrong --board size), it must keep clear of the image border, and the variance of
the Laplacian inside the board region must exceed --blur-threshold.  Accepted
views go to cv2.calibrateCamera; the RMS and per-view reprojection errors are
printed and the result is written in the YAML format that ROS
camera_calibration_parsers reads.
"""

import sys
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from .camera import CameraInfo
from .common import int_pair_type, make_parser, progress, run_main
from .errors import CalibrationError, UsageError
from .sources import open_source

PROG = "calibrate_camera"


@dataclass
class ViewCheck:
    label: str
    corners: Optional[np.ndarray]  # Nx2 float32, refined
    reason: str = ""               # empty when accepted
    sharpness: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.corners is not None and not self.reason


@dataclass
class Calibration:
    info: CameraInfo
    rms: float
    per_view: List[Tuple[str, float]]
    rvecs: List[np.ndarray] = field(default_factory=list)
    tvecs: List[np.ndarray] = field(default_factory=list)


def board_points(pattern: Tuple[int, int], square: float) -> np.ndarray:
    """Object points of the inner corners, row by row as findChessboardCorners orders them."""
    cols, rows = pattern
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2)
    return np.column_stack([g * square, np.zeros(len(g))]).astype(np.float32)


def to_gray(img: np.ndarray) -> np.ndarray:
    return img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)


def find_board(gray: np.ndarray, pattern: Tuple[int, int]) -> Optional[np.ndarray]:
    """Refined inner corners (Nx2 float32) of a fully visible board, else None."""
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
    found, corners = cv2.findChessboardCorners(gray, pattern, flags=flags)
    if not found:
        return None
    corners = corners.reshape(-1, 2)
    # search window: under half the smallest spacing between neighbouring corners
    grid = corners.reshape(pattern[1], pattern[0], 2)
    spacing = min(np.linalg.norm(np.diff(grid, axis=a), axis=2).min() for a in (0, 1)
                  if grid.shape[a] > 1)
    win = int(np.clip(spacing * 0.35, 2, 11))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    refined = cv2.cornerSubPix(gray, corners.reshape(-1, 1, 2).astype(np.float32), (win, win), (-1, -1), crit)
    return refined.reshape(-1, 2)


def board_sharpness(gray: np.ndarray, corners: np.ndarray) -> float:
    """Variance of the Laplacian inside the board's convex hull."""
    hull = cv2.convexHull(corners.astype(np.float32)).astype(np.int32)
    mask = np.zeros(gray.shape, np.uint8)
    cv2.fillConvexPoly(mask, hull, 255)
    lap = cv2.Laplacian(gray, cv2.CV_64F, ksize=3)
    vals = lap[mask > 0]
    return float(vals.var()) if vals.size else 0.0


def check_view(label: str, img: np.ndarray, pattern: Tuple[int, int],
               blur_threshold: float, border_px: float) -> ViewCheck:
    gray = to_gray(img)
    corners = find_board(gray, pattern)
    if corners is None:
        return ViewCheck(label, None, f"board {pattern[0]}x{pattern[1]} not found (partial view, occluded or wrong --board)")
    h, w = gray.shape
    if (corners.min(axis=0) < border_px).any() or (corners[:, 0] > w - 1 - border_px).any() \
            or (corners[:, 1] > h - 1 - border_px).any():
        return ViewCheck(label, None, f"partial view: corners within {border_px:g} px of the image border")
    sharp = board_sharpness(gray, corners)
    if sharp < blur_threshold:
        return ViewCheck(label, corners, f"blurred: Laplacian variance {sharp:.1f} < {blur_threshold:g}", sharp)
    return ViewCheck(label, corners, "", sharp)


def calibrate(views: Sequence[ViewCheck], pattern: Tuple[int, int], square: float,
              image_size: Tuple[int, int], flags: int = 0, name: str = "camera",
              alpha: float = 0.0) -> Calibration:
    """Calibrate from accepted views; image_size = (width, height)."""
    good = [v for v in views if v.ok]
    if len(good) < 3:
        raise CalibrationError(f"only {len(good)} usable views (need >= 3) out of {len(views)}")
    obj = board_points(pattern, square)
    objs = [obj] * len(good)
    imgs = [v.corners.reshape(-1, 1, 2).astype(np.float32) for v in good]
    K0 = np.eye(3)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
    rms, K, D, rvecs, tvecs = cv2.calibrateCamera(objs, imgs, image_size, K0, None, flags=flags, criteria=crit)
    if not np.isfinite(rms) or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise CalibrationError("calibration diverged (degenerate views?)")
    per_view = []
    for v, rv, tv in zip(good, rvecs, tvecs):
        proj, _ = cv2.projectPoints(obj, rv, tv, K, D)
        err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - v.corners) ** 2, axis=1))))
        per_view.append((v.label, err))
    D = D.ravel()
    newK, _ = cv2.getOptimalNewCameraMatrix(K, D, image_size, alpha)
    info = CameraInfo(K=K, D=D, width=image_size[0], height=image_size[1], name=name,
                      R=np.eye(3), P=np.column_stack([newK, np.zeros(3)]))
    return Calibration(info, float(rms), per_view, list(rvecs), list(tvecs))


def build_parser():
    p = make_parser(PROG, __doc__.split("\n\n")[0])
    p.add_argument("input", help="image folder, video file, or .bag (with --topic)")
    p.add_argument("-o", "--out", required=True, help="camera_info YAML to write")
    p.add_argument("--glob", default="*", help="file name pattern inside an image folder, e.g. 'left*.jpg'")
    p.add_argument("--topic", help="image topic (sensor_msgs/Image or CompressedImage) for a bag")
    p.add_argument("--board", type=int_pair_type, default=(9, 6), help="inner corners, COLSxROWS")
    p.add_argument("--square", type=float, default=0.025, help="square size (m)")
    p.add_argument("--blur-threshold", type=float, default=100.0,
                   help="minimum variance of the Laplacian inside the board")
    p.add_argument("--border", type=float, default=4.0, help="minimum corner distance to the image border (px)")
    p.add_argument("--step", type=int, default=1, help="use every N-th frame (videos, bags)")
    p.add_argument("--max-views", type=int, default=60, help="at most this many accepted views (evenly spread)")
    p.add_argument("--min-views", type=int, default=5, help="fail below this many accepted views")
    p.add_argument("--camera-name", default="camera")
    p.add_argument("--fix-aspect", action="store_true", help="fix fx/fy = 1 (CALIB_FIX_ASPECT_RATIO)")
    p.add_argument("--zero-tangent", action="store_true", help="assume no tangential distortion")
    p.add_argument("--fix-k3", action="store_true", help="fix k3 = 0")
    p.add_argument("--alpha", type=float, default=0.0,
                   help="free scaling for projection_matrix (0: only valid pixels, 1: all pixels)")
    p.add_argument("--no-progress", action="store_true")
    return p


def run(args) -> int:
    if args.square <= 0:
        raise UsageError("--square must be > 0")
    if args.min_views < 3:
        raise UsageError("--min-views must be >= 3")
    src = open_source(args.input, topic=args.topic, step=args.step, glob=args.glob)
    checks: List[ViewCheck] = []
    size: Optional[Tuple[int, int]] = None
    for _, label, img in progress(src.frames, src.total, "views", not args.no_progress):
        s = (img.shape[1], img.shape[0])
        if size is None:
            size = s
        if s != size:
            checks.append(ViewCheck(label, None, f"image size {s[0]}x{s[1]} differs from {size[0]}x{size[1]}"))
            continue
        checks.append(check_view(label, img, args.board, args.blur_threshold, args.border))
    good = [c for c in checks if c.ok]
    if len(good) > args.max_views:
        keep = set(np.linspace(0, len(good) - 1, args.max_views).round().astype(int))
        for k, c in enumerate(good):
            if k not in keep:
                c.reason = "not needed (--max-views)"
    for c in checks:
        if c.reason:
            print(f"reject {c.label}: {c.reason}")
    n_ok = sum(c.ok for c in checks)
    if n_ok < args.min_views:
        reasons = sorted({c.reason.split(":")[0].split(" (")[0] for c in checks if c.reason})
        raise CalibrationError(f"{n_ok} usable views of {len(checks)} in {args.input}, need "
                               f"{args.min_views} (rejections: {'; '.join(reasons) or 'none'})")
    flags = 0
    if args.fix_aspect:
        flags |= cv2.CALIB_FIX_ASPECT_RATIO
    if args.zero_tangent:
        flags |= cv2.CALIB_ZERO_TANGENT_DIST
    if args.fix_k3:
        flags |= cv2.CALIB_FIX_K3
    cal = calibrate(checks, args.board, args.square, size, flags, args.camera_name, args.alpha)
    for label, err in cal.per_view:
        sharp = next(c.sharpness for c in checks if c.label == label)
        print(f"view {label}: {err:.4f} px (sharpness {sharp:.0f})")
    K, D = cal.info.K, cal.info.D
    print(f"views used: {len(cal.per_view)} of {len(checks)}")
    print(f"RMS reprojection error: {cal.rms:.4f} px")
    print(f"fx={K[0,0]:.3f} fy={K[1,1]:.3f} cx={K[0,2]:.3f} cy={K[1,2]:.3f} "
          f"D=[{', '.join(f'{d:.5f}' for d in D)}]")
    cal.info.save(args.out, header=f"calibrate_camera: {len(cal.per_view)} views, "
                                   f"board {args.board[0]}x{args.board[1]} @ {args.square} m, "
                                   f"RMS {cal.rms:.4f} px")
    print(f"wrote {args.out}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    return run_main(PROG, lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
