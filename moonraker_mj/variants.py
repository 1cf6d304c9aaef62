"""Variants of a soil set: the one place where a parameter change is applied to a soil.

Used by the diagnosis (fitted causes), by uncertainty propagation and by the sensitivity
study, so that a change means the same everywhere:

* a scalar soil field (``c``, ``phi``, ``n``, ``kappa``, ...) is set to the value given;
  setting ``phi`` also moves the destructive angle X_c = 45° − φ/2 (thesis eq 25) when the
  set's X_c follows that rule, as Toyoura's does;
* a *scale* (``k_scale``, ``kshear_scale``) multiplies a group of fields: the pressure–sinkage
  moduli (k'φ, k'c or kφ, kc) or the shear-deformation moduli (kx, ky or K).

Every value is checked against the field's valid range; an error names the parameter, the
value and the range.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from collections.abc import Mapping

from .errors import MoonrakerError
from .parameters import ParameterSet
from .parameters.schema import FieldSpec, SoilParameters, WheelParameters, field_specs

SCALES: dict[str, tuple[str, tuple[str, ...], float, float]] = {
    # name -> (description, fields multiplied, lo, hi)
    "k_scale": ("pressure–sinkage moduli k'φ, k'c (or kφ, kc), as a factor",
                ("k_phi_prime", "k_c_prime", "k_phi", "k_c"), 0.02, 50.0),
    "kshear_scale": ("shear-deformation moduli kx, ky (or K), as a factor",
                     ("k_x0", "k_x1", "k_x2", "k_y0", "k_y1", "k_y2", "k_iso"), 0.02, 50.0),
}


@functools.cache
def soil_fields() -> Mapping[str, FieldSpec]:
    """Scalar soil fields that can be varied (read-only, made once)."""
    return types.MappingProxyType({k: s for k, s in field_specs(SoilParameters).items() if not s.shape})


def variable_names() -> list[str]:
    return [*soil_fields(), *SCALES]


def bounds(name: str) -> tuple[float, float, bool, bool]:
    """(lo, hi, lo_open, hi_open) of a variable (SI)."""
    if name in SCALES:
        _, _, lo, hi = SCALES[name]
        return lo, hi, False, False
    specs = soil_fields()
    if name not in specs:
        raise MoonrakerError(f"{name!r} is not a soil parameter or scale; known: {', '.join(variable_names())}")
    s = specs[name]
    return s.lo, s.hi, s.lo_open, s.hi_open


def unit_of(name: str) -> str:
    bounds(name)  # a clear error for an unknown name
    return "1" if name in SCALES else soil_fields()[name].unit


def in_bounds(name: str, x: float) -> bool:
    lo, hi, lo_open, hi_open = bounds(name)
    return math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)


def check_value(name: str, x: float, what: str = "") -> float:
    if not in_bounds(name, x):
        lo, hi, lo_open, hi_open = bounds(name)
        raise MoonrakerError(f"{what}{name} = {x:g} ({unit_of(name)}) is outside its valid range "
                             f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")
    return float(x)


def soil_variant(soil: ParameterSet, values: dict, name: str | None = None) -> ParameterSet:
    """``soil`` with ``values`` (SI; soil fields or scales) applied; X_c follows φ when tied."""
    sv = soil.values
    changes = {}
    for k, x in values.items():
        x = check_value(k, float(x))
        if k in SCALES:
            for f in SCALES[k][1]:
                if getattr(sv, f) is not None:
                    changes[f] = getattr(sv, f) * x
        elif k == "phi":
            changes["phi"] = x
            if "X_c" not in values and x != sv.phi and abs(sv.X_c - (math.pi / 4 - sv.phi / 2)) < 1e-9:
                changes["X_c"] = math.pi / 4 - x / 2  # Xc = 45° − φ/2 (eq 25)
        else:
            if getattr(sv, k) is None and k != "delta":  # an absent δ is φ (rim_friction_angle)
                raise MoonrakerError(f"soil {soil.name!r} has no {k!r} (its pressure or shear law does not use it)")
            changes[k] = x
    if not changes:
        return soil
    for k, x in changes.items():  # a scaled group member must stay in its own range too
        if k in soil_fields():
            check_value(k, x, "scaled ")
    values_new = dataclasses.replace(sv, **changes)
    meta = soil.meta if name is None else dataclasses.replace(soil.meta, name=name)
    return dataclasses.replace(soil, meta=meta, values=values_new)


def wheel_with_radius(wheel: ParameterSet, r: float) -> ParameterSet:
    """``wheel`` with its rim radius set to ``r`` [m] (width and grousers unchanged), checked
    against the radius's valid range; for a radius that a dataset's [wheel] may have wrong."""
    return wheel_variant(wheel, r=r)


WHEEL_FIELDS_VARIED = {"r": "wheel radius", "b": "wheel width", "slip_radius": "slip radius"}


def wheel_variant(wheel: ParameterSet, **values) -> ParameterSet:
    """``wheel`` with its radius ``r``, width ``b`` or slip radius ``slip_radius`` [m] set (the
    others, and the grousers, unchanged), each checked against its valid range: a geometry a
    dataset's [wheel] may have wrong, or a slip radius other than the one its rim and grousers
    imply (:data:`WHEEL_FIELDS_VARIED`)."""
    specs = field_specs(WheelParameters)
    for k, x in values.items():
        if k not in WHEEL_FIELDS_VARIED:
            raise MoonrakerError(f"{k!r} is not a wheel field that can be varied; known: {', '.join(WHEEL_FIELDS_VARIED)}")
        spec = specs[k]
        if not (math.isfinite(x) and spec.lo <= x <= spec.hi):
            raise MoonrakerError(f"{WHEEL_FIELDS_VARIED[k]} {k} = {x:g} m is outside its valid range "
                                 f"[{spec.lo:g}, {spec.hi:g}] m")
    return dataclasses.replace(wheel, values=dataclasses.replace(wheel.values, **{k: float(x) for k, x in values.items()}))
