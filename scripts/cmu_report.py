"""Real data: the CMU smooth-wheel slip-ratio × slip-angle data through `moonraker diagnose`.

    python scripts/cmu_report.py [--data ../shared/data/cmu-3d-terramechanics] [--out out/cmu_report]

What the base model (the authors' soil values, `cmu-lab-sand`) gets wrong, which causes the
catalogue finds, the fitted extension, and the gain with slip-angle-out cross-validation,
against the targets of the issue (held-out RMSE of Fx/W and Fy/W within three times the
between-trial noise, sinkage within 5 mm). A second pass keeps the slip angles up to 75°, where
the wheel still rolls: at 90° it slides along its axle without rolling, buried 62–75 mm deep on
its 58 mm radius, a regime (ploughing with the side wall of a buried disc) outside the catalogue.
A third pass repeats the second with the Hegedus strip law for the side wall instead of the
passive segment the set is made for: the evidence for that choice. Writes report.md, diagnosis
JSON and plots; prints one JSON summary. The data: github.com/robomechanics/3d-terramechanics (MIT,
Catherine Pavlov and Aaron M. Johnson), never copied into this repository.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from moonraker_mj._io import check_output_dir, write_json_atomic, write_text_atomic
from moonraker_mj.diagnose import OneWheelProblem, apply_causes, diagnose
from moonraker_mj.measured import read_cmu_single_wheel

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "cmu-3d-terramechanics"


def _subset(d, keep):
    sub = dataclasses.replace(d, slip=d.slip[keep], beta=d.beta[keep], load=d.load[keep],
                              outputs={k: v[keep] for k, v in d.outputs.items()},
                              sd={k: v[keep] for k, v in d.sd.items()},
                              speed=None if d.speed is None else d.speed[keep],
                              rim_speed=None if d.rim_speed is None else d.rim_speed[keep],
                              groups={k: v[keep] for k, v in d.groups.items()})
    sub.name = d.name + "_beta_le_75"
    return sub


def by_slip_angle(problem, result):
    """Errors of the fitted extension per commanded slip angle."""
    causes = [c for c in result["_final_causes"]]
    soil, run = apply_causes(problem.soil, causes, result["_final_values"])
    pred = problem.predict(soil, run)
    base = problem.predict(problem.soil)
    b = np.round(np.degrees(problem.data.beta))
    rows = []
    for ang in np.unique(b):
        m = b == ang
        e0, e1 = problem.errors(base, m), problem.errors(pred, m)
        rows.append({"slip_angle_deg": float(ang), "n": int(m.sum()),
                     "Fx_over_W_before": e0["Fx_rmse_over_load"], "Fx_over_W_after": e1["Fx_rmse_over_load"],
                     "Fy_over_W_before": e0["Fy_rmse_over_load"], "Fy_over_W_after": e1["Fy_rmse_over_load"],
                     "sinkage_mm_before": 1e3 * e0["sinkage_rmse_m"], "sinkage_mm_after": 1e3 * e1["sinkage_rmse_m"],
                     "measured_sinkage_mm": float(1e3 * np.mean(problem.data.outputs["sinkage_m"][m]))})
    return rows


def run_pass(data, out, label, max_causes, options=None):
    from moonraker_mj.diagnose import CATALOGUE

    res = diagnose(data, options=options, max_causes=max_causes, write_set=True, set_dir=out / "sets",
                   report_dir=out / label, progress=lambda m: print(m, file=sys.stderr, flush=True))
    problem = OneWheelProblem(data, options)
    res["_final_causes"] = [CATALOGUE[n] for n in res["causes"]]
    res["_final_values"] = {k: v["value"] / _display(k) for k, v in res["fitted"].items()}
    res["by_slip_angle"] = by_slip_angle(problem, res) if res["causes"] else []
    res["noise_force_over_load"] = problem.errors(problem.predict(problem.soil))["force_noise_over_load"]
    res.pop("_final_causes")
    res.pop("_final_values")
    return res


def _display(name):
    from moonraker_mj.diagnose import CATALOGUE

    for c in CATALOGUE.values():
        for p in c.params:
            if p.name == name:
                return p.display
    return 1.0


def held_out_physical(problem_data, res, options=None):
    """Slip-angle-out held-out errors of the selected causes, per output (refit per fold)."""
    from moonraker_mj.diagnose import CATALOGUE, cross_validate, fit_causes

    problem = OneWheelProblem(problem_data, options)
    causes = [CATALOGUE[n] for n in res["causes"]]
    if not causes:
        return problem.errors(problem.predict(problem.soil))
    fit = fit_causes(problem, causes, max_nfev=120)
    err, _ = cross_validate(problem, causes, fit)
    return err


def _pass_summary(res, held_out) -> dict:
    return {"verdict": res["verdict"], "causes": res["causes"], "fitted": res["fitted"],
            "baseline": res["baseline_error"], "held_out": held_out, "gain": res["gain"],
            "extended_set": res["extended_set"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DEFAULT_DATA))
    ap.add_argument("--out", default="out/cmu_report")
    ap.add_argument("--max-causes", type=int, default=6)
    args = ap.parse_args(argv)
    out = check_output_dir(args.out, "--out")
    data = read_cmu_single_wheel(args.data)
    full = run_pass(data, out, "all_slip_angles", args.max_causes)
    keep = np.degrees(data.beta) <= 75.5
    sub = run_pass(_subset(data, keep), out, "slip_angle_le_75", args.max_causes)
    # the side-wall law the set is made for (passive_segment) against the strip law
    strips = {**OneWheelProblem(data).options, "side_wall": "hegedus_strips"}
    alt = run_pass(_subset(data, keep), out, "slip_angle_le_75_hegedus_strips", args.max_causes, strips)
    ho_full, ho_sub = held_out_physical(data, full), held_out_physical(_subset(data, keep), sub)
    ho_alt = held_out_physical(_subset(data, keep), alt, strips)
    # the between-trial noise as the data README states it: the median SD of Fx and Fy over the load
    noise = float(np.median(np.concatenate([data.sd["Fx_N"] / data.load, data.sd["Fy_N"] / data.load])))
    summary = {
        "rows": full["rows"], "noise_force_over_load": noise, "target_force_over_load": 3 * noise,
        "noise_rms_force_over_load": full["noise_force_over_load"],
        "target_sinkage_m": 0.005,
        "all": _pass_summary(full, ho_full),
        "slip_angle_le_75": _pass_summary(sub, ho_sub),
        "slip_angle_le_75_hegedus_strips": _pass_summary(alt, ho_alt),
        "by_slip_angle": full["by_slip_angle"],
    }
    write_json_atomic(out / "cmu_summary.json", summary)
    write_text_atomic(out / "report.md", _markdown(summary))
    print(json.dumps(summary, default=float))
    return 0


def _markdown(s) -> str:
    t = s["target_force_over_load"]

    def line(name, d):
        ho = d["held_out"]
        ok = lambda v, lim: "meets" if v <= lim else "misses"  # noqa: E731
        return (f"| {name} | {d['baseline']['Fx_rmse_over_load']:.3f} / {d['baseline']['Fy_rmse_over_load']:.3f} / "
                f"{1e3 * d['baseline']['sinkage_rmse_m']:.1f} mm | {ho['Fx_rmse_over_load']:.3f} "
                f"({ok(ho['Fx_rmse_over_load'], t)}) / {ho['Fy_rmse_over_load']:.3f} ({ok(ho['Fy_rmse_over_load'], t)})"
                f" / {1e3 * ho['sinkage_rmse_m']:.1f} mm ({ok(ho['sinkage_rmse_m'], 0.005)}) | "
                f"{', '.join(d['causes']) or 'none'} |")

    md = ["# CMU smooth wheel: diagnosis of the base model", "",
          f"{s['rows']} conditions (3-trial means), between-trial noise {s['noise_force_over_load']:.3f} of the load "
          f"(median SD; RMS {s['noise_rms_force_over_load']:.3f}) "
          f"(target: held-out RMSE ≤ {t:.3f} W for Fx and Fy, sinkage ≤ 5 mm). Held out: one slip angle at a time.",
          "", "| data | base model Fx/W / Fy/W / sinkage | held out after the extension | causes |", "|---|---|---|---|",
          line("all slip angles", s["all"]), line("slip angles ≤ 75°", s["slip_angle_le_75"]),
          line("≤ 75°, Hegedus side-wall strips", s["slip_angle_le_75_hegedus_strips"]), "",
          f"Verdict (all): {s['all']['verdict']}.", "",
          f"Verdict (≤ 75°): {s['slip_angle_le_75']['verdict']}.", "",
          "| slip angle | measured sinkage | Fx/W before → after | Fy/W before → after | sinkage before → after |",
          "|---|---|---|---|---|"]
    for r in s["by_slip_angle"]:
        md.append(f"| {r['slip_angle_deg']:.0f}° | {r['measured_sinkage_mm']:.0f} mm | {r['Fx_over_W_before']:.3f} → "
                  f"{r['Fx_over_W_after']:.3f} | {r['Fy_over_W_before']:.3f} → {r['Fy_over_W_after']:.3f} | "
                  f"{r['sinkage_mm_before']:.1f} → {r['sinkage_mm_after']:.1f} mm |")
    md += ["", "Plots: `all_slip_angles/*.png`, `slip_angle_le_75/*.png`; full results in the JSON files."]
    return "\n".join(md) + "\n"


if __name__ == "__main__":
    sys.exit(main())
