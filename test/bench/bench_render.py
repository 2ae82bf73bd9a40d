#!/usr/bin/env python3
"""Renderer benchmark: the compiled kernel (sim/render_kernel.py) against the numpy
reference, measured in the same run on the same poses; also checks they agree.

    .venv/bin/python test/bench/bench_render.py [--frames 30] [--scenarios a,b]

Prints, per scenario, the median ms per frame of radiance() on both paths and of a whole
render() (exposure included) on both paths, the ratios, and the number of poses whose
radiance differs (expected 0). Not a test: timings depend on the machine's load.
"""
import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator, load_scenario  # noqa: E402
from composite_nav.sim import render_kernel  # noqa: E402


def poses(sc, n, seed=0):
    rng = np.random.default_rng(seed)
    leg = sc.route[0]
    (x0, _), (x1, _) = leg.start, leg.end
    out = []
    for k in range(n):
        f = (k + 0.5) / n
        out.append((x0 + f * (x1 - x0), leg.line_y + rng.normal(0, 0.05), 0.03 * math.sin(k)))
    return out


def median_ms(fn, items):
    ts = []
    for it in items:
        t = time.perf_counter()
        fn(it)
        ts.append(time.perf_counter() - t)
    return 1e3 * float(np.median(ts))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--scenarios", default="nominal,strong_light,waterlogged,mixed_house")
    a = ap.parse_args()
    if not render_kernel.available():
        sys.exit("numba is not installed: nothing to compare (scripts/setup.sh installs python3-numba)")
    print("| scenario | radiance kernel ms | radiance numpy ms | ratio | render kernel ms | render numpy ms | ratio | poses differing |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.scenarios.split(","):
        sc = load_scenario(name)
        rk = Simulator(sc, seed=0).renderer
        rn = Simulator(sc, seed=0).renderer
        rk.use_kernel, rn.use_kernel = True, False
        ps = poses(sc, a.frames)
        rk.render(ps[0])  # compile / load the cache outside the timing
        rn.render(ps[0])
        diff = sum(not np.array_equal(rk.radiance(p), rk.radiance_numpy(p)) for p in ps)
        k_rad = median_ms(rk.radiance, ps)
        n_rad = median_ms(rk.radiance_numpy, ps)
        k_ren = median_ms(rk.render, ps)
        n_ren = median_ms(rn.render, ps)
        print("| %s | %.1f | %.1f | %.2fx | %.1f | %.1f | %.2fx | %d |" % (
            name, k_rad, n_rad, n_rad / k_rad, k_ren, n_ren, n_ren / k_ren, diff))


if __name__ == "__main__":
    main()
