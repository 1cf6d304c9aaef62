"""What the command groups share: the one-line-error parser, the model and rover arguments,
argument types, list parsing, the run configuration from the arguments, and stderr lines.

The simulation is imported inside the two functions that build a run configuration: it loads
MuJoCo and numba, which ``moonraker --help`` and the verbs without a simulation do not need.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from ..errors import MoonrakerError
from ..parameters import BuiltinName


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def model_string(text):
    """argparse type: a --model string with at least a preset or an option (``,`` is not b0)."""
    if not any(p.strip() for p in text.split(",")):
        raise argparse.ArgumentTypeError(f"{text!r} is empty; give a preset such as b0 and/or NAME=VALUE options, "
                                         "e.g. b0,shear=isotropic")
    return text


def seed(text):
    """argparse type: a random seed, an integer in [0, 2**63)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed must be an integer, got {text!r}") from None
    if not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"--seed = {v} is outside the valid range [0, 2**63)")
    return v


def add_model_args(p, *, wheel_default="pfm2"):
    """--soil, --wheel, --model, --gravity: the wheel–soil model."""
    p.add_argument("--soil", default=BuiltinName("toyoura"), help="soil set name or .toml path (default: toyoura)")
    p.add_argument("--wheel", default=BuiltinName(wheel_default) if wheel_default else None,
                   help=f"wheel set name or .toml path (default: {wheel_default or 'the rover wheel, pfm2'})")
    p.add_argument("--model", default=None, type=model_string,
                   help="model preset and options, e.g. 'b0' or 'b0,shear=isotropic' (a preset, used as it is), or "
                        "'nodes=40' (changes only that); default: the options the soil set was made for, over b0")
    p.add_argument("--gravity", type=float, default=None,
                   help="gravity [m/s²]: the rover's weight and the soil's γ = ρg (default 9.80665; 1.62 the Moon)")


def add_rover_args(p):
    """--rover, --calibration: the rover set and a setup calibration."""
    p.add_argument("--rover", default=BuiltinName("moonraker"),
                   help="rover set (name or .toml): its MJCF and wheels, e.g. sojourner (default: moonraker)")
    p.add_argument("--calibration", default=None,
                   help="setup calibration JSON written by `moonraker diagnose` (slope/heading offsets, wheel-rate bias)")


def base_config(args, **extra):
    """The run configuration of the model arguments (``add_model_args``) and ``extra`` fields."""
    from ..sim import RunConfig  # heavy: MuJoCo and numba

    return RunConfig(soil=args.soil, wheel=args.wheel, model=args.model,
                     gravity=args.gravity if args.gravity is not None else 9.80665, **extra)


def calibrated(cfg, args):
    """``cfg`` on the rover of --rover, with the setup calibration of --calibration (if given)."""
    from ..sim import load_calibration, with_calibration  # heavy: MuJoCo and numba

    cfg = dataclasses.replace(cfg, rover=args.rover).validate()
    return with_calibration(cfg, load_calibration(args.calibration) if args.calibration else None)


def float_list(flag, text):
    """Comma-separated numbers (at least one), or a one-line error naming ``flag``."""
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise MoonrakerError(f"{flag} {text!r}: give comma-separated numbers, e.g. 0,5,10") from None
    if not vals:
        raise MoonrakerError(f"{flag}: give at least one value")
    return vals


def name_list(text):
    """Comma-separated names, blanks dropped (possibly none)."""
    return [n.strip() for n in text.split(",") if n.strip()]


def progress_printer(quiet):
    """A progress callback printing each message on stderr, or None with --quiet."""
    return None if quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))


def warn(lines, word="warning") -> None:
    """Say each line on stderr, as ``  warning: …`` (or another word)."""
    for w in lines:
        print(f"  {word}: {w}", file=sys.stderr)


def say(lines, *, err=False) -> None:
    """Print each line on stdout (``err``: on stderr)."""
    for line in lines:
        print(line, file=sys.stderr if err else sys.stdout)
