"""Many runs: ``moonraker sweep`` (a resumable grid of runs), ``moonraker uncertainty`` (a soil
distribution propagated through the traverse) and ``moonraker sensitivity`` (one parameter at a
time).

The library is imported inside the handlers: it loads MuJoCo, numba and scipy, which
``moonraker --help`` does not need.
"""

from __future__ import annotations

import dataclasses
import json

from .._io import check_output_dir, check_output_path, jsonable
from ..errors import MoonrakerError
from ..parameters import load_soil
from .common import (add_model_args, add_rover_args, base_config, calibrated, name_list, progress_printer, say,
                     seed, warn)


def add_parsers(sub) -> None:
    sw = sub.add_parser("sweep", help="run the cartesian product of slopes, headings, speeds (and soils)")
    sw.add_argument("--slope", default="0:20:5", help="slopes [deg]: start:stop:step or a,b,c (default 0:20:5)")
    sw.add_argument("--heading", default="0", help="headings [deg]: start:stop:step or a,b,c (default 0)")
    sw.add_argument("--speed", default="0.03", help="speeds [m/s]: a,b,c or start:stop:step (default 0.03)")
    add_model_args(sw, wheel_default=None)
    add_rover_args(sw)
    sw.add_argument("--duration", type=float, default=30.0, help="simulated time per case [s] (default 30)")
    sw.add_argument("--input", choices=["velocity", "torque"], default="velocity")
    sw.add_argument("--direct", action="store_true")
    sw.add_argument("--record-hz", type=float, default=10.0, help="trajectory sampling per case (default 10 Hz)")
    sw.add_argument("--out", default="sweep", help="output folder (default ./sweep); rerun to resume")
    sw.add_argument("--workers", type=int, default=None, help="threads (default: one per CPU)")
    sw.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786) to scale out")
    sw.add_argument("--table-dir", default=None)
    sw.add_argument("--quiet", action="store_true")
    sw.add_argument("--json", action="store_true")
    sw.set_defaults(func=cmd_sweep)

    uq = sub.add_parser("uncertainty", help="propagate a soil-parameter distribution through the traverse")
    _add_traverse_args(uq)
    uq.add_argument("--vary", action="append", help="NAME=LO:HI[unit] (uniform) or NAME=MEAN~SD[unit] (normal); repeat")
    uq.add_argument("--literature", action="store_true", help="add the built-in literature ranges (docs/many-runs.md)")
    uq.add_argument("--covariance", default=None, help="JSON with names, mean, covariance (e.g. from a fit)")
    uq.add_argument("--samples", type=int, default=32, help="Latin-hypercube samples (default 32)")
    uq.add_argument("--seed", type=seed, default=0)
    uq.add_argument("--distance", type=float, default=10.0, help="traverse length along x_h [m] (default 10)")
    uq.add_argument("--threshold", type=float, default=None, help="report P(side slip > THRESHOLD m)")
    uq.add_argument("--plot", default=None, help="trajectory envelope (PNG)")
    uq.set_defaults(func=cmd_uncertainty)

    se = sub.add_parser("sensitivity", help="side slip against each soil parameter (thesis Figs 39-52)")
    _add_traverse_args(se)
    se.add_argument("--params", default=None, help="comma-separated (default a0,a1,c,kappa,k_phi_prime,n,phi)")
    se.add_argument("--points", type=int, default=5, help="values per parameter (default 5)")
    se.add_argument("--distance", type=float, default=2.0, help="traverse length along x_h [m] (default 2)")
    se.add_argument("--out", default="sensitivity", help="folder for the PNG files and sensitivity.json")
    se.set_defaults(func=cmd_sensitivity)


def _add_traverse_args(q):
    """The traverse, model, rover and run arguments uncertainty and sensitivity share."""
    q.add_argument("--slope", type=float, default=20.0, help="slope [deg] (default 20)")
    q.add_argument("--heading", type=float, default=0.0, help="heading [deg] (default 0)")
    q.add_argument("--speed", type=float, default=0.03, help="desired speed [m/s]")
    add_model_args(q, wheel_default=None)
    add_rover_args(q)
    q.add_argument("--workers", type=int, default=None, help="threads simulating the runs (default: one per CPU)")
    q.add_argument("--quiet", action="store_true")
    q.add_argument("--json", action="store_true")


def cmd_sweep(args) -> int:
    from ..batch import check_workers, parse_values, sweep, sweep_lines  # heavy: MuJoCo and numba

    axes = {"slope_deg": parse_values("--slope", args.slope), "heading_deg": parse_values("--heading", args.heading),
            "speed": parse_values("--speed", args.speed)}
    if "," in args.soil:
        axes["soil"] = parse_values("--soil", args.soil, kind=str)
    base = base_config(args, duration=args.duration, input=args.input, record_hz=args.record_hz,
                       direct=args.direct, table_dir=args.table_dir)
    if "soil" in axes:
        base = dataclasses.replace(base, soil=axes["soil"][0])
    check_workers(args.workers)
    res = sweep(calibrated(base, args), axes, args.out, workers=args.workers, scheduler=args.scheduler,
                progress=not args.quiet)
    if args.json:
        say([json.dumps(res)])
    elif res["interrupted"]:  # what stopped the command goes where errors go; a finished sweep on stdout
        say(sweep_lines(res), err=True)
    else:
        say(sweep_lines(res))
    return 130 if res["interrupted"] else 0


def cmd_uncertainty(args) -> int:
    from ..batch import check_workers  # heavy: MuJoCo, numba and scipy
    from ..uq import distributions, plot_envelope, uncertainty, uncertainty_lines

    if args.plot:
        check_output_path(args.plot, (".png",), "--plot")
    check_workers(args.workers)
    base = calibrated(_traverse_config(args), args)
    dists, cov = distributions(load_soil(args.soil), args.vary, literature=args.literature, covariance=args.covariance)
    res = uncertainty(base, dists=dists, covariance=cov, n=args.samples, seed=args.seed, distance=args.distance,
                      threshold=args.threshold, workers=args.workers, progress=progress_printer(args.quiet))
    if args.plot:
        res["plot"] = plot_envelope(res, args.plot)
    res.pop("_runs")
    if args.json:
        print(json.dumps(jsonable(res), allow_nan=False))
        return 0
    say(uncertainty_lines(res))
    warn(res["warnings"])
    return 0


def cmd_sensitivity(args) -> int:
    from ..batch import check_workers  # heavy: MuJoCo, numba and scipy
    from ..uq import SENSITIVITY_PARAMS, plot_sensitivity, sensitivity, sensitivity_lines

    check_workers(args.workers)
    base = calibrated(_traverse_config(args), args)
    params = name_list(args.params) if args.params is not None else list(SENSITIVITY_PARAMS)
    if not params:
        raise MoonrakerError(f"--params {args.params!r}: give at least one parameter name")
    check_output_dir(args.out, "--out", create=False)  # fail now, not after the runs
    res = sensitivity(base, params=params, points=args.points, distance=args.distance, workers=args.workers,
                      progress=progress_printer(args.quiet))
    res["plots"] = plot_sensitivity(res, args.out)
    if args.json:
        print(json.dumps(jsonable(res), allow_nan=False))
        return 0
    say(sensitivity_lines(res, args.out))
    warn(res["warnings"])
    return 0


def _traverse_config(args):
    """The run configuration of uncertainty's and sensitivity's traverse arguments."""
    return base_config(args, slope_deg=args.slope, heading_deg=args.heading, speed=args.speed)
