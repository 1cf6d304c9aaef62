"""The extension and its gain: the selected causes with their fitted values written as new sets
(kind ``fitted``, with provenance and the fit's record) in the user folder, usable by name, and the
error before and after, on the fitting data and held out."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from .._io import canonical_hash, check_output_dir, write_json_atomic, write_text_atomic
from ..parameters import ParameterSet, user_dir
from ..parameters.schema import SCHEMAS, WHEEL_KEYS, RoverWheel, field_specs
from ..sim import scaled_rover
from ..sim.scene import rover_mjcf
from ..terramechanics.options import resolve_options
from ..variants import SCALES
from .catalogue import CATALOGUE, PARAMS, WHEEL_SCALES, apply_causes, wheel_of
from .fitting import Fit
from .record import data_hash, fit_json, fit_toml, fitted_title, toml_value

# what the rig record of a one-wheel diagnosis holds (causes rig_load, sinkage_offset), SI
RIG_UNITS = {"rig_load_N": "N", "rig_stiffness": "N/m", "sinkage_offset": "m"}
RIG_LAWS = ((("rig_load_N", "rig_stiffness"), "W = rig_load_N - rig_stiffness * sinkage (SI)"),
            (("sinkage_offset",), "measured sinkage = sinkage + sinkage_offset (SI)"))
PARAM_CAUSE = {p.name: c.name for c in CATALOGUE.values() for p in c.params}  # a parameter's cause
COVARIANCE_NOTE = ("linearised covariance of the fitted soil parameters about this fitted set (scales "
                   "relative to it); moonraker uncertainty --soil NAME --covariance FILE")


def write_extension(problem, fit: Fit, data, set_dir=None, record=None) -> dict:
    """The fitted causes as a new soil set (kind fitted) and, for traverses, rover set and
    calibration; each set with the fit's ``record`` (:func:`record.fit_toml`: verdict, errors, the
    data's range) where given. Returns the names and paths written."""
    soil_f, run = apply_causes(problem.soil, list(fit.causes), fit.values)
    tag = canonical_hash({"data": data_hash(data), "fit": fit.values}, n=8)
    out = {"calibration": {k: v * PARAMS[k].display for k, v in run.items()
                           if k not in ("mass_scale", *WHEEL_SCALES, *RIG_UNITS)}}
    set_dir = Path(set_dir) if set_dir else user_dir()
    if soil_f is not problem.soil:
        out.update(_write_soil(problem, soil_f, fit, data, set_dir, tag, record))
    if "mass_scale" in run and problem.kind == "traverse":
        name = f"{problem.rover.name}-fit-{tag}"
        path = check_output_dir(set_dir / "rover", "fitted set") / f"{name}.toml"
        write_text_atomic(path, _rover_toml(problem.rover, run["mass_scale"], name, fit, data, record))
        out["rover"] = name
        out["rover_path"] = str(path)
    if any(k in run for k in WHEEL_SCALES) and problem.kind == "one_wheel":
        name = f"{data.name}-wheel-fit-{tag}"
        path = check_output_dir(set_dir / "wheel", "fitted set") / f"{name}.toml"
        write_text_atomic(path, _wheel_toml(problem.data.wheel, run, fit.stderr, name, data, record))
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
           "details_after": final.error_after if final is not None else base_err,
           # held out per output (Fx/W, Fy/W, sinkage): what the findings and the benchmark compare
           "held_out_details_after": final.cv_errors if final is not None else base_err}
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


def _soil_toml(base: ParameterSet, fitted: ParameterSet, name, fit: Fit, data, options, record=None) -> str:
    lines = [f"# Fitted by moonraker diagnose from {data.name}; the literature set {base.name!r} is unchanged.",
             f"name = {json.dumps(name)}", f"title = {json.dumps(fitted_title(base.meta.title, record))}",
             'kind = "fitted"',
             f"source = {json.dumps(f'moonraker diagnose: causes {list(fit.names)} fitted to {data.path}')}",
             f"fitted_from = {json.dumps([str(Path(data.path).resolve()), data_hash(data)])}",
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
    """The rover set ``base`` with its masses and inertias × ``scale``: its MJCF (the resolved
    path, so that the set works from the user's folder) and ``[[wheels]]`` tables copied, the
    masses, inertias and geometry it gives scaled (a rover set without masses, whose MJCF's hold,
    is scaled by ``mass_scale`` in its runs: the set's notes say by how much)."""
    v = scaled_rover(base, scale).values
    source = f"moonraker diagnose: rover_weight fitted to {data.path} (x{scale:.4f})"
    lines = [f"name = {json.dumps(name)}", f"title = {json.dumps(fitted_title(base.meta.title, record))}",
             'kind = "fitted"', f"source = {json.dumps(source)}"]
    if not v.has_masses:
        lines.append(f"notes = {json.dumps(f'the masses are the MJCF’s: run with mass_scale = {scale:.4f}')}")
    lines += ["", "[values]", f"wheel_set = {json.dumps(v.wheel_set)}"]
    if v.mjcf is not None:  # (none: Moonraker's MJCF)
        lines.append(f"mjcf = {json.dumps(str(rover_mjcf(base)))}")
    for key in ("body_mass", "body_inertia", "wheel_mass", "wheel_inertia", "wheel_positions", "body_size"):
        x = getattr(v, key)
        if x is not None:
            lines.append(f"{key} = {toml_value(x)}")
    for w in v.wheels:  # the [[wheels]] tables as the base set gives them (defaults left out)
        lines += ["", "[[wheels]]"] + [f"{k} = {json.dumps(getattr(w, k))}" for k in WHEEL_KEYS
                                       if getattr(w, k) != getattr(RoverWheel(), k)]
    return "\n".join(lines + fit_toml(record)) + "\n"


def _wheel_toml(wheel: ParameterSet, run, stderr, name, data, record=None) -> str:
    """The dataset's wheel with the fitted wheel causes' factors (radius, width, slip radius) as a
    wheel set, each factor ± its standard error in the header and the source."""
    v, w = wheel.values, wheel_of(wheel, run).values
    scales = {k: run[k] for k in WHEEL_SCALES if k in run}
    said = ", ".join(f"{WHEEL_SCALES[k]} = {getattr(w, WHEEL_SCALES[k]):.5g} m (x{x:.4f} ± {stderr[k]:.2g})"
                     for k, x in scales.items())
    causes = ", ".join(PARAM_CAUSE[k] for k in scales)
    lines = [f"# Fitted by moonraker diagnose from {data.name}: the data fit a wheel with {said}, not the geometry "
             "of its [wheel] table.",
             f"name = {json.dumps(name)}", 'kind = "fitted"',
             f"title = {json.dumps(fitted_title(wheel.meta.title or f'wheel of {data.name}', record))}",
             f"source = {json.dumps(f'moonraker diagnose: {causes} fitted to {data.path} ({said})')}",
             "", "[values]", f"r = {w.r!r}", f"b = {w.b!r}", f"grouser_count = {v.grouser_count}",
             f"grouser_height = {v.grouser_height!r}"]
    if w.slip_radius is not None:
        lines.append(f"slip_radius = {w.slip_radius!r}")
    return "\n".join(lines + fit_toml(record)) + "\n"


def _si_unit(kind, key):
    return field_specs(SCHEMAS[kind])[key].unit
