"""Real data: the CMU smooth-wheel slip-ratio × slip-angle data through `moonraker diagnose`.

    python scripts/cmu_report.py [--data ../shared/data/cmu-3d-terramechanics] [--out out/cmu_report]
                                 [--max-causes N] [--beam N] [--no-swap] [--no-prune]
                                 [--exclude wheel_radius] [--jobs 2]

What the base model (the authors' soil values, `cmu-lab-sand`) gets wrong, which causes the
catalogue finds, the fitted extension, and the gain with slip-angle-out cross-validation,
against the targets of the issue (held-out RMSE of Fx/W and Fy/W within three times the
between-trial noise, sinkage within 5 mm). Each pass is `moonraker diagnose`'s own procedure
(the number of causes decided by the evidence, beam 3, swaps, the backward check, passes; its
options here only make it cheaper, as the command's do); what the report adds are the passes that
compare model options, the static tests, the force split and the floor. The wheel's radius is
measured, so the cause `wheel_radius` is left out (`--exclude`). A second pass keeps the slip
angles up to 75° (`diagnose --select 'slip_angle_deg <= 75'`), where
the wheel still rolls: at 90° it slides along its axle without rolling, buried 62–75 mm deep on
its 58 mm radius, a regime (ploughing with the side wall of a buried disc) the catalogue covers
only in part (the side face's shear, `side_face_shear`, gives part of its drawbar pull).
A third pass repeats the second with the Hegedus strip law for the side wall instead of the
passive segment the set is made for: the evidence for that choice. Two more repeat the first two
with the slip-angle sinkage term of earlier versions (`slip_angle_sinkage = one_minus_cos`, one
law for every wheel state) instead of `rolling_sliding`: the evidence for that. Two more repeat them
with the rolling term's power of earlier versions, (1 − w)(1 − cos β)² (`slip_angle_power = 2`), instead
of the 3 the set is made for: the evidence for that. Two more repeat the first
two with the smooth wheel pushed straight down (three static tests, 24 sinkages at 5–54 N) as data of
the fit, so that a pressure–sinkage law those tests contradict cannot buy a lower χ² on the
driving rows; each also refits the set of its pass without them (`diagnose --start-from`) and keeps
it where its BIC is lower than the search's own set. Last, the force split of the
≤ 75° extension over every slip angle: the shear and side-wall factors each row needs at its
measured sinkage (force_split.json, force_split.png), and the model family's floor: each slip angle
fitted alone with every soil cause free, the best these laws can do in sample. The passes over every
slip angle and those up to 75° are two chains that run side by side in two processes (`--jobs 2`,
the default on two cores or more; progress lines marked [all] and [le75]; `--jobs 1` one after the
other, with the same results). Writes report.md, diagnosis JSON and
plots; prints one JSON summary. The data: github.com/robomechanics/3d-terramechanics (MIT,
Catherine Pavlov and Aaron M. Johnson), never copied into this repository.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import signal
import sys
from pathlib import Path

import numba
import numpy as np

from moonraker_mj._io import check_output_dir, jsonable, write_json_atomic, write_text_atomic
from moonraker_mj.diagnose import (CATALOGUE, INTERPOLATION_METHODS, MAX_BEAM, OneWheelProblem,
                                   diagnose, floor_pooled, floor_table_markdown, interpolation_reference,
                                   model_family_floor, start_set)
from moonraker_mj.diagnose.breakdown import errors_by_slip_angle, held_out_breakdown, median_force_noise
from moonraker_mj.diagnose.plots import force_split_figure
from moonraker_mj.diagnose.problems.force_split import force_split_groups, side_wall_laws
from moonraker_mj.errors import MoonrakerError, check_range
from moonraker_mj.measured import read_cmu_single_wheel, read_cmu_static_tests
from moonraker_mj.parameters import load_soil
from moonraker_mj.static_tests import bekker_plate_fit, contact_plate_size, plate_law_soil, static_wheel_check
from moonraker_mj.terramechanics import WheelSoilModel

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "cmu-3d-terramechanics"
# causes the report leaves out: the wheel's radius is measured (58 mm, the data's README); fitted,
# it stood in for the geometry (× 0.6–0.8) where no law of the catalogue fits
EXCLUDED = ("wheel_radius",)


_PREFIX = ""  # a chain's label in front of its progress lines when the chains run side by side


def _say(m):
    print(f"{_PREFIX}{m}", file=sys.stderr, flush=True)


def _subset(d, keep):
    """The rows up to 75° (``keep`` None) or those of ``keep``, named as the ≤ 75° passes are."""
    if keep is None:
        keep = np.degrees(d.beta) <= 75.5
    return d.subset(keep, name=d.name + "_beta_le_75")


def run_pass(data, out, label, max_causes, options=None, beam=None, swap=True, prune=True, exclude=(),
             start_from=None):
    res = diagnose(data, options=options, max_causes=max_causes, write_set=True, set_dir=out / "sets", beam=beam,
                   report_dir=out / label, progress=_say, swap=swap, prune=prune, exclude=exclude,
                   start_from=start_from)
    problem = OneWheelProblem(data, options)
    res["by_slip_angle"] = errors_by_slip_angle(problem, *start_set(res, problem)) if res["causes"] else []
    res["noise_force_over_load"] = problem.errors(problem.predict(problem.soil))["force_noise_over_load"]
    return res


def force_split_summary(data, soil_path, out) -> dict:
    """The force-law split at the measured sinkage (``OneWheelProblem.force_split``) with the
    ≤ 75° extension, over every slip angle: per slip angle the shear factor of the rolling and
    of the locked wheel, and the side-wall factor at a slow rim (rω ≤ V/2) and a fast one
    (rω ≥ 4 V), and the side-wall laws fitted up to 75°. Writes force_split.json and force_split.png."""
    rows = OneWheelProblem(data).force_split(load_soil(soil_path))["rows"]
    result = {"soil": str(soil_path), "groups": force_split_groups(rows), "laws": side_wall_laws(data, rows),
              "rows": rows, "extension": str(soil_path) != str(data.soil)}
    write_json_atomic(out / "force_split.json", result)
    force_split_figure(rows, out / "force_split.png")
    return result


def floor_summary(data, starts, progress=None) -> dict:
    """The model family's floor (:func:`moonraker_mj.diagnose.model_family_floor`) by slip
    angle, pooled up to 75° and over every slip angle."""
    fl = model_family_floor(data, starts, progress=progress)
    pred = fl.pop("predictions")
    fl["slip_angle_le_75"] = floor_pooled(data, pred, np.degrees(data.beta) <= 75.5)
    fl["all"] = fl.pop("pooled")
    return fl


def interpolation_summary(data) -> dict:
    """The model-free reference (:func:`moonraker_mj.diagnose.interpolation_reference`): each
    slip angle predicted from the measured rows of the others at the same commanded rim speed,
    by straight lines and by the monotone cubic, over every slip angle and up to 75°."""
    out = {}
    for key, d in (("all", data), ("slip_angle_le_75", _subset(data, None))):
        out[key] = {}
        for method in INTERPOLATION_METHODS:
            ref = interpolation_reference(d, d.groups["cmd_Vry_mm_s"], method)
            ref.pop("predictions")
            out[key][method] = ref
    return out


def static_summary(data_dir, data, sets) -> dict | None:
    """The static tests (plates and the wheels pushed down; independent of the driving data):
    Bekker's law fitted to the plates of each sandbox, and the static sinkage of the smooth wheel
    under each parameter set of ``sets`` (label → set name or path) and under the plates' law
    carried over to the wheel, against the measured. None where the file is absent; a part that
    cannot be computed is reported by its error, so that the rest of the report is kept."""
    try:
        tests = read_cmu_static_tests(data_dir)
    except MoonrakerError as exc:
        _say(f"static tests: {exc}")
        return None
    options = OneWheelProblem(data).options

    def attempt(f, *a):
        try:
            return f(*a)
        except MoonrakerError as exc:
            return {"error": str(exc)}

    boxes = sorted({t.name.split("/")[0] for t in tests})
    plates = {box: attempt(bekker_plate_fit, [t for t in tests if t.name.startswith(box + "/")]) for box in boxes}
    checks = {label: attempt(static_wheel_check, WheelSoilModel(load_soil(soil), data.wheel, options), tests)
              for label, soil in sets.items()}
    # the plates' law carried over to the wheel: with b its width (Bekker's convention for a
    # wheel), and with b = 2A/P of its contact patch at 20 N
    width = data.wheel.values.b
    b_eff = contact_plate_size(data.wheel, tests, 20.0)
    for box, f in plates.items():
        if "error" in f:
            continue
        for label, b in (("the wheel's width", width), ("2A/P of its contact", b_eff)):
            if b is None:
                continue
            plate_soil = plate_law_soil(load_soil(data.soil), f, width, b)
            checks[f"Bekker from the {box} sandbox's plates, b = {label} ({1e3 * b:.0f} mm)"] = attempt(
                static_wheel_check, WheelSoilModel(plate_soil, data.wheel, options), tests)
    return {"plates": plates, "wheel_smooth": checks, "wheel_b_2A_over_P_m": b_eff}


def _pass_summary(res, held_out) -> dict:
    return {"verdict": res["verdict"], "causes": res["causes"], "fitted": res["fitted"],
            "baseline": res["baseline_error"], "held_out": held_out, "gain": res["gain"],
            "extended_set": res["extended_set"], "where": res["where"],
            "swaps": res["search"]["swaps"], "pruned": res["search"]["pruned"]}


def _static_data(data_dir):
    """The driving data with the smooth wheel pushed straight down as data too, or None."""
    try:
        return read_cmu_single_wheel(data_dir, static=True)
    except MoonrakerError as exc:
        _say(f"static tests as data: skipped ({exc})")
        return None


def _chain(which, data_dir, out, search, max_causes, prefix=""):
    """The passes over every slip angle (``which`` "all") or up to 75° ("le75"), in order: the
    set's own options, then (up to 75°) the Hegedus strips, the slip-angle laws of earlier
    versions and the static tests as data. Returns {suffix of the pass's label: (result,
    held-out errors)}."""
    global _PREFIX
    _PREFIX = prefix
    out = Path(out)
    data = read_cmu_single_wheel(data_dir)
    stem = "all_slip_angles"
    if which == "le75":
        data, stem = _subset(data, None), "slip_angle_le_75"
    opts = OneWheelProblem(data).options
    variants = [("", None)]
    if which == "le75":  # the side-wall law the set is made for (passive_segment) against the strip law
        variants.append(("_hegedus_strips", {**opts, "side_wall": "hegedus_strips"}))
    # the slip-angle term of earlier versions, one law for every wheel state, and the rolling
    # term's power of earlier versions, (1 − w)(1 − cos β)², against the set's 3
    variants += [("_one_minus_cos", {**opts, "slip_angle_sinkage": "one_minus_cos"}),
                 ("_power_2", {**opts, "slip_angle_power": 2})]
    r = {}
    for suffix, options in variants:
        res = run_pass(data, out, stem + suffix, max_causes, options, **search)
        r[suffix] = (res, held_out_breakdown(data, res, options))
    # the smooth wheel pushed straight down as data too: a pressure–sinkage law the static tests
    # contradict can no longer buy a lower χ² on the driving rows. It starts from the pass without
    # them too (diagnose --start-from): with the static block the forward search's path can end at
    # a higher BIC than that set refitted
    data_st = _static_data(data_dir)
    if data_st is not None:
        d = data_st if which == "all" else _subset(data_st, None)
        first = r[""][0]
        st = run_pass(d, out, stem + "_static", max_causes, start_from=first if first["causes"] else None, **search)
        r["_static"] = (st, held_out_breakdown(d, st))
    return r


def _worker_init():
    # the chains' fits evaluate 54–63 rows at a time: one thread per process, the processes in parallel
    numba.set_num_threads(1)


def run_chains(data_dir, out, search, max_causes, jobs):
    """The two chains of passes (every slip angle; up to 75°), one after the other or, with
    ``jobs`` = 2, side by side in two processes (the same passes in the same order within each
    chain, so the same results)."""
    chains = ("all", "le75")
    if jobs == 1:
        return {name: _chain(name, data_dir, out, search, max_causes) for name in chains}
    # stopped (Ctrl-C, or a kill of this process), the two workers are stopped with it rather than
    # left writing into the output folder
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    pool = multiprocessing.get_context("spawn").Pool(2, initializer=_worker_init)
    try:
        pending = {name: pool.apply_async(_chain, (name, data_dir, str(out), search, max_causes, f"[{name}] "))
                   for name in chains}
        result = {name: job.get() for name, job in pending.items()}
        pool.close()
        return result
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        signal.signal(signal.SIGTERM, previous)


def _parser():
    """The command line of the report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DEFAULT_DATA))
    ap.add_argument("--out", default="out/cmu_report")
    ap.add_argument("--max-causes", type=int, default=None,
                    help="the most causes combined (default: as many as the evidence supports, as diagnose)")
    ap.add_argument("--beam", type=int, default=None,
                    help="cause sets of each size the forward search keeps (default: diagnose's, 3; 1 greedy)")
    ap.add_argument("--exclude", default=",".join(EXCLUDED),
                    help=f"causes left out of the search, comma-separated (default {','.join(EXCLUDED)}: the "
                         "wheel's radius is measured; '' searches the whole catalogue)")
    ap.add_argument("--no-swap", action="store_true",
                    help="skip the swap refinement after each forward search (diagnose --no-swap)")
    ap.add_argument("--no-prune", action="store_true",
                    help="skip the backward check after it (diagnose --no-prune): each cause dropped in turn, kept "
                         "only where the set without it is significantly worse and predicts held-out data worse")
    ap.add_argument("--jobs", type=int, default=2 if (os.cpu_count() or 1) >= 2 else 1,
                    help="1: the passes one after the other; 2 (the default on two cores or more): the "
                         "every-slip-angle and the up-to-75° passes side by side, in two processes")
    return ap


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        for flag, v, hi in (("--max-causes", args.max_causes, len(CATALOGUE)), ("--beam", args.beam, MAX_BEAM)):
            if v is not None:
                check_range(flag, v, 1, hi)
        check_range("--jobs", args.jobs, 1, 2)
        excluded = tuple(n.strip() for n in args.exclude.split(",") if n.strip())
        for name in excluded:  # now, not after the first pass's minutes
            if name not in CATALOGUE:
                raise MoonrakerError(f"--exclude: {name!r} is not a cause of the catalogue ({', '.join(CATALOGUE)})")
        data = read_cmu_single_wheel(args.data)
        out = check_output_dir(args.out, "--out")
    except MoonrakerError as exc:
        print(f"cmu_report: error: {exc}", file=sys.stderr)
        return 2
    search = {"beam": args.beam, "swap": not args.no_swap, "prune": not args.no_prune, "exclude": excluded}
    try:
        ch = run_chains(args.data, out, search, args.max_causes, args.jobs)
    except KeyboardInterrupt:
        print(f"cmu_report: interrupted; the passes that had finished are in {out}", file=sys.stderr)
        return 130
    summary = _summary(args, data, out, search, ch)
    write_json_atomic(out / "cmu_summary.json", summary)
    write_text_atomic(out / "report.md", _markdown(summary))
    print(json.dumps(jsonable(summary), allow_nan=False))
    return 0


def _summary(args, data, out, search, ch) -> dict:
    """The report's summary of the two chains ``ch``: every pass against the targets, by slip
    angle, the model family's floor, the model-free reference, the force split and the static
    tests."""
    a, b = ch["all"], ch["le75"]
    (full, ho_full), (full_old, ho_full_old), (full_sq, ho_full_sq) = a[""], a["_one_minus_cos"], a["_power_2"]
    (sub, ho_sub), (alt, ho_alt) = b[""], b["_hegedus_strips"]
    (sub_old, ho_sub_old), (sub_sq, ho_sub_sq) = b["_one_minus_cos"], b["_power_2"]
    statics = {k: c["_static"] for c, k in ((a, "all_static"), (b, "slip_angle_le_75_static")) if "_static" in c}
    starts = [r["extended_set"]["soil_path"] for r in (sub, full) if r["extended_set"]]
    floor = floor_summary(data, starts, _say)
    reference = interpolation_summary(data)
    # the between-trial noise as the data README states it: the median SD of Fx and Fy over the load
    noise = median_force_noise(data)
    summary = {
        "rows": full["rows"], "search": {**search, "max_causes": args.max_causes},
        "noise_force_over_load": noise, "target_force_over_load": 3 * noise,
        "noise_rms_force_over_load": full["noise_force_over_load"],
        "target_sinkage_m": 0.005,
        "all": _pass_summary(full, ho_full),
        "slip_angle_le_75": _pass_summary(sub, ho_sub),
        "slip_angle_le_75_hegedus_strips": _pass_summary(alt, ho_alt),
        "all_one_minus_cos": _pass_summary(full_old, ho_full_old),
        "slip_angle_le_75_one_minus_cos": _pass_summary(sub_old, ho_sub_old),
        "all_power_2": _pass_summary(full_sq, ho_full_sq),
        "slip_angle_le_75_power_2": _pass_summary(sub_sq, ho_sub_sq),
        **{k: {**_pass_summary(r, ho), "static_tests": r.get("static_tests")} for k, (r, ho) in statics.items()},
        "by_slip_angle": full["by_slip_angle"],
        "model_family_floor": floor,
        "interpolation_reference": reference,
        "force_split": {k: v for k, v in force_split_summary(data, (sub["extended_set"] or {}).get(
            "soil_path", data.soil), out).items() if k != "rows"},
        "static_tests": static_summary(args.data, data, {"literature set": data.soil, **{
            label: r["extended_set"]["soil_path"] for label, r in (
                ("≤ 75° extension", sub), ("all-angle extension", full),
                ("≤ 75° extension with the static tests as data", statics.get("slip_angle_le_75_static", ({},))[0]),
                ("all-angle extension with the static tests as data", statics.get("all_static", ({},))[0]))
            if r.get("extended_set")}}),
    }
    return summary


def _markdown(s) -> str:
    """The report: the passes against the targets, then by slip angle, the force split, the floor, the
    model-free reference and the static tests."""
    md = _passes_markdown(s) + _slip_angle_markdown(s) + _force_split_markdown(s)
    md += _floor_markdown(s) + _reference_markdown(s) + _static_markdown(s)
    md += ["", "Plots: `all_slip_angles/*.png`, `slip_angle_le_75/*.png`, `force_split.png`; full results in the "
           "JSON files."]
    return "\n".join(md) + "\n"


def _passes_markdown(s) -> list[str]:
    """The passes: base model and held-out errors against the targets, the causes, the verdicts."""
    t = s["target_force_over_load"]

    def line(name, d):
        ho = d["held_out"]
        ok = lambda v, lim: "meets" if v <= lim else "misses"  # noqa: E731
        return (f"| {name} | {d['baseline']['Fx_rmse_over_load']:.3f} / {d['baseline']['Fy_rmse_over_load']:.3f} / "
                f"{1e3 * d['baseline']['sinkage_rmse_m']:.1f} mm | {ho['Fx_rmse_over_load']:.3f} "
                f"({ok(ho['Fx_rmse_over_load'], t)}) / {ho['Fy_rmse_over_load']:.3f} ({ok(ho['Fy_rmse_over_load'], t)})"
                f" / {1e3 * ho['sinkage_rmse_m']:.1f} mm ({ok(ho['sinkage_rmse_m'], 0.005)}) | "
                f"{', '.join(d['causes']) or 'none'}"
                + (f" (dropped: {', '.join(p['out'] for p in d['pruned'])})" if d.get("pruned") else "") + " |")

    md = ["# CMU smooth wheel: diagnosis of the base model", "",
          f"{s['rows']} conditions (3-trial means), between-trial noise {s['noise_force_over_load']:.3f} of the load "
          f"(median SD; RMS {s['noise_rms_force_over_load']:.3f}) "
          f"(target: held-out RMSE ≤ {t:.3f} W for Fx and Fy, sinkage ≤ 5 mm). Held out: one slip angle at a time.",
          "", "| data | base model Fx/W / Fy/W / sinkage | held out after the extension | causes |", "|---|---|---|---|",
          line("all slip angles", s["all"]), line("slip angles ≤ 75°", s["slip_angle_le_75"]),
          line("≤ 75°, Hegedus side-wall strips", s["slip_angle_le_75_hegedus_strips"]),
          line("all, slip-angle term one_minus_cos", s["all_one_minus_cos"]),
          line("≤ 75°, slip-angle term one_minus_cos", s["slip_angle_le_75_one_minus_cos"]),
          *[line(what, s[key]) for key, what in (("all_power_2", "all, rolling term (1 − cos β)²"),
                                                 ("slip_angle_le_75_power_2", "≤ 75°, rolling term (1 − cos β)²"))
            if key in s],
          *[line(what, s[key]) for key, what in (("all_static", "all, static tests as data"),
                                                 ("slip_angle_le_75_static", "≤ 75°, static tests as data"))
            if key in s], "",
          f"Verdict (all): {s['all']['verdict']}.", "",
          f"Verdict (≤ 75°): {s['slip_angle_le_75']['verdict']}.", "",
          "| slip angle | measured sinkage | Fx/W before → after | Fy/W before → after | sinkage before → after |",
          "|---|---|---|---|---|"]
    return md


def _slip_angle_markdown(s) -> list[str]:
    """By slip angle (in sample and held out), by wheel state, and where the residual is largest."""
    md = []
    for r in s["by_slip_angle"]:
        md.append(f"| {r['slip_angle_deg']:.0f}° | {r['measured_sinkage_mm']:.0f} mm | {r['Fx_over_W_before']:.3f} → "
                  f"{r['Fx_over_W_after']:.3f} | {r['Fy_over_W_before']:.3f} → {r['Fy_over_W_after']:.3f} | "
                  f"{r['sinkage_mm_before']:.1f} → {r['sinkage_mm_after']:.1f} mm |")
    md += ["", "Held out (each slip angle predicted from the others), ≤ 75° extension:", "",
           "| slip angle | Fx/W | Fy/W | mean sinkage predicted / measured |", "|---|---|---|---|"]
    for r in s["slip_angle_le_75"]["held_out"]["by_slip_angle"]:
        md.append(f"| {r['slip_angle_deg']:.0f}° | {r['Fx_rmse_over_load']:.3f} | {r['Fy_rmse_over_load']:.3f} | "
                  f"{r['sinkage_mm_predicted']:.1f} / {r['sinkage_mm_measured']:.1f} mm |")
    for key, what in (("slip_angle_le_75", "≤ 75° extension"), ("slip_angle_le_75_one_minus_cos", "with one_minus_cos")):
        md += ["", f"Held out by wheel state ({what}): " + "; ".join(
            f"{r['state']} ({r['n']} rows) Fx/W {r['Fx_rmse_over_load']:.3f}, Fy/W {r['Fy_rmse_over_load']:.3f}, "
            f"sinkage {1e3 * r['sinkage_rmse_m']:.1f} mm" for r in s[key]["held_out"]["by_wheel_state"]) + "."]
    md += ["", "Where the residual is largest, before → after each extension (in-sample; the bins in each pass's "
           "`report.md`):", ""]
    for key, what in (("all", "all slip angles"), ("slip_angle_le_75", "≤ 75°")):
        md += [f"* {what}: {line}" for line in s[key]["where"]]
    return md


def _force_split_markdown(s) -> list[str]:
    """The force split of the ≤ 75° extension and the side-wall laws fitted to it."""
    md = []
    fmt = lambda v: "–" if v is None else f"{v:.2f}"  # noqa: E731
    of = "the ≤ 75° extension" if s["force_split"]["extension"] else "the base model (no extension was written)"
    md += ["", "## Which force law, at the measured sinkage", "",
           f"The factors on the shear stresses (μ_f) and on the side-wall force (b_f) of {of} "
           "that reproduce each measured Fx and Fy at the measured sinkage (`OneWheelProblem.force_split`; "
           "– where the row does not determine it). Slow / fast rim: rim speed rω ≤ V/2 / ≥ 4 V (V the travel "
           "speed). Plot: `force_split.png`.", "",
           "| slip angle | μ_f rolling | μ_f locked | b_f slow rim | b_f fast rim |", "|---|---|---|---|---|"]
    for g in s["force_split"]["groups"]:
        md.append(f"| {g['slip_angle_deg']:.0f}° | {fmt(g['shear_factor_rolling'])} | {fmt(g['shear_factor_locked'])} | "
                  f"{fmt(g['side_wall_factor_slow_rim'])} | {fmt(g['side_wall_factor_fast_rim'])} |")
    c, sq = s["force_split"]["laws"]["constant"], s["force_split"]["laws"]["b0 + g q"]
    md += ["", f"Fitted at the measured sinkage over the rows up to 75°: constant factors μ_f = "
           f"{c['coefficients'][0]:.2f}, b_f = {c['coefficients'][1]:.2f} give Fx/W {c['Fx_rmse_over_load']:.3f}, "
           f"Fy/W {c['Fy_rmse_over_load']:.3f}; a side wall mobilised by the lateral speed share, "
           f"b_f = b0 + g q (μ_f = {sq['coefficients'][0]:.2f}, b0 = {sq['coefficients'][1]:.2f}, "
           f"g = {sq['coefficients'][2]:.2f}), {sq['Fx_rmse_over_load']:.3f} and {sq['Fy_rmse_over_load']:.3f}."]
    return md


def _floor_markdown(s) -> list[str]:
    """The model family's floor by slip angle and pooled."""
    md = []
    t = s["target_force_over_load"]
    fl = s["model_family_floor"]
    md += ["", "## The model family's floor", "",
           "Each slip angle fitted alone, every soil cause of the catalogue free at once ("
           + ", ".join(fl["causes"]) + "), from the literature set and the fitted extensions (the lowest χ²): "
           "the best these laws can do per slip angle, in sample, up to local optima of the fit. A held-out "
           "prediction with one parameter set for every slip angle cannot be expected below it.", ""]
    md += floor_table_markdown(fl, "°")
    for key, what in (("slip_angle_le_75", "up to 75°"), ("all", "all slip angles")):
        e = fl[key]
        if e is None:
            continue
        md.append(f"\nPooled {what}: Fx/W {e['Fx_rmse_over_load']:.3f}, Fy/W {e['Fy_rmse_over_load']:.3f} "
                  f"(target {t:.3f}), sinkage {1e3 * e['sinkage_rmse_m']:.1f} mm.")
    return md


def _reference_markdown(s) -> list[str]:
    """What the data's own neighbours predict held out (the model-free reference)."""
    md = []
    md += ["", "## What the data's own neighbours predict", "",
           "A reference without a model: each slip angle predicted from the measured rows of the other "
           "slip angles at the same commanded rim speed, interpolated over the slip angle (straight lines, "
           "or the monotone cubic PCHIP; beyond the measured range the end pieces extended), held out as "
           "above. A held-out error below it predicts an unseen slip angle better than the measurements "
           "around it do.", "",
           "| data | method | Fx/W | Fy/W | sinkage | by slip angle, Fx/W / Fy/W |", "|---|---|---|---|---|---|"]
    for key, what in (("all", "all slip angles"), ("slip_angle_le_75", "≤ 75°")):
        for method, ref in s["interpolation_reference"][key].items():
            p = ref["pooled"]
            md.append(f"| {what} | {method} | {p['Fx_rmse_over_load']:.3f} | {p['Fy_rmse_over_load']:.3f} | "
                      f"{1e3 * p['sinkage_rmse_m']:.1f} mm | " + ", ".join(
                          f"{g['group']:.0f}°: {g['Fx_rmse_over_load']:.3f} / {g['Fy_rmse_over_load']:.3f}"
                          for g in ref["groups"]) + " |")
    return md


def _static_markdown(s) -> list[str]:
    """The static tests: the plate fits and the static wheel check of each set."""
    md = []
    st = s.get("static_tests")
    if st:
        md += ["", "## The static tests (independent of the driving data)", "",
               "Bekker's law p = (k_c/b + k_φ) zⁿ fitted to the circular plates (b the radius; 60, 80 and 100 mm "
               "diameter) of each sandbox (`static_tests.bekker_plate_fit`; standard errors by leaving one test "
               "out, the tests' own n in brackets):", "", "| sandbox | k_c [kN/m^(n+1)] | k_φ [kN/m^(n+2)] | n | "
               "RMS of ln p |", "|---|---|---|---|---|"]
        se = lambda f, k, d=1e3: "" if f["stderr"][k] is None else f" ± {f['stderr'][k] / d:.{0 if d > 1 else 3}f}"  # noqa: E731
        for box, f in st["plates"].items():
            if "error" in f:
                md.append(f"| {box} | {f['error']} | | | |")
                continue
            ns = [r["n"] for r in f["per_test"]]
            md.append(f"| {box} | {f['k_c'] / 1e3:.0f}{se(f, 'k_c')} | {f['k_phi'] / 1e3:.0f}{se(f, 'k_phi')} | "
                      f"{f['n']:.3f}{se(f, 'n', 1)} ({min(ns):.2f}–{max(ns):.2f}) | {f['rms_ln_p']:.3f} |")
        md += ["", "The smooth wheel pushed down: measured static sinkage against each parameter set's "
               "(thesis eqs 4–7, symmetric contact, pressure only; `static_tests.static_wheel_check`):", "",
               "| parameter set | RMS error | mean error | model sinkage at 20 / 25 N | loads not carried |",
               "|---|---|---|---|---|"]
        meas = None
        for label, c in st["wheel_smooth"].items():
            if "error" in c:
                md.append(f"| {label} | {c['error']} | | | |")
                continue
            at = dict(zip(c["loads_N"], c["model_sinkage_m"]))
            mm = lambda v: "–" if v is None or v != v else f"{1e3 * v:.1f}"  # noqa: E731
            rms = "–" if c["rmse_m"] is None else f"{1e3 * c['rmse_m']:.1f} mm"
            mean = "–" if c["mean_error_m"] is None else f"{1e3 * c['mean_error_m']:+.1f} mm"
            md.append(f"| {label} | {rms} | {mean} | {mm(at[20.0])} / {mm(at[25.0])} mm | "
                      f"{', '.join(f'{w:g} N' for w in c['not_carried_N']) or 'none'} |")
            meas = meas or [dict(zip(c["loads_N"], t["sinkage_m"])) for t in c["tests"]]
        if meas:
            md += ["", "Measured at 20 / 25 N: " + ", ".join(f"{1e3 * m[20.0]:.1f} / {1e3 * m[25.0]:.1f} mm"
                                                               for m in meas) + "."]
    return md


if __name__ == "__main__":
    sys.exit(main())
