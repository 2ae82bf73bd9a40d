"""The simulator: robot physics at 10 ms substeps, sensors on their own clocks.

Time: ``Simulator.t`` starts at 0.0 at reset (the bag writer and the live node add
their own t0).  Sensor k of rate f fires at t = k / f (k >= 1) with the pose
interpolated inside the substep, so stamps are exact multiples of the period.
Random streams: one ``numpy.random.SeedSequence(seed)`` spawns independent streams for
robot, odometry, IMU, laser, camera and trajectory, so changing e.g. the camera rate
does not change the laser noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterator, List, Optional, Tuple

import numpy as np

from composite_nav.tools.metrics import wrap_angle

from .camera import CameraModel, Renderer
from .laser import LaserModel, LaserSim
from .robot import DiffDrive, Imu, Odometry
from .scenario import RouteLeg, Scenario, load_scenario
from .world import export_map

SUBSTEP = 0.01  # s, physics substep (and ground-truth rate, 100 Hz)


@dataclass
class SimStep:
    t: float
    gt_pose: Tuple[float, float, float]
    odom_pose: Tuple[float, float, float]
    odom_twist: Tuple[float, float]
    image: Optional[np.ndarray] = None
    image_stamp: Optional[float] = None
    scan: Optional[np.ndarray] = None
    scan_stamp: Optional[float] = None
    imu_yaw_rate: Optional[float] = None
    gt_twist: Tuple[float, float] = (0.0, 0.0)
    images: List[Tuple[float, np.ndarray]] = field(default_factory=list)  # every frame due in the step
    scans: List[Tuple[float, np.ndarray]] = field(default_factory=list)
    scan_flags: Optional[np.ndarray] = None  # per beam of ``scan``: 0 ok, 1 mesh pass, 2 dropout, 3 phantom
    wet: bool = False  # robot on standing water at the end of the step
    collisions: int = 0  # substeps so far in which the footprint would have entered a cage row or wall


def _interp_pose(a, b, f):
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), wrap_angle(a[2] + f * wrap_angle(b[2] - a[2])))


class Simulator:
    def __init__(self, scenario, seed: int = 0, render: bool = True):
        if isinstance(scenario, str):
            scenario = load_scenario(scenario)
        self.scenario: Scenario = scenario
        self.world = scenario.world
        self.seed = int(seed)
        ss = np.random.SeedSequence(self.seed)
        r_robot, r_odom, r_imu, r_laser, r_cam, r_traj = [np.random.default_rng(s) for s in ss.spawn(6)]
        self.traj_rng = r_traj
        self.robot = DiffDrive(scenario.robot, r_robot)
        self.collisions = 0
        self.odometry = Odometry(scenario.odom, r_odom)
        self.imu = Imu(scenario.imu, r_imu)
        self.laser_sim = LaserSim(self.world, scenario.laser, scenario.water, r_laser)
        self.camera: CameraModel = CameraModel.from_params(scenario.camera)
        self.laser: LaserModel = self.laser_sim.model
        self._render_enabled = bool(render)
        self._renderer: Optional[Renderer] = None
        self._cam_rng = r_cam
        if render:
            self._renderer = Renderer(self.world, scenario.camera, scenario.lighting, scenario.glare,
                                      scenario.water, r_cam)
        if scenario.water.enabled:
            self._wet_mask = self.world.water_mask(0.05, scenario.water.zones)
        else:
            self._wet_mask = None
        self.reset()

    # ------------------------------------------------------------------ API
    @property
    def route(self) -> List[RouteLeg]:
        return self.scenario.route

    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(self.world, self.scenario.camera, self.scenario.lighting,
                                      self.scenario.glare, self.scenario.water, self._cam_rng)
        return self._renderer

    def map_yaml(self, out_dir: str) -> str:
        return export_map(self.world, out_dir)

    def is_wet(self, x: float, y: float) -> bool:
        m = self._wet_mask
        if m is None:
            return False
        i, j = int(y / 0.05), int(x / 0.05)
        return 0 <= i < m.shape[0] and 0 <= j < m.shape[1] and bool(m[i, j])

    def reset(self, pose=None) -> SimStep:
        if pose is None:
            pose = self.scenario.start_pose
        self.robot.reset(pose)
        self.odometry.reset()
        self.t = 0.0
        self._k_cam = 1
        self._k_scan = 1
        self._last_frame_t = None
        self._w_true = 0.0
        self.collisions = 0
        return self._snapshot()

    def render_camera(self, pose, dt: Optional[float] = None) -> np.ndarray:
        """BGR uint8 frame for a map pose (advances the auto exposure by dt, default 1/rate)."""
        return self.renderer.render(pose, dt)

    def cast_scan(self, pose) -> np.ndarray:
        """float32 ranges (inf = no return) for a map pose, with the full error model."""
        return self.laser_sim.scan(pose)

    def true_scan(self, pose) -> np.ndarray:
        """Noise-free plan-view ranges (no mesh pass, no water effects)."""
        r = self.laser_sim.true_ranges(pose)[0]
        m = self.laser
        return np.where((r < m.range_min) | (r > m.range_max), np.inf, r).astype(np.float32)

    def collides(self, pose) -> bool:
        """Does the robot's footprint circle at ``pose`` overlap a cage row or leave the house?"""
        r = self.scenario.robot.footprint_radius
        if r <= 0:
            return False
        return self.world.circle_blocked(float(pose[0]), float(pose[1]), r)

    def _snapshot(self) -> SimStep:
        return SimStep(self.t, self.robot.pose, self.odometry.pose, self.odometry.twist,
                       gt_twist=(self.robot.v, self._w_true),
                       wet=self.is_wet(self.robot.pose[0], self.robot.pose[1]), collisions=self.collisions)

    def step(self, v_cmd: float, w_cmd: float, dt: float) -> SimStep:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError("dt must be > 0")
        n = max(1, int(math.ceil(dt / SUBSTEP - 1e-9)))
        h = dt / n
        cam_rate = self.scenario.camera.rate
        scan_rate = self.scenario.laser.rate
        images: List[Tuple[float, np.ndarray]] = []
        scans: List[Tuple[float, np.ndarray]] = []
        flags = None
        for _ in range(n):
            p0 = self.robot.pose
            t0 = self.t
            wet = self.is_wet(p0[0], p0[1])
            v, w = self.robot.step(v_cmd, w_cmd, h, wet)
            if self.collides(self.robot.pose) and not self.collides(p0):
                # The sim used to let a lost robot drive through the cage rows; now it stops
                # at the row like a real one would (bumper), and the run can count it.
                self.robot.stop(p0)
                v = w = 0.0
                self.collisions += 1
            self._w_true = w
            self.odometry.step(v, w, h, wet)
            t1 = t0 + h
            p1 = self.robot.pose
            # sensors due in (t0, t1]
            while self._k_scan / scan_rate <= t1 + 1e-9:
                ts = self._k_scan / scan_rate
                scans.append((ts, self.laser_sim.scan(_interp_pose(p0, p1, (ts - t0) / h))))
                flags = self.laser_sim.last_flags
                self._k_scan += 1
            while self._render_enabled and self._k_cam / cam_rate <= t1 + 1e-9:
                tc = self._k_cam / cam_rate
                dtf = (tc - self._last_frame_t) if self._last_frame_t is not None else 1.0 / cam_rate
                images.append((tc, self.renderer.render(_interp_pose(p0, p1, (tc - t0) / h), dtf)))
                self._last_frame_t = tc
                self._k_cam += 1
            self.t = t1
        out = self._snapshot()
        out.imu_yaw_rate = self.imu.yaw_rate(self._w_true) if self.scenario.imu.enabled else None
        out.images, out.scans = images, scans
        if images:
            out.image_stamp, out.image = images[-1]
        if scans:
            out.scan_stamp, out.scan = scans[-1]
            out.scan_flags = flags
        return out


# ----------------------------------------------------------------------------- scripted runs

def _band_limited(rng: np.random.Generator, s: np.ndarray, wl_min: float, wl_max: float, n: int = 6) -> np.ndarray:
    out = np.zeros_like(s)
    for _ in range(n):
        wl = rng.uniform(wl_min, wl_max)
        out += rng.normal() * np.sin(2 * math.pi * s / wl + rng.uniform(0, 2 * math.pi))
    m = np.max(np.abs(out)) if out.size else 0.0
    return out / m if m > 0 else out


def reference_path(sc: Scenario, rng: np.random.Generator, ds: float = 0.02):
    """Dense (N, 2) reference path along the route legs with the lateral wobble applied on
    legs (joined through the cross aisle between legs), plus per-point leg index (-1 on joins)."""
    tp = sc.trajectory
    pts: List[np.ndarray] = []
    leg_of: List[np.ndarray] = []
    for i, leg in enumerate(sc.route):
        L = leg.length
        s = np.arange(0.0, L + 1e-9, ds)
        a_sin = (1.0 - tp.random_fraction) * tp.lateral_amplitude
        a_rnd = tp.random_fraction * tp.lateral_amplitude
        phase = rng.uniform(0, 2 * math.pi)
        lat = a_sin * np.sin(2 * math.pi * s / tp.wavelength + phase) + \
            a_rnd * _band_limited(rng, s, 0.7 * tp.wavelength, 2.0 * tp.wavelength)
        lat -= lat[0]  # start on the line
        slope = np.gradient(lat, ds) if s.size > 2 else np.zeros_like(s)
        mx = np.max(np.abs(slope)) if slope.size else 0.0
        lim = math.tan(math.radians(tp.max_heading_deg))
        if mx > lim > 0:
            lat *= lim / mx
        if np.max(np.abs(lat)) > tp.lateral_amplitude > 0:
            lat *= tp.lateral_amplitude / np.max(np.abs(lat))
        # fade the wobble in over the first metre so the start pose is on the line and aligned
        lat *= np.clip(s / 1.0, 0, 1)
        d = leg.direction
        e = np.array([math.cos(d), math.sin(d)])
        nrm = np.array([-e[1], e[0]])
        base = np.array(leg.start) + s[:, None] * e[None, :]
        seg = base + lat[:, None] * nrm[None, :]
        if pts:
            # join from the previous end to this start through the cross aisle nearest both
            prev = pts[-1][-1]
            start = seg[0]
            xm = 0.5 * (prev[0] + start[0])
            if sc.world.cross_aisles:
                xm = min((0.5 * (a + b) for a, b in sc.world.cross_aisles), key=lambda c: abs(c - xm))
            way = [prev, np.array([xm, prev[1]]), np.array([xm, start[1]]), start]
            jp = []
            for a, b in zip(way, way[1:]):
                n = max(2, int(np.linalg.norm(b - a) / ds))
                jp.append(a[None, :] + np.linspace(0, 1, n, endpoint=False)[:, None] * (b - a)[None, :])
            j = np.concatenate(jp)[1:]
            pts.append(j)
            leg_of.append(np.full(len(j), -1))
        pts.append(seg)
        leg_of.append(np.full(len(seg), i))
    return np.concatenate(pts), np.concatenate(leg_of)


class OpenLoopRun:
    """Iterator of SimStep for the scripted wobble trajectory (``open_loop_run``).

    The driver is a pure-pursuit follower of a seeded reference path, fed with the true
    pose (it stands in for a perfect human/teleop driver; it never sees sensor data).
    """

    def __init__(self, sc, seed: int = 0, duration: Optional[float] = None, length: Optional[float] = None,
                 dt: float = SUBSTEP, render: bool = True, sim: Optional[Simulator] = None):
        if isinstance(sc, str):
            sc = load_scenario(sc)
        self.sc = sc
        self.sim = sim if sim is not None else Simulator(sc, seed=seed, render=render)
        self.sim.reset()
        self.path, self.path_leg = reference_path(sc, self.sim.traj_rng)
        self.duration = duration
        self.length = length
        self.dt = dt
        self._idx = 0
        self._dist = 0.0
        self._last = self.sim.robot.pose
        self.done = False
        self.arrived = False

    def __iter__(self) -> Iterator[SimStep]:
        return self

    def command(self) -> Tuple[float, float]:
        tp = self.sc.trajectory
        x, y, th = self.sim.robot.pose
        P = self.path
        # advance the progress index (monotonic) to the nearest point ahead
        hi = min(len(P), self._idx + 200)
        d2 = (P[self._idx:hi, 0] - x) ** 2 + (P[self._idx:hi, 1] - y) ** 2
        self._idx += int(np.argmin(d2))
        # look-ahead target
        j = self._idx
        while j < len(P) - 1 and math.hypot(P[j, 0] - x, P[j, 1] - y) < tp.lookahead:
            j += 1
        tx, ty = P[j]
        remaining = (len(P) - 1 - self._idx) * 0.02
        alpha = wrap_angle(math.atan2(ty - y, tx - x) - th)
        if j >= len(P) - 1 and math.hypot(tx - x, ty - y) < 0.1:
            self.arrived = True
            return 0.0, 0.0
        if abs(alpha) > math.radians(50):
            return 0.0, math.copysign(0.8, alpha)
        v = min(tp.speed, max(0.05, remaining * 1.0))
        ld = max(math.hypot(tx - x, ty - y), 1e-3)
        w = tp.gt_gain * 2.0 * v * math.sin(alpha) / ld
        return v, w

    def __next__(self) -> SimStep:
        if self.done:
            raise StopIteration
        if self.duration is not None and self.sim.t >= self.duration - 1e-9:
            self.done = True
            raise StopIteration
        if self.length is not None and self._dist >= self.length:
            self.done = True
            raise StopIteration
        v, w = self.command()
        if self.duration is None and self.length is None and self.arrived:
            self.done = True
            raise StopIteration
        out = self.sim.step(v, w, self.dt)
        p = out.gt_pose
        self._dist += math.hypot(p[0] - self._last[0], p[1] - self._last[1])
        self._last = p
        return out


def open_loop_run(sc, seed: int = 0, duration: Optional[float] = None, length: Optional[float] = None,
                  dt: float = SUBSTEP, render: bool = True) -> OpenLoopRun:
    """Scripted straight run(s) along the scenario's nav line(s) with heading wobble.

    Stops after ``duration`` s of sim time, ``length`` m driven, or at the route's end.
    """
    return OpenLoopRun(sc, seed=seed, duration=duration, length=length, dt=dt, render=render)
