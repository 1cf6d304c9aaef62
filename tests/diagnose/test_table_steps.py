"""A table of runs' cheap steps (moonraker_mj.diagnose.table_steps): a held-out fold refitted by
bounded Levenberg–Marquardt steps from the fit on all groups lands where a trust-region fit of the
fold does, reaches a bound in one step and stops once its data are met; a single screened from the
base model ranks causes as their fits do."""

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, apply_causes, fit_causes
from moonraker_mj.diagnose.table_steps import MET_CHI2, can_descend, refit_fold, screen_single

from .test_search import G1, G2, G3, LinearProblem

C, PHI, N = (CATALOGUE[n] for n in ("cohesion", "friction_angle", "sinkage_exponent"))


class LinearTable(LinearProblem):
    """The linear stand-in as a table of runs (each row a run, its one residual its own), counting
    its evaluations."""

    kind = "summary"

    def __init__(self, directions, target):
        super().__init__(directions, target)
        self.evaluations = 0

    def predict(self, soil, run=None):
        self.evaluations += 1
        return super().predict(soil, run)

    def run_rows(self, mask):
        return np.asarray(mask, bool)


def _counted(p, fn, *a, **kw):
    n0 = p.evaluations
    out = fn(*a, **kw)
    return out, p.evaluations - n0


def test_a_refitted_fold_is_the_trust_region_folds_fit_at_a_fraction_of_its_evaluations():
    """Two causes, four interleaved folds: each fold's values refitted from the fit on all groups
    are the trust-region fit's of that fold (linear: to 1e-6 of the range), in fewer evaluations."""
    p = LinearTable({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)
    assert can_descend(p)
    fit = fit_causes(p, [PHI, N])
    _, g = p.groups
    for lev in np.unique(g):
        train = g != lev
        tr, n_tr = _counted(p, fit_causes, p, [PHI, N], mask=train, start=fit.values, max_nfev=25)
        fold, n_fold = _counted(p, refit_fold, p, [PHI, N], fit, train)
        assert fold["phi"] == pytest.approx(tr.values["phi"], abs=1e-7)
        assert fold["n"] == pytest.approx(tr.values["n"], abs=1e-7)
        assert n_fold < n_tr, (n_fold, n_tr)


def test_a_fold_whose_optimum_lies_past_a_bound_reaches_it_in_one_step():
    """The truth asks a cohesion below 0 on half the rows (the rest 500 Pa; the fit on all, 200 Pa):
    the fold of the first half ends on the bound, exactly, after a step or two (a trust region
    approaches a bound a factor at a time), and the fold of the other half, which one cohesion
    meets exactly, stops once its χ² is below MET_CHI2 instead of converging on."""
    half = np.arange(60) < 30
    p = LinearTable({"c": (1000.0, np.ones(60))}, np.zeros(60))
    p.target = np.where(half, -0.1, 0.5)  # noise-free: each half met by one cohesion (the first only below 0)
    p.groups = ("half", half.astype(int))
    fit = fit_causes(p, [C])
    assert fit.values["c"] == pytest.approx(200.0, rel=1e-6)
    low, n_low = _counted(p, refit_fold, p, [C], fit, half)
    tr, n_tr = _counted(p, fit_causes, p, [C], mask=half, start=fit.values, max_nfev=25)
    assert low["c"] == 0.0 and tr.values["c"] == pytest.approx(0.0, abs=1e-3) and n_low <= 3 < n_tr, (n_low, n_tr)
    high, n_high = _counted(p, refit_fold, p, [C], fit, ~half)
    assert high["c"] == pytest.approx(500.0, rel=1e-6) and n_high <= 4, n_high
    r = p.residuals(p.predict(*apply_causes(p.soil, [C], high)), ~half)
    assert float(r @ r) <= MET_CHI2


def test_singles_screened_from_the_base_model_rank_as_their_fits():
    """Each single cause screened from the base model reaches its fit's χ² (linear: to 1e-6) and
    the three rank as their fits do."""
    p = LinearTable({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)
    base = fit_causes(p, [])
    screened = [screen_single(p, c, base) for c in (PHI, N, C)]
    fitted = [fit_causes(p, [c]) for c in (PHI, N, C)]
    for s, f in zip(screened, fitted):
        assert s.chi2 == pytest.approx(f.chi2, rel=1e-6) and s.jac is not None
    assert np.argsort([s.bic for s in screened]).tolist() == np.argsort([f.bic for f in fitted]).tolist()
