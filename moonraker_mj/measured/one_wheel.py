"""One-wheel datasets: ``NAME.csv`` + ``NAME.toml``, one row per steady condition of a wheel on a rig.

Checked (:func:`checked`, which the CMU reader uses too): the TOML's tables and keys (``[wheel]``
complete and of a wheel's size, ``[soil] set`` and ``[model] preset`` known), the CSV's columns
known; every value a one-wheel row can physically have (:func:`check_rows`: slip within [−1, 1],
slip angles in degrees, loads under the mean-pressure ceiling, forces and moments of a sane size,
sinkage within the wheel's diameter, speeds in m/s, SDs ≥ 0); rows that repeat another merged
(:func:`merge_duplicates`); rows beyond what the model solves left out and listed
(:func:`leave_out_of_domain`); and the whole columns' units judged on physics
(:func:`judge_columns`, :mod:`.judges`): loads in kg, forces in kN, a radius 10 × too large.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MoonrakerError, notice
from ..parameters import load_soil, parse_set
from ..terramechanics import WheelSoilModel
from ..terramechanics.kinematics import slip_ratio
from ..terramechanics.options import options_made_for, resolve_options
from ..units import LENGTH_UNITS, MAX_SPEED, SPEED_UNITS, typical, unit_guess
from .common import (MAX_MEAN_PRESSURE, check_tables, column, duplicate_rows, fail, known_keys, meta_known, meta_source,
                     meta_str, model_preset, named, read_csv, read_toml)
from .judges import (Finding, bearing_judge, length_hint, load_against_fz, radians, radius_judge, sd_scale, traction,
                     traction_rows, verdict)
from .static import load_static_tests

ONE_WHEEL_OUTPUTS = ("Fx_N", "Fy_N", "sinkage_m", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm")
ONE_WHEEL_TABLES = ("wheel", "soil", "model", "source", "static", "known")

# a measured row's slip is eq 10 as it stands: the simulator's regularising speed (V_EPS, 2 mm/s)
# would change the slip of a slow rig's rows; this floor only keeps 0/0 (a wheel at rest) finite
MEASURED_SPEED_FLOOR = 1e-12  # [m/s]


@dataclass
class OneWheelDataset:
    name: str
    path: str
    slip: np.ndarray              # eq 10 [-]
    beta: np.ndarray              # [rad]
    load: np.ndarray              # [N]
    outputs: dict                 # name -> values (SI)
    sd: dict                      # name -> standard deviations (SI), where given
    wheel: object                 # ParameterSet (from [wheel])
    soil: str                     # starting soil set
    model: str | None
    source: str
    speed: np.ndarray | None = None  # travel speed [m/s], where given
    rim_speed: np.ndarray | None = None  # rim speed r ω [m/s], where given
    groups: dict = field(default_factory=dict)  # extra grouping columns (e.g. trial)
    static: tuple = ()            # StaticTest: the wheel pushed straight down (optional [static] data)
    lines: np.ndarray | None = None  # the file line of each row (what messages name)
    warnings: tuple = ()          # what the reader found suspicious, in words (the diagnosis reports it)
    excluded: tuple = ()          # rows left out: beyond what the model solves ({row, column, value, reason})
    duplicates: tuple = ()        # rows that repeat an earlier one ({row, repeats, merged})
    known: dict = field(default_factory=dict)  # [known]: name -> (value, sd), the diagnosis's priors

    def __len__(self):
        return self.slip.size

    def subset(self, keep, name=None) -> "OneWheelDataset":
        """The rows where the boolean mask ``keep`` is true (every per-row array cut alike)."""
        keep = np.asarray(keep)
        if keep.dtype != bool or keep.shape != self.slip.shape:
            raise MoonrakerError(f"{self.name}: subset needs a boolean row mask of {len(self)} rows, "
                                 f"got {keep.dtype} of shape {keep.shape}")

        def cut(a):
            return None if a is None else a[keep]

        return dataclasses.replace(self, name=name or self.name, slip=self.slip[keep], beta=self.beta[keep],
                                   load=self.load[keep], outputs={k: v[keep] for k, v in self.outputs.items()},
                                   sd={k: v[keep] for k, v in self.sd.items()}, speed=cut(self.speed),
                                   rim_speed=cut(self.rim_speed), groups={k: v[keep] for k, v in self.groups.items()},
                                   lines=cut(self.lines))

    def row_lines(self) -> np.ndarray:
        """The file line of each row (one header line and no gaps where the reader did not say)."""
        return self.lines if self.lines is not None else np.arange(len(self)) + 2


def eq10_slip(rim_speed, travel_speed):
    """Slip ratio of thesis eq 10 from rim speed rω and longitudinal speed vx (clipped to [−1, 1]):
    :func:`~moonraker_mj.terramechanics.kinematics.slip_ratio` without its regularisation
    (:data:`MEASURED_SPEED_FLOOR`)."""
    rw, vx = np.asarray(rim_speed, float), np.asarray(travel_speed, float)
    return slip_ratio(rw, vx, v_eps=MEASURED_SPEED_FLOOR)


def load_one_wheel(path, *, keep_duplicates=False) -> OneWheelDataset:
    """Read ``NAME.csv`` + ``NAME.toml`` (pass either) and check units and ranges (:func:`checked`);
    rows that repeat an earlier one are merged unless ``keep_duplicates`` (:func:`merge_duplicates`)."""
    path = Path(path)
    csv_path, toml_path = path.with_suffix(".csv"), path.with_suffix(".toml")
    for p in (csv_path, toml_path):
        if not p.is_file():
            raise MoonrakerError(f"one-wheel dataset {path.stem}: {p} is missing (need NAME.csv and NAME.toml)")
    meta = read_toml(toml_path)
    check_tables(toml_path, meta, ONE_WHEEL_TABLES)
    wheel = _wheel_from_toml(toml_path, meta)
    soil = named(toml_path, meta, "soil", "set", load_soil, "the soil set to start from")
    model = model_preset(toml_path, meta)
    table = read_csv(csv_path)
    header, data = table.header, table.data
    known = {"slip_ratio", "travel_speed_m_s", "rim_speed_m_s", "slip_angle_deg", "load_N", *ONE_WHEEL_OUTPUTS}
    known |= {f"{k}_sd" for k in ("load_N", *ONE_WHEEL_OUTPUTS)} | {"trial", "group"}
    known_keys(csv_path, "", header, sorted(known), what="column")
    speed = column(csv_path, header, data, "travel_speed_m_s", required=False)
    rim = column(csv_path, header, data, "rim_speed_m_s", required=False)
    if "slip_ratio" in header:
        slip = column(csv_path, header, data, "slip_ratio")
    elif speed is not None and rim is not None:
        slip = eq10_slip(rim, speed * np.cos(np.radians(column(csv_path, header, data, "slip_angle_deg"))))
    else:
        fail(csv_path, "missing column 'slip_ratio' (or both travel_speed_m_s and rim_speed_m_s)")
    beta_deg = column(csv_path, header, data, "slip_angle_deg")
    load = column(csv_path, header, data, "load_N")
    outputs = {k: column(csv_path, header, data, k, required=k in ("Fx_N", "Fy_N")) for k in ONE_WHEEL_OUTPUTS}
    outputs = {k: v for k, v in outputs.items() if v is not None}
    sd = {k: data[:, header.index(f"{k}_sd")] for k in ("load_N", *outputs) if f"{k}_sd" in header}
    groups = {g: data[:, header.index(g)] for g in ("trial", "group") if g in header}
    ds = OneWheelDataset(
        name=csv_path.stem, path=str(csv_path), slip=slip, beta=np.radians(beta_deg), load=load,
        outputs=outputs, sd=sd, wheel=wheel, soil=soil, model=model,
        source=meta_source(toml_path, meta), speed=speed, rim_speed=rim,
        groups=groups, lines=table.lines, warnings=table.warnings, known=meta_known(toml_path, meta))
    measured = [j for j, h in enumerate(header) if h not in ("trial", "group")]  # a trial number is no measurement
    ds = merge_duplicates(ds, data[:, measured], keep=keep_duplicates)
    ds = checked(ds, wheel_file=toml_path)
    return dataclasses.replace(ds, static=_static_of(toml_path, meta, wheel))


def _static_of(toml_path, meta, wheel) -> tuple:
    """The optional ``[static] file``: the wheel pushed straight down, a CSV beside the TOML. A
    ``NAME_static.csv`` beside it that the TOML does not name is not read, with a notice (the
    data's own static tests are fitted by default: one the manifest forgot would be left out
    silently)."""
    if "static" not in meta:
        beside = toml_path.with_name(f"{toml_path.stem}_static.csv")
        if beside.is_file():
            notice(f"{toml_path}: {beside.name} beside it is not named in a [static] table, so its static tests are "
                   f"not fitted; add [static] file = \"{beside.name}\" to fit them")
        return ()
    f = meta_str(toml_path, meta, "static", "file")
    known_keys(toml_path, "[static]", meta["static"], ("file",))
    if not f:
        fail(toml_path, "[static] needs file = NAME.csv (the wheel pushed straight down; test, load_N, sinkage_m)")
    if Path(f).is_absolute() or ".." in Path(f).parts:
        fail(toml_path, f"[static] file = {f!r} must be a path relative to this file's folder, without '..'")
    return load_static_tests(toml_path.parent / f, wheel)


def _wheel_from_toml(path, meta):
    """The ``[wheel]`` table (radius_m, width_m, grouser_count, grouser_height_m) as a wheel set."""
    w = meta.get("wheel")
    if not isinstance(w, dict):
        fail(path, "missing [wheel] table (radius_m, width_m, grouser_count, grouser_height_m)")
    names = {"radius_m": "r", "width_m": "b", "grouser_count": "grouser_count", "grouser_height_m": "grouser_height"}
    known_keys(path, "[wheel]", w, names)
    values = {}
    for k, v in names.items():
        if k not in w:
            fail(path, f"[wheel] needs {k}")
        values[v] = w[k]
        _wheel_length_unit(path, k, w[k])
    return parse_set("wheel", {"kind": "measured", "source": f"{path} [wheel]", "values": values},
                     path=f"{path} [wheel]", default_name=f"{Path(path).stem}-wheel")


def _wheel_length_unit(path, key, value) -> None:
    """A ``[wheel]`` length beyond what a rover wheel can be (over 2 m) refused with the unit it
    would be plausible in (a radius of 9 for 0.09 m: cm)."""
    if key.endswith("_m") and isinstance(value, (int, float)) and not isinstance(value, bool) and value > 2.0:
        hint = length_hint(value, 0.005, 2.0)
        fail(path, f"[wheel] {key} = {value:g} m: larger than any rover wheel (at most 2 m): units clearly off"
                   + (f" ({hint})" if hint else ""))


def merge_duplicates(ds: OneWheelDataset, values, *, keep=False) -> OneWheelDataset:
    """The rows whose every measured value (``values``, the rows' columns) repeats an earlier
    row's (:func:`~.common.duplicate_rows`: a copy, a re-export) merged into it, the count and
    rows said in a warning; with ``keep`` they stay, and the warning says what that costs."""
    dups = duplicate_rows(values)
    if not dups:
        return ds
    lines = ds.row_lines()
    record = tuple({"row": int(lines[i]), "repeats": int(lines[j]), "merged": not keep} for i, j in dups)
    shown = ", ".join(f"row {d['row']} = row {d['repeats']}" for d in record[:5]) + (", …" if len(record) > 5 else "")
    if keep:
        said = (f"{len(dups)} rows repeat earlier rows ({shown}); kept (keep_duplicates): each counts as an "
                "independent measurement, so the fit's standard errors are too small")
        return dataclasses.replace(ds, duplicates=record, warnings=ds.warnings + (f"{ds.path}: {said}",))
    keep_rows = np.ones(len(ds), bool)
    keep_rows[[i for i, _ in dups]] = False
    said = (f"{len(dups)} rows repeat earlier rows and were merged into them ({shown}): a row given twice would "
            "count as two measurements and shrink the error bars (--keep-duplicates keeps them)")
    return dataclasses.replace(ds.subset(keep_rows), duplicates=record, warnings=ds.warnings + (f"{ds.path}: {said}",))


def checked(ds: OneWheelDataset, *, names=None, wheel_file=None, options=None) -> OneWheelDataset:
    """``ds`` checked as a one-wheel dataset can physically be: each row's values
    (:func:`check_rows`: refused, naming the row), the rows beyond what the model solves left out
    (:func:`leave_out_of_domain`), then the whole columns' units (:func:`judge_columns`: refused
    where clear, the warnings carried). ``names`` maps our column names to the file's (for
    readers of other formats); ``wheel_file`` names where the wheel's geometry came from;
    ``options`` the model options (default: the dataset's preset, else its soil set's)."""
    names = names or {}
    check_rows(ds, names)
    soil = load_soil(ds.soil)
    model = WheelSoilModel(soil, ds.wheel, resolve_options(options or ds.model) if (options or ds.model)
                           else options_made_for(soil.meta.made_for))
    ds = leave_out_of_domain(ds, model, names)
    warned = judge_columns(ds, model, names, wheel_file)
    return dataclasses.replace(ds, warnings=ds.warnings + tuple(warned))


def check_rows(ds: OneWheelDataset, names) -> None:
    """Each row's values as a one-wheel row can physically have them (a value no row can have is a
    typo or a unit: refused, naming the row): slip within [−1, 1], slip angles in degrees, loads in
    newtons under the mean-pressure ceiling, forces and moments of a sane size, sinkage within the
    wheel's diameter, speeds in m/s, SDs ≥ 0."""
    lines = ds.row_lines()

    def bad(mask, col, msg):
        if np.any(mask):
            i = int(np.argmax(mask))
            fail(ds.path, msg, row=int(lines[i]), col=names.get(col, col))

    slip, load, out, r, b = ds.slip, ds.load, ds.outputs, ds.wheel.values.r, ds.wheel.values.b
    beta_deg = np.degrees(ds.beta)
    percent = np.all(np.abs(slip) <= 100) and np.any(np.abs(slip) > 1)
    bad((slip < -1) | (slip > 1), "slip_ratio", "slip ratio outside [-1, 1]"
        + (" (the column looks like percent: a ratio, 0.2 for 20 %)" if percent else ""))
    bad(np.abs(beta_deg) > 90, "slip_angle_deg", "slip angle outside [-90, 90] deg")
    verdict(ds.path, radians("slip_angle_deg", beta_deg, what="slip angles"), names)
    bad(load <= 0, "load_N", "load must be > 0 N" + (" (every load is negative: the load is the downward force on "
                                                      "the wheel, > 0; flip the column's sign)" if np.all(load < 0) else ""))
    if np.median(load) < 0.05:
        fail(ds.path, f"median load {np.median(load):g} N: clearly not in newtons (kN?)", col=names.get("load_N", "load_N"))
    top = MAX_MEAN_PRESSURE * 2 * r * b
    bad(load > top, "load_N", f"load over {top:.4g} N, a mean pressure above {MAX_MEAN_PRESSURE / 1e3:g} kPa on the "
                              f"{2 * r:g} × {b:g} m wheel of [wheel]: the wrong unit (mN?) or the wrong wheel")
    for k in ("Fx_N", "Fy_N", "Fz_N"):
        if k in out:
            bad(np.abs(out[k]) > 20 * load, k, "force over 20 times the load: units clearly off")
    for k in ("Mx_Nm", "My_Nm", "Mz_Nm"):
        if k in out:
            bad(np.abs(out[k]) > 20 * load * r, k, f"moment over 20 × load × radius ({r:g} m): units clearly off (N·mm?)")
    if ds.speed is not None:
        bad(ds.speed <= 0, "travel_speed_m_s", "travel speed must be > 0 m/s (the slip angle carries the direction)")
        bad(ds.speed > 10, "travel_speed_m_s", "travel speed over 10 m/s: units clearly off ("
            + (unit_guess(typical(ds.speed), SPEED_UNITS, 1e-4, MAX_SPEED, "m/s") or "mm/s?") + ")")
    if ds.rim_speed is not None:
        bad(ds.rim_speed > 50, "rim_speed_m_s", "rim speed over 50 m/s: units clearly off ("
            + (unit_guess(typical(ds.rim_speed), SPEED_UNITS, 1e-4, MAX_SPEED, "m/s") or "mm/s?") + ")")
    if "sinkage_m" in out:
        h = out["sinkage_m"]
        if np.count_nonzero(h < 0) > 0.8 * h.size:
            bad(h < 0, "sinkage_m", f"the sinkage is negative in {np.count_nonzero(h < 0)} of {h.size} rows: the format's "
                                    "sinkage is the depth of the rim's lowest point below the surface, > 0 (flip the sign)")
        bad(h < -0.1 * r, "sinkage_m", "sinkage far below zero")
        hint = length_hint(typical(h), 0.0, 1.5 * r) or "millimetres instead of metres?"
        bad(h > 2 * r, "sinkage_m",
            f"sinkage exceeds 1.5 × the wheel radius {r:g} m of [wheel] (the deepest the model solves, with "
            f"sinkage_limit = buried) and even the wheel's diameter: {hint} or the wrong wheel?")
    for k, v in ds.sd.items():
        bad(v < 0, f"{k}_sd", "standard deviation must be >= 0")


def leave_out_of_domain(ds: OneWheelDataset, model: WheelSoilModel, names=None) -> OneWheelDataset:
    """The rows beyond what ``model`` solves left out (listed in ``excluded`` with the reason, said
    in a warning): a sinkage deeper than its sinkage limit (r, or 1.5 r with sinkage_limit =
    buried), a travel or rim speed beyond :data:`~moonraker_mj.units.MAX_SPEED`, a rim turning
    backward while the wheel travels forward (outside eq 10). Where more than half the rows are
    beyond for one reason, the pattern of the column says a unit or the wheel is wrong: refused."""
    names = names or {}
    lines = ds.row_lines()
    reasons = []
    r, frac = ds.wheel.values.r, model.h_max_fraction
    if "sinkage_m" in ds.outputs:
        h = ds.outputs["sinkage_m"]
        reasons.append(("sinkage_m", "m", h, h > frac * r + 1e-12, lambda v: (
            f"sinkage {v:.4g} m = {v / r:.3g} × the radius, deeper than the {frac:g} r the model solves "
            f"(sinkage_limit = {model.options['sinkage_limit']})"), "the sinkage in mm, or the wrong wheel?"))
    for col, v in (("travel_speed_m_s", ds.speed), ("rim_speed_m_s", ds.rim_speed)):
        if v is not None:
            what = col.split("_")[0]
            reasons.append((col, "m/s", v, v > MAX_SPEED, lambda x, what=what: (
                f"{what} speed {x:.4g} m/s, faster than the {MAX_SPEED:g} m/s the model is run at"),
                (unit_guess(typical(v), SPEED_UNITS, 1e-4, MAX_SPEED, "m/s") or "another unit") + "?"))
    if ds.rim_speed is not None:
        reasons.append(("rim_speed_m_s", "m/s", ds.rim_speed, ds.rim_speed < 0, lambda x: (
            "rim speed < 0 while travelling forward: outside eq 10 (give the mirrored row)"), "a sign convention?"))
    out, excluded = np.zeros(len(ds), bool), []
    for col, unit, v, mask, why, pattern in reasons:
        n = int(np.count_nonzero(mask & ~out))
        if 2 * np.count_nonzero(mask) > len(ds):
            i = int(np.argmax(mask))
            fail(ds.path, why(v[i]) + (f" ({np.count_nonzero(mask)} of {len(ds)} rows: {pattern})" if len(ds) > 1 else ""),
                 row=int(lines[i]), col=names.get(col, col))
        excluded += [{"row": int(lines[i]), "column": names.get(col, col), "value": float(v[i]), "unit": unit,
                      "reason": why(v[i])} for i in np.flatnonzero(mask & ~out)] if n else []
        out |= mask
    if not excluded:
        return ds
    excluded.sort(key=lambda e: e["row"])
    shown = "; ".join(f"row {e['row']}: {e['reason']}" for e in excluded[:3]) + ("; …" if len(excluded) > 3 else "")
    said = (f"{ds.path}: {len(excluded)} of {len(ds)} rows are beyond what the model solves and are left out of the "
            f"fit and the error ({shown})")
    return dataclasses.replace(ds.subset(~out), excluded=ds.excluded + tuple(excluded), warnings=ds.warnings + (said,))


def judge_columns(ds: OneWheelDataset, model: WheelSoilModel, names, wheel_file=None) -> list[str]:
    """The whole columns' units judged on physics (:mod:`.judges`): the loads against the forces,
    the measured Fz and, with the sinkage, the soil's bearing; forces in kN and Fy's sign; the SDs
    against their values; the wheel's radius against the sinkage. Refused where the pattern is
    clear (the likely unit named), the warnings returned."""
    beta_deg, out, r = np.degrees(ds.beta), ds.outputs, ds.wheel.values.r
    h = out.get("sinkage_m")
    found = traction(ds.slip, beta_deg, ds.load, out, None if h is None else h / r)
    if "Fz_N" in out:
        found += load_against_fz(ds.load, out["Fz_N"])
    found += _force_size_and_sign(ds.slip, beta_deg, ds.load, out, ds.row_lines())
    for k, v in ds.sd.items():
        base = ds.load if k == "load_N" else out[k]
        units = LENGTH_UNITS if k == "sinkage_m" else {"mN": 1e-3} if k.endswith("_N") else {"N·mm": 1e-3}
        found += sd_scale(f"{k}_sd", v, base, units, "m" if k == "sinkage_m" else "N" if k.endswith("_N") else "N·m")
    warned = verdict(ds.path, found, names)
    if h is not None and len(ds) >= 3:
        tr = traction_rows(ds.slip, beta_deg, ds.load, out, h / r)[0]
        warned += verdict(ds.path, bearing_judge(model, ds.slip, ds.beta, ds.load, h, tr), names)
        warned += verdict(wheel_file or ds.path, radius_judge(model, ds.slip, ds.beta, ds.load, h,
                                                                where="[wheel] radius_m" if wheel_file else
                                                                f"wheel set {ds.wheel.name!r}: r"))
    return warned


def _force_size_and_sign(slip, beta_deg, load, outputs, lines) -> list[Finding]:
    """Forces in kN (under 0.2 % of the load wherever the wheel slips), a pull on braked wheels or a
    side force with the sign of the slip angle (another convention), refused (a few braked or
    side-slipping rows are not judged)."""
    slipping = (np.abs(slip) > 0.05) | (np.abs(beta_deg) > 2.0)
    fmax = np.maximum(np.abs(outputs.get("Fx_N", 0.0 * load)), np.abs(outputs.get("Fy_N", 0.0 * load)))
    if np.count_nonzero(slipping) >= 3 and np.all(fmax[slipping] < 0.002 * load[slipping]):
        return [Finding(True, "Fx_N", f"Fx and Fy under 0.2 % of the load in every row where the wheel slips (largest "
                                      f"|F|/W = {np.max(fmax[slipping] / load[slipping]):.2g}): units clearly off (kN?)")]
    braked = (slip <= -0.3) & (np.abs(beta_deg) < 10.0)
    if "Fx_N" in outputs and np.count_nonzero(braked) >= 3 and \
            np.count_nonzero(outputs["Fx_N"][braked] > 0) >= 0.8 * np.count_nonzero(braked):
        # a braked or locked wheel is held back by the soil: Fx < 0, whatever the soil
        return [Finding(True, "Fx_N", f"Fx > 0 in {np.count_nonzero(outputs['Fx_N'][braked] > 0)} of the "
                                      f"{np.count_nonzero(braked)} braked rows (slip <= -0.3, |slip angle| < 10 deg): the "
                                      "format's Fx is the soil's force on the wheel, which holds a braked wheel back "
                                      "(< 0); flip the column's sign",
                        row=int(lines[int(np.argmax(braked & (outputs["Fx_N"] > 0)))]))]
    if "Fy_N" in outputs:
        # the format's Fy is the soil's force on the wheel: it opposes the sliding, < 0 for β > 0
        side = np.abs(beta_deg) >= 5.0
        wrong = side & (outputs["Fy_N"] * np.sign(beta_deg) > 0)
        if np.count_nonzero(side) >= 3 and np.count_nonzero(wrong) >= 0.8 * np.count_nonzero(side):
            return [Finding(True, "Fy_N", f"Fy has the sign of the slip angle in {np.count_nonzero(wrong)} of the "
                                          f"{np.count_nonzero(side)} rows with |slip angle| >= 5 deg: the format's Fy is "
                                          "the soil's force on the wheel, < 0 for slip angle > 0 (it opposes the "
                                          "sliding); flip the column's sign", row=int(lines[int(np.argmax(wrong))]))]
    return []
