"""The fit record a fitted set carries: the verdict, how well the fit explains its data, the
data's range (its domain: beyond it the fitted laws extrapolate, which moonraker wheel, table and
run say) and where the set comes from (the data, the command, the version, the wheel), as the set
files and the JSON hold it."""

from __future__ import annotations

import hashlib
import json
import math
import shlex
from pathlib import Path

import numpy as np

from .. import __version__
from ..measured import OneWheelDataset, SummaryDataset
from ..parameters import FIT_TEXTS, domain_to_file
from ..terramechanics.model import MODEL_REVISION


def fit_record(cause, verdict, final, held_out_error_before, data, run, provenance=None, ambiguous=None) -> dict:
    """The record of the ``final`` fit: ``explained``, or ``unexplained`` where the ``cause`` is
    (the sets are then the catalogue's best approximation, not an explanation), the ``verdict``
    sentence, χ²/dof, the held-out error after and before, the data's range (:func:`fit_domain`;
    ``run`` the fit's run overrides), where given its ``provenance`` (:func:`provenance`: the
    data, the command, the version, the wheel, the conditions it is valid for) and its
    ``warnings``: the reader's, and where the data cannot tell the set's causes from others, that
    ``ambiguous`` sentence (the set is one explanation of several); and what reproduces the fit:
    its ``causes``, their fitted ``values`` (SI, every parameter, run overrides such as the sinkage
    gauge's offset too) and the ``base_set`` they were applied to (the data's soil set), so that a
    command can refit the same causes on part of the data (``moonraker scorecard``: each slip
    angle held out)."""
    return {"verdict": "unexplained" if cause == "unexplained" else "explained", "summary": verdict,
            "chi2_per_dof": final.reduced_chi2, "held_out_error": final.cv_error,
            "held_out_error_before": held_out_error_before, **(provenance or {}),
            "domain": fit_domain(data, run), "warnings": list(data.warnings) + ([ambiguous] if ambiguous else []),
            "causes": list(final.names), "values": {k: float(v) for k, v in final.values.items()},
            "base_set": str(data.soil)}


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


def provenance(data, command, selection=None, empirical=()) -> dict:
    """Where a fitted set comes from and what it is valid for, as its ``[fit]`` record says it:
    ``data`` (the file, its rows and the selection of them, the hash of what was fitted),
    ``command`` (the ``moonraker diagnose`` command that reproduces it), ``version`` (the package's
    and the model's revision), ``wheel`` (one-wheel data: the wheel the set was fitted with) and
    ``valid_for`` (the conditions: the data's range, the wheel, and the ``empirical`` causes,
    whose laws were fitted to this wheel and rig alone)."""
    rows = f"{len(data)} rows" if isinstance(data, OneWheelDataset) else f"{len(data.runs)} runs"
    kept = f" ({selection['expression']}: {selection['rows_kept']} of " \
           f"{selection['rows_kept'] + selection['rows_left_out']} rows)" if selection else ""
    static = getattr(data, "static", ())
    also = f" and {len(static)} static tests" if static else ""
    out = {"data": f"{data.path}, {rows}{kept}{also}; sha256 {data_hash(data)}", "command": command,
           "version": f"moonraker_mj {__version__}, model revision {MODEL_REVISION}"}
    if static:  # the wheel pushed straight down, fitted with the rows: a refit of the set takes them too
        out["static_tests"] = (f"{len(static)} tests of the wheel pushed straight down ({', '.join(t.name for t in static)}), "
                               "in the fit's data and in every held-out fold's training data")
    where = "the data's range below"
    if isinstance(data, OneWheelDataset):
        w = data.wheel
        out["wheel"] = (f"{w.name or 'the [wheel] table'}: r {1e3 * w.values.r:.4g} mm, b {1e3 * w.values.b:.4g} mm, "
                        + (f"{w.values.grouser_count} grousers {1e3 * w.values.grouser_height:.3g} mm high"
                           if w.values.grouser_count else "smooth rim"))
        where += f", with that wheel ({out['wheel'].split(':')[0]}); another wheel's own causes are fitted first " \
                 "(moonraker diagnose --start-from this set)"
    if empirical:
        where += "; the empirical laws " + ", ".join(empirical) + " were fitted to this wheel and rig alone"
    out["valid_for"] = where + "; beyond the range the fitted laws extrapolate"
    return out


def command_line(path, plan, default, *, select=None, exclude=(), start_from=None, static_tests=None) -> str:
    """The ``moonraker diagnose`` command that reproduces a diagnosis of ``path``: its selection of
    rows, excluded causes, start, static tests (a file given, or ``False``: the data's own left
    out), and the search options where ``plan`` differs from the data kind's ``default``
    (:class:`~.search.SearchPlan`)."""
    parts = ["moonraker", "diagnose", str(path)]
    for flag, v in (("--select", select), ("--exclude", ",".join(exclude)),
                    ("--start-from", start_from if isinstance(start_from, (str, Path)) else None),
                    ("--static-tests", static_tests)):
        if v:
            parts += [flag, str(v)]
    for name, flag in (("max_causes", "--max-causes"), ("beam", "--beam"), ("passes", "--passes")):
        if getattr(plan, name) != getattr(default, name) and getattr(plan, name) is not None:
            parts += [flag, str(getattr(plan, name))]
    parts += [flag for name, flag in (("swap", "--no-swap"), ("prune", "--no-prune"))
              if getattr(default, name) and not getattr(plan, name)]
    parts += ["--no-static-tests"] if static_tests is False else []
    return " ".join(shlex.quote(p) for p in parts)


def data_hash(data) -> str:
    """The first 16 hex digits of the sha256 of what a diagnosis fitted: one-wheel rows (slip,
    slip angle, load, outputs) and their static tests, a table of runs' conditions and outcomes, or
    a traverse's runs."""
    h = hashlib.sha256()
    if isinstance(data, OneWheelDataset):
        for a in (data.slip, data.beta, data.load, *data.outputs.values()):
            h.update(np.ascontiguousarray(a, float).tobytes())
        for t in data.static:  # the static tests fitted with the rows (none: the hash of the rows alone)
            for a in (t.sinkage, t.load):
                h.update(np.ascontiguousarray(a, float).tobytes())
    elif isinstance(data, SummaryDataset):  # a table of runs: its conditions and outcomes
        for r in data.runs:
            h.update(repr((r.slope_deg, r.heading_deg, r.speed, r.duration, r.side_slip, r.drift_angle_deg)).encode())
    else:
        for r in data.runs:
            for a in (r.t, r.x, r.y, r.yaw):
                h.update(np.ascontiguousarray(a, float).tobytes())
    return h.hexdigest()[:16]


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
    for k in ("verdict", "summary", *FIT_TEXTS, "base_set"):
        if k in record:
            lines.append(f"{k} = {json.dumps(record[k], ensure_ascii=False)}")
    for k in ("chi2_per_dof", "held_out_error", "held_out_error_before"):
        if record.get(k) is not None and math.isfinite(record[k]):
            lines.append(f"{k} = {record[k]!r}")
    if record.get("warnings"):  # what the reader found suspicious in the data: the set carries it
        lines.append(f"warnings = {toml_value(list(record['warnings']))}")
    if record.get("causes"):  # what reproduces the fit: the causes and their values (SI)
        lines.append(f"causes = {json.dumps(list(record['causes']))}")
    if record.get("values"):
        lines += ["", "[fit.values]"] + [f"{k} = {toml_value(v)}" for k, v in record["values"].items()]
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
