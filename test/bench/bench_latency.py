#!/usr/bin/python3
"""Latency and CPU of the composite_nav nodelet stack (a benchmark, not a test).

Starts its own roscore on a free port (wall time), one nodelet manager per configuration,
publishes rendered aisle frames (640x480 bgr8, 30 Hz) + camera_info, and for the stack
also localizer_status (50 Hz, a localizer stand-in: the localizer nodelet is not part of this
measurement) and odom (50 Hz). Every input is stamped with the wall clock right before
publishing; latency = receive time in this process - stamp.

Configurations (same run, same frames):
  vision      vision nodelet alone: image -> aisle_observation           (the baseline)
  img2cmd     vision + fusion (step_on_input), images + odom only:
              image -> cmd_vel (each cmd_vel follows exactly one image)
  stack       vision + fusion (step_on_input), 30 Hz camera + 50 Hz laser + odom:
              cmd_vel latency w.r.t. the newest input published before it, and CPU
  stack_timer vision + fusion with the default 20 Hz timer (cmd_vel at control_rate):
              age of the newest input at each cmd_vel (bounded by the timer period)
CPU: utime + stime of the manager process from /proc/<pid>/stat over the measured window,
in % of one core.

What the end-to-end numbers (obs_*, cmd_*) include: this Python process serialising the
921 KB image (rospy), sending it over loopback TCP, roscpp reading and deserialising it in
the manager, the nodelets, and the output travelling back over TCP to a rospy subscriber
(tcp_nodelay). The transport and the rospy ends are the harness's, not the nodelets': a
camera nodelet in the same manager hands over a shared_ptr without any of it.
So each configuration runs twice. Pass 1, all loggers at their defaults (as in
production): the end-to-end numbers and CPU. Pass 2: the nodelets' `latency` debug loggers
(off by default) are switched on through the manager's set_logger_level service; their
wall-clock times, read from the manager's stdout, give the split:
  mgr_*      in the manager: callback entry of the first nodelet the input reaches ->
             publish of the output (vision: image -> aisle_observation; img2cmd and
             stack: image or localizer_status -> cmd_vel; not for stack_timer, whose cmd_vel
             follows the timer). The hop between the nodelets is inside; the dispatch of
             the first callback (the nodelet manager's queue thread handing it to a worker
             thread) is not, though a camera nodelet in the same manager would still pay it.
  harness_img_in_median_ms    image stamp -> vision callback entry (rospy, TCP, roscpp
                              deserialisation, the manager's dispatch)
  harness_laser_in_median_ms  localizer_status stamp -> fusion callback entry (a small message)
  harness_out_median_ms       aisle_observation publish -> receipt here (vision config)
  timed_*_median_ms           pass 2's end-to-end medians: what the logging itself costs
--no-manager-timing skips pass 2 (those columns = nan).

--source nodelet: the inputs come from composite_nav/LatencyProbe
(test/bench/latency_probe_nodelet.cpp), a nodelet in the same manager that publishes the
same synthetic frames, localizer_status and odom as shared pointers and receives aisle_observation
and cmd_vel the same way, all timed with the wall clock in the manager. No rospy, no
serialisation, no TCP: the end-to-end numbers are then the nodelets' own, as with a camera
and a localizer nodelet in one manager; CPU is the manager's (the probe included: it only
copies a pre-rendered frame per image). One pass per configuration (no logger pass).
Usage: bench_latency.py BUILD_DIR [--duration 20] [--csv OUT] [--workers 4] [--no-manager-timing]
                        [--source rospy|nodelet]
"""
import argparse
import bisect
import math
import os
import re
import subprocess
import sys
import threading
import time

from private_master import PrivateMaster


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def pct(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[min(len(v) - 1, int(math.ceil(q / 100.0 * len(v))) - 1)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build")
    ap.add_argument("--duration", type=float, default=20.0, help="measured seconds per configuration")
    ap.add_argument("--warmup", type=float, default=3.0)
    ap.add_argument("--csv", default="")
    ap.add_argument("--configs", default="vision,img2cmd,stack,stack_timer")
    ap.add_argument("--workers", type=int, default=4, help="the manager's num_worker_threads (jackal.launch: 4)")
    ap.add_argument("--source", choices=("rospy", "nodelet"), default="rospy",
                    help="rospy: this process publishes over TCP; nodelet: LatencyProbe in the manager")
    ap.add_argument("--no-manager-timing", action="store_true",
                    help="leave the nodelets' latency debug loggers off (no mgr_*/harness_* columns)")
    a = ap.parse_args()

    with PrivateMaster(a.build) as ros:
        return run(a, ros.spawn, ros.stop, ros.started)


def run(a, spawn, stop, started):
    import numpy as np
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import CameraInfo, Image

    from composite_nav import _core
    from composite_nav.sim.camera import camera_info_fields
    from composite_nav.msg import AisleObservation, LocalizerStatus
    from roscpp.srv import SetLoggerLevel

    rospy.init_node("bench_latency", disable_signals=True)
    rospy.set_param("/use_sim_time", False)
    cam = _core.CameraModel()
    frames = []
    for i in range(30):
        s = _core.SyntheticAisle()
        s.width = 1.2
        s.robot_y = 0.2 + 0.05 * math.sin(i / 5.0)
        s.robot_yaw = math.radians(3.0) * math.sin(i / 3.0)
        s.seed = i + 1
        frames.append(np.ascontiguousarray(_core.render_synthetic_aisle(cam, s)).tobytes())

    if a.source == "rospy":  # (with the probe, nothing of this process may join the graph)
        pub_img = rospy.Publisher("/camera/color/image_raw", Image, queue_size=2)
        pub_info = rospy.Publisher("/camera/color/camera_info", CameraInfo, queue_size=2)
        pub_las = rospy.Publisher("/composite_nav/localizer_status", LocalizerStatus, queue_size=5)
        pub_odom = rospy.Publisher("/odom", Odometry, queue_size=5)
    sent = {"img": [], "las": []}
    got = {"obs": [], "cmd": []}
    lock = threading.Lock()

    def on_obs(m):
        t = time.time()
        with lock:
            got["obs"].append((t, m.header.stamp.to_sec()))

    def on_cmd(m):
        t = time.time()
        with lock:
            got["cmd"].append(t)

    if a.source == "rospy":
        rospy.Subscriber("/composite_nav/aisle_observation", AisleObservation, on_obs, queue_size=50,
                         tcp_nodelay=True)
        rospy.Subscriber("/cmd_vel", Twist, on_cmd, queue_size=50, tcp_nodelay=True)

    route = [{"kind": "aisle", "start": [0.0, 0.0], "end": [1000.0, 0.0], "width": 1.2, "line": "left"}]
    results = []
    # Each configuration runs twice: with the loggers off (end-to-end latency and CPU, as in
    # production), then with the latency loggers on (the in-manager split only).
    # stack_timer has no in-manager number (its cmd_vel follows the timer): no pass 2.
    passes = [(n, timed) for n in a.configs.split(",")
              for timed in ((False,) if a.no_manager_timing or a.source == "nodelet" or n == "stack_timer"
                            else (False, True))]
    for name, timed in passes:
        fusion = name != "vision"
        laser = name in ("stack", "stack_timer")
        # In the timed pass the manager's stdout carries the latency debug lines.
        mgr_log_path = os.path.join(os.environ["ROS_HOME"], "bench_latency_%s_manager.log" % name)
        if timed:
            os.makedirs(os.path.dirname(mgr_log_path), exist_ok=True)
            mgr_log = open(mgr_log_path, "w")
        else:
            mgr_log = subprocess.DEVNULL
        mgr = spawn(["rosrun", "nodelet", "nodelet", "manager", "__name:=bench_mgr",
                     "_num_worker_threads:=%d" % a.workers],
                    stdout=mgr_log, env=dict(os.environ, ROSCONSOLE_STDOUT_LINE_BUFFERED="1"))
        procs = [mgr]
        procs.append(spawn(["rosrun", "nodelet", "nodelet", "load", "composite_nav/VisionNodelet", "bench_mgr",
                            "__name:=vision", "image:=/camera/color/image_raw",
                            "camera_info:=/camera/color/camera_info",
                            "aisle_observation:=/composite_nav/aisle_observation"]))
        if fusion:
            rospy.set_param("/fusion_nav/route", route)
            rospy.set_param("/fusion_nav/step_on_input", name != "stack_timer")
            rospy.set_param("/fusion_nav/max_vel_x", 0.4)
            procs.append(spawn(["rosrun", "nodelet", "nodelet", "load", "composite_nav/FusionNodelet", "bench_mgr",
                                "__name:=fusion_nav", "aisle_observation:=/composite_nav/aisle_observation",
                                "localizer_status:=/composite_nav/localizer_status", "odom:=/odom", "cmd_vel:=/cmd_vel",
                                "fusion:=/composite_nav/fusion"]))
        if a.source == "nodelet":
            r, probe = run_probe(a, spawn, name, fusion, laser)
            procs.append(probe)
            for p in reversed(procs):
                stop(p)
                started.remove(p)
            r.update(dict.fromkeys(TIMED_KEYS, float("nan")))
            results.append(r)
            time.sleep(1.0)
            continue
        # Wait for the graph.
        t_wait = time.time()
        while time.time() - t_wait < 30 and (pub_img.get_num_connections() == 0 or
                                              (fusion and pub_odom.get_num_connections() == 0)):
            time.sleep(0.1)
        time.sleep(1.0)
        if timed:
            # Logger names: ros.<package>.<nodelet name>.<suffix> (NODELET_DEBUG_NAMED).
            set_level = rospy.ServiceProxy("/bench_mgr/set_logger_level", SetLoggerLevel)
            set_level.wait_for_service(10)
            for nodelet_name in ["vision"] + (["fusion_nav"] if fusion else []):
                set_level(logger="ros.composite_nav./%s.latency" % nodelet_name, level="debug")
        with lock:
            for k in sent:
                sent[k] = []
            for k in got:
                got[k] = []
        stop_evt = threading.Event()
        cpu = {}

        def publisher():
            t0 = time.time() + 0.1
            k_img = k_las = k_odom = 0
            t_meas0 = t0 + a.warmup
            t_end = t_meas0 + a.duration
            measuring = False
            while not stop_evt.is_set():
                t_img = t0 + k_img / 30.0
                t_las = t0 + 0.005 + k_las / 50.0
                t_odom = t0 + 0.012 + k_odom / 50.0
                nxt = min(t_img, t_las if laser else 1e18, t_odom if fusion else 1e18)
                dt = nxt - time.time()
                if dt > 0:
                    time.sleep(dt)
                now = time.time()
                if not measuring and now >= t_meas0:
                    measuring = True
                    cpu["t0"], cpu["c0"] = now, cpu_seconds(mgr.pid)
                if now >= t_end:
                    cpu["t1"], cpu["c1"] = now, cpu_seconds(mgr.pid)
                    break
                stamp = rospy.Time.from_sec(time.time())
                if nxt == t_img:
                    im = Image()
                    im.header.stamp = stamp
                    im.header.frame_id = "camera_color_optical_frame"
                    im.height, im.width, im.encoding, im.step = cam.height, cam.width, "bgr8", cam.width * 3
                    im.data = frames[k_img % len(frames)]
                    ci = CameraInfo(header=im.header, **camera_info_fields(cam))
                    pub_info.publish(ci)
                    im.header.stamp = rospy.Time.from_sec(time.time())
                    pub_img.publish(im)
                    if measuring:
                        with lock:
                            sent["img"].append(im.header.stamp.to_sec())
                    k_img += 1
                elif laser and nxt == t_las:
                    m = LocalizerStatus()
                    m.header.stamp = stamp
                    m.header.frame_id = "map"
                    m.valid = True
                    m.pose.x, m.pose.y, m.pose.theta = 1.0 + 0.4 * k_las / 50.0, 0.2, 0.0
                    m.covariance = [0.033 ** 2, 0, 0, 0, 0.033 ** 2, 0, 0, 0, 0.01]
                    m.match_score = 0.9
                    pub_las.publish(m)
                    if measuring:
                        with lock:
                            sent["las"].append(stamp.to_sec())
                    k_las += 1
                else:
                    o = Odometry()
                    o.header.stamp = stamp
                    o.twist.twist.linear.x = 0.4
                    pub_odom.publish(o)
                    k_odom += 1

        th = threading.Thread(target=publisher)
        th.start()
        th.join(a.warmup + a.duration + 30)
        stop_evt.set()
        time.sleep(0.5)
        t_stop = cpu.get("t1", float("inf"))  # the end of publishing: later cmd_vel are the timer's ramp-down
        cpu_pct = 100.0 * (cpu["c1"] - cpu["c0"]) / (cpu["t1"] - cpu["t0"]) if "c1" in cpu else float("nan")
        with lock:
            r, obs = summarise(name, fusion, sent, got["obs"], got["cmd"], t_stop, cpu_pct)
        for p in reversed(procs):
            stop(p)
            started.remove(p)
        if timed:
            mgr_log.close()
            # Into the row of the plain pass just before; the timed pass's own end-to-end
            # medians show what the logging costs.
            results[-1].update(manager_timing(mgr_log_path, name, sent, obs, t_stop))
            results[-1].update(timed_obs_median_ms=r["obs_median_ms"], timed_cmd_median_ms=r["cmd_median_ms"])
        else:
            r.update(dict.fromkeys(TIMED_KEYS, float("nan")))
            results.append(r)
        time.sleep(1.0)

    base = results[0] if results and results[0]["config"] == "vision" else None
    hdr = ("config", "images", "lasers", "observations", "cmd_vel", "obs_median_ms", "obs_p99_ms", "cmd_median_ms",
           "cmd_p99_ms", "cpu_pct") + TIMED_KEYS
    if a.csv:
        with open(a.csv, "w") as f:
            f.write(",".join(hdr) + "\n")
            for r in results:
                f.write(",".join(("%.4f" % r[k]) if isinstance(r[k], float) else str(r[k]) for k in hdr) + "\n")
    if a.source == "nodelet":
        print("source: composite_nav/LatencyProbe in the manager (shared pointers, no harness transport; "
              "no in-manager split: the end-to-end numbers are the nodelets' own)")
    else:
        print("end to end (harness transport included) | in the manager | harness transport medians (see --help)")
    print("%-12s %6s %6s %6s %6s | %9s %8s | %9s %8s | %6s | %9s %8s | %7s %7s %7s | %s" % (
        "config", "img", "laser", "obs", "cmd", "obs med", "obs p99", "cmd med", "cmd p99", "CPU %", "mgr med",
        "mgr p99", "img in", "las in", "out", "(vs vision alone)"))
    for r in results:
        ratio = ""
        if base and r is not base:
            ratio = "obs med x%.2f, CPU x%.2f" % (r["obs_median_ms"] / base["obs_median_ms"],
                                                 r["cpu_pct"] / base["cpu_pct"])
        print("%-12s %6d %6d %6d %6d | %7.2fms %6.2fms | %7.2fms %6.2fms | %6.1f | %7.2fms %6.2fms | %5.2fms %5.2fms "
              "%5.2fms | %s" % (r["config"], r["images"], r["lasers"], r["observations"], r["cmd_vel"],
                                r["obs_median_ms"], r["obs_p99_ms"], r["cmd_median_ms"], r["cmd_p99_ms"], r["cpu_pct"],
                                r["mgr_median_ms"], r["mgr_p99_ms"], r["harness_img_in_median_ms"],
                                r["harness_laser_in_median_ms"], r["harness_out_median_ms"], ratio))
    return 0


def run_probe(a, spawn, name, fusion, laser):
    """One configuration with composite_nav/LatencyProbe as source and sink in bench_mgr."""
    import rospy
    out = os.path.join(os.environ["ROS_HOME"], "bench_latency_probe_%s.csv" % name)
    if os.path.exists(out):
        os.remove(out)
    for k, v in (("duration", a.duration), ("warmup", a.warmup), ("laser", laser), ("odom", fusion), ("out", out)):
        rospy.set_param("/latency_probe/" + k, v)
    probe = spawn(["rosrun", "nodelet", "nodelet", "load", "composite_nav/LatencyProbe", "bench_mgr",
                   "__name:=latency_probe", "image:=/camera/color/image_raw", "camera_info:=/camera/color/camera_info",
                   "localizer_status:=/composite_nav/localizer_status", "odom:=/odom",
                   "aisle_observation:=/composite_nav/aisle_observation", "cmd_vel:=/cmd_vel"])
    t0 = time.time()
    while not os.path.exists(out) and time.time() - t0 < a.warmup + a.duration + 45:
        time.sleep(0.2)
    if not os.path.exists(out):
        raise SystemExit("LatencyProbe wrote no %s (is the bench nodelet built and registered?)" % out)
    sent = {"img": [], "las": []}
    obs, cmds, meta = [], [], None
    with open(out) as f:
        for line in f:
            v = line.strip().split(",")
            if v[0] == "meta":
                meta = [float(x) for x in v[1:]]
            elif v[0] in ("img", "las"):
                sent[v[0]].append(float(v[1]))
            elif v[0] == "obs":
                obs.append((float(v[2]), float(v[1])))
            elif v[0] == "cmd":
                cmds.append(float(v[1]))
    c0, c1, w0, w1 = meta
    return summarise(name, fusion, sent, obs, cmds, w1, 100.0 * (c1 - c0) / (w1 - w0))[0], probe


def summarise(name, fusion, sent, obs, cmds, t_stop, cpu_pct):
    """One configuration's row from what was sent (stamps of images, lasers) and received
    (obs: (receipt, image stamp); cmds: receipts), both sources alike. An observation counts
    from the first measured image on; a cmd_vel up to t_stop (the end of publishing), its
    latency from the newest input published before it. Returns (row, counted obs)."""
    obs = [(r, s) for (r, s) in obs if sent["img"] and s >= sent["img"][0]]
    cmds = [t for t in cmds if sent["img"] and sent["img"][0] <= t <= t_stop]
    inputs = sorted(sent["img"] + sent["las"])
    lat_obs = [(r - s) * 1e3 for (r, s) in obs]
    lat_cmd = []
    if fusion:
        for t in cmds:
            i = bisect.bisect_right(inputs, t) - 1
            if i >= 0:
                lat_cmd.append((t - inputs[i]) * 1e3)
    row = {"config": name, "images": len(sent["img"]), "lasers": len(sent["las"]), "observations": len(obs),
           "cmd_vel": len(cmds), "obs_median_ms": pct(lat_obs, 50), "obs_p99_ms": pct(lat_obs, 99),
           "cmd_median_ms": pct(lat_cmd, 50), "cmd_p99_ms": pct(lat_cmd, 99), "cpu_pct": cpu_pct}
    return row, obs


TIMED_KEYS = ("mgr_median_ms", "mgr_p99_ms", "harness_img_in_median_ms", "harness_laser_in_median_ms",
              "harness_out_median_ms", "timed_obs_median_ms", "timed_cmd_median_ms")
LATENCY_RE = re.compile(r"latency (\w+) stamp ([0-9.]+) rx ([0-9.]+) (\w+) ([0-9.]+)")


def manager_timing(path, name, sent, obs, t_stop):
    """In-manager latency from the nodelets' latency debug lines (wall clock, seconds)."""
    vision = {}  # image stamp -> (rx, aisle_observation publish)
    cmds = []  # (input, stamp, rx at the fusion, cmd_vel publish)
    with open(path) as f:
        for line in f:
            m = LATENCY_RE.search(line)
            if not m:
                continue
            inp, stamp, rx, out, t_out = m.group(1), float(m.group(2)), float(m.group(3)), m.group(4), float(m.group(5))
            if out == "aisle_observation":
                vision[round(stamp, 6)] = (rx, t_out)
            elif out == "cmd_vel":
                cmds.append((inp, stamp, rx, t_out))
    t0 = sent["img"][0] if sent["img"] else float("inf")
    measured = lambda stamp: t0 <= stamp <= t_stop  # noqa: E731 (the measured window)
    img_in = [(v[0] - s) * 1e3 for s, v in vision.items() if measured(s)]
    laser_in = [(rx - s) * 1e3 for (inp, s, rx, _) in cmds if inp == "localizer_status" and measured(s)]
    out = [(r_ - vision[round(s, 6)][1]) * 1e3 for (r_, s) in obs if round(s, 6) in vision]
    # (stack_timer has no timed pass: its cmd_vel follows the timer, not an input.)
    if name == "vision":
        mgr = [(v[1] - v[0]) * 1e3 for s, v in vision.items() if measured(s)]
    else:
        mgr = []
        for inp, s, rx, t_cmd in cmds:
            if not measured(s):
                continue
            if inp == "aisle_observation":
                v = vision.get(round(s, 6))
                if v is not None:
                    mgr.append((t_cmd - v[0]) * 1e3)  # image callback entry -> cmd_vel
            else:
                mgr.append((t_cmd - rx) * 1e3)  # localizer_status callback entry -> cmd_vel
    return {"mgr_median_ms": pct(mgr, 50), "mgr_p99_ms": pct(mgr, 99), "harness_img_in_median_ms": pct(img_in, 50),
            "harness_laser_in_median_ms": pct(laser_in, 50),
            "harness_out_median_ms": pct(out, 50) if name == "vision" else float("nan")}


if __name__ == "__main__":
    sys.exit(main())
