"""``moonraker diagnose`` (what the model gets wrong on measured data, the cause, the gain),
``moonraker scorecard`` (a one-wheel dataset in the authors' own metric, per slip angle, for the base
set and a fitted set in sample and held out) and ``moonraker synth`` (synthetic data with a hidden
effect, to test the diagnosis).

The library is imported inside the handlers: it loads MuJoCo, numba and scipy, which
``moonraker --help`` does not need.
"""

from __future__ import annotations

import argparse
import json
import sys

from .._io import jsonable
from ..errors import MoonrakerError, check_range
from ..parameters import BuiltinName
from .common import float_list, name_list, progress_printer, seed


def add_parsers(sub) -> None:
    add_diagnose_parser(sub)
    add_scorecard_parser(sub)
    add_synth_parser(sub)


def add_diagnose_parser(sub) -> None:
    """``moonraker diagnose``'s options."""
    dg = sub.add_parser("diagnose", help="what the model gets wrong on measured data, the cause, the gain")
    dg.add_argument("path", help="one-wheel dataset (NAME.csv + NAME.toml), traverse folder, or the CMU data")
    dg.add_argument("--report", default=None, help="folder for plots and report.md")
    dg.add_argument("--select", default=None, metavar="CONDITIONS",
                    help="one-wheel data: diagnose only the rows meeting every condition, e.g. 'slip_angle_deg <= 75' "
                         "or 'load_N > 10, slip_ratio >= -0.5' (the rows' conditions: slip_ratio, slip_angle_deg, "
                         "load_N, speeds, grouping columns); the others are left out and counted")
    dg.add_argument("--exclude", default=None, metavar="NAMES",
                    help="causes to leave out of the search, comma-separated catalogue names (what the data cannot "
                         "have: e.g. wheel_radius where the radius was measured)")
    se = dg.add_argument_group("the search (on one-wheel data by default the whole procedure: the number of causes "
                               "decided by the evidence, beam 3, swaps, the backward check, passes; these options "
                               "only make it cheaper)")
    se.add_argument("--max-causes", type=int, default=None,
                    help="the most causes combined (default: as many as the evidence supports; traverses 3)")
    se.add_argument("--beam", type=int, default=None,
                    help="cause sets of each size the forward search keeps (default 3 on one-wheel data, 1 on "
                         "traverses: greedy)")
    se.add_argument("--no-swap", dest="swap", action="store_false", default=None,
                    help="skip the swaps of causes of the final set for others (one-wheel data: on by default)")
    se.add_argument("--no-prune", dest="prune", action="store_false", default=None,
                    help="skip the backward check, which drops each cause of the final set the others made "
                         "superfluous (one-wheel data: on by default)")
    se.add_argument("--swap", dest="swap", action="store_true", help=argparse.SUPPRESS)  # the default since 0.2
    se.add_argument("--prune", dest="prune", action="store_true", help=argparse.SUPPRESS)  # the default since 0.2
    se.add_argument("--passes", type=int, default=None,
                    help="the most passes of forward search, swaps and backward check, each from the set the "
                         "last left (default: until a pass changes nothing; 1: one)")
    se.add_argument("--quick", action="store_true",
                    help="the cheapest search: greedy, at most 3 causes, no swaps, no backward check, one pass "
                         "(seconds; the default before 0.2)")
    dg.add_argument("--floor", action="store_true",
                    help="also the model family's floor (one-wheel data): each held-out group fitted alone with "
                         "every soil cause free, the best the laws can do; says whether an error target is in reach")
    st = dg.add_mutually_exclusive_group()
    st.add_argument("--static-tests", default=None, metavar="FILE",
                    help="the wheel pushed straight down (test, load_N, sinkage_m; or the CMU static file), fitted "
                         "with one-wheel data: they test the pressure-sinkage law apart from slip and slip angle "
                         "(default: the data's own, a manifest's [static] file or the CMU folder's static file)")
    st.add_argument("--no-static-tests", dest="static_tests", action="store_false",
                    help="leave the data's own static tests out of the fit (the rows alone)")
    dg.add_argument("--start-from", default=None, metavar="SET_OR_JSON",
                    help="a soil set (name or .toml) in place of the data's; where it is a fitted one, e.g. fitted "
                         "on another wheel's data on the same sand, the diagnosis fits the wheel's and the test's "
                         "causes first, soil causes only where the evidence still asks (also automatic where the "
                         "data name a fitted soil); "
                         "or a previous diagnosis (its --json output or a report's diagnosis.json), whose causes "
                         "are refitted to these data from its values and kept where that lowers BIC")
    dg.add_argument("--known", default=None, metavar="NAME=VALUE+-SD,...",
                    help="what you know, as priors of the fit: mass_kg=12.2+-0.1 (weighed), radius_m, or a cause's "
                         "parameter in display units (slope_offset=0+-0.2 for a surveyed slope, c, phi, ...)")
    dg.add_argument("--keep-duplicates", action="store_true",
                    help="keep rows (or runs) that repeat an earlier one; by default they are merged and counted, "
                         "as each would count as an independent measurement")
    dg.add_argument("--no-write", action="store_true", help="do not write the fitted parameter set")
    dg.add_argument("--sets-dir", default=None, help="where fitted sets go (default ~/.moonraker_mj)")
    dg.add_argument("--workers", type=int, default=None,
                    help="traverses and tables of runs: threads simulating the runs (default: one per CPU); "
                         "one-wheel data: unused")
    dg.add_argument("--quiet", action="store_true")
    dg.add_argument("--json", action="store_true")
    dg.set_defaults(func=cmd_diagnose)


def add_scorecard_parser(sub) -> None:
    """``moonraker scorecard``'s options."""
    sc = sub.add_parser("scorecard", help="a one-wheel dataset in the authors' metric per slip angle: the base set, "
                                          "a fitted set in sample and held out, beside other models' figures")
    sc.add_argument("path", help="one-wheel dataset of condition means (NAME.csv + NAME.toml) or the CMU data")
    sc.add_argument("--set", default=None, metavar="FITTED",
                    help="a fitted soil set written by moonraker diagnose (name or path): scored in sample and held "
                         "out (its causes refitted without each slip angle in turn)")
    sc.add_argument("--select", default=None, metavar="CONDITIONS",
                    help="the rows scored, by their conditions, e.g. 'slip_angle_deg <= 75' (the range a set was "
                         "fitted on: its held-out folds are then refitted on that range alone)")
    sc.add_argument("--anchors", default=None, metavar="FILE",
                    help="other models' figures on the same metric (TOML; default: the package's for the wheel)")
    sc.add_argument("--plot", default=None, help="the per-slip-angle error bars (PNG)")
    sc.add_argument("--quiet", action="store_true")
    sc.add_argument("--json", action="store_true")
    sc.set_defaults(func=cmd_scorecard)


def add_synth_parser(sub) -> None:
    """``moonraker synth``'s options."""
    sy = sub.add_parser("synth", help="write a synthetic dataset with a hidden effect (for testing diagnose)")
    sy.add_argument("--kind", choices=["one-wheel", "traverse", "summary"], default="one-wheel",
                    help="one-wheel rows, traverses, or a summary table of runs (side slip per run)")
    sy.add_argument("--effect", default="none",
                    help="a catalogue cause, fx_offset or fy_offset (outside the catalogue), or none")
    sy.add_argument("--magnitude", default=None, help="the effect's value(s) in display units (default: typical)")
    sy.add_argument("--soil", default=BuiltinName("toyoura"))
    sy.add_argument("--wheel", default=None)
    sy.add_argument("--seed", type=seed, default=0)
    sy.add_argument("--wheel-rates", action="store_true",
                    help="traverses: also write the wheel rates as encoders log them (omega_<i>_rad_s)")
    sy.add_argument("--noise", type=float, default=0.02, help="force noise as a fraction of the load")
    sy.add_argument("--slip-angles", default=None,
                    help="one-wheel: the test plan's slip angles in degrees, e.g. 0,15,30,45,60 (default 0,8,16,30)")
    sy.add_argument("--load-noise", type=float, default=None,
                    help="one-wheel: noise of the load reading as a fraction of the load, written with its SD "
                         "(default 0 for every effect; --effect rig_load needs it, e.g. 0.05)")
    sy.add_argument("--out", required=True, help="NAME (one-wheel: writes NAME.csv, NAME.toml) or a folder")
    sy.add_argument("--json", action="store_true")
    sy.set_defaults(func=cmd_synth)


def cmd_diagnose(args) -> int:
    from ..batch import check_workers  # heavy: MuJoCo, numba and scipy
    from ..diagnose import CATALOGUE, MAX_BEAM, MAX_PASSES, QUICK, diagnose, summary_lines
    from ..measured import load_dataset

    for flag, v, hi in (("--max-causes", args.max_causes, len(CATALOGUE)), ("--beam", args.beam, MAX_BEAM),
                        ("--passes", args.passes, MAX_PASSES)):
        if v is not None:
            check_range(flag, v, 1, hi)
    check_workers(args.workers)
    search = {"max_causes": args.max_causes, "beam": args.beam, "swap": args.swap, "prune": args.prune,
              "passes": args.passes}
    if args.quick:  # the cheapest search; an option given with it still counts
        search = {k: QUICK[k] if v is None else v for k, v in search.items()}
    data = load_dataset(args.path, keep_duplicates=args.keep_duplicates)
    res = diagnose(data, write_set=not args.no_write, set_dir=args.sets_dir, report_dir=args.report,
                   progress=progress_printer(args.quiet), workers=args.workers, floor=args.floor,
                   static_tests=args.static_tests, exclude=name_list(args.exclude) if args.exclude else (),
                   start_from=args.start_from, select=args.select, known=args.known, **search)
    print(json.dumps(jsonable(res)) if args.json else "\n".join(summary_lines(res, sets_dir=args.sets_dir)))
    return 0


def cmd_scorecard(args) -> int:
    from .._io import check_output_path
    from ..diagnose.plots import scorecard_figure  # heavy: numba, scipy
    from ..diagnose.scorecard import load_anchors, scorecard, scorecard_lines
    from ..measured import load_dataset

    if args.plot:
        check_output_path(args.plot, (".png",), "--plot")
    data = load_dataset(args.path)
    anchors = load_anchors(data.wheel.meta.name, args.anchors) if hasattr(data, "wheel") else None
    card = scorecard(data, args.set, select=args.select, progress=progress_printer(args.quiet))
    if args.plot:
        scorecard_figure(card, args.plot, anchors)
    print(json.dumps(jsonable(card)) if args.json else "\n".join(
        scorecard_lines(card, anchors) + ([f"plot: {args.plot}"] if args.plot else [])))
    return 0


def cmd_synth(args) -> int:
    from .. import synth  # heavy: numba, scipy

    if args.magnitude is not None and args.effect in (None, "none"):
        raise MoonrakerError("--magnitude: the data without an effect (--effect none) has no magnitude")
    mag = float_list("--magnitude", args.magnitude) if args.magnitude else synth.default_magnitude(args.effect)
    if isinstance(mag, list) and len(mag) == 1:
        mag = mag[0]
    if args.kind == "one-wheel":
        if args.wheel_rates:
            raise MoonrakerError("--wheel-rates applies to traverse data (--kind traverse)")
        angles = synth.SLIP_ANGLES_DEG if args.slip_angles is None else float_list("--slip-angles", args.slip_angles)
        info = {}
        path = synth.synth_one_wheel(args.out, effect=args.effect, magnitude=mag, soil=args.soil,
                                     wheel=args.wheel or BuiltinName("pfm2-smooth"), seed=args.seed, noise=args.noise,
                                     slip_angles_deg=angles, load_noise=args.load_noise, info=info)
        for line in synth.warning_lines(args.effect, info["effect_size"]):
            print(line, file=sys.stderr)
    else:
        if args.wheel:
            raise MoonrakerError("--wheel applies to one-wheel data; a traverse uses the rover's wheels")
        if args.slip_angles is not None:
            raise MoonrakerError("--slip-angles applies to one-wheel data; a traverse's slip angles follow from its runs")
        if args.load_noise is not None:
            raise MoonrakerError("--load-noise applies to one-wheel data; a traverse's loads follow from its rover")
        if args.kind == "summary" and args.wheel_rates:
            raise MoonrakerError("--wheel-rates applies to traverse data (--kind traverse)")
        if args.kind == "summary":
            path = synth.synth_summary(args.out, effect=args.effect, magnitude=mag, soil=args.soil, seed=args.seed)
        else:
            path = synth.synth_traverse(args.out, effect=args.effect, magnitude=mag, soil=args.soil, seed=args.seed,
                                        wheel_rates=args.wheel_rates)
    result = {"path": str(path), "kind": args.kind, **({"effect_size": info["effect_size"]}
                                                       if args.kind == "one-wheel" else {})}
    print(json.dumps(result) if args.json else "\n".join(synth.summary_lines(result)))
    return 0
