"""Gauss–Newton screening: what a cause set near a fitted one would reach, without fitting it.

A fitted set (:class:`~.fitting.Fit`) keeps its optimum z (the fit's coordinates, each parameter a
share of its range), its residuals r and their Jacobian J there. A set one cause larger, one cause
swapped or one cause fewer (a *neighbour*) shares most of its parameters and so most columns of J:
only the new cause's columns are differenced. From the neighbour's start (the shared parameters
at the fitted set's optimum, the new ones at their no-change values) a few bounded Gauss–Newton
Levenberg–Marquardt steps on that Jacobian (kept up to date by Broyden's rank-one updates, so that
a step costs one evaluation of the model), each checked by evaluating the model where it lands, give a χ² the
neighbour reaches: an upper bound on its optimum, the point a full fit then starts from. The
searches (:mod:`.selection`) rank every neighbour so and fit only the leading ones to convergence:
a forward step from a set of k causes costs about (2 + k_new) model evaluations per candidate
instead of a fit's (k + 1) × iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import lsq_linear

from .catalogue import apply_causes, base_value
from .fitting import fd_column, fd_step, fit_at, fit_causes, n_priors, prior_jacobian, prior_residuals, z_space

LM_DAMPING = 1e-3    # Marquardt's damping of the first step (× each column's squared norm)
LM_FACTOR = 10.0     # ... × this after a step that raises χ², ÷ it after one that lowers it
SCREEN_EVALS = 8     # model evaluations a neighbour's descent may make
SCREEN_RTOL = 1e-4   # ... stopped sooner once an accepted step lowers χ² by less than this share


@dataclass
class Screened:
    """A neighbour cause set screened from a fitted set: its causes, the values (SI) and χ² its
    steps reached, the BIC that χ² gives (an upper bound on its fit's), and the point (z, its
    residuals, the Broyden-updated Jacobian there) a refinement starts from."""

    causes: tuple
    values: dict
    chi2: float
    bic: float
    evaluations: int
    z: np.ndarray = field(repr=False, default=None)
    resid: np.ndarray = field(repr=False, default=None)
    jac: np.ndarray = field(repr=False, default=None)


def bounded_step(J, r, z, damping):
    """The Levenberg–Marquardt step dz minimising |r + J dz|² + λ Σ_i |J_i|² dz_i² with z + dz
    in [0, 1]ⁿ (each column damped by its own norm, λ = ``damping``: a direction the residuals do
    not see stays finite, a large column does not damp the small ones), by bounded linear least
    squares."""
    k = J.shape[1]
    norms = np.sqrt(np.sum(J * J, axis=0))
    D = math.sqrt(damping) * np.maximum(norms, 1e-12 * max(float(norms.max(initial=0.0)), 1e-300))
    A = np.vstack([J, np.diag(D)])
    b = np.concatenate([-r, np.zeros(k)])
    lo, hi = -z, 1.0 - z
    return lsq_linear(A, b, bounds=(lo, np.maximum(hi, lo + 1e-12)), method="bvls").x


def descend(fun, z, r, J, evals=SCREEN_EVALS, rtol=SCREEN_RTOL, floor=0.0, stationary=0.0):
    """Levenberg–Marquardt steps of ``fun`` (z → residuals) from z (residuals r, Jacobian J
    there), at most ``evals`` evaluations: the damping grows after a step that raises χ² and falls
    after one that lowers it, and J follows Broyden's rank-one update after every evaluation (so
    a step costs one). Stops once an accepted step lowers χ² by less than ``rtol``, once the bounds
    leave no step (every parameter on a bound the descent points past: a larger damping cannot
    move it either), and where asked once χ² is at most ``floor`` (the residuals meet the data:
    nothing is left to fit) or the next step is predicted (by J) to lower χ² by less than
    ``stationary`` × χ², before it is evaluated. Returns (z, residuals there, evaluations made,
    the Jacobian as updated)."""
    chi2 = float(r @ r)
    lam = LM_DAMPING
    for n in range(1, evals + 1):
        if chi2 <= floor:
            return z, r, n - 1, J
        dz = bounded_step(J, r, z, lam)
        z_new = np.clip(z + dz, 0.0, 1.0)
        predicted = r + J @ (z_new - z)  # (asked only: rounding can make a nil prediction "negative")
        if np.array_equal(z_new, z) or (stationary > 0.0 and chi2 - float(predicted @ predicted) < stationary * chi2):
            return z, r, n - 1, J
        r_new = fun(z_new)
        if not np.all(np.isfinite(r_new)):
            lam *= LM_FACTOR
            continue
        s = z_new - z
        J = J + np.outer(r_new - r - J @ s, s) / max(float(s @ s), 1e-300)
        c_new = float(r_new @ r_new)
        if c_new >= chi2:
            lam *= LM_FACTOR
            continue
        gain = (chi2 - c_new) / max(chi2, 1e-300)
        z, r, chi2, lam = z_new, r_new, c_new, lam / LM_FACTOR
        if gain < rtol:
            return z, r, n, J
    return z, r, evals, J


def residual_function(problem, causes):
    """(z → the residuals of ``causes`` at z, the fit's coordinates :func:`~.fitting.z_space`),
    the priors' penalty residuals after the data's, as :func:`~.fitting.fit_causes` minimises them
    (what the user knows counts in every screening and refinement as in every fit)."""
    space = z_space(problem, causes)
    values_of = space[3]

    def fun(z):
        values = values_of(z)
        soil, run = apply_causes(problem.soil, list(causes), values)
        return np.concatenate([problem.residuals(problem.predict(soil, run)), prior_residuals(problem, values)])

    return fun, space


def jacobian_at(fun, z, r, columns, h):
    """The columns ``columns`` of the Jacobian of ``fun`` at z (residuals r there), by one-sided
    differences of step ``h`` (:func:`~.fitting.fd_column`; the problem's :func:`~.fitting.fd_step`)."""
    columns = list(columns)
    J = np.empty((r.size, len(columns)))
    for j, i in enumerate(columns):
        J[:, j] = fd_column(fun, z, r, i, h)
    return J


def screen(problem, parent, causes) -> Screened:
    """The neighbour ``causes`` of the fitted set ``parent`` screened (see the module's text):
    the parameters it shares with ``parent`` start at its optimum, the others at their no-change
    values (as :func:`~.fitting.fit_causes` starts them); the shared columns of the Jacobian are
    ``parent``'s (all are differenced where the data's residuals differ in number: a cause with
    residuals of its own came in or went out), the priors' rows exact (:func:`~.fitting.prior_jacobian`)."""
    causes = tuple(causes)
    fun, (params, _, z_of, values_of) = residual_function(problem, causes)
    z, r, J, evals = neighbour_start(problem, parent, causes)
    if not np.all(np.isfinite(r)):
        return Screened(causes, values_of(z), math.inf, math.inf, evals, z, r, J)
    z, r, n, J = descend(fun, z, r, J)
    chi2 = float(r @ r)  # the priors' penalty included: −2 ln L, as a fit's BIC has it
    n_data = r.size - n_priors(problem, causes)
    return Screened(causes, values_of(z), chi2, chi2 + len(params) * math.log(n_data), evals + n, z, r, J)


def neighbour_start(problem, parent, causes):
    """Where the neighbour ``causes`` of the fitted set ``parent`` starts (see :func:`screen`): z
    (the shared parameters at ``parent``'s optimum, the others at their no-change values), the
    residuals there, their Jacobian (``parent``'s columns for the shared parameters where the
    data's residuals are as many, the others differenced by the problem's step,
    :func:`~.fitting.fd_step`; the priors' rows exact: :func:`~.fitting.prior_jacobian`) and the
    model evaluations that took."""
    fun, (params, _, z_of, _) = residual_function(problem, causes)
    x0 = {p.name: base_value(p.name, problem.soil, getattr(problem, "start_values", None)) for p in params}
    z = np.clip(z_of(x0), 0.01, 0.99)
    known = {p.name: i for i, p in enumerate(p for c in parent.causes for p in c.params)}
    for i, p in enumerate(params):
        if p.name in known:
            z[i] = parent.z[known[p.name]]
    r = fun(z)
    n_data = r.size - n_priors(problem, causes)  # the data's rows; the priors' follow
    same_rows = n_data == parent.n
    new = [i for i, p in enumerate(params) if not (same_rows and p.name in known)]
    J = np.empty((r.size, len(params)))
    J[:, new] = jacobian_at(fun, z, r, new, fd_step(problem))
    for i, p in enumerate(params):
        if i not in new:
            J[:n_data, i] = parent.jac[:n_data, known[p.name]]
    J[n_data:] = prior_jacobian(problem, causes, z)
    return z, r, J, 1 + len(new)


REFINE_ROUNDS = 3    # a refinement: at most this many rounds of a fresh Jacobian and
REFINE_STEPS = 6     # ... this many Levenberg–Marquardt steps,
REFINE_RTOL = 1e-5   # ... stopped once a round lowers χ² by less than this share


def refine(problem, s: Screened):
    """The fit of a screened neighbour (:func:`screen`), from where its screening ended: rounds of
    a Jacobian differenced afresh and Levenberg–Marquardt steps on it (:func:`descend`), until a
    round lowers χ² by less than :data:`REFINE_RTOL`, and the Jacobian once more at the end (for
    the standard errors, and for the screening of this set's own neighbours). It costs about
    (rounds + 1) × k + steps evaluations for k parameters, a third of a trust-region fit's from
    the same point; its χ² is at least that fit's (a conservative BIC). Returns a
    :class:`~.fitting.Fit` (:func:`~.fitting.fit_at`)."""
    fun, (params, _, _, _) = residual_function(problem, s.causes)
    h = fd_step(problem)
    if not np.all(np.isfinite(s.resid)):
        return fit_causes(problem, list(s.causes), start=s.values)
    z, r = refine_rounds(fun, s.z, s.resid, len(params), h)
    return fit_at(problem, s.causes, z, r, jacobian_at(fun, z, r, range(len(params)), h))


def refine_rounds(fun, z, r, k, h, rtol=1e-7, floor=0.0, stationary=0.0):
    """At most :data:`REFINE_ROUNDS` rounds of ``fun``'s Jacobian (k parameters, step h) differenced
    afresh at z and :func:`descend` on it (``rtol``, ``floor``, ``stationary`` as there), until a
    round lowers χ² by less than :data:`REFINE_RTOL` or, where a ``floor`` is given, χ² is at most
    it. Returns (z, residuals there)."""
    for _ in range(REFINE_ROUNDS):
        chi2 = float(r @ r)
        if floor and chi2 <= floor:
            break
        J = jacobian_at(fun, z, r, range(k), h)
        z, r, _, _ = descend(fun, z, r, J, evals=REFINE_STEPS, rtol=rtol, floor=floor, stationary=stationary)
        if chi2 - float(r @ r) < REFINE_RTOL * chi2:
            break
    return z, r


def can_screen(problem, fit) -> bool:
    """Whether neighbours of ``fit`` can be screened: it keeps its Jacobian, the problem's BIC is
    its χ² (one-wheel rows; a traverse's rests on the correlated-noise likelihood), and the
    problem is not searched exhaustively (``problem.screening`` False: every candidate fitted to
    convergence and held out by folds fitted so, as the searches were before 0.2)."""
    return fit is not None and fit.jac is not None and not hasattr(problem, "noise_fit") and \
        getattr(problem, "screening", True)


FOLD_EVALS = 8       # a quick held-out fold: Broyden steps from the full fit, then the Jacobian refreshed once,
FOLD_POLISH = 4      # ... then this many more steps


def can_quick_fold(problem, fit) -> bool:
    """Whether ``fit`` can be held out by :func:`quick_folds`: it keeps its Jacobian and the problem
    says which residuals are a group's (one-wheel rows)."""
    return can_screen(problem, fit) and hasattr(problem, "residual_rows")


def quick_folds(problem, fit, evals=FOLD_EVALS, polish=FOLD_POLISH):
    """Each held-out group's fit without it, quickly: from ``fit``'s optimum, Levenberg–Marquardt
    steps on the other groups' residuals with ``fit``'s Jacobian restricted to them (Broyden-updated,
    one evaluation a step: :func:`descend`), the Jacobian then differenced afresh where they ended
    and ``polish`` steps more. On the CMU rows (3–12 causes) the held-out force error of these folds
    is that of folds fitted to convergence to 0.0006 of the load, at a quarter of the cost. Returns
    [(the group's rows, the fold's prediction)] in the groups' order and the held-out χ² (what
    :func:`selection.cross_validate` returns from full fits)."""
    params, _, _, values_of = z_space(problem, fit.causes)

    def evaluate(z):
        values = values_of(z)
        soil, run = apply_causes(problem.soil, list(fit.causes), values)
        pred = problem.predict(soil, run)
        return problem.residuals(pred), pred, prior_residuals(problem, values)

    r0, pred0, p0 = evaluate(fit.z)
    _, g = problem.groups
    held, chi2 = [], 0.0
    for lev in np.unique(g):
        test = g == lev
        rows = np.flatnonzero(problem.residual_rows(pred0, ~test))
        rows = np.concatenate([rows, r0.size + np.arange(p0.size)])  # the priors count in every fold's fit

        def fun(z):
            r, _, p = evaluate(z)
            return np.concatenate([r, p])[rows]

        z, r, _, _ = descend(fun, fit.z, np.concatenate([r0, p0])[rows], fit.jac[rows], evals=evals, rtol=1e-6)
        z, _, _, _ = descend(fun, z, r, jacobian_at(fun, z, r, range(len(params)), fd_step(problem)), evals=polish,
                             rtol=1e-6)
        pred = evaluate(z)[1]
        rt = problem.held_out_residuals(pred, test)
        chi2 += float(rt @ rt)
        held.append((test, pred))
    return held, chi2


def held_chi2(problem, fit, i, z_i, evals=FOLD_EVALS, polish=FOLD_POLISH) -> float:
    """The data's χ² with parameter i of ``fit`` held at z_i (its coordinates) and the others
    refitted quickly, as a quick fold refits (:func:`quick_folds`): from ``fit``'s optimum,
    Levenberg–Marquardt steps on its Jacobian without column i (Broyden-updated), then on one
    differenced afresh. A point of a profile likelihood (:mod:`.confounding`), at about a
    twentieth of a trust-region refit's cost on the CMU rows; never below that refit's χ² by more
    than its own convergence."""
    fun_all, _ = residual_function(problem, fit.causes)
    keep = [j for j in range(fit.z.size) if j != i]

    def fun(zo):
        z = fit.z.copy()
        z[keep], z[i] = zo, z_i
        return fun_all(z)

    zo = fit.z[keep]
    r = fun(zo)
    if keep and np.all(np.isfinite(r)):
        zo, r, _, _ = descend(fun, zo, r, fit.jac[:, keep], evals=evals, rtol=1e-6)
        zo, r, _, _ = descend(fun, zo, r, jacobian_at(fun, zo, r, range(len(keep)), fd_step(problem)), evals=polish,
                              rtol=1e-6)
    return float(r[:fit.n] @ r[:fit.n])
