"""The readers' judges of units: whole columns, and columns that physics ties together, against
what the wheel, the soil and the rover allow.

A single value can rarely say its unit; a column can. Each judge looks at a column's typical
value (or a ratio of two columns that physics fixes) and returns :class:`Finding` s: a refusal
where the pattern is clear, naming the unit that would explain it (loads in kg, speeds in cm/s,
rates in deg/s or rpm, angles in radians, a radius 10 × too large), or a warning where it is
only suspicious. :func:`verdict` raises the first refusal with the file, row and column, and
returns the warnings, which the dataset carries into the diagnosis, its report and any set
fitted to it. The readers call the judges before any fit; the rules and thresholds are in
docs/diagnose.md (what the readers check).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MoonrakerError
from ..terramechanics import WheelSoilModel
from ..units import LENGTH_UNITS, RATE_UNITS, STANDARD_GRAVITY, looks_like_radians, typical, unit_guess
from ..variants import wheel_with_radius
from .common import fail

# the traction |F|/W of a wheel on granular soil: about tan φ (≤ 1) plus the bulldozing of a
# shallow wheel; only a wheel buried past half its radius pushes more (the CMU wheel at 90°: 3 W),
# or a strongly cohesive soil under a light load (c = 5 kPa on a 17 N wheel: 2 W). Above 1 it is
# suspicious; above 3, what no soil gives a shallow wheel, a unit (loads in kg: ×9.8)
TRACTION_SUSPICIOUS = 1.0
TRACTION_CLEAR = 3.0
SHALLOW = 0.5  # h/r below which a wheel counts as shallow for the traction judge

# the measured sinkage over the radius below which a radius is looked at (a 10 × radius: 1–2 %)
SINKAGE_SHALLOW = 0.03


@dataclass(frozen=True)
class Finding:
    """What a judge found in a column: a refusal (``refuse``) or a warning, in words."""

    refuse: bool
    column: str | None
    message: str
    row: int | None = None  # the file line, where one row shows it


def verdict(path, findings, names=None) -> list[str]:
    """Raise the first refusal of ``findings`` (the file, row and column named; ``names`` maps our
    column names to the file's) and return the warnings as lines naming the file and column."""
    names = names or {}
    for f in findings:
        if f.refuse:
            fail(path, f.message, row=f.row, col=names.get(f.column, f.column) if f.column else None)
    return [f"{path}" + (f", column {names.get(f.column, f.column)!r}" if f.column else "") + f": {f.message}"
            for f in findings if not f.refuse]


def radians(column, values_deg, *, what, clear_above=0.05) -> list[Finding]:
    """An angle column in degrees whose every value lies within ±π/2 (1.57) while some exceed
    ``clear_above``: radians (0.17 for 10°). Refused, the largest converted."""
    v = np.abs(np.asarray(values_deg, float))
    if looks_like_radians(v, clear_above, least=1):
        top = float(np.max(v))
        return [Finding(True, column, f"all {what} are within ±1.6: they look like radians ({top:.4g} rad = "
                                      f"{math.degrees(top):.4g} deg); the column is in degrees")]
    return []


def sd_scale(column, sd, values, units, si_unit) -> list[Finding]:
    """Standard deviations against their values: typically as large as the values is suspicious
    (variances? another unit?), 30 × larger is a unit (sinkage SDs in mm beside metres)."""
    s, v = typical(sd), typical(values)
    if not (math.isfinite(s) and math.isfinite(v)) or s <= v:
        return []
    ratio = s / v
    if ratio > 30.0:
        hint = unit_guess(s, units, 0.0, v, si_unit)
        return [Finding(True, column, f"the SDs are typically {ratio:.3g} × their values ({s:.4g} against {v:.4g} "
                                      f"{si_unit}): units clearly off" + (f" ({hint})" if hint else ""))]
    return [Finding(False, column, f"the SDs are typically {ratio:.3g} × their values ({s:.4g} against {v:.4g} "
                                   f"{si_unit}): the values are within their noise, or the SDs are variances or in "
                                   "another unit?")]


def traction_rows(slip, beta_deg, load, outputs, h_over_r=None) -> tuple[float, int]:
    """(the median |F|/W, the rows it is over): the rows where the wheel slips (|s| > 0.05 or
    |β| > 2°) and, where the sinkage is measured (``h_over_r``), sinks less than half its radius;
    (0, 0) without forces or with fewer than three such rows."""
    if "Fx_N" not in outputs or "Fy_N" not in outputs:
        return 0.0, 0
    rows = (np.abs(slip) > 0.05) | (np.abs(beta_deg) > 2.0)
    if h_over_r is not None:
        rows &= h_over_r < SHALLOW
    if np.count_nonzero(rows) < 3:
        return 0.0, 0
    return float(np.median(np.hypot(outputs["Fx_N"], outputs["Fy_N"])[rows] / load[rows])), int(np.count_nonzero(rows))


def traction(slip, beta_deg, load, outputs, h_over_r=None) -> list[Finding]:
    """Loads against the forces: a wheel on sand pulls or is pushed sideways by about tan φ of its
    load (≤ 1), more only when buried past half its radius or on a strongly cohesive soil. The
    median |F|/W over the slipping rows (the shallow ones where the sinkage is measured:
    :func:`traction_rows`) above 3 is a unit: loads in kg (÷ g), or forces in mN / loads in kN
    (÷ 1000); above 1 it is suspicious (and with the bearing, :func:`bearing_judge`, may be clear)."""
    t, n = traction_rows(slip, beta_deg, load, outputs, h_over_r)
    if not n:
        return []
    where = "slipping rows" + (f" where the wheel sinks less than {SHALLOW:g} of its radius" if h_over_r is not None else "")
    said = (f"the horizontal force is a median {t:.3g} × the load over the {n} {where} (a wheel on granular soil "
            "pulls about tan φ ≤ 1 of its load)")
    if t > TRACTION_CLEAR:
        for unit, f in (("the loads in kg (or kgf)", STANDARD_GRAVITY), ("the forces in mN, or the loads in kN", 1e3)):
            if t / f <= TRACTION_SUSPICIOUS:
                return [Finding(True, "load_N", f"{said}: {unit}? (÷ {f:g}: {t / f:.3g} × the load)")]
        return [Finding(True, "load_N", f"{said}: the loads or the forces are in the wrong unit")]
    if t > TRACTION_SUSPICIOUS:
        return [Finding(False, "load_N", f"{said}: loads in kg, or forces in another unit?")]
    return []


def load_against_fz(load, fz) -> list[Finding]:
    """The load and the measured vertical force are one force: Fz ≈ g × load is a load in kg,
    a load ≈ g × Fz an Fz in kg; another mismatch beyond × 2 is suspicious."""
    q = float(np.median(fz / load))
    if abs(q / STANDARD_GRAVITY - 1.0) < 0.2:
        return [Finding(True, "load_N", f"Fz_N is a median {q:.3g} × load_N, the one force they both are: the loads "
                                        "in kg (or kgf)?")]
    if abs(q * STANDARD_GRAVITY - 1.0) < 0.2:
        return [Finding(True, "Fz_N", f"load_N is a median {1 / q:.3g} × Fz_N, the one force they both are: Fz in kg "
                                      "(or kgf)?")]
    if not 0.5 <= q <= 2.0:
        return [Finding(False, "Fz_N", f"Fz_N is a median {q:.3g} × load_N, though both are the vertical force")]
    return []


def bearing(model: WheelSoilModel, slip, beta, load, sinkage) -> float:
    """The median over the rows of what the model's soil carries at the measured sinkage (at each
    row's slip and slip angle) over the measured load: about 1 where soil, wheel and units agree."""
    h = np.clip(sinkage, 1e-6, model.h_max_fraction * model.wheel.values.r)
    fz = model.at_sinkage(slip, beta, h).Fz
    return float(np.median(fz / load))


def bearing_judge(model, slip, beta, load, sinkage, traction_ratio) -> list[Finding]:
    """Loads against the measured sinkage: where the soil set carries about g × the loads at the
    measured sinkage the loads look like kg (refused where the forces say so too: a median
    traction of the shallow slipping rows, ``traction_ratio`` (:func:`traction_rows`), above 0.75);
    far beyond × 20 (or under 1/20) the soil set, the wheel or a unit is wrong (a warning: a wrong
    soil set is the diagnosis's to find)."""
    q = bearing(model, slip, beta, load, sinkage)
    said = (f"at the measured sinkage the soil set {model.soil.name!r} carries a median {q:.3g} × the measured "
            "loads")
    if abs(q / STANDARD_GRAVITY - 1.0) < 0.4:
        return [Finding(traction_ratio > 0.75, "load_N", f"{said}, about g: the loads in kg (or kgf)?")]
    if not 0.05 <= q <= 20.0:
        return [Finding(False, "load_N", f"{said}: the wrong soil set or wheel, or the loads or sinkage in another "
                                         "unit?")]
    return []


def radius_judge(model: WheelSoilModel, slip, beta, load, sinkage, where="[wheel] radius_m") -> list[Finding]:
    """The ``[wheel]`` radius against the measured sinkage: a wheel that sinks under 3 % of its
    radius is looked at; the radius on which the soil set carries the loads at the measured
    sinkage is found by a scan down to 1/16 of it. About 1/10 is a radius typed 10 × too large
    (refused); beyond the diagnosis's ``wheel_radius`` range (below 1/4) a warning. ``where``
    names the radius (the dataset's key, or the wheel set)."""
    r = model.wheel.values.r
    share = float(np.median(sinkage / r))
    if not 0 < share < SINKAGE_SHALLOW:
        return []
    factors = np.geomspace(1.0 / 16.0, 1.0, 25)
    misfit = []
    for f in factors:
        try:
            m = WheelSoilModel(model.soil, wheel_with_radius(model.wheel, r * f), model.options)
        except MoonrakerError:  # below the smallest radius a wheel set may have
            misfit.append(np.inf)
            continue
        misfit.append(abs(math.log(max(bearing(m, slip, beta, load, sinkage), 1e-12))))
    best = float(factors[int(np.argmin(misfit))])
    said = (f"{where} = {r:g} m: the wheel sinks a median {100 * share:.2g} % of it, and the soil set "
            f"{model.soil.name!r} carries the loads at the measured sinkage on a wheel of about {r * best:.3g} m "
            f"({1 / best:.3g} × smaller)")
    if abs(math.log(best * 10.0)) < math.log(1.3):
        return [Finding(True, None, f"{said}: a radius typed 10 × too large (the decimal point)?")]
    if best < 0.25:
        return [Finding(False, None, f"{said}: is the radius right?")]
    return []


def rim_against_travel(column, rim_speed, ground_speed) -> list[Finding]:
    """Measured wheel rates against the rover's travel: rims turning about 9.5 × (rpm) or 57 ×
    (deg/s) faster than the rover travels over a whole run are a unit more likely than a slip of
    0.9 or more (a warning: a rover can dig in)."""
    if ground_speed <= 0.0 or rim_speed <= 0.0:
        return []
    q = rim_speed / ground_speed
    for unit, f in RATE_UNITS.items():
        if abs(q * f - 1.0) < 0.25:
            return [Finding(False, column, f"the rims turn {q:.3g} × faster than the rover travels over the whole run "
                                           f"(a slip of {1 - 1 / q:.2f}): the rates in {unit}?")]
    return []


def length_hint(value, lo, hi) -> str:
    """The length units (mm, cm) in which ``value`` [m] would lie in [lo, hi], in words ('' for none)."""
    return unit_guess(value, LENGTH_UNITS, lo, hi, "m")
