"""A fitted set records its fit: the verdict on it and the range of its data, and says so where
it is used beyond that range (wheel, table, run) and where it is listed (sets)."""

import json
import math

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.diagnose import fit_domain
from moonraker_mj.diagnose.record import fit_toml, fitted_title
from moonraker_mj.parameters import load_soil, outside_domain, outside_domain_of
from moonraker_mj.synth import synth_one_wheel


def test_an_unexplained_fit_is_written_as_such_with_its_domain(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    path = synth_one_wheel(tmp_path / "d", effect="fx_offset", magnitude=1.5, seed=5)  # outside the catalogue
    # the cheapest search (the old default): the record is the subject here, not the search
    assert main(["diagnose", str(path), "--json", "--quiet", "--quick"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["cause"] == "unexplained" and res["extended_set"], res["verdict"]
    soil = load_soil(res["extended_set"]["soil"])
    assert soil.meta.title.endswith("(fitted; residual unexplained)")
    fit = soil.meta.fit
    assert fit["verdict"] == "unexplained" and fit["summary"] == res["verdict"]
    assert fit["held_out_error"] == pytest.approx(res["gain"]["held_out_error_after"])
    assert fit["held_out_error_before"] == pytest.approx(res["gain"]["held_out_error_before"])
    dom = fit["domain"]  # SI; the synthetic plan: slips −0.5 to 0.7, slip angles 0–30°
    assert dom["slip_ratio"] == (-0.5, 0.7) and dom["slip_angle"] == pytest.approx((0.0, math.radians(30)))
    assert set(dom) == {"slip_ratio", "slip_angle", "load", "sinkage"}
    # the listing shows it, in the file's units
    assert main(["sets", "--kind", "soil", "--json"]) == 0
    item = next(s for s in json.loads(capsys.readouterr().out)["soil"] if s["name"] == soil.meta.name)
    assert item["fit"]["verdict"] == "unexplained" and item["fit"]["domain"]["slip_angle_deg"] == [0.0, 30.0]
    assert main(["sets", "--kind", "soil"]) == 0
    assert "fit: unexplained (χ²/dof" in capsys.readouterr().out
    # used beyond its data: said on stderr and in the JSON; within it: nothing
    args = ["wheel", "--soil", soil.meta.name, "--wheel", "pfm2-smooth", "--load", "20", "--json"]
    assert main(args + ["--slip", "0.3", "--slip-angle", "45"]) == 0
    out = capsys.readouterr()
    (w,) = json.loads(out.out)["beyond_fitted_domain"]
    assert "slip angle |β| 45 deg is beyond the 0–30 deg" in w and w in out.err
    assert main(args + ["--slip", "0.3", "--slip-angle", "-20"]) == 0
    assert json.loads(capsys.readouterr().out)["beyond_fitted_domain"] == []
    # a run: the wheels' states beyond it, not the start's transient alone
    from moonraker_mj.sim import RunConfig, simulate

    s = simulate(RunConfig(slope_deg=20, heading_deg=30, duration=6.0, soil=soil.meta.name, wheel="pfm2-smooth")).summary
    assert any("slip angle |β|" in w for w in s["beyond_fitted_domain"]), s["beyond_fitted_domain"]
    s = simulate(RunConfig(slope_deg=0, duration=4.0, soil=soil.meta.name, wheel="pfm2-smooth")).summary
    assert s["beyond_fitted_domain"] == []
    assert simulate(RunConfig(slope_deg=20, heading_deg=30, duration=2.0)).summary["beyond_fitted_domain"] == []


def test_the_fit_record_round_trips_and_is_checked(tmp_path):
    record = {"verdict": "explained", "summary": "cohesion explains the data to within noise (χ²/dof = 1.02)",
              "chi2_per_dof": 1.02, "held_out_error": 0.021, "held_out_error_before": 0.09,
              "domain": {"slip_ratio": (-0.2, 0.6), "slip_angle": (0.0, math.radians(15.0)), "load": (10.0, 30.0)}}
    base = (tmp_path / "b.toml")
    base.write_text('name = "b"\nkind = "fitted"\n[values]\n' + "".join(
        f"{k} = {v}\n" for k, v in {"c": 0, "phi": 0.6, "n": 1.0, "rho": 1500, "a0": 0.4, "a1": 0.15, "kappa": 1,
                                    "k_x0": 0.02, "k_y0": 0.02, "k_c": 0, "k_phi": 1e6}.items()))
    text = base.read_text() + "\n".join(fit_toml(record)) + "\n"
    base.write_text(text)
    assert "slip_angle_deg = [0.0, 15.0]" in text  # the file in its own units
    fit = load_soil(str(base)).meta.fit
    assert fit["verdict"] == "explained" and fit["chi2_per_dof"] == 1.02
    assert fit["domain"]["slip_angle"] == pytest.approx((0.0, math.radians(15.0)))
    assert fitted_title("Toyoura", record) == "Toyoura (fitted)"
    assert fitted_title("", {"verdict": "unexplained"}) == "(fitted; residual unexplained)"
    s = load_soil(str(base))
    assert outside_domain(s, load=[12.0, 29.9, 30.1]) == []  # within 0.5 % of the span
    (w,) = outside_domain(s, load=[12.0, 35.0])
    assert "load 12–35 N (50 % of them) is beyond the 10–30 N" in w
    assert outside_domain(s, slope=0.3) == []  # no slope recorded: nothing to compare
    assert outside_domain(load_soil("toyoura"), slip_angle=1.5) == []  # a literature set has no domain
    # the margin: data at one slip angle is not judged to the last digit
    assert outside_domain(s, slip_angle=math.radians(15.4)) == [] and outside_domain(s, slip_angle=math.radians(16))
    assert outside_domain_of([s, s], load=40.0) == outside_domain(s, load=40.0)  # said once
    with pytest.raises(ValueError, match="unknown quantity 'slip'"):
        outside_domain(s, slip=0.2)
    for bad, pattern in [('verdict = "maybe"', r"\[fit\]: verdict = 'maybe'; valid: explained, unexplained"),
                         ('chi2_per_dof = -1', r"chi2_per_dof = -1 must be a finite number >= 0"),
                         ("[fit.domain]\nload_N = [30.0, 10.0]", r"\[fit\].domain: load_N = \[30.0, 10.0\] must be \[min, max\]"),
                         ("[fit.domain]\nslip = [0, 1]", r"\[fit\].domain: unknown key 'slip'"),
                         ("colour = 1", r"\[fit\]: unknown key 'colour'"),
                         ("[fit.domain]\nslip_angle_deg = [-5.0, 10.0]", r"slip_angle_deg = \[-5.0, 10.0\]: a magnitude")]:
        base.write_text(text.split("[fit]")[0] + "[fit]\n" + bad + "\n")
        with pytest.raises(MoonrakerError, match=pattern):
            load_soil(str(base))


def test_a_traverse_domain_is_the_true_slope_and_a_table_says_what_it_covers_beyond(tmp_path, monkeypatch, capsys):
    from moonraker_mj.measured import TraverseDataset, TraverseRun

    runs = [TraverseRun(file=f"r{i}.csv", t=None, x=None, y=None, yaw=None, slope_deg=a, heading_deg=0.0, speed=v,
                        wheel_rate=None) for i, (a, v) in enumerate([(-20.0, 0.03), (-5.0, 0.06)])]
    data = TraverseDataset(name="t", path=str(tmp_path), runs=runs, rover="moonraker", soil="toyoura", model=None)
    dom = fit_domain(data, {"slope_offset": math.radians(-2.0)})  # true slopes −22° and −7°
    assert dom["slope"] == pytest.approx((math.radians(7.0), math.radians(22.0))) and dom["speed"] == (0.03, 0.06)
    # a table of a fitted set: what it covers beyond the data, on stderr (the JSON too)
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    (tmp_path / "home" / "soil").mkdir(parents=True)
    src = load_soil("toyoura").meta.path
    text = open(src).read().replace('name = "toyoura"', 'name = "toyoura-fit-00000000"').replace(
        'kind = "literature"', 'kind = "fitted"')
    rec = {"verdict": "explained", "domain": {"slip_ratio": (0.0, 0.5), "slip_angle": (0.0, math.radians(20))}}
    (tmp_path / "home" / "soil" / "toyoura-fit-00000000.toml").write_text(text + "\n".join(fit_toml(rec)) + "\n")
    assert main(["table", "--soil", "toyoura-fit-00000000", "--wheel", "pfm2-smooth", "--quiet", "--json"]) == 0
    out = capsys.readouterr()
    beyond = json.loads(out.out)["beyond_fitted_domain"]
    assert len(beyond) == 2 and "slip angle |β| 0–90 deg" in beyond[1] and beyond[1] in out.err
    # an empty [fit] table lists no fit line
    (tmp_path / "home" / "soil" / "toyoura-fit-00000000.toml").write_text(text + "\n[fit]\n")
    assert main(["sets", "--kind", "soil"]) == 0
    lines = capsys.readouterr().out.splitlines()  # (the shipped fitted set has its own fit line)
    i = next(i for i, line in enumerate(lines) if "toyoura-fit-00000000" in line)
    assert not any("fit:" in line for line in lines[i + 1:i + 2]), lines[i:i + 2]


def test_synth_with_no_force_noise_has_no_effect_size(tmp_path, capsys):
    assert main(["synth", "--effect", "cohesion", "--noise", "0", "--out", str(tmp_path / "z"), "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["effect_size"]["chi2"] is None and "warning" not in out.err


@pytest.mark.parametrize("rover", ["sojourner", "moonraker"])
def test_a_fitted_rover_set_keeps_its_mjcf_and_wheels(tmp_path, rover):
    """A rover_weight fit writes a rover set that loads and names the same MJCF and [[wheels]] as
    the base set (a rover defined by its MJCF, Sojourner, was written without them and broke), its
    masses × the fitted scale where the base gives masses, else the scale in its notes."""
    from types import SimpleNamespace

    from moonraker_mj.diagnose.extension import _rover_toml
    from moonraker_mj.parameters import load_rover
    from moonraker_mj.sim.scene import rover_mjcf

    base = load_rover(rover)
    path = tmp_path / f"{rover}-fit.toml"
    path.write_text(_rover_toml(base, 0.8, f"{rover}-fit", None, SimpleNamespace(path="runs/")))
    fitted = load_rover(path)
    assert rover_mjcf(fitted) == rover_mjcf(base)
    assert fitted.values.wheels == base.values.wheels and fitted.values.wheel_set == base.values.wheel_set
    if base.values.has_masses:
        assert fitted.values.body_mass == pytest.approx(0.8 * base.values.body_mass)
        assert np.allclose(fitted.values.wheel_positions, base.values.wheel_positions)
    else:
        assert fitted.values.body_mass is None and "mass_scale = 0.8000" in fitted.meta.notes
