"""Soil maps: each wheel takes the soil under its contact; crossing from firm to loose soil raises
slip and side slip; polygons and a raster of names say the same; bad maps are one-line errors."""

import re

import numpy as np
import pytest

from moonraker_mj.cli import main
from moonraker_mj.sim import RunConfig, load_soil_map, simulate

FIRM_TO_LOOSE = """default = "jsme2005-regolith"
[[region]]
soil = "toyoura"
polygon = [[0.45, -4.0], [6.0, -4.0], [6.0, 4.0], [0.45, 4.0]]
"""


def test_crossing_from_firm_to_loose_soil_raises_slip_and_side_slip(tmp_path):
    """Sojourner's smooth rims across a 10° slope from a firm regolith (x < 0.45 m) onto loose
    Toyoura sand: each wheel changes soil as its contact crosses (the front wheels first), and on
    the sand the wheels slip more and the rover slides down-slope faster."""
    (tmp_path / "map.toml").write_text(FIRM_TO_LOOSE)
    res = simulate(RunConfig(rover="sojourner", slope_deg=10, duration=40, soil_map=str(tmp_path / "map.toml"),
                             record_hz=20))
    s = res.summary
    assert s["status"] == "ok" and s["soils"] == ["jsme2005-regolith", "toyoura"]
    t = res.column("time_s")
    soil = np.array([res.wheel("soil", i) for i in range(1, 7)])
    entered = [t[np.argmax(row > 0)] for row in soil]
    assert np.all(soil[:, -1] == 1) and entered[0] < entered[1] < entered[2]  # front, middle, rear (left side)
    firm = np.all(soil == 0, axis=0) & (t > 1.0)
    loose = np.all(soil == 1, axis=0) & (t > entered[2] + 3.0)
    assert firm.sum() > 20 and loose.sum() > 20
    slip = np.mean([res.wheel("slip", i) for i in range(1, 7)], axis=0)
    assert slip[loose].mean() > slip[firm].mean() + 0.2
    y = res.column("y_m")
    down = lambda m: -np.polyfit(t[m], y[m], 1)[0]  # noqa: E731  down-slope speed [m/s]
    fwd = lambda m: np.polyfit(t[m], res.column("x_m")[m], 1)[0]  # noqa: E731
    assert down(loose) / fwd(loose) > down(firm) / fwd(firm) + 0.05  # a steeper drift on the sand


def test_polygons_and_a_raster_of_names_say_the_same(tmp_path):
    (tmp_path / "poly.toml").write_text(FIRM_TO_LOOSE.replace("0.45", "0.0"))
    (tmp_path / "soils.csv").write_text("jsme2005-regolith,toyoura\njsme2005-regolith,toyoura\n")
    (tmp_path / "raster.toml").write_text('[raster]\nfile = "soils.csv"\nsize = [12.0, 8.0]\n')
    poly = load_soil_map(tmp_path / "poly.toml", "toyoura")
    raster = load_soil_map(tmp_path / "raster.toml", "jsme2005-regolith")
    x = np.array([-5.0, -0.1, 0.1, 5.0, 7.0])
    y = np.array([0.0, 3.0, -3.0, 1.0, 0.0])
    names = lambda m: [m.names()[c] for c in m.soil_at(x, y)]  # noqa: E731
    assert names(poly) == names(raster)[:4] + ["jsme2005-regolith"]
    assert names(raster)[4] == "jsme2005-regolith"  # outside the raster: its default


@pytest.mark.parametrize("text, pattern", [
    (FIRM_TO_LOOSE.replace('soil = "toyoura"', 'soil = "mud"'), r"map\.toml: region 1 soil: unknown soil set 'mud'"),
    (FIRM_TO_LOOSE.replace('default = "jsme2005-regolith"', 'default = "gravel"'), r"map\.toml: default: unknown soil set 'gravel'"),
    (FIRM_TO_LOOSE.replace("[[0.45, -4.0], [6.0, -4.0], ", "["), r"map\.toml: region 1 polygon must be a list of at least 3 \[x, y\]"),
    ("colour = 1\n" + FIRM_TO_LOOSE, r"map\.toml: unknown key 'colour'"),
    (FIRM_TO_LOOSE + "colour = 1\n", r"map\.toml: region 1: unknown key 'colour'; known: soil, polygon"),
    ('default = "toyoura"\n', r"map\.toml: give either \[\[region\]\] tables \(polygons\) or a \[raster\]"),
    ("[raster\n", r"map\.toml: not a readable TOML file"),
])
def test_bad_soil_maps_are_one_line_errors(tmp_path, capsys, text, pattern):
    (tmp_path / "map.toml").write_text(text)
    assert main(["run", "--soil-map", str(tmp_path / "map.toml"), "--duration", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(pattern, err[0]), err


def test_a_raster_naming_an_unknown_soil_names_the_cell(tmp_path):
    (tmp_path / "soils.csv").write_text("toyoura,sand?\n")
    (tmp_path / "raster.toml").write_text('[raster]\nfile = "soils.csv"\nsize = [2.0, 1.0]\n')
    with pytest.raises(Exception, match=r"soils\.csv: cell soil 'sand\?': unknown soil set 'sand\?'"):
        load_soil_map(tmp_path / "raster.toml", "toyoura")
