"""Render what a fixed overhead camera sees: floor, robot top and an ArUco marker.

Test fixture for ``composite_nav.tools.track_aruco`` / ``calibrate_floor`` /
``calibrate_camera``.  A scene is a list of planar textured layers (floor texture,
robot top, marker, a calibration pattern), each warped into an ideal pinhole
camera (no distortion) by its exact plane homography and painted back to front.
Rendering is supersampled (``ss``) and box-filtered down, so edges are
anti-aliased and corner positions are unbiased.

Frames: the world is ``map`` (z up); a texture's own frame has its origin at the
texture centre, x to the right and y up on the texture image, z out of it.
"""

from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from composite_nav.tools.aruco_compat import draw_marker, get_dictionary
from composite_nav.tools.camera import CameraInfo, FloorPose, rot_z


def pose_matrix(R: np.ndarray, t: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def floor_pose(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """World-from-layer transform of a horizontal layer (face up) at height z."""
    return pose_matrix(rot_z(yaw), (x, y, z))


@dataclass
class Layer:
    """A planar texture: ``m_per_px`` metres per texture pixel, placed by ``T_world_layer``."""

    texture: np.ndarray
    m_per_px: float
    T_world_layer: np.ndarray


@dataclass
class PinholeView:
    """Ideal pinhole camera: K, image size and world -> optical extrinsics."""

    K: np.ndarray
    width: int
    height: int
    R_oc: np.ndarray = field(default_factory=lambda: np.eye(3))
    t_oc: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def camera_info(self, name: str = "overhead") -> CameraInfo:
        return CameraInfo(K=self.K.copy(), D=np.zeros(5), width=self.width, height=self.height, name=name)

    def floor_pose(self) -> FloorPose:
        return FloorPose(self.K.copy(), self.width, self.height, self.R_oc.copy(), self.t_oc.copy(), "map", 0.0)

    def project(self, pts_world: np.ndarray) -> np.ndarray:
        pc = np.asarray(pts_world, float).reshape(-1, 3) @ self.R_oc.T + self.t_oc
        uv = pc @ self.K.T
        return uv[:, :2] / uv[:, 2:3]


def look_at(eye: Sequence[float], target: Sequence[float], up_hint: Sequence[float] = (1, 0, 0)
            ) -> Tuple[np.ndarray, np.ndarray]:
    """(R_oc, t_oc) of a camera at ``eye`` looking at ``target``; ``up_hint`` (world
    direction) appears towards the top of the image."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up_hint))
    z = target - eye
    z /= np.linalg.norm(z)
    y = -(up - up.dot(z) * z)
    if np.linalg.norm(y) < 1e-9:
        raise ValueError("up_hint is parallel to the viewing direction")
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R_oc = np.vstack([x, y, z])
    return R_oc, -R_oc @ eye


def default_overhead(width: int = 1280, height: int = 960, f: float = 1100.0,
                     eye: Sequence[float] = (3.0, 2.0, 5.0),
                     target: Sequence[float] = (3.4, 2.25, 0.0)) -> PinholeView:
    """A 1280x960 camera 5 m above the floor, looking down with a ~5 deg tilt."""
    K = np.array([[f, 0, (width - 1) / 2.0], [0, f, (height - 1) / 2.0], [0, 0, 1]])
    R_oc, t_oc = look_at(eye, target)
    return PinholeView(K, width, height, R_oc, t_oc)


def _tex_to_layer(tex: np.ndarray, m_per_px: float) -> np.ndarray:
    """Texture pixel (u, v, 1) -> layer (x, y, 1), pixel centres at integer u, v."""
    h, w = tex.shape[:2]
    return np.array([[m_per_px, 0, (0.5 - w / 2.0) * m_per_px],
                     [0, -m_per_px, (h / 2.0 - 0.5) * m_per_px],
                     [0, 0, 1.0]])


def layer_homography(view: PinholeView, layer: Layer) -> np.ndarray:
    """Image-from-layer-plane homography (layer coordinates in metres)."""
    R = view.R_oc @ layer.T_world_layer[:3, :3]
    t = view.R_oc @ layer.T_world_layer[:3, 3] + view.t_oc
    return view.K @ np.column_stack([R[:, 0], R[:, 1], t])


def _paint(canvas: np.ndarray, view: PinholeView, layers: Sequence[Layer], S: np.ndarray) -> np.ndarray:
    """Paint layers onto a float32 canvas; S maps image pixels to canvas pixels."""
    Hc, Wc = canvas.shape[:2]
    for layer in layers:
        tex = layer.texture if layer.texture.ndim == 3 else cv2.cvtColor(layer.texture, cv2.COLOR_GRAY2BGR)
        M = S @ layer_homography(view, layer) @ _tex_to_layer(tex, layer.m_per_px)
        h, w = tex.shape[:2]
        corners = np.array([[0, 0, 1], [w - 1, 0, 1], [w - 1, h - 1, 1], [0, h - 1, 1]], float) @ M.T
        if (corners[:, 2] <= 0).all():
            continue                                    # entirely behind the camera
        warped = cv2.warpPerspective(tex.astype(np.float32), M, (Wc, Hc), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        mask = cv2.warpPerspective(np.ones((h, w), np.float32), M, (Wc, Hc), flags=cv2.INTER_LINEAR,
                                   borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        if (corners[:, 2] <= 0).any():
            # the plane crosses the horizon: keep only pixels whose ray meets it in front
            # (third row of M^-1 p is 1/depth there)
            a, b, c = np.linalg.inv(M)[2]
            yy, xx = np.mgrid[0:Hc, 0:Wc].astype(np.float32)
            mask = mask * ((a * xx + b * yy + c) > 0)
        mask = mask[:, :, None]
        canvas = canvas * (1.0 - mask) + warped * mask
    return canvas.astype(np.float32)


def _supersample(ss: int, u0: int = 0, v0: int = 0) -> np.ndarray:
    """Image pixel -> supersampled canvas pixel, canvas origin at image pixel (u0, v0)."""
    return np.array([[ss, 0, 0.5 * ss - 0.5 - u0 * ss], [0, ss, 0.5 * ss - 0.5 - v0 * ss], [0, 0, 1.0]])


def render(view: PinholeView, layers: Sequence[Layer], ss: int = 3, background: int = 90,
           noise_sigma: float = 0.0, rng: Optional[np.random.Generator] = None) -> np.ndarray:
    """Paint the layers (first = farthest back) into a BGR uint8 image."""
    canvas = np.full((view.height * ss, view.width * ss, 3), background, np.float32)
    canvas = _paint(canvas, view, layers, _supersample(ss))
    img = cv2.resize(canvas, (view.width, view.height), interpolation=cv2.INTER_AREA)
    return _finish(img, noise_sigma, rng)


def _finish(img: np.ndarray, noise_sigma: float, rng: Optional[np.random.Generator]) -> np.ndarray:
    if noise_sigma > 0:
        rng = rng or np.random.default_rng(0)
        img = img + rng.normal(0.0, noise_sigma, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def layer_bbox(view: PinholeView, layers: Sequence[Layer], margin: int = 3) -> Tuple[int, int, int, int]:
    """Image bounding box (u0, v0, u1, v1), clamped, of the layers' outlines."""
    pts = []
    for layer in layers:
        h, w = layer.texture.shape[:2]
        M = layer_homography(view, layer) @ _tex_to_layer(layer.texture, layer.m_per_px)
        c = np.array([[-0.5, -0.5, 1], [w - 0.5, -0.5, 1], [w - 0.5, h - 0.5, 1], [-0.5, h - 0.5, 1]]) @ M.T
        pts.append(c[:, :2] / c[:, 2:3])
    p = np.vstack(pts)
    u0, v0 = np.floor(p.min(axis=0)).astype(int) - margin
    u1, v1 = np.ceil(p.max(axis=0)).astype(int) + margin
    return max(u0, 0), max(v0, 0), min(u1, view.width), min(v1, view.height)


def floor_texture(size_m: Tuple[float, float] = (12.0, 10.0), m_per_px: float = 0.01,
                  seed: int = 0) -> np.ndarray:
    """Concrete-like grey floor with tile joints and stains, BGR uint8."""
    rng = np.random.default_rng(seed)
    w, h = int(round(size_m[0] / m_per_px)), int(round(size_m[1] / m_per_px))
    base = rng.normal(0, 1, (h // 8 + 1, w // 8 + 1)).astype(np.float32)
    base = cv2.resize(cv2.GaussianBlur(base, (0, 0), 2), (w, h), interpolation=cv2.INTER_CUBIC)
    fine = rng.normal(0, 6, (h, w)).astype(np.float32)
    tex = 150 + 18 * base + fine
    joint = int(round(1.0 / m_per_px))
    tex[::joint, :] -= 40
    tex[:, ::joint] -= 40
    tex = np.clip(tex, 0, 255).astype(np.uint8)
    return cv2.cvtColor(tex, cv2.COLOR_GRAY2BGR)


def chessboard_texture(cols: int, rows: int, square_px: int, margin_px: int = 0) -> np.ndarray:
    """White-margined chessboard with ``cols`` x ``rows`` inner corners, gray uint8."""
    nx, ny = cols + 1, rows + 1
    yy, xx = np.mgrid[0:ny * square_px, 0:nx * square_px]
    board = (((xx // square_px) + (yy // square_px)) % 2 == 0).astype(np.uint8)
    img = np.where(board, 0, 255).astype(np.uint8)
    return cv2.copyMakeBorder(img, margin_px, margin_px, margin_px, margin_px, cv2.BORDER_CONSTANT, value=255)


@dataclass
class RobotTop:
    """What the overhead camera sees of the robot: its top plate and the marker on it."""

    marker_id: int = 7
    dictionary: str = "4X4_50"
    marker_side: float = 0.20          # black square side (m)
    marker_height: float = 0.30        # marker plane above the floor (m)
    marker_offset: Tuple[float, float] = (0.0, 0.0)  # marker centre in base_link (m)
    body_size: Tuple[float, float] = (0.51, 0.43)     # Jackal footprint, length x width (m)
    quiet_zone: float = 0.02           # white paper around the marker (m)
    px_per_m: float = 2000.0           # texture resolution

    def layers(self, x: float, y: float, yaw: float) -> List[Layer]:
        body = np.full((int(self.body_size[1] * 500), int(self.body_size[0] * 500), 3), (40, 200, 230), np.uint8)
        cv2.rectangle(body, (0, 0), (body.shape[1] - 1, body.shape[0] - 1), (20, 20, 20), 6)
        T_body = floor_pose(x, y, yaw, self.marker_height - 0.002)
        side_px = int(round(self.marker_side * self.px_per_m))
        marker = draw_marker(get_dictionary(self.dictionary), self.marker_id, side_px)
        q = int(round(self.quiet_zone * self.px_per_m))
        marker = cv2.copyMakeBorder(marker, q, q, q, q, cv2.BORDER_CONSTANT, value=255)
        ox, oy = self.marker_offset
        mx = x + ox * np.cos(yaw) - oy * np.sin(yaw)
        my = y + ox * np.sin(yaw) + oy * np.cos(yaw)
        # the marker's printed "right" (TL -> TR) points along base_link +x
        return [Layer(body, 1.0 / 500, T_body),
                Layer(marker, self.marker_side / side_px, floor_pose(mx, my, yaw, self.marker_height))]


class OverheadScene:
    """Fixed overhead camera over a textured floor with the robot at a given pose.

    The floor is rendered once (supersampled) and reused; each frame repaints only
    the robot's bounding box.
    """

    def __init__(self, view: Optional[PinholeView] = None, robot: Optional[RobotTop] = None,
                 floor_origin: Tuple[float, float] = (3.0, 2.0), seed: int = 0, ss: int = 3,
                 noise_sigma: float = 1.5) -> None:
        self.view = view or default_overhead()
        self.robot = robot or RobotTop()
        self.ss = ss
        self.noise_sigma = noise_sigma
        self._floor = Layer(floor_texture(seed=seed), 0.01, floor_pose(*floor_origin, 0.0))
        self._rng = np.random.default_rng(seed + 1)
        self._base_ss: Optional[np.ndarray] = None
        self._base: Optional[np.ndarray] = None
        self._base_extra: Tuple[Layer, ...] = ()

    def _background(self, extra: Sequence[Layer]) -> Tuple[np.ndarray, np.ndarray]:
        if self._base is None or tuple(extra) != self._base_extra:
            v = self.view
            canvas = np.full((v.height * self.ss, v.width * self.ss, 3), 90, np.float32)
            canvas = _paint(canvas, v, [self._floor, *extra], _supersample(self.ss))
            self._base_ss = canvas.astype(np.float16)
            self._base = cv2.resize(canvas, (v.width, v.height), interpolation=cv2.INTER_AREA)
            self._base_extra = tuple(extra)
        return self._base_ss, self._base

    def render(self, x: float, y: float, yaw: float, extra: Sequence[Layer] = ()) -> np.ndarray:
        base_ss, base = self._background(extra)
        robot = self.robot.layers(x, y, yaw)
        u0, v0, u1, v1 = layer_bbox(self.view, robot)
        img = base.copy()
        if u1 > u0 and v1 > v0:
            ss = self.ss
            roi = base_ss[v0 * ss:v1 * ss, u0 * ss:u1 * ss].astype(np.float32)
            roi = _paint(roi, self.view, robot, _supersample(ss, u0, v0))
            img[v0:v1, u0:u1] = cv2.resize(roi, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA)
        return _finish(img, self.noise_sigma, self._rng)

    def render_floor(self, extra: Sequence[Layer] = ()) -> np.ndarray:
        """The empty floor with extra layers (e.g. a calibration pattern)."""
        return _finish(self._background(extra)[1].copy(), self.noise_sigma, self._rng)
