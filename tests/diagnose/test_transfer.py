"""What was learned on one wheel carries to the next: the CMU lab sand as the diagnosis fitted it
ships as a named set, and a diagnosis of another wheel on that sand starts from it, fitting the
wheel's and the test's own causes first and soil causes only where the evidence still asks.

The new wheel's data are made here: a grousered wheel of the K10's size on the shipped fitted
sand (its own model options), with one hidden change."""

import dataclasses
import json
import math

import pytest

from moonraker_mj.cli import main
from moonraker_mj.diagnose import CATALOGUE, WHEEL_AND_TEST_CAUSES, diagnose
from moonraker_mj.parameters import load_soil
from moonraker_mj.synth import synth_one_wheel

FITTED = "cmu-lab-sand-fitted"
GROUSERED = """name = "k10-grousered"
title = "a wheel of the K10's size with 12 grousers 5 mm high (test)"
kind = "literature"
source = "made for the transfer tests"

[values]
r = { value = 0.058, unit = "m" }
b = { value = 0.05, unit = "m" }
grouser_count = 12
grouser_height = { value = 0.005, unit = "m" }
"""


def _new_wheel_data(tmp_path, effect, magnitude, soil=FITTED):
    """72 rows (8 slips × 0, 15, 30° × 3 loads about the CMU rig's 22 N) of the grousered wheel
    on the fitted sand with ``effect`` hidden; the manifest names ``soil``."""
    wheel = tmp_path / "k10-grousered.toml"
    wheel.write_text(GROUSERED)
    path = synth_one_wheel(tmp_path / effect, effect=effect, magnitude=magnitude, soil=FITTED, wheel=str(wheel),
                           seed=3, load=22.0, slip_angles_deg=(0.0, 15.0, 30.0))
    if soil != FITTED:
        toml = path.with_suffix(".toml")
        toml.write_text(toml.read_text().replace(f'set = "{FITTED}"', f'set = "{soil}"'))
    return path


def test_the_fitted_cmu_sand_ships_as_a_named_set_beside_the_literature_one(capsys):
    """The shipped set loads by name, is a fitted set whose record says where it comes from (data,
    command, version, wheel) and what it is valid for (the conditions and the data's range up to
    75°), with the model options of its fit; the literature set is unchanged and listed apart."""
    s, lit = load_soil(FITTED), load_soil("cmu-lab-sand")
    assert s.meta.kind == "fitted" and lit.meta.kind == "literature" and s.name != lit.name
    fit = s.meta.fit
    assert fit["command"].startswith("moonraker diagnose ") and "--select 'slip_angle_deg <= 75'" in fit["command"]
    assert "cmu-3d-terramechanics" in fit["data"] and fit["version"].startswith("moonraker_mj ")
    assert fit["wheel"].startswith("cmu-k10-smooth") and "another wheel" in fit["valid_for"]
    assert fit["domain"]["slip_angle"][1] == pytest.approx(math.radians(75.0)) and fit["held_out_error"] < 0.06
    assert s.meta.made_for["side_wall"] == "passive_segment" and s.meta.made_for["sinkage_limit"] == "buried"
    assert s.values.c != lit.values.c and s.values.a0 != lit.values.a0
    assert main(["sets"]) == 0
    listed = capsys.readouterr().out
    assert f"{FITTED}  fitted" in listed and "cmu-lab-sand         literature" in listed


@pytest.mark.parametrize("effect, magnitude, param", [("grouser_effectiveness", 0.5, "grouser_scale"),
                                                      ("slip_radius", 1.15, "slip_radius_scale")])
def test_a_new_wheel_on_the_fitted_sand_gets_its_own_cause(tmp_path, effect, magnitude, param):
    """Data on the fitted sand name it: the diagnosis (by default) searches the wheel's and the
    test's causes first, finds the hidden one alone (no soil cause added), measures it within 3
    standard errors or 5 % and at least halves the held-out model error (what is left over the
    noise; about 5 s each)."""
    res = diagnose(_new_wheel_data(tmp_path, effect, magnitude), write_set=False)
    first = res["search"]["stages"][0]
    assert res["search"]["stages"][-1] is None and effect in first and set(first) <= set(WHEEL_AND_TEST_CAUSES)
    assert res["cause"] == effect and res["causes"] == [effect], res["verdict"]
    got = res["fitted"][param]
    assert abs(got["value"] - magnitude) <= max(3 * got["stderr"], 0.05 * magnitude), got
    g = res["gain"]
    assert g["held_out_model_error_after"] <= 0.5 * g["held_out_model_error_before"], g


def test_start_from_a_set_name_diagnoses_from_that_soil(tmp_path, capsys):
    """`--start-from SET`: data whose manifest names the literature sand are diagnosed from the
    fitted one instead (its options too), in stages, and find the wheel's change; the result names
    the soil it started from (the cheapest search: the start is the subject here)."""
    path = _new_wheel_data(tmp_path, "grouser_effectiveness", 0.5, soil="cmu-lab-sand")
    assert main(["diagnose", str(path), "--start-from", FITTED, "--quick", "--no-write", "--json", "--quiet"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["soil"] == FITTED and res["options"]["side_wall"] == "passive_segment"
    assert res["search"]["stages"] and res["cause"] == "grouser_effectiveness", res["verdict"]
    assert main(["diagnose", str(path), "--start-from", "no-such-sand", "--quick", "--no-write"]) == 2
    assert "no-such-sand" in capsys.readouterr().err


def test_from_a_literature_soil_there_are_no_stages(tmp_path):
    """Data on a literature soil (nothing learned yet; the data's own or one given to start from)
    are searched over the whole catalogue at once: the stages are a fitted soil's alone."""
    from moonraker_mj.diagnose.problems import problem_for
    from moonraker_mj.diagnose.search import stages_for
    from moonraker_mj.measured import load_dataset

    data = load_dataset(_new_wheel_data(tmp_path, "none", 0.0, soil="cmu-lab-sand"))
    for soil, staged in (("cmu-lab-sand", False), ("toyoura", False), (FITTED, True)):
        problem = problem_for(dataclasses.replace(data, soil=soil))
        stages = stages_for(problem, [c for c in CATALOGUE.values() if problem.applicable(c)])
        assert bool(stages) == staged and (not staged or stages[0][0] == "grouser_effectiveness"), (soil, stages)


@pytest.mark.slow  # about 50 s: the staged search tries the wheel's causes first, then drops them
def test_a_soil_change_on_the_new_wheel_is_still_found(tmp_path):
    """Where the new wheel's data differ from the fitted sand by a soil change (its shear modulus
    halved), the wheel's causes tried first stand in for it only until the soil cause joins: the
    backward check then drops them, and the soil cause alone is the answer."""
    res = diagnose(_new_wheel_data(tmp_path, "shear_modulus", 0.5), write_set=False)
    assert res["causes"] == ["shear_modulus"], res["causes"]
    assert res["fitted"]["kshear_scale"]["value"] == pytest.approx(0.5, rel=0.08)
