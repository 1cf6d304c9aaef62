"""Run outputs: CSV/NPZ trajectory with its JSON sidecar, the Rerun recording, the CLI."""

import json
import math
import re
import socket
import subprocess

import numpy as np
import pytest

import moonraker_mj.viz as viz
from moonraker_mj.cli import main
from moonraker_mj.parameters import load_rover
from moonraker_mj.sim import RunConfig, load_calibration, simulate
from moonraker_mj.sim.output import write_csv
from moonraker_mj.viz import check_recording, read_entity_paths, read_series, write_recording

RUN_KEYS = {"slope_deg", "heading_deg", "duration_s", "distance_m", "side_slip_m", "drift_angle_deg",
            "side_slip_ratio", "mean_slip", "mean_slip_angle_deg", "status", "table_id", "wall_s", "rtf"}


@pytest.fixture(scope="module")
def res():
    return simulate(RunConfig(slope_deg=15, duration=10))


def test_csv_and_sidecar(res, tmp_path):
    p = write_csv(res, tmp_path / "run.csv")
    header = p.read_text().splitlines()[0].split(",")
    for col in ("time_s", "x_m", "y_m", "yaw_deg", "v_forward_m_s", "v_left_m_s", "yaw_rate_deg_s"):
        assert col in header
    for i in range(1, 5):
        for q in ("slip", "slip_angle_{}_deg", "load_{}_N", "Fx_{}_N", "Fy_{}_N", "Mx_{}_Nm", "My_{}_Nm",
                  "Mz_{}_Nm", "sinkage_{}_m", "torque_{}_Nm", "power_{}_W"):
            assert (q.format(i) if "{}" in q else f"{q}_{i}") in header
    data = np.loadtxt(p, delimiter=",", skiprows=1)
    assert data.shape == (len(res.data), len(header)) and np.all(np.isfinite(data))
    assert data[-1, header.index("y_m")] == pytest.approx(res.column("y_m")[-1], rel=1e-8)
    meta = json.loads((tmp_path / "run.csv.json").read_text())
    assert meta["table_id"] == res.summary["table_id"] and meta["code_version"]
    assert meta["config"]["slope_deg"] == 15 and meta["summary"]["status"] == "ok"
    assert meta["model"]["soil"]["content_hash"] and meta["wheel_names"]["1"] == "wheel_fl"


def test_npz_output(res, tmp_path):
    p = write_csv(res, tmp_path / "run.npz")
    with np.load(p, allow_pickle=False) as z:
        assert z["time_s"].shape == (len(res.data),)
        assert np.allclose(z["slip_angle_2_deg"], np.degrees(res.wheel("slip_angle_rad", 2)))


def test_recording_round_trip(res, tmp_path):
    p = write_recording(res, tmp_path / "run.rrd")
    assert check_recording(p) == p  # what replay checks before it starts the viewer
    paths = read_entity_paths(p)
    for e in ("/world/slope", "/world/slope/ground", "/world/slope/rover/chassis", "/world/slope/rover/wheel_fl",
              "/world/slope/forces", "/world/slope/trajectory", "/signals/slip_ratio", "/signals/load_N",
              "/signals/Fy_N", "/signals/body/side_slip_m"):
        assert e in paths, e
    t, v = read_series(p, "/signals/slip_angle_deg")
    assert np.allclose(t, res.column("time_s"), atol=1e-9)
    assert v.shape == (len(res.data), 4)
    assert np.allclose(v[:, 2], np.degrees(res.wheel("slip_angle_rad", 3)), rtol=1e-6)
    _, load = read_series(p, "/signals/load_N")
    assert np.allclose(load.sum(axis=1)[len(t) // 2:], 6.928 * 9.80665 * math.cos(math.radians(15)), rtol=1e-5)
    # content-deterministic: a second recording of the same run has the same series
    p2 = write_recording(res, tmp_path / "again.rrd")
    assert np.array_equal(read_series(p2, "/signals/Fx_N")[1], read_series(p, "/signals/Fx_N")[1])


def test_cli_run_json_and_files(capsys, tmp_path):
    out, rrd = tmp_path / "t.csv", tmp_path / "t.rrd"
    rc = main(["run", "--slope", "10", "--duration", "5", "--out", str(out), "--rrd", str(rrd), "--json",
               "--quiet"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and RUN_KEYS <= set(d)
    assert d["status"] == "ok" and d["duration_s"] == pytest.approx(5.0)
    assert out.exists() and rrd.exists() and (tmp_path / "t.csv.json").exists()


@pytest.mark.parametrize("argv, pattern", [
    (["run", "--slope", "90"], r"--slope = 90 deg is outside the valid range \(-90, 90\) deg"),
    (["run", "--speed", "-0.02"], "--speed = -0.02 m/s is outside"),
    (["run", "--duration", "-5"], "--duration = -5 s is outside"),
    (["run", "--input", "thrust"], "invalid choice: 'thrust'"),
    (["run", "--model", "b0,bulldozing=maybe"], "model option bulldozing = 'maybe' is not valid"),
    (["run", "--out", "x.txt"], "must end in .csv or .npz"),
    (["run", "--rrd", "x.csv"], "must end in .rrd"),
    (["replay", "/nonexistent.rrd"], "no such recording"),
    (["run", "--rover", "no-such-rover"], "no-such-rover"),
    (["run", "--calibration", "/nonexistent.json"], "--calibration /nonexistent.json: no such file"),
    (["sweep", "--slope", "nan:20:5"], "finite"),
    (["sweep", "--scheduler", "foo", "--out", "/tmp/moonraker-test-sweep"], "cannot reach the Dask scheduler"),
    (["uncertainty", "--vary", "phi=e:40deg"], "plain numbers"),
    (["uncertainty", "--vary", "phi=36:40", "--workers", "-1"], r"--workers = -1 is outside"),
    (["sensitivity", "--workers", "0"], r"--workers = 0 is outside"),
    (["diagnose", "x.csv", "--workers", "-1"], r"--workers = -1 is outside"),
    (["sensitivity", "--out", "/proc/x"], "cannot create the folder /proc/x"),
])
def test_cli_run_bad_input(capsys, argv, pattern):
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and re.search(pattern, err[0]), err


def _fake_recording(path):
    path.write_bytes(b"RRF2" + bytes(8) + b"rest of a recording")
    return path


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def no_viewer(monkeypatch):
    """Fail the test if replay would start the Rerun viewer or server."""

    def refuse(*a, **k):
        raise AssertionError(f"the viewer was started: {a}")

    monkeypatch.setattr(viz.subprocess, "run", refuse)


@pytest.mark.parametrize("web", [[], ["--web"]])
@pytest.mark.parametrize("content, pattern", [
    (b"", r"empty\.rrd is not a Rerun recording \(empty file\)"),
    (b"\x00garbage" * 50, r"empty\.rrd is not a Rerun recording \(starts with"),
    (b"RRF2", r"not a Rerun recording \(truncated header\)"),
    (b"RRF0" + bytes(20), r"empty\.rrd is a recording of an older Rerun \(header RRF0\)"),
    (None, r"adir\.rrd is a folder, not a recording"),
])
def test_replay_refuses_what_is_not_a_recording(tmp_path, capsys, no_viewer, monkeypatch, web, content, pattern):
    monkeypatch.delenv("DISPLAY", raising=False)  # the file is checked before the display
    if content is None:
        f = tmp_path / "adir.rrd"
        f.mkdir()
    else:
        f = tmp_path / "empty.rrd"
        f.write_bytes(content)
    rc = main(["replay", *web, str(f)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and re.search(pattern, err[0]), err


@pytest.mark.parametrize("argv, pattern", [
    (["--web-port", "-1"], r"--web-port = -1 is outside the valid range \[1, 65535\]"),
    (["--web-port", "99999"], r"--web-port = 99999 is outside the valid range \[1, 65535\]"),
    (["--web-port", "0"], r"--web-port = 0 is outside the valid range \[1, 65535\]"),
    (["--port", "0"], r"--port = 0 is outside the valid range \[1, 65535\]"),
    (["--port", "70000"], r"--port = 70000 is outside the valid range"),
    (["--port", "9090"], r"--web-port and --port are both 9090"),
    (["--bind", "nonsense.invalid"], r"--bind 'nonsense.invalid' is not an IP address"),
    (["--bind", "192.0.2.1"], r"--bind 192\.0\.2\.1 --web-port \d+: cannot serve there"),
    (["--web-port", "{busy}"], r"--web-port \d+: cannot serve there \(Address already in use\)"),
])
def test_replay_web_checks_ports_and_address_before_serving(tmp_path, capsys, no_viewer, argv, pattern):
    f = _fake_recording(tmp_path / "r.rrd")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        argv = [a.format(busy=busy.getsockname()[1]) for a in argv]
        rc = main(["replay", "--web", *argv, str(f)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and re.search(pattern, err[0]), err
    assert "usage" not in err[0].lower() and "try --web" not in err[0]


def test_replay_web_failure_does_not_suggest_web(tmp_path, capsys, monkeypatch):
    f = _fake_recording(tmp_path / "r.rrd")
    web, data = _free_port(), _free_port()
    while data == web:
        data = _free_port()
    seen = []
    monkeypatch.setattr(viz.subprocess, "run", lambda cmd: seen.append(cmd) or subprocess.CompletedProcess(cmd, 1))
    rc = main(["replay", "--web", "--web-port", str(web), "--port", str(data), str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and seen and "--serve-web" in seen[0]
    assert f"127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{data}%2Fproxy" in err
    assert "the web viewer server exited with code 1" in err and "try --web" not in err


def test_a_rover_set_with_other_masses_drives_the_model(tmp_path, capsys):
    """A rover set (e.g. fitted by diagnose) changes masses and inertias of the Moonraker MJCF;
    a calibration file shifts the slope; a different geometry is refused."""
    src = open(load_rover("moonraker").meta.path).read()
    heavy = tmp_path / "heavy.toml"
    heavy.write_text(src.replace('name = "moonraker"', 'name = "heavy"').replace("value = 5.24", "value = 7.86"))
    out = {}
    for name, argv in (("base", []), ("heavy", ["--rover", str(heavy)])):
        assert main(["run", "--slope", "15", "--duration", "10", "--quiet", "--json", *argv]) == 0
        out[name] = json.loads(capsys.readouterr().out)
    assert out["heavy"]["status"] == "ok" and out["heavy"]["max_load_N"] > 1.3 * out["base"]["max_load_N"]
    assert out["heavy"]["side_slip_m"] != out["base"]["side_slip_m"]
    wide = tmp_path / "wide.toml"
    wide.write_text(src.replace('name = "moonraker"', 'name = "wide"').replace("0.24, -0.06", "0.30, -0.06"))
    assert main(["run", "--rover", str(wide), "--duration", "1"]) == 2
    assert "wheel positions differ" in capsys.readouterr().err
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"calibration": {"slope_offset": 5.0}}))
    assert main(["run", "--slope", "10", "--duration", "10", "--quiet", "--json", "--calibration", str(cal)]) == 0
    shifted = json.loads(capsys.readouterr().out)
    assert shifted["side_slip_m"] == pytest.approx(out["base"]["side_slip_m"], rel=1e-9)  # 10 + 5 = 15 deg
    assert shifted["slope_deg"] == 10.0 and shifted["true_slope_deg"] == 15.0  # said, not hidden
    assert main(["run", "--slope", "10", "--duration", "1", "--quiet", "--calibration", str(cal)]) == 0
    assert "calibrated: true slope 15 deg" in capsys.readouterr().out
    cal.write_text(json.dumps({"calibration": {"slope_offset": "five"}}))
    assert main(["run", "--calibration", str(cal)]) == 2
    assert "must be a finite number" in capsys.readouterr().err


def test_calibration_by_name(tmp_path, monkeypatch, capsys):
    """A calibration is found by the name the diagnosis reports, in the user's folder."""
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path))
    (tmp_path / "calibration").mkdir()
    (tmp_path / "calibration" / "ds-fit-1234abcd.json").write_text(
        json.dumps({"calibration": {"slope_offset": 2.0}, "stderr": {"slope_offset": 0.05}}))
    assert load_calibration("ds-fit-1234abcd") == {"slope_offset_deg": 2.0}
    # a dataset name with a dot is still a name; a file of that name here is taken first
    (tmp_path / "calibration" / "trav_2024.06-fit-1234abcd.json").write_text(json.dumps({"calibration": {"slope_offset": 1.0}}))
    assert load_calibration("trav_2024.06-fit-1234abcd") == {"slope_offset_deg": 1.0}
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mycal").write_text(json.dumps({"calibration": {"heading_offset": 3.0}}))
    assert load_calibration("mycal") == {"heading_offset_deg": 3.0}
    assert main(["run", "--calibration", "ds-fit-00000000", "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "ds-fit-00000000: no such file" in err and str(tmp_path / "calibration") in err


def test_attitude_curve_file_mistakes(tmp_path, capsys):
    f = tmp_path / "c.json"
    f.write_text("[1, 2, 3]")
    assert main(["attitude", "--curve", str(f), "--slope", "10"]) == 2
    assert "JSON object" in capsys.readouterr().err


def _static(path, entity, component):
    """A static component of an entity in a recording, as an array of rows."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    for ch in RrdReader(str(path)).store().stream().filter(content=entity, is_static=True, components=component):
        if str(ch.entity_path) == entity:
            col = ch.to_record_batch().column(component).flatten()
            while pa.types.is_list(col.type) or pa.types.is_fixed_size_list(col.type):
                col = col.flatten()
            return col.to_numpy(zero_copy_only=False)
    raise AssertionError(f"{entity} {component} not in {path}")


def test_a_recording_draws_the_rovers_bodies_the_ground_by_soil_and_the_contact_patches(tmp_path):
    """Sojourner over a bump onto another soil: its rockers and bogies are drawn and move, the
    ground is a mesh coloured by soil, and each wheel's contact patch (b wide, the sunk chord long)
    takes the colour of the soil under it."""
    (tmp_path / "map.toml").write_text('default = "jsme2005-regolith"\n[[region]]\nsoil = "toyoura"\n'
                                       'polygon = [[0.3, -2.0], [3.0, -2.0], [3.0, 2.0], [0.3, 2.0]]\n')
    res = simulate(RunConfig(rover="sojourner", slope_deg=0, terrain="bump:0.03,0.3", terrain_size=(4.0, 3.0),
                             soil_map=str(tmp_path / "map.toml"), duration=12, record_hz=20))
    p = write_recording(res, tmp_path / "s.rrd")
    paths = read_entity_paths(p)
    for e in ("/world/slope/rover/rocker_left/capsules", "/world/slope/rover/bogie_right", "/world/slope/rover/wheel_rm",
              "/world/slope/contact_patches", "/world/slope/ground/soils"):
        assert e in paths, e
    colours = _static(p, "/world/slope/ground", "Mesh3D:vertex_colors")
    assert len(np.unique(colours)) == 2  # two soils, two colours
    _, half = read_series(p, "/world/slope/contact_patches", component="Boxes3D:half_sizes")
    assert half.shape == (len(res.data), 6, 3)
    loaded = res.wheel("load_N", 1) > 0
    assert np.allclose(half[loaded, 0, 1], 0.035)  # b / 2 of the sojourner wheel
    h = res.wheel("sinkage_m", 1)[loaded]
    assert np.allclose(half[loaded, 0, 0], np.sqrt(2 * 0.065 * h - h * h), rtol=1e-5)
    _, col = read_series(p, "/world/slope/contact_patches", component="Boxes3D:colors")
    soil = res.wheel("soil", 1)
    assert col[0, 0] != col[-1, 0] and soil[0] == 0 and soil[-1] == 1
