"""ArUco across OpenCV 4.6 (old free-function API) and >= 4.7 (ArucoDetector).

Only what the tools need: a dictionary by name, marker detection with sub-pixel
corner refinement, and drawing a marker image.
"""

from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np

from .errors import UsageError

_NEW_API = hasattr(cv2, "aruco") and hasattr(cv2.aruco, "ArucoDetector")


def dictionary_names() -> List[str]:
    return sorted(n[len("DICT_"):] for n in dir(cv2.aruco) if n.startswith("DICT_"))


def get_dictionary(name: str):
    """``'4X4_50'`` or ``'DICT_4X4_50'`` -> cv2.aruco dictionary."""
    key = name.upper()
    if not key.startswith("DICT_"):
        key = "DICT_" + key
    if not hasattr(cv2.aruco, key):
        raise UsageError(f"unknown ArUco dictionary {name!r}; known: {', '.join(dictionary_names())}")
    ident = getattr(cv2.aruco, key)
    if _NEW_API:
        return cv2.aruco.getPredefinedDictionary(ident)
    return cv2.aruco.Dictionary_get(ident)


def _parameters():
    params = cv2.aruco.DetectorParameters() if _NEW_API else cv2.aruco.DetectorParameters_create()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 5
    params.cornerRefinementMaxIterations = 50
    params.cornerRefinementMinAccuracy = 0.01
    # a marker inside a dark outline (robot top edge) must not be dropped as "too close"
    params.minMarkerDistanceRate = 0.01
    return params


class MarkerDetector:
    """Detect markers of one dictionary; corners come as (N, 4, 2) float arrays."""

    def __init__(self, dictionary, refine_edges: bool = True) -> None:
        self._dict = dictionary
        self.refine_edges = refine_edges
        self._params = _parameters()
        self._det = cv2.aruco.ArucoDetector(dictionary, self._params) if _NEW_API else None

    def detect(self, image: np.ndarray) -> Dict[int, np.ndarray]:
        """Return {marker id: 4x2 corners (TL, TR, BR, BL of the printed marker)}."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if self._det is not None:
            corners, ids, _ = self._det.detectMarkers(gray)
        else:
            corners, ids, _ = cv2.aruco.detectMarkers(gray, self._dict, parameters=self._params)
        out: Dict[int, np.ndarray] = {}
        if ids is None:
            return out
        for c, i in zip(corners, ids.ravel()):
            c = np.asarray(c, dtype=np.float64).reshape(4, 2)
            if int(i) not in out or abs(cv2.contourArea(c.astype(np.float32))) > \
                    abs(cv2.contourArea(out[int(i)].astype(np.float32))):
                out[int(i)] = c
        if self.refine_edges:
            out = {i: refine_corners_by_edges(gray, c) for i, c in out.items()}
        return out


def refine_corners_by_edges(gray: np.ndarray, corners: np.ndarray, reach: float = 2.5) -> np.ndarray:
    """Refine a marker's 4 corners by fitting straight lines to its 4 outer edges.

    cornerSubPix looks for saddle points; at the L-shaped outer corners of a marker it
    is biased by ~0.25 px.  Here every side is sampled across its middle 70 %, the
    edge is located along the normal at the gradient peak (parabolic interpolation),
    a line is fitted, and adjacent lines are intersected.  Falls back to the input
    when a side is too short or the fit is poor.
    """
    c = np.asarray(corners, float).reshape(4, 2)
    img = cv2.GaussianBlur(gray.astype(np.float32), (0, 0), 0.7)
    centre = c.mean(axis=0)
    offs = np.arange(-reach, reach + 1e-9, 0.25)
    lines = []
    for k in range(4):
        a, b = c[k], c[(k + 1) % 4]
        d = b - a
        length = float(np.linalg.norm(d))
        if length < 8:
            return c
        d /= length
        n = np.array([-d[1], d[0]])
        if n.dot((a + b) / 2 - centre) < 0:
            n = -n                                   # outward normal
        ts = np.linspace(0.15, 0.85, max(int(length * 0.7), 6))
        base = a[None, :] + ts[:, None] * (b - a)[None, :]
        pts = base[:, None, :] + offs[None, :, None] * n[None, None, :]
        prof = cv2.remap(img, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32),
                         cv2.INTER_LINEAR)
        grad = np.gradient(prof, axis=1)             # dark inside -> bright outside: positive
        j = np.clip(np.argmax(grad, axis=1), 1, len(offs) - 2)
        rows = np.arange(len(ts))
        g0, g1, g2 = grad[rows, j - 1], grad[rows, j], grad[rows, j + 1]
        den = g0 - 2 * g1 + g2
        frac = np.where(np.abs(den) > 1e-9, 0.5 * (g0 - g2) / np.where(den == 0, 1, den), 0.0)
        good = (g1 > 0.25 * np.max(g1)) & (np.abs(frac) <= 1.0)
        if good.sum() < 4:
            return c
        edge = base[good] + ((offs[j] + frac * 0.25)[good])[:, None] * n[None, :]
        m = edge.mean(axis=0)
        _, _, vt = np.linalg.svd(edge - m)
        normal = vt[1]
        lines.append((normal, float(normal.dot(m))))
    out = np.empty((4, 2))
    for k in range(4):                               # corner k = side k-1 x side k
        (n1, d1), (n2, d2) = lines[k - 1], lines[k]
        A = np.vstack([n1, n2])
        if abs(np.linalg.det(A)) < 1e-6:
            return c
        out[k] = np.linalg.solve(A, [d1, d2])
    if np.max(np.linalg.norm(out - c, axis=1)) > 2.0:
        return c
    return out


def draw_marker(dictionary, marker_id: int, side_px: int, border_bits: int = 1) -> np.ndarray:
    """Marker image (uint8, black on white), ``side_px`` square, no quiet zone."""
    if hasattr(cv2.aruco, "generateImageMarker"):
        return cv2.aruco.generateImageMarker(dictionary, marker_id, side_px, borderBits=border_bits)
    return cv2.aruco.drawMarker(dictionary, marker_id, side_px, borderBits=border_bits)


def grid_board_layout(cols: int, rows: int, marker_len: float, separation: float,
                      first_id: int = 0) -> Dict[int, np.ndarray]:
    """Corners of an ArUco grid board in the board frame, {id: 4x3}.

    Our own layout (not cv2.aruco.GridBoard, whose corner convention changed in 4.7):
    origin at the board centre, x to the right and y up on the printed sheet, z out
    of the sheet (up when it lies face-up on the floor).  Marker ``first_id + r*cols + c``
    sits in column c (from the left) and row r (from the top).  Corners are in the
    detector's order TL, TR, BR, BL.
    """
    pitch = marker_len + separation
    width = cols * pitch - separation
    height = rows * pitch - separation
    out: Dict[int, np.ndarray] = {}
    for r in range(rows):
        for c in range(cols):
            x0 = c * pitch - width / 2.0
            y0 = height / 2.0 - r * pitch
            out[first_id + r * cols + c] = np.array([
                [x0, y0, 0.0], [x0 + marker_len, y0, 0.0],
                [x0 + marker_len, y0 - marker_len, 0.0], [x0, y0 - marker_len, 0.0]])
    return out


def draw_grid_board(dictionary, cols: int, rows: int, marker_len: float, separation: float,
                    px_per_m: float, first_id: int = 0, margin: float = 0.0) -> Tuple[np.ndarray, float]:
    """Printable image of :func:`grid_board_layout`; returns (image, metres per pixel).

    The image centre is the board origin; ``margin`` (m) of white is added around it.
    """
    layout = grid_board_layout(cols, rows, marker_len, separation, first_id)
    pitch = marker_len + separation
    w = cols * pitch - separation + 2 * margin
    h = rows * pitch - separation + 2 * margin
    W, H = int(round(w * px_per_m)), int(round(h * px_per_m))
    img = np.full((H, W), 255, np.uint8)
    side = int(round(marker_len * px_per_m))
    for mid, corners in layout.items():
        x0, y0 = corners[0, 0], corners[0, 1]
        u0 = int(round((x0 + w / 2.0) * px_per_m))
        v0 = int(round((h / 2.0 - y0) * px_per_m))
        img[v0:v0 + side, u0:u0 + side] = draw_marker(dictionary, mid, side)
    return img, 1.0 / px_per_m


def marker_object_points(side: float) -> np.ndarray:
    """Corners (TL, TR, BR, BL) of a marker of side ``side`` centred at the origin, 4x3."""
    h = side / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def find_marker(corners: Dict[int, np.ndarray], marker_id: Optional[int]) -> Optional[np.ndarray]:
    if marker_id is None:
        return next(iter(corners.values()), None)
    return corners.get(marker_id)
