"""moonraker_mj: wheel-soil terramechanics, force tables and MuJoCo co-simulation of
the lunar rover Moonraker on loose sand and slopes.

Conventions used everywhere (stated once, see README "Frames and signs"):

* SI units inside; degrees only at the command line and in parameter files.
* Wheel frame: x forward (heading), y left along the axle, z up along the terrain normal.
* Forces and moments are those of the soil on the wheel, in the wheel frame, moments
  about the wheel centre.  F_y < 0 when the wheel slides to its left (beta > 0).
* Slip ratio s (thesis eq 10, driving s > 0, braking s < 0), slip angle
  beta = atan2(v_y, |v_x|) (positive counter-clockwise about z).
"""

__version__ = "0.1.0"

from .errors import MoonrakerError  # noqa: E402

__all__ = ["MoonrakerError", "__version__"]
