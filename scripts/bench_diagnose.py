"""Diagnosis speed: a one-wheel dataset of about 200 rows over the whole catalogue, and a
traverse dataset of four runs of 30 s (synthetic, with a hidden slope offset).

    python scripts/bench_diagnose.py [--data ../shared/data/cmu-3d-terramechanics] [--out F.json]

The one-wheel case is the CMU per-trial file (189 rows) when present, else a synthetic dataset.
Prints one JSON object: one_wheel_rows, one_wheel_diagnose_s (greedy), one_wheel_beam3_diagnose_s
(`beam=3`); for the traverse traverse_diagnose_s (target traverse_target_s) and its CPU time, the
1-minute load average before and after it, traverse_simulated_runs (the simulations the diagnosis
ran: its cost, free of the machine's load), the cause and fitted value found, the truth and the
fitted value's error against it in standard errors, the held-out side-slip error over distance
before and after, the lowest candidate ΔBIC and the causes not fitted. `--skip-one-wheel`: the
traverse alone.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from moonraker_mj import benchmarks
from moonraker_mj.diagnose import diagnose
from moonraker_mj.measured import read_cmu_single_wheel
from moonraker_mj.synth import synth_one_wheel, synth_traverse

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "cmu-3d-terramechanics"
TRAVERSE_TARGET_S = 60.0  # issue 26: four runs of 30 s on two cores
TRAVERSE_TRUTH_DEG = 2.0  # the hidden slope offset


def main(argv=None) -> int:
    ap = benchmarks.parser(__doc__)
    ap.add_argument("--data", default=str(DEFAULT_DATA))
    ap.add_argument("--skip-traverse", action="store_true")
    ap.add_argument("--skip-one-wheel", action="store_true")
    args = ap.parse_args(argv)
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    out = {"machine": benchmarks.machine()}
    with tempfile.TemporaryDirectory() as d:
        if Path(args.data).is_dir():
            data = read_cmu_single_wheel(args.data, per_trial=True)
        else:
            data = synth_one_wheel(Path(d) / "ow", effect="cohesion", magnitude=600.0)
        diagnose(synth_one_wheel(Path(d) / "warm", effect="none"), write_set=False)  # load compiled code
        if not args.skip_one_wheel:
            t0 = time.perf_counter()
            r = diagnose(data, write_set=False, progress=say)
            out.update(one_wheel_rows=r["rows"], one_wheel_diagnose_s=time.perf_counter() - t0,
                       one_wheel_cause=r["cause"], one_wheel_causes=r["causes"])
            t0 = time.perf_counter()  # the wider search (--beam 3), at the CLI's default of three causes
            r = diagnose(data, write_set=False, progress=say, beam=3)
            out.update(one_wheel_beam3_diagnose_s=time.perf_counter() - t0, one_wheel_beam3_causes=r["causes"])
        if not args.skip_traverse:
            out.update(traverse(Path(d), say))
    return benchmarks.finish(out, args.out)


def traverse(folder: Path, say) -> dict:
    """The traverse case: four synthetic runs of 30 s with a hidden 2° slope offset, diagnosed."""
    path = synth_traverse(folder / "trav", effect="slope_offset", magnitude=TRAVERSE_TRUTH_DEG, seed=1)
    load = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    r = diagnose(path, write_set=False, progress=say)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    fit = r["fitted"].get("slope_offset")
    g = r["gain"]
    return {"traverse_runs": 4, "traverse_run_s": 30.0, "traverse_diagnose_s": wall, "traverse_diagnose_cpu_s": cpu,
            "traverse_load_average": [load, os.getloadavg()[0]],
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
