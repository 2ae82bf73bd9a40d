"""Camera model, camera_info YAML and floor-pose YAML, and frame geometry.

Frames follow doc/CONVENTIONS.md.  ``R_oc, t_oc`` map a point of the floor frame
(``base_link`` for the robot camera, ``map`` for the fixed overhead camera) into the
camera optical frame: ``X_o = R_oc p + t_oc``.  The camera_link mounting is
``R = Rz(yaw) Ry(pitch) Rx(roll)`` (yaw is 0 in the conventions and is reported only
as a check), translation ``(cam_x, cam_y, cam_z)``; optical = A camera_link with
A = [[0,-1,0],[0,0,-1],[1,0,0]].

The floor homographies are computed by the C++ core (``composite_nav._core``,
``CameraModel.floor_to_image``), imported when first needed: this module, and the
simulator that uses its rotations, import without the bindings.
"""

import math
import os
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np
import yaml

from .common import write_yaml
from .errors import InputError

#: camera_link -> optical axis swap (X_o, Y_o, Z_o) = (-y, -z, x)
A_OPT = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def rot_x(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` rad about x (right-handed: y towards z)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], np.float64)


def rot_y(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` rad about y (z towards x: positive pitch tilts x down)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], np.float64)


def rot_z(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` rad about z (x towards y)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float64)


def zyx_angles(R: np.ndarray) -> Tuple[float, float, float]:
    """(yaw, pitch, roll) in rad with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` for a rotation R.

    Exact to rounding for every rotation, also at pitch = +-pi/2 (a camera looking
    straight down), where yaw is 0 and roll takes the whole turn about the vertical.
    yaw is in (-pi, pi], pitch in [-pi/2, pi/2], roll in (-pi, pi].
    """
    R = np.asarray(R, dtype=float)
    yaw = math.atan2(R[1, 0], R[0, 0]) if (R[1, 0] != 0.0 or R[0, 0] != 0.0) else 0.0
    Rp = rot_z(-yaw) @ R                          # = Ry(pitch) Rx(roll): Rp[1, 0] = 0
    pitch = math.atan2(-Rp[2, 0], Rp[0, 0])
    roll = math.atan2(-Rp[1, 2], Rp[1, 1])
    return yaw, pitch, roll


def floor_homography(K: np.ndarray, position, pitch: float, roll: float, yaw: float = 0.0,
                     plane_z: float = 0.0) -> np.ndarray:
    """H (3x3, H[2,2] = 1): ``[u v 1]^T ~ H [x y 1]^T`` for points (x, y) in metres on the
    plane z = ``plane_z`` of the floor frame, to (undistorted) pixels.

    The camera_link sits at ``position`` = (cam_x, cam_y, cam_z) in the floor frame (m),
    rotated by ``Rz(yaw) Ry(pitch) Rx(roll)`` (rad); ``K`` is the 3x3 upper-triangular
    camera matrix (a skew K[0,1] is allowed).  Computed by the C++ core,
    ``composite_nav._core.CameraModel(...).floor_to_image()``, which models a yaw-free
    mounting over z = 0: the yaw enters as a rotation of the floor coordinates, the raised
    plane as a lower camera, the skew as a pixel shear.  Raises ImportError without the
    bindings and ValueError for a K that is not upper triangular with K[0,0], K[1,1] > 0.
    """
    from composite_nav import _core

    K = np.asarray(K, dtype=float)
    if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[2, 2] == 0:
        raise ValueError(f"K must be a finite 3x3 camera matrix, got {K.tolist()}")
    K = K / K[2, 2]
    if K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"K must be upper triangular with fx, fy > 0, got {K.tolist()}")
    fx, skew, cx, fy, cy = K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2]
    px, py, pz = (float(v) for v in np.asarray(position, dtype=float).reshape(3))
    c, s = math.cos(yaw), math.sin(yaw)
    cam = _core.CameraModel()
    cam.fx, cam.fy, cam.cx, cam.cy = fx, fy, cx - skew * cy / fy, cy
    cam.cam_x, cam.cam_y, cam.cam_z = c * px + s * py, -s * px + c * py, pz - float(plane_z)
    cam.cam_pitch, cam.cam_roll = float(pitch), float(roll)
    shear = np.array([[1.0, skew / fy, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    floor_rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])   # (x, y) -> Rz(-yaw) (x, y)
    H = shear @ np.asarray(cam.floor_to_image(), dtype=float) @ floor_rot
    return H / H[2, 2]


@dataclass
class Mounting:
    """camera_link pose in the floor frame (m, rad)."""

    cam_x: float = 0.20
    cam_y: float = 0.0
    cam_z: float = 0.50
    cam_pitch: float = 0.40
    cam_roll: float = 0.0
    cam_yaw: float = 0.0

    def rotation(self) -> np.ndarray:
        return rot_z(self.cam_yaw) @ rot_y(self.cam_pitch) @ rot_x(self.cam_roll)

    def homography(self, K: np.ndarray, plane_z: float = 0.0) -> np.ndarray:
        """Floor-to-image homography of this mounting (``floor_homography``, C++ core)."""
        return floor_homography(K, (self.cam_x, self.cam_y, self.cam_z), self.cam_pitch, self.cam_roll,
                                self.cam_yaw, plane_z)

    def extrinsics(self) -> Tuple[np.ndarray, np.ndarray]:
        """(R_oc, t_oc): floor frame -> optical frame."""
        R = self.rotation()
        t = np.array([self.cam_x, self.cam_y, self.cam_z])
        R_oc = A_OPT @ R.T
        return R_oc, -R_oc @ t

    @staticmethod
    def from_extrinsics(R_oc: np.ndarray, t_oc: np.ndarray) -> "Mounting":
        R_fo = np.asarray(R_oc).T                      # optical -> floor
        pos = -R_fo @ np.asarray(t_oc).reshape(3)       # optical centre in the floor frame
        R = R_fo @ A_OPT                                # camera_link -> floor
        yaw, pitch, roll = zyx_angles(R)
        return Mounting(float(pos[0]), float(pos[1]), float(pos[2]), pitch, roll, yaw)


def homography(K: np.ndarray, R_oc: np.ndarray, t_oc: np.ndarray, plane_z: float = 0.0) -> np.ndarray:
    """H (3x3, H[2,2] = 1) mapping (x, y, 1) on the plane z = plane_z (m) to pixels.

    Paper eq. 14-15, ``H = K [r1 r2 t]`` (``t -> t + r3 * plane_z`` for a raised plane),
    for the camera pose ``X_o = R_oc p + t_oc``: the pose is turned into its mounting
    (``Mounting.from_extrinsics``, any rotation) and the homography computed by the C++
    core through ``floor_homography``.
    """
    R_oc = np.asarray(R_oc, dtype=float)
    t_oc = np.asarray(t_oc, dtype=float).reshape(3)
    m = Mounting.from_extrinsics(R_oc, t_oc)
    return m.homography(K, plane_z)


def apply_h(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Apply a homography to Nx2 points."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    q = np.column_stack([pts, np.ones(len(pts))]) @ np.asarray(H).T
    return q[:, :2] / q[:, 2:3]


@dataclass
class CameraInfo:
    """Intrinsics as in sensor_msgs/CameraInfo (plumb_bob)."""

    K: np.ndarray
    D: np.ndarray = field(default_factory=lambda: np.zeros(5))
    width: int = 640
    height: int = 480
    name: str = "camera"
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    P: Optional[np.ndarray] = None

    def projection(self) -> np.ndarray:
        if self.P is not None:
            return self.P
        return np.column_stack([self.K, np.zeros(3)])

    def to_yaml_dict(self) -> Dict:
        def mat(m: np.ndarray, rows: int, cols: int) -> Dict:
            return {"rows": rows, "cols": cols,
                    "data": [float(v) for v in np.asarray(m, dtype=float).ravel()]}

        D = np.asarray(self.D, dtype=float).ravel()
        return {
            "image_width": int(self.width),
            "image_height": int(self.height),
            "camera_name": self.name,
            "camera_matrix": mat(self.K, 3, 3),
            "distortion_model": "plumb_bob",
            "distortion_coefficients": mat(D, 1, len(D)),
            "rectification_matrix": mat(self.R, 3, 3),
            "projection_matrix": mat(self.projection(), 3, 4),
        }

    def save(self, path: "os.PathLike[str] | str", header: str = "") -> None:
        write_yaml(path, self.to_yaml_dict(), header)

    @staticmethod
    def load(path: "os.PathLike[str] | str") -> "CameraInfo":
        data = _load_yaml(path)
        try:
            K = _matrix(data["camera_matrix"], 3, 3)
            D = np.asarray(data.get("distortion_coefficients", {"data": [0.0] * 5})["data"], float)
            R = _matrix(data["rectification_matrix"], 3, 3) if "rectification_matrix" in data else np.eye(3)
            P = _matrix(data["projection_matrix"], 3, 4) if "projection_matrix" in data else None
            return CameraInfo(K, D, int(data["image_width"]), int(data["image_height"]),
                              str(data.get("camera_name", "camera")), R, P)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{path}: not a camera_info YAML ({exc.__class__.__name__}: {exc})") from None


def _load_yaml(path: "os.PathLike[str] | str") -> Dict:
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: invalid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a YAML mapping")
    return data


def _matrix(entry, rows: int, cols: int) -> np.ndarray:
    data = entry["data"] if isinstance(entry, dict) else entry
    m = np.asarray(data, dtype=float)
    if m.size != rows * cols:
        raise ValueError(f"expected {rows}x{cols} values, got {m.size}")
    return m.reshape(rows, cols)


@dataclass
class FloorPose:
    """Result of calibrate_floor: camera pose over the floor plane and its homography."""

    K: np.ndarray
    width: int
    height: int
    R_oc: np.ndarray
    t_oc: np.ndarray
    frame: str = "base_link"
    rms_px: float = float("nan")

    @property
    def H(self) -> np.ndarray:
        return homography(self.K, self.R_oc, self.t_oc)

    @property
    def mounting(self) -> Mounting:
        return Mounting.from_extrinsics(self.R_oc, self.t_oc)

    def to_yaml_dict(self) -> Dict:
        m = self.mounting
        return {
            "image_width": int(self.width),
            "image_height": int(self.height),
            "camera_matrix": {"rows": 3, "cols": 3, "data": [float(v) for v in self.K.ravel()]},
            "H_img_from_floor": [float(v) for v in self.H.ravel()],
            "cam_x": m.cam_x, "cam_y": m.cam_y, "cam_z": m.cam_z,
            "cam_pitch": m.cam_pitch, "cam_roll": m.cam_roll, "cam_yaw": m.cam_yaw,
            "floor_frame": self.frame,
            "R_optical_from_floor": [float(v) for v in np.asarray(self.R_oc).ravel()],
            "t_optical_from_floor": [float(v) for v in np.asarray(self.t_oc).ravel()],
            "pnp_rms_px": float(self.rms_px),
        }

    def save(self, path: "os.PathLike[str] | str", header: str = "") -> None:
        write_yaml(path, self.to_yaml_dict(), header)

    @staticmethod
    def load(path: "os.PathLike[str] | str") -> "FloorPose":
        data = _load_yaml(path)
        try:
            K = _matrix(data["camera_matrix"], 3, 3)
            if "R_optical_from_floor" in data:
                R_oc = _matrix(data["R_optical_from_floor"], 3, 3)
                t_oc = np.asarray(data["t_optical_from_floor"], float).reshape(3)
            else:  # only the mounting is given
                m = Mounting(*(float(data.get(k, 0.0)) for k in
                               ("cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll", "cam_yaw")))
                R_oc, t_oc = m.extrinsics()
            return FloorPose(K, int(data["image_width"]), int(data["image_height"]), R_oc, t_oc,
                             str(data.get("floor_frame", "base_link")),
                             float(data.get("pnp_rms_px", float("nan"))))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{path}: not a floor-pose YAML ({exc.__class__.__name__}: {exc})") from None
