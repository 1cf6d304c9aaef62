"""Checks added from review: determinism across processes, the interpolation error where
traverses actually go, the over-spinning quadrant, manoeuvres in both modes, bad files."""

import json
import subprocess
import sys

import numpy as np
import pytest

from moonraker_mj.cli import main
from moonraker_mj.forcetable import get_table
from moonraker_mj.sim import RunConfig, simulate
from moonraker_mj.sim.coupling import table_wrench
from moonraker_mj.terramechanics import WheelSoilModel
from moonraker_mj.terramechanics import kernel as K


def _cli(tmp_path, name):
    out = tmp_path / f"{name}.csv"
    subprocess.run([sys.executable, "-m", "moonraker_mj", "run", "--slope", "15", "--duration", "5", "--quiet",
                    "--out", str(out), "--rrd", str(tmp_path / f"{name}.rrd")], check=True, capture_output=True)
    return out


def _content(path):
    from rerun.chunk import RrdReader

    out = {}
    for c in RrdReader(str(path)).store().stream():
        rb = c.to_record_batch()
        rb = rb.select([f.name for f in rb.schema if f.name != "rerun.controls.RowId"])
        out[(str(c.entity_path), c.is_static, tuple(rb.schema.names))] = rb
    return out


def test_outputs_identical_across_processes(tmp_path):
    """Bit-identical CSV; recordings identical in content (Rerun's row ids are time-based)."""
    a, b = _cli(tmp_path, "a"), _cli(tmp_path, "b")
    assert a.read_bytes() == b.read_bytes()
    ca, cb = _content(tmp_path / "a.rrd"), _content(tmp_path / "b.rrd")
    assert ca.keys() == cb.keys() and all(ca[k].equals(cb[k]) for k in ca)


def test_interpolation_error_on_the_states_traverses_visit():
    """The issue's requirement, on the real states: every (s, β, W) that the wheels of 0–30°
    traverses (headings 0–30°) go through, table against direct evaluation, < 1 % of the load.
    (About 1 CPU s with the kernels compiled: no longer marked slow.)"""
    table, _, _ = get_table("toyoura", "pfm2", "b0", progress=False)
    model = WheelSoilModel("toyoura", "pfm2", "b0")
    s, b, w = [], [], []
    for slope in (5, 15, 30):
        for heading in (0, 30):
            r = simulate(RunConfig(slope_deg=slope, heading_deg=heading, duration=20, record_hz=10), table=table)
            for i in range(1, 5):
                s.append(r.wheel("slip", i))
                b.append(r.wheel("slip_angle_rad", i))
                w.append(r.wheel("load_N", i))
    s, b, w = (np.concatenate(x) for x in (s, b, w))
    keep = w > 0
    s, b, w = s[keep], b[keep], w[keep]
    ref = model.at_load(s, b, w)
    got = table.lookup(s, b, w)
    for name, scale in (("Fx", w), ("Fy", w), ("My", w * 0.09), ("Mz", w * 0.09), ("Mx", w * 0.09)):
        err = np.max(np.abs(got[name] - getattr(ref, name)) / scale)
        assert err < 0.01, (name, err)


def test_over_spinning_quadrant_continuous_and_same_in_both_modes():
    """Rim turning forward while the centre moves back: no jump as ω crosses 0 (a wheel
    reversing under a moving rover), and table and direct evaluation agree."""
    model = WheelSoilModel("toyoura", "pfm2", "b0")
    table, _, _ = get_table("toyoura", "pfm2", "b0", progress=False)
    out, t1, t2 = np.zeros(6), np.zeros(K.NOUT), np.zeros(K.NOUT)
    fx = []
    for om in (-1e-6, 1e-6, 0.1, 0.3, 1.0):
        r, s, _ = model.at_velocity(-0.03, 0.002, om, W=17.0)
        P = model.params
        table_wrench(P.r_e, P.k_speed, P.v_ref, *table.arrays, -0.03, 0.002, om, 17.0, 2e-3, out, t1, t2)
        assert out[0] == pytest.approx(float(r.Fx), rel=2e-3)
        assert out[1] == pytest.approx(float(r.Fy), rel=2e-3, abs=1e-3)
        fx.append(float(r.Fx))
    assert fx[0] == pytest.approx(fx[1], rel=1e-4)
    assert np.all(np.diff(fx[1:]) > 0)


def test_spot_turn_reverses_wheels_in_both_modes():
    """A spot turn drives the left wheels backward (the reverse mirror in table mode)."""
    kw = dict(slope_deg=10, turn="spot", turn_to_deg=20, duration=12, stop_distance=0.2)
    t, d = simulate(RunConfig(**kw)), simulate(RunConfig(**kw, direct=True))
    assert np.min(t.wheel("omega_rad_s", 1)) < -0.2 and np.max(t.wheel("omega_rad_s", 4)) > 0.2
    assert t.summary["status"] == d.summary["status"] == "ok"
    assert t.summary["final_heading_deg"] == pytest.approx(d.summary["final_heading_deg"], abs=0.02)
    assert t.summary["side_slip_m"] == pytest.approx(d.summary["side_slip_m"], abs=5e-4)


def test_torque_input_dt_dependence_is_the_controller_sampling():
    """Torque input is a digital PD(+I) on the speed at the simulation rate: its transients
    change with dt (first order), so dt = 1 ms and 0.25 ms differ slightly; velocity input does not."""
    a = simulate(RunConfig(slope_deg=10, speed=0.03, duration=17, input="torque")).summary
    b = simulate(RunConfig(slope_deg=10, speed=0.03, duration=17, input="torque", dt=2.5e-4)).summary
    assert abs(a["drift_angle_deg"] - b["drift_angle_deg"]) < 0.1


def test_non_finite_table_stops_the_run_without_nan(tmp_path):
    table, _, _ = get_table("toyoura", "pfm2", "b0", progress=False)
    bad = type(table)(table.grid, np.full_like(table.values, np.nan), dict(table.meta))
    res = simulate(RunConfig(slope_deg=10, duration=2), table=bad)
    assert res.summary["status"] == "unstable"
    assert np.all(np.isfinite(res.data))


@pytest.mark.parametrize("argv, pattern", [
    (["run", "--duration", "1", "--out", "{d}"], "is a folder"),
    (["run", "--duration", "1", "--rrd", "{r}"], "is a folder"),
    (["run", "--duration", "1", "--out", "/proc/x.csv"], "cannot write in the folder /proc"),
    (["run", "--duration", "1", "--rrd", "/proc/x.rrd"], "cannot write in the folder /proc"),
    (["run", "--duration", "1", "--table-dir", "{f}"], "cannot create the folder|not a folder"),
    (["table", "--dir", "{f}"], "cannot create the folder|not a folder"),
    (["run", "--duration", "0.0004"], "shorter than one sample"),
])
def test_file_system_mistakes_are_one_line_errors(capsys, tmp_path, argv, pattern):
    import re

    d = tmp_path / "adir.csv"
    d.mkdir()
    r = tmp_path / "adir.rrd"
    r.mkdir()
    f = tmp_path / "afile"
    f.write_text("x")
    rc = main([a.format(d=d, f=f, r=r) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and re.search(pattern, err[0]), err


def test_sidecar_that_is_not_an_object_is_refused(tmp_path):
    from moonraker_mj import MoonrakerError
    from moonraker_mj.forcetable import ForceTable

    table, path, _ = get_table("toyoura", "pfm2", "b0", directory=tmp_path, progress=False)
    path.with_suffix(".json").write_text(json.dumps([1, 2]))
    with pytest.raises(MoonrakerError, match="not a JSON object"):
        ForceTable.load(path)
