"""Runs the C++ vision pipeline (through the bindings) over an aisle image sequence and
writes overlay images and a per-frame CSV of yaw, lateral offset and reliability.

The sequence is rendered by construction (composite_nav._core.render_synthetic_aisle):
the robot follows the left navigation line with a heading/lateral wobble, and a sun
patch (glare) sweeps over the middle third, so the reliability drop is visible.
"""
import argparse
import csv
import math
import os
import sys
from typing import List, Optional

import cv2
import numpy as np

from composite_nav import _core

DEG = math.pi / 180.0


def run(out_dir: str, frames: int = 60, every: int = 10, quiet: bool = False) -> List[dict]:
    os.makedirs(out_dir, exist_ok=True)
    cam = _core.CameraModel()
    params = _core.VisionParams()
    pipe = _core.VisionPipeline(params, cam)
    width = 1.2
    line_y = width / 2 - width / 3
    rows = []
    try:
        from tqdm import tqdm
        it = tqdm(range(frames), desc="vision demo", disable=quiet)
    except ImportError:  # pragma: no cover
        it = range(frames)
    for i in it:
        s = i / 10.0
        a = _core.SyntheticAisle()
        a.width = width
        a.robot_y = line_y + 0.06 * math.sin(2 * math.pi * s / 4.0)
        a.robot_yaw = 4 * DEG * math.sin(2 * math.pi * s / 3.0)
        a.glare = 1.0 if frames // 3 <= i < 2 * frames // 3 else 0.0
        a.seed = i + 1
        img = _core.render_synthetic_aisle(cam, a)
        r = pipe.process(img)
        true_lat = a.robot_y - line_y
        true_yaw_la = a.robot_yaw - math.atan2(line_y - a.robot_y, params.lookahead)
        rows.append(dict(frame=i, t=s, valid=int(r.valid), reason=r.reason, yaw=r.yaw, yaw_line=r.yaw_line,
                         lateral_offset=r.lateral_offset, reliability=r.reliability,
                         reliability_paper=r.reliability_paper, saturated_fraction=r.saturated_fraction,
                         gamma=r.gamma, true_yaw=true_yaw_la, true_yaw_line=a.robot_yaw, true_lateral=true_lat,
                         glare=a.glare, ms=r.timings.total))
        if i % every == 0:
            cv2.imwrite(os.path.join(out_dir, f"overlay_{i:04d}.png"), pipe.render_overlay(img, r))
    path = os.path.join(out_dir, "vision_frames.csv")
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(path + ".tmp", path)
    return rows


def summarize(rows: List[dict]) -> str:
    out = []
    for name, sel in (("clear", lambda r: r["glare"] == 0), ("glare", lambda r: r["glare"] > 0)):
        rs = [r for r in rows if sel(r)]
        v = [r for r in rs if r["valid"]]
        if not rs:
            continue
        ye = np.array([r["yaw"] - r["true_yaw"] for r in v]) if v else np.array([np.nan])
        le = np.array([r["lateral_offset"] - r["true_lateral"] for r in v]) if v else np.array([np.nan])
        rel = np.mean([r["reliability"] for r in rs])
        out.append(f"{name:6s}: {len(rs)} frames, valid {len(v)}/{len(rs)}, yaw RMSE "
                   f"{math.degrees(math.sqrt(np.nanmean(ye ** 2))):.2f} deg, lateral RMSE "
                   f"{100 * math.sqrt(np.nanmean(le ** 2)):.1f} cm, mean reliability {rel:.2f}")
    ms = np.median([r["ms"] for r in rows])
    out.append(f"median pipeline time {ms:.2f} ms/frame")
    return "\n".join(out)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/vision_demo")
    ap.add_argument("--frames", type=int, default=60)
    args = ap.parse_args(argv)
    rows = run(args.out, args.frames)
    print(summarize(rows))
    print(f"wrote {args.out}/vision_frames.csv and overlays")
    return 0


if __name__ == "__main__":
    sys.exit(main())
