"""The diagnosis, blind: effects hidden in synthetic data must be found, measured and fixed.

Effects and magnitudes are drawn (seeded) across the whole catalogue; nothing in the written
files names the effect. The diagnosis must name the right cause first, recover its magnitude
within 3 standard errors or 25 % of the effect, and cut the held-out error at least in half. A
null dataset must give ``none``; effects outside the catalogue must not be attributed confidently.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, QUICK, base_value, diagnose
from moonraker_mj.diagnose.selection import SAME_ERROR
from moonraker_mj.parameters import load_soil
from moonraker_mj.synth import PLAN_LOAD_N, synth_one_wheel, synth_traverse

# per cause: ranges of the truth (display units) that move the forces by clearly more than noise —
# an error of at least about twice the noise RMS, so that the held-out error, noise included, can halve
DRAWS = {
    "cohesion": [(400.0, 1500.0)],
    "friction_angle": [(29.0, 32.0), (42.0, 45.0)],
    "pressure_sinkage_modulus": [(0.25, 0.45), (2.5, 4.0)],
    "sinkage_exponent": [(1.25, 1.4), (1.95, 2.1)],
    "slip_sinkage": [(0.9, 1.3)],
    "slip_angle_sinkage": [(2.6, 3.0)],  # weak at the synthetic plan's β ≤ 30° (1 − cos β ≤ 0.13)
    "shear_modulus": [(0.25, 0.45), (2.5, 3.5)],
    "rear_ratio": [(0.95, 1.1)],
    "max_stress_angle": [((0.15, 0.2), (0.35, 0.45))],
    "side_force_scale": [(2.5, 4.0)],
    "grouser_effectiveness": [(0.35, 0.6)],
    "speed_dependence": [(0.3, 0.45)],
    "wheel_radius": [(0.55, 0.65), (1.7, 2.0)],
    "wheel_width": [(0.5, 0.65), (1.5, 1.8)],
    # the slip radius × 0.85 or 1.15–1.25: the written slip is the rim's, the wheel rolls at another radius
    "slip_radius": [(0.82, 0.88), (1.15, 1.25)],
    "sliding_sinkage": [(2.4, 3.0)],  # w sin β ≤ 0.57 × 0.5 in the synthetic plan (braked rows, β ≤ 30°)
    "skid_sinkage": [(1.1, 1.6)],  # w ≤ 0.5 (the braked rows); below ~1 the held-out error cannot halve over the noise
    "rim_friction": [(24.0, 30.0)],  # δ below Toyoura's φ = 38°
    # the front wall of a 10–20 mm rut, mobilised by w ≤ 0.5 in the braked rows only: about 0.26 × the
    # noise per unit scale, so the scale must be ~11 to move the forces by ~3 × the noise
    "skid_bulldozing": [(11.0, 14.0)],
    # the relief removes at most the side wall's longitudinal part of a driven wheel, a few % of the
    # load: it is hidden in data like the CMU rig's (its sand and wheel, slip angles to 60°) from a
    # testbed with 1 % force noise (PLANS), where it can halve the held-out error
    "side_wall_relief": [(3.0, 8.0)],
    # the side face's shear is the side wall's push × tanδ at most, so like the relief it is hidden in
    # data like the CMU rig's (slip angles to 60°, 1 % force noise; PLANS)
    "side_face_shear": [(0.7, 1.5)],
    # residual share K_r and softening length j_s [mm]: a driven wheel at high slip shears its soil by
    # several j_s, so its thrust falls by about (1 − K_r)
    "shear_softening": [((0.45, 0.7), (20.0, 40.0))],
    # the rig's load (W0 in N, k in N/mm): hidden only by a noisy load reading (PLANS: 10 % of the
    # load, the forces to 1 %), which moves a toyoura wheel's forces by ~2 × their noise
    "rig_load": [((18.0, 24.0), (0.2, 0.4))],
    # the sinkage gauge's zero error [mm]: 4–10 × the sinkage noise (0.5 mm) on every row, either way
    "sinkage_offset": [(2.0, 5.0), (-5.0, -2.0)],
    # the skid side wall moves the lateral push of the rows whose rim turns slower than they travel
    # (w = 1 − (1 + s) cos β: 0.5–0.75 braked at s = −0.5, 1 − cos β rolling freely) by k_w w F_s
    # |sin β|(1 − |sin β|): hidden in data like the CMU rig's at 0.5 % force noise (PLANS), where
    # k_w = 2–3 moves the forces by about twice the noise (k_w = 1 at 1 % noise: 0.4 σ)
    "skid_side_wall": [(2.0, 3.0)],
    # a law without a fitted parameter (no magnitude to draw): the normal stresses' fore–aft resistance
    # of a wheel sliding along its axle, hidden in data like the CMU rig's with a 90° slip angle (PLANS)
    "sideways_ploughing": [None],
}
# effects that move no force (or hardly: a wider or narrower wheel at the same load sinks less or more,
# its forces over the load hardly change): their gain is in the held-out sinkage, the force error stays
SINKAGE_ONLY = {"sinkage_offset", "wheel_width"}
# the test plan an effect needs to show, where it is not the default (toyoura, pfm2-smooth, 0–30°, 2 %)
PLANS = {
    "grouser_effectiveness": {"wheel": "pfm2"},
    # the slip radius is the slip the grousers' passive force sees (and the slip laws, off on toyoura)
    "slip_radius": {"wheel": "pfm2"},
    "side_wall_relief": {"soil": "cmu-lab-sand", "wheel": "cmu-k10-smooth", "slip_angles_deg": (0, 15, 30, 45, 60),
                         "noise": 0.01},
    "side_face_shear": {"soil": "cmu-lab-sand", "wheel": "cmu-k10-smooth", "slip_angles_deg": (0, 15, 30, 45, 60),
                        "noise": 0.01},
    "rig_load": {"noise": 0.01, "load_noise": 0.1},
    "sideways_ploughing": {"soil": "cmu-lab-sand", "wheel": "cmu-k10-smooth", "slip_angles_deg": (0, 30, 60, 90),
                           "noise": 0.01},
    "skid_side_wall": {"soil": "cmu-lab-sand", "wheel": "cmu-k10-smooth", "slip_angles_deg": (0, 15, 30, 45, 60),
                       "noise": 0.005},
}
ONE_WHEEL = [c for c in CATALOGUE.values() if "one_wheel" in c.applies]


def _cases():
    rng = np.random.default_rng(20261214)
    out = []
    for cause in ONE_WHEEL:
        for k, rng_spec in enumerate(DRAWS[cause.name]):
            if rng_spec is None:  # no parameter: nothing to draw
                mag = ()
            elif isinstance(rng_spec[0], tuple):
                mag = tuple(float(rng.uniform(*r)) for r in rng_spec)
            else:
                mag = float(rng.uniform(*rng_spec))
            out.append(pytest.param(cause.name, mag, id=f"{cause.name}-{k}"))
    return out


def test_every_one_wheel_cause_is_drawn():
    assert {c.name for c in ONE_WHEEL} == set(DRAWS)


def test_every_cause_has_a_default_magnitude_that_changes_something():
    """`moonraker synth --effect NAME` without --magnitude must hide an effect, not the base model."""
    from moonraker_mj.synth import default_magnitude

    soil = load_soil("toyoura")
    for cause in CATALOGUE.values():
        if not cause.params:  # a law switched on by its constants: they must differ from the set's
            assert default_magnitude(cause.name) == () and cause.fixed, cause.name
            assert any(getattr(soil.values, k) != v for k, v in cause.fixed), cause.name
            continue
        mags = np.atleast_1d(default_magnitude(cause.name))
        base = [base_value(p.name, soil) * p.display for p in cause.params]
        assert len(mags) == len(base) and not np.allclose(mags, base), (cause.name, mags, base)


@pytest.mark.parametrize("effect, magnitude", _cases())
def test_hidden_effect_found_measured_and_fixed(tmp_path, effect, magnitude):
    plan = {"soil": "toyoura", "wheel": "pfm2-smooth", **PLANS.get(effect, {})}
    path = synth_one_wheel(tmp_path / "data", effect=effect, magnitude=magnitude, seed=7, **plan)
    text = path.read_text() + path.with_suffix(".toml").read_text()
    assert effect not in text  # nothing in the files names the effect
    res = diagnose(path, write_set=False)
    assert res["cause"] == effect, (res["verdict"], [c["name"] for c in res["candidates"][:3]])
    cand = res["candidates"][0]
    soil = load_soil(plan["soil"])
    for p, truth in zip(CATALOGUE[effect].params, np.atleast_1d(magnitude)):
        got, se = cand["params"][p.name], cand["stderr"][p.name]
        # the size of the effect against no change (the rig's load: against the plan's median load)
        size = abs(truth - base_value(p.name, soil, {"rig_load_N": PLAN_LOAD_N}) * p.display)
        assert abs(got - truth) <= max(3 * se, 0.25 * size), (p.name, got, se, truth)
    g = res["gain"]  # the held-out error (noise included) at least halved
    if effect in SINKAGE_ONLY:  # (the width moves the forces a hair: the same error within SAME_ERROR)
        assert g["held_out_sinkage_rmse_after_m"] <= 0.5 * g["held_out_sinkage_rmse_before_m"], g
        same = 0.0 if effect == "sinkage_offset" else SAME_ERROR
        assert g["held_out_error_after"] <= g["held_out_error_before"] * (1.0 + same), g
    else:
        assert g["held_out_error_after"] <= 0.5 * g["held_out_error_before"], g


def test_null_dataset_gives_no_cause(tmp_path):
    for seed in (1, 2, 3):
        res = diagnose(synth_one_wheel(tmp_path / f"null{seed}", effect="none", seed=seed), write_set=False)
        assert res["cause"] == "none" and res["verdict"] == "no discrepancy beyond noise"
        assert res["extended_set"] is None


def test_sideways_ploughing_is_not_named_on_data_without_it(tmp_path):
    """The plan that shows the sideways-ploughing law (a CMU-like wheel and sand, a 90° slip angle,
    1 % noise) without the law: no cause, and the law not among the leading candidates (on it, the
    law without a parameter makes χ² worse, and BIC has no parameter to charge it for)."""
    plan = PLANS["sideways_ploughing"]
    for seed in (1, 2):
        res = diagnose(synth_one_wheel(tmp_path / f"null{seed}", effect="none", seed=seed, **plan), write_set=False)
        assert res["cause"] == "none", res["verdict"]
        assert "sideways_ploughing" not in [c["name"] for c in res["candidates"][:3]]


def test_skid_side_wall_is_not_named_on_data_without_it(tmp_path):
    """The plan that shows the skid side wall (a CMU-like wheel and sand, slip angles to 60°, 0.5 %
    noise) without it: no cause, and the skid side wall not among the leading candidates."""
    res = diagnose(synth_one_wheel(tmp_path / "null", effect="none", seed=3, **PLANS["skid_side_wall"]),
                   write_set=False)
    assert res["cause"] == "none", res["verdict"]
    assert "skid_side_wall" not in [c["name"] for c in res["candidates"][:3]]


def test_residual_beyond_noise_that_no_cause_reduces_is_unexplained(tmp_path):
    """Data without an effect but with the stated noise a third of the real one: the residual is
    far beyond the stated noise and no cause helps, so the origin is outside the catalogue."""
    import csv

    path = synth_one_wheel(tmp_path / "d", effect="none", seed=2, noise=0.06)
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        for k in ("Fx_N_sd", "Fy_N_sd"):
            r[k] = str(float(r[k]) / 3)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    res = diagnose(path, write_set=False)
    assert res["cause"] == "unexplained" and "outside the catalogue" in res["verdict"], res["verdict"]
    assert res["extended_set"] is None


def test_a_noisy_load_reading_without_a_rig_law_is_not_blamed_on_the_rig(tmp_path):
    """The plan's three load levels read with 10 % noise (forces to 1 %): the base model, fed the
    readings, is off beyond noise, but the rig's load law cannot make three load levels, so the
    load noise is not attributed to it (nor, confidently, to anything else)."""
    res = diagnose(synth_one_wheel(tmp_path / "d", effect="none", seed=7, noise=0.01, load_noise=0.1),
                   write_set=False)
    assert res["cause"] == "unexplained", res["verdict"]
    assert "rig_load" not in [c["name"] for c in res["candidates"][:3]]


def test_a_fitted_rig_load_is_written_as_the_rig_s_not_as_a_calibration(tmp_path):
    """The rig's law belongs to the test: it is written to a rig file of its own (SI, with its
    standard errors), not to the calibration that simulations take with --calibration."""
    import json

    path = synth_one_wheel(tmp_path / "d", effect="rig_load", magnitude=(20.0, 0.3), seed=7, **PLANS["rig_load"])
    res = diagnose(path, set_dir=tmp_path / "sets")
    ext = res["extended_set"]
    assert res["cause"] == "rig_load" and "calibration_path" not in ext and "soil" not in ext, ext
    doc = json.loads(open(ext["rig_path"]).read())
    assert doc["rig"] == ext["rig"] and doc["units"] == {"rig_load_N": "N", "rig_stiffness": "N/m"}
    assert abs(doc["rig"]["rig_load_N"] - 20.0) <= 3 * doc["stderr"]["rig_load_N"]
    assert abs(doc["rig"]["rig_stiffness"] - 300.0) <= 3 * doc["stderr"]["rig_stiffness"]


def test_a_fitted_sinkage_offset_is_written_to_the_rig_record_and_written_at_all(tmp_path):
    """The gauge's zero error moves no force: the extension is written because the held-out χ²
    falls (the force error stays), to the rig record (SI, m), not to a soil set or calibration;
    the sinkage split reads the rows' sinkage less the offset."""
    import json

    path = synth_one_wheel(tmp_path / "d", effect="sinkage_offset", magnitude=3.0, seed=11)
    res = diagnose(path, set_dir=tmp_path / "sets", report_dir=tmp_path / "rep")
    assert "Held-out sinkage RMSE" in (tmp_path / "rep" / "report.md").read_text()
    ext = res["extended_set"]
    assert res["cause"] == "sinkage_offset" and ext is not None, res["verdict"]
    assert "soil" not in ext and "calibration_path" not in ext, ext
    doc = json.loads(open(ext["rig_path"]).read())
    assert doc["units"] == {"sinkage_offset": "m"} and "sinkage_offset" in doc["law"]
    assert abs(doc["rig"]["sinkage_offset"] - 0.003) <= max(3 * doc["stderr"]["sinkage_offset"], 3e-4)
    after = res["sinkage_split"]["after"]  # at the sinkage less the offset the soil carries the load
    assert all(0.9 < g["bearing_ratio_median"] < 1.1 for g in after["groups"]), after["groups"]
    before = res["sinkage_split"]["before"]
    assert max(abs(g["bearing_ratio_median"] - 1) for g in before["groups"]) > 0.1, before["groups"]


def test_the_separating_measurement_sees_the_gauge_offset(tmp_path):
    """Two fits that differ only by the gauge's offset differ in every row's sinkage reading."""
    from moonraker_mj.diagnose import CATALOGUE, OneWheelProblem, fit_causes, separating_measurement
    from moonraker_mj.measured import load_dataset

    path = synth_one_wheel(tmp_path / "d", effect="sinkage_offset", magnitude=3.0, seed=11)
    p = OneWheelProblem(load_dataset(path))
    with_offset, without = fit_causes(p, [CATALOGUE["sinkage_offset"]]), fit_causes(p, [])
    sep = separating_measurement(p, with_offset, without)
    assert sep["measure"] == "sinkage_m" and sep["difference_sigma"] > 4, sep


@pytest.mark.parametrize("effect, magnitude", [("fx_offset", 1.5), ("fy_offset", 1.5)])
def test_effect_outside_the_catalogue_is_not_attributed(tmp_path, effect, magnitude):
    """A force sensor's offset is outside the catalogue: unexplained, whatever the search (the
    cheapest here, greedy to three causes; the whole procedure, which goes on to ten causes on it,
    says the same in 40 s)."""
    res = diagnose(synth_one_wheel(tmp_path / "out", effect=effect, magnitude=magnitude, seed=5), write_set=False,
                   **QUICK)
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
    """The fitted set is found by name by the wheel model, a force table and a traverse, carries
    the options of the fit and a covariance that `uncertainty` reads."""
    from moonraker_mj.forcetable import get_table
    from moonraker_mj.sim import RunConfig, simulate
    from moonraker_mj.terramechanics import WheelSoilModel
    from moonraker_mj.uq import load_covariance, uncertainty

    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    monkeypatch.setenv("MOONRAKER_MJ_TABLES", str(tmp_path / "tables"))
    path = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=700.0, seed=4)
    res = diagnose(path)
    ext = res["extended_set"]
    soil = load_soil(ext["soil"])
    assert soil.meta.kind == "fitted" and soil.values.c == pytest.approx(res["fitted"]["c"]["value"])
    assert soil.meta.made_for["bulldozing"] == "ishigami_code" and soil.meta.made_for["shear"] == "anisotropic"
    assert load_soil("toyoura").values.c == 0.0  # the literature set is untouched
    WheelSoilModel(ext["soil"], "pfm2-smooth").at_load(0.2, 0.0, 17.0)
    table, _, _ = get_table(soil, "pfm2", None, progress=False)
    assert table.table_id
    run = simulate(RunConfig(slope_deg=15, soil=ext["soil"], duration=5))
    assert run.summary["status"] == "ok" and run.meta["model"]["soil"]["name"] == ext["soil"]
    names, mean, cov = load_covariance(ext["covariance_path"])
    assert names == ["c"] and mean[0] == pytest.approx(soil.values.c)
    assert math.sqrt(cov[0, 0]) == pytest.approx(res["fitted"]["c"]["stderr"], rel=1e-6)
    u = uncertainty(RunConfig(slope_deg=15, soil=ext["soil"]), covariance=(names, mean, cov), n=4, distance=0.3)
    assert u["side_slip_m"]["n"] == 4 and u["parameters"] == ["c"]


def test_a_wrong_wheel_radius_is_named_and_the_measured_wheel_written(tmp_path, monkeypatch, capsys):
    """The [wheel] table says 0.3 m for the 0.091 m wheel that made the data (a slip of the pen);
    without the geometry cause three soil causes had explained it 'within noise'."""
    from moonraker_mj.cli import main
    from moonraker_mj.parameters import load_wheel

    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_one_wheel(tmp_path / "d", effect="none", seed=7)
    r0 = load_wheel("pfm2-smooth").values.r
    toml = path.with_suffix(".toml")
    toml.write_text(toml.read_text().replace(f"radius_m = {r0!r}", "radius_m = 0.3"))
    res = diagnose(path)
    assert res["cause"] == "wheel_radius" and "within noise" in res["verdict"], res["verdict"]
    fit = res["fitted"]["radius_scale"]
    assert abs(fit["value"] - r0 / 0.3) <= 3 * fit["stderr"], fit
    wheel = load_wheel(res["extended_set"]["wheel"])  # by name, from the user's sets
    assert wheel.meta.kind == "fitted" and wheel.values.r == pytest.approx(0.3 * fit["value"])
    assert wheel.values.b == load_wheel("pfm2-smooth").values.b
    assert main(["diagnose", str(path), "--quiet", "--no-write"]) == 0
    assert "wheel_radius" in capsys.readouterr().out
    # the measurement that would tell two radii apart sees them apart
    from moonraker_mj.diagnose import Fit, OneWheelProblem, separating_measurement
    from moonraker_mj.measured import load_dataset

    problem = OneWheelProblem(load_dataset(path))

    def fit_at(k):
        return Fit(causes=(CATALOGUE["wheel_radius"],), values={"radius_scale": k}, stderr={"radius_scale": 0.01},
                   chi2=0.0, n=1, k=1, bic=0.0, aic=0.0, at_bound=[])

    assert separating_measurement(problem, fit_at(0.3), fit_at(0.35))["difference_sigma"] > 2.0


def test_a_fitted_scale_has_its_covariance_about_the_fitted_set(tmp_path):
    """k_scale is already in the fitted set's moduli: its covariance is relative to that set
    (mean 1), and the file refuses another set."""
    from moonraker_mj.errors import MoonrakerError
    from moonraker_mj.uq import load_covariance, sample_soils

    path = synth_one_wheel(tmp_path / "d", effect="pressure_sinkage_modulus", magnitude=3.0, seed=5)
    res = diagnose(path, set_dir=tmp_path / "sets")
    ext = res["extended_set"]
    fitted = load_soil(ext["soil_path"])
    k, se = res["fitted"]["k_scale"]["value"], res["fitted"]["k_scale"]["stderr"]
    names, mean, cov = load_covariance(ext["covariance_path"], fitted.name)
    assert names == ["k_scale"] and mean[0] == 1.0
    assert math.sqrt(cov[0, 0]) == pytest.approx(se / k, rel=1e-9)
    sets, vals, _, _ = sample_soils(fitted, covariance=(names, mean, cov), n=16, seed=1)
    lit = load_soil("toyoura").values.k_phi_prime
    ratio = np.array([s.values.k_phi_prime for s in sets]) / lit  # about the fitted 3x, not 9x
    assert abs(np.mean(ratio) - k) < 4 * se + 1e-9 and np.all(np.abs(ratio - k) < 6 * se + 1e-9)
    with pytest.raises(MoonrakerError, match="is about the soil set"):
        load_covariance(ext["covariance_path"], "toyoura")


def test_a_fitted_options_set_records_the_options_of_the_fit(tmp_path):
    import re

    path = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=900.0, seed=6)
    toml = path.with_suffix(".toml")
    toml.write_text(toml.read_text() + '\n[model]\npreset = "terradyn2012"\n')
    res = diagnose(path, set_dir=tmp_path / "sets", **QUICK)  # the options recorded are the subject, not the search
    text = open(res["extended_set"]["soil_path"]).read()
    made_for = text.split("[made_for]")[1].split("[values]")[0]
    assert re.search(r'shear = "isotropic"', made_for) and re.search(r'rear_ratio = "slip_dependent"', made_for)


TRAVERSE_RUNS = ((10.0, 0.0, 0.03), (20.0, 0.0, 0.03), (20.0, 10.0, 0.06))  # (slope, heading, speed), 15 s each
TRAVERSE_DRAWS = {"slope_offset": (1.5, 2.5), "rover_weight": (0.75, 0.85), "heading_offset": (2.5, 3.5),
                  "wheel_speed_bias": (0.85, 0.92)}
# A lighter rover sinks less, as a stiffer soil does: up to 20° the two cannot be told apart (the
# diagnosis says so, and names a 30° traverse as the measurement that separates them), so the
# rover-weight plan has that run too
EXTRA_RUNS = {"rover_weight": ((30.0, 0.0, 0.03),)}


@pytest.mark.exhaustive
def test_a_lighter_rover_and_a_stiffer_soil_are_reported_confounded_on_gentle_slopes(tmp_path, monkeypatch):
    """Without the separating run the rover weight is one of the causes that explain the data
    equally well, and the diagnosis names the measurement that tells them apart."""
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_traverse(tmp_path / "trav", effect="rover_weight", magnitude=0.8, seed=3, duration=15.0,
                          runs=TRAVERSE_RUNS)
    res = diagnose(path)
    named = {res["cause"]} | {c["name"] for c in res["confounded_with"]}
    assert "rover_weight" in named and named & {"sinkage_exponent", "pressure_sinkage_modulus"}
    if res["cause"] != "rover_weight":
        (c,) = [c for c in res["confounded_with"] if c["name"] == "rover_weight"]
        assert c["separate_by"]["slope_deg"] > 20.0 and c["separate_by"]["difference_sigma"] > 3.0
    cand = {c["name"]: c for c in res["candidates"]}
    assert cand["rover_weight"]["params"]["mass_scale"] == pytest.approx(0.8, abs=0.01)  # fitted alone


def _traverse_cases():
    rng = np.random.default_rng(11)
    out = []
    for name, (lo, hi) in TRAVERSE_DRAWS.items():
        marks = [pytest.mark.slow] if name == "slope_offset" else [pytest.mark.exhaustive]
        out.append(pytest.param(name, float(rng.uniform(lo, hi)), marks=marks, id=name))
    return out


def test_every_traverse_only_cause_is_drawn():
    assert {c.name for c in CATALOGUE.values() if c.applies == ("traverse",)} == set(TRAVERSE_DRAWS)


@pytest.mark.parametrize("effect, magnitude", _traverse_cases())
def test_hidden_effect_in_traverses(tmp_path, monkeypatch, effect, magnitude):
    """Traverse datasets (three runs of 15 s) with a hidden setup or rover effect. One runs in the
    default suite (about 33 CPU s, 132 simulated runs; 199 CPU s and 720 runs before the causes were
    screened by one step of the likelihood); `pytest -m exhaustive` runs the other three."""
    from moonraker_mj.sim import RunConfig, simulate
    from moonraker_mj.sim.run import load_calibration, with_calibration

    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_traverse(tmp_path / "trav", effect=effect, magnitude=magnitude, seed=3, duration=15.0,
                          runs=TRAVERSE_RUNS + EXTRA_RUNS.get(effect, ()))
    assert effect not in "".join(f.read_text() for f in path.iterdir())
    res = diagnose(path, report_dir=tmp_path / "report")
    assert res["cause"] == effect, res["verdict"]
    # where: per run the side (y) residual before and after; the extension at least halves it in
    # the run where it was largest and makes none worse (a run may hold little of the effect)
    pairs = list(zip(res["residuals_by_bin"]["by_run_and_time"], res["residuals_by_bin_after"]["by_run_and_time"]))
    assert all(b["y_rms"] is not None and a["y_rms"] is not None for b, a in pairs), pairs  # no run failed
    b, a = max(pairs, key=lambda p: p[0]["y_rms"])
    assert a["y_rms"] < 0.5 * b["y_rms"], (b, a)
    assert all(a["y_rms"] < b["y_rms"] + 1e-3 for b, a in pairs), pairs
    assert any(line.startswith("y: largest in run") and "after" in line for line in res["where"])
    assert "## Where the model is wrong" in (tmp_path / "report" / "report.md").read_text()
    (pname, got), = res["fitted"].items()
    truth = magnitude
    assert abs(got["value"] - truth) <= max(3 * got["stderr"], 0.25 * abs(truth - base_value(pname, load_soil("toyoura")) *
                                                                             CATALOGUE[effect].params[0].display))
    assert res["gain"]["held_out_error_after"] <= 0.5 * res["gain"]["held_out_error_before"]
    # the fitted rover set or calibration reproduces a measured run by name
    ext = res["extended_set"]
    cfg = RunConfig(slope_deg=20, heading_deg=10, speed=0.06, duration=15.0, record_hz=5.0,
                    rover=ext.get("rover", "moonraker"))
    if "calibration_path" in ext:
        cal = json.loads(Path(ext["calibration_path"]).read_text())
        # value and standard error in the same (display) units
        assert cal["stderr"][pname] == pytest.approx(got["stderr"], rel=1e-9), (cal, got)
        cfg = with_calibration(cfg, load_calibration(ext["calibration_name"]))  # by name, as reported
    sim = simulate(cfg)
    import csv

    meas = list(csv.DictReader(open(path / "run3.csv")))
    y_meas = float(meas[-1]["y_m"])
    assert abs(sim.column("y_m")[-1] - y_meas) < 0.01  # within 3 noise SDs of the last sample
