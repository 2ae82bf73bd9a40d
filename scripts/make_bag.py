#!/usr/bin/env python3
"""Generate a deterministic ROS 1 bag (and/or the occupancy map) from a simulator scenario.

  .venv/bin/python scripts/make_bag.py --scenario nominal --seed 0 --duration 10 --out /tmp/nominal.bag
  .venv/bin/python scripts/make_bag.py --scenario nominal --map-out /tmp/maps        # map only
Needs the rosbags package (Python >= 3.10); run with the project's .venv interpreter.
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
    ap.add_argument("--scenario", required=True, help="scenario name (config/scenarios) or YAML path")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=10.0, help="sim seconds")
    ap.add_argument("--out", help="bag path (refuses nothing: replaced atomically)")
    ap.add_argument("--camera-rate", type=float, help="override camera.rate (Hz)")
    ap.add_argument("--scan-rate", type=float, help="override laser.rate (Hz), 25 or 50 for an LMS111")
    ap.add_argument("--malformed", action="store_true", help="also inject bad messages (+ <out>.malformed.json)")
    ap.add_argument("--compressed", action="store_true", help="also write /camera/color/image_raw/compressed")
    ap.add_argument("--no-raw", action="store_true", help="omit the raw image topic")
    ap.add_argument("--imu", action="store_true", help="also write /imu/data (yaw rate)")
    ap.add_argument("--compression", choices=["none", "lz4", "bz2"], default="none")
    ap.add_argument("--t0", type=float, default=1000.0, help="stamp of sim time 0")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario parameter, e.g. --set glare.intensity=20 (YAML value)")
    ap.add_argument("--map-out", help="also export the map_server map (yaml + pgm) into this folder")
    a = ap.parse_args(argv)
    if not a.out and not a.map_out:
        ap.error("give --out and/or --map-out")

    import yaml
    from composite_nav.sim import export_map, load_scenario

    ov = {}
    if a.camera_rate:
        ov["camera.rate"] = a.camera_rate
    if a.scan_rate:
        ov["laser.rate"] = a.scan_rate
    for kv in a.set:
        if "=" not in kv:
            ap.error("--set needs KEY=VALUE")
        k, v = kv.split("=", 1)
        ov[k] = yaml.safe_load(v)
    sc = load_scenario(a.scenario, overrides=ov)
    if a.map_out:
        p = export_map(sc.world, a.map_out)
        print("map: %s" % p)
    if a.out:
        from composite_nav.sim.bag import write_bag

        r = write_bag(sc, a.out, seed=a.seed, duration=a.duration, t0=a.t0, compressed=a.compressed,
                      raw=not a.no_raw, imu=a.imu, malformed=a.malformed, compression=a.compression)
        print("bag: %s" % r.path)
        print("scenario %s seed %d duration %.2f s" % (sc.name, a.seed, a.duration))
        for k in sorted(r.counts):
            print("  %-40s %6d" % (k, r.counts[k]))
        if r.malformed:
            print("  malformed injected: %d (see %s.malformed.json)" % (len(r.malformed), r.path))
        print("size %.1f MB, generated in %.2f s" % (r.size_bytes / 1e6, r.wall_time))
    return 0


if __name__ == "__main__":
    sys.exit(main())
