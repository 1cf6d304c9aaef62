"""The finite-difference step of every Jacobian a diagnosis differences comes from one place,
``fitting.fd_step``, by the problem's kind; and on a simulated table of runs the Jacobians the
screening, the refinement and the confounding check take with it are derivatives, not noise."""

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, OneWheelProblem, TraverseProblem, fit_causes, smoothness_check
from moonraker_mj.diagnose import fitting
from moonraker_mj.diagnose.confounding import joint_correlation
from moonraker_mj.diagnose.fitting import FD_STEP_ONE_WHEEL, FD_STEP_TRAVERSE, fd_step, z_space
from moonraker_mj.diagnose.linearised import held_chi2, jacobian_at, neighbour_start, refine, residual_function, screen
from moonraker_mj.diagnose.problems import SummaryProblem
from moonraker_mj.diagnose.traverse_screen import CauseScreen
from moonraker_mj.measured import load_summary
from moonraker_mj.synth import synth_summary

from .test_search import G1, G2, G3, LinearProblem

C, PHI, N = (CATALOGUE[n] for n in ("cohesion", "friction_angle", "sinkage_exponent"))
ODD_STEP = 0.0123  # a step no kind has: what every differencing below must take


def test_every_problem_kind_has_its_step_and_an_unknown_kind_is_refused():
    """One-wheel rows 1e-5 of a range, the two simulated kinds (traverses, tables of runs) 2e-3;
    a problem of a kind fd_step does not know is refused by name, not given a default."""
    assert fd_step(OneWheelProblem) == FD_STEP_ONE_WHEEL == 1e-5
    assert fd_step(TraverseProblem) == fd_step(SummaryProblem) == FD_STEP_TRAVERSE == 2e-3

    class Odd:
        kind = "bevameter"

    with pytest.raises(ValueError, match="bevameter"):
        fd_step(Odd())


class RecordingProblem(LinearProblem):
    """The linear stand-in, of a simulated kind, recording the point z of every evaluation (in the
    coordinates of the friction angle, the exponent and cohesion)."""

    kind = "summary"

    def __init__(self):
        super().__init__({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)
        self.points = []
        self._z_of = z_space(self, [PHI, N, C])[2]

    def predict(self, soil, run=None):
        self.points.append(self._z_of({"phi": soil.values.phi, "n": soil.values.n, "c": soil.values.c}))
        return super().predict(soil, run)

    def steps_taken(self):
        """The distances between consecutive evaluations along a single parameter, rounded."""
        d = np.abs(np.diff(np.asarray(self.points), axis=0))
        single = d[np.sum(d > 1e-12, axis=1) == 1]
        self.points = []
        return {round(float(x), 9) for x in single.max(axis=1)}


def test_every_differencing_takes_the_step_of_fd_step(monkeypatch):
    """With fd_step's table patched to an odd step, the fit's Jacobian, a neighbour's screening, a
    refinement, a profile point, the confounding check's joint Jacobian, the smoothness check and
    the traverse screen's probes all difference with it and with no other constant's step."""
    monkeypatch.setitem(fitting.FD_STEPS, "summary", ODD_STEP)
    p = RecordingProblem()
    others = {FD_STEP_ONE_WHEEL, FD_STEP_TRAVERSE}

    def check(what):
        steps = p.steps_taken()
        assert ODD_STEP in steps and not steps & others, (what, steps)

    parent = fit_causes(p, [PHI])
    check("fit_causes")
    s = screen(p, parent, (PHI, N))
    check("screen / neighbour_start")
    pair = refine(p, s)
    check("refine")
    held_chi2(p, pair, 1, 0.3)
    check("held_chi2")
    alt = fit_causes(p, [C])
    p.steps_taken()
    joint_correlation(p, parent, alt)
    check("joint_correlation")
    assert smoothness_check(p, pair)["steps"] == [ODD_STEP, fitting.ROUGH_STEP_RATIO * ODD_STEP]
    assert ODD_STEP in p.steps_taken()
    sc = CauseScreen(p, C, parent)
    assert np.abs(sc.probes()[0] - sc.zb).max() == pytest.approx(ODD_STEP)


@pytest.fixture(scope="module")
def table():
    """Two 6 s runs (10° and 20°, headings 0° and 15°) with a 3° slope error, simulated one at a time."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        path = synth_summary(f"{d}/t", effect="slope_offset", magnitude=3.0, seed=2, noise_pct=0.2,
                             runs=((10.0, 0.0, 0.05, 6.0), (20.0, 15.0, 0.05, 6.0)))
        yield SummaryProblem(load_summary(path), workers=1)


def test_a_tables_screening_and_confounding_jacobians_are_derivatives(table):
    """On simulated runs, the columns the screening and the confounding check difference (the
    heading's offset joined to a fit of the slope's, by fd_step's step) are those a step five times
    larger gives, to 2 %: the slope of the runs' side slips, not the integration's noise; so is the
    fit's own column (the smoothness check finds nothing rough)."""
    p = table
    slope, heading = CATALOGUE["slope_offset"], CATALOGUE["heading_offset"]
    fit = fit_causes(p, [slope], max_nfev=10)
    z, r, J, _ = neighbour_start(p, fit, (slope, heading))
    fun = residual_function(p, (slope, heading))[0]
    larger = jacobian_at(fun, z, r, [0, 1], 5 * fd_step(p))
    assert np.all(np.abs(J) > 1.0)  # both move the side slips by more than a σ over the range
    np.testing.assert_allclose(J, larger, rtol=0.02)
    check = smoothness_check(p, fit)
    assert check["rough"] == [] and check["steps"][0] == fd_step(p)
