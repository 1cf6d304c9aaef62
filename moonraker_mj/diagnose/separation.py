"""The measurement that would separate two confounded explanations: the condition and output where
their fitted predictions differ most, in units of the noise."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..sim import simulate
from ..terramechanics.loading import rig_load_law
from .catalogue import apply_causes, rig_of, sinkage_offset_of
from .fitting import Fit
from .problems.static_block import STATIC_NODES, STATIC_SIGMA_FLOOR_M


SEPARATING_SLOPES_DEG = (10.0, 20.0, 30.0)    # the traverses the separating run is chosen from: slopes,
SEPARATING_HEADINGS_DEG = (0.0, 45.0, 90.0)   # headings (0: across the slope, 90: straight up it), at the
# speeds of the data's runs, each as long as its longest run (a run like those the user makes)


def separating_measurement(problem, a: Fit, b: Fit, say=None) -> dict:
    """The run or measurement where the two fitted explanations ``a`` and ``b`` differ most, in σ
    of the measurement noise, with a ``sentence`` saying it (``say``: progress lines)."""
    if problem.kind == "traverse":
        return _traverse_separation(problem, a, b, say or (lambda m: None))
    if problem.kind == "summary":  # a table of runs: the run that would separate them
        best = problem.separating_run(a, b)
        best["sentence"] = _said(f"{best['measure']} on {best['slope_deg']:g}° at a {best['heading_deg']:g}° heading",
                                 best["difference_sigma"])
        return best
    best = _one_wheel_separation(problem, a, b)
    where = ", ".join(f"{k.replace('_deg', '').replace('_N', '').replace('_', ' ')} {v:.3g}"
                      + ("°" if k.endswith("_deg") else " N" if k == "load_N" else "")
                      for k, v in best.items() if k not in ("measure", "difference_sigma"))
    best["sentence"] = _said(f"{best['measure']} at {where}", best["difference_sigma"])
    return best


WEAK_SIGMA = 2.0  # a separating run or measurement that tells the two apart by less is said to be weak


def _said(what, sigma) -> str:
    """The separating run in words, or that none of those tried separates them well."""
    if sigma < WEAK_SIGMA:
        return f"no run tried separates them by more than {sigma:.1f}σ (the best: {what})"
    return f"{what} separates them by {sigma:.1f}σ"


def _traverse_separation(problem, a: Fit, b: Fit, say) -> dict:
    """The feasible traverse (slope and heading of SEPARATING_*, at the data's slowest or fastest
    speed, as long as its longest run; both explanations ending it with the rover upright and
    moving) whose end pose (x, y and yaw) differs most between the two explanations, in σ of the
    position and yaw noise; its side slips too."""
    speeds = sorted({r.speed for r in problem.data.runs if r.speed is not None}) or [0.03]
    duration = round(max(float(r.t[-1]) for r in problem.data.runs), 1)
    grid = [(s, h, v) for s in SEPARATING_SLOPES_DEG for h in SEPARATING_HEADINGS_DEG for v in (speeds[0], speeds[-1])]
    grid = list(dict.fromkeys(grid))
    sims = [(apply_causes(problem.soil, list(f.causes), f.values)) for f in (a, b)]
    best, t0 = None, time.perf_counter()
    for k, (slope, heading, speed) in enumerate(grid, start=1):
        ends = []
        for soil, run in sims:
            cfg = dataclasses.replace(problem.configs(soil, run)[0], slope_deg=slope, heading_deg=heading, speed=speed,
                                      wheel_rate=None, wheel_rate_profile=None, duration=duration)
            res = simulate(cfg, table=problem.table(soil, run.get("mass_scale", 1.0)))
            problem.simulated_runs += 1
            ends.append(None if res.summary["status"] != "ok" else
                        (res.column("x_m")[-1], res.column("y_m")[-1], res.column("yaw_rad")[-1],
                         res.summary["side_slip_m"]))
        if (k % 6 == 0 or k == len(grid)) and time.perf_counter() - t0 > 3.0:
            say(f"  separating run: [{k}/{len(grid)}] traverses simulated, {time.perf_counter() - t0:.0f} s")
        if None in ends:  # not feasible for one of them: the rover tipped, stalled or left the ground
            continue
        (xa, ya, wa, sa), (xb, yb, wb, sb) = ends
        diff = float(np.sqrt(((xa - xb) ** 2 + (ya - yb) ** 2) / problem.sig_pos ** 2 + (wa - wb) ** 2 / problem.sig_yaw ** 2))
        if best is None or diff > best["difference_sigma"]:
            best = {"measure": f"end pose of a {duration:g} s traverse", "slope_deg": slope,
                    "heading_deg": heading, "speed_m_s": float(speed), "duration_s": duration,
                    "difference_sigma": diff, "side_slip_difference_m": float(abs(sa - sb))}
    if best is None:
        return {"measure": "none of the traverses tried is feasible for both explanations", "difference_sigma": 0.0,
                "sentence": "no feasible traverse of those tried separates them"}
    best["sentence"] = _said(f"a {best['heading_deg']:g}° heading on {best['slope_deg']:g}° at {best['speed_m_s']:g} m/s "
                             f"for {best['duration_s']:g} s", best["difference_sigma"])
    return best


def _one_wheel_separation(problem, a: Fit, b: Fit) -> dict:
    """The slip, slip angle and load (or the static test's load) where an output of the two
    explanations differs most: forces and sinkage over a grid of conditions around the data's
    median load, the rig's load where it is fitted, and the wheel pushed straight down."""
    d = problem.data
    W0 = float(np.median(d.load))
    s = np.array([-0.6, -0.2, 0.0, 0.2, 0.5, 0.8])
    beta = np.radians([0.0, 15.0, 30.0, 60.0])
    loads = np.array([0.25, 0.5, 1.0, 2.0, 3.0]) * W0
    S, B, L = (x.ravel() for x in np.meshgrid(s, beta, loads, indexing="ij"))
    preds = []
    for f in (a, b):
        soil, run = apply_causes(problem.soil, list(f.causes), f.values)
        m = problem.model(soil, run)
        if rig_of(run) is not None:  # the rig's law sets the load whatever the nominal one
            W0, k = rig_of(run)
            r = m.at_load(S, B, np.full(L.shape, W0), load_stiffness=k)
            W = rig_load_law(r.sinkage_m, W0, k)
        else:
            W, r = L, m.at_load(S, B, L)
        preds.append({"Fx_N": r.Fx, "Fy_N": r.Fy, "sinkage_m": r.sinkage_m + sinkage_offset_of(run), "load_N": W,
                      "static_sinkage_m": m.static_sinkages(loads, STATIC_NODES)[0]})
    best = None
    outs = [("Fx_N", 0.02 * L), ("Fy_N", 0.02 * L), ("sinkage_m", np.full_like(L, 5e-4))]
    if "load_N" in problem.sigma:
        outs.append(("load_N", np.full_like(L, float(np.median(problem.sigma["load_N"])))))
    for k, sig in outs:
        diff = np.abs(preds[0][k] - preds[1][k]) / sig
        i = int(np.argmax(diff))
        if best is None or diff[i] > best["difference_sigma"]:
            here = k in d.outputs or k == "load_N"
            best = {"measure": k + ("" if here else " (not in this dataset)"), "slip": float(S[i]),
                    "slip_angle_deg": float(np.degrees(B[i])), "load_N": float(L[i]), "difference_sigma": float(diff[i])}
    # the wheel pushed straight down (a static test: no slip, no slip angle), where both soils carry the load
    diff = np.abs(preds[0]["static_sinkage_m"] - preds[1]["static_sinkage_m"]) / STATIC_SIGMA_FLOOR_M
    if np.any(np.isfinite(diff)) and np.nanmax(diff) > best["difference_sigma"]:
        i = int(np.nanargmax(diff))
        best = {"measure": "static_sinkage_m (the wheel pushed straight down" +
                           (")" if problem.static is not None else "; not in this dataset)"),
                "load_N": float(loads[i]), "difference_sigma": float(diff[i])}
    return best
