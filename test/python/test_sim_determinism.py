"""Same seed -> identical sensor data; different seed -> different noise; scripted runs behave."""
import hashlib
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator, load_scenario, open_loop_run  # noqa: E402
from composite_nav.tools.metrics import wrap_angle  # noqa: E402


def run(seed, name="waterlogged", steps=40):
    sim = Simulator(load_scenario(name), seed=seed)
    h = hashlib.sha256()
    gt = []
    for k in range(steps):
        st = sim.step(0.4, 0.05 * math.sin(k / 10.0), 0.01)
        for _, im in st.images:
            h.update(im.tobytes())
        for _, sc in st.scans:
            h.update(sc.tobytes())
        h.update(np.array(st.odom_pose + st.odom_twist).tobytes())
        gt.append(st.gt_pose)
    return h.hexdigest(), np.array(gt)


def test_same_seed_identical_different_seed_differs():
    a, ga = run(0)
    b, gb = run(0)
    c, gc = run(1)
    assert a == b and np.array_equal(ga, gb)
    assert a != c


def test_render_and_scan_are_seed_dependent_only_in_noise():
    s0 = Simulator(load_scenario("nominal"), seed=0)
    s1 = Simulator(load_scenario("nominal"), seed=1)
    pose = (7.0, s0.route[0].line_y, 0.02)
    i0, i1 = s0.render_camera(pose).astype(int), s1.render_camera(pose).astype(int)
    d = i0 - i1
    assert np.abs(d).max() > 0 and abs(d.mean()) < 1.0 and d.std() < 8.0  # noise only
    assert np.array_equal(s0.true_scan(pose), s1.true_scan(pose))
    assert not np.array_equal(s0.cast_scan(pose), s1.cast_scan(pose))


def test_open_loop_wobble_stays_near_the_line():
    run_ = open_loop_run(load_scenario("nominal"), seed=4, length=10.0, render=False)
    leg = run_.sim.route[0]
    lat, head, v = [], [], []
    for st in run_:
        x, y, yaw = st.gt_pose
        lat.append(leg.lateral_offset(x, y))
        head.append(wrap_angle(yaw - leg.direction))
        v.append(st.gt_twist[0])
    lat, head = np.array(lat), np.degrees(np.array(head))
    assert run_.sim.robot.pose[0] - leg.start[0] > 9.5
    assert np.abs(lat).max() < 0.065 and np.abs(lat).max() > 0.01
    assert np.abs(head).max() < 4.0 and np.abs(head).max() > 0.5
    assert abs(np.median(v[len(v) // 4:]) - 0.4) < 0.02


def test_mixed_house_route_through_the_cross_aisle():
    sc = load_scenario("mixed_house")
    run_ = open_loop_run(sc, seed=0, render=False)
    boxes = [(r.x_min, r.x_max, r.y_min, r.y_max) for r in sc.world.rows]
    last = None
    for st in run_:
        x, y, _ = st.gt_pose
        assert not any(b[0] < x < b[1] and b[2] < y < b[3] for b in boxes)
        last = st
        assert st.t < 200
    end = sc.route[-1].end
    assert math.hypot(last.gt_pose[0] - end[0], last.gt_pose[1] - end[1]) < 0.3


def test_wet_yaw_disturbance_draws_do_not_depend_on_the_wet_history():
    """Step k of a seed gets the same disturbance draw whatever floor the robot was on.

    Two closed-loop runs of one seed in different modes spend different times on dry floor;
    if the wet-floor disturbance drew only while wet, the later run would meet a shifted
    stream and the mode comparison would compare realisations instead of modes.
    """
    from composite_nav.sim.params import RobotParams
    from composite_nav.sim.robot import DiffDrive

    p = RobotParams(wet_yaw_disturbance=0.05)
    n = 60
    a = DiffDrive(p, np.random.default_rng(7))
    b = DiffDrive(p, np.random.default_rng(7))
    for k in range(n):
        a.step(0.4, 0.0, 0.02, wet=k >= 10)  # wet after 10 dry steps
        b.step(0.4, 0.0, 0.02, wet=k >= 35)  # wet after 35 dry steps
    # Both consumed the same number of draws: the next draws coincide.
    assert a.rng.standard_normal() == b.rng.standard_normal()
    # And the wet stretch did disturb the yaw (the draws are used, not just discarded).
    assert abs(a.pose[2]) > 1e-4 and abs(a.pose[2] - b.pose[2]) > 1e-5
    c = DiffDrive(RobotParams(wet_yaw_disturbance=0.0), np.random.default_rng(7))
    for k in range(n):
        c.step(0.4, 0.0, 0.02, wet=True)
    assert c.pose[2] == 0.0
