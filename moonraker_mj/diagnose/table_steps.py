"""A table of runs' cheap steps: every single cause screened by Levenberg–Marquardt steps from the base
model, and a held-out run's fold refitted by such steps from the fit on all runs.

A table of runs (:class:`~.problems.SummaryProblem`) simulates every run at every evaluation and
builds a force table for every soil value tried (on Table 5 about 0.5 s of CPU each, the two 60 s
runs 1 s), so a diagnosis pays per evaluation; its residuals are independent (one per run and
outcome), so the one-wheel rows' steps (:mod:`.linearised`) apply to it. Two places spent most of
its evaluations on the thesis's Table 5:

* **the folds**: each held-out run's fit, a trust-region fit from the fit on all runs, took 10–16
  simulated evaluations (1–5 here) where one run is left to fit: a fold whose parameters meet its
  one run exactly kept converging towards a χ² of 1e-21, and one whose optimum is on a bound
  (cohesion 0 for the 10° run alone) approached it by interior steps, a factor at a time. Here a
  fold starts from the fit's optimum and its Jacobian restricted to the training runs, takes bounded
  Levenberg–Marquardt steps (a bound is reached in one step; Broyden's update keeps a step at one
  evaluation), then rounds of a Jacobian differenced afresh and steps on it, as
  :func:`~.linearised.refine` does, until a round lowers χ² by less than :data:`~.linearised.REFINE_RTOL` or χ² is below
  MET_CHI2 (the runs met: nothing is left to fit);
* **the singles**: each cause is screened from the base model by :func:`~.linearised.screen` (its
  derivative, then Levenberg–Marquardt steps) instead of a short trust-region fit; the leading ones
  are then fitted to convergence as before (:func:`.selection.fit_singles`; from the screened point
  a trust-region fit costs no more CPU than rounds of :func:`~.linearised.refine`, its repeated
  points being predictions kept).
"""

from __future__ import annotations

import numpy as np

from .fitting import Fit, fd_step, fit_at, n_priors
from .linearised import descend, refine_rounds, residual_function, screen

MET_CHI2 = 1e-6     # a fold's χ² (σ²) at or below which its runs are met: no step can gain anything the held-out
                    # error could show (its residuals are 0.001 σ; a side slip to 1e-5 of the distance)
FOLD_STEPS = 8      # a fold's first descent on the fit's Jacobian: at most this many evaluations
FOLD_RTOL = 1e-7    # ... each descent stopped once a step gains, or is predicted to gain, less than this share of χ²


def can_descend(problem) -> bool:
    """Whether a problem's singles and folds take these steps: a table of runs (the traverse's
    correlated noise has its own, :mod:`.traverse_screen`; one-wheel rows are cheap to fit), unless
    its search is not screened (``diagnose(screen=False)``: short trust-region fits and folds
    fitted so, what a benchmark compares these steps with)."""
    return problem.kind == "summary" and getattr(problem, "screening", True)


def screen_single(problem, cause, base: Fit) -> Fit:
    """``cause`` alone, screened from the ``base`` model's fit (:func:`~.linearised.screen`: its
    derivative there, then Levenberg–Marquardt steps), as a :class:`~.fitting.Fit` at the point the
    steps reached (its χ² an upper bound of the cause's optimum), the steps' Jacobian kept for the
    folds that start from it."""
    s = screen(problem, base, (cause,))
    return fit_at(problem, (cause,), s.z, s.resid, s.jac)


def refit_fold(problem, causes, fit: Fit, train) -> dict:
    """The causes' values (SI) refitted to the runs ``train`` (a mask over the runs), to
    convergence, from ``fit`` (the fit on all runs; its optimum z, residuals and Jacobian): see the
    module's text. The priors' penalty residuals count in the fold as in every fit."""
    fun_all, (params, _, _, values_of) = residual_function(problem, causes)
    rows = np.concatenate([np.flatnonzero(problem.run_rows(train)), fit.n + np.arange(n_priors(problem, causes))])

    def fun(z):
        return fun_all(z)[rows]

    z, r = fit.z, fit.resid[rows]
    z, r, _, _ = descend(fun, z, r, fit.jac[rows], evals=FOLD_STEPS, rtol=FOLD_RTOL, floor=MET_CHI2,
                          stationary=FOLD_RTOL)
    z, _ = refine_rounds(fun, z, r, len(params), fd_step(problem), rtol=FOLD_RTOL, floor=MET_CHI2,
                         stationary=FOLD_RTOL)
    return values_of(z)
