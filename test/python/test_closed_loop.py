"""Closed loop at reduced length, per scenario: the simulator drives the C++ core
(vision, localizer, navigator) through the bindings. Bounds on the fused error and on
fused <= better single sensor (+ 5 mm: the runs are short, single-seed, and a few mm are
within the run-to-run spread of the laser). Deterministic: same seed, same numbers."""
import math

import pytest

from composite_nav import _core  # noqa: E402  (required: a run without the bindings fails)
from composite_nav.nav import closed_loop as cl  # noqa: E402

LENGTH = 5.0  # m of the first aisle
FUSED_MAX = {"nominal": 0.02, "strong_light": 0.02, "waterlogged": 0.03, "mixed_house": 0.03}


@pytest.mark.parametrize("scenario", ["nominal", "strong_light", "waterlogged", "mixed_house"])
def test_fused_bounded_and_not_worse_than_the_better_single_sensor(scenario):
    res = {m: cl.run(cl.RunConfig(scenario, m, seed=0, length=LENGTH)) for m in ("fusion", "vision_only", "laser_only")}
    for m, r in res.items():
        assert r.metrics["samples"] > 50, f"{scenario}/{m}: too few evaluated samples ({r.metrics})"
        assert r.route_done, f"{scenario}/{m}: the navigator did not complete the route"
        # On the ground truth too, for the modes that see the aisle: laser_only's progress is
        # its filter's along-track, which the water drifts (waterlogged: 0.50 m short, seed 0).
        if m != "laser_only":
            assert r.finished, f"{scenario}/{m} stopped {r.metrics['end_short_m']:.2f} m before the end"
    fused = res["fusion"].metrics["rmse_m"]
    best_single = min(res["vision_only"].metrics["rmse_m"], res["laser_only"].metrics["rmse_m"])
    assert math.isfinite(fused)
    assert fused <= FUSED_MAX[scenario], res["fusion"].metrics
    assert fused <= best_single + 0.005, {m: r.metrics["rmse_m"] for m, r in res.items()}


_RUN = ("from composite_nav.nav import closed_loop as cl; import json; "
        "r = cl.run(cl.RunConfig('nominal', 'laser_only', seed=3, length=3.0)); "
        "print(json.dumps([r.metrics, r.gt[::10].tolist()]))")


def test_same_seed_same_numbers():
    # Fresh processes, as `make demo` runs them: the numbers are identical across processes
    # (test_same_seed_same_numbers_in_one_process below covers runs inside one process).
    import subprocess
    import sys
    outs = [subprocess.run([sys.executable, "-c", _RUN], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1]
    assert '"samples"' in outs[0]


def _fingerprint(r):
    # Every number a run reports: metrics (json: NaN == NaN), trajectory and laser yaw log.
    import json
    return (json.dumps(r.metrics, sort_keys=True), r.gt.tobytes(), r.log["yaw_laser"].tobytes(),
            r.log["weight_laser"].tobytes())


def test_same_seed_same_numbers_in_one_process():
    # One process, the same config run again after other runs (other seeds and scenarios):
    # identical numbers. Each Localizer draws from its own generator (doc/LOCALIZER.md,
    # Determinism); MRPT's process-global one, which keeps a cached Gaussian sample across
    # re-seeding, made the repeat depend on what ran before it.
    def cfg():
        return cl.RunConfig("nominal", "laser_only", seed=3, length=3.0)
    first = cl.run(cfg())
    assert first.metrics["samples"] > 20, first.metrics
    between = [cl.RunConfig("waterlogged", "laser_only", seed=0, length=2.0),
               cl.RunConfig("nominal", "laser_only", seed=5, length=2.5),
               cl.RunConfig("mixed_house", "laser_only", seed=1, length=2.0)]
    for other in between:
        cl.run(other)
        again = cl.run(cfg())
        assert _fingerprint(again) == _fingerprint(first), (other.scenario, other.seed, first.metrics, again.metrics)


def test_localizer_overrides_reach_the_localizer():
    # laser_only: the trajectory is the localizer's doing, so a changed localizer parameter
    # must change it, and the default value given explicitly must not.
    base = cl.RunConfig("nominal", "laser_only", seed=3, length=3.0)
    same = cl.RunConfig("nominal", "laser_only", seed=3, length=3.0, loc_overrides={"likelihood_power": 1.0})
    other = cl.RunConfig("nominal", "laser_only", seed=3, length=3.0, loc_overrides={"likelihood_power": 0.3})
    a, b, c = cl.run(base), cl.run(same), cl.run(other)
    assert _fingerprint(a) == _fingerprint(b)
    assert a.gt.tobytes() != c.gt.tobytes()
    with pytest.raises(ValueError, match="no_such_field"):
        cl.run(cl.RunConfig("nominal", "laser_only", seed=3, length=3.0, loc_overrides={"no_such_field": 1}))


def test_vision_overrides_reach_the_vision():
    # vision_only under strong light: the band search and the decimation change which pixels
    # the edges are fitted to, so toggling them must change the trajectory, and each value
    # given explicitly as it already is must not.
    d = cl._core.VisionParams()
    same = {"decimation": d.decimation, "track_band_px": d.track_band_px}
    other = {"decimation": 1 if d.decimation == 2 else 2, "track_band_px": 0.0 if d.track_band_px > 0 else 24.0}
    runs = [cl.run(cl.RunConfig("strong_light", "vision_only", seed=1, length=3.0, vis_overrides=o))
            for o in ({}, same, other)]
    assert _fingerprint(runs[0]) == _fingerprint(runs[1])
    assert runs[0].gt.tobytes() != runs[2].gt.tobytes()
    with pytest.raises(ValueError, match="no_such_field"):
        cl.run(cl.RunConfig("nominal", "vision_only", seed=3, length=3.0, vis_overrides={"no_such_field": 1}))


def test_the_vision_pairs_for_the_aisle_ahead():
    # A generated mixed house whose two aisles differ in width: on every leg the vision's
    # expected_width is that of the aisle the navigator is in or heading for (the vision
    # nodelet's follow_route), and it stays the first aisle's with follow_route off.
    # laser_only: the loop's bookkeeping is the same in every mode, without rendering.
    scenario = "family:mixed:112"
    legs = _core.Navigator(cl.nav_params("laser_only", "improved"), cl.load_scenario(scenario).route_spec).route
    aisles = [i for i, leg in enumerate(legs) if leg.kind == _core.LegKind.Aisle]
    assert len({legs[i].width for i in aisles}) > 1, "the test needs aisles of different widths"
    r = cl.run(cl.RunConfig(scenario, "laser_only", seed=0))
    assert r.route_done
    seen = r.log["vision_expected_width"]
    for k in range(len(legs)):
        on_leg = seen[r.log["leg"] == k]
        if not len(on_leg):
            continue
        ahead = next(i for i in aisles if i >= k)
        assert set(on_leg.tolist()) == {legs[ahead].width}, f"leg {k}"
    fixed = cl.run(cl.RunConfig(scenario, "laser_only", seed=0, follow_route=False))
    assert fixed.log["vision_expected_width"] == pytest.approx(legs[aisles[0]].width, abs=1e-9)
    explicit = cl.run(cl.RunConfig(scenario, "laser_only", seed=0, vis_overrides={"expected_width": 0.0}))
    assert set(explicit.log["vision_expected_width"].tolist()) == {0.0}
