"""Mode comparison over seeds: one scenario, several modes, several seeds, closed loop.

A single seed decides "fusion <= the better single sensor" only when the difference is
larger than what one run's history changes (mixed_house: one gated vision frame in the
waterlogged aisle moved that stretch's RMS by half). This runs every (mode, seed) pair,
prints each seed's RMSE per mode, which mode won, and the paired mean and median of the
difference to fusion.

    python -m composite_nav.nav.seeds mixed_house --seeds 0-7 [--modes fusion,vision_only]
        [--jobs 2] [--csv out.csv]
"""
from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
import sys
import time
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from composite_nav.nav.calibrate_sim import parse_seeds


def summarise(rmse: Dict[Tuple[str, int], float], modes: Sequence[str], seeds: Sequence[int]) -> List[str]:
    """Table lines: per seed the RMSE of each mode and the winner; then, for each other mode,
    the paired difference (other - fusion; positive = fusion better): mean, median, and in
    how many seeds fusion was at most the other. A run that did not finish counts as nan."""
    lines = ["seed " + " ".join(f"{m:>12s}" for m in modes) + "  best"]
    for s in seeds:
        vals = [rmse.get((m, s), float("nan")) for m in modes]
        finite = [(v, m) for v, m in zip(vals, modes) if np.isfinite(v)]
        best = min(finite)[1] if finite else "-"
        lines.append(f"{s:4d} " + " ".join(f"{v:12.4f}" for v in vals) + f"  {best}")
    for m in modes:
        v = np.array([rmse.get((m, s), np.nan) for s in seeds])
        lines.append(f"{m}: mean {np.nanmean(v):.4f} median {np.nanmedian(v):.4f} ({np.isfinite(v).sum()} finished)"
                     if np.isfinite(v).any() else f"{m}: no finished run")
    if "fusion" in modes:
        f = np.array([rmse.get(("fusion", s), np.nan) for s in seeds])
        for m in modes:
            if m == "fusion":
                continue
            o = np.array([rmse.get((m, s), np.nan) for s in seeds])
            ok = np.isfinite(f) & np.isfinite(o)
            if not ok.any():
                lines.append(f"{m} - fusion: no seed where both finished")
                continue
            d = o[ok] - f[ok]
            lines.append(f"{m} - fusion: mean {d.mean():+.4f} median {np.median(d):+.4f}; fusion <= {m} in "
                         f"{int((d >= 0).sum())}/{int(ok.sum())} seeds")
    return lines


def _one(job):
    from composite_nav.nav import closed_loop as cl
    scenario, mode, seed = job
    t0 = time.time()
    r = cl.run(cl.RunConfig(scenario, mode=mode, seed=seed))
    return job, (r.metrics["rmse_m"] if r.finished else float("nan")), r.metrics, r.finished, time.time() - t0


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--seeds", default="0-3")
    ap.add_argument("--modes", default="fusion,vision_only,laser_only")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--csv", default=None)
    args = ap.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    modes = [m for m in args.modes.split(",") if m]
    jobs = [(args.scenario, m, s) for s in seeds for m in modes]
    rmse: Dict[Tuple[str, int], float] = {}
    rows = []
    with mp.get_context("fork").Pool(max(1, args.jobs)) as pool:
        for (sc, m, s), val, metrics, fin, dt in pool.imap_unordered(_one, jobs):
            rmse[(m, s)] = val
            rows.append(dict(scenario=sc, mode=m, seed=s, finished=fin, **metrics))
            print(f"{sc} {m} seed {s}: rmse {metrics['rmse_m']:.4f} finished {fin} ({dt:.0f} s)", flush=True)
    for line in summarise(rmse, modes, seeds):
        print(line)
    if args.csv:
        rows.sort(key=lambda r: (r["seed"], r["mode"]))
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
