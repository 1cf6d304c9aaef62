"""Diagnosis of a table of runs, speed and result: the thesis's Table 5 and the summary blind test,
each with the table's cheap steps (the default) and without them (``screen=False``: short
trust-region fits and folds fitted so), side by side in this process.

    python scripts/bench_summary.py [--out F.json] [--skip-table5] [--skip-blind]

Table 5 is what docs/findings/thesis-table5.md runs: `moonraker diagnose docs/examples/thesis-table5
--max-causes 1 --exclude <the wheel's own laws>` (seven causes). The blind case is
tests/diagnose/test_summary_table.py's: two 6 s runs with a hidden 3° slope error, the two setup
causes. For each, per variant: wall and CPU time of this process, the 1-minute load average before
and after, the runs simulated and the force tables built (a fresh table folder per variant), the
verdict, the fitted values and every candidate's ΔBIC and held-out error (which must agree between
the variants to the fit's tolerance). Prints one JSON object.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from moonraker_mj import benchmarks
from moonraker_mj.diagnose import CATALOGUE, diagnose
from moonraker_mj.diagnose.problems import SummaryProblem
from moonraker_mj.measured import load_summary
from moonraker_mj.synth import synth_summary

TABLE5 = Path(__file__).resolve().parents[1] / "docs" / "examples" / "thesis-table5"
TABLE5_KEEP = ("cohesion", "friction_angle", "side_force_scale", "rover_weight", "slope_offset", "heading_offset",
               "wheel_speed_bias")
BLIND_RUNS = ((10.0, 0.0, 0.05, 6.0), (20.0, 15.0, 0.05, 6.0))
BLIND_KEEP = ("slope_offset", "heading_offset")


def excluded(keep) -> list:
    """The causes of a traverse left out of the search: all but ``keep``."""
    return [n for n, c in CATALOGUE.items() if "traverse" in c.applies and n not in keep]


def timed_diagnosis(data, keep, screen, say) -> dict:
    """One diagnosis (``screen``: the table's cheap steps or not) with a fresh force-table folder:
    its cost and what it found."""
    with tempfile.TemporaryDirectory() as tables:
        before = os.environ.get("MOONRAKER_MJ_TABLES")
        os.environ["MOONRAKER_MJ_TABLES"] = tables
        try:
            load0, w0, c0 = os.getloadavg()[0], time.perf_counter(), time.process_time()
            r = diagnose(data, exclude=excluded(keep), max_causes=1, write_set=False, progress=say, screen=screen)
            wall, cpu, load1 = time.perf_counter() - w0, time.process_time() - c0, os.getloadavg()[0]
            built = len(list(Path(tables).glob("*.npz")))
        finally:
            if before is None:
                os.environ.pop("MOONRAKER_MJ_TABLES")
            else:
                os.environ["MOONRAKER_MJ_TABLES"] = before
    return {"wall_s": wall, "cpu_s": cpu, "load_1min_before_after": [load0, load1],
            "simulated_runs": r["simulated_runs"], "force_tables_built": built, "verdict": r["verdict"],
            "cause": r["cause"], "fitted": r["fitted"], "held_out_error_after": r["gain"]["held_out_error_after"],
            "candidates": {c["name"]: {"params": c["params"], "delta_bic": c["delta_bic"],
                                       "held_out_error": c["held_out_error"]} for c in r["candidates"]},
            "confounded_with": [{"name": c["name"], "delta_bic": c["delta_bic"], "rho": c["rho"],
                                 "separate_by": c["separate_by"]} for c in r["confounded_with"]]}


def side_by_side(data, keep, say) -> dict:
    """The default and the reference on the same data, one after the other, and their CPU ratio."""
    out = {"default": timed_diagnosis(data, keep, None, say), "reference": timed_diagnosis(data, keep, False, say)}
    out["cpu_ratio_reference_over_default"] = out["reference"]["cpu_s"] / out["default"]["cpu_s"]
    out["simulated_runs_ratio"] = out["reference"]["simulated_runs"] / out["default"]["simulated_runs"]
    return out


def main(argv=None) -> int:
    ap = benchmarks.parser(__doc__)
    ap.add_argument("--skip-table5", action="store_true")
    ap.add_argument("--skip-blind", action="store_true")
    args = ap.parse_args(argv)
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    out = {"machine": benchmarks.machine()}
    with tempfile.TemporaryDirectory() as d:
        path = synth_summary(Path(d) / "blind", effect="slope_offset", magnitude=3.0, seed=2, noise_pct=0.2,
                             runs=BLIND_RUNS)
        warm = SummaryProblem(load_summary(path))
        warm.predict(warm.soil)  # the compiled code loaded (or compiled) before anything is timed
        if not args.skip_blind:
            out["blind_slope_offset"] = {"truth_deg": 3.0, **side_by_side(path, BLIND_KEEP, say)}
        if not args.skip_table5:
            out["thesis_table5"] = side_by_side(TABLE5, TABLE5_KEEP, say)
    return benchmarks.finish(out, args.out)


if __name__ == "__main__":
    sys.exit(main())
