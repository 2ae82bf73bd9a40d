"""composite_nav.nav.seeds: the per-seed mode comparison's summary (pure, no closed loop)."""
import math

from composite_nav import _core  # noqa: F401  (the bindings are required, not optional)
from composite_nav.nav import seeds as sd


def test_summary_names_the_winner_per_seed_and_the_paired_difference():
    rmse = {("fusion", 0): 0.005, ("vision_only", 0): 0.007,
            ("fusion", 1): 0.0064, ("vision_only", 1): 0.0062,
            ("fusion", 2): 0.004, ("vision_only", 2): math.nan}  # seed 2: vision_only unfinished
    lines = sd.summarise(rmse, ["fusion", "vision_only"], [0, 1, 2])
    rows = {int(l.split()[0]): l.split()[-1] for l in lines[1:4]}
    assert rows == {0: "fusion", 1: "vision_only", 2: "fusion"}
    diff = [l for l in lines if l.startswith("vision_only - fusion")][0]
    # seeds 0 and 1 only (seed 2 did not finish in both): d = +0.002, -0.0002
    assert "mean +0.0009" in diff and "median +0.0009" in diff and "1/2 seeds" in diff
    assert [l for l in lines if l.startswith("vision_only: mean")][0].endswith("(2 finished)")


def test_summary_without_any_finished_pair():
    lines = sd.summarise({("fusion", 0): math.nan, ("laser_only", 0): 0.02}, ["fusion", "laser_only"], [0])
    assert lines[1].split()[-1] == "laser_only"
    assert "fusion: no finished run" in lines
    assert "laser_only - fusion: no seed where both finished" in lines
