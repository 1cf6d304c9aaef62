"""The diagnosis as one procedure: compare → residuals → candidate causes → fit and select → extend →
measure the gain → report (the method and its decision rules: :mod:`moonraker_mj.diagnose`)."""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import check_output_dir
from ..errors import MoonrakerError
from ..measured import OneWheelDataset, load_dataset, load_static_tests
from ..parameters import user_dir
from .catalogue import CATALOGUE, apply_causes
from .confounding import ambiguity, confounded_entries, identifiability, identifiability_record, verdict_words
from .extension import gain, write_extension
from .fitting import Fit, fit_causes, smoothness_check
from .floor import model_family_floor
from .priors import knowledge, knowledge_verdict, known_priors
from .problems import problem_for
from .record import data_notes, fit_record
from .report import write_report
from .residuals import residual_reading
from .selection import (MAX_BEAM, MAX_CAUSES, cross_validate_fit, fit_singles, forward_search,
                        held_out_chi2, helps_held_out, prune as prune_set, significant_over, swap_refine, within_noise)
from .separation import separating_measurement
from .start import refit_start, start_set


def diagnose(data, *, options=None, max_causes=MAX_CAUSES, write_set=True, set_dir=None, report_dir=None,
             progress=None, workers=None, beam=1, floor=False, static_tests=None, swap=False, exclude=(),
             start_from=None, prune=False, known=None) -> dict:
    """Run the whole procedure on a dataset (path or loaded); returns the JSON-able result.
    ``static_tests``: a file of the wheel pushed straight down (:func:`measured.load_static_tests`)
    to fit with one-wheel data, in place of the dataset's own ``[static]`` file.
    ``beam``: cause sets of each size the forward search keeps (1: greedy; :func:`forward_search`).
    ``swap``: then swap causes of the final set for others while that lowers BIC and not the
    held-out error, where the set is still beyond noise (:func:`swap_refine`; one-wheel data).
    ``prune``: last, drop each cause of the final set that, dropped, leaves a set not
    significantly worse (ΔBIC) or no worse held out (:func:`selection.prune`; one-wheel data).
    ``exclude``: catalogue names left out of the search (causes the data cannot have).
    ``start_from``: a previous diagnosis (its JSON file, or the result itself) whose causes and
    fitted values are refitted to these data from those values, and kept in place of the forward
    search's final set where that lowers BIC (:func:`start_set`): a diagnosis continued on more
    data (static tests added, more trials) need not rediscover its set along another path.
    ``known``: what the user knows, {name: (value, sd)} or ``--known``'s text, beside the data's own
    ``[known]`` table (:mod:`moonraker_mj.diagnose.priors`): priors of every fit.
    ``floor``: also the model family's floor (:func:`model_family_floor`, one-wheel data), from the
    data's soil set and the extension, written or not."""
    t0 = time.perf_counter()
    say = progress or (lambda m: None)
    exclude = _checked_search(beam, max_causes, floor, swap, prune, exclude)
    data = _dataset(data, static_tests, floor, swap, prune)
    problem = problem_for(data, options, workers)
    data = problem.data  # the rows the model solves (those beyond it left out and listed: data.excluded)
    problem.priors = known_priors(known, data, problem)  # what the user knows, as priors of every fit
    seed = start_set(start_from, problem, exclude, max_causes) if start_from is not None else None
    _check_places(problem, data, report_dir, write_set, set_dir)
    causes = _candidate_causes(problem, data, exclude)
    say(f"diagnose {data.name}: {problem.n_rows} {'rows' if problem.kind == 'one_wheel' else 'samples'}, "
        f"{len(causes)} candidate causes, noise {problem.noise_source}")
    # compare: the base model against the data, its residuals and errors
    base_pred = problem.predict(problem.soil)
    base = fit_causes(problem, [])
    base_err = problem.errors(base_pred)
    # candidate causes, fit and select
    singles = fit_singles(problem, causes, base, beam, say)
    sel = _select(problem, causes, singles, base, max_causes, beam, seed, swap, prune, say)
    if sel.started is not None:
        sel.started["source"] = str(start_from) if isinstance(start_from, (str, Path)) else None
    final = sel.final
    final_pred, soil_f, run_f = _final_prediction(problem, final)
    # one-wheel data: whether the final set's standard errors rest on a smooth model (cheap there;
    # a traverse's simulations would cost a fit's worth)
    stderr_check = smoothness_check(problem, final) if final is not None and problem.kind == "one_wheel" else None
    cause, verdict = _verdict(base, final, sel.root)
    # where the residuals sit, before and after; what would separate the confounded causes
    bins_before = problem.bins(base_pred)
    bins_after = problem.bins(final_pred) if final_pred is not None else None
    # what the data cannot tell apart: only the identifiable causes are named (issue 31)
    found = identifiability(problem, sel.final, singles, causes, say)
    kn = knowledge(problem, sel.final, singles, found, say)  # which knowledge decided, which it contradicts
    confounded = confounded_entries(problem, sel.final, found, lambda a, b: separating_measurement(problem, a, b, say))
    verdict = knowledge_verdict(verdict_words(sel.final, found, verdict), kn)
    # extend, where that helps held out; the result with the gain
    extended = _extension(problem, data, final, run_f, base_err, base_pred, cause, verdict, set_dir,
                          ambiguity(confounded)) if write_set else None
    result = _result(problem, data, base, base_err, singles, sel, cause, verdict, stderr_check, confounded, extended,
                     bins_before, bins_after, beam, max_causes, swap, prune, exclude)
    result.update(data_notes(data))  # the reader's warnings, rows left out or merged
    result.update(identifiability_record(found, cause), knowledge=kn)
    result.update(_traverse_record(problem, base, final))
    result.update(_static_tests(problem, base_pred, base_err, final, final_pred))
    result.update(_sinkage_split(problem, base_pred, final_pred, soil_f, run_f))
    if floor:  # from the data's soil set and the extension, written or not
        result["model_family_floor"] = _floor(data, [soil_f] if final is not None else [], options, say)
    result["wall_s"] = time.perf_counter() - t0
    if report_dir:  # report
        result["report"] = write_report(problem, result, base_pred, final_pred, report_dir,
                                        held_out=final.cv_pred if final is not None else None)
    return result


@dataclass
class Selection:
    """What the search selected: the ``final`` fit (None: no significant cause), the ``selected``
    path to it, the ``root`` single it starts from, whether any cause was ``significant``, and the
    start set's record, the swaps and the drops."""

    final: Fit | None
    selected: list
    significant: bool
    root: Fit | None = None
    started: dict | None = None
    swaps: list = field(default_factory=list)
    pruned: list = field(default_factory=list)


# --- the steps --------------------------------------------------------------------------------
def _checked_search(beam, max_causes, floor, swap, prune, exclude) -> tuple:
    """The search's options checked before anything is read; returns ``exclude`` as a tuple."""
    if isinstance(beam, bool) or not isinstance(beam, (int, np.integer)) or not 1 <= beam <= MAX_BEAM:
        raise MoonrakerError(f"beam = {beam!r}: the cause sets kept per size must be a whole number in [1, {MAX_BEAM}]")
    if isinstance(max_causes, bool) or not isinstance(max_causes, (int, np.integer)) \
            or not 1 <= max_causes <= len(CATALOGUE):
        raise MoonrakerError(f"max_causes = {max_causes!r}: the largest number of combined causes must be a whole "
                             f"number in [1, {len(CATALOGUE)}]")
    for name, v in (("floor", floor), ("swap", swap), ("prune", prune)):
        if not isinstance(v, bool):
            raise MoonrakerError(f"{name} = {v!r}: must be true or false")
    exclude = () if exclude is None else (exclude,) if isinstance(exclude, str) else tuple(exclude)
    unknown = [n for n in exclude if not isinstance(n, str) or n not in CATALOGUE]
    if unknown:
        raise MoonrakerError(f"exclude: {unknown[0]!r} is not a cause of the catalogue ({', '.join(CATALOGUE)})")
    return exclude


def _dataset(data, static_tests, floor, swap, prune):
    """The dataset read (a path) with its ``static_tests`` file, refused where a one-wheel option
    is given for traverses."""
    if isinstance(data, (str, Path)):
        data = load_dataset(data)
    if static_tests is not None:
        if not isinstance(data, OneWheelDataset):
            raise MoonrakerError(f"{data.name}: static tests (--static-tests) go with one-wheel data, not traverses")
        data = dataclasses.replace(data, static=load_static_tests(static_tests, data.wheel))
    if floor and not isinstance(data, OneWheelDataset):
        raise MoonrakerError(f"{data.name}: the model family's floor (--floor) is for one-wheel data, not traverses")
    for name, flag, v in (("swap refinement", "--swap", swap), ("backward check", "--prune", prune)):
        if v and not isinstance(data, OneWheelDataset):
            raise MoonrakerError(f"{data.name}: the {name} ({flag}) is for one-wheel data, not traverses "
                                 "(each of its fits would simulate every run many times)")
    return data


def _check_places(problem, data, report_dir, write_set, set_dir) -> None:
    """Refuse now, not after minutes of fitting: too few groups to hold one out, a report folder
    or a sets folder that cannot be written."""
    label, groups = problem.groups
    n_groups = len(np.unique(groups))
    if n_groups < 2 or problem.n_rows < 5:
        raise MoonrakerError(f"{data.name}: the diagnosis needs at least 5 measurements in at least two "
                             f"{label} groups (held-out checks leave one group out); it has {problem.n_rows} "
                             f"in {n_groups}")
    if report_dir:
        check_output_dir(report_dir, "--report", create=False)  # fail now, not after minutes of fitting
    if write_set:
        env = None if set_dir or not os.environ.get("MOONRAKER_MJ_HOME") else "MOONRAKER_MJ_HOME"
        base = check_output_dir(set_dir or user_dir(), "--sets-dir", env=env, create=False)
        for sub in ("soil", "rover", "wheel", "calibration", "rig"):  # where the fitted files go
            if (base / sub).exists() and not (base / sub).is_dir():
                where = f"{env}={base}" if env else f"--sets-dir {base}"
                raise MoonrakerError(f"{where}: {base / sub} is a file, not a folder (the fitted files go in it)")


def _candidate_causes(problem, data, exclude) -> list:
    """The catalogue's causes that apply to these data and are not excluded."""
    causes = [c for c in CATALOGUE.values() if problem.applicable(c) and c.name not in exclude]
    if not causes:
        raise MoonrakerError(f"{data.name}: no cause left to search: --exclude {','.join(exclude)} leaves out every "
                             "cause that applies to these data")
    return causes


def _select(problem, causes, singles, base, max_causes, beam, seed, swap, prune, say) -> Selection:
    """Fit and select: the best single where it is significant; beyond noise, causes added by
    the forward search; then the start set, the swaps and the backward check where asked for.

    A cause needs strong evidence (ΔBIC) and something to explain: where the base model is already
    within the noise, a BIC gain is the residuals' correlation taken for evidence. A traverse's
    errors are a random walk, not independent samples: as independent, a 1 % grouser scale
    "explained" replayed encoder noise with ΔBIC 36 at χ²/point 1.09; with the correlated-noise
    likelihood (TraverseProblem.noise_fit) it has ΔBIC 3. The within-noise condition is kept as
    a second line of defence (and is what one-wheel data, independent rows, rely on)."""
    best = singles[0]
    significant = significant_over(base, best)
    sel = Selection(best if significant else None, [best] if significant else [], significant)
    if significant and not within_noise(best.chi2, best.n - best.k):
        sel.final, sel.selected = forward_search(problem, causes, singles, base, max_causes, beam, say, tick=say)
    if seed is not None:
        sel.final, sel.selected, sel.started = refit_start(problem, seed, singles, base, sel.final, sel.selected, say)
        sel.significant = sel.significant or sel.started["taken"]
    if swap and sel.final is not None and not within_noise(sel.final.chi2, sel.final.n - sel.final.k):
        sel.final, sel.swaps = swap_refine(problem, causes, sel.final, say, tick=say)
    _root_and_path(sel, singles)
    if prune and sel.final is not None:
        sel.final, sel.pruned = prune_set(problem, sel.final, say)
    if sel.pruned:
        sel.selected = sel.selected + [sel.final]
        # the cause named is the root's; where the check dropped it, the strongest single of the set left
        if sel.root is not None and sel.root.causes[0] not in sel.final.causes:
            sel.root = min((f for f in singles if f.causes[0] in sel.final.causes), key=lambda f: f.bic)
    return sel


def _root_and_path(sel: Selection, singles) -> None:
    """The root: the single the final set's path starts from (the best single for the greedy
    search), or where a swap took that cause out, the single of the cause swapped in for it; the
    swaps' final set ends the selection path."""
    sel.root = sel.selected[0] if sel.selected else None
    for sw in sel.swaps:
        if sel.root is not None and sw["out"] == sel.root.causes[0].name:
            sel.root = next(f for f in singles if f.causes[0].name == sw["in"])
    if sel.swaps:
        sel.selected = sel.selected + [sel.final]


def _final_prediction(problem, final):
    """The final set's prediction, soil set and run overrides (None each without one); its errors
    and held-out errors kept on it."""
    if final is None:
        return None, None, None
    soil_f, run_f = apply_causes(problem.soil, list(final.causes), final.values)
    final_pred = problem.predict(soil_f, run_f)
    final.error_after = problem.errors(final_pred)
    if final.cv_error is None:
        cross_validate_fit(problem, final)
    return final_pred, soil_f, run_f


def _verdict(base, final, root) -> tuple[str, str]:
    """The cause named and the verdict: ``none`` (within noise), ``unexplained`` (beyond noise
    whatever the catalogue offers) or the root's cause, which with the rest of the final set
    explains the data to within noise."""
    if final is None and within_noise(base.chi2, base.n):
        return "none", "no discrepancy beyond noise"
    if final is None:
        return "unexplained", (f"the residual is beyond noise (χ²/dof = {base.chi2 / max(base.n, 1):.1f}) "
                               "but no cause in the catalogue reduces it significantly: its origin is "
                               "outside the catalogue, or the stated noise is too small")
    if not within_noise(final.chi2, final.n - final.k):
        return "unexplained", (f"the residual stays at χ²/dof = {final.reduced_chi2:.1f} whatever the "
                               "cause: its origin is outside the catalogue")
    return root.causes[0].name, f"{' + '.join(final.names)} explains the data to within noise (χ²/dof = {final.reduced_chi2:.2f})"


def _extension(problem, data, final, run_f, base_err, base_pred, cause, verdict, set_dir, ambiguous=None):
    """The final set written as fitted sets where it helps on held-out data (a lower held-out
    force error, or, for a cause that moves no force such as the sinkage gauge's offset, the same
    one with a lower held-out χ²); None where it does not. The sets carry the verdict and the
    data's range: an unexplained residual makes them the catalogue's best approximation, not an
    explanation, and beyond the range they extrapolate."""
    base_cv_err = base_err  # nothing fitted: held out = overall
    improves = final is not None and final.cv_error is not None and \
        helps_held_out(final, base_cv_err["error"], held_out_chi2(problem, base_pred))
    if not improves:  # an extension that does not help on held-out data is not written
        return None
    record = fit_record(cause, verdict, final, base_cv_err["error"], data, run_f, ambiguous)
    return write_extension(problem, final, data, set_dir, record=record)


def _result(problem, data, base, base_err, singles, sel: Selection, cause, verdict, stderr_check, confounded,
            extended, bins_before, bins_after, beam, max_causes, swap, prune, exclude) -> dict:
    """The result's main part: the data, the base model, where it is wrong, the verdict, the
    search, the candidates and the selection path, the gain and the extension."""
    final = sel.final
    return {
        "dataset": data.name, "kind": problem.kind, "rows": problem.n_rows, "noise": problem.noise_source,
        "soil": problem.soil.name, "options": problem.options,
        "baseline_error": base_err, "baseline_chi2_per_point": base.chi2 / max(base.n, 1),
        "baseline_bic": base.bic, "residuals_by_bin": bins_before,
        "residuals_by_bin_after": bins_after, "where": residual_reading(bins_before, bins_after),
        "cause": cause, "verdict": verdict,
        "search": {"beam": int(beam), "max_causes": int(max_causes), "swap": bool(swap), "swaps": sel.swaps,
                   "prune": bool(prune), "pruned": sel.pruned, "excluded": sorted(exclude),
                   "start_from": sel.started},
        "causes": list(final.names) if final is not None else [],
        "fitted": final.display() if final is not None else {},
        "stderr_check": stderr_check,
        "candidates": [_candidate(f, base) for f in singles],
        "selection_path": [_candidate(f, base) for f in sel.selected],
        "confounded_with": confounded,
        "gain": gain(problem, base_err, final),
        "extended_set": extended,
    }


def _candidate(f: Fit, base: Fit) -> dict:
    """A fit as the result lists it: its parameters (display units), ΔBIC over the ``base`` model,
    χ²/dof, its errors after and held out."""
    name = " + ".join(f.names)
    params = {k: v["value"] for k, v in f.display().items()}
    stderr = {k: v["stderr"] for k, v in f.display().items()}
    return {"name": name, "params": params, "stderr": stderr, "units": {k: v["unit"] for k, v in f.display().items()},
            "score": f.bic, "delta_bic": base.bic - f.bic, "aic": f.aic, "chi2_per_dof": f.reduced_chi2,
            "error_after": f.error_after.get("error"), "held_out_error": f.cv_error, "at_bound": f.at_bound,
            "correlation": f.correlation,
            **({} if f.noise is None or base.noise is None else  # traverses: the evidence as independent samples
               {"delta_bic_independent": base.bic_independent - f.bic_independent})}


def _traverse_record(problem, base, final) -> dict:
    """Traverses: the noise model, the residual correlation of the verdict's model and the base
    model's, the wheel rates and the simulations run."""
    if problem.kind != "traverse":
        return {}
    verdict_model = final if final is not None else base
    return {"noise_model": (
                f"white measurement noise ({problem.noise_source}) plus an AR(1) drift per run and channel "
                "(a random walk for ρ → 1), ρ in [0, 0.99] and its variance by maximum likelihood for each "
                "model; ΔBIC from the profile likelihood, standard errors of the least squares under it"),
            "residual_correlation": {"of": " + ".join(verdict_model.names) or "base model",
                                     **problem.residual_correlation(verdict_model.noise)},
            "baseline_residual_correlation": problem.residual_correlation(base.noise),
            "wheel_rates": problem.wheel_rates, "measured_wheel_rates": problem.measured_rates(),
            "simulated_runs": problem.simulated_runs}


def _static_tests(problem, base_pred, base_err, final, final_pred) -> dict:
    """One-wheel data with static tests: the tests, their loads and SDs, and the model's static
    sinkage and its RMSE before and after (the loads the soil does not carry listed)."""
    st = getattr(problem, "static", None)
    if st is None:
        return {}
    out = {"tests": st["tests"], "loads_N": st["loads_N"].tolist(), "sigma_m": st["sigma_m"].tolist(),
           "residuals": int(np.isfinite(st["sinkage_m"]).sum())}
    after = (final_pred, final.error_after) if final is not None else (base_pred, base_err)
    for when, pr, err in (("before", base_pred, base_err), ("after", *after)):
        out.update({
            f"sinkage_rmse_{when}_m": err["static_sinkage_rmse_m"],
            f"model_sinkage_{when}_m": pr["static_sinkage_m"].tolist(),
            # loads the soil does not carry under the wheel (far off in the fit, out of the RMSE)
            f"loads_not_carried_{when}_N": [float(W) for W, h in zip(st["loads_N"], pr["static_sinkage_m"])
                                            if not np.isfinite(h)]})
    return {"static_tests": out}


def _sinkage_split(problem, base_pred, final_pred, soil_f, run_f) -> dict:
    """One-wheel data with measured sinkage: the sinkage split before and after the extension
    (``final_pred``, ``soil_f``, ``run_f``: its prediction, soil set and run overrides, or None)."""
    if problem.kind != "one_wheel" or "sinkage_m" not in problem.outputs:
        return {}
    split = {"before": problem.sinkage_split(problem.soil, pred=base_pred)}
    if final_pred is not None:
        split["after"] = problem.sinkage_split(soil_f, run_f, pred=final_pred)
    return {"sinkage_split": split}


def _floor(data, starts, options, say) -> dict:
    """The model family's floor from the data's soil set and the sets in ``starts``, without its
    row predictions."""
    say("model family's floor: each group fitted alone, every soil cause free")
    fl = model_family_floor(data, starts, options=options, progress=say)
    fl.pop("predictions")
    return fl
