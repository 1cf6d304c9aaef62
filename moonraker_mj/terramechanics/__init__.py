"""Terramechanics: the wheel–soil model of the thesis, corrected (spec wheel-soil-model.md §4).

Laws (pure NumPy functions, one law each, SI):

================================  =========================================  ==================
law                               module                                     thesis eq / source
================================  =========================================  ==================
Reece / Bekker pressure–sinkage   :mod:`.pressure_sinkage`                   2, 3 (ρ → γ)
entry / exit / max-stress angle   :mod:`.pressure_sinkage`                   8, 9 (sign), 13
Wong–Reece normal stress          :mod:`.pressure_sinkage`                   12
Mohr–Coulomb, Janosi–Hanamoto     :mod:`.shear`                              14, 15, 18 (|j|)
shear displacements jx, jy        :mod:`.shear`                              17, 19 (general)
kx(β), ky moduli                  :mod:`.shear`                              Terradyn code
Hegedus bulldozing                :mod:`.bulldozing`                         23–26
Sutoh grousers, effective radius  :mod:`.grousers`                           32–41 (corrected)
slip ratio / angle, κ(s), mirror  :mod:`.kinematics`                         10, 11
================================  =========================================  ==================

Assembly: :class:`WheelSoilModel` (compiled in :mod:`.kernel`).
"""

from .model import STANDARD_GRAVITY, WheelSoilModel, WheelSoilResult
from .options import DEFAULT_PRESET, OPTIONS, PRESETS, resolve_options

__all__ = ["WheelSoilModel", "WheelSoilResult", "STANDARD_GRAVITY", "OPTIONS", "PRESETS", "DEFAULT_PRESET",
           "resolve_options"]
