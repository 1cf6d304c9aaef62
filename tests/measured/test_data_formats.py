"""Measured-data formats: readers, the CMU mapping, and bad data rejected with file, row, column."""

import re

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.measured import load_dataset, load_one_wheel, load_traverse, read_cmu_single_wheel

from ..conftest import refuses_edit, shared_data_or_skip

TOML = """[wheel]
radius_m = 0.09
width_m = 0.08
grouser_count = 0
grouser_height_m = 0.0

[soil]
set = "toyoura"

[source]
text = "test"
"""
CSV = """slip_ratio,slip_angle_deg,load_N,Fx_N,Fy_N,sinkage_m
0.1,0,17.0,-1.4,0.0,0.0145
0.2,10,17.0,-1.0,-2.2,0.0147
0.4,10,17.0,0.0,-1.7,0.0151
"""


def _one_wheel(tmp_path, csv=CSV, toml=TOML):
    (tmp_path / "d.csv").write_text(csv)
    (tmp_path / "d.toml").write_text(toml)
    return tmp_path / "d.csv"


def test_one_wheel_reads(tmp_path):
    d = load_one_wheel(_one_wheel(tmp_path))
    assert len(d) == 3 and d.soil == "toyoura" and d.wheel.values.r == 0.09
    assert np.allclose(np.degrees(d.beta), [0, 10, 10]) and d.outputs["Fy_N"][1] == -2.2
    speeds = CSV.replace("slip_ratio,", "travel_speed_m_s,rim_speed_m_s,").replace("\n0.1,", "\n0.03,0.0333,") \
        .replace("\n0.2,", "\n0.03,0.0375,").replace("\n0.4,", "\n0.03,0.05,")
    d = load_one_wheel(_one_wheel(tmp_path, speeds))
    assert d.slip[0] == pytest.approx(0.1, abs=1e-3) and d.rim_speed is not None


def test_the_load_may_carry_its_sd(tmp_path):
    """`load_N_sd`, the load reading's SD, is read with the outputs' SDs (the rig's load law
    needs it) and checked alike; the CMU reader gives the measured Fz's SD to the load."""
    csv = CSV.replace("sinkage_m\n", "sinkage_m,load_N_sd\n").replace("0.0145\n", "0.0145,0.5\n") \
        .replace("0.0147\n", "0.0147,0.6\n").replace("0.0151\n", "0.0151,0.4\n")
    d = load_one_wheel(_one_wheel(tmp_path, csv))
    assert np.allclose(d.sd["load_N"], [0.5, 0.6, 0.4]) and "load_N" not in d.outputs
    with pytest.raises(MoonrakerError, match=r"column 'load_N_sd': standard deviation must be >= 0"):
        load_one_wheel(_one_wheel(tmp_path, csv.replace("0.0147,0.6", "0.0147,-0.6")))


@pytest.mark.parametrize("change, pattern", [
    (("Fy_N", "Fy"), r"unknown column 'Fy'; did you mean 'Fy_N'"),
    (("load_N,", ""), r"values for|missing column 'load_N'"),
    (("0.2,10,17.0", "0.2,10,nan"), r"row 3, column 'load_N': value 'nan' is not finite"),
    (("0.2,10,17.0", "0.2,10,abc"), r"row 3, column 'load_N': value 'abc' is not a number"),
    (("17.0,-1.4", "0.017,-1.4"), r"force over 20 times the load|not in newtons"),
    (("0.0145", "14.5"), r"row 2, column 'sinkage_m': sinkage exceeds 1.5 × the wheel radius"),
    (("0.1,0,17.0", "1.5,0,17.0"), r"row 2, column 'slip_ratio': slip ratio outside"),
    (("0.2,10,17.0", "0.2,10,17000.0"), r"row 3, column 'load_N': load over .* mean pressure above 500 kPa"),
])
def test_bad_one_wheel_data(tmp_path, change, pattern):
    refuses_edit(load_one_wheel, lambda csv: _one_wheel(tmp_path, csv), CSV, change, pattern)


def test_forces_in_the_wrong_unit_or_sign(tmp_path):
    """Forces in kN, or a side force with the sign of the slip angle (another convention), are
    refused with the file, row and column; a dataset of only a few side-slipping rows is not judged."""
    csv = CSV + "0.3,20,17.0,-0.4,-3.1,0.0152\n"
    assert load_one_wheel(_one_wheel(tmp_path, csv)).outputs["Fy_N"][3] == -3.1
    flipped = csv.replace(",-2.2,", ",2.2,").replace(",-1.7,", ",1.7,").replace(",-3.1,", ",3.1,")
    with pytest.raises(MoonrakerError, match=r"d.csv, row 3, column 'Fy_N': Fy has the sign of the slip angle in 3 of "
                                             r"the 3 rows.*flip the column's sign"):
        load_one_wheel(_one_wheel(tmp_path, flipped))
    kilo = "\n".join([csv.splitlines()[0]] + [",".join(
        f[:3] + [f"{float(f[3]) / 1e3:g}", f"{float(f[4]) / 1e3:g}", f[5]]) for f in (ln.split(",") for ln in csv.splitlines()[1:])]) + "\n"
    with pytest.raises(MoonrakerError, match=r"column 'Fx_N': Fx and Fy under 0.2 % of the load.*\(kN\?\)"):
        load_one_wheel(_one_wheel(tmp_path, kilo))


def test_angles_in_radians_and_wheel_problems(tmp_path):
    rad = CSV.replace(",10,", ",0.17,")
    with pytest.raises(MoonrakerError, match="look like radians"):
        load_one_wheel(_one_wheel(tmp_path, rad))
    with pytest.raises(MoonrakerError, match=r"\[wheel\] needs grouser_height_m"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML.replace("grouser_height_m = 0.0\n", "")))
    with pytest.raises(MoonrakerError, match="grouser_count = 12 needs grouser_height > 0"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML.replace("grouser_count = 0", "grouser_count = 12")))
    with pytest.raises(MoonrakerError, match=r"x.toml is missing"):
        (tmp_path / "x.csv").write_text(CSV)
        load_one_wheel(tmp_path / "x.csv")


MANIFEST = """[rover]
set = "moonraker"
[soil]
set = "toyoura"
[[run]]
file = "r1.csv"
slope_deg = 10.0
heading_deg = 0.0
speed_m_s = 0.03
"""


def _traverse(tmp_path, run="time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.2,0.007,-0.001,0\n0.4,0.014,-0.002,0\n",
              manifest=MANIFEST):
    d = tmp_path / "trav"
    d.mkdir(exist_ok=True)
    (d / "manifest.toml").write_text(manifest)
    (d / "r1.csv").write_text(run)
    return d


def test_traverse_reads_and_rejects(tmp_path):
    ds = load_traverse(_traverse(tmp_path))
    assert len(ds.runs) == 1 and ds.runs[0].slope_deg == 10 and ds.rover == "moonraker"
    with pytest.raises(MoonrakerError, match=r"r1.csv, row 4, column 'time_s': duplicated time"):
        load_traverse(_traverse(tmp_path, "time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.2,0.1,0,0\n0.2,0.2,0,0\n"))
    with pytest.raises(MoonrakerError, match=r"row 4, column 'time_s': time not increasing"):
        load_traverse(_traverse(tmp_path, "time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.4,0.1,0,0\n0.2,0.2,0,0\n"))
    with pytest.raises(MoonrakerError, match="missing column 'yaw_deg'"):
        load_traverse(_traverse(tmp_path, "time_s,x_m,y_m,heading\n0,0,0,0\n0.2,0.1,0,0\n"))
    with pytest.raises(MoonrakerError, match="units clearly off"):
        load_traverse(_traverse(tmp_path, "time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.2,70,0,0\n"))
    with pytest.raises(MoonrakerError, match="exactly one of speed_m_s or wheel_rate_rad_s"):
        load_traverse(_traverse(tmp_path, manifest=MANIFEST.replace("speed_m_s = 0.03", "")))


def test_cmu_reader_maps_signs_and_slip():
    path = shared_data_or_skip("cmu-3d-terramechanics")
    d = read_cmu_single_wheel(path)
    assert len(d) == 63 and d.wheel.values.r == 0.058
    b = np.degrees(d.beta)
    # the authors' Fy is positive for beta > 0; ours opposes the sliding: negative
    assert np.all(d.outputs["Fy_N"][b > 20] < 0)
    # eq 10 slip with the longitudinal speed V cos(beta): locked wheel -1, large rim speed +1
    assert d.slip.min() == -1.0 and d.slip.max() == pytest.approx(1.0, abs=1e-9)
    i = np.argmin(np.abs(b - 30) + np.abs(d.rim_speed - 0.02))
    assert d.slip[i] == pytest.approx((0.02 - d.speed[i] * np.cos(d.beta[i])) / 0.02, abs=1e-3)
    assert d.sd["Fx_N"].shape == (63,) and 0.1 < np.median(d.sd["Fx_N"]) < 1.0
    assert np.array_equal(d.sd["load_N"], d.sd["Fz_N"]) and 0.3 < np.median(d.sd["load_N"]) < 2.0
    trials = read_cmu_single_wheel(path, per_trial=True)
    assert len(trials) == 189 and "trial" in trials.groups
    assert np.degrees(trials.beta).max() == 90.0  # measured up to 90.3°: noise about the axle
    assert load_dataset(path).name == d.name


def test_cli_synth_and_diagnose(tmp_path, capsys):
    import json

    rc = main(["synth", "--effect", "side_force_scale", "--magnitude", "3", "--out", str(tmp_path / "s"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["path"].endswith("s.csv")
    rc = main(["diagnose", str(tmp_path / "s.csv"), "--json", "--quiet", "--no-write", "--report", str(tmp_path / "r")])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["cause"] == "side_force_scale"
    for k in ("baseline_error", "cause", "candidates", "gain", "confounded_with", "extended_set"):
        assert k in d
    for c in d["candidates"]:
        assert {"name", "params", "stderr", "score", "error_after"} <= set(c)
    assert {"error_before", "error_after", "held_out_error_before", "held_out_error_after"} <= set(d["gain"])
    assert (tmp_path / "r" / "report.md").exists() and (tmp_path / "r" / "Fy_N.png").exists()
    assert main(["diagnose", str(tmp_path / "nothing.csv")]) == 2
    assert re.search("does not exist", capsys.readouterr().err)
    # a cause the user rules out is not searched: the hidden side wall is then not named
    rc = main(["diagnose", str(tmp_path / "s.csv"), "--json", "--quiet", "--no-write", "--exclude",
               "side_force_scale, cohesion"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["cause"] != "side_force_scale" and d["search"]["excluded"] == ["cohesion", "side_force_scale"]
    assert not {"side_force_scale", "cohesion"} & {c["name"] for c in d["candidates"]}
    assert main(["diagnose", str(tmp_path / "s.csv"), "--exclude", "wheel_raduis"]) == 2
    assert "exclude: 'wheel_raduis' is not a cause of the catalogue" in capsys.readouterr().err
    assert main(["synth", "--effect", "gravity_waves", "--out", str(tmp_path / "x")]) == 2


def test_synth_says_when_the_hidden_effect_is_too_small_to_see(tmp_path, capsys):
    """What the effect adds to the base model's χ² on the plan, in the JSON (never in the files), and
    a warning where it is too small for a diagnosis to find (the side-face shear on the default
    0–30° plan) and none where it is plain."""
    import json

    assert main(["synth", "--effect", "side_face_shear", "--out", str(tmp_path / "f"), "--json"]) == 0
    out = capsys.readouterr()
    size = json.loads(out.out)["effect_size"]
    assert size["chi2"] < 30 and "hardly see it" in out.err and "--slip-angles 0,15,30,45,60" in out.err
    assert "effect_size" not in (tmp_path / "f.csv").read_text() + (tmp_path / "f.toml").read_text()
    assert "side_face_shear" not in (tmp_path / "f.csv").read_text() + (tmp_path / "f.toml").read_text()
    assert main(["synth", "--effect", "cohesion", "--out", str(tmp_path / "c"), "--json"]) == 0
    out = capsys.readouterr()
    size = json.loads(out.out)["effect_size"]
    assert size["chi2"] > 300 and size["force_rms_sigma"] > 3 and "warning" not in out.err
    assert main(["synth", "--out", str(tmp_path / "n"), "--json"]) == 0  # no effect: nothing to warn of
    out = capsys.readouterr()
    assert json.loads(out.out)["effect_size"]["chi2"] == 0.0 and "warning" not in out.err


def test_cli_synth_load_noise(tmp_path, capsys):
    """`--load-noise`: the written load scatters about the truth's and carries its SD; the rig's
    load law needs it (without, it would change nothing), and no effect has a default of its own
    (the load_N_sd column would give it away)."""
    assert main(["synth", "--effect", "rig_load", "--out", str(tmp_path / "r")]) == 2
    assert "give --load-noise > 0, e.g. 0.05" in capsys.readouterr().err
    assert main(["synth", "--effect", "rig_load", "--load-noise", "0.05", "--out", str(tmp_path / "r")]) == 0
    d = load_one_wheel(tmp_path / "r.csv")
    assert np.allclose(d.sd["load_N"], 0.05 * d.load, rtol=0.5)
    assert main(["synth", "--load-noise", "0.1", "--out", str(tmp_path / "n")]) == 0
    noisy = load_one_wheel(tmp_path / "n.csv")
    assert main(["synth", "--out", str(tmp_path / "e")]) == 0
    exact = load_one_wheel(tmp_path / "e.csv")
    assert "load_N" not in exact.sd
    assert 0.02 < np.std(noisy.load / exact.load - 1) < 0.2   # the readings scatter about the plan's loads
    # the stated SDs follow the readings, so that they do not give the true loads away
    assert np.allclose(noisy.sd["load_N"], 0.1 * noisy.load) and np.allclose(noisy.sd["Fx_N"], 0.02 * noisy.load)
    capsys.readouterr()
    assert main(["synth", "--effect", "rig_load", "--load-noise", "0", "--out", str(tmp_path / "z")]) == 2
    assert "--load-noise > 0" in capsys.readouterr().err
    assert main(["synth", "--load-noise", "0.9", "--out", str(tmp_path / "z")]) == 2
    assert "--load-noise" in capsys.readouterr().err
    assert main(["synth", "--kind", "traverse", "--load-noise", "0.1", "--out", str(tmp_path / "t")]) == 2
    assert "applies to one-wheel data" in capsys.readouterr().err


@pytest.mark.parametrize("edit, pattern", [
    (lambda m: m.replace('slope_deg = 10.0', 'slope_deg = "ten"'), r"slope_deg = 'ten' is not a number"),
    (lambda m: m.replace('speed_m_s = 0.03', 'speed_m_s = "fast"'), r"speed_m_s = 'fast' is not a number"),
    (lambda m: m.replace('file = "r1.csv"', "file = 5"), r"file = 5 must be a file name"),
    (lambda m: 'model = "b0"\n' + m, r"model must be a table"),
    (lambda m: 'rover = "x"\n' + m.replace('[rover]\nset = "moonraker"\n', ""), r"rover must be a table"),
    (lambda m: m.replace('set = "moonraker"', "set = 3"), r"\[rover\] set must be a string"),
    (lambda m: m.replace("speed_m_s = 0.03", "speed_m_s = 0.005"), r"speed_m_s = 0.005 m/s is outside .*0.006"),
])
def test_bad_traverse_manifests_are_named(tmp_path, edit, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        load_traverse(_traverse(tmp_path, manifest=edit(MANIFEST)))


def test_short_data_is_refused_with_a_reason(tmp_path):
    from moonraker_mj.diagnose import diagnose

    with pytest.raises(MoonrakerError, match="at least two samples"):
        load_traverse(_traverse(tmp_path, "time_s,x_m,y_m,yaw_deg\n0,0,0,0\n"))
    with pytest.raises(MoonrakerError, match="at least 5 measurements in at least two"):
        diagnose(_traverse(tmp_path), write_set=False)  # one run: nothing to hold out
    with pytest.raises(MoonrakerError, match="at least 5 measurements"):
        diagnose(_one_wheel(tmp_path), write_set=False)
    with pytest.raises(MoonrakerError, match="model must be a table"):
        load_one_wheel(_one_wheel(tmp_path, toml='model = "b0"\n' + TOML))


@pytest.mark.parametrize("args, pattern", [
    (["--effect", "rover_weight"], "traverse data only"),
    (["--effect", "slope_offset"], "traverse data only"),
    (["--effect", "grouser_effectiveness"], "has no grousers"),
    (["--effect", "fx_offset", "--magnitude", "1,2"], "one finite magnitude"),
    (["--effect", "fx_offset", "--magnitude", "nan"], "one finite magnitude"),
    (["--effect", "cohesion", "--magnitude", "nan"], "outside"),
    (["--noise", "-0.1"], r"--noise = -0.1 is outside"),
    (["--noise", "nan"], "not finite"),
    (["--kind", "traverse", "--effect", "fx_offset"], "one-wheel data only"),
    (["--out", ""], r"--out '\.': give NAME"),
    (["--effect", "none", "--magnitude", "5"], r"--effect none\) has no magnitude"),
    # toyoura's kx1 = −0.0403 m/rad stays inside [−1, 1] only up to 24.8×
    (["--effect", "shear_modulus", "--magnitude", "30"], r"outside \[0\.02, 24\.81\d*\] \(soil 'toyoura'\)"),
])
def test_synth_refuses_what_it_cannot_hide(tmp_path, capsys, args, pattern):
    assert main(["synth", "--out", str(tmp_path / "x"), *args]) == 2
    assert re.search(pattern, capsys.readouterr().err)
    assert not list(tmp_path.iterdir())  # nothing written


def test_set_names_and_presets_are_checked_by_the_reader(tmp_path):
    """A bad [model] preset used to surface only inside the traverse fit, where it read as a soil
    that cannot carry the rover (exit 0, 'unexplained'); an unknown set name did not name the
    file. The readers now check both, naming the file and the key."""
    from moonraker_mj.synth import synth_traverse

    with pytest.raises(MoonrakerError, match=r"d\.toml \[model\] preset: unknown model preset 'xx'"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML + '\n[model]\npreset = "xx"\n'))
    with pytest.raises(MoonrakerError, match=r"d\.toml \[soil\] set: unknown soil set 'toyorua'"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML.replace('"toyoura"', '"toyorua"')))
    folder = synth_traverse(tmp_path / "t", effect="none", seed=1, duration=2.0)
    man = folder / "manifest.toml"
    text = man.read_text()
    for edit, pattern in ((text + '\n[model]\npreset = "xx"\n', r"\[model\] preset: unknown model preset 'xx'"),
                          (text.replace('set = "moonraker"', 'set = "moonrakr"'), r"\[rover\] set: unknown rover"),
                          (text.replace('[soil]\nset = "toyoura"\n', ""), r"missing \[soil\] set = NAME")):
        man.write_text(edit)
        with pytest.raises(MoonrakerError, match=r"manifest\.toml:? " + pattern):
            load_traverse(folder)


def test_slow_testbed_rows_are_not_regularised_as_standstill(tmp_path):
    """A locked wheel at β = 75° and 10 mm/s moves 2.6 mm/s forward: inside the simulator's
    standstill band (3 v_ε = 6 mm/s), where the free-rolling force is removed. A steady-state
    diagnosis regularises only far below the data's speeds, so its velocity form gives the
    locked wheel's forces (with the simulator's v_ε, Fx came out about 1 N off here, 28 N on the CMU wheel)."""
    import math

    from moonraker_mj.diagnose import OneWheelProblem
    from moonraker_mj.terramechanics import WheelSoilModel

    csv = ("travel_speed_m_s,rim_speed_m_s,slip_angle_deg,load_N,Fx_N,Fy_N\n"
           "0.01,0.0,75,12.0,-5.0,-8.0\n0.01,0.0,75,17.0,-6.0,-10.0\n0.01,0.0,60,17.0,-7.0,-9.0\n")
    p = OneWheelProblem(load_one_wheel(_one_wheel(tmp_path, csv)))
    pred = p.predict(p.soil)
    locked = WheelSoilModel(p.soil, p.data.wheel, p.options).at_load(-1.0, np.radians([75, 75, 60]), [12, 17, 17])
    assert np.allclose(pred["Fx_N"], locked.Fx, rtol=1e-6) and np.allclose(pred["Fy_N"], locked.Fy, rtol=1e-6)
    assert p.v_eps < 0.01 * 0.01 * math.cos(math.radians(75))


@pytest.mark.parametrize("header_row, pattern", [
    ("travel_speed_m_s,rim_speed_m_s,slip_angle_deg,load_N,Fx_N,Fy_N,My_Nm\n0.03,0.04,0,17,-1,0,500\n",
     r"row 2, column 'My_Nm': moment over 20 × load × radius"),
    ("travel_speed_m_s,rim_speed_m_s,slip_angle_deg,load_N,Fx_N,Fy_N\n-0.03,0.04,0,17,-1,0\n",
     r"row 2, column 'travel_speed_m_s': travel speed must be > 0"),
    ("travel_speed_m_s,rim_speed_m_s,slip_angle_deg,load_N,Fx_N,Fy_N\n30,40,0,17,-1,0\n",
     r"row 2, column 'travel_speed_m_s': travel speed over 10 m/s"),
    ("travel_speed_m_s,rim_speed_m_s,slip_angle_deg,load_N,Fx_N,Fy_N\n0.03,-0.05,0,17,-1,0\n",
     r"row 2, column 'rim_speed_m_s': rim speed < 0"),
    ("slip_ratio,slip_angle_deg,load_N,Fx_N,Fy_N,Fz_N\n0.1,0,17,-1,0,17000\n",
     r"row 2, column 'Fz_N': force over 20 times the load"),
])
def test_speeds_moments_and_fz_in_the_wrong_unit(tmp_path, header_row, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        load_one_wheel(_one_wheel(tmp_path, header_row))


def test_cmu_reader_checks_values(tmp_path):
    """The CMU reader checks what the generic reader checks, naming the CMU file's columns."""
    path = shared_data_or_skip("cmu-3d-terramechanics")
    lines = (path / "single_wheel_slip_angle_condition_means_smooth.csv").read_text().splitlines()
    head = lines[0].split(",")
    for column, value, pattern in (("Fx_long_N", "nan", r"row 3, column 'Fx_long_N': value 'nan' is not finite"),
                                   ("Fz_load_N", "-5", r"row 3, column 'Fz_load_N': load must be > 0 N"),
                                   ("meas_Vx_mm_s", "0", r"row 3, column 'meas_Vx_mm_s': travel speed must be > 0")):
        row = lines[2].split(",")
        row[head.index(column)] = value
        bad = tmp_path / f"cmu_{column}.csv"
        bad.write_text("\n".join([lines[0], lines[1], ",".join(row), *lines[3:]]) + "\n")
        with pytest.raises(MoonrakerError, match=pattern):
            read_cmu_single_wheel(bad)


@pytest.mark.parametrize("run, manifest_edit, pattern", [
    ("time_s,x_m,y_m,yaw_deg\n0,0,0,0\n200,0.007,0,0\n9000,0.014,0,0\n", None,
     r"r1.csv, row 4, column 'time_s': run of 9000 s, longer than the 7200 s .*milliseconds"),
    ("time_s,x_m,y_m,yaw_deg\n-1,0,0,0\n0.2,0.007,0,0\n", None, r"row 2, column 'time_s': time starts at -1 s"),
    ("time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.2,0.007,-9,0\n", None, r"row 3, column 'y_m': jumps of more than 5 m"),
    ("time_s,x_m,y_m,yaw_deg\n0,0,0,0\n0.2,0.7,0,0\n0.4,1.4,0,0\n", None,
     r"column 'x_m': the positions travel 1.4 m in 0.4 s, over 10 times what speed_m_s = 0.03"),
    ("time_s,x_m,y_m,yaw_deg\n0,0,0,0.1745\n0.2,0.007,0,0.1745\n", ("heading_deg = 0.0", "heading_deg = 10.0"),
     r"row 2, column 'yaw_deg': yaw starts at 0.1745 for heading_deg = 10: it looks like radians"),
    ("# logged 2026-12-15\n\ntime_s,x_m,y_m,yaw_deg\n0,0,0,0\n# pause\n0.2,0.007,0,0\n0.2,0.014,0,0\n", None,
     r"row 7, column 'time_s': duplicated time"),  # the line an editor shows
])
def test_traverse_units_and_lines_are_checked(tmp_path, run, manifest_edit, pattern):
    manifest = MANIFEST.replace(*manifest_edit) if manifest_edit else MANIFEST
    with pytest.raises(MoonrakerError, match=pattern):
        load_traverse(_traverse(tmp_path, run, manifest))


def test_a_byte_order_mark_is_read(tmp_path):
    """Spreadsheet exports start with a UTF-8 byte-order mark."""
    path = _one_wheel(tmp_path)
    path.write_text("\ufeff" + CSV, encoding="utf-8")
    path.with_suffix(".toml").write_text("\ufeff" + TOML, encoding="utf-8")
    assert len(load_one_wheel(path)) == 3


def test_unknown_keys_and_a_file_used_twice_are_refused(tmp_path):
    with pytest.raises(MoonrakerError, match=r"\[wheel\]: unknown key 'radius'; did you mean 'radius_m'"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML.replace("grouser_count = 0", "grouser_count = 0\nradius = 1")))
    with pytest.raises(MoonrakerError, match=r"\[\[run\]\] #1: unknown key 'slope'; did you mean 'slope_deg'"):
        load_traverse(_traverse(tmp_path, manifest=MANIFEST + "slope = 3\n"))
    # a misspelt table or a value where a set name belongs is refused, not dropped
    with pytest.raises(MoonrakerError, match=r"d.toml: unknown table 'modle'; did you mean 'model'"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML + '[modle]\npreset = "thesis"\n'))
    with pytest.raises(MoonrakerError, match=r"\[soil\]: unknown key 'cohesion'.*values belong in a set file"):
        load_one_wheel(_one_wheel(tmp_path, toml=TOML.replace('set = "toyoura"', 'set = "toyoura"\ncohesion = 500')))
    with pytest.raises(MoonrakerError, match=r"manifest.toml: unknown table 'rovers'; did you mean 'rover'"):
        load_traverse(_traverse(tmp_path, manifest=MANIFEST.replace("[rover]", '[rovers]\nset = "x"\n[rover]')))
    with pytest.raises(MoonrakerError, match=r"\[model\]: unknown key 'presets'"):
        load_traverse(_traverse(tmp_path, manifest='[model]\npresets = "b0"\n' + MANIFEST))
    # [source] is free text: any keys
    assert load_one_wheel(_one_wheel(tmp_path, toml=TOML + 'lab = "CMU"\n')).source == "test"
    with pytest.raises(MoonrakerError, match=r"manifest.toml \[\[run\]\] #1: file 'r9.csv' not found in "):
        load_traverse(_traverse(tmp_path, manifest=MANIFEST.replace("r1.csv", "r9.csv")))
    twice = MANIFEST + MANIFEST[MANIFEST.index("[[run]]"):]
    with pytest.raises(MoonrakerError, match=r"\[\[run\]\] #2: file 'r1.csv' is already the file of an earlier run"):
        load_traverse(_traverse(tmp_path, manifest=twice))


OMEGA_HEAD = "time_s,x_m,y_m,yaw_deg,omega_1_rad_s,omega_2_rad_s,omega_3_rad_s,omega_4_rad_s\n"


def test_measured_wheel_rates_are_read_and_checked(tmp_path):
    ok = OMEGA_HEAD + "0,0,0,0,0.3,0.3,0.3,0.3\n0.2,0.007,0,0,0.31,0.3,0.29,0.3\n"
    run = load_traverse(_traverse(tmp_path, ok)).runs[0]
    assert run.omega.shape == (2, 4) and run.omega[1, 2] == 0.29
    assert load_traverse(_traverse(tmp_path)).runs[0].omega is None
    partial = "time_s,x_m,y_m,yaw_deg,omega_1_rad_s,omega_2_rad_s\n0,0,0,0,0.3,0.3\n0.2,0.007,0,0,0.3,0.3\n"
    with pytest.raises(MoonrakerError, match=r"has omega_1_rad_s, omega_2_rad_s but not omega_3_rad_s, omega_4_rad_s"):
        load_traverse(_traverse(tmp_path, partial))
    # 1.7 rad/s turns the 0.109 m rims at 0.19 m/s, under the 1 m/s speed cap; 180 rad/s does not
    degs = OMEGA_HEAD + "0,0,0,0,1.7,1.7,1.7,1.7\n0.2,0.007,0,0,1.7,1.7,1.7,180\n"
    with pytest.raises(MoonrakerError, match=r"row 3, column 'omega_4_rad_s': wheel rate 180 rad/s .*deg/s\? rpm\?"):
        load_traverse(_traverse(tmp_path, degs))
    # 0.5 m/s over ground on wheels of 0.109 m turning at 0.3 rad/s (0.033 m/s): not this rover's wheels
    fast = OMEGA_HEAD + "0,0,0,0,0.3,0.3,0.3,0.3\n0.2,0.1,0,0,0.3,0.3,0.3,0.3\n"
    with pytest.raises(MoonrakerError, match=r"travels 0.5 m/s but wheels of radius 0.109.* m .* do not match"):
        load_traverse(_traverse(tmp_path, fast, MANIFEST.replace("0.03", "0.3")))
    with pytest.raises(MoonrakerError, match=r"unknown column 'omega_5_rad_s'"):
        load_traverse(_traverse(tmp_path, ok.replace("omega_4", "omega_5")))


@pytest.mark.parametrize("file", ["/tmp/r1.csv", "../r1.csv", "sub/../../r1.csv"])
def test_run_files_must_lie_inside_the_dataset_folder(tmp_path, file):
    with pytest.raises(MoonrakerError, match=r"must be a path inside the dataset folder"):
        load_traverse(_traverse(tmp_path, manifest=MANIFEST.replace('"r1.csv"', f'"{file}"')))


def test_measured_wheel_rates_are_replayed_by_the_diagnosis(tmp_path):
    """A run driven with rates other than the commanded ones: with its omega columns the model
    replays them and reproduces the run; without them it follows the manifest's rate."""
    from moonraker_mj.diagnose import TraverseProblem
    from moonraker_mj.sim import RunConfig, simulate

    steer = ((0.0, 0.3, 0.3, 0.3, 0.3), (2.0, 0.36, 0.36, 0.24, 0.24))
    res = simulate(RunConfig(slope_deg=10.0, duration=6.0, wheel_rate=0.3, wheel_rate_profile=steer, record_hz=20))
    cols = [res.column("time_s"), res.column("x_m"), res.column("y_m"), np.degrees(res.column("yaw_rad"))]
    cols += [res.wheel("omega_rad_s", i) for i in range(1, 5)]
    def csv(head, cs):
        return head + "".join(",".join(f"{v:.6g}" for v in row) + "\n" for row in np.column_stack(cs))

    manifest = MANIFEST.replace("speed_m_s = 0.03", "wheel_rate_rad_s = 0.3")
    side = {}
    for label, run in (("measured", csv(OMEGA_HEAD, cols)), ("commanded", csv("time_s,x_m,y_m,yaw_deg\n", cols[:4]))):
        (tmp_path / label).mkdir()
        problem = TraverseProblem(load_traverse(_traverse(tmp_path / label, run, manifest)))
        pred = problem.predict(problem.soil)[0]
        r = problem.data.runs[0]
        side[label] = float(np.max(np.hypot(pred["x"] - r.x, pred["y"] - r.y)))
    assert "replayed in 1 of 1" in TraverseProblem(load_traverse(tmp_path / "measured" / "trav")).wheel_rates
    assert side["measured"] < 0.001 < 0.005 < side["commanded"], side  # 0.16 mm against 10 mm


def test_a_traverse_prediction_made_again_is_not_simulated_again(tmp_path):
    """The search meets the same model often (the base model at the start of every cause's fit):
    the same soil values and run overrides give the same prediction without a simulation; any
    other value, in the soil or the setup, is simulated."""
    from moonraker_mj.diagnose import TraverseProblem
    from moonraker_mj.parameters import load_soil
    from moonraker_mj.synth import synth_traverse
    from moonraker_mj.variants import soil_variant

    path = synth_traverse(tmp_path / "t", seed=1, duration=3.0, runs=((10.0, 0.0, 0.03), (20.0, 10.0, 0.06)))
    problem = TraverseProblem(load_traverse(path))
    first = problem.predict(problem.soil)
    assert problem.simulated_runs == 2
    again = problem.predict(load_soil(problem.soil.name))  # the same values, loaded anew
    assert problem.simulated_runs == 2
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(first, again) for k in ("x", "y", "yaw"))
    other = problem.predict(soil_variant(problem.soil, {"c": problem.soil.values.c + 100.0}))
    shifted = problem.predict(problem.soil, {"slope_offset": 0.01})
    assert problem.simulated_runs == 6
    assert not np.array_equal(other[1]["y"], first[1]["y"]) and not np.array_equal(shifted[1]["y"], first[1]["y"])
    fresh = TraverseProblem(load_traverse(path)).predict(problem.soil)  # bit-identical to a new simulation
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(first, fresh) for k in ("x", "y", "yaw"))


def test_logged_wheel_rates_explain_a_wheel_speed_bias(tmp_path):
    """Wheels turning 15 % slower than commanded: without the logged rates the base model is far
    off the trajectories; with them (synth --wheel-rates) it replays the real rates and is within
    the noise, so nothing is left to blame on the soil or the setup."""
    from moonraker_mj.diagnose import TraverseProblem
    from moonraker_mj.synth import synth_traverse

    runs = ((10.0, 0.0, 0.03), (20.0, 10.0, 0.06))
    chi2 = {}
    for logged in (False, True):
        path = synth_traverse(tmp_path / f"t{logged}", effect="wheel_speed_bias", magnitude=0.85, seed=3,
                              duration=10.0, runs=runs, wheel_rates=logged)
        problem = TraverseProblem(load_traverse(path))
        r = problem.residuals(problem.predict(problem.soil))
        chi2[logged] = float(np.mean(r ** 2))
    assert chi2[True] < 2.0 < 20.0 < chi2[False], chi2
    rates = problem.measured_rates()  # the bias itself, measured directly
    assert [m["measured_over_commanded"] for m in rates] == pytest.approx([0.85, 0.85], abs=0.005)
    assert all(abs(m["left_minus_right_over_mean"]) < 0.01 for m in rates)


def test_position_noise_at_a_high_logging_rate_is_not_taken_for_speed(tmp_path):
    """3 mm position noise logged at 100 Hz sums to metres of apparent path: the speed and wheel
    checks use positions at least 1 s apart."""
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 20.0, 0.01)
    x, y = 0.03 * t + rng.normal(0, 0.003, t.size), rng.normal(0, 0.003, t.size)
    rows = "".join(f"{a:.3f},{b:.5f},{c:.5f},0,0.33,0.33,0.33,0.33\n" for a, b, c in zip(t, x, y))
    run = load_traverse(_traverse(tmp_path, OMEGA_HEAD + rows)).runs[0]
    assert run.omega.shape == (t.size, 4)


def test_subset_cuts_every_row_field_alike(tmp_path):
    import dataclasses

    from moonraker_mj.synth import synth_one_wheel

    d = load_one_wheel(synth_one_wheel(tmp_path / "d", effect="none", seed=2))
    d.groups = {"trial": np.arange(len(d))}
    keep = np.degrees(np.abs(d.beta)) > 10
    sub = d.subset(keep, name="wide")
    assert sub.name == "wide" and len(sub) == keep.sum() < len(d)
    for f in dataclasses.fields(d):
        a, b = getattr(d, f.name), getattr(sub, f.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(b, a[keep]), f.name
        elif isinstance(a, dict):
            assert set(b) == set(a) and all(np.array_equal(b[k], a[k][keep]) for k in a), f.name
        elif f.name != "name":
            assert b is a, f.name
    assert d.speed is not None and np.array_equal(sub.groups["trial"], np.flatnonzero(keep))
    for bad in (np.arange(len(d)) % 2, keep[:-1]):
        with pytest.raises(MoonrakerError, match="boolean row mask"):
            d.subset(bad)
