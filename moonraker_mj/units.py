"""Units judged on physics: the caps the inputs share, and the unit a value that breaks them was
likely given in.

One speed cap, :data:`MAX_SPEED`, bounds a run's travel speed (``--speed``) and the rim speed
ω·r of every wheel rate a user gives (``wheel_rate``, a measured profile, a manifest's
``wheel_rate_rad_s``, a run file's ``omega_<i>_rad_s``), so that a rate in deg/s or rpm is refused
like a speed in cm/s. A value outside what physics allows is refused with the units in which it
would be plausible (:func:`unit_guess`); the readers of measured data apply the same words to whole
columns (:mod:`moonraker_mj.measured.judges`).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import MoonrakerError, check_range, notice

MAX_SPEED = 1.0  # [m/s] the fastest a run travels (--speed) and a given wheel rate turns its rim

STANDARD_GRAVITY = 9.80665  # [m/s²] a load in kg(f) is this many times too small in newtons

# other units a value meant in SI is often given in: name -> factor from that unit to SI
SPEED_UNITS = {"cm/s": 1e-2, "mm/s": 1e-3}
RATE_UNITS = {"deg/s": math.pi / 180.0, "rpm": math.pi / 30.0}
LENGTH_UNITS = {"cm": 1e-2, "mm": 1e-3}


def typical(values) -> float:
    """A column's typical magnitude: the median of its finite non-zero |values| (NaN for none)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    return float(np.median(v)) if v.size else math.nan


def plausible_units(value, units, lo, hi) -> list[tuple[str, float]]:
    """(unit, value in SI) for each of ``units`` (name → factor to SI) in which ``|value|`` would
    lie within [lo, hi] (SI), in the order of ``units``."""
    return [(u, abs(value) * f) for u, f in units.items() if lo <= abs(value) * f <= hi]


def unit_guess(value, units, lo, hi, si_unit, *, always=False) -> str:
    """The units in which ``value`` would be plausible, in words: ``"cm/s? (3 cm/s = 0.03 m/s)"``;
    every unit of ``units`` with ``always`` (each plausible one converted); "" where none is."""
    found = plausible_units(value, units, lo, hi)
    if not found and not always:
        return ""
    names = list(units) if always else [u for u, _ in found]
    conv = "; ".join(f"{abs(value):.4g} {u} = {si:.4g} {si_unit}" for u, si in found)
    return " ".join(f"{u}?" for u in names) + (f" ({conv})" if conv else "")


def check_speed(name, value, lo=0.0, *, where="", lo_open=True) -> float:
    """``value`` [m/s] as a float if finite and within [lo, :data:`MAX_SPEED`] (``lo_open``: above
    lo), else the refusal (:func:`~moonraker_mj.errors.check_range`) with the units the value would
    be plausible in (3 for 3 cm/s)."""
    try:
        return check_range(name, value, lo, MAX_SPEED, unit="m/s", where=where, lo_open=lo_open)
    except MoonrakerError as e:
        number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        hint = unit_guess(value, SPEED_UNITS, max(lo, 1e-4), MAX_SPEED, "m/s") if number and value > MAX_SPEED else ""
        raise MoonrakerError(f"{e}: {hint}" if hint else str(e)) from None


def rate_cap(radius: float) -> float:
    """The largest wheel rate [rad/s] a user may give for a wheel of slip radius ``radius`` [m]:
    the one whose rim speed ω·r is :data:`MAX_SPEED`, the cap of the travel speed."""
    return MAX_SPEED / radius


def check_wheel_rate(name, value, radius, *, where="", lo_open=True, signed=False) -> float:
    """``value`` [rad/s] as a float if finite and its rim speed |ω|·r (``radius`` [m]) at most
    :data:`MAX_SPEED` (``lo_open``: > 0 needed; ``signed``: negative rates allowed), else one line
    naming the rate, its rim speed, the cap and the units (deg/s, rpm) it would be plausible in."""
    prefix = f"{where}: " if where else ""
    if isinstance(value, (bool, str, bytes)):
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not a number")
    try:
        w = float(value)
    except (TypeError, ValueError):
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not a number") from None
    cap = rate_cap(radius)
    if not math.isfinite(w):
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not finite; valid range (0, {cap:.4g}] rad/s")
    if (w < 0 and not signed) or (w == 0 and lo_open and not signed):
        raise MoonrakerError(f"{prefix}{name} = {w:g} rad/s must be > 0 (valid range (0, {cap:.4g}] rad/s)")
    if abs(w) > cap:
        raise MoonrakerError(f"{prefix}{name} = {w:g} rad/s " + rate_beyond_cap(w, radius))
    return w


def rate_beyond_cap(rate, radius) -> str:
    """Why a wheel rate [rad/s] beyond :func:`rate_cap` is refused, with the units it would be
    plausible in: the words after "ω = … rad/s"."""
    rim = abs(rate) * radius
    hint = unit_guess(rate, RATE_UNITS, 0.0, rate_cap(radius), "rad/s", always=True)
    return (f"turns a rim of radius {radius:.4g} m at {rim:.3g} m/s, faster than the {MAX_SPEED:g} m/s a run may "
            f"travel (valid |rate| up to {rate_cap(radius):.4g} rad/s): units clearly off ({hint})")


def looks_like_radians(values_deg, clear_above=0.05, least=2) -> bool:
    """Whether angles meant in degrees look like radians as a whole: at least ``least`` of them,
    every one within ±π/2 (1.57) and some beyond ``clear_above`` (10° and 20° typed as 0.1745, 0.349)."""
    v = np.abs(np.asarray(values_deg, dtype=float))
    return v.size >= least and bool(np.all(v <= math.pi / 2 + 1e-9) and np.max(v) > clear_above)


def radians_notice(flag, values_deg) -> None:
    """A notice where the angles of ``flag`` (degrees, a list the user gave) look like radians:
    possible (slopes under 1.6° exist) but more likely a unit, so said, not refused."""
    if looks_like_radians(values_deg):
        top = float(np.max(np.abs(values_deg)))
        notice(f"{flag}: every angle is within ±1.6 deg; in radians the largest, {top:g}, would be "
               f"{math.degrees(top):.4g} deg (the option is in degrees)")
