"""``moonraker run``: one slope traverse, its summary, and the trajectory and recording files.

The library is imported inside the handler: the simulation loads MuJoCo and numba (and a
recording rerun), which ``moonraker --help`` does not need.
"""

from __future__ import annotations

import json

from .._io import check_output_dir, check_output_path, jsonable
from ..errors import MoonrakerError
from .common import add_model_args, add_rover_args, base_config, calibrated, say, warn


def add_parsers(sub) -> None:
    r = sub.add_parser("run", help="simulate a slope traverse (MuJoCo + terramechanics)")
    r.add_argument("--slope", type=float, default=20.0, help="slope angle alpha [deg] (default 20)")
    r.add_argument("--heading", type=float, default=0.0,
                   help="initial heading gamma from the traverse axis, nose up-slope > 0 [deg]")
    r.add_argument("--speed", type=float, default=0.03, help="desired speed [m/s] (default 0.03)")
    r.add_argument("--duration", type=float, default=60.0, help="simulated time [s] (default 60)")
    r.add_argument("--input", choices=["velocity", "torque"], default="velocity",
                   help="velocity: wheel-rate law; torque: the thesis's PD law (eq 56) on the speed")
    r.add_argument("--wheel-rate-law", default=None, choices=["open_loop", "eq57", "feedback"],
                   help="velocity input law (default open_loop: w = v/(r_e (1 - s_ref) cos gamma))")
    r.add_argument("--slip-ref", type=float, default=None, help="reference slip of the wheel-rate law (default 0.2)")
    r.add_argument("--heading-hold", action="store_true", help="hold the initial heading by skid steering")
    r.add_argument("--wheel-rates", default=None, metavar="CSV",
                   help="replay measured wheel rates: a CSV with time_s, omega_1_rad_s .. omega_4_rad_s "
                        "(wheels 1 FL, 2 RL, 3 RR, 4 FR; linear between samples); --speed is then the initial speed only")
    r.add_argument("--initial-speed", type=float, default=None, help="initial speed [m/s] (default: --speed)")
    add_model_args(r, wheel_default=None)
    add_rover_args(r)
    r.add_argument("--terrain", default="plane",
                   help="plane (default; tilted by --slope), ramp:DEG, bump:HEIGHT_M,WIDTH_M, crater:DEPTH_M,RADIUS_M, "
                        "FILE.npy (elevations [m]) or FILE.png (16-bit); a grid is under vertical gravity, so ramp:20 "
                        "with --slope 0 is the heightfield twin of --slope 20")
    r.add_argument("--terrain-size", default=None, metavar="X_M,Y_M[,Z_M]",
                   help="extent of a terrain file (a PNG also its elevation range Z_M), or of an analytic grid "
                        "(default 12,8), centred on the start")
    r.add_argument("--soil-map", default=None, metavar="FILE.toml",
                   help="soil sets by region (polygons or a raster of names): each wheel takes the soil under its "
                        "contact; --soil is the soil outside them")
    r.add_argument("--direct", action="store_true", help="evaluate the wheel-soil model every step (no table)")
    r.add_argument("--dt", type=float, default=1e-3, help="time step [s] (default 0.001)")
    r.add_argument("--record-hz", type=float, default=100.0, help="trajectory sampling rate [Hz]")
    r.add_argument("--table-dir", default=None, help="force-table cache folder")
    r.add_argument("--rrd", default=None, help="write a Rerun recording (.rrd)")
    r.add_argument("--out", default=None, help="write the trajectory (.csv or .npz) and FILE.json metadata")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    r.set_defaults(func=cmd_run)


def cmd_run(args) -> int:
    from ..sim import simulate  # heavy: MuJoCo and numba
    from ..sim.summary import summary_lines, summary_warnings

    _check_velocity_flags(args)
    cfg = calibrated(_run_config(args), args)
    if args.table_dir:
        check_output_dir(args.table_dir, "--table-dir", create=False)
    if args.out:
        check_output_path(args.out, (".csv", ".npz"), "--out")
    if args.rrd:
        check_output_path(args.rrd, (".rrd",), "--rrd")
    res = simulate(cfg, progress=not args.quiet)
    written = _write_files(res, args)
    if args.json:
        print(json.dumps(jsonable({**res.summary, **written})))
        return 0
    say(summary_lines(res.summary, cfg))
    warn(summary_warnings(res.summary))
    say(f"  wrote {v}" for v in written.values())
    return 0


def _check_velocity_flags(args) -> None:
    """The flags that set the wheel rates of --input velocity are refused with --input torque
    (given at all: the run configuration cannot tell them from its defaults)."""
    if args.input == "torque":
        for flag, v in (("--wheel-rate-law", args.wheel_rate_law), ("--slip-ref", args.slip_ref),
                        ("--wheel-rates", args.wheel_rates)):
            if v is not None:
                raise MoonrakerError(f"{flag} sets the wheel rates of --input velocity; with --input torque the "
                                     "wheel torques follow the speed law (eq 56)")


def _run_config(args):
    """The validated run configuration of the arguments (before --rover and --calibration)."""
    from ..measured import read_wheel_rates  # heavy: MuJoCo and numba
    from ..sim import RunConfig
    from ..sim.ground import parse_size

    return base_config(
        args, slope_deg=args.slope, heading_deg=args.heading, speed=args.speed, duration=args.duration,
        input=args.input, wheel_rate_law=args.wheel_rate_law or RunConfig.wheel_rate_law,
        slip_ref=args.slip_ref if args.slip_ref is not None else RunConfig.slip_ref,
        heading_hold=args.heading_hold, initial_speed=args.initial_speed, direct=args.direct, dt=args.dt,
        record_hz=args.record_hz, table_dir=args.table_dir, terrain=args.terrain,
        terrain_size=parse_size(args.terrain_size), soil_map=args.soil_map,
        wheel_rate_profile=read_wheel_rates(args.wheel_rates, RunConfig(rover=args.rover, wheel=args.wheel).rim_radius())
        if args.wheel_rates else None,
    ).validate()


def _write_files(res, args) -> dict:
    """The trajectory (--out) and the recording (--rrd), where asked for: {"out"/"rrd": path}."""
    from ..sim.output import write_csv  # heavy: MuJoCo and numba

    written = {}
    if args.out:
        written["out"] = str(write_csv(res, args.out))
    if args.rrd:
        from ..viz import write_recording  # heavy: rerun, and only for --rrd

        written["rrd"] = str(write_recording(res, args.rrd))
    return written
