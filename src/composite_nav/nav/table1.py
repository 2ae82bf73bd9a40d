"""Reproduces the paper's Table I in closed loop: strong_light and waterlogged, each in
fusion / vision_only / laser_only, both with the package defaults (the "improved" variant)
and with the paper's own pipeline (edge rule, eq. 7 vision yaw, eq. 8-12 reliabilities,
plain eq. 13), side by side with the paper's figures; then checks the issue's targets. Writes
results/table1.csv (scenario,mode,rmse_m,mae_m,mdev_m,ang_rmse_rad), results/table1.md
and paper-style plots (trajectory vs the expected line; distance and angular deviation
along the aisle, the modes overlaid).

    python -m composite_nav.nav.table1 [--out results] [--jobs 2] [--seed 0]
"""
from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
import os
import sys
import time
from typing import Dict, List, Optional, Tuple

import numpy as np

from composite_nav.tools.paper import PAPER_TABLE_I
MODES = ("fusion", "vision_only", "laser_only")
# The paper's scenarios and the scenario files that stage them. `--waterlogged
# waterlogged_wide` drives the waterlogged row in a 2.2 m aisle with the wet-floor yaw slip
# calibrated on the paper's laser-only row (doc/CALIBRATION.md); not the default, because
# that slip moves the robot in every mode and the fused run no longer finishes there.
SCENARIO_FILES = {"strong_light": "strong_light", "waterlogged": "waterlogged"}
RUNS: List[Tuple[str, str, str]] = [(s, m, v) for v in ("improved", "paper") for s in ("strong_light", "waterlogged")
                                    for m in MODES]


def _one(job):
    from composite_nav.nav import closed_loop as cl
    scenario, mode, variant, seed, length = job
    t0 = time.time()
    r = cl.run(cl.RunConfig(SCENARIO_FILES.get(scenario, scenario), mode, variant=variant, seed=seed, length=length))
    return job, r, time.time() - t0


def label(mode: str, variant: str) -> str:
    return mode if variant == "improved" else f"{mode} (paper variant)"


def format_table(rows: List[Dict]) -> str:
    out = ["| scenario | mode | RMSE m | MAE m | MDev m | ang RMSE rad | paper RMSE | paper MAE | paper MDev |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = PAPER_TABLE_I.get((r["scenario"], r["mode"]))
        ps = [f"{v:.4f}" for v in p] if p else ["", "", ""]
        out.append(f"| {r['scenario']} | {label(r['mode'], r['variant'])} | {r['rmse_m']:.4f} | {r['mae_m']:.4f} | "
                   f"{r['mdev_m']:.4f} | {r['ang_rmse_rad']:.4f} | " + " | ".join(ps) + " |")
    return "\n".join(out)


def check_targets(rows: List[Dict]) -> List[str]:
    """The issue's targets for the package defaults: fused RMSE at most the paper's fused
    figure, and at most the better single sensor, per scenario. One line each."""
    out = []
    by = {(r["scenario"], r["mode"]): r for r in rows if r["variant"] == "improved"}
    for sc in sorted({k[0] for k in by}):
        f = by.get((sc, "fusion"))
        if f is None:
            continue
        fr = f["rmse_m"] if f["finished"] else float("nan")
        singles = [by[(sc, m)]["rmse_m"] for m in ("vision_only", "laser_only")
                   if (sc, m) in by and by[(sc, m)]["finished"] and np.isfinite(by[(sc, m)]["rmse_m"])]
        if (sc, "fusion") in PAPER_TABLE_I:
            ref = PAPER_TABLE_I[(sc, "fusion")][0]
            out.append(f"target {sc}: fused RMSE {fr:.4f} <= paper fused {ref:.4f}: "
                       f"{'met' if fr <= ref else 'NOT met'}")
        if singles:
            best = min(singles)
            out.append(f"target {sc}: fused RMSE {fr:.4f} <= better single sensor {best:.4f}: "
                       f"{'met' if fr <= best else 'NOT met'}")
    return out


def plot(results, out_dir: str) -> List[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for scenario in sorted({j[0] for j, _ in results}):
        runs = [(j, r) for j, r in results if j[0] == scenario]
        fig, ax = plt.subplots(3, 1, figsize=(9, 9))
        line = runs[0][1].line
        ax[0].plot(line[:, 0], line[:, 1], "k--", lw=1.5, label="expected line")
        for j, r in runs:
            ax[0].plot(r.gt[:, 0], r.gt[:, 1], lw=1.2, label=label(j[1], j[2]))
            ok = np.isfinite(r.along)
            ax[1].plot(r.along[ok], 100 * r.lateral[ok], lw=1.0, label=label(j[1], j[2]))
            ax[2].plot(r.along[ok], r.angular[ok], lw=1.0, label=label(j[1], j[2]))
        ax[0].set_title(f"{scenario}: trajectory (ground truth) vs expected navigation line")
        ax[0].set_xlabel("x (m)")
        ax[0].set_ylabel("y (m)")
        ax[0].legend(fontsize=7)
        ax[1].set_ylabel("distance deviation (cm)")
        ax[2].set_ylabel("angular deviation (rad)")
        ax[2].set_xlabel("distance along the aisle (m)")
        for a in ax[1:]:
            a.axhline(0, color="k", lw=0.5)
            a.grid(alpha=0.3)
        fig.tight_layout()
        p = os.path.join(out_dir, f"table1_{scenario}.png")
        fig.savefig(p + ".tmp.png", dpi=100)
        os.replace(p + ".tmp.png", p)
        plt.close(fig)
        paths.append(p)
    return paths


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--length", type=float, default=None, help="truncate the aisle (m), for quick checks")
    ap.add_argument("--scenarios", default=None, help="comma list: run these scenarios in the three modes instead")
    ap.add_argument("--waterlogged", default="waterlogged",
                    help="scenario staging the waterlogged row (waterlogged_wide: 2.2 m aisle, calibrated yaw slip)")
    args = ap.parse_args(argv)
    SCENARIO_FILES["waterlogged"] = args.waterlogged
    os.makedirs(args.out, exist_ok=True)
    runs = RUNS
    if args.scenarios:
        runs = [(s, m, "improved") for s in args.scenarios.split(",") for m in MODES]
    jobs = [(s, m, v, args.seed, args.length) for s, m, v in runs]
    from tqdm import tqdm
    results = []
    t0 = time.time()
    ctx = mp.get_context("fork")
    with ctx.Pool(max(1, args.jobs)) as pool:
        for job, r, dt in tqdm(pool.imap_unordered(_one, jobs), total=len(jobs), desc="closed-loop runs"):
            results.append((job, r))
    order = {j: i for i, j in enumerate(jobs)}
    results.sort(key=lambda jr: order[jr[0]])
    rows = []
    for job, r in results:
        rows.append(dict(scenario=job[0], mode=job[1], variant=job[2], **{k: r.metrics[k] for k in
                    ("rmse_m", "mae_m", "mdev_m", "ang_rmse_rad", "samples", "duration_s", "stopped_fraction")},
                         finished=r.finished))
    csv_path = os.path.join(args.out, "table1.csv")
    with open(csv_path + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scenario", "mode", "rmse_m", "mae_m", "mdev_m", "ang_rmse_rad"])
        for r in rows:
            mode = r["mode"] if r["variant"] == "improved" else r["mode"] + "_paper_variant"
            w.writerow([r["scenario"], mode] + [f"{r[k]:.6f}" for k in ("rmse_m", "mae_m", "mdev_m", "ang_rmse_rad")])
    os.replace(csv_path + ".tmp", csv_path)
    table = format_table(rows)
    targets = check_targets(rows)
    with open(os.path.join(args.out, "table1.md"), "w") as f:
        f.write(table + "\n\n" + "\n".join("- " + t for t in targets) + "\n")
    print(table)
    for t in targets:
        print(t)
    for r in rows:
        if not r["finished"] or r["stopped_fraction"] > 0.05:
            print(f"note: {r['scenario']}/{label(r['mode'], r['variant'])}: finished={r['finished']}, "
                  f"stopped {100 * r['stopped_fraction']:.0f}% of the evaluated samples")
    for p in plot(results, args.out):
        print(f"plot: {p}")
    print(f"wrote {csv_path} ({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
