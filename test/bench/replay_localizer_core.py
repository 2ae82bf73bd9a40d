#!/usr/bin/python3
"""Replays scenario bags straight through the localizer core (Python binding: the same
Localizer::update(odom, scan, laser) call the nodelet makes, odometry interpolated at the scan
stamp as the nodelet's tf lookup does) for many seeds and parameter sets, and prints the
accuracy against the ground truth with the error definitions of bench_amcl.py. A tool for
studying parameters over all bags and seeds (no master, no timing); the comparison with amcl
is bench_amcl.py's.

  replay_localizer_core.py --bag A.bag --bag B.bag --seeds 5 [--set name=value ...] [--set2 ...]
Each --config "label:k=v,k=v" adds a parameter set (default: the defaults only).
"""
import argparse
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_amcl import interp, load_bag, wrap  # noqa: E402


def parse_config(spec):
    label, _, kv = spec.partition(":")
    out = {}
    for item in filter(None, kv.split(",")):
        k, _, v = item.partition("=")
        v = v.strip()
        if v in ("true", "false"):
            out[k] = v == "true"
        else:
            try:
                out[k] = int(v)
            except ValueError:
                out[k] = float(v)
    return label, out


class Scan:
    """The fields of a sensor_msgs/LaserScan the core reads (plain data: picklable)."""

    def __init__(self, m):
        self.stamp = m.header.stamp.to_sec()
        self.frame = m.header.frame_id
        self.ranges = list(m.ranges)
        self.angle_min, self.angle_increment = m.angle_min, m.angle_increment
        self.range_min, self.range_max = m.range_min, m.range_max


def plain(data):
    """load_bag()'s messages -> (laser pose in base_link, [(t, x, y, yaw)] odometry, [Scan], ground truth)."""
    tf_static, tfs, scans, gt = data
    lx = ly = lyaw = 0.0
    for m in tf_static:
        for tr in m.transforms:
            if tr.child_frame_id == scans[0].header.frame_id:
                q = tr.transform.rotation
                lx, ly = tr.transform.translation.x, tr.transform.translation.y
                lyaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    return (lx, ly, lyaw), [(e[0],) + e[2] for e in tfs], [Scan(m) for m in scans], gt


def run_one(_core, map_yaml, data, params, seed, offset, cov, settle):
    (lx, ly, lyaw), odom, scans, gt = data
    lp = _core.LocalizerParams()
    for k, v in params.items():
        setattr(lp, k, v)
    lp.seed = seed
    loc = _core.Localizer(lp)
    loc.load_map(map_yaml)
    ots = [e[0] for e in odom]
    gts = [e[0] for e in gt]
    t0 = scans[0].stamp
    g0 = interp(gt, t0, gts)
    loc.init_gaussian(g0[0] + offset[0], g0[1] + offset[1], wrap(g0[2] + offset[2]), *cov)
    import numpy as np
    err = []
    np_ = []
    upd = 0
    for s in scans:
        ts = s.stamp
        od = interp(odom, ts, ots)
        e = loc.update(od[0], od[1], od[2], np.asarray(s.ranges, dtype=np.float32), s.angle_min,
                       s.angle_increment, s.range_min, s.range_max, lx, ly, lyaw, ts)
        if not e.valid:
            continue
        upd += e.filter_updated
        np_.append(e.particles)
        if ts - t0 >= settle:
            g = interp(gt, ts, gts)
            dx, dy = e.x - g[0], e.y - g[1]
            c, sn = math.cos(g[2]), math.sin(g[2])
            err.append((math.hypot(dx, dy), c * dx + sn * dy, -sn * dx + c * dy, wrap(e.yaw - g[2])))

    def rms(i):
        return math.sqrt(sum(v[i] ** 2 for v in err) / len(err))
    return {"pos": rms(0), "along": rms(1), "cross": rms(2), "yaw": math.degrees(rms(3)), "updates": upd,
            "particles": sum(np_) / max(1, len(np_))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bag", action="append", required=True)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--config", action="append", default=[])
    ap.add_argument("--map", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "maps",
                                                  "default_house.yaml"))
    ap.add_argument("--offset", default="0.2,-0.15,0.05")
    ap.add_argument("--cov", default="0.09,0.09,0.01")
    ap.add_argument("--settle", type=float, default=1.0)
    ap.add_argument("--cache", default="", help="folder for pickled bag contents (re-runs skip the bag reading)")
    a = ap.parse_args()
    from composite_nav import _core
    configs = [parse_config(c) for c in (a.config or ["defaults:"])]
    offset = tuple(float(v) for v in a.offset.split(","))
    cov = tuple(float(v) for v in a.cov.split(","))
    print("%-24s %-14s %6s %7s %7s %7s %7s %6s %7s" % ("bag", "config", "parts", "pos cm", "cross", "along", "yaw deg",
                                                       "worst", "updates"))
    totals = {c[0]: [] for c in configs}
    for bag in a.bag:
        name = os.path.splitext(os.path.basename(bag))[0]
        data = None
        if a.cache:
            import pickle
            cp = os.path.join(a.cache, name + ".pkl")
            if os.path.exists(cp) and os.path.getmtime(cp) > os.path.getmtime(bag):
                with open(cp, "rb") as f:
                    data = pickle.load(f)
            else:
                data = plain(load_bag(bag))
                os.makedirs(a.cache, exist_ok=True)
                with open(cp, "wb") as f:
                    pickle.dump(data, f)
        if data is None:
            data = plain(load_bag(bag))
        for label, params in configs:
            rs = [run_one(_core, a.map, data, params, s, offset, cov, a.settle) for s in range(1, a.seeds + 1)]
            m = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
            worst = max(r["pos"] for r in rs)
            totals[label].append(m)
            print("%-24s %-14s %6.0f %7.2f %7.2f %7.2f %7.3f %6.1f %7.0f" % (
                name, label, m["particles"], 100 * m["pos"], 100 * m["cross"], 100 * m["along"], m["yaw"],
                100 * worst, m["updates"]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
