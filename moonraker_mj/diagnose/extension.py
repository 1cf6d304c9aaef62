"""The extension and its gain: the selected causes with their fitted values written as new sets
(kind ``fitted``, with provenance and the fit's record) in the user folder, usable by name, and the
error before and after, on the fitting data and held out."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np

from .._io import canonical_hash, check_output_dir, write_json_atomic, write_text_atomic
from ..measured import OneWheelDataset, SummaryDataset
from ..parameters import ParameterSet, user_dir
from ..parameters.schema import SCHEMAS, field_specs
from ..sim import scaled_rover
from ..terramechanics.options import resolve_options
from ..variants import SCALES
from .catalogue import PARAMS, apply_causes
from .fitting import Fit
from .record import fit_json, fit_toml, fitted_title, toml_value

# what the rig record of a one-wheel diagnosis holds (causes rig_load, sinkage_offset), SI
RIG_UNITS = {"rig_load_N": "N", "rig_stiffness": "N/m", "sinkage_offset": "m"}
RIG_LAWS = ((("rig_load_N", "rig_stiffness"), "W = rig_load_N - rig_stiffness * sinkage (SI)"),
            (("sinkage_offset",), "measured sinkage = sinkage + sinkage_offset (SI)"))
COVARIANCE_NOTE = ("linearised covariance of the fitted soil parameters about this fitted set (scales "
                   "relative to it); moonraker uncertainty --soil NAME --covariance FILE")


def write_extension(problem, fit: Fit, data, set_dir=None, record=None) -> dict:
    """The fitted causes as a new soil set (kind fitted) and, for traverses, rover set and
    calibration; each set with the fit's ``record`` (:func:`record.fit_toml`: verdict, errors, the
    data's range) where given. Returns the names and paths written."""
    soil_f, run = apply_causes(problem.soil, list(fit.causes), fit.values)
    tag = canonical_hash({"data": _data_hash(data), "fit": fit.values}, n=8)
    out = {"calibration": {k: v * PARAMS[k].display for k, v in run.items()
                           if k not in ("mass_scale", "radius_scale", *RIG_UNITS)}}
    set_dir = Path(set_dir) if set_dir else user_dir()
    if soil_f is not problem.soil:
        out.update(_write_soil(problem, soil_f, fit, data, set_dir, tag, record))
    if "mass_scale" in run and problem.kind == "traverse":
        name = f"{problem.rover.name}-fit-{tag}"
        path = check_output_dir(set_dir / "rover", "fitted set") / f"{name}.toml"
        write_text_atomic(path, _rover_toml(problem.rover, run["mass_scale"], name, fit, data, record))
        out["rover"] = name
        out["rover_path"] = str(path)
    if "radius_scale" in run and problem.kind == "one_wheel":
        w = problem.data.wheel
        name = f"{data.name}-wheel-fit-{tag}"
        path = check_output_dir(set_dir / "wheel", "fitted set") / f"{name}.toml"
        write_text_atomic(path, _wheel_toml(w, run["radius_scale"], fit.stderr["radius_scale"], name, data, record))
        out["wheel"] = name
        out["wheel_path"] = str(path)
    if out["calibration"]:
        out.update(_write_calibration(out["calibration"], fit, data, set_dir, tag, record))
    if any(k in run for k in RIG_UNITS):  # the test rig's, not a simulation's: a record of its own
        out.update(_write_rig(run, fit, data, set_dir, tag, record))
    return out


def _write_soil(problem, soil_f, fit, data, set_dir, tag, record) -> dict:
    """The fitted soil set and (where any soil parameter is determined) its covariance file."""
    name = f"{problem.soil.name}-fit-{tag}"
    path = check_output_dir(set_dir / "soil", "fitted set") / f"{name}.toml"
    write_text_atomic(path, _soil_toml(problem.soil, soil_f, name, fit, data, problem.options, record))
    out = {"soil": name, "soil_path": str(path)}
    cov = soil_covariance(fit)
    if cov["names"]:
        cpath = path.with_name(f"{name}.covariance.json")
        write_json_atomic(cpath, {**cov, "soil": name, "relative_to_set": True, "note": COVARIANCE_NOTE})
        out["covariance_path"] = str(cpath)
    return out


def _write_calibration(calibration, fit, data, set_dir, tag, record) -> dict:
    """The fitted run overrides (offsets, wheel-rate scale) as a calibration file, display units."""
    path = check_output_dir(set_dir / "calibration", "calibration") / f"{data.name}-fit-{tag}.json"
    # the standard errors in the values' (display) units: offsets in degrees
    write_json_atomic(path, {"dataset": data.name, "calibration": calibration,
                             "stderr": {k: fit.stderr[k] * PARAMS[k].display for k in calibration},
                             "units": {k: PARAMS[k].display_unit or PARAMS[k].unit for k in calibration},
                             **fit_json(record)})
    # --calibration NAME finds it in the user's folder
    return {"calibration_path": str(path), "calibration_name": path.stem}


def _write_rig(run, fit, data, set_dir, tag, record) -> dict:
    """The test rig's fitted load law and sinkage gauge offset (SI) as a rig file."""
    rig = [k for k in RIG_UNITS if k in run]  # the test rig's and its gauges', not a simulation's
    path = check_output_dir(set_dir / "rig", "rig load law") / f"{data.name}-rig-fit-{tag}.json"
    law = [text for keys, text in RIG_LAWS if keys[0] in run]
    write_json_atomic(path, {"dataset": data.name, "law": "; ".join(law),
                             "rig": {k: run[k] for k in rig}, "stderr": {k: fit.stderr[k] for k in rig},
                             "units": {k: RIG_UNITS[k] for k in rig}, **fit_json(record)})
    return {"rig": {k: run[k] for k in rig}, "rig_path": str(path)}


def gain(problem, base_err, final) -> dict:
    """The error before and after the extension (``final``; None: none), on the fitting data and
    held out, and where the sinkage is measured its held-out RMSE before and after. Nothing is
    fitted before it, so the base model's held-out error is its error."""
    base_cv_err = base_err  # nothing fitted: held out = overall
    out = {"error_before": base_err["error"],
           "error_after": final.error_after["error"] if final is not None else base_err["error"],
           "held_out_error_before": base_cv_err["error"],
           "held_out_error_after": final.cv_error if final is not None else base_cv_err["error"],
           "held_out_by": problem.groups[0],
           "held_out_model_error_before": base_err["model_error"],
           "held_out_model_error_after": final.cv_model_error if final is not None else base_err["model_error"],
           "details_after": final.error_after if final is not None else base_err}
    if "sinkage_rmse_m" in base_cv_err:  # one-wheel data with measured sinkage
        out["held_out_sinkage_rmse_before_m"] = base_cv_err["sinkage_rmse_m"]
        out["held_out_sinkage_rmse_after_m"] = (final.cv_errors if final is not None else base_cv_err)["sinkage_rmse_m"]
    return out


def soil_covariance(fit: Fit) -> dict:
    """Mean and linearised covariance (SI) of the fitted soil parameters (names as
    :mod:`moonraker_mj.variants` knows them), for ``moonraker uncertainty --soil FITTED
    --covariance``: about the *fitted* set, so a scale (k_scale, kshear_scale, already applied
    in that set) has mean 1 and a relative standard error. A parameter the fit left on a bound
    has no meaningful linearised error: it is left out (listed under ``fixed_at_bound``), as is
    one the data does not determine (an infinite standard error, listed under ``undetermined``)."""
    soil_params = [p.name for c in fit.causes if c.target == "soil" for p in c.params]
    fixed = [n for n in soil_params if n in fit.at_bound]
    undetermined = [n for n in soil_params if n not in fixed and not math.isfinite(fit.stderr[n])]
    names = [n for n in soil_params if n not in fixed and n not in undetermined]
    all_names = [p.name for c in fit.causes for p in c.params]
    idx = [all_names.index(n) for n in names]
    rel = np.array([fit.values[n] if n in SCALES else 1.0 for n in names])
    se = np.array([fit.stderr[n] for n in names]) / rel
    corr = np.asarray(fit.correlation, float) if fit.correlation else np.eye(len(all_names))
    C = corr[np.ix_(idx, idx)] * np.outer(se, se)
    mean = [1.0 if n in SCALES else fit.values[n] for n in names]
    return {"names": names, "mean": mean, "covariance": C.tolist(), "fixed_at_bound": fixed,
            "undetermined": undetermined}


def _data_hash(data) -> str:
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



def _soil_toml(base: ParameterSet, fitted: ParameterSet, name, fit: Fit, data, options, record=None) -> str:
    lines = [f"# Fitted by moonraker diagnose from {data.name}; the literature set {base.name!r} is unchanged.",
             f"name = {json.dumps(name)}", f"title = {json.dumps(fitted_title(base.meta.title, record))}",
             'kind = "fitted"',
             f"source = {json.dumps(f'moonraker diagnose: causes {list(fit.names)} fitted to {data.path}')}",
             f"fitted_from = {json.dumps([str(Path(data.path).resolve()), _data_hash(data)])}",
             f"notes = {json.dumps('fitted values ± standard error: ' + ', '.join(f'{k} = {v:.6g} ± {fit.stderr[k]:.2g}' for k, v in fit.values.items()))}",
             "", "# the model options of the fit: the fitted values hold with these", "[made_for]"]
    for k, v in resolve_options(options).items():
        lines.append(f"{k} = {json.dumps(v)}")
    lines += ["", "[values]"]
    for k, v in dataclasses.asdict(fitted.values).items():
        if v is None:
            continue
        unit = _si_unit("soil", k)
        lines.append(f"{k} = {{ value = {toml_value(v)}, unit = {json.dumps(unit)} }}")
    return "\n".join(lines + fit_toml(record)) + "\n"


def _rover_toml(base: ParameterSet, scale, name, fit: Fit, data, record=None) -> str:
    v = scaled_rover(base, scale).values
    lines = [f"name = {json.dumps(name)}", f"title = {json.dumps(fitted_title(base.meta.title, record))}",
             'kind = "fitted"',
             f"source = {json.dumps(f'moonraker diagnose: rover_weight fitted to {data.path} (x{scale:.4f})')}",
             "", "[values]", f"wheel_set = {json.dumps(v.wheel_set)}",
             f"body_mass = {v.body_mass!r}", f"body_inertia = {toml_value(list(v.body_inertia))}",
             f"wheel_mass = {v.wheel_mass!r}", f"wheel_inertia = {toml_value(list(v.wheel_inertia))}",
             f"wheel_positions = {toml_value([list(p) for p in v.wheel_positions])}"]
    if v.body_size:
        lines.append(f"body_size = {toml_value(list(v.body_size))}")
    return "\n".join(lines + fit_toml(record)) + "\n"


def _wheel_toml(wheel: ParameterSet, scale, se, name, data, record=None) -> str:
    v = wheel.values
    r = v.r * scale
    lines = [f"# Fitted by moonraker diagnose from {data.name}: the data fit a wheel of radius {r:.5g} m "
             f"(± {v.r * se:.2g} m), not the {v.r:g} m of its [wheel] table.",
             f"name = {json.dumps(name)}", 'kind = "fitted"',
             f"title = {json.dumps(fitted_title(wheel.meta.title or f'wheel of {data.name}', record))}",
             f"source = {json.dumps(f'moonraker diagnose: wheel_radius fitted to {data.path} (x{scale:.4f} ± {se:.2g})')}",
             "", "[values]", f"r = {r!r}", f"b = {v.b!r}", f"grouser_count = {v.grouser_count}",
             f"grouser_height = {v.grouser_height!r}"]
    return "\n".join(lines + fit_toml(record)) + "\n"


def _si_unit(kind, key):
    return field_specs(SCHEMAS[kind])[key].unit
