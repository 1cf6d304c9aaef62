"""The model family's floor (each held-out group fitted alone, every soil cause free) and the
model-free interpolation reference: what a held-out error can be expected to reach."""

import numpy as np
import pytest

from moonraker_mj.errors import MoonrakerError


def test_the_model_family_floor_of_data_the_model_made_is_the_noise(tmp_path):
    """Synthetic data from the model with a hidden cohesion of 800 Pa and 2 % force noise: each
    slip angle fitted alone with every soil cause free comes down to the noise. A slip angle with
    two rows (6 residuals for 14 parameters) is not fitted but reported, and left out of the pooled
    errors; a start that is not a soil set is refused up front."""
    from moonraker_mj.diagnose import floor_pooled, model_family_floor
    from moonraker_mj.measured import load_one_wheel
    from moonraker_mj.synth import synth_one_wheel

    d = load_one_wheel(synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=800.0, seed=4))
    at30 = np.isclose(np.degrees(np.abs(d.beta)), 30.0)
    keep = ~at30 | (np.cumsum(at30) <= 2)
    d = d.subset(keep)
    with pytest.raises(MoonrakerError, match="no-such-soil-set"):
        model_family_floor(d, starts=["no-such-soil-set"])
    fl = model_family_floor(d)
    assert fl["held_out_by"] == "slip angle" and len(fl["groups"]) == 4
    assert "cohesion" in fl["causes"] and "wheel_radius" not in fl["causes"]
    *fitted, few = fl["groups"]
    assert few["group"] == 30.0 and few["failed"] and "free parameters" in few["reason"], few
    for g in fitted:
        assert not g["failed"] and g["start"] == "toyoura", g
        assert g["Fx_rmse_over_load"] < 0.03 and g["Fy_rmse_over_load"] < 0.03, g
    pooled = fl["pooled"]
    assert pooled["n_rows"] == len(d) - 2 and pooled["rows_not_fitted"] == 2
    assert pooled["Fx_rmse_over_load"] < 0.03 and pooled["sinkage_rmse_m"] < 1.5e-3
    low = np.abs(np.degrees(d.beta)) < 10
    assert floor_pooled(d, fl["predictions"], low)["n_rows"] == low.sum()
    with pytest.raises(MoonrakerError, match="boolean mask"):
        floor_pooled(d, fl["predictions"], low.astype(int))


def test_diagnose_with_the_floor_reports_it(tmp_path, capsys):
    """`moonraker diagnose --floor`: the floor per held-out group in the result JSON, the report
    and the printed summary (one run); refused for a traverse. With two slip angles the folds are
    the three loads."""
    import json

    from moonraker_mj.cli import main
    from moonraker_mj.synth import synth_one_wheel, synth_traverse

    # two slip angles and one cause: the wiring is what is tested here (the floor itself above)
    path = synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=800.0, seed=4, slip_angles_deg=(0.0, 16.0))
    rep = tmp_path / "rep"
    assert main(["diagnose", str(path), "--floor", "--quick", "--max-causes", "1", "--prune", "--no-write", "--quiet",
                 "--report", str(rep)]) == 0
    assert "floor (each load fitted alone" in capsys.readouterr().out
    assert "## The model family's floor" in (rep / "report.md").read_text()
    res = json.loads(next(rep.glob("*.json")).read_text())
    fl = res["model_family_floor"]
    assert fl["held_out_by"] == "load" and len(fl["groups"]) == 3 and "predictions" not in fl
    assert fl["pooled"]["Fx_rmse_over_load"] < 0.03
    # --quick with --max-causes 1 and --prune: the options given count over --quick's
    assert res["search"] == {"beam": 1, "max_causes": 1, "swap": False, "swaps": [], "prune": True, "pruned": [],
                             "passes": 1, "passes_made": [], "stages": [], "screen": True, "excluded": [],
                             "start_from": None}
    trav = synth_traverse(tmp_path / "t", effect="none", seed=1, runs=((10.0, 0.0, 0.03),), duration=2.0)
    assert main(["diagnose", str(trav), "--floor", "--no-write", "--quiet"]) == 2
    assert "for one-wheel data" in capsys.readouterr().err


def test_the_interpolation_reference_is_exact_where_the_data_are_lines_in_the_slip_angle(tmp_path):
    """The model-free held-out reference: outputs that are straight lines in β (per slip and
    load) are predicted exactly by both methods, at the ends of the range too; a curved one is
    not, and less well by straight lines than by the monotone cubic inside the range; a key
    with one other group takes its value; a bad method or key is refused."""
    import dataclasses

    from moonraker_mj.diagnose import interpolation_reference
    from moonraker_mj.measured import load_one_wheel
    from moonraker_mj.synth import synth_one_wheel

    d = load_one_wheel(synth_one_wheel(tmp_path / "d", effect="none", seed=1))   # 0, 8, 16, 30°
    bd, W = np.degrees(d.beta), d.load
    keys = np.round(d.slip, 3) * 1e4 + np.round(W, 2)
    line = {"Fx_N": W * (0.1 + 0.01 * bd), "Fy_N": -W * 0.02 * bd, "sinkage_m": 0.01 + 1e-4 * bd}
    for method in ("linear", "pchip"):
        ref = interpolation_reference(dataclasses.replace(d, outputs={**d.outputs, **line}), keys, method)
        assert ref["held_out_by"] == "slip angle" and len(ref["groups"]) == 4
        assert ref["pooled"]["rows_not_predicted"] == 0 and ref["pooled"]["n_rows"] == len(d)
        for k in ("Fx_rmse_over_load", "Fy_rmse_over_load", "sinkage_rmse_m"):
            assert ref["pooled"][k] < 1e-9, (method, k)
    curved = dataclasses.replace(d, outputs={**d.outputs, "Fy_N": -W * 0.001 * bd ** 2})
    lin, cub = (interpolation_reference(curved, keys, m) for m in ("linear", "pchip"))
    inner = [g for g in lin["groups"] if g["group"] in (8.0, 16.0)]
    assert all(g["Fy_rmse_over_load"] > 0.01 for g in inner)
    assert all(c["Fy_rmse_over_load"] < g["Fy_rmse_over_load"]
               for g, c in zip(lin["groups"], cub["groups"]) if g["group"] in (8.0, 16.0))
    k0 = keys[0]   # this slip and load left at 0° and 30° only: the 0° row takes the 30° value
    keep = (keys != k0) | np.isin(np.round(bd), (0.0, 30.0))
    ref = interpolation_reference(d.subset(keep), keys[keep], "linear")["predictions"]
    at = {a: np.flatnonzero((keys[keep] == k0) & (np.round(bd[keep]) == a))[0] for a in (0.0, 30.0)}
    assert ref["Fx_N"][at[0.0]] / W[keep][at[0.0]] == pytest.approx(d.outputs["Fx_N"][keep][at[30.0]] / W[keep][at[30.0]])
    with pytest.raises(MoonrakerError, match="method 'cubic'"):
        interpolation_reference(d, keys, "cubic")
    with pytest.raises(MoonrakerError, match="one finite key per row"):
        interpolation_reference(d, keys[:-1])
