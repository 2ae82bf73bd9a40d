#!/usr/bin/env python3
"""Navigation benchmark: the package's own line follower, move_base + the wrapper around TEB,
and TEB alone, on the same simulated aisle and seeds, in one run.

Each run is test/bench/nav_bench.launch on its own ROS master (live simulator, nominal
scenario, aisle 1 of the default house, right navigation line, x 3 -> 16 with monitoring
points at 4 m and 9 m). From the ground truth and /cmd_vel of each run:
  lateral RMSE / max |deviation| from the navigation line, for 1 m <= along <= 12 m;
  time to the aisle's end (sim s from the start of the simulation);
  sign changes of the angular command per metre driven (|w| > 0.02 rad/s only: TEB's
  oscillation around a path is a known complaint of its users);
  move_base CPU (CPU s per wall s, 1.0 = one core).
Prints a table of medians over seeds with ratios against the own follower, and writes
results/bench_nav.csv (every run) and results/bench_nav.md.

Usage (after `make build` with the navigation stack underlay):
  source build/devel/setup.bash; python3 test/bench/bench_nav.py [--seeds 0,1] [--configs ...]
"""
import argparse
import csv
import json
import math
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIGS = ("own", "wrapper", "teb")
ALONG_FROM, ALONG_TO = 1.0, 12.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_once(config, seed, out, timeout_wall):
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1")
    cmd = ["roslaunch", "-p", str(port), "composite_nav", "nav_bench.launch", "config:=" + config, "seed:=%d" % seed,
           "out:=" + out]
    t = time.time()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        p.wait(timeout=timeout_wall)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, 15)
        p.wait(timeout=30)
    return time.time() - t


def metrics(rec):
    truth, cmds = rec["truth"], rec["cmds"]
    t0 = rec["t0"]
    sel = [lat for _, along, lat in truth if ALONG_FROM <= along <= ALONG_TO]
    lat_rmse = math.sqrt(sum(e * e for e in sel) / len(sel)) if sel else float("nan")
    lat_max = max((abs(e) for e in sel), default=float("nan"))
    t_end = next((t - t0 for t, along, _ in truth if along >= 12.6), float("nan"))
    dist = sum(abs(b[1] - a[1]) for a, b in zip(truth, truth[1:]))
    signs = [math.copysign(1, w) for _, _, w in cmds if abs(w) > 0.02]
    flips = sum(1 for a, b in zip(signs, signs[1:]) if a != b)
    cpu = rec["move_base_cpu_s"] / rec["move_base_wall_s"] if rec.get("move_base_cpu_s") is not None else float("nan")
    return {"finished": rec["finished"], "lateral_rmse_m": lat_rmse, "lateral_max_m": lat_max, "time_to_end_s": t_end,
            "w_sign_changes_per_m": flips / dist if dist > 0 else float("nan"), "move_base_cpu": cpu, "samples": len(sel)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    ap.add_argument("--timeout-wall", type=float, default=400.0)
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    configs = a.configs.split(",")
    for c in configs:
        if c not in CONFIGS:
            sys.exit("unknown config %r (known: %s)" % (c, ", ".join(CONFIGS)))
    os.makedirs(a.out, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            for c in configs:
                path = os.path.join(tmp, "%s_%d.json" % (c, seed))
                wall = run_once(c, seed, path, a.timeout_wall)
                if not os.path.exists(path):
                    print("%-16s seed %d: no record (%.0f s wall)" % (c, seed, wall), flush=True)
                    rows.append({"config": c, "seed": seed, "finished": False})
                    continue
                with open(path) as f:
                    m = metrics(json.load(f))
                m.update(config=c, seed=seed, wall_s=wall)
                rows.append(m)
                print("%-16s seed %d: lateral RMSE %.4f m, max %.4f m, end at %.1f s, %.2f w sign changes/m, "
                      "move_base CPU %.2f (%.0f s wall)" % (c, seed, m["lateral_rmse_m"], m["lateral_max_m"],
                                                         m["time_to_end_s"], m["w_sign_changes_per_m"],
                                                         m["move_base_cpu"], wall), flush=True)
    keys = ["lateral_rmse_m", "lateral_max_m", "time_to_end_s", "w_sign_changes_per_m", "move_base_cpu"]
    with open(os.path.join(a.out, "bench_nav.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["config", "seed", "finished", "samples", "wall_s"] + keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in w.fieldnames})

    def med(c, k):
        v = [r[k] for r in rows if r["config"] == c and r.get("finished") and not math.isnan(r.get(k, float("nan")))]
        return statistics.median(v) if v else float("nan")

    base = {k: med("own", k) for k in keys}
    lines = ["| config | finished | lateral RMSE m | max dev m | time to end s | w sign changes / m | move_base CPU |",
             "|---|---|---|---|---|---|---|"]
    for c in configs:
        fin = sum(1 for r in rows if r["config"] == c and r.get("finished"))
        cells = []
        for k in keys:
            v = med(c, k)
            ratio = v / base[k] if base[k] and not math.isnan(base[k]) and not math.isnan(v) else float("nan")
            cells.append("%.4f" % v if k.startswith("lateral") else "%.2f" % v)
            if k.startswith("lateral") and not math.isnan(ratio):
                cells[-1] += " (x%.1f)" % ratio
        lines.append("| %s | %d/%d | %s |" % (c, fin, len(seeds), " | ".join(cells)))
    text = "\n".join(lines)
    print("\nmedians over seeds %s (ratios: against the own follower)\n%s" % (a.seeds, text))
    with open(os.path.join(a.out, "bench_nav.md"), "w") as f:
        f.write(text + "\n")


if __name__ == "__main__":
    main()
