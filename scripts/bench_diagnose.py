"""Diagnosis speed and result: `moonraker diagnose`'s default on the CMU smooth-wheel rows up to 75°
against the report's held-out result, the cheapest search (`--quick`) on the per-trial rows, and a
traverse of four runs of 30 s (synthetic, with a hidden slope offset).

    python scripts/bench_diagnose.py [--data ../shared/data/cmu-3d-terramechanics] [--out F.json]
                                     [--reference] [--skip-quick] [--skip-traverse]

The CMU case is what a user types, `moonraker diagnose DATA --select 'slip_angle_deg <= 75'`: the
whole procedure (the number of causes decided by the evidence, beam 3, swaps, the backward check,
passes), with its wall and CPU time, the machine's load before and after, and its held-out errors
(one slip angle at a time) next to the report's (`scripts/cmu_report.py`, docs/findings/cmu.md:
Fx/W 0.051, Fy/W 0.050, sinkage 1.5 mm; target: within 0.005 in at most 3 min on 2 cores).
`--reference` also runs the same search unscreened (every candidate fitted to convergence and held
out by folds fitted so, as the report's searches did; tens of minutes), side by side in this run.
Without the CMU data the one-wheel cases are synthetic. Prints one JSON object.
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
    data = load_dataset(data_dir)
    r, wall, cpu, load = timed(diagnose, data, select=SELECT, write_set=False, progress=say)
    out = {"rows": r["rows"], "select": SELECT, "candidate_causes": len(r["candidates"]), "wall_s": wall,
           "cpu_s": cpu, "load_1min_before_after": load, **held_out(r), "report": REPORT}
    out["within_target"] = bool(all(out[k] <= REPORT[k] + WITHIN for k in ("Fx_over_load", "Fy_over_load"))
                                and wall <= 60 * MINUTES)
    if reference:
        r, wall, cpu, load = timed(diagnose, data, select=SELECT, write_set=False, progress=say, screen=False)
        out["unscreened"] = {"wall_s": wall, "cpu_s": cpu, "load_1min_before_after": load, **held_out(r)}
    return out


def main(argv=None) -> int:
    ap = benchmarks.parser(__doc__)
    ap.add_argument("--data", default=str(DEFAULT_DATA))
    ap.add_argument("--reference", action="store_true", help="also the unscreened search (tens of minutes)")
    ap.add_argument("--skip-quick", action="store_true")
    ap.add_argument("--skip-traverse", action="store_true")
    args = ap.parse_args(argv)
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    out = {"machine": benchmarks.machine()}
    cmu = Path(args.data).is_dir()
    with tempfile.TemporaryDirectory() as d:
        diagnose(synth_one_wheel(Path(d) / "warm", effect="none"), write_set=False, **QUICK)  # load compiled code
        if cmu:
            out["cmu_le75_default"] = cmu_case(args.data, args.reference, say)
        if not args.skip_quick:  # the cheapest search on about 200 rows (the default before 0.2)
            data = read_cmu_single_wheel(args.data, per_trial=True) if cmu else \
                synth_one_wheel(Path(d) / "ow", effect="cohesion", magnitude=600.0)
            r, wall, cpu, _ = timed(diagnose, data, write_set=False, progress=say, **QUICK)
            out.update(one_wheel_rows=r["rows"], one_wheel_quick_diagnose_s=wall, one_wheel_quick_cpu_s=cpu,
                       one_wheel_quick_causes=r["causes"])
        if not args.skip_traverse:
            path = synth_traverse(Path(d) / "trav", effect="slope_offset", magnitude=2.0, seed=1)
            r, wall, cpu, _ = timed(diagnose, path, write_set=False, progress=say)
            out.update(traverse_runs=4, traverse_run_s=30.0, traverse_diagnose_s=wall,
                       traverse_simulated_runs=r["simulated_runs"], traverse_cause=r["cause"],
                       traverse_fitted=r["fitted"])
    return benchmarks.finish(out, args.out)


if __name__ == "__main__":
    sys.exit(main())
