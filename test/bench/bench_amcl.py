#!/usr/bin/python3
"""The package's localizer nodelet against ROS amcl on the same scenario bags (a benchmark,
not a test): CPU per scan and accuracy against the simulator's ground truth, same run.

Replay (lock-step, both localizers fed the same messages at once): this process reads a bag
and publishes, scan by scan, /clock (= the scan stamp), the bag's odom -> base_link /tf messages
up to the first one at or after the scan stamp, then the scan, and waits until both
localizers have answered that scan:
  package  composite_nav/LocalizerNodelet in its own process (`nodelet standalone`), map from
           ~map_file, tf_broadcast off; its answer is localizer_status with the scan's stamp
           (one per accepted scan), which carries the pose at the scan stamp.
  amcl     amcl (/opt/navstack) with map_server serving the same map YAML under the frame
           `map_amcl` (so the two never publish a second parent of odom); its answer is the
           map_amcl -> odom transform it broadcasts for every scan, stamped scan +
           transform_tolerance; pose at the scan stamp = that transform (+) odom -> base_link
           at the scan stamp (from the bag), which is what a consumer of amcl's tf gets.
Nothing else is played (no camera, no /odom topic: neither localizer reads them).

CPU per scan: the process's on-CPU time from /proc/<pid>/task/*/schedstat (ns, every thread of
the process: the ROS transport threads, the callback, tf), read after both answers of scan k
minus the same after scan k-1. It therefore includes receiving and deserialising the tf
messages of that interval and the scan, the filter (when it runs), the outputs. Reported as
median and p99 over all scans, the mean (= total CPU over the bag / scans) and the median
over filter updates only (package: filter_updated; amcl: an amcl_pose for that stamp).
The first scan of each run (amcl builds its likelihood field there) is left out of the CPU
figures, not of the accuracy.

Accuracy: at every scan stamp, estimate vs ground truth (/ground_truth/odom, linearly
interpolated): position error, its components along and across the true heading
(along-track, cross-track) and the yaw error; RMSE over the scans after --settle s from the
first scan (both start from the same offset prior; the settle window is convergence).

Comparable settings (the package's defaults are amcl's parameter names; amcl is given the same
values, which differ from amcl's own defaults where noted in the table AMCL_PARAMS):
same map YAML, initial pose and covariance, particle bounds 100-5000 with KLD (kld_err 0.01,
kld_z 0.99), 60 beams, likelihood field z_hit 0.95 / z_rand 0.05 / sigma_hit 0.2 m / max_dist
2.0 m, odom "diff" alphas 0.2, update_min_d 0.1 m / update_min_a 0.1 rad, resampling every
update, recovery alphas 0.001 / 0.1, transform_tolerance 0.1 s. What cannot be made equal: amcl
weighs a particle by 1 + sum of per-beam p^3, the package by the product of per-beam p (log-sum;
likelihood_power); amcl's pose is the mean of its heaviest cluster, the package's the weighted
mean; amcl triggers an update on |dx| or |dy| (odom axes) > update_min_d, the package on the
distance; the package's recovery has a dead band (recovery_threshold).

Package configurations: --package NAME=YAML (repeatable; YAML = private parameters of the
nodelet, i.e. localizer.def fields; "defaults" = none). Each runs --seeds times per bag (seed
1..N); amcl runs alongside each of them (its generator is seeded from the clock, so each run is
another draw).

Usage: bench_amcl.py BUILD_DIR --bag A.bag [--bag B.bag ...] [--seeds 3] [--csv OUT]
                     [--package defaults=] [--package old=FILE.yaml] [--settle 1.0]
"""
import argparse
import glob
import math
import os
import sys
import threading
import time

from private_master import PrivateMaster

AMCL_PARAMS = {
    # (amcl default in parentheses where it differs)
    "use_map_topic": False,
    "global_frame_id": "map_amcl",
    "odom_frame_id": "odom",
    "base_frame_id": "base_link",
    "tf_broadcast": True,
    "transform_tolerance": 0.1,
    "odom_model_type": "diff",
    "odom_alpha1": 0.2, "odom_alpha2": 0.2, "odom_alpha3": 0.2, "odom_alpha4": 0.2,
    "laser_model_type": "likelihood_field",
    "laser_max_beams": 60,               # (30)
    "laser_z_hit": 0.95, "laser_z_rand": 0.05, "laser_sigma_hit": 0.2,
    "laser_likelihood_max_dist": 2.0,
    "laser_min_range": -1.0, "laser_max_range": -1.0,
    "min_particles": 100, "max_particles": 5000, "kld_err": 0.01, "kld_z": 0.99,
    "update_min_d": 0.1,                 # (0.2)
    "update_min_a": 0.1,                 # (pi/6)
    "resample_interval": 1,              # (2)
    "recovery_alpha_slow": 0.001,        # (0: off)
    "recovery_alpha_fast": 0.1,          # (0: off)
    "selective_resampling": False,
    "save_pose_rate": -1.0,              # (0.5 Hz of parameter-server writes: not localization)
    "gui_publish_rate": -1.0,
    "first_map_only": True,
}


def proc_cpu_ns(pid):
    """On-CPU ns of every live thread of pid (schedstat), or None if it is gone."""
    tot = 0
    try:
        for f in glob.glob("/proc/%d/task/*/schedstat" % pid):
            try:
                with open(f) as h:
                    tot += int(h.read().split()[0])
            except (OSError, ValueError):
                pass
    except OSError:
        return None
    return tot


def pct(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[min(len(v) - 1, max(0, int(math.ceil(q / 100.0 * len(v))) - 1))]


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def interp(series, t, ts=None):
    """series: sorted [(t, x, y, yaw)] (ts: its times, if at hand); linear in x, y, shortest-way in yaw."""
    import bisect
    if ts is None:
        ts = [s[0] for s in series]
    i = bisect.bisect_left(ts, t)
    if i <= 0:
        return series[0][1:]
    if i >= len(series):
        return series[-1][1:]
    a, b = series[i - 1], series[i]
    f = (t - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 0.0
    return (a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), wrap(a[3] + f * wrap(b[3] - a[3])))


def load_bag(path):
    import rosbag
    tf_static, tfs, scans, gt = [], [], [], []
    with rosbag.Bag(path) as bag:
        for topic, msg, _t in bag.read_messages(topics=["/tf", "/tf_static", "/scan", "/ground_truth/odom"]):
            if topic == "/tf_static":
                tf_static.append(msg)
            elif topic == "/tf":
                for tr in msg.transforms:
                    if tr.header.frame_id == "odom" and tr.child_frame_id == "base_link":
                        q = tr.transform.rotation
                        tfs.append((tr.header.stamp.to_sec(), msg, (tr.transform.translation.x,
                                                                    tr.transform.translation.y, yaw_of(q))))
            elif topic == "/scan":
                scans.append(msg)
            else:
                p = msg.pose.pose
                gt.append((msg.header.stamp.to_sec(), p.position.x, p.position.y, yaw_of(p.orientation)))
    tfs.sort(key=lambda e: e[0])
    gt.sort()
    scans.sort(key=lambda m: m.header.stamp.to_sec())
    return tf_static, tfs, scans, gt


def read_yaml(path):
    if not path:
        return {}
    import yaml
    with open(path) as f:
        return yaml.safe_load(f) or {}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build")
    ap.add_argument("--bag", action="append", required=True)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--csv", default="")
    ap.add_argument("--package", action="append", default=[], help="NAME=YAML (YAML may be empty)")
    ap.add_argument("--map", default="", help="map_server YAML (default: the package's maps/default_house.yaml)")
    ap.add_argument("--settle", type=float, default=1.0, help="s after the first scan not counted in the RMSE")
    ap.add_argument("--offset", default="0.2,-0.15,0.05",
                    help="initial pose = ground truth at the first scan + (dx, dy, dyaw) in map (m, m, rad)")
    ap.add_argument("--cov", default="0.09,0.09,0.01", help="initial covariance xx, yy, aa")
    ap.add_argument("--navstack", default=os.environ.get("NAVSTACK", "/opt/navstack"))
    ap.add_argument("--timeout", type=float, default=5.0, help="s to wait for an answer to one scan")
    a = ap.parse_args()
    root = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    if not a.map:
        a.map = os.path.join(root, "maps", "default_house.yaml")
    if not a.package:
        a.package = ["defaults="]
    configs = []
    for spec in a.package:
        name, _, path = spec.partition("=")
        configs.append((name, read_yaml(path)))

    ros_home = os.environ.get("ROS_HOME", os.path.join(a.build, "ros_home"))
    with PrivateMaster(a.build, os.path.join(ros_home, "bench_amcl")) as ros:
        return run(a, configs, ros.spawn, ros.stop)


def run(a, configs, spawn, stop):
    import rospy
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    from composite_nav.msg import LocalizerStatus

    rospy.init_node("bench_amcl", disable_signals=True)
    # This process keeps the wall clock (read at init); the localizers run on /clock.
    rospy.set_param("/use_sim_time", True)
    pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
    pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=200)
    pub_tfs = rospy.Publisher("/tf_static", TFMessage, queue_size=10, latch=True)
    pub_scan = rospy.Publisher("/scan", LaserScan, queue_size=10)

    lock = threading.Lock()
    cond = threading.Condition(lock)
    got = {"pkg": {}, "amcl_tf": {}, "amcl_pose": set()}

    def on_status(m):
        with cond:
            got["pkg"][round(m.header.stamp.to_sec(), 6)] = (m.valid, m.pose.x, m.pose.y, m.pose.theta,
                                                             m.filter_updated, m.particles, m.state)
            cond.notify_all()

    def on_tf(m):
        for tr in m.transforms:
            if tr.header.frame_id == "map_amcl" and tr.child_frame_id == "odom":
                with cond:
                    got["amcl_tf"][round(tr.header.stamp.to_sec(), 6)] = (
                        tr.transform.translation.x, tr.transform.translation.y, yaw_of(tr.transform.rotation))
                    cond.notify_all()

    def on_amcl_pose(m):
        with cond:
            got["amcl_pose"].add(round(m.header.stamp.to_sec(), 6))

    rospy.Subscriber("/composite_nav/localizer_status", LocalizerStatus, on_status, queue_size=100, tcp_nodelay=True)
    rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=200, tcp_nodelay=True)
    rospy.Subscriber("/amcl/amcl_pose", PoseWithCovarianceStamped, on_amcl_pose, queue_size=100, tcp_nodelay=True)

    ns_env = "source %s/setup.bash >/dev/null 2>&1; " % a.navstack
    map_server = spawn(["bash", "-c", ns_env + "exec rosrun map_server map_server %s __name:=map_server_amcl "
                        "_frame_id:=map_amcl map:=/map_amcl static_map:=/static_map_amcl" % a.map],
                       "map_server.log")
    # amcl asks for the map once it starts and, if the service is not up yet, retries after a
    # sleep in ROS time, which under /use_sim_time only ends with /clock: start it after the map.
    try:
        rospy.wait_for_service("/static_map_amcl", timeout=60)
    except rospy.ROSException:
        raise RuntimeError("map_server did not come up (log in %s)" % os.environ["ROS_HOME"])
    ox, oy, oa = (float(v) for v in a.offset.split(","))
    cxx, cyy, caa = (float(v) for v in a.cov.split(","))
    rows = []
    for bag in a.bag:
        tf_static, tfs, scans, gt = load_bag(bag)
        name = os.path.splitext(os.path.basename(bag))[0]
        t_first = scans[0].header.stamp.to_sec()
        g0 = interp(gt, t_first)
        init = (g0[0] + ox, g0[1] + oy, wrap(g0[2] + oa))
        for cname, cparams in configs:
            for seed in range(1, a.seeds + 1):
                r = replay(a, rospy, spawn, stop, got, cond, pub_clock, pub_tf, pub_tfs, pub_scan, Clock,
                           tf_static, tfs, scans, gt, init, (cxx, cyy, caa), cname, cparams, seed, name)
                rows.extend(r)
                for row in r:
                    print("  %-22s %-10s seed %d  scans %3d  updates %3d  cpu/scan med %.3f p99 %.3f mean %.3f ms"
                          "  cpu/update med %.3f ms  pos %.3f  cross %.3f  along %.3f m  yaw %.2f deg  missed %d"
                          % (row["bag"], row["localizer"], row["seed"], row["scans"], row["updates"],
                             row["cpu_scan_med_ms"], row["cpu_scan_p99_ms"], row["cpu_scan_mean_ms"],
                             row["cpu_update_med_ms"], row["pos_rmse"], row["cross_rmse"], row["along_rmse"],
                             row["yaw_rmse_deg"], row["missed"]), flush=True)
    stop(map_server)
    summarize(rows, configs, a.csv)
    return 0


def replay(a, rospy, spawn, stop, got, cond, pub_clock, pub_tf, pub_tfs, pub_scan, Clock, tf_static, tfs, scans,
           gt, init, cov, cname, cparams, seed, bagname):
    # Fresh processes for each run: a new time line, a new filter.
    for k in list(got):
        got[k].clear()
    for k in list(rospy.get_param_names()):
        if k.startswith("/localizer/") or k.startswith("/amcl/"):
            rospy.delete_param(k)
    ip = {"initial_pose_x": init[0], "initial_pose_y": init[1], "initial_pose_a": init[2],
          "initial_cov_xx": cov[0], "initial_cov_yy": cov[1], "initial_cov_aa": cov[2]}
    for k, v in dict(AMCL_PARAMS, **ip).items():
        rospy.set_param("/amcl/" + k, v)
    pkg = {"map_file": a.map, "publish_map": False, "tf_broadcast": False, "transform_tolerance": 0.1,
           "global_frame_id": "map", "seed": seed}
    pkg.update(ip)
    pkg.update(cparams)
    pkg["seed"] = seed
    for k, v in pkg.items():
        rospy.set_param("/localizer/" + k, v)
    pub_clock.publish(Clock(clock=rospy.Time.from_sec(scans[0].header.stamp.to_sec() - 0.05)))
    ns_env = "source %s/setup.bash >/dev/null 2>&1; " % a.navstack
    amcl = spawn(["bash", "-c", ns_env + "exec stdbuf -oL rosrun amcl amcl __name:=amcl scan:=/scan amcl_pose:=/amcl/amcl_pose "
                  "particlecloud:=/amcl/particlecloud static_map:=/static_map_amcl map:=/map_amcl "
                  "initialpose:=/amcl/initialpose"], "amcl_%s.log" % bagname)
    loc = spawn(["stdbuf", "-oL", "rosrun", "nodelet", "nodelet", "standalone", "composite_nav/LocalizerNodelet", "__name:=localizer",
                 "localizer_status:=/composite_nav/localizer_status", "amcl_pose:=/localizer/amcl_pose",
                 "particlecloud:=/localizer/particlecloud", "initialpose:=/localizer/initialpose"],
                "localizer_%s.log" % bagname)
    try:
        return replay_run(a, rospy, got, cond, pub_clock, pub_tf, pub_tfs, pub_scan, Clock, tf_static, tfs, scans,
                          gt, amcl, loc, cname, seed, bagname)
    finally:
        stop(loc)
        stop(amcl)


def replay_run(a, rospy, got, cond, pub_clock, pub_tf, pub_tfs, pub_scan, Clock, tf_static, tfs, scans, gt, amcl,
               loc, cname, seed, bagname):
    import rosgraph
    t_first = scans[0].header.stamp.to_sec()
    pub_clock.publish(Clock(clock=rospy.Time.from_sec(t_first - 0.05)))
    for m in tf_static:
        pub_tfs.publish(m)
    # Ready: both subscribe to /scan and /tf, and amcl has its map ("Done initializing
    # likelihood field model" once it processed the map; we wait for the subscriptions and
    # then for amcl's log line).
    master = rosgraph.Master("/bench_amcl")
    deadline = time.time() + 60
    amcl_log = os.path.join(os.environ["ROS_HOME"], "bench_amcl", "amcl_%s.log" % bagname)
    loc_log = os.path.join(os.environ["ROS_HOME"], "bench_amcl", "localizer_%s.log" % bagname)

    def logged(path, text):
        try:
            with open(path) as f:
                return text in f.read()
        except OSError:
            return False
    while time.time() < deadline:
        subs = dict((t, n) for t, n in master.getSystemState()[1])
        ok = {"/amcl", "/localizer"} <= set(subs.get("/scan", [])) and {"/amcl", "/localizer"} <= set(subs.get("/tf", []))
        if ok and pub_scan.get_num_connections() >= 2 and pub_tf.get_num_connections() >= 3:
            if logged(amcl_log, "Done initializing likelihood field model") and \
                    logged(loc_log, "localizer: initialised"):
                break
        if amcl.poll() is not None or loc.poll() is not None:
            raise RuntimeError("a localizer died at start (logs in %s)" % os.path.dirname(amcl_log))
        time.sleep(0.1)
    else:
        raise RuntimeError("localizers not ready within 60 s")
    time.sleep(0.5)

    odom_series = [(e[0],) + e[2] for e in tfs]
    odom_ts = [e[0] for e in odom_series]
    gt_ts = [e[0] for e in gt]
    ti = 0
    cpu = {"pkg": [], "amcl": []}
    upd = {"pkg": [], "amcl": []}
    err = {"pkg": [], "amcl": []}
    missed = {"pkg": 0, "amcl": 0}
    particles = []
    prev = {"pkg": proc_cpu_ns(loc.pid), "amcl": proc_cpu_ns(amcl.pid)}
    tol = 0.1
    for k, scan in enumerate(scans):
        ts = scan.header.stamp.to_sec()
        pub_clock.publish(Clock(clock=scan.header.stamp))
        while ti < len(tfs) and (ti == 0 or tfs[ti - 1][0] < ts):
            pub_tf.publish(tfs[ti][1])
            ti += 1
        key = round(ts, 6)
        key_tf = round(ts + tol, 6)
        pub_scan.publish(scan)
        deadline = time.time() + a.timeout
        with cond:
            while not (key in got["pkg"] and key_tf in got["amcl_tf"]) and time.time() < deadline:
                cond.wait(0.05)
        time.sleep(0.002)  # let both finish what they do after publishing (particle cloud, diagnostics)
        now = {"pkg": proc_cpu_ns(loc.pid), "amcl": proc_cpu_ns(amcl.pid)}
        g = interp(gt, ts, gt_ts)
        od = interp(odom_series, ts, odom_ts)
        with cond:
            ans = {"pkg": got["pkg"].get(key), "amcl": got["amcl_tf"].get(key_tf)}
        for who in ("pkg", "amcl"):
            d = (now[who] - prev[who]) * 1e-6
            if ans[who] is None:
                missed[who] += 1
                continue
            if who == "pkg":
                valid, x, y, yaw, updated, n, _state = ans[who]
                if not valid:
                    missed[who] += 1
                    continue
                est = (x, y, yaw)
                particles.append(n)
            else:
                est = compose(ans[who], od)
                updated = key  # decided below: amcl_pose may arrive after the tf it follows
            if k > 0:
                cpu[who].append(d)
                upd[who].append((updated, d))
            if ts - t_first >= a.settle:
                dx, dy = est[0] - g[0], est[1] - g[1]
                c, s = math.cos(g[2]), math.sin(g[2])
                err[who].append((math.hypot(dx, dy), c * dx + s * dy, -s * dx + c * dy, wrap(est[2] - g[2])))
        prev = now
    time.sleep(0.2)
    with cond:
        amcl_poses = set(got["amcl_pose"])
    upd["pkg"] = [d for u, d in upd["pkg"] if u]
    upd["amcl"] = [d for u, d in upd["amcl"] if u in amcl_poses]
    rows = []
    for who in ("pkg", "amcl"):
        e = err[who]

        def rms(i):
            return math.sqrt(sum(v[i] ** 2 for v in e) / len(e)) if e else float("nan")
        rows.append({
            "bag": bagname, "localizer": cname if who == "pkg" else "amcl", "config": cname, "seed": seed,
            "scans": len(scans), "updates": len(upd[who]), "missed": missed[who],
            "cpu_scan_med_ms": pct(cpu[who], 50), "cpu_scan_p99_ms": pct(cpu[who], 99),
            "cpu_scan_mean_ms": sum(cpu[who]) / len(cpu[who]) if cpu[who] else float("nan"),
            "cpu_update_med_ms": pct(upd[who], 50), "cpu_update_p99_ms": pct(upd[who], 99),
            "pos_rmse": rms(0), "along_rmse": rms(1), "cross_rmse": rms(2),
            "yaw_rmse_deg": math.degrees(rms(3)),
            "particles_mean": (sum(particles) / len(particles)) if (who == "pkg" and particles) else float("nan"),
        })
    return rows


def summarize(rows, configs, csv_path):
    import statistics
    keys = ["cpu_scan_med_ms", "cpu_scan_p99_ms", "cpu_scan_mean_ms", "cpu_update_med_ms", "pos_rmse",
            "cross_rmse", "along_rmse", "yaw_rmse_deg"]
    if csv_path:
        import csv
        with open(csv_path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    bags = []
    for r in rows:
        if r["bag"] not in bags:
            bags.append(r["bag"])
    # Medians over the runs of each (bag, localizer); amcl runs alongside every configuration.
    print("\nMedians over runs (CPU: process on-CPU time per scan, ms; errors: RMSE, cm / deg)")
    hdr = "%-22s %-10s %4s %8s %8s %8s %9s %7s %7s %7s %7s" % (
        "bag", "localizer", "runs", "scan med", "scan p99", "scan mean", "upd med", "pos", "cross", "along", "yaw")
    print(hdr)

    def med(rs, k):
        v = [r[k] for r in rs if not math.isnan(r[k])]
        return statistics.median(v) if v else float("nan")
    table = {}
    for b in bags:
        for loc in ["amcl"] + [c for c, _ in configs]:
            rs = [r for r in rows if r["bag"] == b and r["localizer"] == loc]
            if not rs:
                continue
            m = {k: med(rs, k) for k in keys}
            table[(b, loc)] = m
            print("%-22s %-10s %4d %8.3f %8.3f %9.3f %9.3f %7.2f %7.2f %7.2f %7.3f" % (
                b, loc, len(rs), m["cpu_scan_med_ms"], m["cpu_scan_p99_ms"], m["cpu_scan_mean_ms"],
                m["cpu_update_med_ms"], 100 * m["pos_rmse"], 100 * m["cross_rmse"], 100 * m["along_rmse"],
                m["yaw_rmse_deg"]))
    print("\nRatios package / amcl (same bag, same run; < 1: the package is cheaper / more accurate)")
    print("%-22s %-10s %8s %8s %9s %9s %7s %7s %7s %7s" % (
        "bag", "config", "scan med", "scan p99", "scan mean", "upd med", "pos", "cross", "along", "yaw"))
    for b in bags:
        for c, _ in configs:
            if (b, c) not in table or (b, "amcl") not in table:
                continue
            p, q = table[(b, c)], table[(b, "amcl")]

            def ratio(k):
                return p[k] / q[k] if q[k] > 0 else float("nan")
            print("%-22s %-10s %8.2f %8.2f %9.2f %9.2f %7.2f %7.2f %7.2f %7.2f" % (
                b, c, ratio("cpu_scan_med_ms"), ratio("cpu_scan_p99_ms"), ratio("cpu_scan_mean_ms"),
                ratio("cpu_update_med_ms"), ratio("pos_rmse"), ratio("cross_rmse"), ratio("along_rmse"),
                ratio("yaw_rmse_deg")))


if __name__ == "__main__":
    sys.exit(main())
