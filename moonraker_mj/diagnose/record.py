"""The fit record a fitted set carries: the verdict, how well the fit explains its data, and the
data's range (its domain: beyond it the fitted laws extrapolate, which moonraker wheel, table and
run say), as the set files and the JSON hold it."""

from __future__ import annotations

import json
import math

import numpy as np

from ..measured import OneWheelDataset
from ..parameters import domain_to_file


def fit_record(cause, verdict, final, held_out_error_before, data, run, ambiguous=None) -> dict:
    """The record of the ``final`` fit: ``explained``, or ``unexplained`` where the ``cause`` is
    (the sets are then the catalogue's best approximation, not an explanation), the ``verdict``
    sentence, χ²/dof, the held-out error after and before, the data's range (:func:`fit_domain`;
    ``run`` the fit's run overrides) and its ``warnings``: the reader's, and where the data cannot
    tell the set's causes from others, that ``ambiguous`` sentence (the set is one explanation of
    several)."""
    return {"verdict": "unexplained" if cause == "unexplained" else "explained", "summary": verdict,
            "chi2_per_dof": final.reduced_chi2, "held_out_error": final.cv_error,
            "held_out_error_before": held_out_error_before,
            "domain": fit_domain(data, run), "warnings": list(data.warnings) + ([ambiguous] if ambiguous else [])}


def data_notes(data) -> dict:
    """What the reader said of the data, as the result holds it: its ``warnings`` (suspicious
    units, a file that may be cut short, rows merged or left out), the rows read, the rows left
    out as beyond what the model solves (``rows_out_of_domain``: row, column, value, reason) and
    the rows or runs given twice (``duplicates``)."""
    out = {"warnings": list(data.warnings), "duplicates": list(data.duplicates)}
    if isinstance(data, OneWheelDataset):
        merged = sum(1 for d in data.duplicates if d["merged"])
        out.update(rows_read=len(data) + len(data.excluded) + merged, rows_out_of_domain=list(data.excluded))
    return out


def fit_domain(data, run=None) -> dict:
    """The range of the data a fit rests on (SI, the names of
    :data:`moonraker_mj.parameters.DOMAIN_KEYS`): one-wheel data the slip ratio, |slip angle|,
    load and (where measured) sinkage of the rows; traverses the runs' true slopes (|recorded +
    the fitted slope offset| of ``run``, as a simulation is judged) and (where given) speeds."""
    def span(v):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        return (float(v.min()), float(v.max())) if v.size else None

    if isinstance(data, OneWheelDataset):
        dom = {"slip_ratio": span(data.slip), "slip_angle": span(np.abs(data.beta)), "load": span(data.load),
               "sinkage": span(data.outputs["sinkage_m"]) if "sinkage_m" in data.outputs else None}
    else:
        off = float((run or {}).get("slope_offset", 0.0))
        speeds = [r.speed for r in data.runs if r.speed is not None]
        dom = {"slope": span([abs(math.radians(r.slope_deg) + off) for r in data.runs]),
               "speed": span(speeds) if speeds else None}
    return {k: v for k, v in dom.items() if v is not None}


def fit_toml(record) -> list[str]:
    """The ``[fit]`` table of a fitted set (:func:`moonraker_mj.parameters.parse_fit_record`)."""
    if not record:
        return []
    lines = ["", "# the fit this set comes from: how well it explains its data, and the data's range (beyond it the",
             "# fitted laws extrapolate; moonraker wheel, table and run say so)", "[fit]"]
    for k in ("verdict", "summary"):
        if k in record:
            lines.append(f"{k} = {json.dumps(record[k], ensure_ascii=False)}")
    for k in ("chi2_per_dof", "held_out_error", "held_out_error_before"):
        if record.get(k) is not None and math.isfinite(record[k]):
            lines.append(f"{k} = {record[k]!r}")
    if record.get("warnings"):  # what the reader found suspicious in the data: the set carries it
        lines.append(f"warnings = {toml_value(list(record['warnings']))}")
    if record.get("domain"):
        lines += ["", "[fit.domain]"] + [f"{k} = {toml_value(v)}" for k, v in domain_to_file(record["domain"]).items()]
    return lines


def fit_json(record) -> dict:
    """The verdict of the fit, for the calibration and rig-law files."""
    return {"fit": {k: record[k] for k in ("verdict", "summary", "warnings") if record.get(k)}} if record else {}


def toml_value(v):
    """A number, string or list of them as a TOML value (numbers as floats, exactly)."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(float(v))


def fitted_title(title, record) -> str:
    """A fitted set's title: its base's + (fitted), and (fitted; residual unexplained) where the
    fit is the catalogue's best approximation of data it does not explain."""
    tag = "fitted; residual unexplained" if (record or {}).get("verdict") == "unexplained" else "fitted"
    return f"{title} ({tag})" if title else f"({tag})"
