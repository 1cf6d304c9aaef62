"""Summary data through the diagnosis: a small table of runs with a hidden effect (made by
moonraker_mj.synth.synth_summary), diagnosed by the same procedure and catalogue as the other formats."""

from pathlib import Path

import numpy as np
import pytest

from moonraker_mj.diagnose import diagnose
from moonraker_mj.diagnose.problems import SummaryProblem
from moonraker_mj.measured import load_summary
from moonraker_mj.synth import synth_summary

# two short runs, as Table 5 of the thesis has them (6 s: shortened for the test's time)
RUNS = ((10.0, 0.0, 0.05, 6.0), (20.0, 15.0, 0.05, 6.0))
# two setup causes (no force table to rebuild per evaluation): the test's cost is its simulations
KEEP = ("slope_offset", "heading_offset")


def _exclude():
    from moonraker_mj.diagnose import CATALOGUE

    return [n for n, c in CATALOGUE.items() if "traverse" in c.applies and n not in KEEP]


@pytest.mark.slow  # every evaluation simulates the two runs (about 75 runs in all): 5 s CPU, 20 s at load 7 on 2 cores
def test_a_hidden_slope_error_in_a_table_of_runs_is_named_and_measured(tmp_path):
    """A slope 3° steeper than recorded, in two runs' side slips (0.2 percentage points of noise):
    the diagnosis names slope_offset over the heading's offset (which cannot meet both runs),
    recovers about 3°, and cuts the held-out side-slip error; the reader's SDs are the noise it states."""
    path = synth_summary(tmp_path / "t", effect="slope_offset", magnitude=3.0, seed=2, noise_pct=0.2, runs=RUNS)
    data = load_summary(path)
    assert SummaryProblem(data).noise_source == "measured"
    res = diagnose(data, exclude=_exclude(), max_causes=1, write_set=False)
    assert res["kind"] == "summary" and res["cause"] == "slope_offset", res["verdict"]
    assert res["fitted"]["slope_offset"]["value"] == pytest.approx(3.0, abs=0.5)
    g = res["gain"]
    assert g["held_out_error_after"] < 0.5 * g["held_out_error_before"], g


def test_the_summary_problem_residuals_errors_and_bins(tmp_path):
    """Without a simulation: one residual per run and outcome in units of its SD (a run not
    simulated far off), the thesis's error per run (the drift angle's tangent where only it is
    given), the assumed SD said, and the bins per slope; held out by run."""
    d = tmp_path / "t"
    d.mkdir()
    (d / "manifest.toml").write_text('[rover]\nset = "moonraker"\n[soil]\nset = "toyoura"\n[summary]\nfile = "r.csv"\n')
    (d / "r.csv").write_text("slope_deg,heading_deg,speed_m_s,duration_s,side_slip_pct,drift_angle_deg,drift_angle_deg_sd\n"
                             "10,7,0.03,60,9.09,5,1\n20,15,0.03,60,1.07,1,1\n20,0,0.03,60,20,10,2\n")
    p = SummaryProblem(load_summary(d))
    assert p.kind == "summary" and p.n_rows == 3 and list(p.groups[1]) == [0, 1, 2] and p.min_measurements == 2
    assert p.noise_source.startswith("assumed for side_slip_pct (1 % of the distance")
    pred = [{"side_slip": 0.0809, "drift_angle_deg": 4.0, "status": "ok"},
            {"side_slip": 0.2207, "drift_angle_deg": 13.0, "status": "ok"}, None]
    r = p.residuals(pred)
    assert r[:4] == pytest.approx([-1.0, -1.0, 21.0, 12.0]) and list(r[4:]) == [50.0, 50.0]
    assert list(p.residuals(pred, [False, True, False])) == pytest.approx([21.0, 12.0])
    e = p.errors(pred)
    assert e["side_slip_error_over_distance"] == pytest.approx([0.01, 0.21, 1.0])
    assert e["error"] == pytest.approx(np.mean([0.01, 0.21, 1.0]))
    b = p.bins(pred)["slope_deg"]
    assert [(row["label"], row["n"], row["bogged"]) for row in b] == [("10°", 1, 0), ("20°", 2, 1)]
    assert b[1]["side_slip_pct"]["mean"] == pytest.approx(21.0) and b[1]["side_slip_pct"]["unit"] == "%"


def test_a_soil_that_cannot_carry_the_rover_is_far_off_not_an_error():
    """A soil variant a fit may try (the pressure–sinkage modulus at its lower bound) cannot carry
    the rover: its runs are not simulated, their residuals far off, the diagnosis goes on."""
    from moonraker_mj.variants import soil_variant

    p = SummaryProblem(load_summary(Path(__file__).parents[2] / "docs" / "examples" / "thesis-table5"))
    pred = p.predict(soil_variant(p.soil, {"k_scale": 0.02}))
    assert pred == [None, None] and list(p.residuals(pred)) == [50.0, 50.0] and p.errors(pred)["error"] == 1.0


def test_a_soil_tried_leaves_no_table_behind_and_other_errors_are_not_taken_for_far_off(tmp_path, monkeypatch):
    """The table of a soil value a diagnosis tries is kept in memory, not written to the table
    cache (a diagnosis of Table 5 tries about fifty); and only the soil's own inability to carry
    the rover counts as "far off": any other error of the set-up (here a missing file) stops the
    diagnosis instead of scoring every cause as a miss."""
    from moonraker_mj.diagnose.problems import summary as summary_problem
    from moonraker_mj.errors import MoonrakerError
    from moonraker_mj.variants import soil_variant

    cache = tmp_path / "tables"
    cache.mkdir()
    monkeypatch.setenv("MOONRAKER_MJ_TABLES", str(cache))
    path = synth_summary(tmp_path / "t", effect="slope_offset", magnitude=0.0, seed=1, noise_pct=0.2,
                         runs=((10.0, 0.0, 0.05, 1.0),))
    p = SummaryProblem(load_summary(path))
    before = sorted(cache.iterdir())  # the data's own soil's table, made by synth's simulation
    pred = p.predict(soil_variant(p.soil, {"k_scale": 1.3}))
    assert pred[0] is not None and sorted(cache.iterdir()) == before

    def broken(*a, **k):
        raise MoonrakerError("models/moonraker.xml: no such file")

    monkeypatch.setattr(summary_problem, "prepare", broken)
    with pytest.raises(MoonrakerError, match="no such file"):
        p.predict(soil_variant(p.soil, {"k_scale": 1.4}))
