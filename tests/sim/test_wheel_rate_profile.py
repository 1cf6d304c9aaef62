"""Measured wheel rates replayed: the open-loop law follows a profile (t, ω1..ω4)."""

import dataclasses

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.sim import RunConfig, simulate

BASE = RunConfig(slope_deg=15.0, duration=8.0, wheel_rate=0.8)


def test_a_constant_profile_is_the_constant_rate_and_a_differential_one_steers():
    a = simulate(BASE)
    flat = ((0.0, 0.8, 0.8, 0.8, 0.8), (8.0, 0.8, 0.8, 0.8, 0.8))
    b = simulate(dataclasses.replace(BASE, wheel_rate_profile=flat))
    assert np.array_equal(a.column("y_m"), b.column("y_m"))  # the same run, bit for bit
    # left wheels (1, 2) faster than the right ones (3, 4) from t = 2 s: the rover turns right (yaw < 0)
    steer = ((0.0, 0.8, 0.8, 0.8, 0.8), (2.0, 1.0, 1.0, 0.6, 0.6))
    c = simulate(dataclasses.replace(BASE, wheel_rate_profile=steer))
    t = c.column("time_s")
    cmd1, cmd3 = c.wheel("cmd_rad_s", 1), c.wheel("cmd_rad_s", 3)
    i = np.searchsorted(t, 1.0)
    assert cmd1[i] == pytest.approx(0.9, abs=1e-3) and cmd3[i] == pytest.approx(0.7, abs=1e-3)  # interpolated
    assert cmd1[-1] == pytest.approx(1.0) and cmd3[-1] == pytest.approx(0.6)  # held after the last row
    assert np.degrees(c.column("yaw_rad")[-1]) < -10.0 < np.degrees(a.column("yaw_rad")[-1])
    # a wheel-speed calibration scales the profile
    d = simulate(dataclasses.replace(BASE, wheel_rate_profile=flat, wheel_rate_scale=1.25))
    assert d.wheel("cmd_rad_s", 2)[-1] == pytest.approx(1.0)


@pytest.mark.parametrize("prof, kw, pattern", [
    (((0.0, 1.0, 1.0, 1.0),), {}, r"rows of 5 numbers .* shape \(1, 4\)"),
    (((0.0, 1.0, 1.0, 1.0, float("nan")),), {}, "not finite"),
    (((1.0, 1.0, 1.0, 1.0, 1.0), (0.5, 1.0, 1.0, 1.0, 1.0)), {}, "times must start at t ≥ 0 and increase"),
    # the rim speed cap is the --speed cap: 60 rad/s turns the 0.109 m rims at 6.5 m/s
    (((0.0, 60.0, 1.0, 1.0, 1.0),), {}, r"a rate of 60 rad/s turns a rim of radius 0.109\d* m at 6.5\d* m/s, faster "
                                         r"than the 1 m/s a run may travel .*deg/s\? rpm\?"),
    (((0.0, 1.0, 1.0, 1.0, 1.0),), {"heading_hold": True}, "replaces the wheel-rate law"),
    (((0.0, 1.0, 1.0, 1.0, 1.0),), {"wheel_rate_law": "eq57"}, "replaces the wheel-rate law"),
    ("fast", {}, "rows of 5 numbers"),
])
def test_bad_profiles_are_refused_by_name(prof, kw, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        dataclasses.replace(BASE, wheel_rate_profile=prof, **kw).validate()


def test_cli_run_replays_a_wheel_rate_file(tmp_path, capsys):
    import json

    from moonraker_mj.cli import main

    f = tmp_path / "rates.csv"
    f.write_text("time_s,omega_1_rad_s,omega_2_rad_s,omega_3_rad_s,omega_4_rad_s\n0,0.3,0.3,0.3,0.3\n"
                 "2,0.36,0.36,0.24,0.24\n")
    out = tmp_path / "run.csv"
    assert main(["run", "--slope", "10", "--duration", "4", "--wheel-rates", str(f), "--out", str(out),
                 "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "ok"
    meta = json.loads(out.with_name("run.csv.json").read_text())
    assert meta["config"]["wheel_rate_profile"][1] == [2.0, 0.36, 0.36, 0.24, 0.24]
    f.write_text("time_s,omega_1_rad_s,omega_2_rad_s,omega_3_rad_s,omega_4_rad_s\n0,0.3,0.3,0.3,0.3\n"
                 "0,0.36,0.36,0.24,0.24\n")
    assert main(["run", "--wheel-rates", str(f)]) == 2
    assert "row 3, column 'time_s': duplicated time" in capsys.readouterr().err
    assert main(["run", "--wheel-rates", str(tmp_path / "none.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
