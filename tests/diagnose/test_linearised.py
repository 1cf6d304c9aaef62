"""Gauss–Newton screening of a neighbour cause set from its parent's fit: on a problem linear in
its parameters the screened χ² is the neighbour's optimum (the steps are exact there), never below
it, and the refinement lands on the full fit; the searches rank neighbours by it."""

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, fit_causes
from moonraker_mj.diagnose.linearised import can_screen, refine, screen
from moonraker_mj.diagnose.selection import ranked_neighbours

from .test_search import G1, G2, G3, LinearProblem

C, PHI, N = (CATALOGUE[n] for n in ("cohesion", "friction_angle", "sinkage_exponent"))


def _problem():
    return LinearProblem({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)


def test_a_screened_extension_reaches_the_fit_and_refines_onto_it():
    """From the fit of the friction angle alone, the pair with the exponent screened: its χ² is
    the pair's fitted χ² (linear: to 1e-6 of it) and not below it, its BIC an upper bound; the
    refinement from it gives the fitted values (a Fit with its Jacobian, screenable in turn)."""
    p = _problem()
    parent = fit_causes(p, [PHI])
    assert can_screen(p, parent)
    s = screen(p, parent, (PHI, N))
    full = fit_causes(p, [PHI, N])
    assert s.chi2 >= full.chi2 * (1 - 1e-9) and s.chi2 == pytest.approx(full.chi2, rel=1e-6)
    assert s.bic >= full.bic - 1e-6 and s.evaluations <= 2 + 8
    f = refine(p, s)
    assert f.values["phi"] == pytest.approx(full.values["phi"], rel=1e-6)
    assert f.values["n"] == pytest.approx(full.values["n"], rel=1e-6)
    assert f.jac is not None and f.jac.shape == (60, 2)


def test_neighbours_are_ranked_by_their_screening_as_by_their_fits():
    """The extensions of the friction angle by the exponent and by cohesion, and a swap of it for
    cohesion, in the order their screened BICs give: the order their full fits give."""
    p = _problem()
    parent = fit_causes(p, [PHI])
    neighbours = [(PHI, N), (PHI, C), (C,)]
    ranked = [tuple(c.name for c in cs) for cs, _ in ranked_neighbours(p, parent, neighbours)]
    by_fit = sorted(neighbours, key=lambda cs: fit_causes(p, list(cs)).bic)
    assert ranked == [tuple(c.name for c in cs) for cs in by_fit]


def test_without_screening_every_neighbour_is_fitted():
    """``screening`` off (``diagnose(..., screen=False)``): the neighbours are ranked by full fits,
    each a Fit, none a screening."""
    p = _problem()
    p.screening = False
    parent = fit_causes(p, [PHI])
    assert not can_screen(p, parent)
    ranked = ranked_neighbours(p, parent, [(PHI, N), (PHI, C)])
    assert all(hasattr(f, "stderr") for _, f in ranked)
    assert np.isfinite([f.bic for _, f in ranked]).all()
