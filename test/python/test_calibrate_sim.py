"""composite_nav.nav.calibrate_sim: argument parsing, summary, and a real (short) sweep."""
import math

import pytest

from composite_nav import _core  # noqa: F401  (the bindings are required, not optional)
from composite_nav.nav import calibrate_sim as cs


def test_parse_seeds_and_sets():
    assert cs.parse_seeds("0-3") == [0, 1, 2, 3]
    assert cs.parse_seeds("1,4, 6-7") == [1, 4, 6, 7]
    with pytest.raises(ValueError):
        cs.parse_seeds(" ,")
    assert cs.parse_sets(["water.dropout_prob=0.1", "glare.intensity = 20"]) == {
        "water.dropout_prob": 0.1, "glare.intensity": 20.0}
    with pytest.raises(ValueError):
        cs.parse_sets(["no_equals_sign"])


def test_summarize_ignores_nan():
    med, lo, hi = cs.summarize([0.3, float("nan"), 0.1, 0.2])
    assert (med, lo, hi) == (0.2, 0.1, 0.3)
    assert all(math.isnan(v) for v in cs.summarize([float("nan")]))


def test_sweep_applies_the_setting(tmp_path, capsys):
    """Two settings of the laser noise on a 3 m laser_only run: the CSV has one row per
    setting x seed, and the setting reaches the simulator (same seed, other numbers)."""
    out = tmp_path / "s.csv"
    rc = cs.main(["nominal", "laser_only", "--param", "laser.noise_std", "--values", "0.005,0.08",
                  "--seeds", "0-1", "--length", "3.0", "--jobs", "1", "--csv", str(out)])
    assert rc == 0
    lines = out.read_text().strip().splitlines()
    assert lines[0].startswith("scenario,mode,variant,param,value,seed,rmse_m")
    rows = [l.split(",") for l in lines[1:]]
    assert sorted((float(r[4]), int(r[5])) for r in rows) == [(0.005, 0), (0.005, 1), (0.08, 0), (0.08, 1)]
    assert all(math.isfinite(float(r[6])) for r in rows)
    by = {(float(r[4]), int(r[5])): float(r[6]) for r in rows}
    assert by[(0.005, 0)] != by[(0.08, 0)] and by[(0.005, 1)] != by[(0.08, 1)]
    table = capsys.readouterr().out
    assert "| 0.005 | 2 |" in table and "| 0.08 | 2 |" in table
