"""Which causes the data support: the decision rules (BIC, within noise), the held-out checks
(cross-validation by group) and the searches over cause sets (the singles, forward with a beam,
swaps, the backward check)."""

from __future__ import annotations

import math
import time

import numpy as np

from .catalogue import apply_causes
from .fitting import Fit, fit_causes

DELTA_BIC_SIGNIFICANT = 10.0
DELTA_BIC_CONFOUNDED = 6.0
# a traverse's screening fit of each single cause (a simulation of every run per evaluation) stops
# once a step lowers χ² by less than 0.2 % (about 4 at the noise level of four 30 s runs, 1800
# residuals); the leading screened fits, and where the best is significant every one within
# SCREEN_REFIT_BIC of it, are refitted to convergence, so that a cause confounded with the best
# (ΔBIC < 6) is not missed for an unconverged screen
SCREEN_FTOL = 2e-3
SCREEN_REFIT_BIC = 30.0
MAX_CAUSES = 3
MAX_CAUSES_CLI = 12  # the most causes `moonraker diagnose --max-causes` and cmu_report.py combine (run time)
MAX_BEAM = 8        # the most cause sets of each size the forward search keeps (`--beam`)
SWAP_ROUNDS = 3     # the most swaps the refinement after the forward search makes (`--swap`)
PRUNE_ROUNDS = 4    # the most causes the backward check after the search drops (`--prune`)
OWN_RESIDUALS = {"rig_load"}  # causes that bring residuals of their own (the rig's load readings)


def within_noise(chi2, dof) -> bool:
    """χ² consistent with the stated noise: χ²/dof ≤ 1 + 3 √(2/dof) (3σ of the χ² distribution)."""
    dof = max(dof, 1)
    return chi2 / dof <= 1.0 + 3.0 * math.sqrt(2.0 / dof)


def significant_over(base: Fit, f: Fit) -> bool:
    """Whether ``f`` is strong evidence over the ``base`` model (ΔBIC ≥ DELTA_BIC_SIGNIFICANT) and
    the base leaves something to explain (beyond noise): where the base model is already within
    the noise, a BIC gain is the residuals' correlation taken for evidence."""
    return base.bic - f.bic >= DELTA_BIC_SIGNIFICANT and not within_noise(base.chi2, base.n)


# --- held out ---------------------------------------------------------------------------------
def cross_validate(problem, causes, fit: Fit, predictions=False):
    """Held-out error: fit on all groups but one, predict the left-out group. With
    ``predictions`` also the held-out predictions assembled from the folds (:func:`assembled_predictions`)."""
    label, g = problem.groups
    levels = np.unique(g)
    chi2 = 0.0
    held = []
    for lev in levels:
        test = g == lev
        train = ~test
        f = fit_causes(problem, causes, mask=train, start=fit.values, max_nfev=25) if causes else fit
        soil, run = apply_causes(problem.soil, causes, f.values)
        pred = problem.predict(soil, run)
        r = problem.held_out_residuals(pred, test) if hasattr(problem, "held_out_residuals") else \
            problem.residuals(pred, test)
        chi2 += float(r @ r)
        held.append((test, pred))
    pred = assembled_predictions(held, problem)
    err = held_out_error(problem, held, pred)
    if predictions:
        return err, chi2, pred
    return err, chi2


def cross_validate_fit(problem, f: Fit) -> None:
    """Cross-validate ``f``'s causes and keep the held-out error, χ² and model error on it."""
    err, chi2, pred = cross_validate(problem, list(f.causes), f, predictions=True)
    f.cv_error, f.cv_chi2, f.cv_model_error, f.cv_pred = err["error"], chi2, err["model_error"], pred
    f.cv_errors = err


def helps_held_out(f: Fit, error, chi2, strict=True) -> bool:
    """Whether the cross-validated fit ``f`` helps on held-out data against a reference held-out
    force error ``error`` and χ² ``chi2``: a lower force error (with ``strict=False``, not a
    higher one), or, for a cause that moves no force (the sinkage gauge's offset), the same force
    error with a lower held-out χ²."""
    if f.cv_error < error or (not strict and f.cv_error <= error):
        return True
    return f.cv_error <= error and chi2 is not None and f.cv_chi2 < chi2


def held_out_chi2(problem, pred) -> float:
    """The held-out χ² of a prediction made without fitting (the base model's): its residuals
    group by group, as :func:`cross_validate` sums them."""
    label, g = problem.groups
    of = getattr(problem, "held_out_residuals", problem.residuals)
    return float(sum(r @ r for r in (of(pred, g == lev) for lev in np.unique(g))))


def assembled_predictions(held, problem=None):
    """Held-out predictions from the folds ``held`` ((test mask, prediction) each): one-wheel
    outputs row by row from the fold that held each row out, or (a traverse ``problem``, whose
    masks are over its samples, ``problem.groups`` the run of each) its runs each from the fold
    that held it out."""
    if problem is not None and problem.kind != "one_wheel":
        runs = [None] * len(problem.data.runs)
        for test, pred in held:
            for i in np.unique(problem.groups[1][test]):
                runs[int(i)] = pred[int(i)]
        return runs
    assembled = {}
    for test, pred in held:
        for k, v in pred.items():
            if k.startswith("static_"):  # not per row (the static tests): never held out
                continue
            arr = assembled.setdefault(k, np.zeros_like(v, dtype=float))
            arr[test] = v[test]
    return assembled


def held_out_error(problem, held, assembled):
    """The held-out error of the folds ``held``: of the ``assembled`` predictions for one-wheel
    data, the mean of the runs' side-slip errors for traverses."""
    if problem.kind == "one_wheel":
        return problem.errors(assembled)
    per = []
    for test, pred in held:
        per.extend(problem.errors(pred, test)["side_slip_error_over_distance"])
    return {"side_slip_error_over_distance": per, "error": float(np.mean(per)), "model_error": float(np.mean(per))}


# --- the searches ----------------------------------------------------------------------------
def fit_singles(problem, causes, base: Fit, beam, say) -> list[Fit]:
    """Every cause fitted alone, in BIC order; the leading ones cross-validated (every single a
    path of the search may start from), and each one's errors after it. For traverses (a
    simulation per evaluation) a short screening fit ranks them and the leading ones are refitted
    to convergence."""
    screen = problem.kind == "traverse"
    singles, t0 = [], time.perf_counter()
    for i, c in enumerate(causes, start=1):
        f = fit_causes(problem, [c], max_nfev=8, ftol=SCREEN_FTOL) if screen else fit_causes(problem, [c])
        singles.append(f)
        say(f"  [{i}/{len(causes)}] {c.name}: ΔBIC {base.bic - f.bic:+.1f}, χ²/dof {f.reduced_chi2:.2f}, "
            f"{time.perf_counter() - t0:.0f} s")
    singles.sort(key=lambda f: f.bic)
    if screen:  # the leading screened fits (every single a path may start from, and any near the best)
        # refitted to convergence
        near = sum(f.bic - singles[0].bic < SCREEN_REFIT_BIC for f in singles)
        n_lead = max(3, beam, near if base.bic - singles[0].bic >= DELTA_BIC_SIGNIFICANT else 0)
        lead = []
        for i, f in enumerate(singles[:n_lead], start=1):
            lead.append(fit_causes(problem, list(f.causes), start=f.values, max_nfev=40))
            say(f"  converged [{i}/{n_lead}] {f.names[0]}: ΔBIC {base.bic - lead[-1].bic:+.1f}, "
                f"{time.perf_counter() - t0:.0f} s")
        singles = sorted(lead + singles[n_lead:], key=lambda f: f.bic)
    # cross-validate the leading candidates, every single a path of the search may start from included
    n_cv = min(len(singles), max(beam, 2 if screen else 4))
    for i, f in enumerate(singles[:n_cv], start=1):
        cross_validate_fit(problem, f)
        say(f"  held out [{i}/{n_cv}] {f.names[0]}: error {f.cv_error:.4f}, {time.perf_counter() - t0:.0f} s")
    for f in singles:
        soil, run = apply_causes(problem.soil, list(f.causes), f.values)
        f.error_after = problem.errors(problem.predict(soil, run))
    return singles


def _set_of(f: Fit) -> frozenset:
    return frozenset(f.names)


def forward_search(problem, causes, singles, base, max_causes, beam, say, tick=None):
    """Forward selection with a beam: the ``beam`` best cause sets of each size are extended by
    every other cause, each extension fitted from its parent's values. An extension is accepted
    when its ΔBIC over its parent is significant and it lowers the parent's held-out error; each
    parent contributes one new set, the first of its three best new extensions by BIC that passes
    (a set another parent already gave is not counted). A set reached from two parents is fitted
    from both starts and kept with the lower χ², tested against each parent as its own. With
    ``beam`` = 1 this is plain greedy forward selection, which follows one path and can end in a
    worse optimum than a path that took another cause first.
    The singles in ``singles[:beam]`` must be cross-validated; ``say`` is told each set accepted,
    ``tick`` each extension fitted (candidate k of n, elapsed). Returns (final fit, selection path:
    the final set's ancestors from its root single), or (None, []) when no single is significant."""
    frontier = [f for f in singles[:beam] if base.bic - f.bic >= DELTA_BIC_SIGNIFICANT]
    parent = {_set_of(f): None for f in frontier}  # set → the fit it was extended from
    accepted = list(frontier)
    size = 1
    while size < max_causes and frontier:
        fits, own = _extensions(problem, causes, frontier, tick or (lambda m: None))
        children = _children(problem, frontier, fits, own, parent, tick or (lambda m: None))
        frontier = sorted(children.values(), key=lambda f: f.bic)[:beam]
        for f in frontier:
            say(f"  + {' + '.join(f.names)}: ΔBIC {parent[_set_of(f)].bic - f.bic:+.1f}, χ²/dof {f.reduced_chi2:.2f}")
        accepted += frontier
        size += 1
    if not accepted:
        return None, []
    final = min(accepted, key=lambda f: f.bic)
    path = [final]
    while parent[_set_of(path[-1])] is not None:
        path.append(parent[_set_of(path[-1])])
    return final, path[::-1]


def _extensions(problem, causes, frontier, tick):
    """Every extension of every parent in ``frontier`` by one cause, fitted from the parent's
    values; each set kept once with its lowest-χ² fit (a set reached from two parents is fitted
    from two starts); each fit told to ``tick`` as it ends (candidate k of n, elapsed). Returns
    ({set: fit}, per parent the sets of its extensions)."""
    fits, own = {}, []
    todo = [(cur, c) for cur in frontier for c in causes if c not in cur.causes]
    t0, k = time.perf_counter(), 0
    for cur in frontier:
        keys = []
        for c in causes:
            if c in cur.causes:
                continue
            f = fit_causes(problem, list(cur.causes) + [c], start=cur.values)
            k += 1
            tick(f"  extend [{k}/{len(todo)}] {' + '.join(f.names)}: ΔBIC {cur.bic - f.bic:+.1f} over "
                f"{' + '.join(cur.names)}, {time.perf_counter() - t0:.0f} s")
            keys.append(_set_of(f))
            if _set_of(f) not in fits or f.chi2 < fits[_set_of(f)].chi2 * (1.0 - 1e-6):
                fits[_set_of(f)] = f
        own.append(keys)
    return fits, own


def _children(problem, frontier, fits, own, parent, tick) -> dict:
    """Each parent's one accepted extension: the first of its three best new sets by BIC that is
    significant over it and helps held out (:func:`helps_held_out`); ``parent`` records it; each
    held-out check told to ``tick``."""
    children = {}
    for cur, keys in zip(frontier, own):
        tried = 0
        for k in sorted(keys, key=lambda k: fits[k].bic):
            f = fits[k]
            if cur.bic - f.bic < DELTA_BIC_SIGNIFICANT or tried == 3:
                break
            if k in children:
                continue  # another parent's set already: this parent tries its next
            tried += 1
            if f.cv_error is None:
                cross_validate_fit(problem, f)
                tick(f"  held out {' + '.join(f.names)}: error {f.cv_error:.4f}")
            if cur.cv_error is None or helps_held_out(f, cur.cv_error, cur.cv_chi2):
                children[k] = f
                parent[k] = cur
                break
    return children


def swap_refine(problem, causes, final, say, rounds=SWAP_ROUNDS, tick=None):
    """Swap refinement of the forward search's final set: each of its causes replaced in turn by
    each cause outside it, fitted from the set's values without the replaced cause's. Of the
    three best swaps by BIC, the first that lowers BIC by DELTA_BIC_SIGNIFICANT and does not raise
    the held-out error is made; repeated until none passes (at most ``rounds``). The forward
    search commits to each cause it adds, so a cause taken early for want of a better partner
    stays; a swap can take it out. A cause that brings residuals of its own (``rig_load``: the
    readings) is neither swapped in nor out, so that every set compared is scored on the same
    residuals. Returns (final fit, the swaps made: ``out``, ``in``, ``delta_bic``,
    ``held_out_error``); ``tick``: told each candidate swap as it is fitted."""
    cur, made = final, []
    for _ in range(rounds):
        tried = []
        n_try = sum(c_out.name not in OWN_RESIDUALS for c_out in cur.causes) * \
            sum(c not in cur.causes and c.name not in OWN_RESIDUALS for c in causes)
        for i, c_out in enumerate(cur.causes):
            if c_out.name in OWN_RESIDUALS:
                continue
            start = {k: v for k, v in cur.values.items() if k not in {p.name for p in c_out.params}}
            for c_in in causes:
                if c_in in cur.causes or c_in.name in OWN_RESIDUALS:
                    continue
                new = list(cur.causes)
                new[i] = c_in
                tried.append((fit_causes(problem, new, start=start), c_out, c_in))
                if tick:
                    tick(f"  swap [{len(tried)}/{n_try}] {c_out.name} → {c_in.name}: "
                         f"ΔBIC {cur.bic - tried[-1][0].bic:+.1f}")
        tried.sort(key=lambda t: t[0].bic)
        if cur.cv_error is None:
            cross_validate_fit(problem, cur)
        step = None
        for f, c_out, c_in in tried[:3]:
            if cur.bic - f.bic < DELTA_BIC_SIGNIFICANT:
                break
            cross_validate_fit(problem, f)
            if f.cv_error <= cur.cv_error:
                step = (f, c_out, c_in)
                break
        if step is None:
            break
        f, c_out, c_in = step
        say(f"  swap {c_out.name} → {c_in.name}: ΔBIC {cur.bic - f.bic:+.1f}, χ²/dof {f.reduced_chi2:.2f}, "
            f"held out {cur.cv_error:.4f} → {f.cv_error:.4f}")
        made.append({"out": c_out.name, "in": c_in.name, "delta_bic": cur.bic - f.bic, "held_out_error": f.cv_error})
        cur = f
    return cur, made


def prune(problem, final, say, rounds=PRUNE_ROUNDS):
    """Backward check of the final set: each cause dropped in turn, the others refitted from the
    set's values. A cause stays on the terms the forward search took it on: without it the set is
    worse by ΔBIC ≥ DELTA_BIC_SIGNIFICANT and predicts held-out data worse (:func:`helps_held_out`).
    The search checked each cause only against the set it joined; causes taken after it can carry
    its part, and then it only adds parameters the data do not set. A cause that is not
    significant goes first (the one whose removal leaves the lowest BIC; no cross-validation is
    needed for it), else of those that do not help held out the one whose removal leaves the
    lowest held-out error; the smaller set is checked again (at most ``rounds`` drops).
    ``rig_load``, which brings residuals of its own (the readings), is not dropped, so that the
    sets compared are scored on the same residuals; a single cause is not (the search's
    significance test is its own). Returns (final fit, the drops: ``out``, ``delta_bic`` (BIC
    without it − with it), ``held_out_error`` without it and ``held_out_error_before``)."""
    cur, made = final, []
    for _ in range(rounds):
        if len(cur.causes) < 2:
            break
        without = []
        for c in cur.causes:
            if c.name not in OWN_RESIDUALS:
                start = {k: v for k, v in cur.values.items() if k not in {p.name for p in c.params}}
                without.append((fit_causes(problem, [x for x in cur.causes if x is not c], start=start), c))
        if cur.cv_error is None:
            cross_validate_fit(problem, cur)
        weak = [t for t in without if t[0].bic - cur.bic < DELTA_BIC_SIGNIFICANT]
        if weak:
            f, c = min(weak, key=lambda t: t[0].bic)
            cross_validate_fit(problem, f)
        else:
            for f, _ in without:
                cross_validate_fit(problem, f)
            weak = [t for t in without if not helps_held_out(cur, t[0].cv_error, t[0].cv_chi2)]
            if not weak:
                break
            f, c = min(weak, key=lambda t: (t[0].cv_error, t[0].bic))
        say(f"  drop {c.name}: ΔBIC {f.bic - cur.bic:+.1f} without it, held out {cur.cv_error:.4f} → {f.cv_error:.4f}")
        made.append({"out": c.name, "delta_bic": f.bic - cur.bic, "held_out_error": f.cv_error,
                     "held_out_error_before": cur.cv_error})
        cur = f
    return cur, made
