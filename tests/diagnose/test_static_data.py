"""Static tests (the wheel pushed straight down) as data of a one-wheel diagnosis: the file
format, its refusals, and the residual block (in every fold's training data, never held out)."""

import dataclasses
import json
import re

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.diagnose import (CATALOGUE, FAR_OFF, STATIC_LOAD_SHARES, OneWheelProblem, apply_causes,
                                   cross_validate, diagnose, fit_causes)
from moonraker_mj.measured import load_dataset, load_one_wheel, load_static_tests, read_cmu_single_wheel
from moonraker_mj.parameters import load_soil, load_wheel
from moonraker_mj.synth import synth_one_wheel, truth_of
from moonraker_mj.terramechanics import WheelSoilModel

from ..conftest import shared_data_or_skip

WHEEL = load_wheel("pfm2-smooth")


MEDIAN_LOAD = 16.985  # the synthetic plan's middle load (synth.PLAN_LOAD_N), the rows' median
COMPARED = np.array(STATIC_LOAD_SHARES) * MEDIAN_LOAD
LOADS = np.union1d(np.linspace(0.5, 30.0, 40), COMPARED[COMPARED <= 30.0])  # the loads compared among the rows


def _static_csv(path, model, loads=LOADS, tests=2, shift=0.0):
    """Loading curves of ``tests`` tests, each the static sinkage of ``model`` (+ ``shift`` m;
    the n-th test n − 1 × 0.1 mm deeper)."""
    z = model.static_sinkages(loads)[0] + shift
    rows = ["test,time_s,load_N,sinkage_m"]
    for t in range(1, tests + 1):
        rows += [f"{t},{0.1 * i:.1f},{W:.6g},{h + 1e-4 * (t - 1):.8g}" for i, (W, h) in enumerate(zip(loads, z))]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_static_file_reads_and_refuses_bad_rows(tmp_path):
    m = WheelSoilModel("toyoura", WHEEL)
    f = _static_csv(tmp_path / "s.csv", m)
    tests = load_static_tests(f, WHEEL)
    assert len(tests) == 2 and tests[0].plate_radius is None and tests[0].sinkage.size == LOADS.size
    bad = {
        "test,load_N,sinkage\n1,1,0.001\n": "unknown column 'sinkage'; did you mean 'sinkage_m'",
        "test,load_N\n1,1\n1,2\n": "missing column 'sinkage_m'",
        "test,load_N,sinkage_m\n1,1,0.001\n1,nan,0.002\n1,3,0.003\n": "row 3, column 'load_N'.*not finite",
        "test,load_N,sinkage_m\n1,1,0.001\n1,2,2\n1,3,3\n": "row 3, column 'sinkage_m': 2: sinkage outside .*millimetres",
        "test,load_N,sinkage_m\n1,1,0.001\n1,2,0.002\n": "test 1: 2 rows; a loading curve needs at least 3",
        "test,time_s,load_N,sinkage_m\n1,0,1,0.001\n1,1,2,0.002\n1,1,3,0.003\n": "row 4, column 'time_s'.*does not follow",
        "test,load_N,sinkage_m\n1,1,0.001\n1,2e6,0.002\n1,3e6,0.003\n": "row 3, column 'load_N': 2e\\+06: load over .*wrong unit",
        "test,load_N,sinkage_m\n1,-1,0.001\n1,-2,0.002\n1,0,0.003\n": "the load never rises above 0 N",
    }
    for text, pattern in bad.items():
        (tmp_path / "b.csv").write_text(text)
        with pytest.raises(MoonrakerError, match=pattern):
            load_static_tests(tmp_path / "b.csv", WHEEL)
    with pytest.raises(MoonrakerError, match="not found"):
        load_static_tests(tmp_path / "none.csv", WHEEL)


def test_a_dataset_names_its_static_file_in_its_toml(tmp_path):
    p = synth_one_wheel(tmp_path / "d", seed=1)
    _static_csv(tmp_path / "d_static.csv", WheelSoilModel("toyoura", WHEEL))
    toml = p.with_suffix(".toml")
    base = toml.read_text()
    toml.write_text(base + '\n[static]\nfile = "d_static.csv"\n')
    assert len(load_one_wheel(p).static) == 2
    for table, pattern in (('file = "/abs/s.csv"', "relative to this file's folder"),
                           ('file = "../s.csv"', "without '..'"),
                           ('file = "missing.csv"', "missing.csv: not found"),
                           ('files = "d_static.csv"', "unknown key 'files'; did you mean 'file'"),
                           ('file = 3', r"\[static\] file must be a string")):
        toml.write_text(base + f"\n[static]\n{table}\n")
        with pytest.raises(MoonrakerError, match=pattern):
            load_one_wheel(p)


def test_static_residuals_are_training_data_of_every_fold_and_never_held_out(tmp_path):
    """The model's own static curve gives zero static residuals and one 2 mm deeper 2 mm over the
    floored SD, at every test and load reached; the fit sees them, a held-out group does not, and
    the held-out predictions carry no static sinkage."""
    p = synth_one_wheel(tmp_path / "d", seed=1)
    d = load_one_wheel(p)
    m = WheelSoilModel("toyoura", d.wheel)
    P0 = OneWheelProblem(d)
    n0 = P0.residuals(P0.predict(P0.soil)).size
    reached = COMPARED[COMPARED <= 30.0].tolist()
    for shift in (0.0, 2e-3):
        f = _static_csv(tmp_path / f"s{shift}.csv", m, shift=shift)  # the second test 0.1 mm deeper
        P = OneWheelProblem(dataclasses.replace(d, static=load_static_tests(f, d.wheel)))
        assert np.allclose(P.static["loads_N"], reached, rtol=1e-12)
        assert np.all(P.static["sigma_m"] == 5e-4)  # 0.07 mm between the tests: the floor
        pred = P.predict(P.soil)
        r = P.residuals(pred)
        L = len(reached)
        expect = -np.concatenate([np.full(L, shift), np.full(L, shift + 1e-4)]) / 5e-4  # model − measured
        assert r.size == n0 + 2 * L and np.allclose(r[:n0], P0.residuals(P0.predict(P0.soil)))
        assert np.allclose(r[n0:], expect, atol=1e-4)  # loads written to 6 digits: 0.05 µm
        assert P.errors(pred)["static_sinkage_rmse_m"] == pytest.approx(np.sqrt(np.mean((expect * 5e-4) ** 2)),
                                                                        abs=1e-8)
        mask = P.groups[1] == P.groups[1][0]
        assert np.array_equal(P.held_out_residuals(pred, mask), P0.residuals(P0.predict(P0.soil), mask))
        # a fold's fit (a row mask) sees the static block whole
        assert np.allclose(P.residuals(pred, mask)[-2 * L:], expect, atol=1e-4)
        assert P.residuals(pred, mask).size == P0.residuals(P0.predict(P0.soil), mask).size + 2 * L
    causes = [CATALOGUE["sinkage_exponent"]]
    fit = fit_causes(P, causes, max_nfev=10)
    _, chi2, held = cross_validate(P, causes, fit, predictions=True)
    assert "static_sinkage_m" not in held and np.isfinite(chi2)


def test_cli_takes_static_tests_and_reports_them(tmp_path, capsys):
    """A softer soil hidden in the driving rows, its static curve given with --static-tests: the
    diagnosis reports the static sinkage before and after, the fitted soil matching it."""
    p = synth_one_wheel(tmp_path / "d", effect="pressure_sinkage_modulus", magnitude=0.5, seed=3)
    truth, _ = truth_of("toyoura", "pressure_sinkage_modulus", 0.5, kind="one_wheel")
    f = _static_csv(tmp_path / "s.csv", WheelSoilModel(truth, WHEEL))
    assert main(["diagnose", str(p), "--static-tests", str(f), "--json", "--quiet", "--no-write",
                 "--report", str(tmp_path / "r")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "## The static tests" in (tmp_path / "r" / "report.md").read_text()
    st = out["static_tests"]
    assert out["cause"] == "pressure_sinkage_modulus"
    assert st["tests"] == ["s/1", "s/2"] and st["residuals"] == 2 * len(st["loads_N"])
    assert st["sinkage_rmse_after_m"] < 0.2 * st["sinkage_rmse_before_m"]
    assert main(["diagnose", str(p), "--static-tests", str(tmp_path / "none.csv")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["diagnose", str(p), "--static-tests", str(f), "--quiet", "--no-write"]) == 0
    assert re.search(r"static tests \(2, 12 sinkages at 4.25-25.5 N\): RMSE [\d.]+ -> [\d.]+ mm",
                     capsys.readouterr().out)


def test_cmu_static_tests_keep_the_le75_pressure_law_physical():
    """On the CMU data up to 75° the ten causes fitted from the driving rows alone sink the wheel
    pushed down 1 mm at 25 N (n = 0.82; measured 12 mm); with the three smooth-wheel tests as
    data the fit keeps n near the authors' 1.46 and the static sinkage within 3 mm."""
    path = shared_data_or_skip("cmu-3d-terramechanics")
    d = read_cmu_single_wheel(path, static=True)
    assert [t.indenter for t in d.static] == ["wheel_smooth"] * 3
    d = d.subset(np.degrees(d.beta) <= 75.5)
    P = OneWheelProblem(d)
    names = ("sinkage_exponent", "sliding_sinkage", "max_stress_angle", "slip_angle_sinkage", "slip_sinkage",
             "skid_sinkage", "friction_angle", "skid_bulldozing", "side_wall_relief", "rig_load")
    start = {"n": 0.8185, "n_beta_s": 0.0346, "a0": 0.9883, "a1": 0.0003, "n_beta": 0.1296, "n1": 0.106,
             "n_w": 0.0634, "phi": 0.3808, "front_wall_scale": 1.1209, "side_wall_relief": 0.1655,
             "rig_load_N": 25.56, "rig_stiffness": 119.5}
    causes = [CATALOGUE[n] for n in names]
    f = fit_causes(P, causes, start=start, max_nfev=80)
    e = P.errors(P.predict(*apply_causes(P.soil, causes, f.values)))
    assert f.values["n"] > 1.2 and e["static_sinkage_rmse_m"] < 3e-3
    assert e["Fx_rmse_over_load"] < 0.07 and e["Fy_rmse_over_load"] < 0.08


def test_the_separating_measurement_can_be_a_static_test(tmp_path, monkeypatch):
    """Two explanations whose rolling wheels agree but whose wheels pushed straight down do not
    (here one model's static curve shifted by 3 mm): the measurement that separates them is a
    static test, at the load where they differ most, in units of the static SD floor."""
    from moonraker_mj.diagnose import Fit, separating_measurement

    d = load_one_wheel(synth_one_wheel(tmp_path / "d", seed=1))
    problem = OneWheelProblem(d)
    fits = [Fit(causes=(CATALOGUE["cohesion"],), values={"c": c}, stderr={"c": 1.0}, chi2=0.0, n=1, k=1, bic=0.0,
                aic=0.0, at_bound=[]) for c in (100.0, 100.0 + 1e-9)]
    real = problem.model
    calls = []

    def model(soil, run=None):
        m = real(soil, run)
        calls.append(m)
        if len(calls) == 2:  # the second explanation's wheel sinks 3 mm deeper at rest, 1 mm more per 10 N
            base = m.static_sinkages
            m.static_sinkages = lambda W, nodes=400: (base(W, nodes)[0] + 3e-3 + 1e-4 * np.asarray(W), None)
        return m

    monkeypatch.setattr(problem, "model", model)
    sep = separating_measurement(problem, *fits)
    assert sep["measure"] == "static_sinkage_m (the wheel pushed straight down; not in this dataset)"
    assert sep["load_N"] == pytest.approx(3.0 * np.median(d.load))  # the largest load tried
    assert sep["difference_sigma"] == pytest.approx((3e-3 + 1e-4 * sep["load_N"]) / 5e-4, rel=1e-6)


def test_a_load_the_soil_does_not_carry_is_never_cheaper_than_one_it_barely_carries(tmp_path):
    """A load the soil does not carry (NaN static sinkage) is at least FAR_OFF and at least as far
    off as the deepest static sinkage solved, 0.999 r, so that a fit is never drawn to a soil that
    carries nothing; the RMSE leaves it out and the JSON lists it."""
    p = synth_one_wheel(tmp_path / "d", seed=1)
    f = _static_csv(tmp_path / "s.csv", WheelSoilModel("toyoura", WHEEL))
    d = load_one_wheel(p)
    P = OneWheelProblem(dataclasses.replace(d, static=load_static_tests(f, d.wheel)))
    pred = P.predict(P.soil)
    limit = pred["static_sinkage_limit_m"]
    assert limit == pytest.approx(0.999 * d.wheel.values.r)
    L = P.static["loads_N"].size
    z, sig = P.static["sinkage_m"], P.static["sigma_m"]
    barely = dict(pred, static_sinkage_m=np.full(L, limit - 1e-6))  # every load carried at the rim
    lost = dict(pred, static_sinkage_m=np.where(np.arange(L) >= L - 2, np.nan, limit - 1e-6))
    r_barely, r_lost = (P.residuals(q)[-z.size:] for q in (barely, lost))
    gone = np.tile(np.arange(L) >= L - 2, 2)
    assert np.allclose(r_lost[gone], np.maximum(FAR_OFF, (limit - z.ravel()[gone]) / np.tile(sig, 2)[gone]))
    assert np.all(r_lost >= r_barely - 1e-9) and float(r_lost @ r_lost) >= float(r_barely @ r_barely)
    e = P.errors(lost)["static_sinkage_rmse_m"]
    assert e == pytest.approx(np.sqrt(np.mean((limit - 1e-6 - z[:, :L - 2]) ** 2)))


def test_exclude_is_checked_and_cannot_leave_nothing(tmp_path):
    from moonraker_mj.diagnose import CATALOGUE as C

    p = synth_one_wheel(tmp_path / "d", seed=1)
    with pytest.raises(MoonrakerError, match="no cause left to search"):
        diagnose(p, write_set=False, exclude=list(C))
    with pytest.raises(MoonrakerError, match="'bogus' is not a cause of the catalogue"):
        diagnose(p, write_set=False, exclude=["bogus"])
    assert diagnose(p, write_set=False, exclude=None)["search"]["excluded"] == []


def test_cmu_rolling_rows_alone_choose_the_static_exponent_with_a_mid_contact_stress_peak():
    """Why rest and rolling disagreed on the CMU data (docs/findings/cmu.md, rest and rolling): with
    the max-stress angle free the driving rows alone run it to the front edge (a0 ≈ 1) and the
    exponent to 0.7, a set that sinks the wheel pushed down 10 mm too little; with the peak held
    mid-contact (a0 = 0.56) the same rows alone choose the static tests' exponent and the static
    RMSE falls under the 5 mm target, though no static test is among their data."""
    from moonraker_mj.variants import soil_variant

    d = read_cmu_single_wheel(shared_data_or_skip("cmu-3d-terramechanics"), static=True)
    judge = OneWheelProblem(d)  # for the static tests' RMSE of a set fitted without them
    rolling = OneWheelProblem(dataclasses.replace(d, static=()))
    law = {"passive_mobilisation": 0.04}
    names = ("sinkage_exponent", "slip_sinkage", "slip_angle_sinkage", "skid_sinkage", "skid_bulldozing",
             "rig_load", "side_face_shear", "shear_softening")
    start = {"n": 1.396, "n1": 0.2906, "n_beta": 0.5192, "n_w": 0.3115, "front_wall_scale": 1.395,
             "rig_load_N": 24.57, "rig_stiffness": 94.6, "side_face_shear": 0.3262, "shear_residual_ratio": 0.6537,
             "shear_softening_length": 0.01437}
    out = {}
    for label, soil_change, extra, st in (
            ("mid-contact", {**law, "a0": 0.56, "a1": 0.0}, (), start),
            ("free", law, ("max_stress_angle",), {**start, "n": 0.6849, "n1": 0.0979, "n_beta": 0.1108, "n_w": 0.0724,
                                                  "a0": 0.99738, "a1": 0.00027716, "front_wall_scale": 1.1784,
                                                  "rig_load_N": 26.46, "rig_stiffness": 147.0,
                                                  "side_face_shear": 0.387, "shear_residual_ratio": 0.637,
                                                  "shear_softening_length": 0.0363})):
        rolling.soil = judge.soil = soil_variant(load_soil(d.soil), soil_change)
        causes = [CATALOGUE[n] for n in (*names, *extra)]
        f = fit_causes(rolling, causes, start=st, max_nfev=60)
        e = judge.errors(judge.predict(*apply_causes(judge.soil, causes, f.values)))
        out[label] = (f.values["n"], e["static_sinkage_rmse_m"], f.values.get("a0"))
    (n_mid, static_mid, _), (n_free, static_free, a0_free) = out["mid-contact"], out["free"]
    assert n_mid > 1.25 and static_mid < 5e-3, out
    assert a0_free > 0.99 and n_free < 0.8 and static_free > 9e-3, out



def test_a_datasets_own_static_tests_are_fitted_by_default_and_named_in_the_fit_record(tmp_path, capsys):
    """The static tests a dataset names (a manifest's [static]; the CMU folder's static file) are
    data of ``moonraker diagnose`` without a flag: the fitted set's [fit] record names them (its
    data, a refit takes them too) and its command reproduces the fit; --no-static-tests leaves
    them out and says so in the opening line and the command. The library's CMU reader keeps
    them out unless asked (``static=True``, or ``None``: where the file is beside; what
    load_dataset asks). A hidden
    cohesion (which the static curve does not see), one cause: seconds a diagnosis."""
    p = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=800.0, seed=3)
    _static_csv(tmp_path / "d_static.csv", WheelSoilModel("toyoura", WHEEL))
    toml = p.with_suffix(".toml")
    toml.write_text(toml.read_text() + '\n[static]\nfile = "d_static.csv"\n')
    runs = {}
    for label, extra in (("own", []), ("without", ["--no-static-tests"])):
        sets = tmp_path / f"sets-{label}"
        assert main(["diagnose", str(p), "--max-causes", "1", "--json", "--sets-dir", str(sets), *extra]) == 0
        said = capsys.readouterr()
        out = json.loads(said.out)
        runs[label] = (out, load_soil(out["extended_set"]["soil_path"]).meta.fit if out.get("extended_set") else None)
        opening = said.err.split("\n")[1]  # the opening line's second line says which data are fitted
        assert opening == ("  with 2 static tests (the wheel pushed straight down) as data, in every fold's training "
                           "data; --no-static-tests leaves them out" if label == "own" else
                           "  on the rows alone: the data's own static tests left out (--no-static-tests)"), said.err
    (own, fit_own), (without, fit_without) = runs["own"], runs["without"]
    assert own["static_tests"]["tests"] == ["d_static/1", "d_static/2"] and "static_tests" not in without
    assert fit_own is not None and fit_without is not None
    assert "and 2 static tests" in fit_own["data"] and "d_static/1" in fit_own["static_tests"]
    assert "--static-tests" not in fit_own["command"] and "--no-static-tests" not in fit_own["command"]
    assert "static tests" not in fit_without["data"] and "static_tests" not in fit_without
    assert fit_without["command"].endswith("--no-static-tests")
    assert main(["diagnose", str(p), "--no-static-tests", "--static-tests", "x.csv"]) == 2  # one or the other
    capsys.readouterr()
    cmu = shared_data_or_skip("cmu-3d-terramechanics")
    assert read_cmu_single_wheel(cmu).static == ()
    for where in (cmu, cmu / "single_wheel_slip_angle_condition_means_smooth.csv"):
        assert [t.indenter for t in load_dataset(where).static] == ["wheel_smooth"] * 3


def test_a_static_file_beside_the_dataset_that_its_toml_does_not_name_is_said(tmp_path):
    """``NAME_static.csv`` beside ``NAME.toml`` without a ``[static]`` table: not fitted (the TOML
    says what the data are), but a notice names the file and the table that would fit it; named,
    it is read without a notice; another CSV beside the data says nothing."""
    import warnings

    from moonraker_mj.errors import MoonrakerNotice

    p = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=800.0, seed=3)
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MoonrakerNotice)
        assert load_one_wheel(p).static == ()  # nothing beside: silent
    _static_csv(tmp_path / "d_static.csv", WheelSoilModel("toyoura", WHEEL))
    with pytest.warns(MoonrakerNotice, match=r"d\.toml: d_static\.csv beside it is not named in a \[static\] table, "
                                             r"so its static tests are not fitted; add \[static\] file = \"d_static\.csv\""):
        assert load_one_wheel(p).static == ()
    toml = p.with_suffix(".toml")
    toml.write_text(toml.read_text() + '\n[static]\nfile = "d_static.csv"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error", MoonrakerNotice)
        assert len(load_one_wheel(p).static) == 2


def test_static_test_flags_on_a_table_of_runs_are_refused_before_anything_runs(capsys):
    """--static-tests and --no-static-tests go with one-wheel data: on a table of runs (the
    thesis's Table 5 example) either is refused in one line naming the flag, not ignored (a
    --no-static-tests that did nothing would still be written into the fitted set's command)."""
    from pathlib import Path

    table5 = Path(__file__).parents[2] / "docs" / "examples" / "thesis-table5"
    for extra in (["--no-static-tests"], ["--static-tests", "x.csv"]):
        assert main(["diagnose", str(table5), *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert f"static tests ({extra[0]}) go with one-wheel data" in err and "\n" not in err, err


def test_a_cmu_static_file_beside_without_the_wheels_tests_gives_none_with_a_notice(tmp_path):
    """The CMU condition means beside a static file with only plate tests: read as the default
    does (``load_dataset``, the file found beside, not asked for) the rows come without static
    tests and a notice says why, instead of a refusal the user never asked for; asked for
    (``static=True``, as --static-tests would) the same file is refused, naming it."""
    from moonraker_mj.errors import MoonrakerNotice

    cmu = shared_data_or_skip("cmu-3d-terramechanics")
    means = "single_wheel_slip_angle_condition_means_smooth.csv"
    (tmp_path / means).write_text((cmu / means).read_text())
    lines = (cmu / "plate_and_wheel_sinkage_tests.csv").read_text().splitlines()
    plates = [ln for ln in lines[1:] if ",plate_d60," in ln][:40]
    assert len(plates) == 40
    (tmp_path / "plate_and_wheel_sinkage_tests.csv").write_text("\n".join([lines[0], *plates]) + "\n")
    with pytest.warns(MoonrakerNotice, match="no wheel_smooth test .* beside the data; the rows are fitted without"):
        assert load_dataset(tmp_path / means).static == ()
    with pytest.raises(MoonrakerError, match=r"plate_and_wheel_sinkage_tests\.csv: no wheel_smooth test"):
        read_cmu_single_wheel(tmp_path / means, static=True)
