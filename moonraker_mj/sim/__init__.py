"""MuJoCo co-simulation of a rover on soil: the terramechanics wheel wrench on any wheels, any ground."""

from .assembly import scaled_rover
from .calibration import load_calibration, setup_overrides, with_calibration
from .ground import Ground, parse_ground
from .metrics import down_slope, side_slip_at
from .run import (INPUTS, MAX_DURATION_S, WHEEL_RATE_LAWS, RunConfig, RunResult, open_loop_rate, prepare,
                  rover_slip_radius, simulate)
from .scene import load_scene
from .soilmap import SoilMap, load_soil_map, uniform_soil
from .terrain import Terrain

__all__ = ["RunConfig", "RunResult", "simulate", "load_scene", "INPUTS", "WHEEL_RATE_LAWS",
           "MAX_DURATION_S", "down_slope", "side_slip_at", "open_loop_rate", "rover_slip_radius", "prepare",
           "scaled_rover", "setup_overrides", "load_calibration", "with_calibration", "Ground", "parse_ground",
           "SoilMap", "load_soil_map", "uniform_soil", "Terrain"]
