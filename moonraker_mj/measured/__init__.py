"""Measured data in: one-wheel and traverse datasets, and the CMU single-wheel files.

**One-wheel dataset**: ``NAME.csv`` + ``NAME.toml``. CSV, SI, one row per steady condition:
``slip_ratio`` (eq 10; or ``travel_speed_m_s`` and ``rim_speed_m_s``), ``slip_angle_deg``,
``load_N``, ``Fx_N``, ``Fy_N`` (soil on wheel, wheel frame, Fy < 0 for β > 0); optional
``sinkage_m``, ``Fz_N``, ``Mx_Nm``, ``My_Nm``, ``Mz_Nm`` and ``<column>_sd`` (``load_N_sd`` too: the
measured load's SD, which lets the diagnosis test the rig's load law, cause ``rig_load``). TOML: ``[wheel]``
radius_m, width_m, grouser_count, grouser_height_m; ``[soil]`` set; optional ``[model]`` preset;
``[source]`` free text.

**Traverse dataset**: a folder with ``manifest.toml`` and one CSV per run (``time_s, x_m, y_m,
yaw_deg`` in the horizon frame; other columns are ignored). The manifest has ``[rover]`` and
``[soil]`` set names and ``[[run]]`` tables with ``file, slope_deg, speed_m_s`` (or
``wheel_rate_rad_s``), ``heading_deg``.

**Summary dataset**: a folder with ``manifest.toml`` (``[rover]``, ``[soil]``, ``[summary] file``) and
a table of runs (``slope_deg, heading_deg, speed_m_s, duration_s`` and the measured
``side_slip_pct`` and/or ``drift_angle_deg`` with their ``_sd``), as papers publish them.

Bad data is rejected with a message naming the file, row and column; units are judged on whole
columns and on physics (:mod:`.judges`): refused where the pattern is clear, the likely unit named,
a warning the dataset carries (``warnings``) where only suspicious. Rows given twice are merged
(``duplicates``), rows beyond what the model solves left out and listed (``excluded``).

One reader a format: :mod:`.one_wheel`, :mod:`.traverse` (and wheel-rate CSVs), :mod:`.summary`, :mod:`.cmu`
(the CMU single-wheel files), :mod:`.static` (static tests, ours and the CMU file); what they
share (CSV, TOML, the tables' checks) is :mod:`.common`. :func:`load_dataset` picks the reader;
:mod:`.select` chooses rows by their conditions (``moonraker diagnose --select``).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import MoonrakerError
from .cmu import read_cmu_single_wheel
from .common import MAX_MEAN_PRESSURE
from .one_wheel import ONE_WHEEL_OUTPUTS, ONE_WHEEL_TABLES, OneWheelDataset, eq10_slip, load_one_wheel
from .select import row_quantities, select_rows
from .static import STATIC_COLUMNS, StaticTest, load_static_tests, read_cmu_static_tests
from .summary import SUMMARY_COLUMNS, SummaryDataset, SummaryRun, is_summary, load_summary
from .traverse import (OMEGA_COLUMNS, RUN_COLUMNS, RUN_KEYS, TRAVERSE_TABLES, TraverseDataset, TraverseRun,
                       load_traverse, rate_profile, read_wheel_rates)

__all__ = ["OneWheelDataset", "TraverseRun", "TraverseDataset", "StaticTest", "load_dataset", "load_one_wheel",
           "load_traverse", "load_summary", "SummaryDataset", "SummaryRun", "SUMMARY_COLUMNS",
           "read_cmu_single_wheel", "read_cmu_static_tests", "load_static_tests",
           "read_wheel_rates", "rate_profile", "eq10_slip", "select_rows", "row_quantities", "ONE_WHEEL_OUTPUTS",
           "ONE_WHEEL_TABLES", "TRAVERSE_TABLES", "RUN_KEYS", "RUN_COLUMNS", "OMEGA_COLUMNS", "STATIC_COLUMNS",
           "MAX_MEAN_PRESSURE"]


def load_dataset(path, *, keep_duplicates=False):
    """A one-wheel dataset (NAME.csv/.toml), a traverse or summary folder, or the CMU data folder/file;
    rows (or runs) that repeat an earlier one are merged unless ``keep_duplicates``. A dataset's static
    tests (the wheel pushed straight down) come with it: a one-wheel manifest's ``[static]`` file, the
    CMU folder's ``plate_and_wheel_sinkage_tests.csv``."""
    p = Path(path)
    kw = {"keep_duplicates": keep_duplicates}
    if is_summary(p):  # a manifest with a [summary] table: a table of runs, not trajectories
        return load_summary(p, **kw)
    if p.is_dir() and (p / "manifest.toml").is_file():
        return load_traverse(p, **kw)
    if p.is_dir() and (p / "single_wheel_slip_angle_condition_means_smooth.csv").is_file():
        return read_cmu_single_wheel(p, static=None, **kw)
    if p.name.startswith("single_wheel_slip_angle") and p.suffix == ".csv":
        return read_cmu_single_wheel(p, static=None, **kw)
    if p.suffix in (".csv", ".toml", "") and (p.with_suffix(".toml").is_file() or p.with_suffix(".csv").is_file()):
        return load_one_wheel(p, **kw)
    if not p.exists() and not p.with_suffix(".csv").exists():
        raise MoonrakerError(f"{path}: does not exist")
    raise MoonrakerError(f"{path}: not a one-wheel dataset (NAME.csv + NAME.toml), a traverse or summary folder "
                         "(manifest.toml) or the CMU data")
