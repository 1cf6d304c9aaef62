"""The scorecard in the authors' metric (moonraker_mj.diagnose.scorecard, ``moonraker scorecard``):
its arithmetic on a hand-made table, the JSON's keys, and held-out folds that never see their
slip angle."""

import json

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.diagnose import OneWheelProblem, diagnose
from moonraker_mj.diagnose.catalogue import apply_causes
from moonraker_mj.diagnose.scorecard import (ROW_KEYS, authors_errors, fitted_causes, held_out_by_slip_angle,
                                             load_anchors, mean_absolute_errors, per_slip_angle, rmse_over_load)
from moonraker_mj.measured import OneWheelDataset, load_one_wheel
from moonraker_mj.parameters import load_soil, load_wheel
from moonraker_mj.synth import synth_one_wheel


def _table():
    """Five conditions of the CMU wheel (r = 58 mm): three at 0°, two at 75°, loads of 10 N."""
    beta = np.radians([0.0, 0.0, 0.0, 75.0, 75.0])
    W = np.full(5, 10.0)
    data = OneWheelDataset(name="t", path="t.csv", slip=np.zeros(5), beta=beta, load=W,
                           outputs={"Fx_N": np.array([1.0, 2.0, 3.0, 0.0, 0.0]),
                                    "Fy_N": np.array([0.0, 0.0, 0.0, -5.0, -5.0]),
                                    "sinkage_m": np.full(5, 0.02)},
                           sd={}, wheel=load_wheel("cmu-k10-smooth"), soil="cmu-lab-sand", model=None, source="")
    pred = {"Fx_N": np.array([2.0, 4.0, 6.0, 5.0, -5.0]),        # errors 1, 2, 3 N at 0°; +5, −5 N at 75°
            "Fy_N": np.array([0.0, 0.0, 0.0, -4.0, -3.0]),       # 75°: 1 and 2 N too little side force
            "sinkage_m": np.array([0.0258, 0.0258, 0.0258, 0.0142, 0.0200])}  # +10 % of r at 0°; −10 %, 0 at 75°
    return data, pred


def test_the_metric_is_the_authors_mean_and_population_sd_per_slip_angle():
    """Signed errors over the measured load in % (Fy: too little side force is negative), sinkage
    in % of r; per slip angle the mean and the population SD (÷ N, not N − 1); MAE in N over
    0–60° only; RMSE over the load over every row."""
    data, pred = _table()
    e = authors_errors(pred, data)
    assert e["Fx"] == pytest.approx([10, 20, 30, 50, -50]) and e["Fy"][3:] == pytest.approx([-10, -20])
    assert e["sinkage"] == pytest.approx([10, 10, 10, -10, 0], abs=1e-9)
    rows = per_slip_angle(e, np.degrees(data.beta), "held_out")
    assert [(r["set"], r["beta_deg"], r["n"]) for r in rows] == [("held_out", 0.0, 3), ("held_out", 75.0, 2)]
    zero, seventy_five = rows
    assert zero["Fx_mean_pct"] == pytest.approx(20.0) and zero["Fx_sd_pct"] == pytest.approx(np.sqrt(200 / 3))
    assert seventy_five["Fx_mean_pct"] == pytest.approx(0.0) and seventy_five["Fx_sd_pct"] == pytest.approx(50.0)
    assert seventy_five["Fy_mean_pct"] == pytest.approx(-15.0) and seventy_five["Fy_sd_pct"] == pytest.approx(5.0)
    assert seventy_five["sinkage_mean_pct_r"] == pytest.approx(-5.0) and seventy_five["sinkage_sd_pct_r"] == pytest.approx(5.0)
    assert zero["sinkage_sd_pct_r"] == pytest.approx(0.0, abs=1e-9)
    mae = mean_absolute_errors(pred, data)  # the 75° rows (5 N off) are not counted
    assert mae == pytest.approx({"Fx": 2.0, "Fy": 0.0, "sinkage_mm": 5.8, "n": 3})
    rm = rmse_over_load(pred, data)
    assert rm["Fx"] == pytest.approx(np.sqrt((0.01 + 0.04 + 0.09 + 0.25 + 0.25) / 5))
    assert rm["Fy"] == pytest.approx(np.sqrt((0.01 + 0.04) / 5))
    # a mirrored slip angle: our Fy is positive for β < 0, the side force opposing the sliding alike
    data.beta[3:] *= -1
    pred["Fy_N"][3:] *= -1
    data.outputs["Fy_N"][3:] *= -1
    assert authors_errors(pred, data)["Fy"][3:] == pytest.approx([-10, -20])


def test_the_anchors_file_of_the_cmu_wheel_reads():
    """The package's anchors for the CMU wheel: the authors' base model per slip angle and the
    3D-RFT MAEs, as the shared scorecard gives them."""
    a = load_anchors("cmu-k10-smooth")
    base = a["models"]["without_soil_flow"]
    assert [r["beta_deg"] for r in base["rows"]] == [0, 15, 30, 45, 60, 75, 90]
    assert base["rows"][-1]["Fx_mean_pct"] == -60.9 and base["rows"][-1]["Fy_sd_pct"] == 79.6
    assert set(base["rows"][0]) == {"beta_deg", *ROW_KEYS}
    assert a["models"]["rft_sand"]["mae"] == {"Fx": 2.88, "Fy": 1.60}
    assert load_anchors("pfm2") is None


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A synthetic dataset with a hidden cohesion (slip angles 0, 8, 16, 30°) and the set the
    diagnosis fits to it, written to a sets folder of its own."""
    tmp = tmp_path_factory.mktemp("scorecard")
    path = synth_one_wheel(tmp / "d", effect="cohesion", magnitude=800.0, seed=3)
    res = diagnose(path, max_causes=1, set_dir=tmp / "sets")
    return path, res, res["extended_set"]["soil_path"]


def test_a_fitted_set_records_what_reproduces_its_fit(fitted):
    """The written set's [fit] names its causes, their SI values and its base set: the
    scorecard's start for each held-out fold."""
    _, res, soil_path = fitted
    causes, values, base = fitted_causes(load_soil(soil_path))
    assert [c.name for c in causes] == res["causes"] == ["cohesion"] and base == "toyoura"
    assert values["c"] == pytest.approx(res["fitted"]["c"]["value"])
    with pytest.raises(MoonrakerError, match="--set toyoura: a literature set"):
        fitted_causes(load_soil("toyoura"))


def test_the_shipped_fitted_set_can_be_scored():
    """The shipped cmu-lab-sand-fitted carries one record: main's provenance and domain beside the
    causes, values and base set the scorecard refits; its data are the rows up to 75° and the
    static tests (which the scorecard's folds then take too); its soil values are the ones its
    causes give from the base set (the record reproduces the set, not a copy of other numbers)."""
    soil = load_soil("cmu-lab-sand-fitted")
    causes, values, base = fitted_causes(soil)
    assert base == "cmu-lab-sand" and len(causes) == len(soil.meta.fit["causes"]) == 15
    assert {"data", "command", "version", "wheel", "valid_for", "domain", "static_tests"} <= set(soil.meta.fit)
    assert "and 3 static tests" in soil.meta.fit["data"] and "--static-tests" not in soil.meta.fit["command"]
    rebuilt, _ = apply_causes(load_soil(base), causes, values)
    for k in ("c", "phi", "k_phi", "k_iso", "n1", "kappa"):
        assert getattr(rebuilt.values, k) == pytest.approx(getattr(soil.values, k), rel=1e-12)


def test_the_scorecard_json_has_the_issue_keys(fitted, capsys, tmp_path):
    """``moonraker scorecard --json``: exactly wheel, rows, mae_N, rmse_over_load; a row per set and
    slip angle with the issue's keys; the PNG written."""
    path, _, soil_path = fitted
    png = tmp_path / "card.png"
    assert main(["scorecard", str(path), "--set", soil_path, "--json", "--quiet", "--plot", str(png)]) == 0
    card = json.loads(capsys.readouterr().out)
    assert set(card) == {"wheel", "rows", "mae_N", "rmse_over_load"} and card["wheel"] == load_one_wheel(path).wheel.meta.name
    keys = {"set", "beta_deg", "n", *ROW_KEYS}
    assert all(set(r) == keys for r in card["rows"])
    assert {(r["set"], r["beta_deg"]) for r in card["rows"]} == {
        (s, b) for s in ("baseline", "in_sample", "held_out") for b in (0.0, 8.0, 16.0, 30.0)}
    assert set(card["mae_N"]) == set(card["rmse_over_load"]) == {"baseline", "in_sample", "held_out"}
    assert set(card["mae_N"]["held_out"]) == {"Fx", "Fy", "sinkage_mm"}
    # the hidden cohesion found: the fitted set is far better than the base, held out too
    assert card["rmse_over_load"]["held_out"]["Fx"] < 0.5 * card["rmse_over_load"]["baseline"]["Fx"]
    assert png.stat().st_size > 10_000
    assert main(["scorecard", str(path), "--quiet"]) == 0  # without a fitted set: the base set alone
    out = capsys.readouterr().out
    assert "base set" in out and "held out" not in out


def test_each_held_out_fold_never_sees_its_slip_angle(fitted):
    """The set fitted for a held-out slip angle is the same whatever that slip angle's rows hold
    (their measured forces changed by half the load), while the folds that fit them change."""
    path, res, soil_path = fitted
    causes, values, _ = fitted_causes(load_soil(soil_path))
    data = load_one_wheel(path)
    _, folds = held_out_by_slip_angle(OneWheelProblem(data), causes, values)
    b = np.round(np.degrees(data.beta))
    changed = data.subset(np.ones(len(data), bool))
    changed.outputs["Fx_N"] = np.where(b == 16.0, changed.outputs["Fx_N"] + 0.5 * data.load, changed.outputs["Fx_N"])
    _, folds2 = held_out_by_slip_angle(OneWheelProblem(changed), causes, values)
    for f, f2 in zip(folds, folds2):
        assert f["test"].sum() == np.sum(b == f["beta_deg"])
        if f["beta_deg"] == 16.0:
            assert f2["values"]["c"] == f["values"]["c"]
        else:
            assert abs(f2["values"]["c"] - f["values"]["c"]) > 1.0


def test_the_scorecard_refuses_what_it_cannot_score(fitted, tmp_path, capsys):
    """A literature set as --set, and a dataset of one slip angle: one line naming the problem."""
    path, _, _ = fitted
    assert main(["scorecard", str(path), "--set", "toyoura"]) == 2
    assert "not one fitted by moonraker diagnose" in capsys.readouterr().err
    one = synth_one_wheel(tmp_path / "one", effect="none", seed=1, slip_angles_deg=[10.0])
    assert main(["scorecard", str(one)]) == 2
    assert "one slip angle only" in capsys.readouterr().err


def test_the_scorecard_scores_the_rows_selected_and_refuses_a_bad_selection(fitted, capsys):
    """``--select``: only the slip angles it keeps are scored (base, in sample and held out, the
    folds refitted on them alone); a condition the rows do not have is refused by name."""
    path, _, soil_path = fitted
    assert main(["scorecard", str(path), "--set", soil_path, "--select", "slip_angle_deg <= 16", "--json",
                 "--quiet"]) == 0
    card = json.loads(capsys.readouterr().out)
    assert set(card) == {"wheel", "rows", "mae_N", "rmse_over_load"}
    assert {r["beta_deg"] for r in card["rows"]} == {0.0, 8.0, 16.0}
    assert main(["scorecard", str(path), "--select", "depth_m < 1"]) == 2
    assert "'depth_m' is not a condition of these rows" in capsys.readouterr().err


def test_the_scorecard_scores_the_set_at_rest_and_refits_its_folds_as_its_diagnosis_did(fitted, tmp_path, monkeypatch):
    """Data with static tests (the wheel pushed straight down; here the base soil's own curve,
    named in the manifest): the card adds the static sinkage RMSE of the base and the fitted set,
    and the held-out folds are refitted with the static tests exactly where the set's diagnosis
    had them (its record's ``static_tests``): a set fitted on the rows alone is refitted on them
    alone, one fitted with them (one cause, seconds) with them."""
    from moonraker_mj.diagnose import scorecard as sc
    from moonraker_mj.terramechanics import WheelSoilModel

    path, _, soil_rows = fitted
    data = load_one_wheel(path)
    loads = np.linspace(1.0, 3.0 * float(np.median(data.load)), 30)
    z = WheelSoilModel(load_soil(data.soil), data.wheel).static_sinkages(loads)[0]
    (tmp_path / "d_static.csv").write_text("test,load_N,sinkage_m\n" + "".join(
        f"{t},{W:.6g},{h + 1e-4 * t:.8g}\n" for t in (1, 2) for W, h in zip(loads, z)))
    for ext in (".csv", ".toml"):
        (tmp_path / f"d{ext}").write_text(path.with_suffix(ext).read_text())
    toml = tmp_path / "d.toml"
    toml.write_text(toml.read_text() + '\n[static]\nfile = "d_static.csv"\n')
    soil_static = diagnose(tmp_path / "d.csv", max_causes=1, set_dir=tmp_path / "sets")["extended_set"]["soil_path"]
    assert "static_tests" in load_soil(soil_static).meta.fit and "static_tests" not in load_soil(soil_rows).meta.fit
    seen = []
    real = sc.held_out_by_slip_angle
    monkeypatch.setattr(sc, "held_out_by_slip_angle", lambda p, *a, **k: (seen.append(p.static), real(p, *a, **k))[1])
    cards = {label: sc.scorecard(tmp_path / "d.csv", s) for label, s in (("rows", soil_rows), ("static", soil_static))}
    assert seen[0] is None and seen[1] is not None  # the folds' problem: without, then with the static tests
    for label, card in cards.items():
        st = card["static_tests"]
        assert st["tests"] == 2 and st["in_folds"] is (label == "static")
        assert set(st["sinkage_rmse_mm"]) == {"baseline", "in_sample"} and st["sinkage_rmse_mm"]["baseline"] < 0.2
    assert "static_tests" not in sc.scorecard(path, soil_rows)  # data without static tests: the issue's keys alone
    lines = sc.scorecard_lines(cards["static"])
    assert lines[-1].startswith("the wheel pushed straight down (2 static tests, in every held-out fold's training data)")
