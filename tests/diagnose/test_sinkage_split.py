"""The sinkage split: the model at the measured sinkage tells a wrong pressure–sinkage law from
wrong force laws."""

import pytest

from moonraker_mj.diagnose import BEARING_OK, OneWheelProblem
from moonraker_mj.measured import load_one_wheel
from moonraker_mj.synth import synth_one_wheel


def _split(tmp_path, effect, magnitude):
    data = load_one_wheel(synth_one_wheel(tmp_path / effect, effect=effect, magnitude=magnitude, seed=3))
    p = OneWheelProblem(data)
    return p.sinkage_split(p.soil)


def test_a_softer_soil_is_named_in_the_pressure_sinkage_law(tmp_path):
    sp = _split(tmp_path, "pressure_sinkage_modulus", 0.3)
    ratios = [g["bearing_ratio_median"] for g in sp["groups"]]
    assert min(ratios) > BEARING_OK[1]  # the literature modulus carries more than the load there
    assert sp["reading"][0].startswith("pressure–sinkage law: at the measured sinkage the soil would carry")
    # given the measured sinkage the force coefficients are right: the error came through the sinkage
    assert sp["force_rmse_over_load_at_measured_sinkage"] < 0.5 * sp["force_rmse_over_load"]
    assert "comes through the predicted sinkage" in sp["reading"][1]


def test_a_force_offset_is_named_in_the_force_laws(tmp_path):
    sp = _split(tmp_path, "fx_offset", 3.0)
    assert all(BEARING_OK[0] <= g["bearing_ratio_median"] <= BEARING_OK[1] for g in sp["groups"])
    assert "carries the measured load" in sp["reading"][0]
    assert sp["force_rmse_over_load_at_measured_sinkage"] == pytest.approx(sp["force_rmse_over_load"], rel=0.2)
    assert "lies in the shear, side-wall or bulldozing laws" in sp["reading"][1]


def test_no_split_without_measured_sinkage(tmp_path):
    path = synth_one_wheel(tmp_path / "d", effect="none", seed=1)
    rows = [line.split(",") for line in path.read_text().splitlines()]
    keep = [j for j, name in enumerate(rows[0]) if not name.startswith("sinkage_m")]
    path.write_text("\n".join(",".join(r[j] for j in keep) for r in rows) + "\n")
    data = load_one_wheel(path)
    assert "sinkage_m" not in data.outputs
    p = OneWheelProblem(data)
    assert p.sinkage_split(p.soil) is None


def test_data_the_model_explains_blames_no_law(tmp_path):
    sp = _split(tmp_path, "none", 0.0)
    assert "carries the measured load" in sp["reading"][0]
    assert sp["reading"][1].startswith("force laws: the forces are within the noise")
