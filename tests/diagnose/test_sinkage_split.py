"""The sinkage split: the model at the measured sinkage tells a wrong pressure–sinkage law from
wrong force laws."""

import math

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



def _side_wall_data(tmp_path, scale, noise=0.005, seed=4, options=None, soil=None):
    """One-wheel data of the CMU wheel on cmu-lab-sand with the side wall × ``scale``, at slip
    angles where it is large (synth's plan stops at 30°, where it is within the noise)."""
    import numpy as np

    from moonraker_mj.terramechanics import WheelSoilModel
    from moonraker_mj.variants import soil_variant

    p0 = OneWheelProblem(load_one_wheel(synth_one_wheel(tmp_path / "ref", effect="none", soil="cmu-lab-sand",
                                                        wheel="cmu-k10-smooth", load=20.0)))
    model = WheelSoilModel(soil_variant(p0.soil, {"bulldozing_scale": scale, **(soil or {})}), "cmu-k10-smooth",
                           {**p0.options, **(options or {})})
    S, B = (x.ravel() for x in np.meshgrid([-0.5, -0.2, 0.1, 0.3, 0.5, 0.8], np.radians([0, 30, 45, 60, 75])))
    W = np.full(S.size, 20.0)
    res = model.at_load(S, B, W)
    rng = np.random.default_rng(seed)
    sd = noise * W
    cols = {"slip_ratio": S, "slip_angle_deg": np.degrees(B), "load_N": W,
            "Fx_N": res.Fx + rng.normal(0, sd), "Fy_N": res.Fy + rng.normal(0, sd),
            "sinkage_m": res.sinkage_m + rng.normal(0, 2e-4, S.size), "Fx_N_sd": sd, "Fy_N_sd": sd,
            "sinkage_m_sd": np.full(S.size, 2e-4)}
    path = tmp_path / f"wall{scale:g}.csv"
    path.write_text(",".join(cols) + "\n" + "\n".join(",".join(f"{cols[k][i]:.10g}" for k in cols)
                                                        for i in range(S.size)) + "\n")
    path.with_suffix(".toml").write_text((tmp_path / "ref.toml").read_text())
    return load_one_wheel(path)


def _median(rows, key):
    vals = sorted(r[key] for r in rows if r[key] is not None)
    return vals[len(vals) // 2], len(vals)


@pytest.mark.parametrize("scale", [0.4, 3.0])
def test_the_force_split_finds_a_side_wall_of_another_size(tmp_path, scale):
    p = OneWheelProblem(_side_wall_data(tmp_path, scale))
    rows = p.force_split(p.soil)["rows"]
    b, n_b = _median(rows, "side_wall_factor")
    mu, n_mu = _median(rows, "shear_factor")
    assert n_b >= 10 and n_mu >= 20
    assert b == pytest.approx(scale, rel=0.1)
    assert mu == pytest.approx(1.0, abs=0.05)  # the shear law is right
    assert all(r["side_wall_factor"] is None for r in rows if r["slip_angle_deg"] == 0.0)  # no wall at β = 0
    for r in rows:  # a factor comes with its standard error, and only determined ones are given
        for k in ("shear_factor", "side_wall_factor"):
            assert (r[k] is None) == (r[k + "_se"] is None)
            assert r[k + "_se"] is None or r[k + "_se"] <= 0.25


def test_the_force_split_holds_the_front_wall_as_modelled(tmp_path):
    """Data with the front wall of skid bulldozing and a side wall × 3: split with the front wall
    in the model, the side wall is still read as 3 and the shear as right, and the front wall's
    part is there only where the rim turns slower than the wheel travels."""
    from moonraker_mj.variants import soil_variant

    p = OneWheelProblem(_side_wall_data(tmp_path, 3.0, soil={"front_wall_scale": 1.0}))
    rows = p.force_split(soil_variant(p.soil, {"front_wall_scale": 1.0}))["rows"]
    b, n_b = _median(rows, "side_wall_factor")
    mu, _ = _median(rows, "shear_factor")
    assert n_b >= 10 and b == pytest.approx(3.0, rel=0.1) and mu == pytest.approx(1.0, abs=0.05)
    for r in rows:  # the sliding share w = 1 − rω/|v|: the wall is there only where the rim lags the travel
        c, s = math.cos(math.radians(r["slip_angle_deg"])), r["slip"]
        w = max(0.0, 1.0 - (c * (1.0 + s) if s < 0 else c / (1.0 - s)))
        f = r["parts_N"]["Fx_front_wall"]
        assert (f == 0.0) if w == 0.0 else (f < 0.0), (s, r["slip_angle_deg"], f)


def test_the_force_split_finds_weaker_shear(tmp_path):
    data = load_one_wheel(synth_one_wheel(tmp_path / "phi", effect="friction_angle", magnitude=20.0, seed=3))
    p = OneWheelProblem(data)  # the data's soil has φ = 20° instead of Toyoura's
    mu, n_mu = _median(p.force_split(p.soil)["rows"], "shear_factor")
    assert n_mu >= 40 and mu < 0.8  # the data needs less shear than the model gives


def test_the_sinkage_split_reports_the_force_split(tmp_path):
    p = OneWheelProblem(_side_wall_data(tmp_path, 3.0))
    sp = p.sinkage_split(p.soil)
    walls = {g["group"]: g["side_wall_factor_median"] for g in sp["groups"]}
    assert walls[0.0] is None  # no side wall to scale at β = 0
    assert all(v == pytest.approx(3.0, rel=0.1) for g, v in walls.items() if g >= 45)
    assert all(g["shear_factor_median"] == pytest.approx(1.0, abs=0.05) for g in sp["groups"])
    line = sp["reading"][-1]
    assert line.startswith("force split: at the measured sinkage the measured forces need the shear × 0.9")
    assert "the side wall × 2." in line or "the side wall × 3." in line


def test_the_force_split_holds_an_undetermined_side_wall_at_one(tmp_path):
    """The thesis's bulldozing form drags at β = 0 (F_xb = −F_s) with no lateral part: the wall's
    factor is not determined there, and the shear factor is found with the wall held at 1."""
    opts = {"bulldozing": "thesis_eq26"}
    p = OneWheelProblem(_side_wall_data(tmp_path, 1.0, options=opts), {**OneWheelProblem(
        _side_wall_data(tmp_path, 1.0)).options, **opts})
    rows = [r for r in p.force_split(p.soil)["rows"] if r["slip_angle_deg"] == 0.0]
    assert all(r["parts_N"]["Fx_side_wall"] < -0.05 * 20.0 for r in rows)  # a real drag to account for
    assert all(r["side_wall_factor"] is None for r in rows)
    mus = [r["shear_factor"] for r in rows if r["shear_factor"] is not None]
    assert len(mus) >= 4 and all(m == pytest.approx(1.0, abs=0.1) for m in mus)
