"""MuJoCo co-simulation of Moonraker with the terramechanics wheel wrench."""

from .run import INPUTS, WHEEL_RATE_LAWS, RunConfig, RunResult, simulate
from .scene import WHEEL_NAMES, load_scene

__all__ = ["RunConfig", "RunResult", "simulate", "load_scene", "WHEEL_NAMES", "INPUTS", "WHEEL_RATE_LAWS"]
