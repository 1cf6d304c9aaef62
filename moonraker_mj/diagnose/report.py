"""The written report of a diagnosis: its result as JSON, the Markdown text, and the figures
(:mod:`moonraker_mj.diagnose.plots`), in one folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._io import check_output_dir, write_json_atomic, write_text_atomic
from .confounding import confounding_lines
from .fitting import rough_warning
from .floor import floor_table_markdown
from .plots import report_figures
from .priors import knowledge_lines
from .residuals import bin_name, bin_outputs, fmt_residual


def write_report(problem, result, base_pred, after, report_dir, held_out=None) -> dict:
    """Plots of measured against simulated (before, and ``after`` the extension: its prediction or
    None; ``held_out``: the extension's held-out predictions, each group's from the fit without it,
    :func:`cross_validate`) and the result as JSON and Markdown."""
    out = check_output_dir(report_dir, "--report")
    files = report_figures(problem, base_pred, after, held_out, out)
    write_json_atomic(out / "diagnosis.json", result)
    md = report_markdown(problem, result)
    md += [f"![{k}]({Path(v).name})" for k, v in files.items()]
    write_text_atomic(out / "report.md", "\n".join(md) + "\n")
    files["markdown"] = str(out / "report.md")
    return files


def report_markdown(problem, result) -> list[str]:
    """The report's Markdown lines (without the figures): verdict, noise and baseline, the
    candidates, the gain and the search's last steps, then where the model is wrong, the static
    tests, the sinkage split and the model family's floor, where the result has them."""
    md = _summary_markdown(result) + _data_markdown(result) + _candidates_markdown(result) + _gain_markdown(result)
    md += _search_markdown(result)
    rough = rough_warning(result.get("stderr_check"))
    if rough:
        md += [f"**Standard errors:** {rough}", ""]
    conf = confounding_lines(result) + knowledge_lines(result)
    if conf:  # what the data cannot tell apart, and the run that would
        md += ["## What these data cannot separate", ""] + [f"* {line}" for line in conf] + [""]
    md += _where_markdown(result)
    if result.get("static_tests"):
        md += _static_markdown(result["static_tests"], problem.static["sinkage_m"])
    if result.get("sinkage_split"):
        md += _split_markdown(result["sinkage_split"])
    if result.get("model_family_floor"):
        md += _floor_markdown(result["model_family_floor"])
    return md


def _summary_markdown(result) -> list[str]:
    named = result.get("named")
    lead = (f"leading candidate: `{result['cause']}`, not named: the data cannot single it out"
            if named is not None and result["cause"] not in named and result["cause"] not in ("none", "unexplained")
            else f"cause: `{result['cause']}`")
    return [f"# Diagnosis of {result['dataset']}", "", f"**Verdict:** {result['verdict']} ({lead})",
            "", f"Noise: {result['noise']}. Baseline error {result['baseline_error']['error']:.4f}, "
            f"χ² per point {result['baseline_chi2_per_point']:.2f}."
            + (f" Noise model: {result['noise_model']}." if "noise_model" in result else "")
            + (f" Wheel rates: {result['wheel_rates']}." if "wheel_rates" in result else "")
            + "".join(f" {m['run']}: logged rates {m['measured_over_commanded']:.3f} × the commanded, left − right "
                      f"{100 * m['left_minus_right_over_mean']:+.1f} %." for m in result.get("measured_wheel_rates", [])),
            ""]


def _data_markdown(result) -> list[str]:
    """What the reader said of the data: its warnings, and the rows left out as beyond what the
    model solves (each with its reason), none where there is nothing to say."""
    md = []
    if result.get("warnings"):
        md += ["**Warnings about the data:**", ""] + [f"* {w}" for w in result["warnings"]] + [""]
    out = result.get("rows_out_of_domain") or []
    if out:
        md += [f"**Rows left out** ({len(out)} of {result.get('rows_read', result['rows'] + len(out))}: beyond what "
               "the model solves; not in the fit nor in the error):", "", "| row | column | value | reason |",
               "|---|---|---|---|"] + [f"| {e['row']} | {e['column']} | {e['value']:.4g} | {e['reason']} |" for e in out]
        md.append("")
    return md


def _candidates_markdown(result) -> list[str]:
    md = ["| candidate | ΔBIC | χ²/dof | error after | held-out error | parameters |", "|---|---|---|---|---|---|"]
    for c in result["candidates"]:
        ps = ", ".join(f"{k} = {v:.4g} ± {c['stderr'][k]:.2g} {c['units'][k]}" for k, v in c["params"].items())
        ho = "" if c["held_out_error"] is None else f"{c['held_out_error']:.4f}"
        how = {"step": " (screened)", "prediction": f" (predicted ΔBIC {c.get('delta_bic_predicted', 0.0):+.1f})"}
        md.append(f"| {c['name']}{how.get(c.get('screened'), '')} | {c['delta_bic']:.1f} | "
                  f"{c['chi2_per_dof']:.2f} | {c['error_after']:.4f} | {ho} | {ps} |")
    if any(c.get("screened") for c in result["candidates"]):
        md += ["", "(screened: one Gauss–Newton step of the likelihood from the base model, not fitted to "
                   "convergence; its ΔBIC is a lower bound. Predicted: the step's linearised gain, the noise "
                   "held at the base model's, far below the best's, so the step was not simulated; its ΔBIC "
                   "is the base model's, −k ln n)"]
    if result.get("not_fitted"):
        md += [""] + [f"Not fitted: `{n['name']}`, {n['reason']}." for n in result["not_fitted"]]
    return md


def _gain_markdown(result) -> list[str]:
    g = result["gain"]
    sink = (f" Held-out sinkage RMSE {1e3 * g['held_out_sinkage_rmse_before_m']:.2f} → "
            f"{1e3 * g['held_out_sinkage_rmse_after_m']:.2f} mm." if "held_out_sinkage_rmse_before_m" in g else "")
    return ["", f"Gain: error {g['error_before']:.4f} → {g['error_after']:.4f}; held out ({g['held_out_by']}) "
            f"{g['held_out_error_before']:.4f} → {g['held_out_error_after']:.4f}.{sink}", ""]


def _search_markdown(result) -> list[str]:
    """The steps after the forward search: the swaps made, the causes dropped (or kept); the rows
    selected, the stages from a fitted soil, the passes."""
    search = result.get("search", {})
    steps = [f"swapped `{w['out']}` → `{w['in']}` (ΔBIC {w['delta_bic']:+.1f}, held out {w['held_out_error']:.4f})"
             for w in search.get("swaps", [])]
    steps += [f"dropped `{d['out']}` (ΔBIC {d['delta_bic']:+.1f} without it, held out {d['held_out_error_before']:.4f} "
              f"→ {d['held_out_error']:.4f})" for d in search.get("pruned", [])]
    if search.get("prune") and not search.get("pruned") and len(result["causes"]) > 1:
        steps.append("the backward check kept every cause (each, dropped, leaves a significantly worse set that "
                     "predicts held-out data worse)")
    md = ["After the forward search: " + "; ".join(steps) + ".", ""] if steps else []
    sel = result.get("selection")
    if sel:
        md += [f"Rows: {sel['rows_kept']} of {sel['rows_kept'] + sel['rows_left_out']} ({sel['expression']}); the "
               "others are in neither the fit nor the errors.", ""]
    if search.get("stages"):
        md += [f"From the fitted soil `{result['soil']}`: first the wheel's and the test's causes ("
               + ", ".join(f"`{n}`" for n in search["stages"][0]) + "), then every cause.", ""]
    if len(search.get("passes_made") or []) > 1:
        md += ["Passes (each from the set the last left): " + "; ".join(
            f"{' + '.join(p['causes'])}, held out {p['held_out_error']:.4f}" for p in search["passes_made"]) + ".", ""]
    return md


def _where_markdown(result) -> list[str]:
    """The report's section on where the residuals sit, before and after the extension."""
    before, after = result["residuals_by_bin"], result.get("residuals_by_bin_after")
    md = ["## Where the model is wrong", ""] + [f"* {line}" for line in result.get("where", [])] + [""]
    if result["kind"] == "traverse":
        return md + _traverse_bins_markdown(before, after)
    outputs = bin_outputs(before)
    md += ["RMS residual per bin (forces over the load W), before → after the extension; in brackets "
           "in units of the measurement noise σ.", "",
           "| bin | rows | " + " | ".join(outputs) + " |", "|---|---|" + "---|" * len(outputs)]
    for label, rows in before.items():
        rows_after = {tuple(r["range"]): r for r in (after or {}).get(label, [])}
        for r in rows:
            a = rows_after.get(tuple(r["range"]))
            cells = [fmt_residual(r[k]) + (f" → {fmt_residual(a[k])}" if a is not None else "") for k in outputs]
            n = f"{r['n']}" + (f" ({r['bogged']} bogged)" if r["bogged"] else "")
            md.append(f"| {bin_name(label, r)} | {n} | " + " | ".join(cells) + " |")
    return md + [""]


def _traverse_bins_markdown(before, after) -> list[str]:
    md = ["| run | slope | heading | x RMS | y RMS | yaw RMS | mean y residual by third of the run |",
          "|---|---|---|---|---|---|---|"]
    for which, bins in (("before", before), ("after", after)):
        for r in (bins or {}).get("by_run_and_time", []):
            if r.get("y_rms") is None:
                md.append(f"| {r['run']} ({which}) | {r['slope_deg']:g}° | {r['heading_deg']:g}° | failed | | | |")
                continue
            thirds = ", ".join(f"{v:+.1f}σ" for v in r["y_residual_sigma_by_time_third"])
            md.append(f"| {r['run']} ({which}) | {r['slope_deg']:g}° | {r['heading_deg']:g}° | "
                      f"{1e3 * r['x_rms']:.1f} mm | {1e3 * r['y_rms']:.1f} mm | {r['yaw_rms']:.2f}° | {thirds} |")
    return md + [""]


def _static_markdown(st, meas) -> list[str]:
    """The static tests: their sinkage RMSE before and after, and per load the measured sinkage of
    every test (``meas``, tests × loads) against the model's."""
    md = ["## The static tests", "",
          f"{len(st['tests'])} tests of the wheel pushed straight down, {st['residuals']} sinkages at "
          f"{min(st['loads_N']):.3g}–{max(st['loads_N']):.3g} N, fitted with the rows (never held out): static "
          f"sinkage RMSE {1e3 * st['sinkage_rmse_before_m']:.1f} mm before, "
          f"{1e3 * st['sinkage_rmse_after_m']:.1f} mm after.", "",
          "| load | measured (tests) | model before | model after |", "|---|---|---|---|"]
    mm = lambda v: "–" if v is None or not np.isfinite(v) else f"{1e3 * v:.1f}"  # noqa: E731
    for j, W in enumerate(st["loads_N"]):
        z = ", ".join(f"{1e3 * v:.1f}" for v in meas[:, j] if np.isfinite(v))
        md.append(f"| {W:.3g} N | {z} mm | {mm(st['model_sinkage_before_m'][j])} mm | "
                  f"{mm(st['model_sinkage_after_m'][j])} mm |")
    return md + [""]


def _split_markdown(split) -> list[str]:
    """The sinkage split before (and after) the extension: the table per group and its reading."""
    md = ["## Sinkage law or force laws?", "",
          "The model evaluated at the measured sinkage instead of its own: the bearing ratio (load the "
          "soil carries there / measured load) tests the pressure–sinkage law, the force errors there "
          "the shear, side-wall and bulldozing laws (with the modulus rescaled per row so that the measured "
          "sinkage carries the measured load). The shear and side-wall factors are the medians of the "
          "factors on the model's shear stresses and side-wall force that reproduce each row's measured "
          "Fx and Fy there (– where no row of the group determines them).", "",
          f"| {split['before']['held_out_by']} | model | bearing ratio (median, range) | Fx/W error own → at "
          "measured sinkage | Fy/W error own → at measured sinkage | shear factor | side-wall factor |",
          "|---|---|---|---|---|---|---|"]
    fmt = lambda v: "–" if v is None else f"{v:.2f}"  # noqa: E731
    for which, sp in split.items():
        for grp in sp["groups"]:
            lo, hi = grp["bearing_ratio_range"]
            md.append(f"| {grp['group']:g} | {which} | {grp['bearing_ratio_median']:.2f} ({lo:.2f}–{hi:.2f}) | "
                      f"{grp['Fx_rmse_over_load']:.3f} → {grp['Fx_rmse_over_load_at_measured_sinkage']:.3f} | "
                      f"{grp['Fy_rmse_over_load']:.3f} → {grp['Fy_rmse_over_load_at_measured_sinkage']:.3f} | "
                      f"{fmt(grp.get('shear_factor_median'))} | {fmt(grp.get('side_wall_factor_median'))} |")
    for which, sp in split.items():
        md += [""] + [f"* {which}: {line}" for line in sp["reading"]]
        if sp["rows_beyond_sinkage_range"]:
            md.append(f"* {which}: {sp['rows_beyond_sinkage_range']} rows sank deeper than the model's range "
                      "(evaluated at its limit)")
    return md + [""]


def _floor_markdown(fl) -> list[str]:
    """The model family's floor: what it is, its table per group and the pooled errors."""
    md = ["## The model family's floor", "",
          f"Each {fl['held_out_by']} group fitted alone with every soil cause free at once ("
          + ", ".join(fl["causes"]) + "): the best these laws can do per group in sample (up to local "
          "optima of the fit). A held-out prediction with one parameter set cannot be expected below it.", ""]
    md += floor_table_markdown(fl)
    pl = fl["pooled"]
    if pl:
        sk = f", sinkage {1e3 * pl['sinkage_rmse_m']:.1f} mm" if pl.get("sinkage_rmse_m") is not None else ""
        md += ["", f"Pooled over the {pl['n_rows']} rows fitted ({pl['rows_not_fitted']} not): Fx/W "
                   f"{pl['Fx_rmse_over_load']:.3f}, Fy/W {pl['Fy_rmse_over_load']:.3f}{sk}."]
    return md + [""]
