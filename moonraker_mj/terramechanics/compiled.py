"""The laws of the sibling modules, compiled unchanged with numba (``njit(law)``).

One source for the physics: the plain NumPy functions of :mod:`.pressure_sinkage`, :mod:`.shear`,
:mod:`.bulldozing`, :mod:`.grousers`, :mod:`.kinematics` and :mod:`.loading`, callable from the
compiled contact evaluation (:mod:`.contact`), the sinkage solve (:mod:`.kernel`) and the
simulator's loop. numba caches each against its own source file.
"""

from __future__ import annotations

from .._jitcache import default_jit
from . import bulldozing as _bd
from . import grousers as _gr
from . import kinematics as _km
from . import loading as _ld
from . import pressure_sinkage as _ps
from . import shear as _sh


def _jit(f):
    """``f`` compiled (cached on disk; called, not inlined, so each law compiles once; with numba's
    default flags whoever calls it first, :func:`moonraker_mj._jitcache.default_jit`)."""
    return default_jit(inline="never")(f)


# the laws, compiled
pressure_sinkage = _jit(_ps.pressure_sinkage)
entry_angle = _jit(_ps.entry_angle)
exit_angle = _jit(_ps.exit_angle)
entry_angle_buried = _jit(_ps.entry_angle_buried)
exit_angle_buried = _jit(_ps.exit_angle_buried)
max_stress_angle = _jit(_ps.max_stress_angle)
fore_aft_mobilisation = _jit(_ps.fore_aft_mobilisation)
lateral_travel_share = _jit(_ps.lateral_travel_share)
rolling_travel_share = _jit(_ps.rolling_travel_share)
sliding_travel_share = _jit(_ps.sliding_travel_share)
skid_share = _jit(_ps.skid_share)
wong_reece_front_depth = _jit(_ps.wong_reece_front_depth)
wong_reece_rear_depth = _jit(_ps.wong_reece_rear_depth)
mohr_coulomb_shear_strength = _jit(_sh.mohr_coulomb_shear_strength)
janosi_hanamoto_shear = _jit(_sh.janosi_hanamoto_shear)
strain_softening = _jit(_sh.strain_softening)
longitudinal_shear_displacement = _jit(_sh.longitudinal_shear_displacement)
lateral_shear_displacement = _jit(_sh.lateral_shear_displacement)
ishigami_shear_modulus = _jit(_sh.ishigami_shear_modulus)
hegedus_bulldozing_resistance = _jit(_bd.hegedus_bulldozing_resistance)
passive_side_wall_force = _jit(_bd.passive_side_wall_force)
bulldozing_ishigami_code = _jit(_bd.bulldozing_ishigami_code)
bulldozing_jfr07 = _jit(_bd.bulldozing_jfr07)
bulldozing_thesis_eq26 = _jit(_bd.bulldozing_thesis_eq26)
rankine_front_wall_force = _jit(_bd.rankine_front_wall_force)
skid_bulldozing = _jit(_bd.skid_bulldozing)
skid_side_wall = _jit(_bd.skid_side_wall)
side_wall_relief = _jit(_bd.side_wall_relief)
side_face_shear = _jit(_bd.side_face_shear)
sutoh_grouser_force = _jit(_gr.sutoh_grouser_force)
sutoh_grouser_moment = _jit(_gr.sutoh_grouser_moment)
kinematic_lengths = _jit(_km.kinematic_lengths)
rear_ratio_slip_dependent = _jit(_km.rear_ratio_slip_dependent)
slip_ratio = _jit(_km.slip_ratio)
slip_angle = _jit(_km.slip_angle)
needs_mirror = _jit(_km.needs_mirror)
standstill_factor = _jit(_km.standstill_factor)
over_spin_weight = _jit(_km.over_spin_weight)
lateral_rate_factor = _jit(_km.lateral_rate_factor)
total_slip = _jit(_km.total_slip)
sliding_share = _jit(_km.sliding_share)
rim_excess_speed_ratio = _jit(_km.rim_excess_speed_ratio)
rig_load_law = _jit(_ld.rig_load_law)
