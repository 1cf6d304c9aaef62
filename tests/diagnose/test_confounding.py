"""What the data cannot tell apart (issue 31): confounded causes found after the fit, reported in
the text, the JSON and the verdict, their equivalents listed, the user's knowledge used as priors,
and the run that would separate them. Every dataset is made with ``moonraker synth``'s functions,
small enough for seconds a case."""

import csv
import re

import pytest

from moonraker_mj.diagnose import QUICK, diagnose, summary_lines
from moonraker_mj.synth import PLAN_LOAD_N, synth_one_wheel


def _one_load(path, load=PLAN_LOAD_N):
    """Keep the rows of one load level of a synthetic plan (a narrow load range)."""
    rows = list(csv.DictReader(open(path)))
    keep = [r for r in rows if abs(float(r["load_N"]) - load) < 0.01]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(keep)
    return path


@pytest.fixture(scope="module")
def narrow(tmp_path_factory):
    """A cohesion of 800 Pa seen at one load and slip angles 0 and 8° (16 rows): c + σ tan φ at
    about one σ, so a larger φ does what the cohesion does."""
    path = synth_one_wheel(tmp_path_factory.mktemp("narrow") / "c", effect="cohesion", magnitude=800.0, seed=3,
                           slip_angles_deg=(0, 8))
    return diagnose(_one_load(path), write_set=False)


def test_cohesion_and_friction_angle_are_confounded_over_a_narrow_load_range(narrow):
    """Proves: the pair is found (ΔBIC within 6, |ρ| ≥ 0.9 when fitted together), reported per cause
    in ``confounded_with`` with partner, ρ and fitted value, neither cause is named, the verdict says
    "one of {…}", and a separating measurement is proposed with its size in σ."""
    res = narrow
    (c,) = res["confounded_with"]
    assert {c["cause"], c["name"]} == {"cohesion", "friction_angle"}
    assert c["how"] == "equivalent" and abs(c["delta_bic"]) < 6.0 and abs(c["rho"]) >= 0.9
    assert c["fitted"]  # the equivalent's own fitted value
    assert res["named"] == [] and res["identifiability"]["identifiable"] == []
    assert res["verdict"].startswith("one of {") and "cannot separate" in res["verdict"]
    assert c["separate_by"]["difference_sigma"] > 3.0 and "separates them by" in c["separate_by"]["sentence"]
    text = "\n".join(summary_lines(res))
    assert "cannot separate: " in text and "friction_angle" in text and "cohesion" in text


def test_the_set_fitted_to_confounded_data_carries_the_ambiguity(tmp_path):
    """Proves the written set says it is one explanation of several: its fit record's warnings name
    the confounded pair, and its summary is the verdict's "one of {…}"."""
    from moonraker_mj.parameters import load_soil

    path = _one_load(synth_one_wheel(tmp_path / "c", effect="cohesion", magnitude=800.0, seed=3,
                                     slip_angles_deg=(0, 8)))
    res = diagnose(path, set_dir=tmp_path / "sets")
    fit = load_soil(res["extended_set"]["soil_path"]).meta.fit
    assert any(w.startswith("confounded: cohesion with friction_angle") for w in fit["warnings"]), fit
    assert fit["summary"].startswith("one of {cohesion, friction_angle}")


def test_over_the_wide_load_range_cohesion_is_named_alone(tmp_path):
    """Proves the other side: the same cohesion over the default plan (three loads, 0–30°) is
    identifiable, named, and nothing is reported confounded (no false alarm); told a cohesion the
    data contradict (600 ± 20 Pa against their 800), the fit is said and the cause is not named."""
    path = synth_one_wheel(tmp_path / "c", effect="cohesion", magnitude=800.0, seed=3)
    res = diagnose(path, write_set=False)
    assert res["cause"] == "cohesion" and res["named"] == ["cohesion"]
    assert res["confounded_with"] == [] and "cannot separate" not in res["verdict"]
    told = diagnose(path, write_set=False, known="c=600+-20")
    (c,) = told["knowledge"]["contradicted"]
    assert c["cause"] == "cohesion" and c["sigma"] > 3.0 and told["named"] == []
    assert told["verdict"].startswith("not named, as the fit contradicts what is known: cohesion")


def test_a_known_friction_angle_decides_for_the_cohesion(tmp_path):
    """Proves the priors: on the narrow data a friction angle known to ±0.3° (``--known``) rules out
    the larger φ, so the cohesion is named, recovered, and the result says which knowledge decided;
    told instead that there is no cohesion (c = 0 ± 20 Pa), the diagnosis does not name it."""
    path = _one_load(synth_one_wheel(tmp_path / "c", effect="cohesion", magnitude=800.0, seed=3,
                                     slip_angles_deg=(0, 8)))
    res = diagnose(path, write_set=False, known="phi=38+-0.3")
    assert res["cause"] == "cohesion" and res["named"] == ["cohesion"] and res["confounded_with"] == []
    assert abs(res["fitted"]["c"]["value"] - 800.0) < 3 * res["fitted"]["c"]["stderr"]
    (d,) = res["knowledge"]["decided"]
    assert d["cause"] == "friction_angle" and d["known"] == ["phi"] and d["delta_bic_without"] < 6 < d["delta_bic_with"]
    assert any("decided against friction_angle" in line for line in summary_lines(res))
    told = diagnose(path, write_set=False, known={"c": (0.0, 20.0)})
    assert "cohesion" not in told["named"] and told["cause"] != "cohesion"


def test_known_quantities_are_checked_before_any_fit(tmp_path):
    """Proves the refusals: a malformed --known, an SD ≤ 0, a name that is no known quantity, a
    quantity of the other kind of data, a value the cause cannot fit; and a [known] table in the
    dataset's TOML is read as priors."""
    from moonraker_mj.errors import MoonrakerError

    path = synth_one_wheel(tmp_path / "c", effect="cohesion", magnitude=800.0, seed=3, slip_angles_deg=(0,))
    for known, words in (("phi=38", "NAME=VALUE+-SD"), ("phi=38+-0", "SD > 0"), ("mass=7+-1", "not a known quantity"),
                         ("mass_kg=7+-0.1", "not of these data"), ("phi=80+-1", "outside what the cause"),
                         ("phi=38+-1,phi=39+-1", "given twice")):
        with pytest.raises(MoonrakerError, match=re.escape(words)):
            diagnose(path, write_set=False, known=known)
    toml = path.with_suffix(".toml")
    toml.write_text(toml.read_text() + "\n[known]\nphi = [38.0, 0.3]\n")
    from moonraker_mj.measured import load_dataset
    assert load_dataset(path).known == {"phi": (38.0, 0.3)}
    toml.write_text(toml.read_text().replace("phi = [38.0, 0.3]", "phi = [38.0, -1]"))
    with pytest.raises(MoonrakerError, match=r"\[known\] phi"):
        load_dataset(path)


def test_two_separable_causes_are_not_flagged_and_a_spurious_third_is(tmp_path):
    """Proves no false alarm, and the issue's case: a cohesion of 800 Pa and a sinkage gauge
    reading 4 mm deep, hidden together. The greedy search (``--quick``) takes a sinkage exponent
    first, then both true causes; the exponent and the offset then trade off (|ρ| ≥ 0.9, measured)
    and are reported, the cohesion alone named, and the set without the exponent is found not
    worse. The default procedure (its backward check) drops the exponent, both true causes are
    named and nothing is reported confounded. Every stage of both searches says where it is."""
    path = synth_one_wheel(tmp_path / "c", effect="cohesion", magnitude=800.0, seed=3)
    rows = list(csv.DictReader(open(path)))
    for r in rows:  # the gauge's zero error (the cause sinkage_offset): every reading 4 mm deeper
        r["sinkage_m"] = repr(float(r["sinkage_m"]) + 0.004)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    said = []
    greedy = diagnose(path, write_set=False, progress=said.append, **QUICK)
    # progress through the whole search: every stage says candidate k of n and the time elapsed
    for stage in ("  [1/", "  held out [1/", "  extend [1/", "  equivalents of "):
        assert any(m.startswith(stage) and m.endswith(" s") for m in said), (stage, said[:5])
    (c,) = greedy["confounded_with"]
    assert c["how"] == "correlated" and "sinkage_offset" in {c["cause"], c["name"]} and abs(c["rho"]) >= 0.9
    assert c["without"] != "sinkage_offset" and c["delta_bic"] < 10.0  # the spurious one is not needed
    assert greedy["named"] == ["cohesion"] and "cannot separate" in greedy["verdict"]
    said = []
    res = diagnose(path, write_set=False, progress=said.append)
    assert set(res["causes"]) == {"cohesion", "sinkage_offset"}, res["verdict"]
    for stage in ("  extend: ", "  drop [1/"):  # the screening, the backward check's refits
        assert any(m.startswith(stage) and m.endswith(" s") for m in said), (stage, said)
    assert set(res["named"]) == {"cohesion", "sinkage_offset"} and res["confounded_with"] == []
    assert "cannot separate" not in res["verdict"]


def test_physical_known_quantities_become_the_causes_scales(tmp_path):
    """Proves the physical names: a weighed mass is the rover set's mass × mass_scale, a measured
    radius the dataset's [wheel] radius × radius_scale, both with their SDs scaled alike (no
    simulation: the problems only read their sets)."""
    from moonraker_mj.diagnose import OneWheelProblem, TraverseProblem
    from moonraker_mj.diagnose.priors import priors_of
    from moonraker_mj.measured import load_dataset
    from moonraker_mj.synth import synth_traverse

    folder = synth_traverse(tmp_path / "t", duration=1.0, runs=((10.0, 0.0, 0.03),))
    trav = TraverseProblem(load_dataset(folder))
    m = trav.rover.values.total_mass
    mu, sd = priors_of({"mass_kg": (1.1 * m, 0.01 * m), "slope_offset": (0.0, 0.2)}, trav)["mass_scale"]
    assert mu == pytest.approx(1.1) and sd == pytest.approx(0.01)
    with open(folder / "manifest.toml", "a") as f:  # the manifest's [known] table
        f.write("\n[known]\nmass_kg = [7.0, 0.1]\n")
    assert load_dataset(folder).known == {"mass_kg": (7.0, 0.1)}
    one = OneWheelProblem(load_dataset(synth_one_wheel(tmp_path / "w", slip_angles_deg=(0,))))
    r = one.data.wheel.values.r
    assert priors_of({"radius_m": (0.9 * r, 0.001)}, one)["radius_scale"] == pytest.approx((0.9, 0.001 / r))


# --- traverses: a slope offset on runs straight up one slope ------------------------------------
# straight up the slope (heading 90°) a steeper slope and slower wheels both shorten the progress,
# and nothing else: on one slope the two cannot be told apart. Two 10 s runs at two speeds; the
# candidates cut to the three setup causes (no soil variant, so no force table is built per trial).
UPHILL_RUNS = ((15.0, 90.0, 0.03), (15.0, 90.0, 0.06))
SETUP_ONLY = [c for c in ("cohesion", "friction_angle", "pressure_sinkage_modulus", "sinkage_exponent", "slip_sinkage",
                          "slip_angle_sinkage", "shear_modulus", "rim_friction", "rear_ratio", "max_stress_angle",
                          "side_force_scale", "grouser_effectiveness", "speed_dependence", "sliding_sinkage",
                          "skid_sinkage", "rover_weight")]
THE_PAIR_ONLY = SETUP_ONLY + ["heading_offset"]  # where the test is about the pair alone: two candidates


def _uphill(tmp_path, runs=UPHILL_RUNS):
    from moonraker_mj.synth import synth_traverse

    return synth_traverse(tmp_path / "trav", effect="slope_offset", magnitude=2.0, seed=3, duration=10.0, runs=runs)


@pytest.fixture(scope="module")
def uphill(tmp_path_factory):
    return diagnose(_uphill(tmp_path_factory.mktemp("uphill")), write_set=False, exclude=SETUP_ONLY)


@pytest.mark.slow  # a traverse diagnosis with its separating-run search (about 30 s)
def test_a_slope_offset_and_a_wheel_speed_bias_are_confounded_on_one_uphill_slope(uphill):
    """Proves the traverse case: the pair is shown confounded (their ΔBIC and correlation measured,
    not assumed), neither is named, and the separating run is proposed in words with its size."""
    res = uphill
    (c,) = res["confounded_with"]
    assert {c["cause"], c["name"]} == {"slope_offset", "wheel_speed_bias"}
    assert abs(c["delta_bic"]) < 6.0 and c["rho"] is not None and abs(c["rho"]) >= 0.9
    assert res["named"] == [] and res["verdict"].startswith("one of {")
    sep = c["separate_by"]
    assert sep["difference_sigma"] > 5.0 and (sep["slope_deg"] != 15.0 or sep["heading_deg"] != 90.0)
    assert "separates them by" in sep["sentence"] and "°" in sep["sentence"]


@pytest.mark.slow  # a traverse diagnosis of two candidates (about 15 s)
def test_a_known_wheel_rate_names_the_slope_offset(tmp_path):
    """Proves the priors on a traverse: with the wheel rates known to 0.5 % (an encoder check) the
    same data name the slope offset, recovered, and say the knowledge decided."""
    res = diagnose(_uphill(tmp_path), write_set=False, exclude=THE_PAIR_ONLY, known="wheel_rate_scale=1+-0.005")
    assert res["cause"] == "slope_offset" and res["named"] == ["slope_offset"], res["verdict"]
    assert abs(res["fitted"]["slope_offset"]["value"] - 2.0) < 0.2
    assert [d["cause"] for d in res["knowledge"]["decided"]] == ["wheel_speed_bias"]


@pytest.mark.slow  # a traverse diagnosis of three runs, two candidates (about 25 s)
def test_the_separating_run_added_to_the_data_names_the_right_cause(tmp_path, uphill):
    """Proves the proposal works: the run the confounded diagnosis proposes, simulated with the
    truth and added to the data, makes the diagnosis name the slope offset alone."""
    sep = uphill["confounded_with"][0]["separate_by"]
    runs = UPHILL_RUNS + ((sep["slope_deg"], sep["heading_deg"], sep["speed_m_s"]),)
    res = diagnose(_uphill(tmp_path, runs), write_set=False, exclude=THE_PAIR_ONLY)
    assert res["cause"] == "slope_offset" and res["named"] == ["slope_offset"], res["verdict"]
    assert res["confounded_with"] == []
