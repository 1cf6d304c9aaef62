"""Summary data: a table of rover runs as papers publish them, one line a run, not trajectories.

A folder with ``manifest.toml`` (``[rover] set``, ``[soil] set``, optional ``[model] preset``,
``[source]``, and ``[summary] file = "runs.csv"``, which makes it summary data rather than
traverses) and the CSV, one row per run:

* ``slope_deg``, ``heading_deg`` (the initial heading γ from the traverse axis, nose up-slope > 0),
  ``speed_m_s``, ``duration_s``;
* the measured outcome: ``side_slip_pct`` (the down-slope displacement in % of the distance
  travelled, the thesis's side slip) and/or ``drift_angle_deg`` (the travel direction's angle below
  the traverse axis), each with its uncertainty ``side_slip_pct_sd``, ``drift_angle_deg_sd`` (one
  SD; without it the diagnosis assumes 1 % of the distance and 0.5°, and says so);
* optional ``run`` (a number naming the run in messages).

Checked as the other formats: every cell a finite number, each value within what a run can be
(a side slip beyond the distance travelled, a drift past 90°, a speed beyond the simulator's cap
are refused with the row and column), and the columns' units on the whole column: slopes all within
±1.6 are radians (refused), side slips all within ±1 while some exceed 0.05 look like fractions, not
% (a warning the dataset carries); a run given twice is merged.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..parameters import load_rover, load_soil
from ..units import MAX_SPEED
from .common import (RunsDataset, check_tables, column, duplicate_rows, fail, known_keys, meta_source, meta_str,
                     model_preset, named, read_csv, read_toml)
from .judges import radians, verdict

SUMMARY_TABLES = ("rover", "soil", "model", "source", "summary")
SUMMARY_COLUMNS = ("run", "slope_deg", "heading_deg", "speed_m_s", "duration_s", "side_slip_pct", "side_slip_pct_sd",
                   "drift_angle_deg", "drift_angle_deg_sd")
SUMMARY_OUTCOMES = ("side_slip_pct", "drift_angle_deg")
MAX_DURATION_S = 3600.0         # the longest run a summary row may describe (an hour of simulated time)


@dataclass
class SummaryRun:
    """One run of a summary table: its conditions and its measured outcomes (None: not given),
    SI except the angles in degrees as the file has them; ``side_slip`` is a share of the distance."""

    label: str
    slope_deg: float
    heading_deg: float
    speed: float
    duration: float
    side_slip: float | None = None
    side_slip_sd: float | None = None
    drift_angle_deg: float | None = None
    drift_angle_sd_deg: float | None = None


@dataclass
class SummaryDataset(RunsDataset):
    """A table of runs: each run's conditions and measured outcomes (:class:`SummaryRun`)."""
    assumed_sd: tuple = ()        # the outcomes without a measured SD (the diagnosis assumes one)


def is_summary(path) -> bool:
    """Whether ``path`` (a folder or its manifest) is summary data: a manifest with a ``[summary]`` table."""
    p = Path(path)
    man = p / "manifest.toml" if p.is_dir() else p
    if not man.is_file() or man.suffix != ".toml":
        return False
    return isinstance(read_toml(man).get("summary"), dict)


def load_summary(path, *, keep_duplicates=False) -> SummaryDataset:
    """Read a summary dataset (a folder with ``manifest.toml`` naming the run table, or the
    manifest): the manifest's sets checked, then the table (:func:`summary_runs`)."""
    p = Path(path)
    man = p / "manifest.toml" if p.is_dir() else p
    if not man.is_file():
        fail(p, "manifest.toml not found (summary data: a folder with manifest.toml and the run table)")
    meta = read_toml(man)
    check_tables(man, meta, SUMMARY_TABLES)
    known_keys(man, "[summary]", meta["summary"], ("file",))
    rover = named(man, meta, "rover", "set", load_rover, "the rover set of the runs")
    soil = named(man, meta, "soil", "set", load_soil, "the soil set to start from")
    model = model_preset(man, meta)
    f = meta_str(man, meta, "summary", "file")
    if not f:
        fail(man, 'missing [summary] file = "NAME.csv" (the table of runs)')
    if Path(f).is_absolute() or ".." in Path(f).parts:
        fail(man, f"[summary] file = {f!r}: a path inside the dataset's folder, without '..'")
    runs, warnings, assumed = summary_runs(man.parent / f)
    runs, dups, said = _merge_repeated(man.parent / f, runs, keep_duplicates)
    return SummaryDataset(name=man.parent.name, path=str(man.parent), rover=rover, soil=soil, model=model, runs=runs,
                          source=meta_source(man, meta), warnings=tuple(warnings + said), duplicates=dups,
                          assumed_sd=assumed)


def summary_runs(path) -> tuple[list, list, tuple]:
    """The runs of a summary table, checked (the row and column named), the warnings on its
    columns' units, and the outcomes given without their SD."""
    t = read_csv(path)
    known_keys(path, "", t.header, SUMMARY_COLUMNS, what="column")
    col = {k: column(path, t.header, t.data, k, required=k in ("slope_deg", "heading_deg", "speed_m_s", "duration_s"))
           for k in SUMMARY_COLUMNS}
    given = [k for k in SUMMARY_OUTCOMES if col[k] is not None]
    if not given:
        fail(path, "no measured outcome: give side_slip_pct (side slip in % of the distance) and/or drift_angle_deg")
    for k in SUMMARY_OUTCOMES:
        if col[k] is None and col[f"{k}_sd"] is not None:
            fail(path, f"{k}_sd without {k}", col=f"{k}_sd")
    _check_values(path, t.lines, col)
    warnings = verdict(path, radians("slope_deg", col["slope_deg"], what="slope_deg values", clear_above=0.1))
    ss = col["side_slip_pct"]
    if ss is not None and np.all(np.abs(ss) <= 1.0) and np.any(np.abs(ss) > 0.05):
        warnings.append(f"{path}, column 'side_slip_pct': every side slip is within ±1 %: a share of the distance "
                        f"(0.09 for 9 %) rather than % ? The column is in % (largest {np.max(np.abs(ss)):.3g} %)")
    runs = []
    for i, line in enumerate(t.lines):
        def v(k):
            return None if col[k] is None else float(col[k][i])

        ss_i, ss_sd = v("side_slip_pct"), v("side_slip_pct_sd")
        runs.append(SummaryRun(
            label=f"run {int(col['run'][i])}" if col["run"] is not None else f"row {int(line)}",
            slope_deg=v("slope_deg"), heading_deg=v("heading_deg"), speed=v("speed_m_s"), duration=v("duration_s"),
            side_slip=None if ss_i is None else ss_i / 100.0, side_slip_sd=None if ss_sd is None else ss_sd / 100.0,
            drift_angle_deg=v("drift_angle_deg"), drift_angle_sd_deg=v("drift_angle_deg_sd")))
    assumed = tuple(k for k in given if col[f"{k}_sd"] is None)
    return runs, warnings, assumed


def _check_values(path, lines, col) -> None:
    """Each row's values within what a run can be, the first beyond refused with its row and column."""
    limits = {"slope_deg": (-89.0, 89.0, "a slope in degrees within ±89"),
              "heading_deg": (-180.0, 180.0, "a heading in degrees within ±180"),
              "speed_m_s": (1e-4, MAX_SPEED, f"a travel speed above 0 and at most {MAX_SPEED:g} m/s (3 cm/s is 0.03)"),
              "duration_s": (1.0, MAX_DURATION_S, f"a run of 1 to {MAX_DURATION_S:g} s"),
              "side_slip_pct": (-100.0, 100.0, "within ±100 % (a side slip cannot exceed the distance travelled)"),
              "side_slip_pct_sd": (1e-9, 100.0, "an SD above 0 and at most 100 %"),
              "drift_angle_deg": (-90.0, 90.0, "a drift angle within ±90°"),
              "drift_angle_deg_sd": (1e-9, 90.0, "an SD above 0 and at most 90°")}
    for k, (lo, hi, allowed) in limits.items():
        a = col[k]
        if a is None:
            continue
        bad = np.flatnonzero((a < lo) | (a > hi))
        if bad.size:
            fail(path, f"value {a[bad[0]]:g} is outside what is allowed: {allowed}", row=int(lines[bad[0]]), col=k)


def _merge_repeated(path, runs, keep) -> tuple:
    """(runs, their duplicates, warnings): a row whose conditions and outcomes repeat an earlier
    row's merged into it (it would count twice), or with ``keep`` kept and said."""
    def values(r):  # a column not given is not given in any row: 0 in each
        return [0.0 if x is None else x for x in (r.slope_deg, r.heading_deg, r.speed, r.duration, r.side_slip,
                                                     r.side_slip_sd, r.drift_angle_deg, r.drift_angle_sd_deg)]

    dups = duplicate_rows(np.array([values(r) for r in runs]))
    if not dups:
        return runs, (), []
    record = tuple({"run": runs[i].label, "repeats": runs[j].label, "merged": not keep} for i, j in dups)
    shown = ", ".join(f"{d['run']} = {d['repeats']}" for d in record)
    if keep:
        return runs, record, [f"{path}: {len(dups)} rows repeat earlier rows ({shown}); kept (keep_duplicates): each "
                              "counts as an independent run"]
    drop = {i for i, _ in dups}
    return [r for i, r in enumerate(runs) if i not in drop], record, [
        f"{path}: {len(dups)} rows repeat earlier rows and were merged into them ({shown}): a run given twice "
        "would count as two (--keep-duplicates keeps them)"]
