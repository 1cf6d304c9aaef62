"""The CMU single-wheel files (github.com/robomechanics/3d-terramechanics), read as a one-wheel dataset.

Checked: the columns the mapping needs, every cell a finite number, and then the rows as any
one-wheel dataset's (:func:`~.one_wheel.checked`: rows, repeated rows, the model's domain, the
columns' units), the messages naming the CMU file's own columns. The CMU static tests are read by :mod:`.static`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..parameters import load_wheel
from .common import cmu_rows, fail, number
from .one_wheel import OneWheelDataset, checked, eq10_slip, merge_duplicates
from .static import load_static_tests

CMU_STATIC_FILE = "plate_and_wheel_sinkage_tests.csv"  # the static tests beside the driving files
CMU_SOURCE = "CMU Robomechanics Lab (Pavlov & Johnson), github.com/robomechanics/3d-terramechanics @ 55a6e92, MIT"
CMU_NEEDS = ("cmd_beta_deg", "cmd_Vry_mm_s", "meas_Vx_mm_s", "meas_Vry_mm_s", "Fx_long_N", "Fy_lat_N",
             "Fz_load_N", "sinkage_mm")
# our column -> the CMU file's (the error messages name the file's)
CMU_NAMES = {"load_N": "Fz_load_N", "Fx_N": "Fx_long_N", "Fy_N": "Fy_lat_N", "Fz_N": "Fz_load_N",
             "sinkage_m": "sinkage_mm", "travel_speed_m_s": "meas_Vx_mm_s", "rim_speed_m_s": "meas_Vry_mm_s",
             "slip_ratio": "meas_Vry_mm_s"}


def read_cmu_single_wheel(path, *, wheel="cmu-k10-smooth", soil="cmu-lab-sand", per_trial=False,
                          static=False, keep_duplicates=False) -> OneWheelDataset:
    """The CMU single-wheel files (shared/data/cmu-3d-terramechanics), mapped to our conventions.
    With ``static`` the smooth wheel pushed straight down (``plate_and_wheel_sinkage_tests.csv``
    beside the file; :func:`load_static_tests`) comes with the rows as data (``static``); with
    ``static=None`` where that file is beside (none, with a notice, if it has no test of the wheel).

    * slip recomputed for eq 10 with the longitudinal speed: s = (rω − V cosβ)/max(rω, V cosβ);
    * Fy: the authors' Fy is positive for β > 0 (opposing the sliding); ours is negative;
    * load = the measured Fz of each row; sinkage mm → m; a measured slip angle up to 1° past 90°
      (the 90° trials scatter to 90.3°) is taken as 90°;
    * uncertainties: between-trial SD (condition means file) or within-trial SD (trials file);
    * then checked as any one-wheel dataset (:func:`~.one_wheel.checked`), repeated rows merged
      unless ``keep_duplicates``.
    """
    path, rows, cut = cmu_rows(path, "single_wheel_slip_angle_trials_smooth.csv" if per_trial
                               else "single_wheel_slip_angle_condition_means_smooth.csv", "CMU data file")
    for k in CMU_NEEDS:
        if k not in rows[0]:
            fail(path, "missing column", col=k)

    def col(k):
        return np.array([number(path, r.get(k), n, k) for n, r in enumerate(rows, start=2)])

    beta_col = "meas_beta_deg" if "meas_beta_deg" in rows[0] else "cmd_beta_deg"
    beta_deg = col(beta_col)
    # the measured slip angle of the 90° trials scatters up to 90.3°: noise about the axle
    # direction, taken as 90° (beyond 1° over, the check below refuses the row)
    beta_deg = np.where((np.abs(beta_deg) > 90.0) & (np.abs(beta_deg) <= 91.0), np.sign(beta_deg) * 90.0, beta_deg)
    V, rw = col("meas_Vx_mm_s") * 1e-3, col("meas_Vry_mm_s") * 1e-3
    slip = eq10_slip(rw, V * np.cos(np.radians(beta_deg)))
    sd, sdk = _standard_deviations(rows, col)
    load = col("Fz_load_N")
    if "Fz_N" in sd:  # the load is the measured Fz: its SD is the load's
        sd["load_N"] = sd["Fz_N"]
    outputs = {"Fx_N": col("Fx_long_N"), "Fy_N": -col("Fy_lat_N"), "Fz_N": load.copy(),
               "sinkage_m": col("sinkage_mm") * 1e-3}
    groups = {"cmd_beta_deg": col("cmd_beta_deg"), "cmd_Vry_mm_s": col("cmd_Vry_mm_s")}
    if "trial" in rows[0]:
        groups["trial"] = col("trial")
    wheel = load_wheel(wheel)
    names = {"slip_angle_deg": beta_col, **CMU_NAMES}
    names.update({f"{k}_sd": (names[k] + sdk) if sdk else "std_" + names[k] for k in sd})
    ds = OneWheelDataset(
        name=path.stem, path=str(path), slip=slip, beta=np.radians(beta_deg), load=load, outputs=outputs, sd=sd,
        wheel=wheel, soil=soil, model=None, source=CMU_SOURCE, speed=V, rim_speed=rw, groups=groups,
        lines=np.arange(len(rows)) + 2, warnings=cut)
    measured = np.column_stack([beta_deg, V, rw, load, *outputs.values(), *sd.values()])
    ds = checked(merge_duplicates(ds, measured, keep=keep_duplicates), names=names)
    beside = path.parent / CMU_STATIC_FILE
    if static or (static is None and beside.is_file()):
        ds = dataclasses.replace(ds, static=load_static_tests(beside, wheel, beside=not static))
    return ds


def _standard_deviations(rows, col):
    """(SDs in SI, the CMU column suffix or None): between-trial SDs (``*_sd_between_trials``, the
    condition means file), within-trial ones (``std_*``, the trials file) or none."""
    sdk = "_sd_between_trials" if "Fx_long_N_sd_between_trials" in rows[0] else None
    if sdk:
        return {"Fx_N": col("Fx_long_N" + sdk), "Fy_N": col("Fy_lat_N" + sdk), "Fz_N": col("Fz_load_N" + sdk),
                "sinkage_m": col("sinkage_mm" + sdk) * 1e-3}, sdk
    if "std_Fx_long_N" in rows[0]:
        return {"Fx_N": col("std_Fx_long_N"), "Fy_N": col("std_Fy_lat_N"), "Fz_N": col("std_Fz_load_N"),
                "sinkage_m": col("std_sinkage_mm") * 1e-3}, sdk
    return {}, sdk
