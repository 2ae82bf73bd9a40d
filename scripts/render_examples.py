#!/usr/bin/env python3
"""Save example camera frames of the simulator scenarios as PNG (and print the render time).

  .venv/bin/python scripts/render_examples.py OUT_DIR [--scenarios nominal strong_light waterlogged] [--seed 0]
For each scenario: frames at a few positions along its first leg (after 1 s of auto-exposure
settling at the first position), plus a bird's-eye floor map with the route.
"""
import argparse
import os
import sys
import time

try:
    import composite_nav._core  # noqa: F401  (catkin devel space or installed: the package with its bindings)
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--scenarios", nargs="+", default=["nominal", "strong_light", "waterlogged"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--positions", type=float, nargs="+", default=[2.0, 5.5], help="m along the first leg")
    a = ap.parse_args(argv)
    import cv2
    import numpy as np

    from composite_nav.sim import Simulator, load_scenario

    os.makedirs(a.out_dir, exist_ok=True)
    for name in a.scenarios:
        sim = Simulator(load_scenario(name), seed=a.seed)
        leg = sim.route[0]
        d = leg.direction
        times = []
        for s in a.positions:
            pose = (leg.start[0] + s * np.cos(d), leg.line_y + s * np.sin(d), d)
            for _ in range(30):  # let the auto exposure settle (1 s at 30 Hz)
                sim.render_camera(pose)
            t = time.perf_counter()
            img = sim.render_camera(pose)
            times.append(time.perf_counter() - t)
            p = os.path.join(a.out_dir, "%s_%04.1fm.png" % (name, s))
            cv2.imwrite(p, img)
            sat = float((img.max(axis=2) >= 250).mean())
            print("%s  saturated %.3f  gain %.0f" % (p, sat, sim.renderer.gain))
        r = sim.renderer
        top = r.floor_rad_img[::-1]
        top = np.clip(top / max(np.percentile(top, 99), 1e-6) * 200.0, 0, 255).astype(np.uint8)
        if r.water_fine is not None:
            wm = r.water_fine.reshape(r.floor_ny, r.floor_nx)[::-1]
            top[wm] = (0.5 * top[wm] + [100, 40, 0]).astype(np.uint8)
        res = sim.world.floor.texture_res
        for lg in sim.route:
            p0 = (int(lg.start[0] / res), int(top.shape[0] - 1 - lg.line_y / res))
            p1 = (int(lg.end[0] / res), int(top.shape[0] - 1 - lg.line_y / res))
            cv2.line(top, p0, p1, (0, 0, 255), 2)
        p = os.path.join(a.out_dir, "%s_floor.png" % name)
        cv2.imwrite(p, cv2.resize(top, (top.shape[1] // 2, top.shape[0] // 2), interpolation=cv2.INTER_AREA))
        print("%s  (floor radiance, water blue, route red)  render %.1f ms/frame" % (p, 1e3 * np.median(times)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
