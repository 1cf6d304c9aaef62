"""A one-wheel dataset's scorecard in the field's own terms: the metric by which the authors of a
single-wheel dataset judge a model, per slip angle, for the base set, a fitted set in sample and
the same set held out (each slip angle predicted by the set fitted without it).

The metric (Pavlov & Johnson's script, as ``../shared/data/cmu-3d-terramechanics/anchor-scorecard.md``
defines it): the model is driven by each condition's measured load Fz; per condition the signed
errors e_Fx = (Fx_model − Fx_data)/Fz × 100, e_Fy likewise for the side force opposing the
sliding, and e_z = (z_model − z_data)/r × 100; per slip angle their mean and **population** SD
(÷ N) over its conditions; and the mean absolute errors in N (and mm) over β = 0–60°. Signs: a
positive Fx error is more traction (less resistance) than measured, a negative Fy error too
little side force. The fitted set's causes and values come from its fit record
(:func:`fitted_causes`), so any set ``moonraker diagnose`` writes can be scored, and the held-out
folds refit those causes from those values on the other slip angles (:func:`held_out_by_slip_angle`).
The anchors, other models' figures on the same metric, are data files with their provenance
(:func:`load_anchors`)."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np

from ..errors import MoonrakerError
from ..measured import OneWheelDataset, load_dataset, select_rows
from ..parameters import ParameterSet, load_soil
from .catalogue import CATALOGUE, apply_causes
from .fitting import fit_causes
from .problems import OneWheelProblem, dataset_options, options_for

SETS = ("baseline", "in_sample", "held_out")
MAE_MAX_BETA_DEG = 60.0       # the mean absolute errors are over β = 0–60° (the anchors' convention)
FOLD_MAX_NFEV = 60            # least-squares steps of each held-out fold's refit, from the set's values
ANCHOR_DIR = Path(__file__).with_name("anchors")
ROW_KEYS = ("Fx_mean_pct", "Fx_sd_pct", "Fy_mean_pct", "Fy_sd_pct", "sinkage_mean_pct_r", "sinkage_sd_pct_r")


# --- the metric -------------------------------------------------------------------------------
def authors_errors(pred, data: OneWheelDataset) -> dict:
    """Each row's signed errors in the authors' metric: ``Fx``, ``Fy`` in % of the measured load
    (Fy as the side force opposing the sliding: ours is negative for β ≥ 0, so its error is
    −(Fy_model − Fy_data)/Fz there, and +(…) for β < 0), and ``sinkage`` in % of the wheel radius
    (NaN without measured sinkage)."""
    W = data.load
    side = np.where(data.beta < 0, 1.0, -1.0)
    out = {"Fx": 100.0 * (pred["Fx_N"] - data.outputs["Fx_N"]) / W,
           "Fy": 100.0 * side * (pred["Fy_N"] - data.outputs["Fy_N"]) / W}
    z = data.outputs.get("sinkage_m")
    out["sinkage"] = (100.0 * (pred["sinkage_m"] - z) / data.wheel.values.r if z is not None
                      else np.full(W.shape, np.nan))
    return out


def per_slip_angle(errors: dict, beta_deg, label: str) -> list[dict]:
    """Per slip angle (``beta_deg`` rounded to the degree) the rows' count and the mean and
    population SD (÷ N) of each error of ``errors`` (:func:`authors_errors`), as the JSON's rows."""
    b = np.round(np.asarray(beta_deg, float))
    rows = []
    for ang in np.unique(b):
        m = b == ang
        row = {"set": label, "beta_deg": float(ang), "n": int(m.sum())}
        for key, name in (("Fx", "Fx"), ("Fy", "Fy"), ("sinkage", "sinkage")):
            e = errors[key][m]
            unit = "pct_r" if key == "sinkage" else "pct"
            finite = bool(np.all(np.isfinite(e)))
            row[f"{name}_mean_{unit}"] = float(np.mean(e)) if finite else None
            row[f"{name}_sd_{unit}"] = float(np.std(e)) if finite else None  # population SD (ddof 0)
        rows.append(row)
    return rows


def mean_absolute_errors(pred, data: OneWheelDataset, max_beta_deg=MAE_MAX_BETA_DEG) -> dict:
    """Mean absolute errors over the rows with |β| ≤ ``max_beta_deg``: ``Fx``, ``Fy`` [N],
    ``sinkage_mm`` (None without measured sinkage), and ``n``, the rows counted."""
    m = np.abs(np.degrees(data.beta)) <= max_beta_deg + 1e-9
    out = {k: float(np.mean(np.abs(pred[f"{k}_N"][m] - data.outputs[f"{k}_N"][m]))) if m.any() else None
           for k in ("Fx", "Fy")}
    z = data.outputs.get("sinkage_m")
    out["sinkage_mm"] = float(1e3 * np.mean(np.abs(pred["sinkage_m"][m] - z[m]))) if z is not None and m.any() else None
    out["n"] = int(m.sum())
    return out


def rmse_over_load(pred, data: OneWheelDataset) -> dict:
    """RMSE of Fx/W and Fy/W over every row (90° included)."""
    W = data.load
    return {k: float(np.sqrt(np.mean(((pred[f"{k}_N"] - data.outputs[f"{k}_N"]) / W) ** 2))) for k in ("Fx", "Fy")}


# --- the fitted set ---------------------------------------------------------------------------
def fitted_causes(soil: ParameterSet) -> tuple[list, dict, str]:
    """The catalogue causes, their fitted SI values and the base set of a fitted soil set, from its
    fit record (``causes``, ``[fit.values]``, ``base_set``, as ``moonraker diagnose`` writes them).
    Refused, naming the set: not a fitted set, a record without its causes, a cause not in the
    catalogue, a parameter without its value."""
    where = f"--set {soil.meta.name}"
    fit = soil.meta.fit
    if soil.meta.kind != "fitted":
        raise MoonrakerError(f"{where}: a {soil.meta.kind} set, not one fitted by moonraker diagnose (the scorecard "
                             "refits its causes with each slip angle held out)")
    if not fit.get("causes") or "base_set" not in fit:
        raise MoonrakerError(f"{where}: its [fit] record does not name its causes, values and base set (written by "
                             "an older version?): run moonraker diagnose again to write them")
    causes = []
    for name in fit["causes"]:
        if name not in CATALOGUE:
            raise MoonrakerError(f"{where}: [fit] causes: {name!r} is not a cause of the catalogue "
                                 f"({', '.join(CATALOGUE)})")
        causes.append(CATALOGUE[name])
    values = fit.get("values", {})
    for p in (p for c in causes for p in c.params):
        if p.name not in values:
            raise MoonrakerError(f"{where}: [fit.values] has no {p.name} (of the cause "
                                 f"{next(c.name for c in causes if p in c.params)})")
    return causes, {p.name: values[p.name] for c in causes for p in c.params}, fit["base_set"]


def held_out_by_slip_angle(problem: OneWheelProblem, causes, values, progress=None):
    """Each slip angle predicted by the ``causes`` refitted without it, from the set's ``values``
    (SI): returns (the assembled predictions, the folds: per slip angle its ``beta_deg``, the rows
    it holds out ``test`` (a mask) and the fold's fitted ``values``). A cause without a parameter
    is taken as it is in every fold."""
    say = progress or (lambda m: None)
    b = np.round(np.degrees(problem.data.beta))
    assembled, folds = {}, []
    for ang in np.unique(b):
        test = b == ang
        f = fit_causes(problem, causes, mask=~test, start=values, max_nfev=FOLD_MAX_NFEV)
        pred = problem.predict(*apply_causes(problem.soil, causes, f.values))
        for k, v in pred.items():
            if isinstance(v, np.ndarray) and v.shape == test.shape:
                assembled.setdefault(k, np.zeros_like(v, dtype=float))[test] = v[test]
        folds.append({"beta_deg": float(ang), "test": test, "values": dict(f.values)})
        say(f"  held out {ang:g}°: refitted on the other {int((~test).sum())} rows (χ²/dof {f.reduced_chi2:.2f})")
    return assembled, folds


# --- the scorecard ----------------------------------------------------------------------------
def scorecard(data, fitted=None, *, select=None, progress=None) -> dict:
    """The scorecard of a one-wheel dataset (a path or a loaded dataset of condition means): the
    authors' metric per slip angle for the dataset's base set, and with ``fitted`` (a fitted soil
    set, by name, path or loaded) in sample and held out; MAE over 0–60° and RMSE over the load
    per set. ``select``: the rows scored, by their conditions (:func:`measured.select_rows`, e.g.
    ``"slip_angle_deg <= 75"`` for a set fitted on that range, whose held-out folds should not be
    refitted with rows it never saw). Returns ``{"wheel", "rows", "mae_N", "rmse_over_load"}``
    (the ``--json``); every set is scored on the same rows (those the model solves under every
    set's options). Where the data carry static tests (the wheel pushed straight down) also
    ``static_tests``: their count, whether the folds were refitted with them (as the set's own
    diagnosis did, :func:`_fold_problem`) and the static sinkage RMSE [mm] of the base set and the
    fitted set (the same set at rest and rolling; no fold holds a static test out)."""
    say = progress or (lambda m: None)
    data = load_dataset(data) if isinstance(data, (str, Path)) else data
    if select:
        data, chosen = select_rows(data, select)
        say(f"--select {select!r}: {chosen['rows_kept']} rows scored, {chosen['rows_left_out']} left out")
    data = _condition_means(data)
    problems = _problems(data, fitted)
    d = problems["baseline"].data
    beta = np.degrees(d.beta)
    preds = {"baseline": problems["baseline"].predict(problems["baseline"].soil)}
    static = {"baseline": problems["baseline"].errors(preds["baseline"]).get("static_sinkage_rmse_m")}
    if fitted is not None:
        fp, soil_f, causes, values = problems["fitted"]
        folds = _fold_problem(fp, soil_f, say)
        say(f"scorecard {d.name}: {len(d)} condition means, {soil_f.meta.name} ({', '.join(c.name for c in causes)})")
        preds["in_sample"] = fp.predict(soil_f, apply_causes(fp.soil, causes, values)[1])
        static["in_sample"] = fp.errors(preds["in_sample"]).get("static_sinkage_rmse_m")
        preds["held_out"] = held_out_by_slip_angle(folds, causes, values, say)[0]
    rows = [r for k, p in preds.items() for r in per_slip_angle(authors_errors(p, d), beta, k)]
    card = {"wheel": d.wheel.meta.name or "the [wheel] table", "rows": rows,
            "mae_N": {k: {q: v for q, v in mean_absolute_errors(p, d).items() if q != "n"} for k, p in preds.items()},
            "rmse_over_load": {k: rmse_over_load(p, d) for k, p in preds.items()}}
    if d.static:  # the wheel pushed straight down: the same set at rest (a set, not a fold: never held out)
        card["static_tests"] = {"tests": len(d.static), "in_folds": fitted is not None and bool(folds.static),
                                "sinkage_rmse_mm": {k: None if v is None else 1e3 * v for k, v in static.items()}}
    return card


def _fold_problem(fp: OneWheelProblem, soil_f: ParameterSet, say) -> OneWheelProblem:
    """The problem the held-out folds are refitted on: ``fp`` with the data's static tests where
    the set was fitted with static tests (its record's ``static_tests``: every fold of its
    diagnosis had them), without them where it was not (its folds then refit what it was fitted to)."""
    fitted_static = bool(soil_f.meta.fit.get("static_tests"))
    if fitted_static and not fp.data.static:
        say(f"  {soil_f.meta.name} was fitted with static tests; these data carry none: its folds are refitted on the "
            "rows alone")
    if fitted_static or not fp.data.static:
        return fp
    return OneWheelProblem(dataclasses.replace(fp.data, static=()), fp.options)


def _condition_means(data):
    """The dataset as condition means: refused where it is not one-wheel data or holds single
    trials (the metric is over the conditions' means, not the trials)."""
    if not isinstance(data, OneWheelDataset):
        raise MoonrakerError(f"{data.name}: the scorecard is for one-wheel data (a slip-ratio × slip-angle "
                             "test), not traverses or a table of runs")
    trial = data.groups.get("trial")
    if trial is not None and len(np.unique(trial)) > 1:
        raise MoonrakerError(f"{data.path}: holds {len(np.unique(trial))} trials per condition; the authors' metric "
                             "is over the condition means (for the CMU data: the folder, or "
                             "single_wheel_slip_angle_condition_means_smooth.csv)")
    if len(np.unique(np.round(np.degrees(data.beta)))) < 2:
        raise MoonrakerError(f"{data.name}: one slip angle only; the scorecard holds out each slip angle in turn "
                             "and needs two or more")
    return data


def _problems(data: OneWheelDataset, fitted) -> dict:
    """The base set's problem and (with ``fitted``) the fitted set's: (problem on its base set and
    options, the fitted soil, its causes, their values), both on the rows every set solves."""
    base = OneWheelProblem(data, dataset_options(data, load_soil(data.soil)))
    if fitted is None:
        return {"baseline": base}
    soil_f = fitted if isinstance(fitted, ParameterSet) else load_soil(fitted)
    causes, values, base_set = fitted_causes(soil_f)
    options = options_for(soil_f)
    fp = OneWheelProblem(dataclasses.replace(base.data, soil=base_set), options)
    # one set's options solve fewer rows (a sinkage past its limit): every set is scored on those alone
    if len(fp.data) < len(base.data):
        base = OneWheelProblem(dataclasses.replace(fp.data, soil=data.soil), base.options)
    elif len(base.data) < len(fp.data):
        fp = OneWheelProblem(dataclasses.replace(base.data, soil=base_set), options)
    return {"baseline": base, "fitted": (fp, soil_f, causes, values)}


# --- the anchors ------------------------------------------------------------------------------
def load_anchors(wheel_name, path=None) -> dict | None:
    """Other models' figures on the same metric for a wheel: ``path`` (a TOML file), else the
    package's file for the wheel set ``wheel_name`` (``anchors/<wheel>.toml``), else None. A
    file: ``source`` (text), and per model ``[model.NAME]`` with ``title``, optional ``rows``
    (``[beta_deg, Fx mean, Fx SD, Fy mean, Fy SD, sinkage mean, sinkage SD]``, % of load and
    of r) and ``mae`` (``Fx``, ``Fy`` [N], ``sinkage_mm``)."""
    p = Path(path) if path else ANCHOR_DIR / f"{wheel_name}.toml"
    if not p.is_file():
        if path:
            raise MoonrakerError(f"--anchors {path}: no such file")
        return None
    try:
        doc = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MoonrakerError(f"{p}: not a TOML file ({exc})") from None
    models = doc.get("model")
    if not isinstance(models, dict) or not models:
        raise MoonrakerError(f"{p}: no [model.NAME] tables")
    out = {}
    for name, m in models.items():
        rows = m.get("rows", [])
        if not isinstance(rows, list) or any(not isinstance(r, list) or len(r) != 7 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in r) for r in rows):
            raise MoonrakerError(f"{p}: [model.{name}] rows must be lists of 7 numbers "
                                 "(beta_deg, Fx mean, Fx SD, Fy mean, Fy SD, sinkage mean, sinkage SD)")
        out[name] = {"title": str(m.get("title", name)),
                     "rows": [{"beta_deg": float(r[0]), **dict(zip(ROW_KEYS, map(float, r[1:])))} for r in rows],
                     "mae": {k: float(v) for k, v in m.get("mae", {}).items()}}
    return {"source": str(doc.get("source", "")), "path": str(p), "models": out}


# --- in words ---------------------------------------------------------------------------------
SET_TITLES = {"baseline": "base set", "in_sample": "fitted, in sample", "held_out": "fitted, held out"}


def scorecard_lines(card: dict, anchors: dict | None = None) -> list[str]:
    """The scorecard in words: per slip angle each set's Fx, Fy and sinkage errors (mean ± population
    SD, % of load and of r) beside the ``anchors``' first model with rows; then the MAE over 0–60°
    and the RMSE over the load per set, the anchors' MAE beside."""
    sets = [s for s in SETS if s in card["mae_N"]]
    ref = next((m for m in (anchors or {}).get("models", {}).values() if m["rows"]), None)
    by = {(r["set"], r["beta_deg"]): r for r in card["rows"]}
    betas = sorted({r["beta_deg"] for r in card["rows"]})
    lines = [f"scorecard, {card['wheel']}: (model − data)/Fz in % (sinkage in % of r), mean ± SD over each slip "
             "angle's conditions"] + ([f"  anchor: {ref['title']}"] if ref else [])
    for b in betas:
        lines.append(f"  β {b:4.0f}°  n {by[(sets[0], b)]['n']}")
        for s in sets:
            lines.append(f"    {SET_TITLES[s]:18s} {_triple(by[(s, b)])}")
        arow = next((r for r in ref["rows"] if abs(r["beta_deg"] - b) < 0.5), None) if ref else None
        if arow:
            lines.append(f"    {'anchor':18s} {_triple(arow)}")
    lines.append(f"MAE over β 0–{MAE_MAX_BETA_DEG:g}° (Fx N, Fy N, sinkage mm):")
    n = sum(r["n"] for r in card["rows"] if r["set"] == sets[0] and abs(r["beta_deg"]) <= MAE_MAX_BETA_DEG)
    for s in sets:
        m = card["mae_N"][s]
        lines.append(f"  {SET_TITLES[s]:20s} {_num(m['Fx'])}  {_num(m['Fy'])}  {_num(m['sinkage_mm'])}  ({n} rows)")
    for m in (anchors or {}).get("models", {}).values():
        if m["mae"]:
            a = m["mae"]
            lines.append(f"  anchor: {m['title']}: {_num(a.get('Fx'))}  {_num(a.get('Fy'))}  {_num(a.get('sinkage_mm'))}")
    lines.append("RMSE over the load, every row (Fx/W, Fy/W): " + "; ".join(
        f"{SET_TITLES[s]} {card['rmse_over_load'][s]['Fx']:.3f}, {card['rmse_over_load'][s]['Fy']:.3f}" for s in sets))
    st = card.get("static_tests")
    if st:
        rm = st["sinkage_rmse_mm"]
        lines.append(f"the wheel pushed straight down ({st['tests']} static tests"
                     + (", in every held-out fold's training data" if st["in_folds"] else "") + "), sinkage RMSE: "
                     + "; ".join(f"{SET_TITLES[s].split(',')[0]} {_num(rm[s], '.1f')} mm" for s in rm))
    return lines


def _triple(r) -> str:
    """Fx, Fy and sinkage as mean ± SD."""
    return "  ".join(f"{k} {_num(r[f'{k}_mean_{u}'], '+6.1f')} ± {_num(r[f'{k}_sd_{u}'], '5.1f')}"
                     for k, u in (("Fx", "pct"), ("Fy", "pct"), ("sinkage", "pct_r")))


def _num(v, fmt=".2f") -> str:
    return "—" if v is None else format(v, fmt)
