"""Ground beyond the plane: a heightfield ramp under vertical gravity against the tilted plane, the
horizon frame and metrics over a grid, elevation files (.npy, 16-bit .png) read the way a map is
looked at, features a rover drives over, leaving the grid, and bad terrain input."""

import json
import math
import re

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.sim import RunConfig, parse_ground, simulate
from moonraker_mj.sim.metrics import horizon_path

G = 9.80665


def test_a_heightfield_ramp_is_the_twin_of_the_tilted_plane():
    """``ramp:20`` at slope 0 (vertical gravity) against ``--slope 20`` on the plane, 20 s: side slip
    within 0.2 %, drift and steady slip angle within 0.03°, loads within 1e-4. They are not bit-
    identical: MuJoCo stores the grid in float32, collides a sphere with its prisms by the general
    convex collider (not the analytic sphere–plane), and every sum runs in a rotated frame."""
    plane = simulate(RunConfig(slope_deg=20, duration=20)).summary
    ramp = simulate(RunConfig(slope_deg=0, terrain="ramp:20", duration=20)).summary
    assert ramp["status"] == "ok" and ramp["terrain"] == "ramp:20"
    assert ramp["horizon_slope_deg"] == pytest.approx(20.0, abs=1e-9)
    assert ramp["side_slip_m"] == pytest.approx(plane["side_slip_m"], rel=2e-3)
    assert ramp["distance_m"] == pytest.approx(plane["distance_m"], rel=1e-3)
    for k in ("drift_angle_deg", "mean_slip_angle_deg"):
        assert ramp[k] == pytest.approx(plane[k], abs=0.03), k
    assert ramp["heading_creep_deg_s"] == pytest.approx(plane["heading_creep_deg_s"], abs=0.003)
    assert ramp["mean_total_load_N"] == pytest.approx(plane["expected_total_load_N"], rel=1e-4)


def test_the_metrics_over_a_grid_are_measured_in_its_reference_plane():
    """On a ramp the summary's side slip is the path's displacement down the ramp's plane (−y_h),
    not the world's y: the world y shrinks by cos α and z carries the rest."""
    res = simulate(RunConfig(slope_deg=0, terrain="ramp:30", duration=8))
    x, y, z = horizon_path(res)
    wy = res.column("y_m")
    assert res.summary["side_slip_m"] == pytest.approx(-(y[-1] - y[0]), rel=1e-12)
    assert (wy[0] - wy[-1]) == pytest.approx(res.summary["side_slip_m"] * math.cos(math.radians(30)), rel=1e-3)
    assert np.ptp(z) < 2e-3  # the chassis keeps its height above the ramp


def _ramp_file(tmp_path, deg, nx=49, ny=33, size=(12.0, 8.0), png=False):
    """A ramp rising toward +y as a map is written: row 0 the +y edge."""
    x, y = np.meshgrid(np.linspace(-size[0] / 2, size[0] / 2, nx), np.linspace(size[1] / 2, -size[1] / 2, ny))
    z = y * math.tan(math.radians(deg))
    if not png:
        np.save(tmp_path / "ramp.npy", z)
        return tmp_path / "ramp.npy"
    from PIL import Image

    grey = np.round((z - z.min()) / np.ptp(z) * 65535).astype(np.uint16)
    Image.fromarray(grey).save(tmp_path / "ramp.png")
    return tmp_path / "ramp.png"


def test_elevation_files_are_read_as_maps(tmp_path):
    """A ramp written into a .npy (row 0 the +y edge) drives as the analytic ramp on the same nodes;
    the same ramp as a 16-bit PNG with its elevation range drives within its quantisation."""
    ref = simulate(RunConfig(slope_deg=0, terrain="ramp:15", duration=6)).summary
    npy = simulate(RunConfig(slope_deg=0, terrain=str(_ramp_file(tmp_path, 15)), terrain_size=(12.0, 8.0),
                             duration=6)).summary
    rise = 8.0 * math.tan(math.radians(15))
    png = simulate(RunConfig(slope_deg=0, terrain=str(_ramp_file(tmp_path, 15, png=True)),
                             terrain_size=(12.0, 8.0, rise), duration=6)).summary
    assert npy["horizon_slope_deg"] == pytest.approx(15.0, abs=1e-9) and png["horizon_slope_deg"] == pytest.approx(15.0, abs=1e-3)
    assert npy["side_slip_m"] == pytest.approx(ref["side_slip_m"], rel=1e-6, abs=1e-9)
    assert png["side_slip_m"] == pytest.approx(ref["side_slip_m"], rel=2e-3)


def test_a_rover_drives_over_a_bump_and_through_a_crater():
    """Moonraker over a 4 cm ridge: its chassis rises by about the bump and comes down again; into
    and out of a 10 cm crater of 0.6 m: it dips by half of it (the wheels span most of the bowl).
    The horizon frame is level for both."""
    bump = simulate(RunConfig(slope_deg=0, terrain="bump:0.04,0.4", terrain_size=(6.0, 3.0), duration=45))
    crater = simulate(RunConfig(slope_deg=0, terrain="crater:0.1,0.6", terrain_size=(6.0, 3.0), duration=70))
    for res in (bump, crater):
        assert res.summary["status"] == "ok" and res.summary["horizon_slope_deg"] == 0.0
        assert res.summary["displacement_x_m"] > 1.5
    z = bump.column("z_m") - bump.column("z_m")[0]
    assert 0.015 < z.max() < 0.045 and abs(z[-1]) < 2e-3
    zc = crater.column("z_m") - crater.column("z_m")[0]
    assert -0.1 < zc.min() < -0.035 and abs(zc[-1]) < 2e-3


def test_a_run_that_reaches_the_grids_edge_ends_as_left_terrain():
    res = simulate(RunConfig(slope_deg=0, terrain="ramp:0", terrain_size=(1.6, 1.6), duration=30, speed=0.05))
    s = res.summary
    assert s["status"] == "left_terrain" and s["duration_s"] < 20
    assert np.all(np.isfinite(res.data))


def test_elevations_in_the_wrong_unit_are_said(tmp_path):
    z = np.zeros((50, 50))
    z[20:30, 20:30] = 40.0  # 40 "m" blocks on a 5 m grid: millimetres taken for metres
    np.save(tmp_path / "mm.npy", z)
    g = parse_ground(str(tmp_path / "mm.npy"), (5.0, 5.0))
    assert len(g.warnings) == 1 and re.search(r"\d+ deg steep in places .*are the elevations in metres", g.warnings[0])


@pytest.mark.parametrize("make, extra, pattern", [
    (lambda p: np.save(p / "t.npy", np.where(np.eye(5) > 0, np.nan, 0.0)), ["--terrain-size", "2,2"],
     r"t\.npy: elevation is nan at row 0, column 0 \(row 0 the \+y edge\) and 5 node\(s\) in all"),
    (lambda p: np.save(p / "t.npy", np.zeros(10)), ["--terrain-size", "2,2"],
     r"t\.npy: elevation must be a 2-D array .* got shape \(10,\)"),
    (lambda p: np.save(p / "t.npy", np.zeros((4, 4))), [], r"--terrain .*t\.npy: give its size with --terrain-size X_M,Y_M"),
    (lambda p: (p / "t.npy").write_text("not an array"), ["--terrain-size", "2,2"], r"t\.npy: not a readable \.npy array"),
    (lambda p: None, ["--terrain-size", "2,2"], r"--terrain .*t\.npy: no such file"),
    (lambda p: np.save(p / "t.npy", np.zeros((4, 4))), ["--terrain-size", "2,-2"],
     r"--terrain-size Y = -2 m is outside the valid range"),
])
def test_bad_terrain_files_are_one_line_errors(tmp_path, capsys, make, extra, pattern):
    make(tmp_path)
    assert main(["run", "--terrain", str(tmp_path / "t.npy"), *extra, "--duration", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(pattern, err[0]), err


def test_an_8_bit_png_is_refused(tmp_path):
    from PIL import Image

    Image.fromarray(np.zeros((8, 8), dtype=np.uint8)).save(tmp_path / "e.png")
    with pytest.raises(MoonrakerError, match=r"e\.png: a PNG terrain must be 16-bit greyscale .*got mode 'L'"):
        parse_ground(str(tmp_path / "e.png"), (2.0, 2.0, 0.5))


@pytest.mark.parametrize("text, pattern", [
    ("hill:3", r"--terrain 'hill:3' is not a terrain; use --terrain plane\|ramp:DEG"),
    ("ramp:75", r"--terrain ramp DEG = 75 deg is outside the valid range \[-60, 60\]"),
    ("crater:0.2", r"crater takes DEPTH_M,RADIUS_M"),
    ("bump:0.1,-1", r"--terrain bump WIDTH_M = -1 m is outside"),
])
def test_bad_terrain_words(text, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        parse_ground(text)


def test_cli_json_says_the_terrain(capsys):
    assert main(["run", "--terrain", "ramp:10", "--slope", "0", "--duration", "2", "--quiet", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["terrain"], d["rover"], d["wheels"]) == ("ramp:10", "moonraker", 4)
    assert d["horizon_slope_deg"] == pytest.approx(10.0, abs=1e-9)
