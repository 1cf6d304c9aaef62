"""The diagnosis in a few lines of text, as ``moonraker diagnose`` prints it (without ``--json``)."""

from __future__ import annotations

from .confounding import confounding_lines
from .fitting import rough_warning
from .priors import knowledge_lines


def summary_lines(result: dict, *, sets_dir=None) -> list[str]:
    """The lines ``moonraker diagnose`` prints on stdout after the diagnosis ``result`` (a
    :func:`moonraker_mj.diagnose.diagnose` result, or its JSON read back). ``sets_dir``: the
    ``--sets-dir`` the extension was written to, if any (a calibration is then named by its
    path, not its name)."""
    b, g = result["baseline_error"], result["gain"]
    read = result.get("rows_read", result["rows"])
    lines = [f"{result['dataset']} ({result['kind']}, {result['rows']} "
             f"{'rows' if result['kind'] == 'one_wheel' else 'samples'}"
             + (f" of {read} read" if read != result["rows"] else "") + f"; noise {result['noise']}):"]
    lines += [f"  warning: {w}" for w in result.get("warnings", [])]
    sel = result.get("selection")
    if sel:
        lines.append(f"  rows: {sel['rows_kept']} of {sel['rows_kept'] + sel['rows_left_out']} ({sel['expression']})")
    lines += _wheel_rate_lines(result)
    lines.append(f"  baseline: error {b['error']:.4f}, chi2 per point {result['baseline_chi2_per_point']:.2f}")
    lines += _search_lines(result["search"])
    lines.append(f"  verdict: {result['verdict']}")
    lines += _fit_lines(result)
    st = result.get("static_tests")
    if st:
        lines.append(f"  static tests ({len(st['tests'])}, {st['residuals']} sinkages at {min(st['loads_N']):.3g}-"
                     f"{max(st['loads_N']):.3g} N): RMSE {1e3 * st['sinkage_rmse_before_m']:.1f} -> "
                     f"{1e3 * st['sinkage_rmse_after_m']:.1f} mm")
    lines += [f"  where: {line}" for line in result.get("where", [])]
    lines += _floor_lines(result.get("model_family_floor"))
    sink = (f"; held-out sinkage RMSE {1e3 * g['held_out_sinkage_rmse_before_m']:.2f} -> "
            f"{1e3 * g['held_out_sinkage_rmse_after_m']:.2f} mm" if "held_out_sinkage_rmse_before_m" in g else "")
    d = g.get("held_out_details_after") or {}
    per = f" (Fx/W {d['Fx_rmse_over_load']:.4f}, Fy/W {d['Fy_rmse_over_load']:.4f})" \
        if result["kind"] == "one_wheel" and "Fx_rmse_over_load" in d else ""
    lines.append(f"  gain: error {g['error_before']:.4f} -> {g['error_after']:.4f}; held out by {g['held_out_by']}: "
                 f"{g['held_out_error_before']:.4f} -> {g['held_out_error_after']:.4f}{per}{sink}")
    for which, split in (result.get("sinkage_split") or {}).items():
        lines += [f"  sinkage split ({which}): {line}" for line in split["reading"]]
    if result["extended_set"]:
        lines.append("  extended: " + "; ".join(_extension_parts(result["extended_set"], sets_dir)))
    if result.get("report"):
        lines.append(f"  report: {result['report'].get('markdown')}")
    return lines


def _search_lines(search) -> list[str]:
    """How the search ran: from a fitted soil in stages, and its passes."""
    lines = []
    if search.get("stages"):
        lines.append(f"  search: the wheel's and the test's causes first ({', '.join(search['stages'][0])}), then all")
    made = search.get("passes_made") or []
    if len(made) > 1:
        lines.append("  passes: " + "; ".join(f"{len(p['causes'])} causes, held out {p['held_out_error']:.4f}"
                                              for p in made))
    return lines


def _wheel_rate_lines(result) -> list[str]:
    """Traverses: how the wheel rates were taken, and the logged against the commanded ones."""
    if "wheel_rates" not in result:
        return []
    lines = [f"  wheel rates: {result['wheel_rates']}"]
    for m in result.get("measured_wheel_rates", []):
        lines.append(f"    {m['run']}: logged {m['measured_mean_rad_s']:.4g} rad/s = {m['measured_over_commanded']:.3f} x "
                     f"the commanded {m['commanded_rad_s']:.4g} rad/s; left - right "
                     f"{100 * m['left_minus_right_over_mean']:+.1f} %")
    return lines


def _fit_lines(result) -> list[str]:
    """The start set, the residual correlation (traverses), the fitted values and their warning,
    and the causes the verdict cannot be told from."""
    lines = []
    sf = result["search"].get("start_from")
    if sf:
        why = ("taken (lower BIC than the search's set)" if sf["taken"] else
               "not taken (the search's set has the lower BIC, or it is not significant)")
        lines.append(f"  start set {' + '.join(sf['causes'])}: chi2/dof {sf['chi2_per_dof']:.2f}, held out "
                     f"{sf['held_out_error']:.4f}, {why}")
    if "residual_correlation" in result:  # traverses: the correlated-noise likelihood's noise, per run
        rc = result["residual_correlation"]
        lines.append(f"  residual lag-1 correlation, fitted noise model / residuals ({rc['of']}; per run): "
                     + "; ".join(f"{ch} " + ", ".join(f"{a:.2f}/{b:.2f}" for a, b in zip(rc[ch]["lag1"],
                                                                                         rc[ch]["lag1_sample"]))
                                 for ch in ("x", "y", "yaw")))
    if result.get("not_fitted"):  # traverses: causes the runs cannot move
        lines.append("  not fitted (the runs cannot move them): " + "; ".join(
            f"{n['name']} (at most {n['largest_shift_sigma']:.2g} σ across its range)" for n in result["not_fitted"]))
    if result["fitted"]:
        lines.append("  fitted: " + ", ".join(f"{k} = {v['value']:.5g} ± {v['stderr']:.2g}"
                                              + ("" if v["unit"] == "1" else f" {v['unit']}")
                                              for k, v in result["fitted"].items()))
    rough = rough_warning(result.get("stderr_check"))
    if rough:
        lines.append(f"  warning: {rough}")
    lines += [f"  cannot separate: {line}" for line in confounding_lines(result)]  # issue 31
    lines += [f"  knowledge: {line}" for line in knowledge_lines(result)]
    return lines


def _floor_lines(fl) -> list[str]:
    if not fl:
        return []
    per = ", ".join(f"{g['group']:g}: " + ("not fitted" if g["failed"] else
                                             f"{g['Fx_rmse_over_load']:.3f}/{g['Fy_rmse_over_load']:.3f}")
                    for g in fl["groups"])
    pooled = fl["pooled"]
    return [f"  floor (each {fl['held_out_by']} fitted alone, every soil cause free; Fx/W / Fy/W): {per}"
            + (f"; pooled {pooled['Fx_rmse_over_load']:.3f}/{pooled['Fy_rmse_over_load']:.3f}" if pooled else "")]


def _extension_parts(ext, sets_dir) -> list[str]:
    """What the extension wrote: the sets, the calibration and the rig's laws, each with its file."""
    parts = [f"{kind} set {ext[kind]} ({ext[kind + '_path']})" for kind in ("soil", "rover", "wheel") if kind in ext]
    if ext.get("calibration"):
        parts.append("calibration " + ", ".join(f"{k} = {v:.4g}" for k, v in ext["calibration"].items())
                     + f" (--calibration {ext['calibration_name'] if not sets_dir else ext['calibration_path']})")
    rig = ext.get("rig") or {}
    said = []
    if "rig_load_N" in rig:
        said.append(f"rig load W0 = {rig['rig_load_N']:.4g} N, k = {1e-3 * rig['rig_stiffness']:.4g} N/mm")
    if "sinkage_offset" in rig:
        said.append(f"sinkage gauge offset {1e3 * rig['sinkage_offset']:+.3g} mm")
    if said:
        parts.append(", ".join(said) + f" ({ext['rig_path']})")
    return parts
