"""Frame sources shared by the tools: image folder, video file or bag topic.

Every source yields ``(t, label, image)`` with t in seconds and image a uint8 mono
or BGR array.  Folder timestamps come from ``rate`` (t = index / rate) or from the
file names (the last number in the stem: seconds, or nanoseconds when > 1e12).
"""

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, List, Optional, Tuple

import cv2
import numpy as np

from . import bagio
from .common import quiet_cv
from .errors import InputError, UsageError

IMAGE_EXTS = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"}
VIDEO_EXTS = {".mp4", ".avi", ".mkv", ".mov", ".webm", ".m4v", ".mpg", ".mpeg"}
_NUM = re.compile(r"\d+(?:\.\d+)?")

Frame = Tuple[float, str, np.ndarray]


@dataclass
class FrameSource:
    """A sized iterator of frames (``total`` may be 0 when unknown)."""

    frames: Iterator[Frame]
    total: int
    description: str


def _natural_key(p: Path):
    return [int(s) if s.isdigit() else s for s in re.split(r"(\d+)", p.name)]


def list_images(folder: "os.PathLike[str] | str", glob: str = "*") -> List[Path]:
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"not a folder: {folder}")
    files = sorted((p for p in folder.glob(glob) if p.suffix.lower() in IMAGE_EXTS and p.is_file()),
                   key=_natural_key)
    if not files:
        raise InputError(f"no images matching {glob} ({', '.join(sorted(IMAGE_EXTS))}) in {folder}")
    return files


def read_image(path: "os.PathLike[str] | str") -> np.ndarray:
    with quiet_cv():
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None or img.size == 0:
        raise InputError(f"cannot read image {path}")
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    if img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    return img


def time_from_name(path: Path) -> float:
    nums = _NUM.findall(path.stem)
    if not nums:
        raise InputError(f"no timestamp in file name {path.name}")
    v = float(nums[-1])
    return v * 1e-9 if v > 1e12 else v


def open_source(path: "os.PathLike[str] | str", topic: Optional[str] = None,
                rate: Optional[float] = None, names_as_time: bool = False,
                step: int = 1, glob: str = "*") -> FrameSource:
    """Open a folder (files matching ``glob``), video or bag (``topic`` required for a bag);
    keep every ``step``-th frame."""
    p = Path(path)
    if step < 1:
        raise UsageError("--step must be >= 1")
    if rate is not None and rate <= 0:
        raise UsageError("--rate must be > 0")
    if p.is_dir():
        files = list_images(p, glob)[::step]
        stamps = [time_from_name(f) for f in files] if names_as_time else None
        r = rate if rate is not None else 1.0

        def gen_folder() -> Iterator[Frame]:
            for k, f in enumerate(files):
                t = stamps[k] if stamps is not None else k * step / r
                yield t, f.name, read_image(f)

        return FrameSource(gen_folder(), len(files), f"{len(files)} images in {p}")
    if not p.exists():
        raise InputError(f"no such file or folder: {p}")
    if p.suffix.lower() in IMAGE_EXTS:
        t0 = time_from_name(p) if names_as_time else 0.0
        return FrameSource(iter([(t0, p.name, read_image(p))]), 1, f"image {p}")
    if p.suffix.lower() == ".bag":
        if not topic:
            raise UsageError("a bag input needs --topic")
        n, frames = bagio.read_images(p, topic)
        if n == 0:
            raise InputError(f"topic {topic} in {p} has no messages")
        return FrameSource((f for k, f in enumerate(frames) if k % step == 0),
                           (n + step - 1) // step, f"{n} messages of {topic} in {p}")
    if p.suffix.lower() in VIDEO_EXTS:
        return _video_source(p, rate, step)
    raise InputError(f"{p}: expected an image, an image folder, a video ({', '.join(sorted(VIDEO_EXTS))}) or a .bag")


def _video_source(p: Path, rate: Optional[float], step: int) -> FrameSource:
    with quiet_cv():
        cap = cv2.VideoCapture(str(p))
    if not cap.isOpened():
        raise InputError(f"cannot open video {p}")
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    fps = rate if rate is not None else (cap.get(cv2.CAP_PROP_FPS) or 30.0)
    ok, first = cap.read()
    if not ok:
        cap.release()
        raise InputError(f"video {p} has no readable frames")

    def gen_video() -> Iterator[Frame]:
        k, img, ok_ = 0, first, True
        try:
            while ok_:
                if k % step == 0:
                    yield k / fps, f"{p.name}#{k}", img
                ok_, img = cap.read()
                k += 1
        finally:
            cap.release()

    return FrameSource(gen_video(), (n + step - 1) // step if n > 0 else 0, f"video {p}")
