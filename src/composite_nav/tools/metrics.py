"""Deviation metrics of a driven trajectory against the expected straight line.

Pure numpy; importable by the closed-loop evaluation.  A ``line`` is anything that
unpacks to ``(x0, y0, x1, y1)`` (or ``((x0, y0), (x1, y1))``): the expected
straight inspection line, driven from (x0, y0) towards (x1, y1), in map
coordinates.  Signs follow doc/CONVENTIONS.md: lateral deviation positive to the
left of the line (looking along it), heading error = robot yaw - line direction,
wrapped to (-pi, pi].
"""

import math
from typing import Dict, Sequence, Tuple, Union

import numpy as np

LineLike = Union[Sequence[float], Sequence[Sequence[float]], np.ndarray]


def as_line(line: LineLike) -> Tuple[np.ndarray, np.ndarray]:
    """(start point, unit direction) of a line; raises ValueError on a degenerate one."""
    v = np.asarray(line, dtype=float).ravel()
    if v.size != 4:
        raise ValueError(f"a line is x0,y0,x1,y1; got {v.size} numbers")
    p0, d = v[:2], v[2:] - v[:2]
    n = np.linalg.norm(d)
    if not np.isfinite(n) or n <= 0:
        raise ValueError("the line's two points coincide")
    return p0, d / n


_TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Angle(s) wrapped to (-pi, pi] (rad in, rad out).

    A scalar (Python or NumPy number, or a 0-d array) gives a Python float; an array-like
    gives a float ndarray of the same shape.  -pi maps to +pi; NaN stays NaN and +-inf
    gives NaN.  Scalars and arrays take the same arithmetic ((a + pi) mod 2 pi - pi with
    the floored modulo), so both give bit-identical results.
    """
    if isinstance(a, float) or (isinstance(a, int) and not isinstance(a, bool)):
        w = (float(a) + math.pi) % _TWO_PI - math.pi if math.isfinite(a) else math.nan
        return math.pi if w == -math.pi else float(w)
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return wrap_angle(float(arr))
    with np.errstate(invalid="ignore"):
        w = np.mod(arr + np.pi, _TWO_PI) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def line_direction(line: LineLike) -> float:
    _, d = as_line(line)
    return float(np.arctan2(d[1], d[0]))


def line_length(line: LineLike) -> float:
    v = np.asarray(line, dtype=float).ravel()
    return float(np.hypot(v[2] - v[0], v[3] - v[1]))


def lateral_deviation(xy, line: LineLike) -> np.ndarray:
    """Signed distance of each point (N x 2) from the line, positive on its left."""
    p0, d = as_line(line)
    q = np.asarray(xy, dtype=float).reshape(-1, 2) - p0
    return d[0] * q[:, 1] - d[1] * q[:, 0]


def along_line(xy, line: LineLike) -> np.ndarray:
    """Distance travelled along the line from its start (projection), per point."""
    p0, d = as_line(line)
    return (np.asarray(xy, dtype=float).reshape(-1, 2) - p0) @ d


def angular_deviation(yaw, line: LineLike) -> np.ndarray:
    """Heading error w.r.t. the line direction, wrapped (rad)."""
    return wrap_angle(np.asarray(yaw, dtype=float) - line_direction(line))


def rmse(e) -> float:
    e = np.asarray(e, dtype=float)
    return float(np.sqrt(np.mean(e ** 2))) if e.size else float("nan")


def mae(e) -> float:
    e = np.asarray(e, dtype=float)
    return float(np.mean(np.abs(e))) if e.size else float("nan")


def mdev(e) -> float:
    """Maximum absolute deviation (the paper's MDev)."""
    e = np.asarray(e, dtype=float)
    return float(np.max(np.abs(e))) if e.size else float("nan")


def on_segment(xy, line: LineLike, margin: float = 0.0) -> np.ndarray:
    """Mask of the points whose projection falls on the segment (shrunk by ``margin`` at both ends)."""
    s = along_line(xy, line)
    return (s >= margin) & (s <= line_length(line) - margin)


def table1_selection(along, line_length: float, end_zone: float, skip_start: float = 1.0) -> np.ndarray:
    """Mask of the samples that count for the Table I metrics of one aisle (line).

    ``along`` (m, any shape) is each sample's distance along the expected line from its
    start (``along_line``).  A sample counts when ``skip_start <= along <= line_length -
    end_zone``: from ``skip_start`` metres after the aisle start, where the start
    transient has died out, to the start of the aisle-end zone (the last ``end_zone``
    metres, the navigator's ``aisle_end_zone``, where every mode drives on the laser
    alone).  Both bounds are inclusive; NaN samples never count.  Returns a bool array of
    the shape of ``along`` (all False when the window is empty).  Raises ValueError when
    ``line_length``, ``end_zone`` or ``skip_start`` is negative or not finite.
    """
    for name, v in (("line_length", line_length), ("end_zone", end_zone), ("skip_start", skip_start)):
        if not math.isfinite(float(v)) or float(v) < 0:
            raise ValueError(f"table1_selection: {name} must be finite and >= 0, got {v}")
    s = np.asarray(along, dtype=float)
    with np.errstate(invalid="ignore"):
        return (s >= float(skip_start)) & (s <= float(line_length) - float(end_zone))


def line_metrics(xy, yaw, line: LineLike) -> Dict[str, float]:
    """RMSE/MAE/MDev of the lateral deviation (m) and RMSE/MAE/max of the heading error (rad)."""
    e = lateral_deviation(xy, line)
    out = {"n": int(e.size), "rmse": rmse(e), "mae": mae(e), "mdev": mdev(e), "mean": float(np.mean(e)) if e.size else float("nan")}
    if yaw is not None:
        a = angular_deviation(yaw, line)
        out.update({"ang_rmse": rmse(a), "ang_mae": mae(a), "ang_max": mdev(a)})
    return out


def associate(t_a, t_b, max_dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) matching each t_a[i] to the nearest t_b[j] within ``max_dt``.

    Both arrays must be sorted.
    """
    t_a, t_b = np.asarray(t_a, float), np.asarray(t_b, float)
    if t_a.size == 0 or t_b.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    j = np.clip(np.searchsorted(t_b, t_a), 1, len(t_b) - 1) if len(t_b) > 1 else np.zeros(len(t_a), int)
    if len(t_b) > 1:
        j = np.where(np.abs(t_b[j - 1] - t_a) <= np.abs(t_b[j] - t_a), j - 1, j)
    keep = np.abs(t_b[j] - t_a) <= max_dt
    return np.nonzero(keep)[0], j[keep]


def position_errors(xy_est, xy_ref) -> np.ndarray:
    """Euclidean distances between matched positions (N x 2 each)."""
    return np.linalg.norm(np.asarray(xy_est, float).reshape(-1, 2) - np.asarray(xy_ref, float).reshape(-1, 2), axis=1)
