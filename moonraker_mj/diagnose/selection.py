"""Which causes the data support: the decision rules (BIC, within noise), the held-out checks
(cross-validation by group) and the searches over cause sets (the singles, forward with a beam,
swaps, the backward check)."""

from __future__ import annotations

import math
import time

import numpy as np

from .catalogue import apply_causes
from .fitting import Fit, fit_causes
from .linearised import Screened, can_quick_fold, can_screen, quick_folds, refine, screen
from .table_steps import can_descend, refit_fold, screen_single
from .traverse_screen import can_step, fold_values, screen_causes

DELTA_BIC_SIGNIFICANT = 10.0
DELTA_BIC_CONFOUNDED = 6.0
# a traverse's single causes are screened by one Gauss–Newton step each (traverse_screen); the
# leading screened fits, and where the best is significant every one within SCREEN_REFIT_BIC of
# it, are fitted to convergence, so that a cause confounded with the best (ΔBIC < 6) is not missed
# for a screen that understates it
SCREEN_REFIT_BIC = 30.0
# a short fit (8 evaluations to this tolerance) screens what a simulation per evaluation makes
# dear and no linearised screen covers (a summary table's single causes, a traverse's with priors,
# a confounding check's replacements there); the leading ones are then refitted to convergence
SHORT_FIT_FTOL = 2e-3
MAX_BEAM = 8        # the most cause sets of each size the forward search keeps (`--beam`)
SWAP_ROUNDS = 3     # the most swaps the refinement after the forward search makes (`--swap`)
PRUNE_ROUNDS = 4    # the most causes the backward check after the search drops (`--prune`)
PRUNE_CHECKS = 4    # ... of the causes the set needs least (screened), the ones refitted and held out each round
# a held-out fold's fit starts from the full fit's values and may evaluate the residuals this often:
# on the CMU rows 10 give the held-out error of 25 to 0.0004 of the load (0.0557 and 0.0502 W
# unchanged, 4–12 causes) at half the cost; a traverse's or a table of runs' (every evaluation
# simulating every run) 25, as before the one-wheel folds were cut
FOLD_NFEV = {"one_wheel": 10, "traverse": 25, "summary": 25}
OWN_RESIDUALS = {"rig_load"}  # causes that bring residuals of their own (the rig's load readings)
# a forward step or a swap screens every neighbour set (:func:`linearised.screen`) and fits this many
# of them, the best screened, to convergence (per parent; the others are ranked by their screening)
SCREEN_FITS = 4
SAME_ERROR = 0.005  # held-out force errors within 0.5 % of each other are the same (helps_held_out)
TRIES = 3  # a parent of the forward search tries at most this many of its extensions that fail held out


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
        if not causes:
            values = fit.values
        elif can_step(problem) and fit.jac is not None:  # one Gauss–Newton step from the fit
            values = fold_values(problem, causes, fit, train)
        elif can_descend(problem) and fit.jac is not None:  # a table of runs: bounded steps from the fit
            values = refit_fold(problem, causes, fit, train)
        else:
            values = fit_causes(problem, causes, mask=train, start=fit.values,
                                max_nfev=FOLD_NFEV[problem.kind]).values
        soil, run = apply_causes(problem.soil, causes, values)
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


def cross_validate_fit(problem, f: Fit, quick=False) -> None:
    """Cross-validate ``f``'s causes and keep the held-out error, χ² and model error on it; with
    ``quick``, where the fit allows it (:func:`linearised.can_quick_fold`), by quick folds
    (:func:`linearised.quick_folds`: what the searches decide by) instead of folds fitted to
    convergence (what a diagnosis reports for its final set)."""
    if quick and can_quick_fold(problem, f):
        held, chi2 = quick_folds(problem, f)
        pred = assembled_predictions(held, problem)
        err = held_out_error(problem, held, pred)
    else:
        err, chi2, pred = cross_validate(problem, list(f.causes), f, predictions=True)
    f.cv_error, f.cv_chi2, f.cv_model_error, f.cv_pred = err["error"], chi2, err["model_error"], pred
    f.cv_errors, f.cv_quick = err, bool(quick and can_quick_fold(problem, f))


def searched_held_out(problem, f: Fit) -> None:
    """``f`` held out as the searches compare sets: by quick folds where it allows them (its
    held-out error recomputed so where it was held out otherwise), else by folds fitted to
    convergence; kept where it was already held out so."""
    if f.cv_error is None or (not f.cv_quick and can_quick_fold(problem, f)):
        cross_validate_fit(problem, f, quick=True)


def helps_held_out(f: Fit, error, chi2, strict=True) -> bool:
    """Whether the cross-validated fit ``f`` helps on held-out data against a reference held-out
    force error ``error`` and χ² ``chi2``: a lower force error (with ``strict=False``, not a
    higher one), or, for a cause that moves no force (the sinkage gauge's offset) or hardly (the
    wheel's width at a given load), the same force error (within :data:`SAME_ERROR`) with a lower
    held-out χ²."""
    if f.cv_error < error or (not strict and f.cv_error <= error):
        return True
    return f.cv_error <= error * (1.0 + SAME_ERROR) and chi2 is not None and f.cv_chi2 < chi2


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
    simulation per evaluation) one Gauss–Newton step each ranks them, the causes the runs cannot
    move are left out (:func:`traverse_screen.screen_causes`), and the leading ones are fitted
    to convergence; for a table of runs Levenberg–Marquardt steps from the base model each
    (:func:`table_steps.screen_single`), with priors on a traverse a short fit each."""
    # a simulation per evaluation: each single screened (by one Gauss–Newton step where the
    # traverse's steps apply, by Levenberg–Marquardt steps for a table of runs, else by a short
    # fit), the leading ones then fitted to convergence
    dear = problem.kind in ("traverse", "summary")
    singles, t0 = [], time.perf_counter()
    if can_step(problem):
        singles = screen_causes(problem, causes, base, say, keep=max(2, beam))
    else:
        for i, c in enumerate(causes, start=1):
            f = screen_single(problem, c, base) if can_descend(problem) else \
                fit_causes(problem, [c], max_nfev=8, ftol=SHORT_FIT_FTOL) if dear else fit_causes(problem, [c])
            singles.append(f)
            say(f"  [{i}/{len(causes)}] {c.name}: ΔBIC {base.bic - f.bic:+.1f}, χ²/dof {f.reduced_chi2:.2f}, "
                f"{time.perf_counter() - t0:.0f} s")
    singles.sort(key=lambda f: f.bic)
    if dear and singles:  # the leading screened fits (every single a path may start from, and any near the
        # best) refitted to convergence
        near = sum(f.bic - singles[0].bic < SCREEN_REFIT_BIC for f in singles if f.screened != "prediction")
        n_lead = max(2, beam, near if base.bic - singles[0].bic >= DELTA_BIC_SIGNIFICANT else 0)
        lead = []
        for i, f in enumerate(singles[:n_lead], start=1):
            lead.append(fit_causes(problem, list(f.causes), start=f.values, max_nfev=40))
            say(f"  converged [{i}/{min(n_lead, len(singles))}] {f.names[0]}: ΔBIC {base.bic - lead[-1].bic:+.1f}, "
                f"{time.perf_counter() - t0:.0f} s")
        singles = sorted(lead + singles[n_lead:], key=lambda f: f.bic)
    # cross-validate the leading candidates, every single a path of the search may start from included
    n_cv = min(len(singles), max(beam, 2 if problem.kind == "traverse" else 4))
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
    every other cause. An extension is accepted when its ΔBIC over its parent is significant and it
    lowers the parent's held-out error; each parent contributes the first of its extensions that
    passes (:func:`_children`: tried best first, at most :data:`TRIES` that fail; a set another
    parent already gave is not counted), and where that leaves the beam short the parents give
    their next ones, so that a path that finds nothing more does not narrow the search (one did, at
    eight causes on the CMU rows, where the best extensions by BIC all did worse held out). A set
    reached from two parents is fitted from both starts and kept with the lower χ², tested against
    each parent as its own. With ``beam`` = 1 this is plain greedy forward selection, which follows
    one path and can end in a worse optimum than a path that took another cause first.
    The search starts from the significant sets among ``singles[:beam]`` (single causes, or a
    set found before: a search continued), which must be cross-validated. Returns (final fit: the
    lowest BIC reached, selection path: the final set's ancestors from its root), or (None, [])
    when no root is significant. ``say`` is told each set accepted, ``tick`` each candidate screened,
    fitted and held out (candidate k of n, the time elapsed: :func:`timed`)."""
    tell = timed(tick)
    frontier = [f for f in singles[:beam] if base.bic - f.bic >= DELTA_BIC_SIGNIFICANT]
    parent = {_set_of(f): None for f in frontier}  # set → the fit it was extended from
    accepted = list(frontier)
    size = min((len(f.causes) for f in frontier), default=max_causes)
    while size < max_causes and frontier:
        children = _children(problem, causes, frontier, parent, beam, tell)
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


def _children(problem, causes, frontier, parent, beam, tell=lambda m: None) -> dict:
    """The parents' accepted extensions by one cause, at most ``beam``, in rounds: in each, every
    parent tries its extensions best first (:func:`ranked_neighbours`), each fitted when its turn
    comes (:func:`fit_from`, from every parent in ``frontier`` it extends, the lower χ² kept), and
    takes the next that is significant over it and helps held out (:func:`helps_held_out`; a set
    another parent already took is passed over), giving up after :data:`TRIES` that fail in all;
    another round while the beam is short and a round added a set. ``parent`` records each child's
    parent; ``tell`` each candidate fitted and held out."""
    fits, children = {}, {}

    def fitted(cs, done, by):
        """The fit of ``cs``: from ``done`` (``by``'s fit of it or screening, :func:`fit_from`), and
        from every other parent's values."""
        key = frozenset(c.name for c in cs)
        if key not in fits:
            tried = [fit_from(problem, done, by)]
            tried += [fit_from(problem, [*p.causes, *(c for c in cs if c not in p.causes)], p)
                      for p in frontier if set(p.causes) < set(cs) and p is not by]
            fits[key] = min(tried, key=lambda f: f.chi2)
        return key, fits[key]

    queue = [ranked_neighbours(problem, cur, [cur.causes + (c,) for c in causes if c not in cur.causes], tell)
             for cur in frontier]
    n_of = [len(q) for q in queue]
    failed = [0] * len(frontier)
    for _ in range(beam):
        grown = False
        for i, cur in enumerate(frontier):
            while len(children) < beam and queue[i] and failed[i] < TRIES:
                cs, start = queue[i].pop(0)
                key, f = fitted(cs, start, cur)
                if not isinstance(start, Fit):  # a fit made now (a ranked fit was told as it ended)
                    tell(f"  extend [{n_of[i] - len(queue[i])}/{n_of[i]}] {_change(cur, f)}: ΔBIC {cur.bic - f.bic:+.1f}")
                if key in children:
                    continue  # another parent's set already: this parent tries its next
                if cur.bic - f.bic >= DELTA_BIC_SIGNIFICANT:
                    searched_held_out(problem, f)
                    searched_held_out(problem, cur)
                    tell(f"  held out {_change(cur, f)}: error {f.cv_error:.4f} against {cur.cv_error:.4f}")
                    if helps_held_out(f, cur.cv_error, cur.cv_chi2):
                        children[key], parent[key], grown = f, cur, True
                        break
                failed[i] += 1
        if not grown or len(children) >= beam:
            break
    return children


def ranked_neighbours(problem, parent: Fit, neighbours, tell=lambda m: None, label="extend") -> list:
    """The neighbour cause sets ``neighbours`` (tuples of causes) of the fitted set ``parent``, in
    the order to try them, as (causes, its screening or fit): by their screening's BIC
    (:func:`linearised.screen`) where ``parent`` can be screened (:func:`linearised.can_screen`),
    else by their fits' BIC (each fitted from ``parent``'s values). ``tell``: the screening, or
    each fit as it ends (``label`` [k/n])."""
    if can_screen(problem, parent):
        ranked = sorted((screen(problem, parent, n) for n in neighbours), key=lambda s: s.bic)
        if ranked:
            tell(f"  {label}: {len(ranked)} screened, the best {_change(parent, ranked[0])} "
                 f"(ΔBIC ≥ {parent.bic - ranked[0].bic:+.1f})")
        return [(s.causes, s) for s in ranked]
    fits = []
    for k, n in enumerate(neighbours, start=1):
        fits.append(fit_causes(problem, list(n), start=parent.values))
        tell(f"  {label} [{k}/{len(neighbours)}] {_change(parent, fits[-1])}: ΔBIC {parent.bic - fits[-1].bic:+.1f}")
    return [(f.causes, f) for f in sorted(fits, key=lambda f: f.bic)]


def _change(parent: Fit, f) -> str:
    """How the fit or screening ``f`` differs from its ``parent``, in words: ``A + B`` (the parent
    ``A`` of up to three causes extended by ``B``; a larger one: ``… + B``), ``− A`` (a drop),
    ``A → B`` (a swap)."""
    out = [c.name for c in parent.causes if c not in f.causes]
    new = [c.name for c in f.causes if c not in parent.causes]
    if out and new:
        return f"{', '.join(out)} → {', '.join(new)}"
    if out:
        return "− " + ", ".join(out)
    return " + ".join(parent.names if len(parent.causes) <= 3 else ["…"]) + " + " + " + ".join(new)


def timed(tick):
    """``tick`` (a progress callable, or None: nothing said) with the time elapsed since this call
    added to each line: a stage's progress, "candidate k of n, 12 s"."""
    if tick is None:
        return lambda m: None
    t0 = time.perf_counter()
    return lambda m: tick(f"{m}, {time.perf_counter() - t0:.0f} s")


def fit_from(problem, start, parent: Fit) -> Fit:
    """A neighbour set's fit from ``start``: a fit already (kept), a screening (refined:
    :func:`linearised.refine`), or the set's causes (screened from ``parent`` and refined where
    it can be screened, else fitted from ``parent``'s values)."""
    if isinstance(start, Fit):
        return start
    if not isinstance(start, Screened):
        if not can_screen(problem, parent):
            return fit_causes(problem, list(start), start=parent.values)
        start = screen(problem, parent, start)
    return refine(problem, start)


def fitted_neighbours(problem, parent: Fit, neighbours, n_fit=SCREEN_FITS, tell=lambda m: None,
                      label="candidate") -> list[Fit]:
    """The neighbour cause sets ``neighbours`` (tuples of causes) of the fitted set ``parent``
    fitted, each from ``parent``'s values (:func:`fit_from`): where there are more than ``n_fit``,
    only the ``n_fit`` best (:func:`ranked_neighbours`); ``tell``: each fit as it ends (``label``
    [k/n])."""
    ranked = ranked_neighbours(problem, parent, neighbours, tell, label) if len(neighbours) > n_fit else \
        [(n, n) for n in neighbours]
    out = []
    for k, (_, start) in enumerate(ranked[:n_fit], start=1):
        out.append(fit_from(problem, start, parent))
        if not isinstance(start, Fit):  # a fit made now (a ranked fit was told as it ended)
            tell(f"  {label} [{k}/{min(n_fit, len(ranked))}] {_change(parent, out[-1])}: "
                 f"ΔBIC {parent.bic - out[-1].bic:+.1f}")
    return out


def swap_refine(problem, causes, final, say, rounds=SWAP_ROUNDS, tick=None):
    """Swap refinement of the forward search's final set: each of its causes replaced in turn by
    each cause outside it, fitted from the set's values without the replaced cause's. Of the
    three best swaps by BIC, the first that lowers BIC by DELTA_BIC_SIGNIFICANT and does not raise
    the held-out error is made; repeated until none passes (at most ``rounds``). The forward
    search commits to each cause it adds, so a cause taken early for want of a better partner
    stays; a swap can take it out. A cause that brings residuals of its own (``rig_load``: the
    readings) is neither swapped in nor out, so that every set compared is scored on the same
    residuals. Returns (final fit, the swaps made: ``out``, ``in``, ``delta_bic``,
    ``held_out_error``); ``tick``: told each candidate swap screened and fitted (:func:`timed`)."""
    cur, made, tell = final, [], timed(tick)
    for _ in range(rounds):
        swaps = []
        for i, c_out in enumerate(cur.causes):
            if c_out.name in OWN_RESIDUALS:
                continue
            for c_in in causes:
                if c_in in cur.causes or c_in.name in OWN_RESIDUALS:
                    continue
                swaps.append(cur.causes[:i] + (c_in,) + cur.causes[i + 1:])
        # the swapped cause's parameters start from their no-change values, the others from the set's
        fitted = fitted_neighbours(problem, cur, swaps, tell=tell, label="swap")
        tried = sorted(((f, *_swapped(cur, f)) for f in fitted), key=lambda t: t[0].bic)
        searched_held_out(problem, cur)
        step = None
        for f, c_out, c_in in tried[:3]:
            if cur.bic - f.bic < DELTA_BIC_SIGNIFICANT:
                break
            searched_held_out(problem, f)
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


def _swapped(cur: Fit, f: Fit):
    """(the cause of ``cur`` not in ``f``, the cause of ``f`` not in ``cur``): what a swap made."""
    return next(c for c in cur.causes if c not in f.causes), next(c for c in f.causes if c not in cur.causes)


def prune(problem, final, say, rounds=PRUNE_ROUNDS, tick=None):
    """Backward check of the final set: each cause dropped in turn, the others refitted from the
    set's values. A cause stays on the terms the forward search took it on: without it the set is
    worse by ΔBIC ≥ DELTA_BIC_SIGNIFICANT and predicts held-out data worse (:func:`helps_held_out`).
    The search checked each cause only against the set it joined; causes taken after it can carry
    its part, and then it only adds parameters the data do not set. Of a large set only the
    :data:`PRUNE_CHECKS` causes it needs least, by their drops' screening (:func:`fitted_neighbours`),
    are refitted and checked: a cause whose drop costs hundreds in BIC is not superfluous. A cause
    that is not significant goes first (the one whose removal leaves the lowest BIC; no
    cross-validation is needed for it), else of those that do not help held out the one whose
    removal leaves the lowest held-out error; the smaller set is checked again (at most ``rounds``
    drops). ``rig_load``, which brings residuals of its own (the readings), is not dropped, so that
    the sets compared are scored on the same residuals; a single cause is not (the search's
    significance test is its own). Returns (final fit, the drops: ``out``, ``delta_bic`` (BIC
    without it − with it), ``held_out_error`` without it and ``held_out_error_before``); ``tick``:
    told each drop screened and fitted (:func:`timed`)."""
    cur, made, tell = final, [], timed(tick)
    for _ in range(rounds):
        if len(cur.causes) < 2:
            break
        drops = [tuple(x for x in cur.causes if x is not c) for c in cur.causes if c.name not in OWN_RESIDUALS]
        without = [(f, next(c for c in cur.causes if c not in f.causes))
                   for f in fitted_neighbours(problem, cur, drops, n_fit=PRUNE_CHECKS, tell=tell, label="drop")]
        searched_held_out(problem, cur)
        weak = [t for t in without if t[0].bic - cur.bic < DELTA_BIC_SIGNIFICANT]
        if weak:
            f, c = min(weak, key=lambda t: t[0].bic)
            searched_held_out(problem, f)
        else:
            for f, _ in without:
                searched_held_out(problem, f)
            weak = [t for t in without if not helps_held_out(cur, t[0].cv_error, t[0].cv_chi2)]
            if not weak:
                break
            f, c = min(weak, key=lambda t: (t[0].cv_error, t[0].bic))
        say(f"  drop {c.name}: ΔBIC {f.bic - cur.bic:+.1f} without it, held out {cur.cv_error:.4f} → {f.cv_error:.4f}")
        made.append({"out": c.name, "delta_bic": f.bic - cur.bic, "held_out_error": f.cv_error,
                     "held_out_error_before": cur.cv_error})
        cur = f
    return cur, made
