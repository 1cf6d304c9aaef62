"""Traverse datasets: a folder with ``manifest.toml`` and one CSV per run; and wheel-rate CSVs.

Checked: the manifest's tables and keys (``[rover] set``, ``[soil] set`` known, ``[model]
preset``), each ``[[run]]``'s keys and ranges (speeds and wheel rates under the one speed cap of
:mod:`moonraker_mj.units`, the unit named: cm/s, deg/s, rpm) and its file inside the folder and not
shared; the slopes of all runs together (radians); each run file's columns, its times (from 0,
increasing, no longer than a simulation may run), its positions (no jumps, no travel far beyond
the manifest's speed: mm or cm), its yaw and the manifest's heading in degrees, and its measured
wheel rates (all four or none, under the speed cap, turning fast enough for the rover's travel
with the wheels of the rover set, not 9.5 or 57 × faster). Samples logged twice and runs given
twice are merged (a warning), a file that may be cut short is said.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MoonrakerError, check_range, notice
from ..parameters import load_rover, load_soil
from ..sim import MAX_DURATION_S, rover_slip_radius
from ..terramechanics.kinematics import V_EPS
from ..units import MAX_SPEED, check_speed, check_wheel_rate, rate_beyond_cap
from .common import (RunsDataset, check_tables, column, duplicate_rows, fail, known_keys, meta_known, meta_source,
                     model_preset, named, read_csv, read_toml)
from .judges import radians, rim_against_travel, verdict

TRAVERSE_TABLES = ("rover", "soil", "model", "source", "run", "known")
RUN_KEYS = ("file", "slope_deg", "heading_deg", "speed_m_s", "wheel_rate_rad_s")
OMEGA_COLUMNS = tuple(f"omega_{i}_rad_s" for i in range(1, 5))  # the thesis's wheel numbering
RUN_COLUMNS = ("time_s", "x_m", "y_m", "yaw_deg", *OMEGA_COLUMNS)


@dataclass
class TraverseRun:
    file: str
    slope_deg: float
    heading_deg: float
    speed: float | None
    wheel_rate: float | None
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray               # [rad]
    omega: np.ndarray | None = None  # measured wheel rates (n, 4) [rad/s], wheels 1..4, where given


@dataclass
class TraverseDataset(RunsDataset):
    """Traverses: a trajectory per run (:class:`TraverseRun`)."""


def load_traverse(path, *, keep_duplicates=False) -> TraverseDataset:
    """Read a traverse dataset folder (``manifest.toml`` + run CSVs); a run whose samples repeat an
    earlier run's is merged into it unless ``keep_duplicates``."""
    path = Path(path)
    man = path / "manifest.toml" if path.is_dir() else path
    if not man.is_file():
        raise MoonrakerError(f"traverse dataset {path}: manifest.toml not found")
    meta = read_toml(man)
    check_tables(man, meta, TRAVERSE_TABLES)
    rover = named(man, meta, "rover", "set", load_rover, "the rover set of the runs")
    rim_radius = rover_slip_radius(rover)
    soil = named(man, meta, "soil", "set", load_soil, "the soil set to start from")
    model = model_preset(man, meta)
    runs_meta = meta.get("run")
    if not isinstance(runs_meta, list) or not runs_meta:
        fail(man, "needs one [[run]] table per run (file, slope_deg, speed_m_s or wheel_rate_rad_s, heading_deg)")
    files = set()
    entries = [_run_entry(man, k, rm, files, rim_radius) for k, rm in enumerate(runs_meta, start=1)]
    verdict(man, radians(None, [e[0] for e in entries], what="[[run]] slope_deg values", clear_above=0.1))
    runs, warnings = [], []
    for slope, heading, speed, rate, f in entries:
        run, said = _read_run(f, slope, heading, speed, rate, rim_radius)
        runs.append(run)
        warnings += said
    runs, dups, said = _merge_duplicate_runs(man, runs, keep_duplicates)
    return TraverseDataset(name=path.name if path.is_dir() else path.parent.name, path=str(path),
                           rover=rover, soil=soil, model=model, runs=runs,
                           source=meta_source(man, meta), warnings=tuple(warnings + said), duplicates=dups,
                           known=meta_known(man, meta))


def _merge_duplicate_runs(man, runs, keep) -> tuple:
    """(runs, their duplicates, warnings): a run whose conditions and every sample repeat an earlier
    run's (the same file copied under another name) merged into it, or with ``keep`` kept and said."""
    dups, copied = [], []
    for i, r in enumerate(runs):
        for j, q in enumerate(runs[:i]):
            if _same_samples(_samples(q), _samples(r)):
                same = (r.slope_deg, r.heading_deg, r.speed, r.wheel_rate) == (q.slope_deg, q.heading_deg, q.speed,
                                                                                q.wheel_rate)
                (dups if same else copied).append((i, j))
                break
    said = [f"{man}: runs {Path(runs[j].file).name} and {Path(runs[i].file).name} have the same samples though the "
            "manifest gives them other conditions: one file copied for another run?" for i, j in copied]
    if not dups:
        return runs, (), said
    record = tuple({"run": Path(runs[i].file).name, "repeats": Path(runs[j].file).name, "merged": not keep}
                   for i, j in dups)
    shown = ", ".join(f"{d['run']} = {d['repeats']}" for d in record)
    if keep:
        return runs, record, said + [f"{man}: {len(dups)} runs repeat earlier runs sample for sample ({shown}); kept "
                                     "(keep_duplicates): each counts as an independent run, so the error bars are too "
                                     "small"]
    drop = {i for i, _ in dups}
    return [r for i, r in enumerate(runs) if i not in drop], record, said + [
        f"{man}: {len(dups)} runs repeat earlier runs sample for sample and were merged into them ({shown}): a run "
        "given twice would count as two and shrink the error bars (--keep-duplicates keeps them)"]


def _same_samples(a, b, rtol=1e-6) -> bool:
    """Whether two runs' samples are one recording: the same shape, every value equal to within
    ``rtol`` of its column's largest magnitude (a copy, a re-export with other rounding)."""
    if a.shape != b.shape:
        return False
    scale = np.maximum(np.max(np.abs(a), axis=0), np.max(np.abs(b), axis=0))
    return bool(np.all(np.abs(a - b) <= rtol * scale))


def _samples(run) -> np.ndarray:
    """A run's samples as rows (t, x, y, yaw and the wheel rates where logged)."""
    cols = [run.t, run.x, run.y, run.yaw] + ([] if run.omega is None else list(run.omega.T))
    return np.column_stack(cols)


def _run_entry(man, k, rm, files, rim_radius):
    """The manifest's ``[[run]]`` #k checked: (slope, heading [deg], speed [m/s] or None, wheel
    rate [rad/s] or None, its file inside the dataset folder, not one an earlier run has: ``files``).
    A speed or wheel rate beyond the caps (:mod:`moonraker_mj.units`) names the unit it looks like."""
    where = f"{man} [[run]] #{k}"
    if not isinstance(rm, dict):
        raise MoonrakerError(f"{where}: must be a table")
    known_keys(man, f"[[run]] #{k}", rm, RUN_KEYS)
    for key in ("file", "slope_deg", "heading_deg"):
        if key not in rm:
            raise MoonrakerError(f"{where}: missing {key}")
    if not isinstance(rm["file"], str) or not rm["file"]:
        raise MoonrakerError(f"{where}: file = {rm['file']!r} must be a file name (a string)")
    if ("speed_m_s" in rm) == ("wheel_rate_rad_s" in rm):
        raise MoonrakerError(f"{where}: give exactly one of speed_m_s or wheel_rate_rad_s")
    slope = check_range("slope_deg", rm["slope_deg"], -90.0, 90.0, unit="deg", where=where,
                        lo_open=True, hi_open=True)
    heading = check_range("heading_deg", rm["heading_deg"], -180.0, 180.0, unit="deg", where=where)
    # below 3 v_ε the simulator blends the wheel forces to rest (kinematics.standstill_factor)
    speed = check_speed("speed_m_s", rm["speed_m_s"], 3.0 * V_EPS, where=where, lo_open=False) \
        if "speed_m_s" in rm else None
    rate = check_wheel_rate("wheel_rate_rad_s", rm["wheel_rate_rad_s"], rim_radius, where=where) \
        if "wheel_rate_rad_s" in rm else None
    rel = Path(rm["file"])
    if rel.is_absolute() or ".." in rel.parts:
        raise MoonrakerError(f"{where}: file = {rm['file']!r} must be a path inside the dataset folder "
                             f"{man.parent} (relative, no '..'), so that the folder is the whole dataset")
    f = man.parent / rel
    if f.resolve() in files:
        raise MoonrakerError(f"{where}: file {rm['file']!r} is already the file of an earlier run")
    files.add(f.resolve())
    if not f.is_file():
        raise MoonrakerError(f"{where}: file {rm['file']!r} not found in {man.parent}")
    return slope, heading, speed, rate, f


def _read_run(f, slope, heading, speed, rate, rim_radius) -> tuple:
    """(the run, warnings): a run file read and checked against its manifest entry and the rover
    set's slip radius; a sample logged twice (every value repeated) merged and said."""
    table = read_csv(f)
    header = table.header
    if len(table.data) < 2:
        fail(f, f"needs at least two samples, has {len(table.data)}")
    for c in ("time_s", "x_m", "y_m", "yaw_deg"):  # a misnamed column is named before an unknown one
        column(f, header, table.data, c)
    known_keys(f, "", header, RUN_COLUMNS, what="column")
    data, lines, said = _merge_repeated_samples(f, table)
    t, x, y, yaw = (column(f, header, data, c) for c in ("time_s", "x_m", "y_m", "yaw_deg"))
    _check_times(f, t, lines)
    for c, v in (("x_m", x), ("y_m", y)):
        if np.max(np.abs(np.diff(v))) > 5.0:
            fail(f, "jumps of more than 5 m between samples: units clearly off (mm?)",
                 row=int(lines[np.argmax(np.abs(np.diff(v)) > 5.0) + 1]), col=c)
    if speed is not None and t[-1] > t[0]:
        moved = _path_length(t, x, y)
        if moved > 10.0 * speed * (t[-1] - t[0]) + 0.05:
            fail(f, f"the positions travel {moved:.3g} m in {t[-1] - t[0]:g} s, over 10 times what "
                 f"speed_m_s = {speed:g} of the manifest allows: units clearly off (cm, mm? or the time in "
                 "minutes?)", col="x_m")
    _check_heading_units(f, heading, yaw, lines)
    omega, rate_said = _wheel_rates(f, header, data, lines, t, x, y, rim_radius)
    _check_rate_signs(f, omega, yaw)
    run = TraverseRun(file=str(f), slope_deg=slope, heading_deg=heading, speed=speed, wheel_rate=rate,
                      t=t, x=x, y=y, yaw=np.radians(yaw), omega=omega)
    return run, [*table.warnings, *said, *rate_said]


def _merge_repeated_samples(f, table) -> tuple:
    """(values, file lines, warnings) of a run file with each sample that repeats another exactly
    (every value: a logger writing a row twice) merged into it; a time given twice with other
    values is left for the time check to refuse."""
    dups = duplicate_rows(table.data, rtol=0.0)
    if not dups:
        return table.data, table.lines, []
    keep = np.ones(len(table.data), bool)
    keep[[i for i, _ in dups]] = False
    shown = ", ".join(f"row {table.lines[i]} = row {table.lines[j]}" for i, j in dups[:5]) + (", …" if len(dups) > 5 else "")
    return table.data[keep], table.lines[keep], [f"{f}: {len(dups)} samples repeat another sample exactly and were "
                                                 f"merged into it ({shown})"]


def _check_heading_units(f, heading, yaw, lines) -> None:
    """The manifest's heading and the run's first yaw are the same angle: one in radians and the
    other in degrees shows as a factor 57.3 between them (at a heading of at least 5°)."""
    if abs(heading) >= 5.0 and abs(yaw[0] - heading) > 3.0 and abs(yaw[0] - math.radians(heading)) < 0.5:
        fail(f, f"yaw starts at {yaw[0]:g} for heading_deg = {heading:g}: it looks like radians; the column "
             "is in degrees", row=int(lines[0]), col="yaw_deg")
    if abs(yaw[0]) >= 5.0 and abs(yaw[0] - heading) > 3.0 and abs(math.degrees(heading) - yaw[0]) < 3.0:
        fail(f, f"yaw starts at {yaw[0]:g} deg for heading_deg = {heading:g} of the manifest: the heading looks like "
             f"radians ({heading:g} rad = {math.degrees(heading):.4g} deg); the manifest's heading is in degrees",
             row=int(lines[0]), col="yaw_deg")


def _path_length(t, x, y, step_s=1.0) -> float:
    """Distance travelled along the positions sampled at least ``step_s`` apart: the sum over every
    sample would add the position noise at each one (3 mm at 100 Hz is 0.4 m/s of apparent speed)."""
    keep = [0]
    for i in range(1, len(t)):
        if t[i] - t[keep[-1]] >= step_s:
            keep.append(i)
    if keep[-1] != len(t) - 1:
        keep.append(len(t) - 1)
    k = np.asarray(keep)
    return float(np.sum(np.hypot(np.diff(x[k]), np.diff(y[k]))))


def _omega_columns(f, header, data, lines, radius=None):
    """The measured wheel rates ``omega_1_rad_s .. omega_4_rad_s`` (all four or none) as (n, 4),
    None without; a rate whose rim speed (wheels of slip radius ``radius``; without one, the
    rover's radius a run is given later) beats the speed cap is refused with the unit it looks
    like (:func:`~moonraker_mj.units.rate_beyond_cap`: deg/s, rpm)."""
    given = [c for c in OMEGA_COLUMNS if c in header]
    if not given:
        return None
    if len(given) != len(OMEGA_COLUMNS):
        fail(f, f"has {', '.join(given)} but not {', '.join(c for c in OMEGA_COLUMNS if c not in given)}: "
             "give the rates of all four wheels (1 front left, 2 rear left, 3 rear right, 4 front right) or none")
    om = np.stack([data[:, header.index(c)] for c in OMEGA_COLUMNS], axis=1)
    big = np.abs(om) * radius > MAX_SPEED if radius else np.zeros(om.shape, bool)
    if np.any(big):
        i, j = np.unravel_index(int(np.argmax(big)), big.shape)
        fail(f, f"wheel rate {om[i, j]:g} rad/s {rate_beyond_cap(om[i, j], radius)}", row=int(lines[i]),
             col=OMEGA_COLUMNS[j])
    return om


def _check_rate_signs(f, omega, yaw_deg) -> None:
    """Logged rates of the left (1, 2) and right (3, 4) wheels of opposite signs through a run in
    which the rover keeps its heading: a side's encoder mounted mirrored (the format's rates are
    > 0 rolling forward on both sides); a spot turn would turn the rover."""
    if omega is None:
        return
    left, right = omega[:, :2].mean(axis=1), omega[:, 2:].mean(axis=1)
    opposite = float(np.mean(left * right < 0))
    turned = float(np.max(yaw_deg) - np.min(yaw_deg))
    if opposite > 0.8 and turned < 10.0:
        side = "right (3, 4)" if np.median(right) < 0 else "left (1, 2)"
        fail(f, f"the left and right wheels turn with opposite signs in {100 * opposite:.0f} % of the samples while "
             f"the rover keeps its heading (yaw within {turned:.2g} deg): the rates are > 0 rolling forward on both "
             f"sides; flip the signs of the {side} wheels", col=OMEGA_COLUMNS[2] if side.startswith("right") else
             OMEGA_COLUMNS[0])


def _check_times(f, t, lines):
    """Sample times from t ≥ 0, strictly increasing, no longer than a simulation may run."""
    d = np.diff(t)
    if np.any(d == 0):
        fail(f, "duplicated time", row=int(lines[np.argmax(d == 0) + 1]), col="time_s")
    if np.any(d < 0):
        fail(f, "time not increasing", row=int(lines[np.argmax(d < 0) + 1]), col="time_s")
    if t[0] < 0:
        fail(f, f"time starts at {t[0]:g} s: the run starts at t = 0", row=int(lines[0]), col="time_s")
    if t[-1] > MAX_DURATION_S:
        fail(f, f"run of {t[-1]:g} s, longer than the {MAX_DURATION_S:g} s a simulation may run: milliseconds?",
             row=int(lines[-1]), col="time_s")


def _wheel_rates(f, header, data, lines, t, x, y, r_e) -> tuple:
    """(a traverse run's measured wheel rates (:func:`_omega_columns`), warnings), checked against
    the wheel geometry: a rover cannot travel much faster than its rims carry it (eq 10: that would
    be a skid beyond −0.67 over a whole run), so ground speed over 3 × the mean rim speed ω·r of the
    rover set's wheels means that set's wheels are not the ones measured (or ω is not in rad/s);
    rims turning about 9.5 × or 57 × faster than the rover travels look like rpm or deg/s (a warning)."""
    om = _omega_columns(f, header, data, lines, r_e)
    if om is None:
        return None, []
    T = float(t[-1] - t[0])
    ground = _path_length(t, x, y) / T
    rim = float(np.mean(np.abs(om))) * r_e
    if ground > 3.0 * rim + 0.005:
        fail(f, f"the rover travels {ground:.3g} m/s but wheels of radius {r_e:g} m (the [rover] set's) turning "
             f"at a mean {np.mean(np.abs(om)):.3g} rad/s carry it only {rim:.3g} m/s: the set's wheels do not "
             "match the measured ones (or the rates are not in rad/s)", col=OMEGA_COLUMNS[0])
    return om, verdict(f, rim_against_travel(OMEGA_COLUMNS[0], rim, ground))


def read_wheel_rates(path, radius=None) -> tuple:
    """A wheel-rate profile for :class:`~moonraker_mj.sim.RunConfig` (``wheel_rate_profile``) from a
    CSV with ``time_s`` and ``omega_1_rad_s .. omega_4_rad_s`` (a traverse run file will do):
    rows (t, ω1, ω2, ω3, ω4). With the wheels' slip ``radius`` [m] a rate beyond the speed cap is
    refused here, naming its row (else the run configuration refuses it). A file that may be cut
    short is said as a notice."""
    f = Path(path)
    if not f.is_file():
        raise MoonrakerError(f"{f}: does not exist" if not f.exists() else f"{f}: is not a file")
    table = read_csv(f)
    header = table.header
    column(f, header, table.data, "time_s")
    known_keys(f, "", header, RUN_COLUMNS, what="column")
    data, lines, said = _merge_repeated_samples(f, table)
    t = column(f, header, data, "time_s")
    _check_times(f, t, lines)
    om = _omega_columns(f, header, data, lines, radius)
    if om is None:
        fail(f, f"missing columns {', '.join(OMEGA_COLUMNS)} (the measured wheel rates)")
    for w in (*table.warnings, *said):  # a profile carries no warnings of its own
        notice(w)
    return rate_profile(t, om)


def rate_profile(t, omega) -> tuple:
    """Rows (t, ω1, ω2, ω3, ω4) of ``RunConfig.wheel_rate_profile`` from times and rates (n, 4)."""
    return tuple(map(tuple, np.column_stack([t, omega]).tolist()))
