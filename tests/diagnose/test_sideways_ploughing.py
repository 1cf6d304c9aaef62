"""The sideways-ploughing law on the CMU data: what it does to the wheel sliding along its axle held
out, and where the in-sample χ² disagrees (docs/findings/cmu.md). The blind tests (synthetic data
with and without it) are in test_blind.py."""

import numpy as np

from moonraker_mj.diagnose import CATALOGUE, OneWheelProblem, apply_causes, cross_validate, fit_causes
from moonraker_mj.measured import read_cmu_single_wheel

from ..conftest import shared_data_or_skip

# the report's nine causes over every slip angle and their fitted values (SI), the set the law joins
NINE = ("max_stress_angle", "sinkage_exponent", "slip_sinkage", "slip_angle_sinkage", "skid_sinkage",
        "skid_bulldozing", "rig_load", "side_face_shear", "shear_softening")
START = {"a0": 0.99799, "a1": 0.0002212, "n": 0.66662, "n1": 0.093675, "n_beta": 0.1092, "n_w": 0.071645,
         "front_wall_scale": 1.1915, "rig_load_N": 27.065, "rig_stiffness": 165.03, "side_face_shear": 0.49838,
         "shear_residual_ratio": 0.65952, "shear_softening_length": 0.025391}


def test_sideways_ploughing_predicts_the_cmu_wheel_sliding_along_its_axle_held_out():
    """Each slip angle predicted by the nine causes fitted to the others, with and without the law:
    at 90° the drawbar pull's error falls from over half the load to under a third, over every row
    from 0.21 to under 0.14 W, the side force and the rows up to 75° within the refit's spread. In
    sample its χ² cost is the locked 90° wheel's row alone (−7.1 N along its heading, which a
    fore–aft symmetric contact cannot give): the rest of the rows gain."""
    d = read_cmu_single_wheel(shared_data_or_skip("cmu-3d-terramechanics"))
    P = OneWheelProblem(d)
    b = np.round(np.degrees(d.beta))
    locked90 = (b == 90) & (d.rim_speed == 0.0)
    res = {}
    for label, names in (("without", NINE), ("with", (*NINE, "sideways_ploughing"))):
        causes = [CATALOGUE[n] for n in names]
        f = fit_causes(P, causes, start=START, max_nfev=40)
        _, _, held = cross_validate(P, causes, f, predictions=True)
        pred = P.predict(*apply_causes(P.soil, causes, f.values))
        chi2_rows = sum(((pred[k] - d.outputs[k]) / P.sigma[k]) ** 2 for k in P.outputs)
        res[label] = (P.errors(held), P.errors(held, b == 90), P.errors(held, b <= 75), f.chi2,
                      float(chi2_rows[locked90].sum()))
    (all0, n0, le0, chi0, lock0), (all1, n1, le1, chi1, lock1) = res["without"], res["with"]
    assert n0["Fx_rmse_over_load"] > 0.45 and n1["Fx_rmse_over_load"] < 0.32, (n0, n1)
    assert all0["Fx_rmse_over_load"] > 0.19 and all1["Fx_rmse_over_load"] < 0.14, (all0, all1)
    assert abs(all1["Fy_rmse_over_load"] - all0["Fy_rmse_over_load"]) < 0.01
    for k in ("Fx_rmse_over_load", "Fy_rmse_over_load"):
        assert abs(le1[k] - le0[k]) < 0.02, (k, le0[k], le1[k])
    assert lock1 - lock0 > 150.0 and chi1 - chi0 < lock1 - lock0, (chi0, chi1, lock0, lock1)
