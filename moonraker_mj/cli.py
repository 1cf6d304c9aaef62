"""The ``moonraker`` command line: a thin shell over the library.

Each verb parses its arguments, calls one library function and prints text or one JSON
object. A user's mistake exits with status 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from . import __version__
from .errors import MoonrakerError, check_range


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_model_args(p, *, wheel_default="pfm2"):
    p.add_argument("--soil", default="toyoura", help="soil set name or .toml path (default: toyoura)")
    p.add_argument("--wheel", default=wheel_default, help=f"wheel set name or .toml path (default: {wheel_default})")
    p.add_argument("--model", default=None,
                   help="model preset and options, e.g. 'b0' or 'b0,shear=isotropic' (default: b0)")
    p.add_argument("--gravity", type=float, default=None, help="gravity for γ = ρg [m/s²] (default 9.80665)")


def _options(args):
    from .terramechanics.options import resolve_options

    return resolve_options(args.model)


def _gravity_kw(args):
    return {} if args.gravity is None else {"gravity": args.gravity}


# --- wheel -------------------------------------------------------------------------------
def cmd_wheel(args) -> int:
    from .terramechanics import WheelSoilModel

    if args.load is None and args.sinkage is None:
        raise MoonrakerError("give --load W [N] (sinkage solved) or --sinkage h [m]")
    if args.load is not None and args.sinkage is not None:
        raise MoonrakerError("give either --load or --sinkage, not both")
    if args.load is not None and not (args.load > 0):
        raise MoonrakerError(f"--load = {args.load:g} N must be > 0")
    model = WheelSoilModel(args.soil, args.wheel, _options(args), **_gravity_kw(args))
    beta = math.radians(check_range("--slip-angle", args.slip_angle, -90.0, 90.0, unit="deg"))
    if args.load is not None:
        res = model.at_load(args.slip, beta, args.load, on_bogged="raise")
    else:
        res = model.at_sinkage(args.slip, beta, args.sinkage)
    d = res.to_dict()
    d.update({"slip_ratio": args.slip, "slip_angle_deg": args.slip_angle,
              "load_N": args.load, "soil": model.soil.name, "wheel": model.wheel.name,
              "options": model.options, "slip_radius_m": model.slip_radius})
    if args.json:
        print(json.dumps(d))
        return 0
    print(f"{model.soil.name} / {model.wheel.name}  s = {args.slip:g}  beta = {args.slip_angle:g} deg  "
          + (f"W = {args.load:g} N" if args.load is not None else f"h = {args.sinkage:g} m"))
    rows = [("sinkage", d["sinkage_m"] * 1e3, "mm"), ("theta_f", d["theta_f_deg"], "deg"),
            ("theta_r", d["theta_r_deg"], "deg"), ("theta_m", d["theta_m_deg"], "deg"),
            ("Fx", d["Fx_N"], "N"), ("Fy", d["Fy_N"], "N"), ("Fz", d["Fz_N"], "N"),
            ("Mx", d["Mx_Nm"], "N m"), ("My", d["My_Nm"], "N m"), ("Mz", d["Mz_Nm"], "N m"),
            ("Fs (bulldozing)", d["Fs_N"], "N"), ("Fxg (grousers)", d["Fxg_N"], "N")]
    for name, v, u in rows:
        print(f"  {name:16s} {v:12.5f} {u}")
    print(f"  status           {d['status']}")
    return 0


# --- table -------------------------------------------------------------------------------
def cmd_table(args) -> int:
    import time

    from .forcetable import get_table

    t0 = time.perf_counter()
    table, path, built = get_table(args.soil, args.wheel, _options(args), rover=args.rover,
                                   directory=args.dir, rebuild=args.rebuild, progress=not args.quiet,
                                   **_gravity_kw(args))
    err = table.meta.get("interpolation_error", {}).get("error", {})
    d = {"path": str(path), "table_id": table.table_id, "points": table.grid.points,
         "build_s": table.meta["build_s"] if built else 0.0, "cached": not built,
         "wall_s": time.perf_counter() - t0, "shape": list(table.grid.shape),
         "max_interpolation_error": {k: v["max"] for k, v in err.items()}}
    if args.json:
        print(json.dumps(d))
    else:
        what = "built" if built else "cached"
        print(f"{what} table {table.table_id}: {d['points']} points {d['shape']} -> {path}")
        if err:
            worst = max(err, key=lambda k: err[k]["max"])
            print(f"  interpolation error on the traverse region: max {100 * err[worst]['max']:.3f} % ({worst})")
    return 0


# --- sets --------------------------------------------------------------------------------
def cmd_sets(args) -> int:
    from .parameters import available_sets, load_set

    kinds = [args.kind] if args.kind else ["soil", "wheel", "rover"]
    listing = {}
    for k in kinds:
        listing[k] = []
        for name, path in available_sets(k).items():
            s = load_set(k, path)
            listing[k].append({"name": name, "kind": s.meta.kind, "title": s.meta.title, "path": str(path)})
    if args.json:
        print(json.dumps(listing))
    else:
        for k, items in listing.items():
            print(f"{k}:")
            for it in items:
                print(f"  {it['name']:20s} {it['kind']:10s} {it['title']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="moonraker", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"moonraker_mj {__version__}")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser)

    w = sub.add_parser("wheel", help="evaluate the wheel–soil model at one condition")
    _add_model_args(w, wheel_default="pfm2")
    w.add_argument("--load", type=float, help="vertical load W [N] (sinkage solved from Fz = W)")
    w.add_argument("--sinkage", type=float, help="rim sinkage h [m] instead of a load")
    w.add_argument("--slip", type=float, default=0.2, help="slip ratio s in [-1, 1] (thesis eq 10; default 0.2)")
    w.add_argument("--slip-angle", type=float, default=0.0, help="slip angle beta [deg] in [-90, 90]")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.set_defaults(func=cmd_wheel)

    t = sub.add_parser("table", help="build (or reuse) a force table")
    _add_model_args(t)
    t.add_argument("--rover", default="moonraker", help="rover set whose loads the table must cover")
    t.add_argument("--dir", default=None, help="table directory (default: forcetables/ or the user cache)")
    t.add_argument("--rebuild", action="store_true", help="build even if a cached table exists")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_table)

    s = sub.add_parser("sets", help="list the parameter sets (built-in and user)")
    s.add_argument("--kind", choices=["soil", "wheel", "rover"])
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_sets)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except MoonrakerError as e:
        print(f"moonraker {args.verb}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"moonraker {args.verb}: interrupted", file=sys.stderr)
        return 130
