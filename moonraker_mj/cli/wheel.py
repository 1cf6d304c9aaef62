"""``moonraker wheel`` (the wheel–soil model at one condition) and ``moonraker table`` (a force table).

The library is imported inside the handlers: it compiles numba kernels, which ``moonraker --help``
does not need.
"""

from __future__ import annotations

import json

from ..parameters import BuiltinName
from .common import add_model_args, say, warn


def add_parsers(sub) -> None:
    w = sub.add_parser("wheel", help="evaluate the wheel–soil model at one condition")
    add_model_args(w, wheel_default="pfm2")
    w.add_argument("--load", type=float, help="vertical load W [N] (sinkage solved from Fz = W)")
    w.add_argument("--sinkage", type=float, help="rim sinkage h [m] instead of a load")
    w.add_argument("--slip", type=float, default=0.2, help="slip ratio s in [-1, 1] (thesis eq 10; default 0.2)")
    w.add_argument("--slip-angle", type=float, default=0.0, help="slip angle beta [deg] in [-90, 90]")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.set_defaults(func=cmd_wheel)

    t = sub.add_parser("table", help="build (or reuse) a force table")
    add_model_args(t)
    t.add_argument("--rover", default=BuiltinName("moonraker"), help="rover set whose loads the table must cover")
    t.add_argument("--dir", default=None, help="table directory (default: forcetables/ or the user cache)")
    t.add_argument("--rebuild", action="store_true", help="build even if a cached table exists")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_table)


def cmd_wheel(args) -> int:
    from ..terramechanics.condition import evaluate, summary_lines  # heavy: numba

    d = evaluate(args.soil, args.wheel, args.model, slip=args.slip, slip_angle_deg=args.slip_angle, load=args.load,
                 sinkage=args.sinkage, gravity=args.gravity)
    warn(d["beyond_fitted_domain"])  # a fitted set used beyond the range of its data: on stderr and in the JSON
    say([json.dumps(d)] if args.json else summary_lines(d))
    return 0


def cmd_table(args) -> int:
    from ..forcetable import table_lines, table_summary  # heavy: numba

    d = table_summary(args.soil, args.wheel, args.model, rover=args.rover, directory=args.dir, rebuild=args.rebuild,
                      progress=not args.quiet, gravity=args.gravity)
    say([json.dumps(d)] if args.json else table_lines(d))
    warn(d["beyond_fitted_domain"], "note")
    return 0
