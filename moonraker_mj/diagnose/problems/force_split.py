r"""The force split of a one-wheel problem: which force law, row by row, where the sinkage is
measured; the factors on the model's shear stresses (μ_f) and side-wall force (b_f) that reproduce
the measured Fx and Fy there, and what they say summed over the rows.

At a given sinkage (the pressure–sinkage modulus rescaled per row to carry the measured load, as in
the sinkage split) the model's forces split into a normal-stress part, a shear part (τ), the
grousers, the side wall (F_b, from a second evaluation without it) and the front wall of skid
bulldozing (F_w, likewise; held as modelled):

.. math:: F_x = F_{x\sigma} + F_{xg} + F_{xw} + \mu_f F_{x\tau} + b_f F_{xb},\qquad
          F_y = F_{yw} + \mu_f F_u + b_f F_{yb}
"""

from __future__ import annotations

import math

import numpy as np

from ...parameters import ParameterSet
from ...terramechanics import WheelSoilModel
from ...terramechanics.kinematics import standstill_factor
from ...variants import soil_variant

SE_MAX = 0.25  # a factor with a larger standard error is not determined by its row


def force_split_of(problem, soil: ParameterSet, run=None, at_measured=None) -> dict | None:
    """Which force law, row by row, where the sinkage is measured (module docstring): (μ_f, b_f)
    solved per row, with standard errors from the measured SDs. Where the side wall is too small
    to be determined (under 1 % of the load, as at β = 0 with the default bulldozing form) b_f is
    held at 1 and μ_f is the weighted least squares of both equations. A factor is None where the
    row does not determine it (a standard error above 0.25), and both are None in the standstill
    band of the velocity form (max(|v_x|, |v_y|, |rω|) < 3 v_ε, a locked wheel sliding along its
    axle), where the model subtracts its free-rolling state and the parts are a large
    cancellation. The vertical part of the shear (τ sinθ) is held at μ_f = 1 in the load
    balance. Also returned per row: the parts [N], and where speeds are known the lateral speed
    share q = |v_y| / √(v_y² + (rω)²) (1 for a locked wheel, → 0 for a fast rim) (deriv.).
    ``at_measured``: :meth:`OneWheelProblem.at_measured_sinkage`'s result, if already computed.
    None without measured sinkage."""
    if "sinkage_m" not in problem.outputs:
        return None
    d = problem.data
    m, h, res, at_f = at_measured or problem.at_measured_sinkage(soil, run)
    W = problem.load_at(h, run)
    parts = _parts(problem, soil, m, h, res, at_f, problem.slip_reference(m, run))
    speeds = d.speed is not None and d.rim_speed is not None
    if speeds:
        vx, vy = d.speed * np.cos(d.beta), d.speed * np.sin(d.beta)
        moving = standstill_factor(vx, m.slip_radius * d.rim_speed / m.wheel.values.r, problem.v_eps, vy) >= 1.0
    else:
        moving = np.ones(len(d), bool)
    rows = []
    for i in range(len(d)):
        mu, se_mu, b, se_b = _factors(problem, parts, W, i) if moving[i] else (None, None, None, None)
        rows.append(_row(d, i, parts, mu, se_mu, b, se_b, moving[i], float(res.Fz[i] / W[i]), speeds))
    return {"rows": rows, "rows_beyond_sinkage_range": int(np.sum(problem.wheel_sinkage(run) > m.h_bound))}


def _parts(problem, soil, m, h, res, at_f, slip_ref) -> dict:
    """The model's force parts at the measured sinkage (module docstring), arrays over the rows
    (``slip_ref``: the radius the rows' slip refers to, :meth:`OneWheelProblem.slip_reference`)."""
    bare = problem.evaluate(WheelSoilModel(soil_variant(soil, {"bulldozing_scale": 0.0}), m.wheel, problem.options),
                            h=h, slip_ref=slip_ref)
    Fxb, Fyb = res.Fx - bare.Fx, res.Fy - bare.Fy       # side wall (does not depend on the modulus)
    Fxw = Fyw = np.zeros(len(problem.data))             # front wall (skid bulldozing; nor does it)
    if soil.values.front_wall_scale != 0.0:
        nofront = problem.evaluate(WheelSoilModel(soil_variant(soil, {"front_wall_scale": 0.0}), m.wheel,
                                                  problem.options), h=h, slip_ref=slip_ref)
        Fxw, Fyw = res.Fx - nofront.Fx, res.Fy - nofront.Fy
    normal = at_f("Fx_sigma") + at_f("Fxg")
    fixed = normal + Fxw
    return {"normal": normal, "fixed": fixed, "Fxt": at_f("Fx") - Fxb - fixed,  # Fxt: the shear part of Fx
            "Fu": at_f("Fu"), "Fxb": Fxb, "Fyb": Fyb, "Fxw": Fxw, "Fyw": Fyw}


def _factors(problem, parts, W, i):
    """(μ_f, its SE, b_f, its SE) of row ``i``, each None where the row does not determine it."""
    d = problem.data
    Fxt, Fu, Fxb, Fyb = parts["Fxt"], parts["Fu"], parts["Fxb"], parts["Fyb"]
    sx, sy = problem.sigma["Fx_N"], problem.sigma["Fy_N"]
    A = np.array([[Fxt[i], Fxb[i]], [Fu[i], Fyb[i]]])
    y = np.array([d.outputs["Fx_N"][i] - parts["fixed"][i], d.outputs["Fy_N"][i] - parts["Fyw"][i]])
    wall = max(abs(Fxb[i]), abs(Fyb[i])) > 0.01 * W[i]
    mu = b = se_mu = se_b = None
    if wall and abs(np.linalg.det(A)) > 1e-9 * max(np.abs(A).max(), 1e-12) ** 2:
        Ai = np.linalg.inv(A)
        mu, b = (float(v) for v in Ai @ y)
        cov = Ai @ np.diag([sx[i] ** 2, sy[i] ** 2]) @ Ai.T
        se_mu, se_b = float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))
    else:  # the side wall held at 1: μ_f from both equations, weighted by the noise
        a = np.array([Fxt[i] / sx[i], Fu[i] / sy[i]])
        rhs = np.array([(y[0] - Fxb[i]) / sx[i], (y[1] - Fyb[i]) / sy[i]])
        if max(abs(Fxt[i]), abs(Fu[i])) > 0.01 * W[i]:
            mu, se_mu = float(a @ rhs / (a @ a)), float(1.0 / math.sqrt(a @ a))
    if se_mu is not None and se_mu > SE_MAX:
        mu = se_mu = None
    if se_b is not None and se_b > SE_MAX:
        b = se_b = None
    return mu, se_mu, b, se_b


def _row(d, i, parts, mu, se_mu, b, se_b, moving, bearing_ratio, speeds) -> dict:
    """Row ``i`` of :func:`force_split_of`: its factors, parts and (where known) speeds."""
    row = {"slip": float(d.slip[i]), "slip_angle_deg": float(np.degrees(d.beta[i])),
           "shear_factor": mu, "shear_factor_se": se_mu, "side_wall_factor": b, "side_wall_factor_se": se_b,
           "standstill": not bool(moving), "bearing_ratio": bearing_ratio,
           "parts_N": {"Fx_normal_and_grousers": float(parts["normal"][i]), "Fx_shear": float(parts["Fxt"][i]),
                       "Fx_side_wall": float(parts["Fxb"][i]), "Fy_shear": float(parts["Fu"][i]),
                       "Fy_side_wall": float(parts["Fyb"][i]),
                       "Fx_front_wall": float(parts["Fxw"][i]), "Fy_front_wall": float(parts["Fyw"][i])}}
    if speeds:
        vy = abs(d.speed[i] * math.sin(d.beta[i]))
        row["rim_speed_m_s"], row["travel_speed_m_s"] = float(d.rim_speed[i]), float(d.speed[i])
        row["lateral_speed_share"] = float(vy / math.hypot(vy, d.rim_speed[i])) if vy > 0 else 0.0
    return row


def force_split_groups(rows) -> list[dict]:
    """The force split's rows (with speeds) summed up per commanded slip angle: the median shear
    factor of the rolling and of the locked wheel, and the median side-wall factor at a slow rim
    (rω ≤ V/2) and a fast one (rω ≥ 4 V), V the travel speed (None where no row determines it)."""
    med = lambda v: float(np.median(v)) if v else None  # noqa: E731
    groups = []
    for ang in sorted({round(r["slip_angle_deg"]) for r in rows}):
        g = [r for r in rows if round(r["slip_angle_deg"]) == ang]
        rolling = [r for r in g if r["rim_speed_m_s"] > 0]
        locked = [r["shear_factor"] for r in g if r["rim_speed_m_s"] == 0 and r["shear_factor"] is not None]  # one row
        walls = [(r["rim_speed_m_s"] / r["travel_speed_m_s"], r["side_wall_factor"]) for r in rolling
                 if r["side_wall_factor"] is not None]
        groups.append({"slip_angle_deg": float(ang),
                       "shear_factor_rolling": med([r["shear_factor"] for r in rolling if r["shear_factor"] is not None]),
                       "shear_factor_locked": med(locked),
                       "side_wall_factor_slow_rim": med([b for k, b in walls if k <= 0.5]),
                       "side_wall_factor_fast_rim": med([b for k, b in walls if k >= 4.0])})
    return groups


def side_wall_laws(data, rows, max_beta=75.5) -> dict:
    """Least squares over the force split's ``rows`` of ``data`` up to ``max_beta`` [deg] at the
    measured sinkage: one shear factor and a side-wall factor, constant or mobilised by the
    lateral speed share q = |v_y| / √(v_y² + (rω)²), b_f = b0 + g q; Fx/W and Fy/W RMSE of each
    (standstill rows left out)."""
    keep = [i for i, r in enumerate(rows) if r["slip_angle_deg"] <= max_beta and not r["standstill"]]
    W = data.load[keep]
    P = [rows[i]["parts_N"] for i in keep]
    q = np.array([rows[i]["lateral_speed_share"] for i in keep])
    col = lambda k: np.array([p[k] for p in P])  # noqa: E731
    y = np.concatenate([(data.outputs["Fx_N"][keep] - col("Fx_normal_and_grousers") - col("Fx_front_wall")) / W,
                        (data.outputs["Fy_N"][keep] - col("Fy_front_wall")) / W])
    out = {}
    for name, cols in (("constant", [("Fx_shear", "Fy_shear", 1), ("Fx_side_wall", "Fy_side_wall", 1)]),
                       ("b0 + g q", [("Fx_shear", "Fy_shear", 1), ("Fx_side_wall", "Fy_side_wall", 1),
                                     ("Fx_side_wall", "Fy_side_wall", q)])):
        A = np.column_stack([np.concatenate([col(a) * w / W, col(b) * w / W]) for a, b, w in cols])
        coef = np.linalg.lstsq(A, y, rcond=None)[0]
        r, n = A @ coef - y, len(keep)
        out[name] = {"coefficients": coef.tolist(), "Fx_rmse_over_load": float(np.sqrt(np.mean(r[:n] ** 2))),
                     "Fy_rmse_over_load": float(np.sqrt(np.mean(r[n:] ** 2)))}
    return out
