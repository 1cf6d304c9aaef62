"""The traverse diagnosis is consistent with itself: a cause is fitted by the correlated-noise
likelihood that ranks it (its fitted value is that likelihood's maximum, never less likely than
the base model it contains), a held-out run's one-step fold fit agrees with the fold fitted to
convergence, and causes the runs cannot move are reported as not fitted while the hidden cause is
still found. Short synthetic runs (two of 8 s) and few causes keep each test to seconds."""

import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from moonraker_mj.diagnose import CATALOGUE, TraverseProblem, apply_causes, diagnose, fit_causes, summary_lines
from moonraker_mj.diagnose.fitting import LIKELIHOOD_TOL
from moonraker_mj.diagnose.traverse_screen import (INFORMATION_FLOOR, PREDICTED_SHARE, contenders, fold_values,
                                                   screen_causes)
from moonraker_mj.measured import load_traverse
from moonraker_mj.synth import synth_traverse

RUNS = ((10.0, 0.0, 0.03), (20.0, 10.0, 0.06))  # (slope, heading, speed), 8 s each


@pytest.fixture(scope="module")
def slope_problem(tmp_path_factory):
    """Two runs with a hidden 2° slope offset, and the base model fitted to them."""
    path = synth_traverse(tmp_path_factory.mktemp("lik") / "trav", effect="slope_offset", magnitude=2.0, seed=4,
                          duration=8.0, runs=RUNS)
    problem = TraverseProblem(load_traverse(path))
    return problem, fit_causes(problem, [])


def _profile(problem, cause, values):
    """−2 ln L of the causes at ``values`` (SI), the noise re-estimated: the likelihood that ranks them."""
    soil, run = apply_causes(problem.soil, [cause], values)
    return problem.noise_fit(problem.residuals(problem.predict(soil, run)))["m2ll"]


def test_a_fitted_cause_is_the_maximum_of_the_likelihood_that_ranks_it(slope_problem):
    """Profile check: −2 ln L rises on either side of the fitted slope offset (by about 1 at one
    standard error, as the standard error says), the BIC is that profile at the fit, and the fit
    is at least as likely as the ordinary least-squares fit the likelihood used to be taken at."""
    problem, _ = slope_problem
    cause = CATALOGUE["slope_offset"]
    f = fit_causes(problem, [cause])
    v, se = f.values["slope_offset"], f.stderr["slope_offset"]
    assert math.degrees(v) == pytest.approx(2.0, abs=max(3 * math.degrees(se), 0.05))
    top = _profile(problem, cause, f.values)
    assert f.bic == pytest.approx(top + math.log(f.n), abs=1e-9)
    rise = {k: _profile(problem, cause, {"slope_offset": v + k * se}) - top for k in (-2.0, -1.0, 1.0, 2.0)}
    assert all(d >= -LIKELIHOOD_TOL for d in rise.values()), rise
    assert 0.3 < rise[-1.0] < 3.0 and 0.3 < rise[1.0] < 3.0, rise
    assert rise[-2.0] > rise[-1.0] and rise[2.0] > rise[1.0], rise

    # ordinary least squares of the raw residuals (the old fit), evaluated under the same likelihood
    lo, hi = cause.params[0].lo, cause.params[0].hi
    ols = least_squares(lambda x: problem.residuals(problem.predict(*apply_causes(problem.soil, [cause],
                                                                                   {"slope_offset": x[0]}))),
                        [0.0], bounds=([lo], [hi]), diff_step=1e-3)
    assert top <= _profile(problem, cause, {"slope_offset": ols.x[0]}) + LIKELIHOOD_TOL


def test_a_cause_is_never_less_likely_than_the_base_model(slope_problem):
    """heading_offset contains the base model (offset 0): fitted or screened, its −2 ln L is never
    above the base model's, so its ΔBIC is at least −ln n (the penalty of its one parameter); under
    least squares evaluated by the likelihood it came out 243 below the base model."""
    problem, base = slope_problem
    cause = CATALOGUE["heading_offset"]
    f = fit_causes(problem, [cause])
    assert f.noise["m2ll"] <= base.noise["m2ll"] + 1e-9
    assert base.bic - f.bic >= -math.log(f.n) - 1e-9
    (screened,) = screen_causes(problem, [cause], base, lambda m: None)
    assert screened.screened and screened.noise["m2ll"] <= base.noise["m2ll"] + 1e-9


def test_the_one_step_fold_fit_agrees_with_the_fold_fitted_to_convergence(slope_problem):
    """A held-out run's fold: one Gauss–Newton step from the fit on all runs lands where the fold
    fitted to convergence does, to within a fifth of its standard error."""
    problem, _ = slope_problem
    cause = CATALOGUE["slope_offset"]
    f = fit_causes(problem, [cause])
    for held in range(len(problem.data.runs)):
        train = problem.groups[1] != held
        full = fit_causes(problem, [cause], mask=train, start=f.values)
        one = fold_values(problem, [cause], f, train)
        assert one["slope_offset"] == pytest.approx(full.values["slope_offset"], abs=0.2 * full.stderr["slope_offset"])


def test_causes_the_runs_cannot_move_are_not_fitted_and_the_hidden_cause_is_found(tmp_path, monkeypatch):
    """On level and 5° runs straight ahead no wheel slides, so sliding and skid sinkage move no
    sample: they are reported as not fitted, with why, and not searched; the hidden heading offset
    is found and fitted, and no candidate ranks below the base model."""
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_traverse(tmp_path / "trav", effect="heading_offset", magnitude=3.0, seed=5, duration=8.0,
                          runs=((0.0, 0.0, 0.03), (5.0, 0.0, 0.03)))
    keep = {"skid_sinkage", "sliding_sinkage", "heading_offset", "slope_offset"}
    res = diagnose(path, write_set=False, report_dir=tmp_path / "report", exclude=sorted(set(CATALOGUE) - keep))
    assert res["cause"] == "heading_offset", res["verdict"]
    got = res["fitted"]["heading_offset"]
    assert got["value"] == pytest.approx(3.0, abs=max(3 * got["stderr"], 0.1))
    assert {n["name"] for n in res["not_fitted"]} == {"skid_sinkage", "sliding_sinkage"}
    for n in res["not_fitted"]:
        assert n["information"] < INFORMATION_FLOOR and "the runs cannot move it" in n["reason"]
        assert "whole range" in n["reason"] and n["largest_shift_sigma"] < 0.1
    names = {c["name"] for c in res["candidates"]}
    assert names == {"heading_offset", "slope_offset"}
    assert all(c["delta_bic"] >= -math.log(res["rows"] * 3) - 1e-9 for c in res["candidates"])
    assert any(line.startswith("  not fitted (the runs cannot move them): ") and "skid_sinkage" in line
               for line in summary_lines(res))
    assert "Not fitted: `skid_sinkage`" in (tmp_path / "report" / "report.md").read_text()


class _Screen:
    """A stand-in for a CauseScreen: its parameters, whether it is immovable and its predicted gain."""

    def __init__(self, gain, k=1, immovable=False):
        self.zb, self._immovable, self.gain = np.zeros(k), immovable, gain

    def immovable(self):
        return self._immovable

    def prediction(self):
        return np.zeros(self.zb.size), self.gain


def test_only_the_contenders_steps_are_simulated():
    """A screened cause's step is simulated where its predicted gain is among the ``keep`` best or
    at least PREDICTED_SHARE of the best's; causes the far end decides and laws without a
    parameter always are; the rest are ranked by their prediction alone."""
    s = {name: _Screen(g) for name, g in (("a", 90.0), ("b", 40.0), ("c", 20.0), ("d", 5.0), ("e", 1.0))}
    s["far"], s["law"] = _Screen(0.0, immovable=True), _Screen(0.0, k=0)
    assert 40.0 >= PREDICTED_SHARE * 90.0 > 20.0
    got = {name for name, sc in s.items() if sc in contenders(list(s.values()), keep=2)}
    assert got == {"a", "b", "far", "law"}
    got = {name for name, sc in s.items() if sc in contenders(list(s.values()), keep=3)}
    assert got == {"a", "b", "c", "far", "law"}
