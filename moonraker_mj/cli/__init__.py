"""The ``moonraker`` command line: a thin shell over the library.

Each verb parses its arguments, calls one library function and prints text or one JSON
object; the checks on values and the wording of results are the library's, so that a Python
user gets the same refusals and words. A user's mistake exits with status 2 and one line on
stderr, never a traceback.

One module per group of verbs, each adding its parsers (``add_parsers``) and holding its
handlers: :mod:`.wheel` (wheel, table), :mod:`.run`, :mod:`.compensate` (compensate,
attitude), :mod:`.many_runs` (sweep, uncertainty, sensitivity), :mod:`.diagnose` (diagnose,
synth), :mod:`.replay`, :mod:`.sets`; :mod:`.common` holds what they share.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import warnings

from .. import __version__
from ..errors import MoonrakerError, MoonrakerNotice
from . import compensate, diagnose, many_runs, replay, run, sets, wheel
from .common import Parser

GROUPS = (wheel, run, compensate, many_runs, diagnose, replay, sets)  # in the order --help lists the verbs


def build_parser() -> argparse.ArgumentParser:
    """The ``moonraker`` parser: every group's verbs."""
    p = Parser(prog="moonraker", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"moonraker_mj {__version__}")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=Parser)
    for group in GROUPS:
        group.add_parsers(sub)
    return p


_VALUE_LIST = re.compile(r"^-[0-9.][0-9.eE:,+-]*$")


def _join_negative_values(argv):
    """``--heading -10:10:5`` → ``--heading=-10:10:5`` (argparse would read an option)."""
    out = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("--") and "=" not in a and i + 1 < len(argv) and _VALUE_LIST.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _quiet_broken_pipe():
    """Point stdout and stderr at /dev/null so that Python's flush at exit cannot fail again
    (Python docs, "Note on SIGPIPE")."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        try:
            os.dup2(devnull, stream.fileno())
        except (OSError, ValueError):  # not a real file (e.g. captured by a test)
            pass
    os.close(devnull)


def _notice_printer(verb, show_other):
    """A ``warnings.showwarning`` that prints each library notice (:class:`MoonrakerNotice`) once,
    as one line on stderr, and leaves every other warning to ``show_other``."""
    said = set()

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, MoonrakerNotice):
            return show_other(message, category, filename, lineno, file, line)
        if str(message) not in said:
            said.add(str(message))
            print(f"moonraker {verb}: notice: {message}", file=sys.stderr)

    return show


def main(argv=None) -> int:
    """Run the command of ``argv`` (default: the process's arguments); returns the exit status."""
    try:
        rc = _main(argv)
        sys.stdout.flush()  # a closed pipe shows here, not in Python's flush at exit
        return rc
    except BrokenPipeError:  # `moonraker ... | head`: stop quietly, as other tools do
        _quiet_broken_pipe()
        return 141  # 128 + SIGPIPE: what a shell reports for a tool stopped by a closed pipe


def _main(argv):
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: --help, --version, or a one-line usage error
        return int(e.code or 0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", MoonrakerNotice)
            warnings.showwarning = _notice_printer(args.verb, warnings.showwarning)
            return int(args.func(args) or 0)
    except MoonrakerError as e:
        print(f"moonraker {args.verb}: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise
    except OSError as e:  # a file the user named could not be read or written
        where = f" {e.filename}" if getattr(e, "filename", None) else ""
        print(f"moonraker {args.verb}: error:{where} {e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"moonraker {args.verb}: interrupted", file=sys.stderr)
        return 130
