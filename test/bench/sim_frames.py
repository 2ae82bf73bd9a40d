#!/usr/bin/env python3
"""Writes simulator camera frames for bench_vision: for each scenario, the robot drives the
first aisle leg of its route along the navigation line with a slow heading and lateral
wobble, one frame per camera period at 0.3 m/s. Per scenario a folder holds
frame_NNNN.png, truth.csv (frame, lateral_m, yaw_line_rad: the vision's sign conventions,
doc/CONVENTIONS.md) and meta.txt (the camera model and the leg's vision parameters, one
"key value" a line), which bench_vision reads.

    python test/bench/sim_frames.py OUT_DIR [--frames 150] [--scenarios strong_light,waterlogged] [--seed 0]
"""
import argparse
import math
import os
import sys

import cv2

from composite_nav.sim.scenario import load_scenario
from composite_nav.sim.simulator import Simulator


def write_scenario(name: str, out: str, frames: int, seed: int) -> None:
    sc = load_scenario(name)
    sim = Simulator(sc, seed=seed)
    leg = sim.route[0]
    (sx, sy), (ex, ey) = leg.start, leg.end
    heading = math.atan2(ey - sy, ex - sx)
    length = math.hypot(ex - sx, ey - sy)
    step = 0.3 / sc.camera.rate
    os.makedirs(out, exist_ok=True)
    cam = sim.camera
    with open(os.path.join(out, "meta.txt"), "w") as f:
        for k in ("fx", "fy", "cx", "cy", "width", "height", "cam_x", "cam_y", "cam_z", "cam_pitch", "cam_roll"):
            f.write(f"{k} {getattr(cam, k)}\n")
        f.write(f"expected_width {leg.aisle_width}\n")
        f.write(f"nav_line {0 if leg.line == 'left' else 1}\n")
    # The leg's line: its start/end y is the navigation line (RouteLeg.points).
    nx, ny = -math.sin(heading), math.cos(heading)  # left normal of the driving direction
    with open(os.path.join(out, "truth.csv"), "w") as f:
        f.write("frame,lateral_m,yaw_line_rad\n")
        for i in range(frames):
            s = min(length - 0.5, 0.5 + i * step)
            lat = 0.05 * math.sin(2 * math.pi * s / 2.5)
            yaw = math.radians(3.0) * math.sin(2 * math.pi * s / 1.7)
            x = sx + s * math.cos(heading) + lat * nx
            y = leg.line_y + s * math.sin(heading) + lat * ny
            img = sim.render_camera((x, y, heading + yaw), 1.0 / sc.camera.rate)
            cv2.imwrite(os.path.join(out, f"frame_{i:04d}.png"), img)
            f.write(f"{i},{lat:.6f},{yaw:.6f}\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--scenarios", default="strong_light,waterlogged")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    for name in a.scenarios.split(","):
        write_scenario(name, os.path.join(a.out, name), a.frames, a.seed)
        print(f"wrote {a.frames} frames of {name} to {os.path.join(a.out, name)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
