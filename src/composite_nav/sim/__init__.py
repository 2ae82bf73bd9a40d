"""Poultry-house simulator for composite_nav (numpy + OpenCV, no ROS needed).

    from composite_nav.sim import load_world, load_scenario, Simulator, open_loop_run
    sc = load_scenario("strong_light")
    sim = Simulator(sc, seed=0)
    out = sim.step(0.4, 0.0, 0.01)

See doc/SIMULATOR.md.  ``composite_nav.sim.bag`` (rosbag writer) needs ``rosbags``
(Python >= 3.10) and is not imported here.
"""

from .params import SimConfigError
from .world import World, export_map, load_world
from .scenario import RouteLeg, Scenario, list_scenarios, load_scenario
from .camera import CameraModel
from .laser import LaserModel
from .simulator import OpenLoopRun, SimStep, Simulator, open_loop_run, reference_path

__all__ = ["SimConfigError", "World", "export_map", "load_world", "RouteLeg", "Scenario", "list_scenarios",
           "load_scenario", "CameraModel", "LaserModel", "OpenLoopRun", "SimStep", "Simulator", "open_loop_run",
           "reference_path"]
