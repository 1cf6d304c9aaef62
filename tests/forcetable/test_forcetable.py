"""Force tables: build, symmetry, interpolation error, save/load/hash, out-of-range policy."""

import json
import math
import shutil
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.forcetable import ForceTable, TableGrid, get_table, graded_axis, rover_load_range
from moonraker_mj.parameters import load_rover
from moonraker_mj.terramechanics import WheelSoilModel

from ..conftest import W_NOMINAL


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = tmp_path_factory.mktemp("tables")
    t0 = time.perf_counter()
    table, path, fresh = get_table("toyoura", "pfm2", "b0", directory=d, progress=False)
    return table, path, fresh, time.perf_counter() - t0


def test_default_table_builds_fast_and_covers_the_rover(built):
    table, path, fresh, wall = built
    assert fresh and path.exists() and path.with_suffix(".json").exists()
    assert table.meta["build_s"] < 10.0  # issue target: under 10 s on 2 cores
    g = table.grid
    assert g.slip_ratio[0] == -1 and g.slip_ratio[-1] == 1 and 0.0 in g.slip_ratio
    assert g.slip_angle_rad[0] == 0 and g.slip_angle_rad[-1] == pytest.approx(math.pi / 2)
    nominal, w_max = rover_load_range(load_rover("moonraker"), 9.80665)
    assert nominal == pytest.approx(W_NOMINAL)
    assert g.load_N[0] == 0 and g.load_N[-1] == pytest.approx(w_max) and w_max > 1.5 * nominal
    # graded: denser near s = 0 and β = 0
    ds = np.diff(g.slip_ratio)
    assert ds[len(ds) // 2] < 0.3 * ds[0]
    db = np.diff(g.slip_angle_rad)
    assert db[0] < 0.3 * db[-1]


def test_interpolation_error_under_one_percent_of_load(built):
    table = built[0]
    err = table.meta["interpolation_error"]["error"]
    assert set(err) == {"Fx", "Fy", "Mx", "My", "Mz", "sinkage_m"}
    for name, e in err.items():
        assert e["max"] < 0.01, (name, e)


def test_table_reproduces_model_at_nodes_and_symmetry(built):
    table = built[0]
    model = WheelSoilModel("toyoura", "pfm2", "b0")
    g = table.grid
    i, j, k = 30, 7, 9
    s, b, W = g.slip_ratio[i], g.slip_angle_rad[j], g.load_N[k]
    ref = model.at_load(s, b, W)
    got = table.lookup(s, b, W)
    for name in ("Fx", "Fy", "Mx", "My", "Mz", "sinkage_m"):
        assert got[name] == pytest.approx(float(getattr(ref, name)), rel=1e-12, abs=1e-14)
    neg = table.lookup(s, -b, W)
    assert neg["Fy"] == -got["Fy"] and neg["Mz"] == -got["Mz"] and neg["Mx"] == -got["Mx"]
    assert neg["Fx"] == got["Fx"] and neg["My"] == got["My"]
    zero = table.lookup(0.3, 0.1, 0.0)
    assert all(v == 0.0 for v in zero.values())  # a lifted wheel carries nothing


def test_lookup_is_vectorised(built):
    table = built[0]
    s = np.linspace(-0.5, 0.5, 4)[:, None]
    out = table.lookup(s, np.radians([-10.0, 0.0, 10.0]), 15.0)
    assert out["Fx"].shape == (4, 3)


def test_out_of_range_raises_unless_clipping_then_counted(built):
    table = built[0]
    with pytest.raises(MoonrakerError, match=r"load W \[N\] = 500 outside the table range"):
        table.lookup(0.2, 0.0, 500.0)
    with pytest.raises(MoonrakerError, match=r"slip ratio s = 1.5 outside"):
        table.lookup(1.5, 0.0, 10.0)
    with pytest.raises(MoonrakerError, match="finite"):
        table.lookup(np.nan, 0.0, 10.0)
    before = table.clip_count
    out = table.lookup(np.array([0.2, 0.2, 0.1]), 0.0, np.array([500.0, 10.0, 600.0]), clip=True)
    assert table.clip_count == before + 2
    edge = table.lookup(0.2, 0.0, table.grid.load_N[-1])
    assert out["Fx"][0] == pytest.approx(edge["Fx"])


def test_cache_round_trip_and_id(built, tmp_path):
    table, path, _, _ = built
    again, path2, fresh = get_table("toyoura", "pfm2", "b0", directory=path.parent, progress=False)
    assert not fresh and path2 == path and again.table_id == table.table_id
    assert np.array_equal(again.values, table.values)
    side = json.loads(path.with_suffix(".json").read_text())
    for key in ("table_id", "spec", "provenance", "units", "code_version", "data_sha256", "interpolation_error"):
        assert key in side
    assert side["spec"]["soil"]["content_hash"] and side["spec"]["options"]["pressure"] == "reece"
    assert path.stem == table.table_id
    other, _, _ = get_table("toyoura", "pfm2", "b0,shear=isotropic", directory=tmp_path, progress=False)
    assert other.table_id != table.table_id


def _copy(path, tmp_path):
    for suf in (".npz", ".json"):
        shutil.copy(path.with_suffix(suf), tmp_path / (path.stem + suf))
    return tmp_path / path.name


def test_truncated_file_is_refused(built, tmp_path):
    p = _copy(built[1], tmp_path)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(MoonrakerError, match="truncated or corrupt"):
        ForceTable.load(p)


def test_modified_values_are_refused(built, tmp_path):
    p = _copy(built[1], tmp_path)
    with np.load(p) as z:
        arrays = dict(z)
    arrays["values"] = arrays["values"].copy()
    arrays["values"][3, 3, 3, 0] += 1e-9
    np.savez(p, **arrays)
    with pytest.raises(MoonrakerError, match="data hash does not match"):
        ForceTable.load(p)


def test_mismatched_sidecar_is_refused(built, tmp_path):
    p = _copy(built[1], tmp_path)
    side = p.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["spec"]["options"]["shear"] = "isotropic"
    side.write_text(json.dumps(meta))
    with pytest.raises(MoonrakerError, match="does not match its content"):
        ForceTable.load(p)
    side.write_text("{not json")
    with pytest.raises(MoonrakerError, match="not valid JSON"):
        ForceTable.load(p)
    del meta["spec"]
    side.write_text(json.dumps(meta))
    with pytest.raises(MoonrakerError, match='no "spec" object'):
        ForceTable.load(p)
    real_read = Path.read_text

    def unreadable(self, *a, **k):  # what a user without read permission gets (the tests may run as root)
        if self == side:
            raise PermissionError(13, "Permission denied")
        return real_read(self, *a, **k)

    with mock.patch.object(Path, "read_text", unreadable), pytest.raises(MoonrakerError, match="cannot be read"):
        ForceTable.load(p)
    side.unlink()
    with pytest.raises(MoonrakerError, match="need both"):
        ForceTable.load(p)


def test_grid_validation_and_grading():
    with pytest.raises(MoonrakerError):
        TableGrid(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    with pytest.raises(MoonrakerError):
        TableGrid(np.array([-2.0, 1.0]), np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    ax = graded_axis(-1.0, 1.0, 21, 2.0)
    assert ax[0] == -1 and ax[-1] == 1 and 0.0 in ax and np.all(np.diff(ax) > 0)


def test_soil_that_cannot_carry_the_load_range(tmp_path):
    from moonraker_mj.forcetable import build_force_table

    m = WheelSoilModel("toyoura", "pfm2-smooth", "b0")
    grid = TableGrid(np.array([-1.0, 0.0, 1.0]), np.array([0.0, 0.5]), np.array([0.0, 5000.0]))
    with pytest.raises(MoonrakerError, match="beyond what soil 'toyoura' can carry"):
        build_force_table(m, grid, progress=False)


def test_lookup_output_is_lookup_points_output_to_the_bit(built):
    """One output looked up alone (the implicit slip damping's offset points) is the same number as
    that output of the full lookup: inside the table, clamped outside it, at ±β and on its nodes."""
    from moonraker_mj.forcetable.table import lookup_output, lookup_point

    table = built[0]
    arrays = table.arrays
    g = table.grid
    rng = np.random.default_rng(3)
    s = np.concatenate([rng.uniform(-1.2, 1.2, 300), g.slip_ratio[::7][:7]])
    beta = np.concatenate([rng.uniform(-1.7, 1.7, 300), -g.slip_angle_rad[::5][:7]])
    W = np.concatenate([rng.uniform(-5.0, 1.2 * g.load_N[-1], 300), g.load_N[::2][:7]])
    out = np.zeros(6)
    for x, b, w in zip(s, beta, W):
        lookup_point(*arrays, x, b, w, out)
        alone = [lookup_output(*arrays, x, b, w, c) for c in range(6)]
        assert np.array_equal(alone, out), (x, b, w)


def test_the_shipped_table_holds_what_this_code_builds(built):
    """The package's copy of the default table (found by the same id) holds the values a build
    with the current code gives, to rounding (the id hashes what determines the values, not the
    values themselves; another machine's libm may differ in the last bits)."""
    from moonraker_mj.forcetable.packaged import packaged_table_path

    table = built[0]
    path = packaged_table_path(table.table_id)
    assert path is not None, "no shipped table of this id: python scripts/package_tables.py"
    shipped = ForceTable.load(path)
    assert np.allclose(shipped.values, table.values, rtol=1e-12, atol=1e-12 * np.abs(table.values).max())
    assert shipped.meta["spec"] == table.meta["spec"]
