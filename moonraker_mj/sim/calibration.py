"""Setup calibrations: the offsets and biases ``moonraker diagnose`` fits, read and applied to a run.

A calibration file is JSON, ``{"calibration": {"slope_offset": deg, "heading_offset": deg,
"wheel_rate_scale": factor}}``; the true slope is the given one plus the offset, the true
initial heading the commanded one plus its offset, and the open-loop wheel rates are scaled.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from ..errors import MoonrakerError, check_range
from ..parameters import user_dir

CALIBRATION_KEYS = {"slope_offset": ("slope_offset_deg", "deg"), "heading_offset": ("heading_offset_deg", "deg"),
                    "wheel_rate_scale": ("wheel_rate_scale", "1")}
CALIBRATION_RANGES = {"slope_offset": (-15.0, 15.0), "heading_offset": (-30.0, 30.0), "wheel_rate_scale": (0.1, 10.0)}


def setup_overrides(run: dict) -> dict:
    """RunConfig fields of the setup and rover causes of the diagnosis (``run``: SI, offsets in
    rad): the same meaning in the synthetic truth, the fit and a calibration file."""
    out = {}
    for k, v in run.items():
        if k in ("slope_offset", "heading_offset"):
            out[f"{k}_deg"] = math.degrees(v)
        elif k in ("mass_scale", "wheel_rate_scale"):
            out[k] = float(v)
    return out


def load_calibration(path) -> dict:
    """RunConfig overrides from a setup calibration (JSON written by ``moonraker diagnose``):
    ``{"calibration": {"slope_offset": deg, "heading_offset": deg, "wheel_rate_scale": factor}}``.
    ``path`` is a file, or (where no such file exists) a name without folder or ``.json``
    (``ds-fit-14df5abf``, as the diagnosis reports it): the calibration of that name in the user's
    folder (``MOONRAKER_MJ_HOME``)."""
    p = Path(path)
    if not p.is_file() and p.name == str(path) and p.suffix != ".json":  # a name, as `moonraker diagnose` reports it
        p = user_dir("calibration") / f"{path}.json"
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        where = f" (nor {p}, where `moonraker diagnose` writes calibrations)" if p != Path(path) else ""
        raise MoonrakerError(f"--calibration {path}: no such file{where}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise MoonrakerError(f"--calibration {path}: not a readable JSON file ({e})") from None
    cal = doc.get("calibration") if isinstance(doc, dict) else None
    if not isinstance(cal, dict):
        raise MoonrakerError(f"--calibration {path}: needs an object 'calibration' with "
                             f"{', '.join(CALIBRATION_KEYS)} (as `moonraker diagnose` writes it)")
    out = {}
    for k, v in cal.items():
        if k not in CALIBRATION_KEYS:
            raise MoonrakerError(f"--calibration {path}: unknown entry {k!r}; known: {', '.join(CALIBRATION_KEYS)}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise MoonrakerError(f"--calibration {path}: {k} = {v!r} must be a finite number")
        lo, hi = CALIBRATION_RANGES[k]
        check_range(k, v, lo, hi, unit="" if CALIBRATION_KEYS[k][1] == "1" else CALIBRATION_KEYS[k][1],
                    where=f"--calibration {path}")
        out[CALIBRATION_KEYS[k][0]] = float(v)
    return out


def with_calibration(cfg, calibration: dict | None):
    """``cfg`` with a setup calibration (from :func:`load_calibration`) applied. It composes with
    what ``cfg`` already has: offsets add, the wheel-rate scale multiplies (so a calibration
    applied twice counts twice, consistently). The heading offset is a placement error: the
    rover starts at heading + offset, while its commands (heading hold target, wheel rates)
    are those of the recorded heading, as in :mod:`moonraker_mj.diagnose`."""
    if not calibration:
        return cfg
    kw = dict(calibration)
    for k in ("slope_offset_deg", "heading_offset_deg"):
        if k in kw:
            kw[k] = getattr(cfg, k) + kw[k]
    if "wheel_rate_scale" in kw:
        kw["wheel_rate_scale"] = cfg.wheel_rate_scale * kw["wheel_rate_scale"]
    return dataclasses.replace(cfg, **kw).validate()
