"""Parameter groups of the poultry-house simulator (no ROS, Python >= 3.8).

Every disturbance magnitude is a field here, with its default at the declaration;
scenario YAML files override fields by name.  ``from_dict`` rejects unknown keys and
``validate`` rejects out-of-range values (no silent clamping), so a typo in a
scenario file fails loudly instead of running the nominal case.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List


class SimConfigError(ValueError):
    """A world or scenario file (or an override) is malformed or out of range."""


def _from_dict(cls, data: Dict[str, Any], where: str):
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SimConfigError("%s: expected a mapping, got %r" % (where, type(data).__name__))
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise SimConfigError("%s: unknown key(s) %s (known: %s)" % (where, unknown, sorted(names)))
    obj = cls(**data)
    obj.validate(where)
    return obj


def _check(cond: bool, where: str, msg: str) -> None:
    if not cond:
        raise SimConfigError("%s: %s" % (where, msg))


class _Group:
    @classmethod
    def from_dict(cls, data, where=None):
        return _from_dict(cls, data, where or cls.__name__)

    def validate(self, where: str) -> None:  # overridden where there is something to check
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise SimConfigError("%s.%s must be finite" % (where, f.name))

    def to_dict(self) -> Dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class RobotParams(_Group):
    """Jackal-like differential drive (true motion)."""

    max_v: float = 2.0  # m/s, Jackal top speed
    max_w: float = 4.0  # rad/s
    max_acc: float = 1.5  # m/s^2
    max_w_acc: float = 4.0  # rad/s^2
    wet_yaw_disturbance: float = 0.0  # rad/s (1 sigma, slow random walk) of real yaw rate on water
    footprint_radius: float = 0.22  # m, collision circle (Jackal 0.43 m wide; 0 = no collisions)

    def validate(self, where):
        super().validate(where)
        _check(self.footprint_radius >= 0, where, "footprint_radius must be >= 0")
        for n in ("max_v", "max_w", "max_acc", "max_w_acc"):
            _check(getattr(self, n) > 0, where, "%s must be > 0" % n)
        _check(self.wet_yaw_disturbance >= 0, where, "wet_yaw_disturbance must be >= 0")


@dataclass
class OdomParams(_Group):
    """Wheel odometry errors. Per-run constants are drawn once from the seed."""

    rate: float = 50.0  # Hz, /odom and /tf
    v_scale_std: float = 0.01  # per-run scale error of v (1 sigma, fraction)
    w_scale_std: float = 0.03  # per-run scale error of w (skid steer over-reports turns)
    yaw_drift_std: float = 0.002  # per-run constant yaw-rate bias, rad/s (1 sigma)
    v_noise: float = 0.01  # m/s white noise per 10 ms substep (1 sigma)
    w_noise: float = 0.01  # rad/s white noise per substep (1 sigma)
    wet_slip_scale: float = 4.0  # multiplies scale errors, drift and noise while on water
    wet_v_slip: float = 0.03  # extra fractional over-report of v while on water (wheel spin)

    def validate(self, where):
        super().validate(where)
        _check(self.rate > 0, where, "rate must be > 0")
        for f in dataclasses.fields(self):
            _check(getattr(self, f.name) >= 0, where, "%s must be >= 0" % f.name)


@dataclass
class ImuParams(_Group):
    enabled: bool = True
    noise_std: float = 0.002  # rad/s white noise (1 sigma)
    bias_std: float = 0.001  # rad/s per-run constant bias (1 sigma)

    def validate(self, where):
        super().validate(where)
        _check(self.noise_std >= 0 and self.bias_std >= 0, where, "std must be >= 0")


@dataclass
class LaserParams(_Group):
    """SICK LMS111 (datasheet: 270 deg, 0.5 deg, 25/50 Hz, 0.5-20 m, 12 mm, +-30 mm)."""

    rate: float = 25.0
    angle_min: float = -3.0 * math.pi / 4.0
    angle_increment_deg: float = 0.5
    n_beams: int = 541
    range_min: float = 0.5
    range_max: float = 20.0
    x: float = 0.12
    y: float = 0.0
    z: float = 0.38
    noise_std: float = 0.012  # m, statistical error (1 sigma)
    bias_max: float = 0.03  # m, per-run systematic bias drawn uniformly in [-bias_max, bias_max]
    bias: float = float("nan")  # m, fixed bias instead of a drawn one (nan = draw)
    mesh_pass_prob: float = 0.12  # fraction of beams on a wire-mesh face that pass into the cage
    mesh_depth_mean: float = 0.35  # m, mean extra depth of a passing beam (exponential, <= row depth)

    def validate(self, where):
        for n in ("rate", "angle_increment_deg", "range_min", "range_max", "noise_std", "bias_max",
                  "mesh_depth_mean"):
            v = getattr(self, n)
            _check(math.isfinite(v) and v >= 0, where, "%s must be finite and >= 0" % n)
        _check(self.rate > 0 and self.angle_increment_deg > 0, where, "rate and increment must be > 0")
        _check(self.n_beams >= 2, where, "n_beams must be >= 2")
        _check(self.range_max > self.range_min, where, "range_max must exceed range_min")
        _check(0.0 <= self.mesh_pass_prob <= 1.0, where, "mesh_pass_prob must be in [0, 1]")


@dataclass
class CameraParams(_Group):
    """Orbbec Astra Pro colour stream, pinhole per CONVENTIONS.md."""

    rate: float = 30.0
    width: int = 640
    height: int = 480
    fx: float = 554.3
    fy: float = 554.3
    cx: float = 319.5
    cy: float = 239.5
    cam_x: float = 0.20
    cam_y: float = 0.0
    cam_z: float = 0.50
    cam_pitch: float = 0.40
    cam_roll: float = 0.0
    noise_std: float = 2.0  # DN read noise (1 sigma)
    shot_noise: float = 0.08  # DN^2 per DN of signal (variance grows with brightness)
    ae_target: float = 105.0  # DN, auto-exposure target of the frame mean
    ae_tau: float = 0.6  # s, first-order lag of the auto exposure (0 = instantaneous)
    # Limited exposure range (DN per unit radiance; the nominal aisle converges near 140):
    # a frame with sun patches cannot be darkened below ae_min_gain, so the patches clip.
    ae_min_gain: float = 80.0
    ae_max_gain: float = 600.0
    vignetting: float = 0.25  # relative fall-off at the image corners
    bloom_threshold: float = 230.0  # DN, signal above this bleeds into neighbours
    bloom_strength: float = 0.7
    bloom_sigma: float = 10.0  # px
    horizontal_samples: int = 2048  # angular samples of the per-frame plan-view cast

    def validate(self, where):
        super().validate(where)
        _check(self.rate > 0, where, "rate must be > 0")
        _check(self.width > 0 and self.height > 0, where, "image size must be > 0")
        _check(self.fx > 0 and self.fy > 0, where, "focal lengths must be > 0")
        _check(self.cam_z > 0.05, where, "cam_z must be above the floor")
        _check(0.0 <= self.ae_tau, where, "ae_tau must be >= 0")
        _check(0 < self.ae_min_gain <= self.ae_max_gain, where, "0 < ae_min_gain <= ae_max_gain")
        _check(self.noise_std >= 0 and self.shot_noise >= 0, where, "noise must be >= 0")
        _check(self.horizontal_samples >= 64, where, "horizontal_samples must be >= 64")


@dataclass
class LightingParams(_Group):
    ambient: float = 0.22  # irradiance from inter-reflections, relative to a lamp's peak
    lamp_intensity: float = 1.0  # scales every ceiling lamp
    lamp_radiance: float = 6.0  # radiance of the lamp itself (seen directly or in puddles)

    def validate(self, where):
        super().validate(where)
        _check(self.ambient >= 0 and self.lamp_intensity >= 0 and self.lamp_radiance >= 0,
               where, "lighting values must be >= 0")


@dataclass
class GlareParams(_Group):
    """Window sunlight. intensity 0 = overcast (no sun patches)."""

    intensity: float = 0.0  # sun irradiance through glass, relative to a lamp's peak floor irradiance
    cage_transmittance: float = 0.45  # fraction of sunlight passing through one cage row
    dapple: float = 0.3  # relative modulation of sunlight by mesh and birds (0 = uniform)
    penumbra: float = 0.05  # m, blur of the sun-patch edges
    sky_radiance: float = 4.0  # radiance of a window seen directly, relative units

    def validate(self, where):
        super().validate(where)
        _check(self.intensity >= 0, where, "intensity must be >= 0")
        _check(0.0 <= self.cage_transmittance <= 1.0, where, "cage_transmittance must be in [0, 1]")
        _check(0.0 <= self.dapple <= 1.0, where, "dapple must be in [0, 1]")
        _check(self.penumbra >= 0 and self.sky_radiance >= 0, where, "must be >= 0")


@dataclass
class WaterParams(_Group):
    """Standing water. Zones come from the world file; this selects and scales them."""

    enabled: bool = False
    zones: List[str] = field(default_factory=list)  # name prefixes of world water zones ([] = all)
    dropout_prob: float = 0.25  # P(no return) for a beam whose ground track crosses water
    phantom_prob: float = 0.45  # P(mirrored longer return) for such a beam
    phantom_extra_mean: float = 0.3  # m, mean extra path of a phantom (mirror) return
    phantom_extra_std: float = 0.08  # m
    footprint_length: float = 0.8  # m of floor in front of the hit point where water matters
    footprint_min: float = 0.3  # m, floor closer to the sensor than this never matters
    max_affect_range: float = 10.0  # m, hits farther away are not affected
    reflectance_scale: float = 1.0  # scales the Fresnel reflectance of the water surface
    wet_albedo_scale: float = 0.65  # floor albedo factor under water (wet concrete is darker)

    def validate(self, where):
        super().validate(where)
        _check(0.0 <= self.dropout_prob <= 1.0 and 0.0 <= self.phantom_prob <= 1.0, where,
               "probabilities must be in [0, 1]")
        _check(self.dropout_prob + self.phantom_prob <= 1.0, where,
               "dropout_prob + phantom_prob must be <= 1")
        _check(self.phantom_extra_mean >= 0 and self.phantom_extra_std >= 0, where, "must be >= 0")
        _check(self.reflectance_scale >= 0 and self.wet_albedo_scale >= 0, where, "must be >= 0")
        _check(isinstance(self.zones, list), where, "zones must be a list of names")


@dataclass
class TrajectoryParams(_Group):
    """Scripted open-loop run: nav line + heading wobble (sinusoid + band-limited random)."""

    speed: float = 0.4  # m/s
    lateral_amplitude: float = 0.05  # m, max |lateral offset| from the nav line
    wavelength: float = 6.0  # m, of the sinusoidal wobble (sets the heading wobble)
    max_heading_deg: float = 3.0  # deg, |heading wobble| is kept below this
    random_fraction: float = 0.5  # share of the lateral wobble that is random (0 = pure sinusoid)
    lookahead: float = 0.4  # m, pure-pursuit look-ahead of the scripted driver
    gt_gain: float = 1.0  # feedback of the scripted driver on the true pose

    def validate(self, where):
        super().validate(where)
        _check(self.speed > 0 and self.wavelength > 0 and self.lookahead > 0, where, "must be > 0")
        _check(0.0 <= self.random_fraction <= 1.0, where, "random_fraction must be in [0, 1]")
        _check(self.lateral_amplitude >= 0 and self.max_heading_deg >= 0, where, "must be >= 0")


GROUPS = {
    "robot": RobotParams,
    "odom": OdomParams,
    "imu": ImuParams,
    "laser": LaserParams,
    "camera": CameraParams,
    "lighting": LightingParams,
    "glare": GlareParams,
    "water": WaterParams,
    "trajectory": TrajectoryParams,
}
