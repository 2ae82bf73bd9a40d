"""Renderer geometry against the pinhole + mounting model of CONVENTIONS.md."""
import math
import os
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "src"))
from composite_nav.sim import Simulator, load_scenario  # noqa: E402

CLEAN = {"camera.noise_std": 0.0, "camera.shot_noise": 0.0, "camera.bloom_strength": 0.0}


@pytest.fixture(scope="module")
def clean_sim():
    return Simulator(load_scenario("nominal", overrides=CLEAN), seed=0)


def to_base(pose, pts):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(pts, float) - [x, y]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def image_line(sim, pose, y_edge):
    """Homogeneous image line of the floor line y = y_edge (map), via the floor homography."""
    H = sim.camera.floor_homography()
    pb = to_base(pose, [[pose[0] + 2.0, y_edge], [pose[0] + 12.0, y_edge]])
    p = [H @ np.array([q[0], q[1], 1.0]) for q in pb]
    return np.cross(p[0], p[1])


def test_camera_model_defaults(clean_sim):
    cam = clean_sim.camera
    assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == (640, 480, 554.3, 554.3, 319.5, 239.5)
    assert (cam.cam_x, cam.cam_y, cam.cam_z, cam.cam_pitch, cam.cam_roll) == (0.2, 0.0, 0.5, 0.4, 0.0)
    assert math.degrees(2 * math.atan(cam.cx / cam.fx)) == pytest.approx(60.0, abs=1.0)
    # the homography and the generic projection agree; positive pitch looks down
    pts = np.array([[1.0, 0.3, 0.0], [3.0, -0.5, 0.0], [6.0, 0.0, 0.0]])
    uv, ok = cam.project_base(pts)
    H = cam.floor_homography()
    for p, q in zip(pts, uv):
        h = H @ [p[0], p[1], 1.0]
        assert h[:2] / h[2] == pytest.approx(q, abs=1e-9)
    assert ok.all() and uv[2, 0] == pytest.approx(cam.cx)
    # pitch 0.4 rad down: the floor 0.8 m ahead of the camera (depression 32 deg) is below the image
    # centre, 5.8 m ahead (4.9 deg) above it
    assert uv[0, 1] > cam.cy > uv[2, 1]
    assert uv[0, 0] < cam.cx  # a point to the left (+y) appears left in the image


@pytest.mark.parametrize("pose_off", [(6.0, 0.0, 0.0), (9.3, 0.12, 0.05), (12.0, -0.15, -0.06)])
def test_aisle_edges_land_on_projected_lines(clean_sim, pose_off):
    sim = clean_sim
    a = sim.world.aisles[1]
    pose = (pose_off[0], a.y_c + pose_off[1], pose_off[2])
    img = sim.render_camera(pose).astype(np.float64).mean(axis=2)
    checked = 0
    for y_edge, side in ((a.y_max, "left"), (a.y_min, "right")):
        l = image_line(sim, pose, y_edge)
        for v in range(90, 480, 20):
            u = -(l[1] * v + l[2]) / l[0]
            if not 8 <= u <= sim.camera.width - 9:
                continue
            lo, hi = int(u) - 6, int(u) + 7
            prof = img[v, lo:hi + 1]
            g = np.diff(prof)  # g[i] = I[lo+i+1] - I[lo+i]
            i = int(np.argmax(g if side == "left" else -g))  # floor (bright) is towards the aisle centre
            found = lo + i + 0.5
            assert abs(found - u) <= 2.0, (side, v, u, found, prof)
            assert abs(g[i]) > 20  # a real edge, not noise
            checked += 1
    assert checked >= 6


def test_floor_brighter_than_cages_and_render_time(clean_sim):
    sim = Simulator(load_scenario("nominal"), seed=3)
    a = sim.world.aisles[1]
    pose = (8.0, a.y_c, 0.0)
    img = sim.render_camera(pose)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    grey = img.mean(axis=2)
    assert grey[400:, 280:360].mean() > 1.5 * grey[150:260, :40].mean()  # floor vs left cage base
    ts = []
    for k in range(8):
        t = time.perf_counter()
        sim.render_camera((pose[0] + 0.05 * k, pose[1], 0.01 * k))
        ts.append(time.perf_counter() - t)
    med = float(np.median(ts))
    print("render 640x480: median %.1f ms" % (1e3 * med))
    assert med < 0.15  # target is 40 ms on an idle core; loose bound for a loaded CI machine
