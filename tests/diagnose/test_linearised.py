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


def test_what_the_user_knows_counts_in_the_screening_as_in_the_fit():
    """A prior on the exponent (0.1 above toyoura's ± 2e-5, the data asking 0.27) enters the
    screening and the refinement as it enters the fit (penalty residuals after the data's, their
    Jacobian rows exact): on the linear problem the screened BIC is the prior-penalised fit's, the
    refinement lands on its values, and those are pulled to the prior (not the data's optimum)."""
    p = _problem()
    free = fit_causes(p, [PHI, N])
    n0 = p.base["n"]
    p.priors = {"n": (n0 + 0.1, 2e-5)}
    parent = fit_causes(p, [PHI])  # no prior on φ: its fit is as before
    full = fit_causes(p, [PHI, N])
    assert abs(full.values["n"] - free.values["n"]) > 5 * free.stderr["n"] and abs(full.values["n"] - n0 - 0.1) < 0.05
    assert full.bic > full.chi2 + 2 * np.log(full.n) + 1.0  # the penalty is in −2 ln L, not in χ²
    s = screen(p, parent, (PHI, N))
    assert s.bic >= full.bic - 1e-6 and s.bic == pytest.approx(full.bic, rel=1e-6)
    f = refine(p, s)
    assert f.values["n"] == pytest.approx(full.values["n"], rel=1e-6) and f.bic == pytest.approx(full.bic, rel=1e-6)


def test_a_profile_point_from_the_fit_is_the_refit_with_the_parameter_held():
    """The quick profile point (``linearised.held_chi2``: the exponent held at 0.3 of its range,
    the friction angle refitted by steps from the pair's fit) is the χ² of the friction angle
    refitted with the exponent held there (linear: to 1e-6)."""
    from moonraker_mj.diagnose.confounding import HeldProblem
    from moonraker_mj.diagnose.fitting import z_space
    from moonraker_mj.diagnose.linearised import held_chi2

    p = _problem()
    pair = fit_causes(p, [PHI, N])
    _, _, z_of, values_of = z_space(p, [PHI, N])
    z = z_of(pair.values)
    z[1] = 0.3
    held = fit_causes(HeldProblem(p, N, values_of(z)["n"]), [PHI])
    assert held_chi2(p, pair, 1, 0.3) == pytest.approx(held.chi2, rel=1e-6)
    assert held.chi2 > pair.chi2
