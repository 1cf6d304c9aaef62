"""What the data cannot tell apart: after the final fit, the causes whose parameters trade off
(|ρ| ≥ RHO_CONFOUNDED), whose profile is flat within the noise, or which another candidate
replaces about as well (the equivalent explanations of the last cause added: ΔBIC within
DELTA_BIC_EQUIVALENT); which causes are therefore identifiable, and the verdict's words for it.

A cause is *named* only where it is identifiable. Two explanations that act on the data through
the same quantity (a lighter rover and a stiffer soil through W/k; cohesion and friction angle
over a narrow load range through c + σ tan φ at one σ; a slope and a heading offset on one
heading) fit equally well, and which of them a search takes first is chance, not evidence."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .catalogue import apply_causes
from .fitting import Fit, PenalisedNoise, fit_causes, z_space
from .linearised import can_screen, held_chi2, neighbour_start, refine, screen
from .selection import DELTA_BIC_CONFOUNDED, DELTA_BIC_SIGNIFICANT, OWN_RESIDUALS, SHORT_FIT_FTOL, cross_validate_fit, \
    fit_from

RHO_CONFOUNDED = 0.9              # |ρ| of two causes' parameters at or beyond which they are confounded
DELTA_BIC_EQUIVALENT = DELTA_BIC_CONFOUNDED  # a replacement of the last cause within this ΔBIC is equivalent
FLAT_SHARE = 0.5                  # a parameter whose ±1σ spans this share of its range has a flat profile


@dataclasses.dataclass
class Identifiability:
    """What :func:`identifiability` found: ``pairs`` of the final set's causes that trade off,
    ``flat`` parameters, the ``equivalents`` of the last cause (each a fit of the set with it
    replaced), ``within`` parameter pairs of one cause that trade off, the causes that are
    ``identifiable``, per pair the set refitted ``without`` the one of it whose absence costs
    least (:func:`without_one`), and where cheap the parameters' ``profiles``."""

    pairs: list
    flat: list
    equivalents: list
    within: list
    identifiable: list
    without: list = dataclasses.field(default_factory=list)  # per pair: the set refitted without one of it
    profiles: dict = dataclasses.field(default_factory=dict)  # where cheap, each parameter's profile (profiles())


def identifiability(problem, final: Fit | None, singles, causes, say=lambda m: None) -> Identifiability:
    """The identifiability of the ``final`` fit's causes: their correlations, their flat
    parameters and the equivalent explanations of its last cause (``singles``: every cause fitted
    alone; ``causes``: the candidates). None fitted: nothing to say."""
    if final is None or not final.causes:
        return Identifiability([], [], [], [], [])
    pairs, within = correlated_pairs(final)
    prof = profiles(problem, final)
    flat = flat_parameters(problem, final, prof)
    equivalents = equivalent_explanations(problem, final, singles, causes, say)
    bad = {p["cause"] for p in pairs} | {p["name"] for p in pairs} | {f["cause"] for f in flat}
    if equivalents:
        bad.add(final.causes[-1].name)
    dropped = {}  # the set without each cause, refitted once however many pairs it is in
    without = [without_one(problem, final, p, dropped) for p in pairs]
    return Identifiability(pairs, flat, equivalents, within, [n for n in final.names if n not in bad], without, prof)


def without_one(problem, final: Fit, pair, dropped=None) -> Fit:
    """``final`` refitted without one of the two causes of a correlated ``pair`` (from the set's
    other values; screened from its fit and refined where it can be, as the searches refit a
    drop: :func:`selection.fit_from`): of the two, the fit with the lower BIC. Where it is within
    ΔBIC 10 of the set, the data do not need the cause left out; either way it is the explanation
    the separating run is to tell from the set's. ``dropped``: {cause name: fit without it},
    filled as they are made."""
    dropped = {} if dropped is None else dropped
    for name in (pair["cause"], pair["name"]):
        if name not in dropped:
            drop = next(c for c in final.causes if c.name == name)
            rest = tuple(c for c in final.causes if c is not drop)
            start = {k: v for k, v in final.values.items() if k not in {p.name for p in drop.params}}
            dropped[name] = fit_from(problem, rest, final) if can_screen(problem, final) else \
                fit_causes(problem, list(rest), start=start, max_nfev=40)
    return min((dropped[pair["cause"]], dropped[pair["name"]]), key=lambda f: f.bic)


def correlated_pairs(final: Fit) -> tuple[list, list]:
    """The parameter pairs of ``final`` with |ρ| ≥ RHO_CONFOUNDED: those of two causes (the causes
    are confounded) and those within one cause (its parameters trade off; the cause itself may
    still be needed), each ``{cause, name, param, partner_param, rho}``."""
    owner = [(c.name, p.name) for c in final.causes for p in c.params]
    rho = np.asarray(final.correlation, float) if final.correlation else np.eye(len(owner))
    pairs, within = [], []
    for i in range(len(owner)):
        for j in range(i + 1, len(owner)):
            if math.isfinite(rho[i, j]) and abs(rho[i, j]) >= RHO_CONFOUNDED:
                entry = {"cause": owner[i][0], "name": owner[j][0], "param": owner[i][1],
                         "partner_param": owner[j][1], "rho": float(rho[i, j])}
                (within if owner[i][0] == owner[j][0] else pairs).append(entry)
    return pairs, within


def flat_parameters(problem, final: Fit, profiles=None) -> list:
    """The parameters of ``final`` whose profile is flat within the noise: where ``profiles`` has
    one (:func:`profiles`), the share of the range over which it stays within Δχ² ≤ 1 of the
    optimum; else, linearised, twice the standard error (infinite where the parameter moves no
    residual) over the range, in the fit's coordinates (the log for a log parameter). Flat where
    that share is at least FLAT_SHARE. Each ``{cause, param, share, by}``."""
    out = []
    for c in final.causes:
        for p, span in zip(c.params, z_space(problem, [c])[1]):  # the range's width (of the log for a log parameter)
            prof = (profiles or {}).get(p.name)
            if prof is not None:
                share, by = prof["flat_share"], "profile"
            else:
                se, x = final.stderr[p.name], final.values[p.name]
                width = se / max(abs(x), 1e-12) if p.log else se  # d(log x) = dx / x
                share, by = (2.0 * width / span if math.isfinite(width) and span > 0 else math.inf), "linearised"
            if share >= FLAT_SHARE:
                out.append({"cause": c.name, "param": p.name, "share": share, "by": by})
    return out


PROFILE_POINTS = (0.1, 0.3, 0.5, 0.7, 0.9)  # where in its range (a share, the log for a log parameter) a profile is taken


def profiles(problem, final: Fit) -> dict:
    """The profile likelihood of each parameter of ``final`` where it is cheap (one-wheel data; a
    cause of one parameter): the parameter held at PROFILE_POINTS of its range, the other causes
    refitted (quickly from the set's fit where it can be screened, :func:`linearised.held_chi2`;
    else a short fit from its values), Δχ² against the optimum at each. ``flat_share``:
    the share of the range between the outermost points within Δχ² ≤ 1 (the fitted value
    included). {param: {"values", "delta_chi2", "flat_share"}} (values in display units)."""
    if problem.kind != "one_wheel":
        return {}
    out = {}
    for c in final.causes:
        if len(c.params) != 1 or c.name in OWN_RESIDUALS:
            continue
        p = c.params[0]
        _, _, z_of, values_of = z_space(problem, [c])
        others = [x for x in final.causes if x is not c]
        start = {k: v for k, v in final.values.items() if k != p.name}
        i = [q.name for x in final.causes for q in x.params].index(p.name)  # its column (z: a share of the range)
        zs, values, d = [], [], []
        for z in PROFILE_POINTS:
            v = values_of([z])[p.name]
            chi2 = held_chi2(problem, final, i, z) if can_screen(problem, final) else \
                fit_causes(HeldProblem(problem, c, v), others, start=start, max_nfev=15).chi2
            zs.append(z)
            values.append(v * p.display)
            d.append(chi2 - final.chi2)
        within = [z for z, dz in zip(zs, d) if dz <= 1.0] + [float(z_of(final.values)[0])]  # the fitted value's z
        out[p.name] = {"values": values, "delta_chi2": d, "flat_share": float(max(within) - min(within))}
    return out


class HeldProblem:
    """A problem with one cause's parameter held at a value (its soil or run overrides carry
    it), so that the other causes are fitted around it: a point of a profile likelihood."""

    def __init__(self, problem, cause, value):
        self.problem = problem
        self.soil, self.held_run = apply_causes(problem.soil, [cause], {cause.params[0].name: value})

    def predict(self, soil, run=None):
        return self.problem.predict(soil, {**self.held_run, **(run or {})})

    def __getattr__(self, name):  # everything else is the problem's own
        return getattr(self.problem, name)


def equivalent_explanations(problem, final: Fit, singles, causes, say=lambda m: None) -> list:
    """Every candidate that explains the data about as well as the ``final`` set's last cause
    when it replaces it (ΔBIC < DELTA_BIC_EQUIVALENT over the set), as fits of the set with it
    replaced, sorted by BIC. For a set of one these are the ``singles``; for more, each
    replacement is fitted from the set's other values (a short screening fit, the near ones
    converged). A cause that brings residuals of its own (the rig's load readings) is not
    compared: its BIC is on other residuals."""
    last = final.causes[-1]
    if last.name in OWN_RESIDUALS:
        return []
    if len(final.causes) == 1:
        near = [f for f in singles if f.causes[0] is not last and f.causes[0].name not in OWN_RESIDUALS
                and f.bic - final.bic < DELTA_BIC_EQUIVALENT]
    else:
        near = _replacements(problem, final, causes, say)
    for f in near:
        if f.cv_error is None:
            cross_validate_fit(problem, f)
    return sorted(near, key=lambda f: f.bic)


def _replacements(problem, final: Fit, causes, say) -> list:
    """The fits of ``final`` with its last cause replaced by each other candidate, those within
    DELTA_BIC_EQUIVALENT of it (the search's progress said as it goes)."""
    rest, last = list(final.causes[:-1]), final.causes[-1]
    start = {k: v for k, v in final.values.items() if k not in {p.name for p in last.params}}
    others = [c for c in causes if c not in final.causes and c.name not in OWN_RESIDUALS]
    t0, near = time.perf_counter(), []
    for k, c in enumerate(others, start=1):  # a short screening fit; the near ones converged
        f = _replaced(problem, final, rest + [c], start)
        if f.bic - final.bic < 4 * DELTA_BIC_EQUIVALENT and not isinstance(f, Fit):
            f = refine(problem, f)
        elif f.bic - final.bic < 4 * DELTA_BIC_EQUIVALENT:
            f = fit_causes(problem, rest + [c], start=f.values, max_nfev=40)
        say(f"  equivalents of {last.name}: [{k}/{len(others)}] {c.name}: ΔBIC {f.bic - final.bic:+.1f} "
            f"against the set, {time.perf_counter() - t0:.0f} s")
        if f.bic - final.bic < DELTA_BIC_EQUIVALENT:
            near.append(f)
    return near


def _replaced(problem, final: Fit, causes, start):
    """The set ``causes`` (``final`` with its last cause replaced) screened from ``final``'s fit
    (:func:`linearised.screen`: a BIC that is an upper bound) where it can be, else a short
    screening fit from ``start``."""
    if can_screen(problem, final):
        return screen(problem, final, causes)
    return fit_causes(problem, causes, start=start, max_nfev=8, ftol=SHORT_FIT_FTOL)


def joint_correlation(problem, final: Fit, alt: Fit) -> float | None:
    """The correlation the fit of the last cause of ``final`` together with the one ``alt`` put in
    its place would have, linearised at ``final``'s optimum (the other cause at its no-change
    value): how far the data can tell them apart when both are free. The largest |ρ| over their
    parameters, with its sign; None where either moves no residual."""
    last, other = final.causes[-1], alt.causes[-1]
    if not last.params or not other.params:
        return None
    causes = (*final.causes, other)
    params = [p for c in causes for p in c.params]
    # the final fit's own columns, the other cause's differenced (linearised.neighbour_start)
    J = neighbour_start(problem, final, causes)[2]
    if final.noise is not None:  # generalised least squares: the data's rows whitened, the priors' as they are
        J = PenalisedNoise(problem, J.shape[0] - final.n).whiten(J, final.noise)
    cov = np.linalg.pinv(J.T @ J)
    sd = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    n_last, n0 = len(last.params), len(params) - len(last.params) - len(other.params)
    best = None
    for i in range(n0, n0 + n_last):
        for j in range(len(params) - len(other.params), len(params)):
            rho = float(cov[i, j] / (sd[i] * sd[j]))
            if math.isfinite(rho) and (best is None or abs(rho) > abs(best)):
                best = rho
    return best


def confounded_entries(problem, final: Fit, found: Identifiability, separate) -> list:
    """``confounded_with`` as the result holds it, one entry per confounded pair: ``cause`` (of the
    final set), ``name`` (its partner), ``rho`` (their parameters' correlation; for an equivalent
    the linearised one of the two fitted together), ``delta_bic`` (an equivalent's BIC − the
    set's; for a correlated pair that of the set refitted ``without`` one of them), ``fitted`` (an
    equivalent's values, display units), ``how`` (``equivalent`` or ``correlated``) and
    ``separate_by`` (``separate(a, b)``: the run or measurement that would separate the two
    explanations)."""
    out = []
    last = final.causes[-1].name if final is not None and final.causes else None
    for f in found.equivalents:
        out.append({"cause": last, "name": f.causes[-1].name, "how": "equivalent",
                    "rho": joint_correlation(problem, final, f), "delta_bic": f.bic - final.bic,
                    "fitted": {k: v["value"] for k, v in f.display().items() if k in
                               {p.name for p in f.causes[-1].params}},
                    "chi2_per_dof": f.reduced_chi2, "held_out_error": f.cv_error, "separate_by": separate(final, f)})
    for p, alt in zip(found.pairs, found.without):
        left_out = next(n for n in final.names if n not in alt.names)
        out.append({**p, "how": "correlated", "without": left_out, "delta_bic": alt.bic - final.bic,
                    "separate_by": separate(final, alt)})
    return out


def verdict_words(final: Fit, found: Identifiability, verdict: str) -> str:
    """The verdict with what the data cannot separate: the identifiable causes named, each
    confounded group said as one, e.g. "cohesion, plus one of {slope_offset, heading_offset},
    explains the data to within noise (χ²/dof = 1.02): these data cannot separate them"."""
    if final is None or not (found.pairs or found.flat or found.equivalents):
        return verdict
    groups = []
    if found.equivalents:
        groups.append("one of {" + ", ".join([final.causes[-1].name] + [f.causes[-1].name for f in found.equivalents])
                      + "}")
    groups += [f"{p['cause']} and {p['name']} together (ρ = {p['rho']:+.2f}: the data set their combination, not each)"
               for p in found.pairs]
    groups += [f"{f['cause']} (its {f['param']} not set by the data: a flat profile)" for f in found.flat]
    desc = ", plus ".join([" + ".join(found.identifiable)] + groups) if found.identifiable else ", plus ".join(groups)
    prefix = " + ".join(final.names)
    if verdict.startswith(prefix):  # "A + B explains the data ..." said of what the data tell apart
        return desc + verdict[len(prefix):] + ": these data cannot separate them"
    return verdict + f"; of the causes fitted, {desc}: these data cannot separate them"


def identifiability_record(found: Identifiability, cause) -> dict:
    """The result's ``named`` (the identifiable causes of a verdict that names causes: none for
    ``none`` and ``unexplained``) and ``identifiability``: the causes that are identifiable, the
    parameter pairs that trade off (of two causes and within one), the flat parameters, the
    profiles taken and the thresholds used."""
    named = [] if cause in ("none", "unexplained") else list(found.identifiable)
    return {"named": named,
            "identifiability": {"identifiable": list(found.identifiable), "correlated": found.pairs + found.within,
                                "flat": found.flat, "profiles": found.profiles, "rho_confounded": RHO_CONFOUNDED,
                                "delta_bic_equivalent": DELTA_BIC_EQUIVALENT, "flat_share": FLAT_SHARE}}


def ambiguity(confounded) -> str | None:
    """The sentence a fitted set's record carries where the data cannot tell its causes from
    others (``confounded``: the result's ``confounded_with``), None where they can."""
    if not confounded:
        return None
    pairs = "; ".join(f"{c['cause']} with {c['name']}" + ("" if c.get("rho") is None else f" (ρ {c['rho']:+.2f})")
                      for c in confounded)
    return (f"confounded: {pairs}. These data cannot separate them: the fitted values are one explanation of "
            "several (the diagnosis names the run that would separate them)")


def confounding_lines(result: dict) -> list[str]:
    """The words on what the data cannot tell apart, a line per confounded pair (each with the
    run that would separate them), as the printed summary and ``report.md`` say them."""
    lines = []
    for c in result.get("confounded_with", []):
        rho = "" if c.get("rho") is None else f", ρ = {c['rho']:+.2f}"
        sep = (c.get("separate_by") or {}).get("sentence")
        if c["how"] == "equivalent":
            vals = ", ".join(f"{k} = {v:.4g}" for k, v in c["fitted"].items())
            head = (f"{c['name']} in place of {c['cause']} explains the data about as well (ΔBIC {c['delta_bic']:+.1f}"
                    f"{rho}{'; ' + vals if vals else ''})")
        else:
            head = (f"{c['cause']} and {c['name']} trade off ({c['param']} with {c['partner_param']}{rho}); without "
                    f"{c['without']} the rest explains the data with ΔBIC {c['delta_bic']:+.1f}"
                    + (" (it is not needed)" if c["delta_bic"] < DELTA_BIC_SIGNIFICANT else ""))
        lines.append(head + (f"; {sep}" if sep else ""))
    for p in (result.get("identifiability") or {}).get("correlated", []):
        if p["cause"] == p["name"]:
            lines.append(f"{p['param']} and {p['partner_param']} of {p['cause']} trade off (ρ = {p['rho']:+.2f}): the "
                         "data set their combination")
    for f in (result.get("identifiability") or {}).get("flat", []):
        how = "its profile stays within Δχ² ≤ 1 over" if f["by"] == "profile" else "its ±1σ spans"
        lines.append(f"{f['param']} of {f['cause']}: {how} {100 * min(f['share'], 9.99):.0f} % of its range "
                     "(a flat profile: the data do not set it)")
    return lines
