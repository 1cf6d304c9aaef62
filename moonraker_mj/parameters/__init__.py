"""Parameter sets: soils, wheels and rovers as TOML data files with units and provenance.

Where sets are found, in order:

1. a path (anything ending in ``.toml`` or containing a path separator);
2. the user folder ``$MOONRAKER_MJ_HOME/<kind>/NAME.toml`` (default ``~/.moonraker_mj``);
   fitted sets written by ``moonraker diagnose`` go there;
3. the built-in sets in ``moonraker_mj/parameters/data/<kind>/``.

A user set may not reuse the name of a built-in set (fitted sets never overwrite or
shadow literature sets). A set is known by its file name: a ``name`` field, if given,
must equal it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import canonical_hash, read_utf8
from ..errors import MoonrakerError, check_range, notice
from .schema import (
    KINDS,
    SCHEMAS,
    UNIT_FACTORS,
    WHEEL_KEYS,
    WHEEL_SIDES,
    RoverParameters,
    RoverWheel,
    SetMeta,
    SoilParameters,
    WheelParameters,
    field_specs,
)

__all__ = [
    "ParameterSet",
    "BuiltinName",
    "SoilParameters",
    "WheelParameters",
    "RoverParameters",
    "RoverWheel",
    "load_soil",
    "load_wheel",
    "load_rover",
    "load_set",
    "available_sets",
    "user_dir",
    "user_dir_problem",
    "builtin_dir",
    "parse_fit_record",
    "parse_wheels",
    "outside_domain",
    "domain_to_file",
    "outside_domain_of",
    "FIT_TEXTS",
]

# The range of the data a fitted set was fitted on ([fit.domain] of its file: key = [min, max],
# the key with its unit): SI name (as :func:`outside_domain` takes the values) → file key, label,
# factor to SI, unit shown, and the absolute margin within which a value still counts as inside
# (SI; besides 0.5 % of the span, so that data at one slope or one slip angle is not judged to the
# last digit). The slip angle and the slope are magnitudes (the laws are symmetric in them);
# beyond these ranges the fitted laws extrapolate.
DOMAIN_KEYS = {
    "slip_ratio": ("slip_ratio", "slip ratio", 1.0, "", 0.005),
    "slip_angle": ("slip_angle_deg", "slip angle |β|", math.pi / 180.0, "deg", 0.5 * math.pi / 180.0),
    "load": ("load_N", "load", 1.0, "N", 0.1),
    "sinkage": ("sinkage_m", "sinkage", 1.0, "m", 5e-4),
    "slope": ("slope_deg", "slope |α|", math.pi / 180.0, "deg", 0.5 * math.pi / 180.0),
    "speed": ("speed_m_s", "travel speed", 1.0, "m/s", 1e-3),
}
_DOMAIN_FILE_KEYS = {v[0]: k for k, v in DOMAIN_KEYS.items()}


def domain_to_file(domain: dict) -> dict:
    """A domain in SI (:data:`DOMAIN_KEYS` names) as its file writes it: file keys, file units,
    ten significant digits (the inverse of :func:`parse_fit_record`'s)."""
    out = {}
    for k, (lo, hi) in domain.items():
        key, _, f, _, _ = DOMAIN_KEYS[k]
        out[key] = [float(f"{lo / f:.10g}"), float(f"{hi / f:.10g}")]
    return out


FIT_VERDICTS = ("explained", "unexplained")
# a fitted set's [fit] texts on where it comes from and what it is valid for (moonraker_mj.diagnose.record)
FIT_TEXTS = ("data", "command", "version", "wheel", "valid_for", "static_tests")

_BUILTIN = Path(__file__).parent / "data"


def builtin_dir(kind: str) -> Path:
    return _BUILTIN / kind


class BuiltinName(str):
    """A set name that means the built-in set of that name: a command's default (``--soil`` of
    ``moonraker run`` is the built-in Toyoura set). A user file of that name does not stop the
    command: it is ignored with a notice. A name the user types is a plain string, and a user file
    that has a built-in's name is then refused, naming the file (which of the two is meant is not
    for the program to guess)."""

    __slots__ = ()


def user_dir(kind: str | None = None) -> Path:
    base = Path(os.environ.get("MOONRAKER_MJ_HOME") or Path.home() / ".moonraker_mj")
    return base / kind if kind else base


def user_dir_problem() -> str | None:
    """Why no user set can be read, in words (MOONRAKER_MJ_HOME, or the folder it defaults to,
    is a file), or None: the unknown-set error and ``moonraker sets`` say it."""
    base = user_dir()
    if base.exists() and not base.is_dir():
        what = f"MOONRAKER_MJ_HOME={base}" if os.environ.get("MOONRAKER_MJ_HOME") else str(base)
        return f"{what} is a file, not a folder: no user sets are read from it"
    return None


def _user_sets_dir(kind: str) -> Path | None:
    """The folder of the user's sets of ``kind``; None where it cannot hold sets (a file)."""
    udir = user_dir(kind)
    return None if user_dir_problem() or (udir.exists() and not udir.is_dir()) else udir


@dataclass(frozen=True)
class ParameterSet:
    """A loaded set: SI values, provenance and a content hash of the values."""

    kind: str  # soil | wheel | rover
    meta: SetMeta
    values: SoilParameters | WheelParameters | RoverParameters

    @property
    def name(self) -> str:
        return self.meta.name

    @property
    def content_hash(self) -> str:
        return canonical_hash({"kind": self.kind, "name": self.meta.name, "values": self.si_dict()})

    def si_dict(self) -> dict:
        """The values in SI as plain JSON-able types (None for absent optional fields)."""
        out = {}
        for k, v in dataclasses.asdict(self.values).items():
            out[k] = _plain(v)
        return out

    def provenance(self) -> dict:
        return {
            "name": self.meta.name,
            "kind": self.meta.kind,
            "set_kind": self.kind,
            "source": self.meta.source,
            "path": self.meta.path,
            "content_hash": self.content_hash,
            "made_for": dict(self.meta.made_for),
        }


def _plain(v):
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    return v


def available_sets(kind: str) -> dict[str, Path]:
    """Names of the sets of ``kind`` (built-in and user) and their files."""
    _check_kind(kind)
    found = {p.stem: p for p in sorted(builtin_dir(kind).glob("*.toml"))}
    udir = _user_sets_dir(kind)
    if udir is not None and udir.is_dir():
        for p in sorted(udir.glob("*.toml")):
            found.setdefault(p.stem, p)
    return found


def _check_kind(kind):
    if kind not in SCHEMAS:
        raise MoonrakerError(f"unknown parameter-set kind {kind!r}; valid: {', '.join(SCHEMAS)}")


def _resolve(kind: str, name_or_path: str | os.PathLike) -> Path:
    s = str(name_or_path)
    if s.endswith(".toml") or os.sep in s or "/" in s:
        p = Path(s).expanduser()
        if not p.is_file():
            raise MoonrakerError(f"{kind} parameter file {s!r} does not exist")
        return p
    builtin = builtin_dir(kind) / f"{s}.toml"
    udir = _user_sets_dir(kind)
    user = udir / f"{s}.toml" if udir is not None else None
    if user is not None and user.is_file() and builtin.is_file():
        if isinstance(name_or_path, BuiltinName):  # a command's default: the built-in set is meant
            notice(f"the user {kind} set {user} has the name of the built-in set {s!r} and is not used (the "
                   f"default is the built-in set; rename the file to use it by its new name)")
            return builtin
        raise MoonrakerError(
            f"user {kind} set {user} shadows the built-in set {s!r}; rename the user file "
            "(fitted sets never replace literature sets)"
        )
    if user is not None and user.is_file():
        return user
    if builtin.is_file():
        return builtin
    names = ", ".join(available_sets(kind)) or "none"
    why = f" ({user_dir_problem()})" if user_dir_problem() else ""
    raise MoonrakerError(f"unknown {kind} set {s!r}; available: {names} (or pass a path to a .toml file){why}")


def load_set(kind: str, name_or_path) -> ParameterSet:
    """Load, convert to SI and range-check one parameter set."""
    _check_kind(kind)
    path = _resolve(kind, name_or_path)
    try:
        doc = tomllib.loads(read_utf8(path))
    except tomllib.TOMLDecodeError as e:
        raise MoonrakerError(f"{path}: not valid TOML ({e})") from None
    if "name" in doc and doc["name"] != path.stem:  # a set is listed and chosen by its file name
        raise MoonrakerError(f"{path}: name = {doc['name']!r} differs from the file name {path.stem!r}; "
                             "make them equal (rename the file or change the name)")
    return parse_set(kind, doc, path=str(path), default_name=path.stem)


def parse_set(kind: str, doc: dict, *, path: str = "<memory>", default_name: str = "") -> ParameterSet:
    """Build a :class:`ParameterSet` from an already parsed TOML document."""
    cls = SCHEMAS[kind]
    specs = field_specs(cls)
    meta = _parse_meta(doc, path, default_name)
    values_doc = doc.get("values")
    if not isinstance(values_doc, dict):
        raise MoonrakerError(f"{path}: missing [values] table")
    kwargs = {}
    for key, raw in values_doc.items():
        if key not in specs:
            raise MoonrakerError(f"{path}: unknown key values.{key}; known keys: {', '.join(specs)}")
        if specs[key].unit == "wheels":
            raise MoonrakerError(f"{path}: give the wheels as [[wheels]] tables after [values], not values.{key}")
        kwargs[key] = _parse_value(path, key, raw, specs[key])
    if kind == "rover" and "wheels" in doc:
        kwargs["wheels"] = parse_wheels(doc["wheels"], path)
    for key, spec in specs.items():
        if spec.required and key not in kwargs:
            raise MoonrakerError(f"{path}: missing required key values.{key} ({spec.description}, {spec.unit})")
    try:
        values = cls(**kwargs)
    except TypeError as e:  # pragma: no cover - guarded by the loop above
        raise MoonrakerError(f"{path}: {e}") from None
    _check_consistency(kind, values, path)
    return ParameterSet(kind, meta, values)


def parse_wheels(raw, path) -> tuple:
    """A rover set's ``[[wheels]]`` tables as :class:`RoverWheel` s, checked: known keys, strings
    (``driven`` a boolean), a body or a joint, a side of :data:`WHEEL_SIDES`, no wheel twice."""
    if not isinstance(raw, list) or not raw or not all(isinstance(w, dict) for w in raw):
        raise MoonrakerError(f"{path}: wheels must be [[wheels]] tables, at least one")
    out = []
    for i, w in enumerate(raw, start=1):
        where = f"{path}: wheels[{i}]"
        for k, v in w.items():
            if k not in WHEEL_KEYS:
                raise MoonrakerError(f"{where}: unknown key {k!r}; known: {', '.join(WHEEL_KEYS)}")
            if k == "driven" and not isinstance(v, bool):
                raise MoonrakerError(f"{where}.driven = {v!r} must be true or false")
            if k != "driven" and (not isinstance(v, str) or not v):
                raise MoonrakerError(f"{where}.{k} = {v!r} must be a non-empty string")
        if "body" not in w and "joint" not in w:
            raise MoonrakerError(f"{where}: name the wheel's body (body = \"...\") or its hinge joint (joint = \"...\")")
        if w.get("side", "left") not in WHEEL_SIDES:
            raise MoonrakerError(f"{where}.side = {w['side']!r}; valid: {', '.join(WHEEL_SIDES)}")
        out.append(RoverWheel(**w))
    for key in ("body", "joint"):
        names = [getattr(w, key) for w in out if getattr(w, key)]
        dup = next((n for n in names if names.count(n) > 1), None)
        if dup:
            raise MoonrakerError(f"{path}: wheels: {key} {dup!r} is listed twice")
    return tuple(out)


def _parse_meta(doc, path, default_name) -> SetMeta:
    name = doc.get("name", default_name)
    kind = doc.get("kind")
    if kind not in KINDS:
        raise MoonrakerError(f"{path}: kind = {kind!r}; valid: {', '.join(KINDS)}")
    made_for = doc.get("made_for", {})
    if not isinstance(made_for, dict):
        raise MoonrakerError(f"{path}: made_for must be a table of model options")
    return SetMeta(
        name=str(name),
        kind=kind,
        title=str(doc.get("title", "")),
        source=str(doc.get("source", "")),
        made_for=dict(made_for),
        notes=str(doc.get("notes", "")),
        path=path,
        fitted_from=tuple(doc.get("fitted_from", ())),
        fit=parse_fit_record(doc["fit"], path) if "fit" in doc else {},
    )


def parse_fit_record(raw, path) -> dict:
    """A fitted set's ``[fit]`` table, checked: ``verdict`` (explained: the fit explains the data
    to within noise; unexplained: its residual stays beyond noise, so the set is the catalogue's
    best approximation, not an explanation), ``summary`` (the diagnosis's words),
    ``chi2_per_dof``, ``held_out_error`` / ``held_out_error_before`` (force RMSE over the load,
    or the traverse metric), ``warnings`` (what the reader found suspicious in the data), ``causes``
    (the catalogue's names), ``[fit.values]`` (their fitted parameters, SI) and ``base_set`` (the
    set they were applied to): what reproduces the fit, with ``static_tests`` where static tests
    were fitted with the rows (a refit takes them too); and ``[fit.domain]``: the range of the data,
    ``key = [min, max]`` with the keys of :data:`DOMAIN_KEYS`. Returns the same with the domain in SI."""
    where = f"{path}: [fit]"
    if not isinstance(raw, dict):
        raise MoonrakerError(f"{where} must be a table")
    known = ("verdict", "summary", "chi2_per_dof", "held_out_error", "held_out_error_before", "domain", "warnings",
             *FIT_TEXTS, "causes", "values", "base_set")
    for k in raw:
        if k not in known:
            raise MoonrakerError(f"{where}: unknown key {k!r}; known: {', '.join(known)}")
    out = {}
    if "verdict" in raw:
        if raw["verdict"] not in FIT_VERDICTS:
            raise MoonrakerError(f"{where}: verdict = {raw['verdict']!r}; valid: {', '.join(FIT_VERDICTS)}")
        out["verdict"] = raw["verdict"]
    for k in ("summary", *FIT_TEXTS):
        if k in raw:
            out[k] = str(raw[k])
    out.update(_fit_causes(raw, where))
    if "warnings" in raw:  # what the reader found suspicious in the data the set was fitted to
        w = raw["warnings"]
        if not isinstance(w, list) or not all(isinstance(x, str) for x in w):
            raise MoonrakerError(f"{where}: warnings = {w!r} must be a list of strings")
        out["warnings"] = list(w)
    for k in ("chi2_per_dof", "held_out_error", "held_out_error_before"):
        if k in raw:
            v = raw[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
                raise MoonrakerError(f"{where}: {k} = {v!r} must be a finite number >= 0")
            out[k] = float(v)
    dom = raw.get("domain", {})
    if not isinstance(dom, dict):
        raise MoonrakerError(f"{where}: domain must be a table of key = [min, max]")
    out["domain"] = {}
    for k, v in dom.items():
        if k not in _DOMAIN_FILE_KEYS:
            raise MoonrakerError(f"{where}.domain: unknown key {k!r}; known: {', '.join(_DOMAIN_FILE_KEYS)}")
        ok = isinstance(v, list) and len(v) == 2 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
        if not ok or v[0] > v[1]:
            raise MoonrakerError(f"{where}.domain: {k} = {v!r} must be [min, max], two finite numbers, min <= max")
        name = _DOMAIN_FILE_KEYS[k]
        f = DOMAIN_KEYS[name][2]
        if name in ("slip_angle", "slope") and v[0] < 0:
            raise MoonrakerError(f"{where}.domain: {k} = {v!r}: a magnitude, min >= 0")
        out["domain"][name] = (float(v[0]) * f, float(v[1]) * f)
    return out


def _fit_causes(raw, where) -> dict:
    """The fit record's ``causes`` (names), ``values`` (name = SI number) and ``base_set``, checked."""
    out = {}
    if "causes" in raw:
        c = raw["causes"]
        if not isinstance(c, list) or not all(isinstance(x, str) for x in c):
            raise MoonrakerError(f"{where}: causes = {c!r} must be a list of cause names")
        out["causes"] = list(c)
    if "values" in raw:
        v = raw["values"]
        if not isinstance(v, dict):
            raise MoonrakerError(f"{where}: values must be a table of name = number (SI)")
        for k, x in v.items():
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise MoonrakerError(f"{where}.values: {k} = {x!r} must be a finite number")
        out["values"] = {k: float(x) for k, x in v.items()}
    if "base_set" in raw:
        out["base_set"] = str(raw["base_set"])
    return out


def outside_domain_of(sets, min_share: float = 0.0, **values) -> list[str]:
    """:func:`outside_domain` of several sets (a fitted soil and the wheel or rover set fitted with
    it), each quantity said once: by the first set that records it."""
    unknown = [k for k in values if k not in DOMAIN_KEYS]
    if unknown:
        raise ValueError(f"outside_domain_of: unknown quantity {unknown[0]!r}; known: {', '.join(DOMAIN_KEYS)}")
    out, said = [], set()
    for s in sets:
        for k, v in values.items():
            if k not in said and k in s.meta.fit.get("domain", {}):
                said.add(k)
                out += outside_domain(s, min_share, **{k: v})
    return out


def outside_domain(pset: "ParameterSet", min_share: float = 0.0, **values) -> list[str]:
    """Where ``values`` (SI, arrays or numbers, under the SI names of :data:`DOMAIN_KEYS`:
    slip_ratio, slip_angle [rad], load [N], sinkage [m], slope [rad], speed [m/s]; None is
    skipped) reach beyond the range of the data ``pset`` was fitted on: one sentence per
    quantity, naming the set, the range asked and the range fitted. Empty for a set without a
    recorded domain (literature sets) and within it (to 0.5 % of its span plus the quantity's
    margin in :data:`DOMAIN_KEYS`); a quantity of which less than ``min_share`` of the values lie
    beyond (a run's start transient) is not reported."""
    dom = pset.meta.fit.get("domain", {})
    out = []
    for k, v in values.items():
        if k not in DOMAIN_KEYS:
            raise ValueError(f"outside_domain: unknown quantity {k!r}; known: {', '.join(DOMAIN_KEYS)}")
        if v is None or k not in dom:
            continue
        v = np.abs(np.asarray(v, float)) if k in ("slip_angle", "slope") else np.asarray(v, float)
        v = v[np.isfinite(v)]
        if not v.size:
            continue
        lo, hi = dom[k]
        tol = 0.005 * (hi - lo) + DOMAIN_KEYS[k][4]
        beyond = (v < lo - tol) | (v > hi + tol)
        if not np.any(beyond) or np.mean(beyond) < min_share:
            continue
        _, label, f, unit, _ = DOMAIN_KEYS[k]
        u = f" {unit}" if unit else ""
        share = (f" ({max(100 * np.mean(beyond), 1):.0f} % of them)" if np.mean(beyond) >= 0.005 else " (under 1 % of them)"
                 ) if v.size > 1 else ""
        asked = f"{v.min() / f:.4g}–{v.max() / f:.4g}" if v.size > 1 else f"{v[0] / f:.4g}"
        out.append(f"{pset.kind} set {pset.meta.name!r}: {label} {asked}{u}{share} is beyond the "
                   f"{lo / f:.4g}–{hi / f:.4g}{u} of the data it was fitted on; there its laws extrapolate")
    return out


def _parse_value(path, key, raw, spec):
    where = f"{path}: values.{key}"
    label = f"values.{key}"
    if isinstance(raw, dict):
        if "value" not in raw:
            raise MoonrakerError(f"{where}: inline table needs 'value'")
        value, unit = raw["value"], raw.get("unit", spec.unit)
    else:
        value, unit = raw, spec.unit
    if spec.unit == "":  # a name (rover.wheel_set): in a built-in set, the built-in set of that name
        if not isinstance(value, str) or not value:
            raise MoonrakerError(f"{where} must be a non-empty string")
        return BuiltinName(value) if Path(path).parent.parent == _BUILTIN else value
    factors = UNIT_FACTORS[spec.unit]
    if unit not in factors:
        raise MoonrakerError(f"{where}: unit {unit!r} not accepted; use one of {', '.join(factors)}")
    f = factors[unit]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if unit == "deg" and number and 0 < value < spec.radians_below_deg:
        raise MoonrakerError(f"{where} = {value:g} deg looks like radians ({value:g} rad = {math.degrees(value):.1f} "
                             f"deg; valid range {'(' if spec.lo_open else '['}{spec.lo / f:g}, {spec.hi / f:g}"
                             f"{')' if spec.hi_open else ']'} deg): "
                             "give it in degrees, or write unit = \"rad\"")
    lo, hi = spec.lo / f, spec.hi / f  # range stated in the file's unit
    shown = "" if unit in ("1", "-", "count") else unit
    if spec.shape:
        arr = _as_nested(value, spec.shape, where)
        flat = [check_range(label, v, lo, hi, unit=shown, where=path, lo_open=spec.lo_open, hi_open=spec.hi_open) * f
                for v in _flatten(arr)]
        if len(spec.shape) == 1:
            return tuple(flat)
        m = spec.shape[1]
        return tuple(tuple(flat[i * m:(i + 1) * m]) for i in range(spec.shape[0]))
    if spec.unit == "count":
        if isinstance(value, bool) or not isinstance(value, int):
            raise MoonrakerError(f"{where} = {value!r} must be an integer")
        return int(check_range(label, value, lo, hi, where=path))
    return check_range(label, value, lo, hi, unit=shown, where=path, lo_open=spec.lo_open, hi_open=spec.hi_open) * f


def _as_nested(value, shape, where):
    def ok(v, shp):
        if not shp:
            return isinstance(v, (int, float)) and not isinstance(v, bool)
        return isinstance(v, list) and len(v) == shp[0] and all(ok(x, shp[1:]) for x in v)

    if not ok(value, shape):
        dims = " x ".join(map(str, shape))
        raise MoonrakerError(f"{where} must be an array of {dims} numbers, got {value!r}")
    return value


def _flatten(v):
    if isinstance(v, list):
        for x in v:
            yield from _flatten(x)
    else:
        yield v


def _check_consistency(kind, v, path):
    """Cross-field checks the per-field ranges cannot express."""
    if kind == "soil":
        if v.k_phi_prime is None and v.k_phi is None:
            raise MoonrakerError(f"{path}: give Reece (k_c_prime, k_phi_prime) or Bekker (k_c, k_phi) moduli")
        if v.k_x0 is None and v.k_iso is None:
            raise MoonrakerError(f"{path}: give anisotropic (k_x0, k_y0) or isotropic (k_iso) shear moduli")
        if (v.k_x0 is None) != (v.k_y0 is None):
            raise MoonrakerError(f"{path}: k_x0 and k_y0 go together")
        if v.k_x0 is not None:
            bmax = v.beta_clip
            for name, k0, k1, k2 in (("kx", v.k_x0, v.k_x1, v.k_x2), ("ky", v.k_y0, v.k_y1, v.k_y2)):
                kmin = min(k0 + k1 * b + k2 * b * b for b in [bmax * i / 50 for i in range(51)])
                if kmin < 1e-4:
                    raise MoonrakerError(
                        f"{path}: {name}(β) falls to {kmin:.3g} m for |β| ≤ {math.degrees(bmax):g}°; "
                        "it must stay ≥ 1e-4 m (lower beta_clip or change the coefficients)"
                    )
        if v.kappa_poly is not None:
            k0, k1, k2 = v.kappa_poly
            vals = [k0 + k1 * s + k2 * s * s for s in [i / 50 for i in range(51)]]
            if min(vals) <= 0 or max(vals) > 2:
                raise MoonrakerError(f"{path}: kappa_poly gives κ(s) outside (0, 2] for s in [0, 1]")
    elif kind == "wheel":
        if v.grouser_count > 0 and v.grouser_height <= 0:
            raise MoonrakerError(f"{path}: grouser_count = {v.grouser_count} needs grouser_height > 0")
        if v.grouser_height > 0.5 * v.r:
            raise MoonrakerError(f"{path}: grouser_height = {v.grouser_height:g} m exceeds half the radius")
    elif kind == "rover" and v.wheel_positions is not None:
        for i, p in enumerate(v.wheel_positions, start=1):
            if (i in (1, 4)) != (p[0] > 0) or (i in (1, 2)) != (p[1] > 0):
                raise MoonrakerError(
                    f"{path}: wheel_positions row {i} = {list(p)} does not match the numbering "
                    "1 front-left, 2 rear-left, 3 rear-right, 4 front-right (x forward, y left)"
                )


def load_soil(name_or_path=BuiltinName("toyoura")) -> ParameterSet:
    return load_set("soil", name_or_path)


def load_wheel(name_or_path=BuiltinName("pfm2")) -> ParameterSet:
    return load_set("wheel", name_or_path)


def load_rover(name_or_path=BuiltinName("moonraker")) -> ParameterSet:
    return load_set("rover", name_or_path)
