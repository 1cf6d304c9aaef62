"""Static tests read: plates and wheels pushed straight down, from the CMU file of such tests or
a dataset's own CSV (``test, load_N, sinkage_m[, time_s]``).

Checked: the CMU file's columns, numbers and indenter names, each test in time order; a
dataset's tests against its wheel (a sinkage within [−r/2, 2r], a load below the mean-pressure
ceiling :data:`~.common.MAX_MEAN_PRESSURE`), at least 3 rows a test and a load that rises
above 0 N. :mod:`moonraker_mj.static_tests` fits and compares them.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MoonrakerError, notice
from .common import MAX_MEAN_PRESSURE, cmu_rows, column, fail, known_keys, number, read_csv, read_text

STATIC_COLUMNS = ("test", "load_N", "sinkage_m", "time_s")


@dataclass(frozen=True)
class StaticTest:
    """One static pressure–sinkage test: a plate (its radius) or a wheel pushed straight down."""

    name: str                     # sandbox/test
    indenter: str                 # e.g. plate_d60, wheel_smooth
    plate_radius: float | None    # [m] for a circular plate, None for a wheel
    sinkage: np.ndarray           # [m], in time order
    load: np.ndarray              # [N]


def read_cmu_static_tests(path) -> list[StaticTest]:
    """The CMU static tests (``plate_and_wheel_sinkage_tests.csv`` in
    shared/data/cmu-3d-terramechanics, or its folder): circular plates of 60, 80 and 100 mm
    diameter and the smooth and grousered wheels pushed down, in two sandboxes; sinkage mm → m,
    Fz [N] (zero-corrected) as the load, each test in time order (refused otherwise). For
    :mod:`moonraker_mj.static_tests`."""
    path, rows, cut = cmu_rows(path, "plate_and_wheel_sinkage_tests.csv", "CMU static test file")
    for w in cut:  # a file cut short: the tests carry no warnings of their own, so it is said now
        notice(w)

    need = ("sandbox", "test_file", "indenter", "time_s", "sinkage_mm", "Fz_N")
    for k in need:
        if k not in rows[0]:
            close = difflib.get_close_matches(k, [c for c in rows[0] if c not in need], n=1, cutoff=0.5)
            fail(path, "missing column" + (f" (did you mean {close[0]!r}?)" if close else ""), col=k)
    tests = {}
    for n, r in enumerate(rows, start=2):
        vals = {k: number(path, r.get(k), n, k) for k in ("time_s", "sinkage_mm", "Fz_N")}
        ind = r["indenter"]
        radius = _indenter_radius(path, ind, n)
        key = (r["sandbox"], r["test_file"], ind)
        t = tests.setdefault(key, (radius, [], [], []))
        if t[1] and vals["time_s"] <= t[1][-1]:
            fail(path, f"time {vals['time_s']:g} s does not follow the test's previous {t[1][-1]:g} s", row=n,
                 col="time_s")
        t[1].append(vals["time_s"])
        t[2].append(vals["sinkage_mm"] * 1e-3)
        t[3].append(vals["Fz_N"])
    return [StaticTest(f"{box}/{test}", ind, radius, np.array(z), np.array(F))
            for (box, test, ind), (radius, _, z, F) in tests.items()]


def _indenter_radius(path, ind, n):
    """A CMU indenter's plate radius [m] (``plate_d<diameter in mm>``), None for a wheel (``wheel_*``)."""
    if ind.startswith("plate_d"):
        try:
            diameter = float(ind[len("plate_d"):])
        except ValueError:
            diameter = math.nan
        if not (math.isfinite(diameter) and 1.0 <= diameter <= 2000.0):
            fail(path, f"indenter {ind!r}: a plate is named plate_d<diameter in mm>, 1–2000 mm", row=n,
                 col="indenter")
        return 0.5e-3 * diameter
    if ind.startswith("wheel"):
        return None
    fail(path, f"unknown indenter {ind!r} (plate_d<mm> or wheel_*)", row=n, col="indenter")


def load_static_tests(path, wheel, *, beside=False) -> tuple:
    """Static tests of a one-wheel dataset's wheel pushed straight down (its ``[static] file``, or
    ``moonraker diagnose --static-tests``), as :class:`StaticTest` s: a CSV with the columns
    ``test`` (a number per test), ``load_N``, ``sinkage_m`` and optionally ``time_s``, each test's
    rows in loading order (in time order where given); or the CMU file
    ``plate_and_wheel_sinkage_tests.csv``, whose wheel tests of the wheel's kind (smooth or
    grousered) are taken. ``wheel`` is the dataset's wheel set: a sinkage must lie within
    [−r/2, 2r], a load below the mean-pressure ceiling of the driving rows. ``beside``: the CMU
    file found beside the data, not asked for: without a test of the wheel's kind it gives none,
    with a notice, where a file asked for is refused."""
    path = Path(path)
    if not path.is_file():
        raise MoonrakerError(f"static tests {path}: not found")
    r, b = wheel.values.r, wheel.values.b
    top = MAX_MEAN_PRESSURE * 2 * r * b
    deep = (f"outside [{-0.5 * r:g}, {2 * r:g}] m, the wheel's diameter (radius {r:g} m of [wheel]): millimetres "
            "instead of metres, or the wrong wheel?")
    heavy = (f"over {top:.4g} N, a mean pressure above {MAX_MEAN_PRESSURE / 1e3:g} kPa on the {2 * r:g} × {b:g} m "
             "wheel: the wrong unit or the wrong wheel")
    first = read_text(path, header_line=True).split("\n", 1)[0]
    if "indenter" in first.split(","):  # the CMU file: plates and both wheels
        tests = _cmu_wheel_tests(path, wheel, r, top, deep, heavy, beside)
    else:
        tests = _own_static_tests(path, r, top, deep, heavy)
    for t in tests:
        where = f"{path}, test {t.name.split('/', 1)[1]}"
        if t.sinkage.size < 3:
            raise MoonrakerError(f"{where}: {t.sinkage.size} rows; a loading curve needs at least 3")
        if np.max(t.load) <= 0:
            raise MoonrakerError(f"{where}: the load never rises above 0 N")
    return tests


def _cmu_wheel_tests(path, wheel, r, top, deep, heavy, beside=False) -> tuple:
    """The CMU file's tests of the dataset's wheel kind, each within the sinkage and load bounds
    (none, with a notice, in a file ``beside`` the data that has no test of that kind)."""
    kind = "wheel_grouser" if wheel.values.grouser_count > 0 else "wheel_smooth"
    tests = tuple(t for t in read_cmu_static_tests(path) if t.plate_radius is None and t.indenter == kind)
    if not tests and beside:
        notice(f"{path}: no {kind} test (the wheel of the dataset) among the static tests beside the data; "
               "the rows are fitted without static tests")
    elif not tests:
        raise MoonrakerError(f"{path}: no {kind} test (the wheel of the dataset) among the static tests")
    for t in tests:
        if np.any((t.sinkage < -0.5 * r) | (t.sinkage > 2 * r)):
            raise MoonrakerError(f"{path}, test {t.name}: a sinkage {deep}")
        if np.max(np.abs(t.load)) > top:
            raise MoonrakerError(f"{path}, test {t.name}: a load {heavy}")
    return tests


def _own_static_tests(path, r, top, deep, heavy) -> tuple:
    """The tests of a ``test, load_N, sinkage_m[, time_s]`` CSV, in the order of the file; a row
    outside the bounds, or a time that does not follow its test's previous one, names its cell."""
    table = read_csv(path)
    header, data, lines = table.header, table.data, table.lines
    for w in table.warnings:  # a file cut short: the tests carry no warnings of their own, so it is said now
        notice(w)
    known_keys(path, "", header, STATIC_COLUMNS, what="column")
    ids, F, z = (column(path, header, data, k) for k in ("test", "load_N", "sinkage_m"))
    t = column(path, header, data, "time_s", required=False)
    for bad, col, msg in (((z < -0.5 * r) | (z > 2 * r), "sinkage_m", f"sinkage {deep}"),
                          (np.abs(F) > top, "load_N", f"load {heavy}")):
        if np.any(bad):
            i = int(np.argmax(bad))
            fail(path, f"{data[i, header.index(col)]:g}: {msg}", row=int(lines[i]), col=col)
    tests = []
    for k in dict.fromkeys(ids):  # in the order of the file
        m = np.flatnonzero(ids == k)
        if t is not None and np.any(np.diff(t[m]) <= 0):
            j = int(np.flatnonzero(np.diff(t[m]) <= 0)[0])
            i, prev = m[j + 1], m[j]
            fail(path, f"time {t[i]:g} s does not follow the test's previous {t[prev]:g} s", row=int(lines[i]),
                 col="time_s")
        tests.append(StaticTest(f"{path.stem}/{k:g}", "wheel", None, z[m], F[m]))
    return tuple(tests)
