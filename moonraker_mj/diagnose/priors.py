"""What the user already knows, as priors of the fit: ``--known mass_kg=12.2+-0.1`` or a
manifest's ``[known]`` table (``mass_kg = [12.2, 0.1]``), each a quantity with its standard
deviation. A known quantity enters every fit of the cause it belongs to as a penalty residual
(θ − μ)/σ appended to the noise-normalised residuals (a Gaussian prior: the penalty adds to
−2 ln L and so to BIC), so a cause that contradicts a tight prior cannot buy its gain; the
result says which knowledge decided between explanations the data alone could not tell apart,
and a cause whose fitted value still lies beyond 3σ of what is known is not named.

Known quantities are the catalogue's parameters in display units (``c`` Pa, ``phi`` deg,
``mass_scale``, ``slope_offset`` deg, ``heading_offset`` deg, ``radius_scale``, …), and two
physical ones: ``mass_kg`` (the rover's weighed mass: ``mass_scale`` = m / the rover set's) and
``radius_m`` (the wheel's measured radius: ``radius_scale`` = r / the dataset's ``[wheel]
radius_m``). A commanded slope known to 0.2° is ``slope_offset=0+-0.2``."""

from __future__ import annotations

import contextlib
import math
import re


from ..errors import MoonrakerError
from .catalogue import CATALOGUE, PARAMS, param_range
from .fitting import fit_causes
from .selection import DELTA_BIC_CONFOUNDED

CONTRADICTS_SIGMA = 3.0   # a fitted value this many σ of the prior from the known one contradicts it
PHYSICAL = {"mass_kg": ("mass_scale", "kg", "the rover's mass (weighed)"),
            "radius_m": ("radius_scale", "m", "the wheel's radius (measured)")}
_ITEM = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([-+0-9.eE]+)\s*(?:\+-|±|\+/-)\s*([-+0-9.eE]+)\s*$")


def parse_known(text: str) -> dict:
    """``--known`` as given, ``NAME=VALUE+-SD[,NAME=VALUE+-SD…]``, as {name: (value, sd)}; a
    malformed item is refused naming it and the form allowed."""
    out = {}
    for item in (s for s in str(text).split(",") if s.strip()):
        m = _ITEM.match(item)
        if not m:
            raise MoonrakerError(f"--known {item.strip()!r}: give NAME=VALUE+-SD, e.g. mass_kg=12.2+-0.1 (several "
                                 "separated by commas)")
        if m.group(1) in out:
            raise MoonrakerError(f"--known {m.group(1)}: given twice; give each known quantity once")
        try:
            out[m.group(1)] = (float(m.group(2)), float(m.group(3)))
        except ValueError:
            raise MoonrakerError(f"--known {item.strip()!r}: VALUE and SD must be numbers") from None
    return out


def priors_of(known: dict, problem, where="--known") -> dict:
    """The known quantities ({name: (value, sd)} in display units) as priors of the causes'
    parameters, {param: (μ, σ)} in SI. Refused by name: a quantity that is no cause parameter nor
    one of PHYSICAL, one whose cause does not apply to these data, an SD ≤ 0 or a value that is
    not finite; a known value outside the cause's range is refused too (the fit could not reach it)."""
    out = {}
    for name, pair in (known or {}).items():
        try:
            value, sd = (float(x) for x in pair)
        except (TypeError, ValueError):
            raise MoonrakerError(f"{where} {name} = {pair!r}: give [value, sd] (two numbers)") from None
        if not (math.isfinite(value) and math.isfinite(sd)) or sd <= 0.0:
            raise MoonrakerError(f"{where} {name} = {value:g} ± {sd:g}: the value must be finite and its SD > 0")
        pname, mu, sig = _as_parameter(name, value, sd, problem, where)
        p = PARAMS[pname]
        lo, hi = param_range(p, problem.soil, getattr(problem.data, "wheel", None))
        if not lo <= mu <= hi:
            raise MoonrakerError(f"{where} {name} = {value:g}: outside what the cause {_cause_of(pname)} can fit "
                                 f"([{lo * p.display:g}, {hi * p.display:g}] {p.display_unit or p.unit})")
        if pname in out:  # mass_kg and mass_scale, or one name twice: which would be meant?
            raise MoonrakerError(f"{where} {name}: {pname} is given twice; give each known quantity once")
        out[pname] = (mu, sig)
    return out


def _as_parameter(name, value, sd, problem, where):
    """(parameter, μ, σ) in SI of a known quantity, refused where these data have no such cause."""
    if name in PHYSICAL:
        pname, unit, what = PHYSICAL[name]
        ref = _reference(pname, problem)
        if ref is None:
            raise MoonrakerError(f"{where} {name}: {what} is a quantity of "
                                 f"{'traverses' if pname == 'mass_scale' else 'one-wheel data'}, not of these data")
        return pname, value / ref, sd / ref
    if name not in PARAMS:
        raise MoonrakerError(f"{where} {name!r}: not a known quantity; allowed: {', '.join(PHYSICAL)} or a cause's "
                             f"parameter ({', '.join(PARAMS)})")
    cause = CATALOGUE[_cause_of(name)]
    if problem.kind not in cause.applies:
        raise MoonrakerError(f"{where} {name}: the cause {cause.name} does not apply to {problem.kind.replace('_', '-')} "
                             "data")
    p = PARAMS[name]
    return name, value / p.display, sd / p.display


def _reference(pname, problem):
    """What a physical quantity is a scale of: the rover set's total mass, the dataset's radius."""
    if pname == "mass_scale" and problem.kind == "traverse":
        v = problem.rover.values
        return v.total_mass if v.has_masses else None
    if pname == "radius_scale" and problem.kind == "one_wheel":
        return problem.data.wheel.values.r
    return None


def _cause_of(pname) -> str:
    return next(c.name for c in CATALOGUE.values() if any(p.name == pname for p in c.params))


@contextlib.contextmanager
def without_priors(problem):
    """The problem fitted on its data alone for a while (what the knowledge changed)."""
    kept = getattr(problem, "priors", None)
    problem.priors = {}
    try:
        yield problem
    finally:
        problem.priors = kept


def knowledge(problem, final, singles, found, say=lambda m: None) -> dict:
    """What the knowledge did: ``decided``, the candidates the data alone would have left equivalent
    to the last cause of ``final`` (ΔBIC < 6) that the priors ruled out, each with its ΔBIC with
    and without them and the known quantities behind it; ``contradicted``, the causes of ``final``
    fitted beyond CONTRADICTS_SIGMA of a prior (removed from ``found.identifiable``: not named);
    ``known``, the priors in display units. Empty without priors."""
    priors = getattr(problem, "priors", None) or {}
    if not priors:
        return {}
    known = {k: {"value": mu * PARAMS[k].display, "sd": sig * PARAMS[k].display,
                 "unit": PARAMS[k].display_unit or PARAMS[k].unit} for k, (mu, sig) in priors.items()}
    if final is None or not final.causes:
        return {"known": known, "decided": [], "contradicted": []}
    contradicted = []
    for c in final.causes:
        for p in c.params:
            if p.name in priors:
                mu, sig = priors[p.name]
                z = (final.values[p.name] - mu) / sig
                if abs(z) > CONTRADICTS_SIGMA:
                    contradicted.append({"cause": c.name, "param": p.name, "fitted": final.values[p.name] * p.display,
                                         "known": mu * p.display, "sd": sig * p.display, "sigma": float(z)})
    found.identifiable = [n for n in found.identifiable if n not in {x["cause"] for x in contradicted}]
    decided = _decided(problem, final, singles, found, priors, say)
    return {"known": known, "decided": decided, "contradicted": contradicted}


def _decided(problem, final, singles, found, priors, say) -> list:
    """The candidates with a prior that the data alone leave within ΔBIC 6 of ``final``'s last
    cause in its place but the priors put beyond it (each refitted on the data alone)."""
    rest, last = list(final.causes[:-1]), final.causes[-1]
    equivalent = {f.causes[-1].name for f in found.equivalents}
    start = {k: v for k, v in final.values.items() if k not in {p.name for p in last.params}}
    out = []
    for f in singles:
        c = f.causes[0]
        if c in final.causes or c.name in equivalent or not any(p.name in priors for p in c.params):
            continue
        with without_priors(problem):
            alone = fit_causes(problem, rest + [c], start={**start, **f.values})
        say(f"  knowledge: {c.name} on the data alone: ΔBIC {alone.bic - final.bic:+.1f} against the set")
        if alone.bic - final.bic < DELTA_BIC_CONFOUNDED:
            with_p = fit_causes(problem, rest + [c], start=alone.values) if rest else f
            out.append({"cause": c.name, "known": [k for k in (p.name for p in c.params) if k in priors],
                        "delta_bic_without": alone.bic - final.bic, "delta_bic_with": with_p.bic - final.bic,
                        "fitted_without": {p.name: alone.values[p.name] * p.display for p in c.params}})
    return out


def knowledge_lines(result: dict) -> list[str]:
    """The words on what the knowledge did, for the summary and the report."""
    kn = result.get("knowledge") or {}
    lines = ["priors: " + ", ".join(f"{k} = {v['value']:.4g} ± {v['sd']:.2g}" + ("" if v["unit"] == "1" else f" {v['unit']}")
                                    for k, v in kn["known"].items())] if kn.get("known") else []
    for d in kn.get("decided", []):
        known = ", ".join(f"{k} = {kn['known'][k]['value']:.4g} ± {kn['known'][k]['sd']:.2g}" for k in d["known"])
        lines.append(f"the known {known} decided against {d['cause']} (on the data alone ΔBIC "
                     f"{d['delta_bic_without']:+.1f}, an equivalent; with it {d['delta_bic_with']:+.1f})")
    for c in kn.get("contradicted", []):
        lines.append(f"{c['cause']} is not named: its fitted {c['param']} = {c['fitted']:.4g} contradicts the known "
                     f"{c['known']:.4g} ± {c['sd']:.2g} ({c['sigma']:+.1f}σ)")
    return lines


def known_priors(known, data, problem) -> dict:
    """The priors of a diagnosis: the data's own ``[known]`` table (``data.known``) with ``known``
    (a dict, or ``--known``'s text: :func:`parse_known`) over it, as :func:`priors_of` makes them."""
    given = parse_known(known) if isinstance(known, str) else dict(known or {})
    own = dict(getattr(data, "known", None) or {})
    return {**priors_of(own, problem, where=f"{data.name}: [known]"), **priors_of(given, problem)}


def knowledge_verdict(verdict: str, kn: dict) -> str:
    """The verdict with the causes the knowledge contradicts (not named)."""
    bad = (kn or {}).get("contradicted") or []
    if not bad:
        return verdict
    return ("not named, as the fit contradicts what is known: " + ", ".join(
        f"{c['cause']} ({c['param']} {c['fitted']:.4g} against the known {c['known']:.4g} ± {c['sd']:.2g}, "
        f"{abs(c['sigma']):.1f}σ)" for c in bad) + f"; the fit: {verdict}")
