"""Parameter sets: names other tools use, units, ranges, provenance, user sets, bad files."""

import math

import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.parameters import available_sets, load_rover, load_set, load_soil, load_wheel

from ..conftest import refuses_edit

SOILS = ("toyoura", "cmu-lab-sand", "jsme2005-regolith")
WHEELS = ("pfm2", "pfm2-smooth", "thesis-test-wheel", "cmu-k10-smooth")


def test_builtin_names_exist():
    assert set(SOILS) <= set(available_sets("soil"))
    assert set(WHEELS) <= set(available_sets("wheel"))
    assert "moonraker" in available_sets("rover")


@pytest.mark.parametrize("kind, name", [("soil", s) for s in SOILS] + [("wheel", w) for w in WHEELS]
                         + [("rover", "moonraker")])
def test_every_set_has_provenance(kind, name):
    s = load_set(kind, name)
    assert s.meta.kind in ("literature", "measured", "fitted")
    assert s.meta.source.strip()
    assert len(s.content_hash) == 16
    if kind == "soil":
        assert set(s.meta.made_for) >= {"pressure", "shear", "rear_ratio"}


def test_toyoura_is_table1_read_correctly():
    v = load_soil("toyoura").values
    assert v.phi == pytest.approx(math.radians(38.0))
    assert v.rho * 9.80665 * v.k_phi_prime == pytest.approx(1490 * 1203.54, rel=1e-12)  # γ k'φ
    assert (v.k_x0, v.k_x1, v.k_x2, v.k_y0) == (0.07, -0.0403, -0.0073, 0.0306667)
    assert v.kappa == 0.5 and v.k_iso == 0.028329167
    assert v.X_c == pytest.approx(math.radians(26.0))


def test_units_are_converted_to_si():
    cmu = load_soil("cmu-lab-sand").values
    assert cmu.c == 1000.0 and cmu.k_phi == 8.0e6 and cmu.rho == 1330.0
    assert load_wheel("cmu-k10-smooth").values.r == 0.058
    assert load_wheel("pfm2").values.grouser_count == 15


def test_rover_matches_thesis_tables():
    v = load_rover("moonraker").values
    assert v.total_mass == pytest.approx(6.928)
    assert v.wheel_positions[0] == (0.19, 0.24, -0.06) and v.wheel_positions[2] == (-0.17, -0.24, -0.06)
    assert v.body_inertia == (0.138, 0.142, 0.230) and v.wheel_inertia == (0.001, 0.00154, 0.001)


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD_SOIL = """kind = "measured"
source = "test"
[values]
c = 0.0
phi = { value = 35, unit = "deg" }
n = 1.1
rho = 1500
a0 = 0.4
a1 = 0.1
kappa = 0.6
k_x0 = 0.02
k_y0 = 0.02
k_phi_prime = 100
"""


def test_path_loading_and_error_names_file_key_value_range(tmp_path):
    s = load_soil(_write(tmp_path, GOOD_SOIL, "mine.toml"))
    assert s.name == "mine" and s.values.phi == pytest.approx(math.radians(35))
    bad = _write(tmp_path, GOOD_SOIL.replace("phi = { value = 35", "phi = { value = 75"))
    with pytest.raises(MoonrakerError, match=r"bad\.toml.*values\.phi.*75.*\(0, 60\] deg"):
        load_soil(bad)


@pytest.mark.parametrize("change, pattern", [
    (("n = 1.1", "n = nan"), r"values\.n.*not finite"),
    (("n = 1.1", "n = 'abc'"), r"values\.n.*not a number"),
    (("n = 1.1", "n = 9"), r"values\.n = 9 is outside the valid range \[0\.2, 3\]"),
    (("n = 1.1", "n = 1.1\nfoo = 1"), r"unknown key values\.foo"),
    (("rho = 1500\n", ""), r"missing required key values\.rho"),
    (('unit = "deg"', 'unit = "furlong"'), r"unit 'furlong' not accepted"),
    (('kind = "measured"', 'kind = "guess"'), r"kind = 'guess'"),
    (("k_phi_prime = 100", ""), r"Reece.*or Bekker"),
    (("k_y0 = 0.02\n", ""), r"k_x0 and k_y0 go together"),
    (("[values]", "[values"), r"not valid TOML"),
])
def test_bad_soil_files(tmp_path, change, pattern):
    refuses_edit(load_soil, lambda text: _write(tmp_path, text), GOOD_SOIL, change, pattern)


def test_wheel_and_rover_consistency_checks(tmp_path):
    w = 'kind = "literature"\nsource = "t"\n[values]\nr = 0.09\nb = 0.08\ngrouser_count = 12\ngrouser_height = 0.0\n'
    with pytest.raises(MoonrakerError, match="grouser_count = 12 needs grouser_height > 0"):
        load_wheel(_write(tmp_path, w))
    with pytest.raises(MoonrakerError, match="grouser_count.*must be an integer"):
        load_wheel(_write(tmp_path, w.replace("grouser_count = 12", "grouser_count = 1.5")))
    text = (load_rover().meta.path and open(load_rover().meta.path).read())
    swapped = text.replace("[[0.19, 0.24, -0.06], [-0.17, 0.24", "[[-0.17, 0.24, -0.06], [0.19, 0.24")
    with pytest.raises(MoonrakerError, match="row 1.*numbering 1 front-left"):
        load_rover(_write(tmp_path, swapped, "moonraker.toml"))


def test_unknown_set_lists_the_available_ones():
    with pytest.raises(MoonrakerError, match="unknown soil set 'mud'; available: .*toyoura"):
        load_soil("mud")
    with pytest.raises(MoonrakerError, match="does not exist"):
        load_soil("/nonexistent/x.toml")


def test_an_empty_home_variable_means_the_default_folder(monkeypatch):
    from pathlib import Path

    from moonraker_mj.parameters import user_dir

    monkeypatch.setenv("MOONRAKER_MJ_HOME", "")
    assert user_dir() == Path.home() / ".moonraker_mj"  # not "" (the current folder)


def test_user_folder_adds_sets_and_may_not_shadow_builtins(user_home):
    (user_home / "soil").mkdir(parents=True)
    (user_home / "soil" / "my-sand.toml").write_text(GOOD_SOIL)
    assert "my-sand" in available_sets("soil")
    assert load_soil("my-sand").values.n == 1.1
    (user_home / "soil" / "toyoura.toml").write_text(GOOD_SOIL)
    with pytest.raises(MoonrakerError, match="shadows the built-in set 'toyoura'"):
        load_soil("toyoura")


def test_a_name_field_must_match_the_file_name(tmp_path, user_home):
    """A set is listed and chosen by its file name: a different name field is refused."""
    (user_home / "soil").mkdir(parents=True)
    (user_home / "soil" / "filename.toml").write_text('name = "othername"\n' + GOOD_SOIL)
    with pytest.raises(MoonrakerError, match=r"filename\.toml: name = 'othername' differs from the file name "
                                             r"'filename'"):
        load_soil("filename")
    with pytest.raises(MoonrakerError, match="differs from the file name"):
        load_soil(_write(tmp_path, 'name = "othername"\n' + GOOD_SOIL, "mine.toml"))
    assert load_soil(_write(tmp_path, 'name = "mine"\n' + GOOD_SOIL, "mine.toml")).name == "mine"


@pytest.mark.parametrize("phi, ok", [("0.663", False), ("1.0", False), ("1.49", False), ("2", True),
                                     ("38", True)])
def test_a_friction_angle_in_degrees_that_looks_like_radians_is_refused(tmp_path, phi, ok):
    path = _write(tmp_path, GOOD_SOIL.replace("phi = { value = 35", f"phi = {{ value = {phi}"))
    if ok:
        assert load_soil(path).values.phi == pytest.approx(math.radians(float(phi)))
        return
    with pytest.raises(MoonrakerError, match=rf"values\.phi = {float(phi):g} deg looks like radians .*valid range "
                                             r"\(0, 60\] deg.*unit = \"rad\""):
        load_soil(path)


def test_a_friction_angle_in_radians_is_still_accepted(tmp_path):
    deg = 'phi = { value = 35, unit = "deg" }'
    assert load_soil(_write(tmp_path, GOOD_SOIL.replace(deg, "phi = 0.663"))).values.phi == 0.663
    rad = 'phi = { value = 0.02, unit = "rad" }'  # a tiny angle can still be given, as radians
    assert load_soil(_write(tmp_path, GOOD_SOIL.replace(deg, rad))).values.phi == 0.02


ROVER = 'kind = "literature"\nsource = "t"\n[values]\nwheel_set = "pfm2"\nmjcf = "x/scene.xml"\n' \
        '[[wheels]]\nbody = "w1"\nside = "left"\n[[wheels]]\njoint = "j2"\nwheel_set = "pfm2-smooth"\ndriven = false\n'


def test_a_rover_set_names_its_mjcf_and_wheels_and_may_leave_the_masses_to_it(tmp_path):
    """A rover set of its own MJCF: the wheels as [[wheels]] tables, no masses (the MJCF's hold);
    Moonraker's set names its MJCF and its four wheels in the thesis's numbering."""
    v = load_rover(_write(tmp_path, ROVER, "r.toml")).values
    assert v.mjcf == "x/scene.xml" and not v.has_masses and v.body_mass is None
    assert [(w.body, w.joint, w.wheel_set, w.side, w.driven) for w in v.wheels] == [
        ("w1", "", "", "left", True), ("", "j2", "pfm2-smooth", "", False)]
    m = load_rover("moonraker").values
    assert m.mjcf == "moonraker/scene.xml" and m.has_masses
    assert [(w.body, w.side) for w in m.wheels] == [("wheel_fl", "left"), ("wheel_rl", "left"),
                                                     ("wheel_rr", "right"), ("wheel_fr", "right")]


@pytest.mark.parametrize("change, pattern", [
    (('side = "left"', 'side = "up"'), r"r\.toml: wheels\[1\]\.side = 'up'; valid: left, right"),
    (('body = "w1"', 'bogie = "w1"'), r"wheels\[1\]: unknown key 'bogie'; known: body, joint"),
    (('body = "w1"\nside = "left"', 'side = "left"'), r"wheels\[1\]: name the wheel's body"),
    (('joint = "j2"', 'body = "w1"'), r"wheels: body 'w1' is listed twice"),
    (("driven = false", 'driven = "no"'), r"wheels\[2\]\.driven = 'no' must be true or false"),
    (('mjcf = "x/scene.xml"\n', 'mjcf = "x/scene.xml"\nwheels = 4\n'), r"give the wheels as \[\[wheels\]\] tables"),
])
def test_bad_rover_wheel_tables(tmp_path, change, pattern):
    refuses_edit(load_rover, lambda text: _write(tmp_path, text, "r.toml"), ROVER, change, pattern)


def test_a_fitted_set_is_kept_under_a_name_of_ones_own(tmp_path, monkeypatch, capsys):
    """`moonraker sets --keep FITTED --as NAME`: the fitted set (here the shipped CMU sand) written
    to the user's folder under the new name, its values, options and fit record unchanged, listed
    and loadable by it; a name already taken (a literature set), a literature source, and --as
    without --keep are refused, and nothing is written."""
    from moonraker_mj.cli import main
    from moonraker_mj.parameters import load_soil

    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    assert main(["sets", "--keep", "cmu-lab-sand-fitted", "--as", "our-lab-sand", "--title", "our sand"]) == 0
    assert "kept cmu-lab-sand-fitted as our-lab-sand" in capsys.readouterr().out
    kept, src = load_soil("our-lab-sand"), load_soil("cmu-lab-sand-fitted")
    assert kept.meta.kind == "fitted" and kept.meta.title == "our sand" and kept.values == src.values
    assert kept.meta.made_for == src.meta.made_for and kept.meta.fit == src.meta.fit
    assert "Kept as our-lab-sand" in kept.meta.notes
    for argv, message in ((["--keep", "cmu-lab-sand-fitted", "--as", "cmu-lab-sand"], "a soil set of that name exists"),
                          (["--keep", "cmu-lab-sand", "--as", "x2"], "only a fitted set is kept"),
                          (["--keep", "cmu-lab-sand-fitted", "--as", "bad name"], "letters, digits"),
                          (["--as", "x3"], "go together")):
        assert main(["sets", *argv]) == 2
        assert message in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "home" / "soil").iterdir()) == ["our-lab-sand.toml"]
