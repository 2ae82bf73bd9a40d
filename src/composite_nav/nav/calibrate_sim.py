"""Calibration sweep of one simulator disturbance against a paper single-sensor row.

Runs the deterministic closed loop (`closed_loop.run`) for every setting x seed, each run
in a fresh worker process (so no state leaks between runs), and prints per setting the
median and spread of the lateral RMSE over the seeds next to the target. One seed is not
enough: the particle filter's response to water differs a lot from seed to seed.

    python -m composite_nav.nav.calibrate_sim waterlogged laser_only \\
        --param water.phantom_prob --values 0.45,0.6,0.75 --seeds 0-3 [--variant paper]
        [--set water.phantom_extra_mean=0.4] [--csv out.csv] [--jobs 2]

The target defaults to the paper's row for (scenario, mode) when it has one.
"""
from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
import sys
import time
from typing import Dict, List, Tuple

import numpy as np

from composite_nav.tools.paper import paper_row


def parse_seeds(text: str) -> List[int]:
    """'0-3' -> [0, 1, 2, 3]; '0,2,5' -> [0, 2, 5]."""
    out: List[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    if not out:
        raise ValueError("no seeds in %r" % text)
    return out


def parse_sets(items: List[str]) -> Dict[str, float]:
    out = {}
    for it in items:
        k, _, v = it.partition("=")
        if not _ or not k:
            raise ValueError("--set wants key=value, got %r" % it)
        out[k.strip()] = float(v)
    return out


def _one(job):
    from composite_nav.nav import closed_loop as cl
    scenario, mode, variant, seed, overrides, length = job
    t0 = time.time()
    r = cl.run(cl.RunConfig(scenario, mode, variant=variant, seed=seed, length=length, sim_overrides=overrides))
    m = dict(r.metrics)
    m["finished"] = r.finished
    return job, m, time.time() - t0


def summarize(values: List[float]) -> Tuple[float, float, float]:
    """(median, min, max) of the finite values; nan if none."""
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    return float(np.median(v)), float(v.min()), float(v.max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("mode", choices=["fusion", "vision_only", "laser_only"])
    ap.add_argument("--param", required=True, help="dotted simulator key, e.g. water.phantom_prob")
    ap.add_argument("--values", required=True, help="comma-separated values of --param")
    ap.add_argument("--seeds", default="0-3")
    ap.add_argument("--variant", default="paper", choices=["paper", "improved"])
    ap.add_argument("--set", action="append", default=[], help="extra fixed override key=value (repeatable)")
    ap.add_argument("--length", type=float, default=None, help="m of the first leg (default: whole aisle)")
    ap.add_argument("--target", type=float, default=None, help="target RMSE (m); default: the paper's row")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--csv", default="")
    a = ap.parse_args(argv)
    values = [float(v) for v in a.values.split(",") if v.strip()]
    seeds = parse_seeds(a.seeds)
    fixed = parse_sets(a.set)
    target = a.target if a.target is not None else (paper_row(a.scenario, a.mode) or (float("nan"),))[0]
    jobs = [(a.scenario, a.mode, a.variant, s, dict(fixed, **{a.param: v}), a.length) for v in values for s in seeds]
    ctx = mp.get_context("fork")  # the parent never loads _core, so each child starts clean
    rows = []
    with ctx.Pool(max(1, a.jobs), maxtasksperchild=1) as pool:
        for job, m, dt in pool.imap(_one, jobs):
            rows.append((job, m))
            print("  %s=%g seed %d: rmse %.4f mae %.4f mdev %.4f finished %s (%.0f s)" % (
                a.param, job[4][a.param], job[3], m["rmse_m"], m["mae_m"], m["mdev_m"], m["finished"], dt),
                file=sys.stderr, flush=True)
    print("| %s | seeds | RMSE median m | min | max | finished | target %.4f |" % (a.param, target))
    print("|---|---|---|---|---|---|---|")
    for v in values:
        ms = [m for job, m in rows if job[4][a.param] == v]
        med, lo, hi = summarize([m["rmse_m"] for m in ms])
        fin = sum(bool(m["finished"]) for m in ms)
        print("| %g | %d | %.4f | %.4f | %.4f | %d/%d | %+.0f %% |" % (
            v, len(ms), med, lo, hi, fin, len(ms), 100.0 * (med / target - 1.0) if np.isfinite(target) else float("nan")))
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["scenario", "mode", "variant", "param", "value", "seed", "rmse_m", "mae_m", "mdev_m",
                        "ang_rmse_rad", "finished"])
            for job, m in rows:
                w.writerow([a.scenario, a.mode, a.variant, a.param, job[4][a.param], job[3], m["rmse_m"], m["mae_m"],
                            m["mdev_m"], m["ang_rmse_rad"], int(bool(m["finished"]))])
    return 0


if __name__ == "__main__":
    sys.exit(main())
