"""Which visual reliability ranks the real error best? Renders simulator frames along the
first aisle of nominal / strong_light / waterlogged (with a lateral and heading wobble),
runs the C++ pipeline with the paper's edge rule and with edge pairing, and reports the
Spearman correlation between each reliability and the true lateral error, and the mean
error of frames above / below R = 0.5.

    python -m composite_nav.nav.reliability_study [--seed 2] [--step 0.3]
"""
import argparse
import math
import sys
from typing import List, Optional

import numpy as np

from composite_nav import _core
from composite_nav.nav.closed_loop import _camera, vision_params
from composite_nav.sim import Simulator, load_scenario


def spearman(a, b) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    return float(np.corrcoef(ra, rb)[0, 1])


def collect(seed: int, step: float):
    rows = []
    for scn in ("nominal", "strong_light", "waterlogged"):
        for variant in ("paper", "improved"):
            sim = Simulator(load_scenario(scn), seed=seed)
            s = sim.reset()
            leg = sim.route[0]
            pipe = _core.VisionPipeline(vision_params(variant, leg), _camera(sim))
            k = 0 if leg.line == "left" else 1
            x, y, a = s.gt_pose
            for dx in np.arange(0.0, 12.0, step):
                dy, da = 0.04 * math.sin(0.9 * dx), 0.04 * math.sin(1.7 * dx)
                r = pipe.process(sim.render_camera((x + dx, y + dy, a + da)))
                if r.valid:
                    rows.append((scn, variant, abs(r.lateral_offsets[k] - leg.lateral_offset(x + dx, y + dy)),
                                 r.reliability_paper, r.reliability_improved))
    return rows


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--step", type=float, default=0.3)
    args = ap.parse_args(argv)
    rows = collect(args.seed, args.step)
    err = np.array([r[2] for r in rows])
    print(f"{len(rows)} valid frames")
    print("| reliability | Spearman(R, lateral error) | frames R>=0.5: mean error | frames R<0.5: mean error |")
    print("|---|---|---|---|")
    for name, i in (("paper (eq. 8-10)", 3), ("improved (geometric)", 4)):
        R = np.array([r[i] for r in rows])
        hi, lo = err[R >= 0.5], err[R < 0.5]
        f = lambda e: f"{100 * e.mean():.1f} cm (n={len(e)})" if len(e) else "-"
        print(f"| {name} | {spearman(R, err):+.2f} | {f(hi)} | {f(lo)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
