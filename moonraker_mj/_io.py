"""File helpers: atomic writes, so that nothing a user produced is half-written.

Every file is written to a temporary name in the same folder and renamed into place
(``os.replace`` is atomic on POSIX); a failure leaves the previous file untouched.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

from .errors import MoonrakerError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ""):
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix + ".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual permissions
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def check_output_path(path, suffixes=None, flag="output") -> Path:
    """Fail early, with a one-line error, if ``path`` cannot be written as a file; creates nothing
    (the writer makes the folders: :func:`atomic_path`)."""
    p = Path(path).expanduser()
    if suffixes and p.suffix.lower() not in suffixes:
        raise MoonrakerError(f"{flag} {path}: the file name must end in {' or '.join(suffixes)}")
    if p.is_dir():
        raise MoonrakerError(f"{flag} {path} is a folder; give a file name")
    check_output_dir(p.parent, flag, create=False)
    return p


def check_output_dir(d, flag="output", *, env=None, create=True) -> Path:
    """Check that folder ``d`` can be written (one-line error otherwise) and, with ``create``,
    make it. Without ``create`` nothing is left on disk: a folder that does not exist yet is
    judged by the nearest one above it that does, so that a command refused later (a bad
    value, an unknown set) leaves no empty folder behind.

    ``env``: ``d`` is the value of that environment variable, which the messages name.
    """
    d = Path(d).expanduser() if str(d) else Path(".")

    def refuse(what, e_or_text, at=d):
        why = e_or_text if isinstance(e_or_text, str) else _why(e_or_text, at)
        return MoonrakerError(f"{env}={d}: cannot {what} ({why})" if env else f"{flag}: cannot {what} {d} ({why})")

    if d.exists() and not d.is_dir():
        raise MoonrakerError(f"{env}={d} is a file, not a folder" if env else f"{flag}: {d} is a file, not a folder")
    existing = d
    while not existing.exists():  # the folder that would hold the new ones
        existing = existing.parent
    if not existing.is_dir():
        raise refuse("create the folder", f"{existing} is a file")
    if create:
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise refuse("create the folder", e, existing) from None
        existing = d
    try:  # the real test: create (and remove) a file there
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".moonraker-write-test."):
            pass
    except OSError as e:
        raise refuse("write in the folder" if existing == d else "create the folder", e, existing) from None
    return d


def _why(e: OSError, d: Path) -> str:
    """An OS error on creating a file in folder ``d``, in words: a folder that exists but will not
    hold new files (ENOENT there: /proc, /sys) is a special file system, not a missing path."""
    if e.errno == errno.ENOENT and d.is_dir():
        return "the folder does not hold new files: a virtual file system such as /proc or /sys"
    if e.errno == errno.EROFS:
        return "read-only file system"
    if e.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    return e.strerror or str(e)


def read_utf8(path, column_of=None) -> str:
    """The text of ``path`` as UTF-8 (a byte-order mark dropped), or a one-line error naming the
    line (the row, as an editor counts) of the first byte that is not UTF-8; ``column_of(raw,
    position)`` may name the column of that byte too (a CSV)."""
    raw = Path(path).read_bytes()
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        col = column_of(raw, e.start) if column_of else None
        line = raw[:e.start].count(b"\n") + 1
        raise MoonrakerError(f"{path}, row {line}" + (f", column {col!r}" if col else "")
                             + f": byte 0x{raw[e.start]:02x} is not UTF-8 text: save the file as UTF-8"
                             + (" (a spreadsheet's 'CSV UTF-8')" if column_of else "")) from None


def write_text_atomic(path, text: str) -> None:
    """``text`` (UTF-8) written to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def jsonable(x):
    """``x`` with NumPy scalars and arrays as plain numbers and lists, and NaN or inf as None
    (JSON has no NaN: a missing value is null)."""
    import numpy as np  # here, not at the top: the command line imports this module at start-up

    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def write_json_atomic(path, obj) -> None:
    """``obj`` as strict JSON (NaN and infinities as null, :func:`jsonable`), written atomically."""
    write_text_atomic(path, json.dumps(jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n")


def canonical_hash(obj, n: int = 16) -> str:
    """Hex SHA-256 (first ``n`` characters) of the canonical JSON form of ``obj``."""
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()[:n]
