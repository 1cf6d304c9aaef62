"""What the readers of measured data share: the error that names file, row and column; a CSV
of numbers read and checked cell by cell; a TOML file read; the dataset tables' checks (known
tables and keys, the set names and model preset they give); the CMU files' rows.

Every check here refuses bad data with a message naming the file (and the row and column where
there is one), so that a user can go straight to the cell that is wrong.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import read_utf8
from ..errors import MoonrakerError
from ..terramechanics.options import resolve_options

# the highest mean pressure W / (2 r b) a row may put on the soil: planetary and lab soils carry
# tens of kPa, a car tyre some 200 kPa; above this the load is in the wrong unit or the wheel wrong
MAX_MEAN_PRESSURE = 5e5  # [Pa]


def fail(path, msg, row=None, col=None):
    """Raise the reader's error: ``path[, row N][, column 'c']: msg``."""
    where = str(path)
    if row is not None:
        where += f", row {row}"
    if col is not None:
        where += f", column {col!r}"
    raise MoonrakerError(f"{where}: {msg}")


def number(path, v, row, col) -> float:
    """The cell ``v`` (file line ``row``, column ``col``) as a finite float, or the error naming it."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        fail(path, f"value {v!r} is not a number", row=row, col=col)
    if not math.isfinite(x):
        fail(path, f"value {v!r} is not finite", row=row, col=col)
    return x


def read_text(path, header_line=False) -> str:
    """The text of ``path`` as UTF-8 (a byte-order mark dropped), or the error naming the line (and
    for a CSV, ``header_line``, the column) of the first byte that is not UTF-8."""
    return read_utf8(path, _csv_column_at if header_line else None)


def _csv_column_at(raw: bytes, pos: int):
    """The header's name of the field at byte ``pos`` of a CSV (None on the header or a comment line)."""
    start = raw.rfind(b"\n", 0, pos) + 1
    if start == 0 or raw[start:start + 1] == b"#":
        return None
    head = raw.split(b"\n", 1)[0].decode("utf-8-sig", errors="replace").strip().split(",")
    k = raw[start:pos].count(b",")
    return head[k].strip() if k < len(head) else None


def read_toml(path) -> dict:
    """The TOML file ``path`` (a UTF-8 byte-order mark dropped), or the error naming it."""
    try:
        return tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as e:
        raise MoonrakerError(f"{path}: not valid TOML ({e})") from None


@dataclass
class RunsDataset:
    """What a dataset of rover runs holds whatever its form (a trajectory per run, or a table of
    runs' outcomes): its rover, soil and model, the ``runs`` and what the reader said of them."""
    name: str
    path: str
    rover: str
    soil: str
    model: str | None
    runs: list
    source: str = ""
    warnings: tuple = ()          # what the reader found suspicious, in words (the diagnosis reports it)
    duplicates: tuple = ()        # runs (rows) that repeat an earlier one ({run, repeats, merged})
    known: dict = field(default_factory=dict)  # [known]: name -> (value, sd), the diagnosis's priors


@dataclass(frozen=True)
class CsvTable:
    """A CSV of numbers as :func:`read_csv` reads it: the header, the values (rows × columns), the
    file line of each row, and warnings (a file that may be cut short)."""

    header: list
    data: np.ndarray
    lines: np.ndarray
    warnings: tuple = ()


def read_csv(path) -> CsvTable:
    """The header, values and file line of each data row of a CSV of numbers: comment lines (#…)
    and blank lines are skipped but counted, so messages name the line an editor shows; a UTF-8
    byte-order mark (spreadsheet exports) is dropped. A last line without its line end is
    reported as possibly truncated (:func:`truncation_warnings`), and refused where it lacks a field."""
    path = Path(path)
    try:
        text = read_text(path, header_line=True)
        reader = csv.reader(io.StringIO(text, newline=""))
        rows = [(reader.line_num, r) for r in reader if r and not r[0].startswith("#")]
    except (OSError, csv.Error) as e:
        raise MoonrakerError(f"{path}: cannot read ({e})") from None
    if len(rows) < 2:
        fail(path, "no data rows")
    header = [h.strip() for h in rows[0][1]]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        fail(path, "duplicated column", col=dup)
    cut = not text.endswith(("\n", "\r"))  # the last line has no line end
    data = np.empty((len(rows) - 1, len(header)))
    lines = np.array([n for n, _ in rows[1:]])
    for i, (n, r) in enumerate(rows[1:]):
        end = "; the file ends inside this line: it looks cut short (truncated)" if cut and i == len(rows) - 2 else ""
        if len(r) != len(header):
            fail(path, f"{len(r)} values for {len(header)} columns{end}", row=n)
        try:
            data[i, :] = [number(path, v, n, header[j]) for j, v in enumerate(r)]
        except MoonrakerError as e:
            raise MoonrakerError(f"{e}{end}") from None
    return CsvTable(header, data, lines, tuple(truncation_warnings(path, header, rows[1:], cut)))


def truncation_warnings(path, header, rows, cut) -> list[str]:
    """A file whose last line has no line end may have been cut short (a copy interrupted, a
    logger stopped): said, and more firmly where its last value has fewer decimals than every
    other row's value of that column (a field cut inside its digits)."""
    if not cut:
        return []
    n, last = rows[-1]
    col = header[len(last) - 1]
    decimals = [_decimals(r[len(last) - 1]) for _, r in rows[:-1]]
    here = _decimals(last[-1])
    if len(decimals) >= 3 and None not in decimals and here is not None and here < min(decimals):
        return [f"{path}, row {n}, column {col!r}: {last[-1].strip()} has fewer decimals than every other row's "
                f"({min(decimals)} or more) and the file ends without a line end: it looks cut short inside "
                "this value (truncated); check the file's end"]
    return [f"{path}: the last line (row {n}) has no line end: if the file was cut short, its last row is "
            "incomplete (truncated?)"]


def _decimals(cell):
    """The digits after the decimal point of a number as written (None in exponent notation)."""
    c = cell.strip().lower()
    if "e" in c:
        return None
    return len(c.split(".", 1)[1]) if "." in c else 0


def duplicate_rows(values, rtol=1e-6) -> list[tuple[int, int]]:
    """(row, the earlier row it repeats) of each row of ``values`` (rows × columns) whose every value
    equals an earlier row's to within ``rtol`` of its column's largest magnitude: the same
    measurement twice (a row copied, a file re-exported with other rounding), not a repeated
    trial, whose measured values differ. ``rtol`` 0: exactly equal."""
    v = np.asarray(values, float)
    if v.ndim != 2 or not len(v):
        return []
    scale = np.max(np.abs(v), axis=0)
    key = v + 0.0 if rtol == 0 else np.round(v / (rtol * np.where(scale > 0, scale, 1.0))).astype(np.int64)
    first, out = {}, []
    for i, k in enumerate(map(bytes, key)):
        if k in first:
            out.append((i, first[k]))
        else:
            first[k] = i
    return out


def column(path, header, data, name, required=True):
    """Column ``name`` of :func:`read_csv`'s data; a required one missing is an error that names
    the columns that look like it, an optional one missing is None."""
    if name not in header:
        if required:
            close = [h for h in header if h.lower().replace(" ", "_") == name.lower() or h.lower().startswith(
                name.split("_")[0].lower())]
            hint = f" (found {', '.join(close)})" if close else ""
            fail(path, f"missing column {name!r}{hint}")
        return None
    return data[:, header.index(name)]


def known_keys(path, table, given, known, what="key") -> None:
    """A key (or column) the reader does not know is refused with the nearest known one (a typo
    would otherwise be silently ignored)."""
    for k in given:
        if k not in known:
            close = difflib.get_close_matches(k, sorted(known), n=1, cutoff=0.5)
            hint = f"did you mean {close[0]!r}? " if close else ""
            fail(path, f"{table + ': ' if table else ''}unknown {what} {k!r}; {hint}(known: {', '.join(known)})")


def meta_str(path, meta, table, key, default=None):
    """``meta[table][key]`` as a string (``default`` if absent), with a clear error for a bad type."""
    t = meta.get(table, {})
    if not isinstance(t, dict):
        fail(path, f"{table} must be a table ([{table}] with {key} = ...), not {type(t).__name__} {t!r}")
    v = t.get(key, default)
    if v is not None and not isinstance(v, str):
        fail(path, f"[{table}] {key} must be a string, not {v!r}")
    return v


def named(path, meta, table, key, loader, what):
    """``[table] key``: a set name (or model preset) that ``loader`` must know, required; a name
    it does not know is an error naming this file."""
    v = meta_str(path, meta, table, key)
    if not v:
        fail(path, f"missing [{table}] {key} = NAME ({what})")
    try:
        loader(v)
    except MoonrakerError as e:
        raise MoonrakerError(f"{path} [{table}] {key}: {e}") from None
    return v


def check_tables(path, meta, tables) -> None:
    """Refuse a table or key the reader does not know (a misspelt ``[modle]`` or a ``[soil]
    cohesion = 500`` would otherwise be dropped without a word). ``[source]`` is free text: any keys."""
    known_keys(path, "", meta, tables, what="table")
    for table, keys in (("soil", ("set",)), ("rover", ("set",)), ("model", ("preset",))):
        if isinstance(meta.get(table), dict):
            hint = " (a dataset names its starting set; values belong in a set file)" if table in ("soil", "rover") else ""
            try:
                known_keys(path, f"[{table}]", meta[table], keys)
            except MoonrakerError as e:
                raise MoonrakerError(str(e) + hint) from None


def meta_known(path, meta) -> dict:
    """The optional ``[known]`` table: what the experimenter knows, ``NAME = [value, sd]`` each
    (the diagnosis takes them as priors and checks the names); refused by key where a value is not
    two finite numbers with an SD > 0."""
    raw = meta.get("known", {})
    if not isinstance(raw, dict):
        raise MoonrakerError(f"{path} [known] must be a table of NAME = [value, sd]")
    out = {}
    for k, v in raw.items():
        ok = isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                         and math.isfinite(x) for x in v)
        if not ok or v[1] <= 0:
            raise MoonrakerError(f"{path} [known] {k} = {v!r}: give [value, sd], two numbers with sd > 0 "
                                 "(e.g. mass_kg = [12.2, 0.1])")
        out[str(k)] = (float(v[0]), float(v[1]))
    return out


def model_preset(path, meta):
    """The optional ``[model] preset`` (a preset or option string), checked now."""
    return named(path, meta, "model", "preset", resolve_options,
                 "a preset or option string, e.g. b0,shear=isotropic") if "model" in meta else None


def meta_source(path, meta):
    """The dataset's ``[source]``: free text, or a table with ``text``."""
    src = meta.get("source", "")
    return str(meta_str(path, meta, "source", "text", "")) if isinstance(src, dict) else str(src)


def cmu_rows(path, name, what):
    """(path, rows as dicts, warnings) of a CMU CSV file: ``path`` itself or ``path/name`` for a folder."""
    path = Path(path)
    if path.is_dir():
        path = path / name
    if not path.is_file():
        raise MoonrakerError(f"{what} {path} not found (github.com/robomechanics/3d-terramechanics)")
    text = read_text(path, header_line=True)
    rows = list(csv.DictReader(io.StringIO(text, newline="")))
    if not rows:
        raise MoonrakerError(f"{path}: no rows")
    cut = not text.endswith(("\n", "\r"))
    head = list(rows[0])
    table = [(n, [r.get(k) or "" for k in head]) for n, r in enumerate(rows, start=2)]
    return path, rows, tuple(truncation_warnings(path, head, table, cut))
