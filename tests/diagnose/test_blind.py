"""The diagnosis, blind: effects hidden in synthetic data must be found, measured and fixed.

Effects and magnitudes are drawn (seeded) across the whole catalogue; nothing in the written
files names the effect. The diagnosis must name the right cause first, recover its magnitude
within 3 standard errors or 25 % of the effect, and cut the held-out error at least in half. A
null dataset must give ``none``; effects outside the catalogue must not be attributed confidently.
"""

import math

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, base_value, diagnose
from moonraker_mj.parameters import load_soil
from moonraker_mj.synth import synth_one_wheel, synth_traverse

# per cause: ranges of the truth (display units) that move the forces by clearly more than noise
DRAWS = {
    "cohesion": [(400.0, 1500.0)],
    "friction_angle": [(31.0, 34.0), (42.0, 45.0)],
    "pressure_sinkage_modulus": [(0.25, 0.45), (2.5, 4.0)],
    "sinkage_exponent": [(1.25, 1.4), (1.95, 2.1)],
    "slip_sinkage": [(0.9, 1.3)],
    "shear_modulus": [(0.25, 0.45), (2.5, 3.5)],
    "rear_ratio": [(0.95, 1.1)],
    "max_stress_angle": [((0.15, 0.2), (0.35, 0.45))],
    "side_force_scale": [(2.5, 4.0)],
    "grouser_effectiveness": [(0.35, 0.6)],
    "speed_dependence": [(0.3, 0.45)],
}
ONE_WHEEL = [c for c in CATALOGUE.values() if "one_wheel" in c.applies]


def _cases():
    rng = np.random.default_rng(20261214)
    out = []
    for cause in ONE_WHEEL:
        for k, rng_spec in enumerate(DRAWS[cause.name]):
            if isinstance(rng_spec[0], tuple):
                mag = tuple(float(rng.uniform(*r)) for r in rng_spec)
            else:
                mag = float(rng.uniform(*rng_spec))
            out.append(pytest.param(cause.name, mag, id=f"{cause.name}-{k}"))
    return out


def test_every_one_wheel_cause_is_drawn():
    assert {c.name for c in ONE_WHEEL} == set(DRAWS)


@pytest.mark.parametrize("effect, magnitude", _cases())
def test_hidden_effect_found_measured_and_fixed(tmp_path, effect, magnitude):
    wheel = "pfm2" if effect == "grouser_effectiveness" else "pfm2-smooth"
    path = synth_one_wheel(tmp_path / "data", effect=effect, magnitude=magnitude, wheel=wheel, seed=7)
    text = path.read_text() + path.with_suffix(".toml").read_text()
    assert effect not in text  # nothing in the files names the effect
    res = diagnose(path, write_set=False)
    assert res["cause"] == effect, (res["verdict"], [c["name"] for c in res["candidates"][:3]])
    cand = res["candidates"][0]
    soil = load_soil("toyoura")
    for p, truth in zip(CATALOGUE[effect].params, np.atleast_1d(magnitude)):
        got, se = cand["params"][p.name], cand["stderr"][p.name]
        size = abs(truth - base_value(p.name, soil) * p.display)
        assert abs(got - truth) <= max(3 * se, 0.25 * size), (p.name, got, se, truth)
    g = res["gain"]  # the model's part of the held-out error (noise removed) at least halved
    assert g["held_out_model_error_after"] <= 0.5 * g["held_out_model_error_before"], g
    assert g["held_out_error_after"] < g["held_out_error_before"]


def test_null_dataset_gives_no_cause(tmp_path):
    for seed in (1, 2, 3):
        res = diagnose(synth_one_wheel(tmp_path / f"null{seed}", effect="none", seed=seed), write_set=False)
        assert res["cause"] == "none" and res["verdict"] == "no discrepancy beyond noise"
        assert res["extended_set"] is None


@pytest.mark.parametrize("effect, magnitude", [("fx_offset", 1.5), ("sinkage_offset", 0.004)])
def test_effect_outside_the_catalogue_is_not_attributed(tmp_path, effect, magnitude):
    res = diagnose(synth_one_wheel(tmp_path / "out", effect=effect, magnitude=magnitude, seed=5), write_set=False)
    assert res["cause"] == "unexplained", res["verdict"]
    assert "outside the catalogue" in res["verdict"]


def test_confounded_causes_are_reported_with_a_separating_measurement(tmp_path):
    """At a single load the pressure–sinkage exponent and modulus cannot be told apart; the
    diagnosis says so and proposes a measurement at another load."""
    import csv

    path = synth_one_wheel(tmp_path / "d", effect="sinkage_exponent", magnitude=1.5, seed=3)
    rows = list(csv.DictReader(open(path)))
    keep = [r for r in rows if abs(float(r["load_N"]) - 16.985) < 0.01]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(keep)
    res = diagnose(path, write_set=False)
    names = {res["cause"]} | {c["name"] for c in res["confounded_with"]}
    assert {"pressure_sinkage_modulus", "sinkage_exponent"} <= names, res["verdict"]
    sep = res["confounded_with"][0]["separate_by"]
    assert sep["difference_sigma"] > 2 and abs(sep["load_N"] - 16.985) > 1.0  # measure at another load


def test_the_extension_is_a_fitted_set_usable_by_name(tmp_path, monkeypatch):
    from moonraker_mj.terramechanics import WheelSoilModel

    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=700.0, seed=4)
    res = diagnose(path)
    name = res["extended_set"]["soil"]
    soil = load_soil(name)
    assert soil.meta.kind == "fitted" and soil.values.c == pytest.approx(res["fitted"]["c"]["value"])
    assert load_soil("toyoura").values.c == 0.0  # the literature set is untouched
    WheelSoilModel(name, "pfm2-smooth").at_load(0.2, 0.0, 17.0)


@pytest.mark.slow
def test_hidden_effect_in_traverses(tmp_path):
    """A traverse dataset (four runs of 30 s): a slope that was 2° steeper than recorded."""
    rng = np.random.default_rng(11)
    mag = float(rng.uniform(1.5, 2.5))
    path = synth_traverse(tmp_path / "trav", effect="slope_offset", magnitude=mag, seed=3)
    res = diagnose(path, write_set=False)
    assert res["cause"] == "slope_offset", res["verdict"]
    got = res["fitted"]["slope_offset"]
    assert abs(got["value"] - mag) <= max(3 * got["stderr"], 0.25 * mag)
    assert res["gain"]["held_out_model_error_after"] <= 0.5 * res["gain"]["held_out_model_error_before"]
    assert math.isfinite(res["wall_s"]) and res["wall_s"] < 300
