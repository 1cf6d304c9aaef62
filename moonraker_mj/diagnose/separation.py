"""The measurement that would separate two confounded explanations: the condition and output where
their fitted predictions differ most, in units of the noise."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..sim import simulate
from ..terramechanics.loading import rig_load_law
from .catalogue import apply_causes, rig_of, sinkage_offset_of
from .fitting import Fit
from .problems.static_block import STATIC_NODES, STATIC_SIGMA_FLOOR_M


def separating_measurement(problem, a: Fit, b: Fit) -> dict:
    """The condition and output where the two fitted explanations differ most, in σ."""
    if problem.kind == "traverse":
        return _traverse_separation(problem, a, b)
    if problem.kind == "summary":  # a table of runs: the run that would separate them
        return problem.separating_run(a, b)
    return _one_wheel_separation(problem, a, b)


def _traverse_separation(problem, a: Fit, b: Fit) -> dict:
    """The slope and heading of a 30 s traverse where the two side slips differ most."""
    best = None
    for slope in (5.0, 10.0, 20.0, 30.0):
        for heading in (0.0, 20.0):
            preds = []
            for f in (a, b):
                soil, run = apply_causes(problem.soil, list(f.causes), f.values)
                cfg = problem.configs(soil, run)[0]
                cfg = dataclasses.replace(cfg, slope_deg=slope, heading_deg=heading, duration=30.0)
                preds.append(simulate(cfg, table=problem.table(soil, run.get("mass_scale", 1.0)))
                             .summary["side_slip_m"])
                problem.simulated_runs += 1
            diff = abs(preds[0] - preds[1]) / problem.sig_pos
            if best is None or diff > best["difference_sigma"]:
                best = {"measure": "side slip of a 30 s traverse", "slope_deg": slope, "heading_deg": heading,
                        "difference_sigma": float(diff)}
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
