#!/usr/bin/python3
"""Generic rostest checker for composite_nav: every tolerance is a launch parameter.

Parameters (private):
  ~truth_topic   nav_msgs/Odometry ground truth in map (default /ground_truth/odom)
  ~line          [x0, y0, x1, y1] expected centre of the aisle (map) the run follows;
                 the navigation lines are derived with ~aisle_width and ~nav_fraction
  ~aisle_width, ~nav_fraction (1/3), ~lookahead (1.5)
  ~duration      sim seconds to observe after the first truth message
  ~clock_origin  optional absolute sim time (s) that check times count from (default:
                 the first truth message's stamp)
  ~wall_timeout  wall seconds before giving up (default 120)
  ~checks        list of dicts, each with a `kind`:
    aisle:       {topic, max_yaw_rmse_deg, max_lateral_rmse, min_valid_fraction, min_messages,
                  min_messages_after (sim s; messages must keep arriving after this time)}
    pose:        {topic (PoseWithCovarianceStamped), max_position_rmse, max_cross_track_rmse, min_messages}
    tf_rate:     {parent, child, min_rate}
    reconfigure: {server, param, value, at (sim s after start), topic, field, expect}
                 sets a dynamic_reconfigure parameter mid-run and requires `field` of
                 messages on `topic` to equal `expect` afterwards (optional `type`, e.g.
                 composite_nav/FusionState, when the topic may not be advertised yet)
    cmd_vel:     {topic (geometry_msgs/Twist), windows: [{from, to, min_rate, min_v, max_v,
                  max_abs_w}]}: in each window (sim s after start, by receive time) the
                 command keeps arriving at >= min_rate Hz and stays within the bounds given
    stop:        {topic (Twist), cut_at, stop_within, until (inf), max_v (0.01), max_abs_w (0.05),
                  min_ramp_msgs (0), judge (command | truth)}: from cut_at + stop_within to until
                 every command is below the bounds; between cut_at and then at least
                 min_ramp_msgs commands lie strictly between the last speed before the cut and
                 max_v (a ramp, not a step). Commands are timed by this node's reception, so
                 a late callback here can move one past the deadline; judge: truth judges
                 the speeds on the ground truth's twist instead (the robot's actual speed,
                 stamped by the clock's owner), and still requires commands to keep coming
    state:       {topic (composite_nav/FusionState), windows: [{from, to, field (reason),
                  contains | equals, min_fraction (1.0)}]}: a field of the fusion output, each
                 message timed by its header stamp (the nodelet's control step)
    replay:      {fusion_topic, observation_topic, status_topic, fusion_node (its parameter
                  namespace), route_file, tolerance (1e-9), min_steps, min_valid_steps}: records
                 what the fusion nodelet consumed and published, then replays it through the
                 bound core (composite_nav.nav.replay) and requires the same fused yaw and
                 command at every step, for every step, with no input missing
    param:       {name, equals}: at the end, a parameter (e.g. a test node's result) has this value
    plugin:      {base (e.g. nav_core), package}: `rospack plugins --attrib=plugin <base>` lists
                 the package (what pluginlib, and so move_base, finds plugins by)
    rosout:      {max_errors (0), ignore: [substrings]}: messages of level ERROR or FATAL on
                 /rosout_agg from any node during the run, except those containing an ignored
                 substring
    dwell:       {fusion_topic, cmd_topic, min_dwell_s, settle_s (0.5), max_v (0.01)}: while the
                 fusion says Dwelling its estimate stays valid, and once a dwell has lasted
                 settle_s every command on cmd_topic is below max_v; at least min_dwell_s of
                 dwelling is seen (both timed by reception)
    reach:       {along_end, by, line_offset (m, expected line = ~line shifted left by this),
                  max_lateral, max_lateral_rmse (optional), along_from (0)}: the ground truth gets within along_tol (0.3) of
                 along_end before `by` (sim s), keeping |lateral error| <= max_lateral while
                 along_from <= along <= along_end
    fields:      {topic, type (e.g. composite_nav/AisleObservation), windows: [{from, to, field, equals |
                  contains | min/max (abs: compare |value|), min_fraction (1.0), min_messages (1)}]}: like
                 `state` for any stamped message type, with numeric bounds and a message count
    cmd_steps:   {topic (Twist), windows: [{from, to, max_dv, max_dw}]}: consecutive commands received in
                 the window differ by at most max_dv / max_dw (an acceleration limit at the control rate)
    diagnostics: {status (substring of the status name), at_least: {key: n}, equals: {key: text}}: judged
                 on the last /diagnostics status of that name
    log:         {lines: [[text, ...], ...], absent: [text, ...]}: the texts of each inner list appear
                 together in one /rosout line; no /rosout line contains an `absent` text
    reconfigure_reject: {server, at, bad: [{param: value, ...}, ...], then: {param: value}}: each `bad`
                 update must come back with the values in force before it (a rejected change is not
                 kept by the server); then `then` must be applied, with the `bad` parameters still at
                 their earlier values
    time_jump:   {topic, type, min_back (5 s), windows: [{from, to, min_messages (1), field, contains |
                  equals | not_matches (regex), min_fraction (1.0)}]}: after /clock went back by at
                 least min_back, among the messages received after that, timed by header stamp from
                 the first /clock value after the jump
    unique_stamps: {topic, type, from, to}: no two messages stamped in [from, to) share a stamp
    localizer_pose: {topic (composite_nav/LocalizerStatus), truth_topic (nav_msgs/Odometry stamped on
                 the scans' clock, which may jump back), max_tracking_error (m), max_final_error (m),
                 final_state (2, Tracking), min_valid (1)}: every valid status has a finite pose and
                 covariance; every valid one in state Tracking lies within max_tracking_error of the
                 truth at its stamp (each stream is split into time lines where its stamps go back by
                 more than 1 s, and matched within the same one); the last valid status is in
                 final_state and within max_final_error
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest

from nav_msgs.msg import Odometry


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _key(t):
    return int(t.secs) * 1_000_000_000 + int(t.nsecs)


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class Truth:
    """Ground-truth buffer with nearest-stamp lookup."""

    def __init__(self):
        self.t, self.pose, self.twist = [], [], []
        self.lock = threading.Lock()

    def add(self, msg):
        p = msg.pose.pose
        tw = msg.twist.twist
        with self.lock:
            self.t.append(msg.header.stamp.to_sec())
            self.pose.append((p.position.x, p.position.y, yaw_of(p.orientation)))
            self.twist.append((tw.linear.x, tw.angular.z))

    def twists(self):
        """[(stamp, (v, w))] in arrival order."""
        with self.lock:
            return list(zip(self.t, self.twist))

    def at(self, t, tol=0.02):
        import bisect
        with self.lock:
            if not self.t:
                return None
            i = bisect.bisect_left(self.t, t)
            best = None
            for j in (i - 1, i):
                if 0 <= j < len(self.t) and (best is None or abs(self.t[j] - t) < abs(self.t[best] - t)):
                    best = j
            if best is None or abs(self.t[best] - t) > tol:
                return None
            return self.pose[best]


class Line:
    def __init__(self, x0, y0, x1, y1):
        self.p = (x0, y0)
        n = math.hypot(x1 - x0, y1 - y0)
        self.d = ((x1 - x0) / n, (y1 - y0) / n)
        self.yaw = math.atan2(self.d[1], self.d[0])

    def offset(self, x, y):
        """Signed distance of (x, y) from the line, + left."""
        return self.d[0] * (y - self.p[1]) - self.d[1] * (x - self.p[0])


def rms(v):
    return math.sqrt(sum(e * e for e in v) / len(v)) if v else float("nan")


class Checker(unittest.TestCase):
    def test_checks(self):
        truth = Truth()
        line = Line(*rospy.get_param("~line", [0.0, 0.0, 1.0, 0.0]))
        width = rospy.get_param("~aisle_width", 1.2)
        frac = rospy.get_param("~nav_fraction", 1.0 / 3.0)
        duration = rospy.get_param("~duration", 15.0)
        wall_timeout = rospy.get_param("~wall_timeout", 120.0)
        checks = rospy.get_param("~checks")
        self.assertTrue(checks, "~checks is empty")
        rospy.Subscriber(rospy.get_param("~truth_topic", "/ground_truth/odom"), Odometry, truth.add, queue_size=1000)

        state = []
        for c in checks:
            kind = c["kind"]
            s = {"cfg": c, "msgs": []}
            if kind == "aisle":
                from composite_nav.msg import AisleObservation
                rospy.Subscriber(c["topic"], AisleObservation, lambda m, s=s: s["msgs"].append(m), queue_size=1000)
            elif kind == "pose":
                from geometry_msgs.msg import PoseWithCovarianceStamped
                rospy.Subscriber(c["topic"], PoseWithCovarianceStamped, lambda m, s=s: s["msgs"].append(m),
                                 queue_size=1000)
            elif kind == "tf_rate":
                from tf2_msgs.msg import TFMessage

                def on_tf(m, s=s, c=c):
                    for tr in m.transforms:
                        if tr.header.frame_id.lstrip("/") == c["parent"] and tr.child_frame_id.lstrip("/") == c["child"]:
                            s["msgs"].append(tr.header.stamp.to_sec())
                rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=1000)
            elif kind == "reconfigure":
                import roslib.message
                import rostopic
                s["done"] = False
                s["after"] = []
                typ = c.get("type") or rostopic.get_topic_type(c["topic"], blocking=False)[0]
                cls = roslib.message.get_message_class(typ) if typ else None
                if cls is None:
                    from composite_nav.msg import AisleObservation as cls  # the usual target
                rospy.Subscriber(c["topic"], cls, lambda m, s=s: s["msgs"].append(m), queue_size=1000)
            elif kind in ("cmd_vel", "stop"):
                from geometry_msgs.msg import Twist
                rospy.Subscriber(c["topic"], Twist,
                                 lambda m, s=s: s["msgs"].append((rospy.get_rostime().to_sec(), m)), queue_size=1000)
            elif kind == "state":
                from composite_nav.msg import FusionState

                # Timed by the nodelet's own stamp (the control step that made the statement),
                # not by this callback: a message of 10.6 s received at 10.7 s is not a
                # statement about [10.7, ...) (a late callback failed fusion_inputs once).
                def on_state(m, s=s):
                    t = m.header.stamp.to_sec()
                    s["msgs"].append((t if t > 0 else rospy.get_rostime().to_sec(), m))
                rospy.Subscriber(c["topic"], FusionState, on_state, queue_size=1000)
            elif kind in ("plugin", "param"):
                pass  # checked at the end
            elif kind == "rosout":
                from rosgraph_msgs.msg import Log

                def on_log(m, s=s):
                    if m.level >= Log.ERROR:
                        s["msgs"].append("%s: %s" % (m.name, m.msg))
                rospy.Subscriber("/rosout_agg", Log, on_log, queue_size=1000)
            elif kind == "dwell":
                from composite_nav.msg import FusionState
                from geometry_msgs.msg import Twist
                s["cmds"] = []
                rospy.Subscriber(c["fusion_topic"], FusionState,
                                 lambda m, s=s: s["msgs"].append((rospy.get_rostime().to_sec(), m.phase, m.valid)),
                                 queue_size=1000)
                rospy.Subscriber(c["cmd_topic"], Twist,
                                 lambda m, s=s: s["cmds"].append((rospy.get_rostime().to_sec(), m.linear.x)),
                                 queue_size=1000)
            elif kind == "replay":
                from composite_nav.msg import AisleObservation, FusionState, LocalizerStatus
                s["obs"], s["status"] = {}, {}
                rospy.Subscriber(c["observation_topic"], AisleObservation,
                                 lambda m, s=s: s["obs"].__setitem__(_key(m.header.stamp), m), queue_size=10000)
                rospy.Subscriber(c["status_topic"], LocalizerStatus,
                                 lambda m, s=s: s["status"].__setitem__(_key(m.header.stamp), m), queue_size=10000)
                rospy.Subscriber(c["fusion_topic"], FusionState, lambda m, s=s: s["msgs"].append(m), queue_size=10000)
            elif kind == "reach":
                pass  # ground truth only
            elif kind in ("fields", "unique_stamps"):
                rospy.Subscriber(c["topic"], self._msg_class(c["type"]),
                                 lambda m, s=s: s["msgs"].append((m.header.stamp.to_sec(), m)), queue_size=1000)
            elif kind == "cmd_steps":
                from geometry_msgs.msg import Twist
                rospy.Subscriber(c["topic"], Twist,
                                 lambda m, s=s: s["msgs"].append((rospy.get_rostime().to_sec(), m)), queue_size=1000)
            elif kind == "diagnostics":
                from diagnostic_msgs.msg import DiagnosticArray

                def on_diag(m, s=s, c=c):
                    for st in m.status:
                        if c["status"] in st.name:
                            s["last"] = {kv.key: kv.value for kv in st.values}
                s["last"] = None
                rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=100)
            elif kind == "log":
                from rosgraph_msgs.msg import Log
                rospy.Subscriber("/rosout", Log, lambda m, s=s: s["msgs"].append(m.msg), queue_size=1000)
            elif kind == "reconfigure_reject":
                s["done"] = False
                s["results"] = []
            elif kind == "time_jump":
                from rosgraph_msgs.msg import Clock
                s["jump"] = None
                s["last_clock"] = None
                s["lock"] = threading.Lock()

                def on_clock(m, s=s, c=c):
                    t = m.clock.to_sec()
                    with s["lock"]:
                        if s["jump"] is None and s["last_clock"] is not None and t < s["last_clock"] - c.get("min_back", 5.0):
                            s["jump"] = (time.time(), t)
                        s["last_clock"] = t

                def on_msg(m, s=s):
                    with s["lock"]:
                        s["msgs"].append((time.time(), m.header.stamp.to_sec(), m))
                rospy.Subscriber("/clock", Clock, on_clock, queue_size=1000)
                rospy.Subscriber(c["topic"], self._msg_class(c["type"]), on_msg, queue_size=1000)
            elif kind == "localizer_pose":
                from composite_nav.msg import LocalizerStatus
                s["truth"] = []
                s["lines"] = {"msgs": [-float("inf"), 0], "truth": [-float("inf"), 0]}  # newest stamp, line

                def timeline(key, t, s=s):
                    ln = s["lines"][key]
                    if t < ln[0] - 1.0:  # the clock went back: a new time line
                        ln[1] += 1
                        ln[0] = t
                    else:
                        ln[0] = max(ln[0], t)
                    return ln[1]

                def on_status(m, s=s):
                    t = m.header.stamp.to_sec()
                    s["msgs"].append((timeline("msgs", t), t, m))

                def on_truth(m, s=s):
                    t = m.header.stamp.to_sec()
                    p = m.pose.pose.position
                    s["truth"].append((timeline("truth", t), t, p.x, p.y))
                rospy.Subscriber(c["topic"], LocalizerStatus, on_status, queue_size=1000)
                rospy.Subscriber(c["truth_topic"], Odometry, on_truth, queue_size=1000)
            else:
                self.fail("unknown check kind %r" % kind)
            state.append(s)

        # Wait for the run: sim time from the first truth message.
        wall0 = time.time()
        t_first = None
        while not rospy.is_shutdown() and time.time() - wall0 < wall_timeout:
            if truth.t and t_first is None:
                # ~clock_origin: count from the same instant as other test nodes (e.g.
                # cut_relay.py), not from whenever the first ground truth arrived.
                t_first = rospy.get_param("~clock_origin", truth.t[0])
            if t_first is not None:
                now = truth.t[-1]
                for s in state:
                    c = s["cfg"]
                    if c["kind"] == "reconfigure" and not s["done"] and now - t_first >= c["at"]:
                        from dynamic_reconfigure.client import Client
                        Client(c["server"], timeout=10).update_configuration({c["param"]: c["value"]})
                        s["done"] = True
                        s["t_set"] = now
                    if c["kind"] == "reconfigure_reject" and not s["done"] and now - t_first >= c["at"]:
                        self.run_reconfigure_reject(c, s)
                        s["done"] = True
                if now - t_first >= duration:
                    break
            time.sleep(0.05)
        self.assertIsNotNone(t_first, "no ground truth received")

        for s in state:
            c, msgs = s["cfg"], s["msgs"]
            kind = c["kind"]
            if kind == "aisle":
                self.assertGreaterEqual(len(msgs), c.get("min_messages", 1), "too few %s" % c["topic"])
                valid = [m for m in msgs if m.valid]
                frac_valid = len(valid) / float(len(msgs))
                yaw_err, lat_err = [], []
                for m in valid:
                    g = truth.at(m.header.stamp.to_sec())
                    if g is None:
                        continue
                    edge = width / 2.0 if m.nav_line == 0 else -width / 2.0
                    line_off = edge - frac * width if m.nav_line == 0 else edge + frac * width
                    yaw_err.append(wrap(m.yaw_line - wrap(g[2] - line.yaw)))
                    lat_err.append(m.lateral_offset - (line.offset(g[0], g[1]) - line_off))
                yrms, lrms = math.degrees(rms(yaw_err)), rms(lat_err)
                worst = sorted(range(len(yaw_err)), key=lambda i: -abs(yaw_err[i]))[:3]
                rospy.loginfo("aisle worst yaw errors (deg): %s", [round(math.degrees(yaw_err[i]), 3) for i in worst])
                rospy.loginfo("aisle %s: %d msgs, valid %.3f, yaw RMSE %.3f deg, lateral RMSE %.4f m",
                              c["topic"], len(msgs), frac_valid, yrms, lrms)
                self.assertGreater(len(yaw_err), 0, "no observation matched the ground truth")
                self.assertGreaterEqual(frac_valid, c.get("min_valid_fraction", 0.0))
                self.assertLessEqual(yrms, c["max_yaw_rmse_deg"])
                self.assertLessEqual(lrms, c["max_lateral_rmse"])
                if "min_messages_after" in c:
                    late = [m for m in msgs if m.header.stamp.to_sec() - t_first > c["min_messages_after"]]
                    self.assertGreater(len(late), 0, "observations stopped before %.1f s" % c["min_messages_after"])
            elif kind == "pose":
                self.assertGreaterEqual(len(msgs), c.get("min_messages", 1), "too few %s" % c["topic"])
                pos_err, ct_err = [], []
                for m in msgs:
                    g = truth.at(m.header.stamp.to_sec(), tol=0.05)
                    if g is None:
                        continue
                    p = m.pose.pose.position
                    pos_err.append(math.hypot(p.x - g[0], p.y - g[1]))
                    ct_err.append(line.offset(p.x, p.y) - line.offset(g[0], g[1]))
                rospy.loginfo("pose %s: %d msgs, position RMSE %.4f m, cross-track RMSE %.4f m",
                              c["topic"], len(msgs), rms(pos_err), rms(ct_err))
                self.assertGreater(len(pos_err), 0, "no pose matched the ground truth")
                self.assertLessEqual(rms(pos_err), c["max_position_rmse"])
                self.assertLessEqual(rms(ct_err), c["max_cross_track_rmse"])
            elif kind == "tf_rate":
                span = (max(msgs) - min(msgs)) if len(msgs) > 1 else 0.0
                rate = (len(msgs) - 1) / span if span > 0 else 0.0
                rospy.loginfo("tf %s->%s: %d transforms, %.1f Hz", c["parent"], c["child"], len(msgs), rate)
                self.assertGreaterEqual(rate, c["min_rate"])
            elif kind == "reconfigure":
                self.assertTrue(s["done"], "reconfigure was never sent")
                # Allow 1 s for the change to reach the next frames.
                after = [m for m in msgs if m.header.stamp.to_sec() > s["t_set"] + 1.0]
                self.assertTrue(after, "no %s messages after the reconfigure" % c["topic"])
                got = [getattr(m, c["field"]) for m in after]
                rospy.loginfo("reconfigure %s=%s: %d msgs after, %s values %s", c["param"], c["value"], len(after),
                              c["field"], sorted(set(got)))
                self.assertTrue(all(v == c["expect"] for v in got), "%s not applied: %s" % (c["param"], set(got)))

            elif kind == "cmd_vel":
                self.check_cmd_vel(c, msgs, t_first)
            elif kind == "stop":
                self.check_stop(c, msgs, t_first, truth)
            elif kind == "state":
                self.check_state(c, msgs, t_first)
            elif kind == "reach":
                self.check_reach(c, truth, line)
            elif kind == "replay":
                self.check_replay(c, s)
            elif kind == "fields":
                self.check_fields(c, msgs, t_first)
            elif kind == "cmd_steps":
                self.check_cmd_steps(c, msgs, t_first)
            elif kind == "diagnostics":
                self.check_diagnostics(c, s)
            elif kind == "log":
                self.check_log(c, msgs)
            elif kind == "reconfigure_reject":
                self.check_reconfigure_reject(c, s)
            elif kind == "time_jump":
                self.check_time_jump(c, s)
            elif kind == "unique_stamps":
                self.check_unique_stamps(c, msgs, t_first)
            elif kind == "rosout":
                bad = [m for m in msgs if not any(i in m for i in c.get("ignore", []))]
                rospy.loginfo("rosout: %d error lines (%d ignored)", len(bad), len(msgs) - len(bad))
                self.assertLessEqual(len(bad), c.get("max_errors", 0), "error lines: %s" % bad[:5])
            elif kind == "dwell":
                self.check_dwell(c, s)
            elif kind == "param":
                self.assertEqual(rospy.get_param(c["name"], None), c["equals"], "parameter %s" % c["name"])
            elif kind == "localizer_pose":
                self.check_localizer_pose(c, s)
            elif kind == "plugin":
                import subprocess
                out = subprocess.run(["rospack", "plugins", "--attrib=plugin", c["base"]], capture_output=True,
                                     text=True).stdout
                self.assertIn(c["package"] + " ", out, "rospack plugins --attrib=plugin %s: %r" % (c["base"], out))

    @staticmethod
    def _window(msgs, t_first, w):
        return [m for (t, m) in msgs if w["from"] <= t - t_first < w["to"]]

    def check_cmd_vel(self, c, msgs, t_first):
        for w in c["windows"]:
            sel = self._window(msgs, t_first, w)
            span = w["to"] - w["from"]
            rate = len(sel) / span if span > 0 else 0.0
            vs = [m.linear.x for m in sel]
            ws = [abs(m.angular.z) for m in sel]
            rospy.loginfo("cmd_vel %s [%.1f, %.1f): %d msgs (%.1f Hz), v in [%s, %s], max |w| %s", c["topic"],
                          w["from"], w["to"], len(sel), rate, min(vs) if vs else None, max(vs) if vs else None,
                          max(ws) if ws else None)
            self.assertGreaterEqual(rate, w.get("min_rate", 0.0), "cmd_vel stopped coming in [%.1f, %.1f)"
                                    % (w["from"], w["to"]))
            if "min_v" in w:
                self.assertTrue(vs and min(vs) >= w["min_v"], "v below %.3f in [%.1f, %.1f): %s"
                                % (w["min_v"], w["from"], w["to"], min(vs) if vs else None))
            if "max_v" in w:
                self.assertTrue(not vs or max(vs) <= w["max_v"], "v above %.3f in [%.1f, %.1f): %s"
                                % (w["max_v"], w["from"], w["to"], max(vs) if vs else None))
            if "max_abs_w" in w:
                self.assertTrue(not ws or max(ws) <= w["max_abs_w"], "|w| above %.3f in [%.1f, %.1f)"
                                % (w["max_abs_w"], w["from"], w["to"]))

    def check_stop(self, c, msgs, t_first, truth):
        cut, within = c["cut_at"], c["stop_within"]
        max_v, max_w = c.get("max_v", 0.01), c.get("max_abs_w", 0.05)
        until = c.get("until", float("inf"))
        judge = c.get("judge", "command")
        self.assertIn(judge, ("command", "truth"), "stop: judge must be command or truth")
        cmds_after = [m for (t, m) in msgs if cut + within <= t - t_first < until]
        self.assertTrue(cmds_after, "no commands after the stop deadline (cmd_vel must keep coming)")
        if judge == "truth":
            speeds = [(t, tw[0], tw[1]) for (t, tw) in truth.twists()]
        else:
            speeds = [(t, m.linear.x, m.angular.z) for (t, m) in msgs]
        before = [v for (t, v, w) in speeds if t - t_first < cut]
        ramp = [v for (t, v, w) in speeds if cut <= t - t_first < cut + within]
        after = [(v, w) for (t, v, w) in speeds if cut + within <= t - t_first < until]
        v0 = before[-1] if before else 0.0
        n_ramp = len([v for v in ramp if max_v < abs(v) < abs(v0) - 1e-6])
        late = [(round(t - t_first, 3), v) for (t, v, w) in speeds
                if cut + within <= t - t_first < until and (abs(v) > max_v or abs(w) > max_w)]
        rospy.loginfo("stop %s (judged on %s): v before cut %.3f, %d ramp samples (%d intermediate), %d after, "
                      "max |v| after %s, over the bounds after the deadline: %s", c["topic"], judge, v0, len(ramp),
                      n_ramp, len(after), max([abs(v) for (v, w) in after]) if after else None, late[:5])
        self.assertTrue(after, "no %s samples after the stop deadline" % judge)
        self.assertFalse(late, "robot not stopped %.1f s after the cut" % within)
        self.assertGreaterEqual(n_ramp, c.get("min_ramp_msgs", 0), "speed did not ramp down (step to zero?)")

    def check_state(self, c, msgs, t_first):
        for w in c["windows"]:
            sel = self._window(msgs, t_first, w)
            field = w.get("field", "reason")
            vals = [getattr(m, field) for m in sel]
            if "contains" in w:
                ok = [w["contains"] in v for v in vals]
            else:
                ok = [v == w["equals"] for v in vals]
            frac = sum(ok) / float(len(ok)) if ok else 0.0
            rospy.loginfo("state %s [%.1f, %.1f): %d msgs, %s %s %r: %.2f (values %s)", c["topic"], w["from"],
                          w["to"], len(vals), field, "contains" if "contains" in w else "==",
                          w.get("contains", w.get("equals")), frac, sorted(set(map(str, vals)))[:5])
            self.assertTrue(vals, "no %s messages in [%.1f, %.1f)" % (c["topic"], w["from"], w["to"]))
            self.assertGreaterEqual(frac, w.get("min_fraction", 1.0), "%s in [%.1f, %.1f): %s"
                                    % (field, w["from"], w["to"], sorted(set(map(str, vals)))[:5]))

    def check_dwell(self, c, s):
        from composite_nav.msg import FusionState
        states = s["msgs"]
        dwell_s, since, windows = 0.0, None, []
        invalid = 0
        for (t, ph, valid), nxt in zip(states, states[1:] + [None]):
            if ph == FusionState.PHASE_DWELLING:
                invalid += int(not valid)
                since = t if since is None else since
                if nxt is not None:
                    dwell_s += nxt[0] - t
            elif since is not None:
                windows.append((since, t))
                since = None
        settle = c.get("settle_s", 0.5)
        moving = [(t, v) for t, v in s["cmds"] for a, b in windows if a + settle <= t < b and abs(v) > c.get("max_v", 0.01)]
        rospy.loginfo("dwell: %.1f s dwelling in %d stops, %d invalid fusion states, %d commands above max_v",
                      dwell_s, len(windows), invalid, len(moving))
        self.assertGreaterEqual(dwell_s, c["min_dwell_s"], "too little dwelling seen")
        self.assertEqual(invalid, 0, "the fused estimate went invalid while dwelling")
        self.assertFalse(moving, "moving while dwelling: %s" % moving[:5])

    def check_replay(self, c, s):
        from composite_nav import _core
        from composite_nav.nav import replay as rp
        # The fusion states up to now, then a moment for the inputs they used to arrive: each
        # topic has its own connection, so the state of the last step can be here before the
        # observation or estimate it was computed from (seen once in CI: "1 missing inputs").
        steps = list(s["msgs"])
        time.sleep(c.get("input_grace_s", 1.0))
        params = rp.navigation_params(rospy.get_param(c["fusion_node"]))
        route = _core.load_route_file(c["route_file"])
        res = rp.replay(params, route, dict(s["obs"]), dict(s["status"]), steps, c.get("tolerance", 1e-9))
        rospy.loginfo("replay %s: %s", c["fusion_topic"], res.summary())
        print("replay:", res.summary())
        self.assertGreaterEqual(res.steps, c.get("min_steps", 1), "too few fusion steps: " + res.summary())
        self.assertGreaterEqual(res.valid_steps, c.get("min_valid_steps", 1), "too few fused steps: " + res.summary())
        self.assertEqual(res.missing_inputs, 0, "inputs the fusion used were not received here: " + res.summary())
        self.assertIsNone(res.first_mismatch, "%s (%s)" % (res.first_mismatch, res.summary()))

    def check_reach(self, c, truth, line):
        with truth.lock:
            ts, poses = list(truth.t), list(truth.pose)
        self.assertTrue(ts, "no ground truth")
        t0 = ts[0]
        end, tol = c["along_end"], c.get("along_tol", 0.3)
        reached, worst, n, sq = None, 0.0, 0, 0.0
        for t, (x, y, _) in zip(ts, poses):
            along = line.d[0] * (x - line.p[0]) + line.d[1] * (y - line.p[1])
            if reached is None and along >= end - tol:
                reached = t - t0
            if c.get("along_from", 0.0) <= along <= end:
                e = line.offset(x, y) - c.get("line_offset", 0.0)
                worst = max(worst, abs(e))
                sq += e * e
                n += 1
        rmse = math.sqrt(sq / n) if n else float("nan")
        rospy.loginfo("reach: along_end %.2f reached at %s s (limit %.1f), max |lateral error| %.3f m, RMSE %.4f m "
                      "over %d samples", end, None if reached is None else round(reached, 2), c["by"], worst, rmse, n)
        self.assertIsNotNone(reached, "the aisle end was never reached")
        self.assertLessEqual(reached, c["by"], "reached the aisle end too late")
        self.assertGreater(n, 0)
        self.assertLessEqual(worst, c["max_lateral"], "left the lateral bound")
        if "max_lateral_rmse" in c:
            self.assertLessEqual(rmse, c["max_lateral_rmse"], "lateral RMSE %.4f m" % rmse)

    # ---------------------------------------------------------------- fault checks
    @staticmethod
    def _msg_class(typ):
        import roslib.message
        cls = roslib.message.get_message_class(typ)
        if cls is None:
            raise ValueError("unknown message type %r" % typ)
        return cls

    def _judge(self, w, vals, what):
        """Fraction of `vals` meeting the window's condition, and a description of it."""
        if "contains" in w:
            ok = [w["contains"] in str(v) for v in vals]
            cond = "contains %r" % w["contains"]
        elif "equals" in w:
            ok = [v == w["equals"] for v in vals]
            cond = "== %r" % w["equals"]
        elif "not_matches" in w:
            import re
            ok = [re.search(w["not_matches"], str(v)) is None for v in vals]
            cond = "does not match %r" % w["not_matches"]
        elif "min" in w or "max" in w:
            lo, hi = w.get("min", -float("inf")), w.get("max", float("inf"))
            xs = [abs(v) if w.get("abs") else v for v in vals]
            ok = [lo <= x <= hi for x in xs]  # NaN fails
            cond = "%sin [%s, %s]" % ("|value| " if w.get("abs") else "", lo, hi)
        else:
            return None, "count only"
        return (sum(ok) / float(len(ok)) if ok else 0.0), cond

    def _check_windows(self, c, sel_of, label):
        for w in c["windows"]:
            sel = sel_of(w)
            self.assertGreaterEqual(len(sel), w.get("min_messages", 1), "%s [%.1f, %.1f): %d messages"
                                    % (label, w["from"], w["to"], len(sel)))
            if "field" not in w:
                rospy.loginfo("%s [%.1f, %.1f): %d messages", label, w["from"], w["to"], len(sel))
                continue
            vals = [getattr(m, w["field"]) for m in sel]
            frac, cond = self._judge(w, vals, label)
            shown = sorted(set(map(str, vals)))[:5]
            rospy.loginfo("%s [%.1f, %.1f): %d msgs, %s %s: %s (values %s)", label, w["from"], w["to"], len(vals),
                          w["field"], cond, frac, shown)
            if frac is not None:
                self.assertGreaterEqual(frac, w.get("min_fraction", 1.0), "%s [%.1f, %.1f): %s %s fails: %s"
                                        % (label, w["from"], w["to"], w["field"], cond, shown))

    def check_fields(self, c, msgs, t_first):
        self._check_windows(c, lambda w: self._window(msgs, t_first, w), "fields %s" % c["topic"])

    def check_unique_stamps(self, c, msgs, t_first):
        stamps = [t for (t, m) in msgs if c["from"] <= t - t_first < c["to"]]
        dup = sorted({round(t - t_first, 6) for t in stamps if stamps.count(t) > 1})
        rospy.loginfo("unique_stamps %s [%.1f, %.1f): %d messages, repeated stamps %s", c["topic"], c["from"],
                      c["to"], len(stamps), dup)
        self.assertTrue(stamps, "no %s messages in [%.1f, %.1f)" % (c["topic"], c["from"], c["to"]))
        self.assertFalse(dup, "%s: stamps published more than once: %s" % (c["topic"], dup))

    def check_cmd_steps(self, c, msgs, t_first):
        for w in c["windows"]:
            sel = self._window(msgs, t_first, w)
            self.assertGreater(len(sel), 1, "cmd_steps %s: too few commands in [%.1f, %.1f)"
                               % (c["topic"], w["from"], w["to"]))
            dv = max(abs(b.linear.x - a.linear.x) for a, b in zip(sel, sel[1:]))
            dw = max(abs(b.angular.z - a.angular.z) for a, b in zip(sel, sel[1:]))
            rospy.loginfo("cmd_steps %s [%.1f, %.1f): %d msgs, largest step dv %s dw %s", c["topic"], w["from"],
                          w["to"], len(sel), dv, dw)
            if "max_dv" in w:
                self.assertLessEqual(dv, w["max_dv"], "v jumps by %s in [%.1f, %.1f)" % (dv, w["from"], w["to"]))
            if "max_dw" in w:
                self.assertLessEqual(dw, w["max_dw"], "w jumps by %s in [%.1f, %.1f)" % (dw, w["from"], w["to"]))

    def check_diagnostics(self, c, s):
        last = s["last"]
        self.assertIsNotNone(last, "no diagnostics status named like %r" % c["status"])
        rospy.loginfo("diagnostics %s: %s", c["status"], last)
        for key, n in c.get("at_least", {}).items():
            self.assertIn(key, last, "diagnostics %s: no key %r (keys %s)" % (c["status"], key, sorted(last)))
            self.assertGreaterEqual(float(last[key]), n, "diagnostics %s: %s = %s < %s"
                                    % (c["status"], key, last[key], n))
        for key, v in c.get("equals", {}).items():
            self.assertEqual(last.get(key), str(v), "diagnostics %s: %s" % (c["status"], key))

    def check_log(self, c, msgs):
        for texts in c.get("lines", []):
            hit = [m for m in msgs if all(t in m for t in texts)]
            rospy.loginfo("log %s: %s", texts, hit[:1])
            self.assertTrue(hit, "no /rosout line contains all of %s" % texts)
        for text in c.get("absent", []):
            hit = [m for m in msgs if text in m]
            self.assertFalse(hit, "/rosout has %r: %s" % (text, hit[:1]))

    def run_reconfigure_reject(self, c, s):
        from dynamic_reconfigure.client import Client
        client = Client(c["server"], timeout=10)
        before = client.get_configuration(timeout=10)
        for bad in c["bad"]:
            try:
                got = client.update_configuration(bad)
                s["results"].append(("bad", bad, {k: before[k] for k in bad}, {k: got.get(k) for k in bad}, None))
            except Exception as e:  # a server whose callback throws fails the service call
                s["results"].append(("bad", bad, None, None, repr(e)))
        try:
            got = client.update_configuration(c["then"])
            keys = set(c["then"]) | {k for bad in c["bad"] for k in bad}
            want = dict({k: before[k] for bad in c["bad"] for k in bad}, **c["then"])
            s["results"].append(("then", c["then"], want, {k: got.get(k) for k in keys}, None))
        except Exception as e:
            s["results"].append(("then", c["then"], None, None, repr(e)))

    def check_reconfigure_reject(self, c, s):
        self.assertTrue(s["done"], "reconfigure_reject was never run")
        for step, sent, want, got, err in s["results"]:
            rospy.loginfo("reconfigure_reject %s %s: sent %s, want %s, got %s, error %s", c["server"], step, sent,
                          want, got, err)
            self.assertIsNone(err, "%s: update %s failed: %s" % (c["server"], sent, err))
            for k, v in want.items():
                g = got[k]
                same = (g == v) or (isinstance(v, float) and isinstance(g, float) and abs(g - v) <= 1e-9 * max(1.0, abs(v)))
                self.assertTrue(same, "%s after %s update %s: %s = %r, want %r" % (c["server"], step, sent, k, g, v))

    def check_time_jump(self, c, s):
        with s["lock"]:
            jump, msgs = s["jump"], list(s["msgs"])
        self.assertIsNotNone(jump, "/clock never went back by %s s" % c.get("min_back", 5.0))
        wall, t_new = jump
        after = [(t, m) for (rx, t, m) in msgs if rx > wall]
        rospy.loginfo("time_jump: /clock went back to %.3f; %d %s messages after", t_new, len(after), c["topic"])
        self._check_windows(c, lambda w: [m for (t, m) in after if w["from"] <= t - t_new < w["to"]],
                            "time_jump %s" % c["topic"])


    def check_localizer_pose(self, c, s):
        msgs, truth = list(s["msgs"]), list(s["truth"])
        by_line = {}
        for (ln, t, x, y) in truth:
            by_line.setdefault(ln, []).append((t, x, y))
        for v in by_line.values():
            v.sort()

        def truth_at(ln, t, tol=0.05):
            import bisect
            v = by_line.get(ln, [])
            i = bisect.bisect_left(v, (t, -float("inf"), -float("inf")))
            best = min((v[j] for j in (i - 1, i) if 0 <= j < len(v)), key=lambda e: abs(e[0] - t), default=None)
            return best if best is not None and abs(best[0] - t) <= tol else None

        valid = [(ln, t, m) for (ln, t, m) in msgs if m.valid]
        bad_numbers = [round(t, 3) for (ln, t, m) in valid
                       if not all(math.isfinite(v) for v in [m.pose.x, m.pose.y, m.pose.theta] + list(m.covariance))]
        wrong, matched, worst, t_worst = [], 0, 0.0, None
        for (ln, t, m) in valid:
            if m.state != 2:
                continue
            g = truth_at(ln, t)
            if g is None:
                continue
            matched += 1
            e = math.hypot(m.pose.x - g[1], m.pose.y - g[2])
            if e > worst:
                worst, t_worst = e, t
            if e > c["max_tracking_error"]:
                wrong.append((round(t, 3), round(e, 3)))
        rospy.loginfo("localizer_pose %s: %d statuses, %d valid, %d time lines, %d Tracking matched to the truth, "
                      "worst error %.3f m (at %s), %d beyond %.2f m %s, non-finite %s", c["topic"], len(msgs),
                      len(valid), 1 + max([ln for (ln, t, m) in msgs], default=0), matched, worst, t_worst, len(wrong),
                      c["max_tracking_error"], wrong[:5], bad_numbers[:5])
        self.assertGreaterEqual(len(valid), c.get("min_valid", 1), "too few valid %s" % c["topic"])
        self.assertFalse(bad_numbers, "valid statuses with non-finite numbers at %s" % bad_numbers[:5])
        self.assertGreater(matched, 0, "no Tracking status matched the truth")
        self.assertFalse(wrong, "Tracking away from the truth (stamp, error): %s" % wrong[:5])
        ln, t, m = valid[-1]
        g = truth_at(ln, t)
        self.assertIsNotNone(g, "the last valid status has no truth")
        e = math.hypot(m.pose.x - g[1], m.pose.y - g[2])
        rospy.loginfo("localizer_pose: last valid status at %.3f: state %d, error %.3f m (%s)", t, m.state, e, m.reason)
        self.assertEqual(m.state, c.get("final_state", 2), "final state: %s" % m.reason)
        self.assertLessEqual(e, c["max_final_error"], "final error")

if __name__ == "__main__":
    rospy.init_node("composite_nav_checker")
    rostest.rosrun("composite_nav", "checker", Checker, sys.argv)
