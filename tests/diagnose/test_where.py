"""Where the residuals sit: per bin of slip, slip angle, load and wheel state, in σ and in
physical units, and the reading that names the worst bin before and after an extension."""

import numpy as np
import pytest

from moonraker_mj.diagnose import OneWheelProblem, diagnose, residual_reading
from moonraker_mj.measured import load_one_wheel
from moonraker_mj.synth import synth_one_wheel


@pytest.fixture(scope="module")
def problem(tmp_path_factory):
    path = synth_one_wheel(tmp_path_factory.mktemp("where") / "d", effect="none", seed=5)
    return OneWheelProblem(load_one_wheel(path))


def _bin(bins, label, lo, hi=None):
    hi = lo if hi is None else hi
    (row,) = [r for r in bins[label] if r["range"] == [lo, hi]]
    return row


def test_a_residual_placed_at_one_slip_angle_is_found_there_in_load_units(problem):
    d = problem.data
    pred = problem.predict(problem.soil)
    at30 = np.isclose(np.degrees(np.abs(d.beta)), 30.0)
    assert 0 < at30.sum() < len(d)
    moved = {**pred, "Fy_N": pred["Fy_N"] + np.where(at30, 0.3 * d.load, 0.0)}
    bins = problem.bins(moved)
    assert {"slip", "slip_angle_deg", "load_N", "wheel_state", "sliding_share"} <= set(bins)
    row = _bin(bins, "slip_angle_deg", 30.0)
    assert row["n"] == at30.sum() and row["Fy_N"]["unit"] == "load"
    assert row["Fy_N"]["rms"] == pytest.approx(0.3, abs=0.03)  # the placed 0.3 W over the 2 % noise
    assert row["Fy_N"]["mean"] == pytest.approx(0.3, abs=0.03)
    assert _bin(bins, "slip_angle_deg", 0.0)["Fy_N"]["rms"] < 0.05
    assert row["sinkage_m"]["unit"] == "m" and row["sinkage_m"]["rms"] < 2e-3
    lines = residual_reading(bins, problem.bins(pred))
    (fy,) = [line for line in lines if line.startswith("Fy_N")]
    assert fy.startswith("Fy_N: largest at slip angle 30°, RMS ")
    assert float(fy.split("RMS ")[1].split(" W")[0]) == pytest.approx(0.3, abs=0.03)
    assert "→" in fy and "after" in fy


def test_bogged_rows_are_counted_not_averaged(problem):
    pred = problem.predict(problem.soil)
    status = pred["status"].copy()
    status[0] = 2
    moved = {**pred, "status": status, "Fx_N": pred["Fx_N"] + np.where(np.arange(len(status)) == 0, 1e6, 0.0)}
    bins = problem.bins(moved)
    for rows in bins.values():
        for r in rows:
            if r["bogged"]:
                assert r["Fx_N"] is None or r["Fx_N"]["rms"] < 1.0  # the bogged row's 1e6 N left out
    assert sum(r["bogged"] for r in bins["wheel_state"]) == 1


def test_the_diagnosis_reports_where_before_and_after(tmp_path):
    path = synth_one_wheel(tmp_path / "d", effect="side_force_scale", magnitude=3.0, seed=7)
    res = diagnose(path, write_set=False, report_dir=tmp_path / "rep")
    assert res["cause"] == "side_force_scale"
    before, after = res["residuals_by_bin"], res["residuals_by_bin_after"]
    # a side wall three times too weak shows at the largest slip angle, in Fy, and the fit removes it
    top = max(r["range"][0] for r in before["slip_angle_deg"])
    for k in ("Fx_N", "Fy_N"):  # the bulldozing force acts against the travel: in Fx and Fy
        assert _bin(before, "slip_angle_deg", top)[k]["rms_sigma"] > 2.0
        assert _bin(after, "slip_angle_deg", top)[k]["rms_sigma"] < 1.5
    assert _bin(before, "slip_angle_deg", 0.0)["Fy_N"]["rms_sigma"] < 1.5  # no side wall at β = 0
    assert any(line.startswith(f"Fy_N: largest at slip angle {top:g}°") for line in res["where"])
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "## Where the model is wrong" in md and f"| slip angle {top:g}° |" in md


def test_every_row_sits_in_one_bin_of_each_binning(problem):
    import dataclasses

    pred = problem.predict(problem.soil)
    d = problem.data
    jitter = 1.0 + 0.01 * np.random.default_rng(1).random(len(d))  # loads measured per row
    for keep, scale in ((d.load > 0, 1.0), (d.load < 1.2 * np.median(d.load), 1.0), (d.load > 0, jitter)):
        sub = dataclasses.replace(d.subset(keep), load=(d.load * scale)[keep])
        p = OneWheelProblem(sub)
        bins = p.bins({k: v[keep] for k, v in pred.items()})
        for label, rows in bins.items():
            assert sum(r["n"] for r in rows) == keep.sum(), (label, [(r["range"], r["n"]) for r in rows])


def test_a_side_force_error_keeps_its_sign_on_both_sides(problem):
    """Fy changes sign with β: a side force too weak by 30 % on mirrored rows is one mean, not zero."""
    import dataclasses

    d = problem.data
    pred = problem.predict(problem.soil)
    flip = np.arange(len(d)) % 2 == 1
    sign = np.where(flip, -1.0, 1.0)
    mirrored = dataclasses.replace(d, beta=d.beta * sign, outputs={**d.outputs, "Fy_N": d.outputs["Fy_N"] * sign})
    p = OneWheelProblem(mirrored)
    weak = {**pred, "Fy_N": 0.7 * pred["Fy_N"] * sign}
    for r in p.bins(weak)["slip_angle_deg"]:
        if r["range"][0] >= 15.0:
            assert r["Fy_N"]["mean"] == pytest.approx(r["Fy_N"]["rms"], rel=0.35), r  # one sign: mean ≈ RMS


def test_the_traverse_reading_names_the_worst_run_and_skips_failed_ones():
    row = {"run": "r1.csv", "slope_deg": 20.0, "heading_deg": 10.0, "x_rms": 0.0097, "y_rms": 0.068, "yaw_rms": 3.01}
    failed = {"run": "r2.csv", "slope_deg": 10.0, "heading_deg": 0.0, "status": "failed",
              "x_rms": None, "y_rms": None, "yaw_rms": None}
    after = {"by_run_and_time": [{**row, "x_rms": 0.0029, "y_rms": 0.0031, "yaw_rms": 0.29}, failed]}
    lines = residual_reading({"by_run_and_time": [row, failed]}, after)
    assert lines == ["x: largest in r1.csv (slope 20°, heading 10°): RMS 9.7 mm → 2.9 mm after",
                     "y: largest in r1.csv (slope 20°, heading 10°): RMS 68 mm → 3.1 mm after",
                     "yaw: largest in r1.csv (slope 20°, heading 10°): RMS 3.01° → 0.29° after"]
