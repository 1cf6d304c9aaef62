"""Errors that are the user's to fix, and notices the user should see.

A :class:`MoonrakerError` carries a one-line message naming the parameter, the value and
the valid range; the command line prints it without a traceback and exits non-zero. A
:class:`MoonrakerNotice` (:func:`notice`) does not stop the command: the command line prints it
as one line on stderr.
"""

import warnings


class MoonrakerError(ValueError):
    """A user's mistake or an impossible request (bad input, unknown set, bad file)."""


class SoilCannotCarry(MoonrakerError):
    """The soil cannot carry the load asked of it (the sinkage would pass its limit): a request
    that is impossible on physics, as opposed to a bad input or a missing file. A diagnosis trying
    soil values takes it to mean "far off" and goes on; any other error stops it."""


def check_range(name, value, lo, hi, *, unit="", where="", lo_open=False, hi_open=False):
    """Return ``float(value)`` if it is finite and inside [lo, hi], else raise.

    ``where`` prefixes the message (e.g. a file and key). Open ends are written with
    parentheses in the message so that the valid range reads exactly as enforced.
    """
    prefix = f"{where}: " if where else ""
    if isinstance(value, (bool, str, bytes)):  # float() would take true as 1 and "0.09" as 0.09
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not a number") from None
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    u = f" {unit}" if unit else ""
    rng = f"{lb}{lo:g}, {hi:g}{rb}{u}"
    if v != v or v in (float("inf"), float("-inf")):
        raise MoonrakerError(f"{prefix}{name} = {value!r} is not finite; valid range {rng}")
    too_low = v <= lo if lo_open else v < lo
    too_high = v >= hi if hi_open else v > hi
    if too_low or too_high:
        raise MoonrakerError(f"{prefix}{name} = {v:g}{u} is outside the valid range {rng}")
    return v


class MoonrakerNotice(UserWarning):
    """Something the user should know that does not stop the command (a user set ignored because
    it has a built-in set's name, a user folder that is a file); the command line prints it as one
    line ``moonraker VERB: notice: …`` on stderr, once."""


def notice(message: str) -> None:
    """Tell the user ``message`` (a :class:`MoonrakerNotice`; Python shows each one once)."""
    warnings.warn(message, MoonrakerNotice, stacklevel=2)
