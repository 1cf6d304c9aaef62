"""Diagnosis speed and result: `moonraker diagnose`'s default on the CMU smooth-wheel rows up to 75°
against the report's held-out result, the cheapest search (`--quick`) on the per-trial rows, and a
traverse of four runs of 30 s (synthetic, with a hidden slope offset).

    python scripts/bench_diagnose.py [--data ../shared/data/cmu-3d-terramechanics] [--out F.json]
                                     [--reference] [--skip-quick] [--skip-traverse] [--skip-one-wheel]

The CMU case is what a user types, `moonraker diagnose DATA --select 'slip_angle_deg <= 75'`: the
whole procedure (the number of causes decided by the evidence, beam 3, swaps, the backward check,
passes), with its wall and CPU time, the machine's load before and after, and its held-out errors
(one slip angle at a time) next to the report's (`scripts/cmu_report.py`, docs/findings/cmu.md:
Fx/W 0.051, Fy/W 0.050, sinkage 1.5 mm; target: within 0.005 in at most 3 min on 2 cores), on
the driving rows alone as the report's pass was (`--no-static-tests`); beside it, in the same run,
the command's default with the folder's static tests as data (`with_static_tests`: its time, its
held-out errors and the static sinkage RMSE; its CPU over the rows-alone case's, `cpu_ratio`).
`--reference` also runs the same search unscreened (every candidate fitted to convergence and held
out by folds fitted so, as the report's searches did; tens of minutes), side by side in this run.
Without the CMU data the one-wheel cases are synthetic.

The traverse case (target traverse_target_s) records its wall and CPU time, the 1-minute load
average before and after it, traverse_simulated_runs (the simulations the diagnosis ran: its cost,
free of the machine's load), the cause and fitted value found, the truth and the fitted value's
error against it in standard errors, the held-out side-slip error over distance before and after,
the lowest candidate ΔBIC and the causes not fitted. `--skip-one-wheel`: the traverse alone.
Prints one JSON object.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from moonraker_mj import benchmarks
from moonraker_mj.diagnose import QUICK, diagnose
from moonraker_mj.measured import load_dataset, read_cmu_single_wheel
from moonraker_mj.synth import synth_one_wheel, synth_traverse

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "cmu-3d-terramechanics"
SELECT = "slip_angle_deg <= 75"
# the report's held-out result on these rows (docs/findings/cmu.md, "Results at a glance": the pass
# "slip angles ≤ 75°", beam 3, up to twelve causes, swaps, backward check, wheel_radius excluded)
REPORT = {"Fx_over_load": 0.051, "Fy_over_load": 0.050, "sinkage_mm": 1.5, "wall_s_two_processes": 32 * 60}
WITHIN = 0.005       # the tolerance on each held-out force error
MINUTES = 3.0        # ... and on the default's wall time, on 2 cores
TRAVERSE_TARGET_S = 60.0  # issue 26: four runs of 30 s on two cores
TRAVERSE_TRUTH_DEG = 2.0  # the hidden slope offset


def timed(fn, *a, **kw):
    """(fn's result, wall s, CPU s of this process, the 1-min load before and after)."""
    load0, w0, c0 = os.getloadavg()[0], time.perf_counter(), time.process_time()
    r = fn(*a, **kw)
    return r, time.perf_counter() - w0, time.process_time() - c0, (load0, os.getloadavg()[0])


def held_out(r) -> dict:
    """A diagnosis's held-out errors per output (one group at a time), its causes and search."""
    d = r["gain"]["held_out_details_after"]
    return {"causes": r["causes"], "n_causes": len(r["causes"]), "Fx_over_load": d["Fx_rmse_over_load"],
            "Fy_over_load": d["Fy_rmse_over_load"], "force_over_load": d["force_rmse_over_load"],
            "sinkage_mm": 1e3 * d["sinkage_rmse_m"] if "sinkage_rmse_m" in d else None,
            "passes": len(r["search"]["passes_made"]), "swaps": len(r["search"]["swaps"]),
            "pruned": [p["out"] for p in r["search"]["pruned"]]}


def cmu_case(data_dir, reference, say) -> dict:
    """The default on the CMU rows up to 75° (and, with ``reference``, the unscreened search)."""
    data = load_dataset(data_dir)  # with the folder's static tests: the default's data
    r, wall, cpu, load = timed(diagnose, data, select=SELECT, write_set=False, progress=say, static_tests=False)
    out = {"rows": r["rows"], "select": SELECT, "candidate_causes": len(r["candidates"]), "wall_s": wall,
           "cpu_s": cpu, "load_1min_before_after": load, **held_out(r), "report": REPORT}
    out["within_target"] = bool(all(out[k] <= REPORT[k] + WITHIN for k in ("Fx_over_load", "Fy_over_load"))
                                and wall <= 60 * MINUTES)
    if data.static:
        r, wall, cpu, load = timed(diagnose, data, select=SELECT, write_set=False, progress=say)
        out["with_static_tests"] = {"wall_s": wall, "cpu_s": cpu, "load_1min_before_after": load, **held_out(r),
                                    "static_sinkage_rmse_mm": 1e3 * r["static_tests"]["sinkage_rmse_after_m"],
                                    "cpu_ratio": cpu / out["cpu_s"]}
    if reference:
        # the rows alone as the screened case above (and the report's searches): side by side
        r, wall, cpu, load = timed(diagnose, data, select=SELECT, write_set=False, progress=say, screen=False,
                                   static_tests=False)
        out["unscreened"] = {"wall_s": wall, "cpu_s": cpu, "load_1min_before_after": load, **held_out(r)}
    return out


def main(argv=None) -> int:
    ap = benchmarks.parser(__doc__)
    ap.add_argument("--data", default=str(DEFAULT_DATA))
    ap.add_argument("--reference", action="store_true", help="also the unscreened search (tens of minutes)")
    ap.add_argument("--skip-quick", action="store_true")
    ap.add_argument("--skip-traverse", action="store_true")
    ap.add_argument("--skip-one-wheel", action="store_true")
    args = ap.parse_args(argv)
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    out = {"machine": benchmarks.machine()}
    cmu = Path(args.data).is_dir()
    with tempfile.TemporaryDirectory() as d:
        diagnose(synth_one_wheel(Path(d) / "warm", effect="none"), write_set=False, **QUICK)  # load compiled code
        if cmu and not args.skip_one_wheel:
            out["cmu_le75_default"] = cmu_case(args.data, args.reference, say)
        if not (args.skip_quick or args.skip_one_wheel):  # the cheapest search on ~200 rows (the default before 0.2)
            data = read_cmu_single_wheel(args.data, per_trial=True) if cmu else \
                synth_one_wheel(Path(d) / "ow", effect="cohesion", magnitude=600.0)
            r, wall, cpu, _ = timed(diagnose, data, write_set=False, progress=say, **QUICK)
            out.update(one_wheel_rows=r["rows"], one_wheel_quick_diagnose_s=wall, one_wheel_quick_cpu_s=cpu,
                       one_wheel_quick_causes=r["causes"])
        if not args.skip_traverse:
            out.update(traverse(Path(d), say))
    return benchmarks.finish(out, args.out)


def traverse(folder: Path, say) -> dict:
    """The traverse case: four synthetic runs of 30 s with a hidden 2° slope offset, diagnosed."""
    path = synth_traverse(folder / "trav", effect="slope_offset", magnitude=TRAVERSE_TRUTH_DEG, seed=1)
    r, wall, cpu, load = timed(diagnose, path, write_set=False, progress=say)
    fit = r["fitted"].get("slope_offset")
    g = r["gain"]
    return {"traverse_runs": 4, "traverse_run_s": 30.0, "traverse_diagnose_s": wall, "traverse_diagnose_cpu_s": cpu,
            "traverse_load_average": list(load),
            "traverse_target_s": TRAVERSE_TARGET_S, "traverse_simulated_runs": r["simulated_runs"],
            "traverse_cause": r["cause"], "traverse_fitted": r["fitted"], "traverse_truth_deg": TRAVERSE_TRUTH_DEG,
            "traverse_fitted_error_sigma": None if fit is None else (fit["value"] - TRAVERSE_TRUTH_DEG) / fit["stderr"],
            "traverse_held_out_error_before": g["held_out_error_before"],
            "traverse_held_out_error_after": g["held_out_error_after"],
            "traverse_candidates": len(r["candidates"]),
            # consistency: the least likely candidate against the base model (never below −k ln n
            # when causes are fitted by the likelihood that ranks them)
            "traverse_lowest_delta_bic": min(((c["delta_bic"], c["name"]) for c in r["candidates"]), default=None),
            "traverse_not_fitted": [n["name"] for n in r.get("not_fitted", [])]}


if __name__ == "__main__":
    sys.exit(main())
