"""The forward search over cause sets: a beam of cause sets per size finds the pair that a greedy
search, committed to the best single cause, cannot reach."""

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, _forward_search, diagnose, fit_causes
from moonraker_mj.errors import MoonrakerError
from moonraker_mj.parameters import load_soil

from ..conftest import shared_data_or_skip


class LinearProblem:
    """A stand-in problem whose outputs are linear in three soil parameters: cohesion moves them
    along g1 + g2 + 0.3 g4, the friction angle along g1, the exponent along g2. The truth is
    g1 + g2 (friction angle and exponent together), so cohesion alone fits best (it has most of
    both), and every set holding cohesion keeps part of 0.3 g4."""

    kind = "one_wheel"

    def __init__(self):
        self.soil = load_soil("toyoura")
        self.data = None
        x = np.linspace(0.0, 1.0, 60, endpoint=False)
        self.g1, self.g2, g4 = np.sin(2 * np.pi * x), np.cos(2 * np.pi * x), np.sin(6 * np.pi * x)
        self.g3 = self.g1 + self.g2 + 0.3 * g4
        v = self.soil.values
        self.base = (v.c, v.phi, v.n)
        self.target = self.g1 + self.g2 + 1e-3 * np.cos(10 * np.pi * x)  # the "noise", σ = 1e-3
        self.groups = ("block", np.repeat(np.arange(4), 15))

    def predict(self, soil, run=None):
        v = soil.values
        c0, phi0, n0 = self.base
        return {"y": (v.c - c0) / 1000.0 * self.g3 + (v.phi - phi0) * 10.0 * self.g1 + (v.n - n0) / 0.3 * self.g2}

    def residuals(self, pred, rows=None):
        r = (pred["y"] - self.target) / 1e-3
        return r if rows is None else r[rows]

    def errors(self, pred, rows=None):
        e = float(np.sqrt(np.mean((pred["y"] - self.target) ** 2)))
        return {"error": e, "model_error": e}


@pytest.fixture(scope="module")
def linear():
    p = LinearProblem()
    causes = [CATALOGUE[n] for n in ("cohesion", "friction_angle", "sinkage_exponent")]
    base = fit_causes(p, [])
    singles = sorted((fit_causes(p, [c], max_nfev=60) for c in causes), key=lambda f: f.bic)
    return p, causes, singles, base


def test_a_beam_finds_the_pair_the_greedy_search_cannot_reach(linear):
    p, causes, singles, base = linear
    assert singles[0].names == ("cohesion",)  # the best single cause is not part of the truth
    greedy, g_path = _forward_search(p, causes, singles, base, 2, 1, lambda m: None)
    beam, b_path = _forward_search(p, causes, singles, base, 2, 3, lambda m: None)
    assert "cohesion" in greedy.names and [f.names[-1] for f in g_path][0] == "cohesion"
    assert set(beam.names) == {"friction_angle", "sinkage_exponent"}
    assert beam.bic < greedy.bic - 100
    assert beam.values["phi"] == pytest.approx(p.base[1] + 0.1, abs=1e-3)
    assert beam.values["n"] == pytest.approx(p.base[2] + 0.3, abs=3e-3)
    assert len(b_path) == 2 and b_path[-1] is beam and set(b_path[0].names) < set(beam.names)


def test_beam_is_checked(tmp_path):
    from moonraker_mj.synth import synth_one_wheel

    path = synth_one_wheel(tmp_path / "d", effect="none", seed=3)
    for bad in (0, 9, 2.5, True):
        with pytest.raises(MoonrakerError, match="beam"):
            diagnose(path, write_set=False, beam=bad)


def test_on_the_cmu_data_the_beam_reaches_a_lower_bic_than_the_greedy_path():
    """Up to 75° with two causes, the greedy path commits to the slip sinkage (the best single
    cause) and ends higher than the pair the beam finds."""
    from moonraker_mj.measured import read_cmu_single_wheel

    d = read_cmu_single_wheel(shared_data_or_skip("cmu-3d-terramechanics"))
    d = d.subset(np.degrees(d.beta) <= 76.0)
    g = diagnose(d, max_causes=2, write_set=False, beam=1)
    b = diagnose(d, max_causes=2, write_set=False, beam=3)
    assert g["causes"][0] == "slip_sinkage" and b["causes"] != g["causes"]
    assert b["selection_path"][-1]["score"] < g["selection_path"][-1]["score"] - 500
