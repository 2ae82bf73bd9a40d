"""Trajectory files: CSV with a header (t,x,y[,yaw][,detected]...) or TUM (t x y z qx qy qz qw), and bags."""

import csv
import math
import os
from pathlib import Path
from typing import Optional

import numpy as np

from . import bagio
from .bagio import PoseSeries
from .errors import InputError


def _yaw(qx, qy, qz, qw):
    return np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def read_tum(path: Path) -> PoseSeries:
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.replace(",", " ").split()
            if len(parts) != 8:
                raise InputError(f"{path}:{n}: a TUM line has 8 numbers (t x y z qx qy qz qw), got {len(parts)}")
            try:
                rows.append([float(v) for v in parts])
            except ValueError:
                raise InputError(f"{path}:{n}: not a number in {line!r}") from None
    if not rows:
        raise InputError(f"{path}: no poses")
    a = np.asarray(rows)
    return PoseSeries(a[:, 0], a[:, 1], a[:, 2], _yaw(a[:, 4], a[:, 5], a[:, 6], a[:, 7]))


def read_csv(path: Path) -> PoseSeries:
    with open(path, newline="") as f:
        reader = csv.DictReader(line for line in f if not line.startswith("#"))
        fields = [c.strip() for c in (reader.fieldnames or [])]
        missing = [c for c in ("t", "x", "y") if c not in fields]
        if missing:
            raise InputError(f"{path}: CSV needs columns t,x,y (missing {','.join(missing)})")
        t, x, y, yaw = [], [], [], []
        for n, row in enumerate(reader, 2):
            row = {k.strip(): v for k, v in row.items() if k is not None}
            try:
                if "detected" in row and int(float(row["detected"])) == 0:
                    continue
                vals = [float(row["t"]), float(row["x"]), float(row["y"]),
                        float(row["yaw"]) if row.get("yaw") not in (None, "") else math.nan]
            except (TypeError, ValueError):
                raise InputError(f"{path}:{n}: bad number in a row") from None
            if not all(math.isfinite(v) for v in vals[:3]):
                continue
            t.append(vals[0]); x.append(vals[1]); y.append(vals[2]); yaw.append(vals[3])
    if not t:
        raise InputError(f"{path}: no (detected) poses")
    order = np.argsort(t, kind="stable")
    return PoseSeries(*(np.asarray(v)[order] for v in (t, x, y, yaw)))


def read_trajectory(path: "os.PathLike[str] | str", topic: Optional[str] = None) -> PoseSeries:
    """A trajectory from a bag topic, a CSV with header or a TUM file."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"no such file: {p}")
    if p.suffix.lower() == ".bag":
        if not topic:
            raise InputError(f"{p}: a bag needs a topic")
        return bagio.read_poses(p, topic)
    try:
        with open(p) as f:
            first = next((ln for ln in f if ln.strip() and not ln.startswith("#")), "")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {p}: {exc}") from None
    if any(c.isalpha() for c in first.replace("e-", "").replace("e+", "")):
        return read_csv(p)
    return read_tum(p)
