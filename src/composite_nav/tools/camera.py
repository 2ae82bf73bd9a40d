"""Camera model, camera_info YAML and floor-pose YAML, and frame geometry.

Frames follow doc/CONVENTIONS.md.  ``R_oc, t_oc`` map a point of the floor frame
(``base_link`` for the robot camera, ``map`` for the fixed overhead camera) into the
camera optical frame: ``X_o = R_oc p + t_oc``.  The camera_link mounting is
``R = Rz(yaw) Ry(pitch) Rx(roll)`` (yaw is 0 in the conventions and is reported only
as a check), translation ``(cam_x, cam_y, cam_z)``; optical = A camera_link with
A = [[0,-1,0],[0,0,-1],[1,0,0]].
"""

import os
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np
import yaml

from .common import write_yaml
from .errors import InputError
from .metrics import wrap_angle

#: camera_link -> optical axis swap (X_o, Y_o, Z_o) = (-y, -z, x)
A_OPT = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=float)


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def wrap(a):
    """Wrap angle(s) to (-pi, pi]; a float for a scalar input."""
    w = wrap_angle(a)
    return float(w) if np.ndim(w) == 0 else w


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
        pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        return Mounting(float(pos[0]), float(pos[1]), float(pos[2]), pitch, roll, yaw)


def homography(K: np.ndarray, R_oc: np.ndarray, t_oc: np.ndarray, plane_z: float = 0.0) -> np.ndarray:
    """H (3x3, H[2,2] = 1) mapping (x, y, 1) on the plane z = plane_z to pixels.

    Paper eq. 14-15, ``H = K [r1 r2 t]``, generalised to a raised plane:
    ``t -> t + r3 * plane_z``.
    """
    R_oc = np.asarray(R_oc, dtype=float)
    t = np.asarray(t_oc, dtype=float).reshape(3) + R_oc[:, 2] * plane_z
    H = np.asarray(K, dtype=float) @ np.column_stack([R_oc[:, 0], R_oc[:, 1], t])
    return H / H[2, 2]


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
