"""The diagnosis as one procedure: compare → residuals → candidate causes → fit and select → extend →
measure the gain → report (the method and its decision rules: :mod:`moonraker_mj.diagnose`)."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from pathlib import Path

import numba
import numpy as np

from .._io import check_output_dir
from ..errors import MoonrakerError
from ..measured import OneWheelDataset, load_dataset, load_static_tests, select_rows
from ..parameters import load_soil, user_dir
from .catalogue import CATALOGUE, apply_causes
from .confounding import ambiguity, confounded_entries, identifiability, identifiability_record, verdict_words
from .extension import gain, write_extension
from .fitting import Fit, fit_causes, smoothness_check
from .floor import model_family_floor
from .priors import knowledge, knowledge_verdict, known_priors
from .problems import problem_for
from .record import command_line, data_notes, fit_record, provenance
from .report import write_report
from .residuals import residual_reading
from .search import MAX_PASSES, Selection, run_search, search_plan, stage_names, stages_for
from .selection import MAX_BEAM, cross_validate_fit, fit_singles, held_out_chi2, helps_held_out, within_noise
from .separation import separating_measurement
from .start import start_set


def diagnose(data, *, options=None, max_causes=None, write_set=True, set_dir=None, report_dir=None,
             progress=None, workers=None, beam=None, floor=False, static_tests=None, swap=None, exclude=(),
             start_from=None, prune=None, passes=None, select=None, screen=None, known=None) -> dict:
    """Run the whole procedure on a dataset (path or loaded); returns the JSON-able result.
    ``static_tests``: a file of the wheel pushed straight down (:func:`measured.load_static_tests`)
    to fit with one-wheel data, in place of the dataset's own (its ``[static]`` file, the CMU
    folder's static file; None: those, fitted by default; False: none).
    The search (:mod:`.search`; None: the default for the data's kind, on one-wheel data the
    project's whole procedure, :data:`search.ONE_WHEEL_PLAN`; the options only make it cheaper):
    ``max_causes`` the most causes combined (None on one-wheel data: as many as the evidence
    supports); ``beam`` the cause sets of each size the forward search keeps (1: greedy;
    :func:`selection.forward_search`); ``swap``: swap causes of the final set for others while that
    lowers BIC and not the held-out error, where the set is still beyond noise
    (:func:`selection.swap_refine`; one-wheel data); ``prune``: drop each cause of the final set
    that, dropped, leaves a set not significantly worse (ΔBIC) or no worse held out
    (:func:`selection.prune`; one-wheel data); ``passes``: the most passes of these, each from the
    set the last left; ``screen=False`` (Python only): every candidate fitted to convergence and
    held out by folds fitted so, instead of screened (:mod:`.linearised`): the same search at
    several times the cost, what the CMU benchmark compares the default with.
    ``exclude``: catalogue names left out of the search (causes the data cannot have).
    ``start_from``: a previous diagnosis (its JSON file, or the result itself) whose causes and
    fitted values are refitted to these data from those values, and kept in place of the search's
    final set where that lowers BIC (:func:`start_set`): a diagnosis continued on more data
    (static tests added, more trials) need not rediscover its set along another path. Or a soil
    set (a name or a .toml path) to start from in place of the data's: where it is a fitted one
    (a soil fitted on another wheel's data) the search then fits first the causes of the wheel and
    its test (:func:`search.stages_for`), as it does where the data's own soil set is fitted.
    ``select``: the rows to diagnose, by their conditions (one-wheel data; e.g. ``"slip_angle_deg <=
    75"``: :func:`measured.select_rows`); the others are left out of the fit, the errors and the
    fitted set's domain, and counted (``selection`` in the result).
    ``known``: what the user knows, the priors of every fit (:func:`priors.known_priors`).
    ``floor``: also the model family's floor (:func:`model_family_floor`, one-wheel data), from the
    data's soil set and the extension, written or not."""
    t0, say = time.perf_counter(), progress or (lambda m: None)
    exclude = _checked_search(beam, max_causes, floor, swap, prune, passes, exclude)
    start_soil, start_from = _start_soil(start_from)
    data = _dataset(data, static_tests, floor, swap, prune, start_soil)
    data, selection = select_rows(data, select) if select else (data, None)
    problem = problem_for(data, options, workers)
    data = problem.data  # the rows the model solves (those beyond it left out and listed: data.excluded)
    problem.priors = known_priors(known, data, problem)  # what the user knows, as priors of every fit
    causes = _candidate_causes(problem, data, exclude)
    plan = search_plan(problem.kind, beam=beam, max_causes=max_causes, swap=swap, prune=prune, passes=passes,
                       stages=stages_for(problem, causes), screen=screen)
    problem.screening = plan.screen
    seed = start_set(start_from, problem, exclude, plan.max_causes) if start_from is not None else None
    _check_places(problem, data, report_dir, write_set, set_dir)
    say(_opening_line(problem, data, causes, plan, static_tests))
    base_pred = problem.predict(problem.soil)  # compare: the base model against the data
    base = fit_causes(problem, [])
    base_err = problem.errors(base_pred)
    with _kernel_threads(1 if problem.kind == "one_wheel" else None):  # candidate causes, fit and select
        singles = fit_singles(problem, causes, base, plan.beam, say)
        sel = run_search(problem, causes, singles, base, plan, seed, say, tick=say)
    if sel.started is not None:
        sel.started["source"] = str(start_from) if isinstance(start_from, (str, Path)) else None
    final = sel.final
    final_pred, soil_f, run_f = _final_prediction(problem, final)
    # one-wheel data: whether the standard errors rest on a smooth model (a traverse's would cost a fit)
    stderr_check = smoothness_check(problem, final) if final is not None and problem.kind == "one_wheel" else None
    cause, verdict = _verdict(base, final, sel.root)
    bins_before = problem.bins(base_pred)  # where the residuals sit, before and after
    bins_after = problem.bins(final_pred) if final_pred is not None else None
    ident, verdict = _identifiability(problem, final, singles, causes, cause, verdict, say)  # only these are named
    # extend, where that helps held out; the result with the gain
    command = command_line(data.path, plan, search_plan(problem.kind), select=select, exclude=exclude,
                           start_from=start_soil or start_from, static_tests=static_tests)
    extended = _extension(problem, data, final, run_f, base_err, base_pred, cause, verdict, set_dir,
                          provenance(data, command, selection, _empirical(final)), ident) if write_set else None
    result = _result(problem, data, base, base_err, singles, sel, cause, verdict, stderr_check, ident, extended,
                     bins_before, bins_after, plan, exclude)
    result.update(_records(problem, base, base_pred, base_err, final, final_pred, soil_f, run_f), selection=selection)
    if floor:  # from the data's soil set and the extension, written or not
        result["model_family_floor"] = _floor(data, [soil_f] if final is not None else [], options, say)
    result["wall_s"] = time.perf_counter() - t0
    if report_dir:  # report
        result["report"] = write_report(problem, result, base_pred, final_pred, report_dir,
                                        held_out=final.cv_pred if final is not None else None)
    return result


# --- the steps --------------------------------------------------------------------------------
@contextlib.contextmanager
def _kernel_threads(n):
    """The compiled kernel's threads set to ``n`` for the block (None: left as they are). A
    one-wheel diagnosis evaluates tens of rows at a time, too few to share between threads: on a
    busy 2-core machine two threads waiting for each other took three times the CPU time of one
    (104 s against 37 s for the CMU rows up to 75°)."""
    if n is None:
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(min(n, before))
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _identifiability(problem, final, singles, causes, cause, verdict, say):
    """What the data cannot tell apart after the ``final`` fit (:mod:`.confounding`): only the
    identifiable causes are named, with what would separate the others; which knowledge decided
    and which it contradicts (:mod:`.priors`). Returns (the result's ``confounded_with``,
    ``named``, ``identifiability`` and ``knowledge``; the verdict in those words)."""
    with _kernel_threads(1 if problem.kind == "one_wheel" else None):
        found = identifiability(problem, final, singles, causes, say)
        kn = knowledge(problem, final, singles, found, say)
        confounded = confounded_entries(problem, final, found, lambda a, b: separating_measurement(problem, a, b, say))
    record = {"confounded_with": confounded, **identifiability_record(found, cause), "knowledge": kn}
    return record, knowledge_verdict(verdict_words(final, found, verdict), kn)


def _opening_line(problem, data, causes, plan, static_tests) -> str:
    """What the diagnosis runs on: the rows, the candidate causes, the noise, the stages from a
    fitted soil, and the static tests fitted with the rows (the data's own by default: how to
    leave them out)."""
    line = (f"diagnose {data.name}: {problem.n_rows} {'rows' if problem.kind == 'one_wheel' else 'samples'}, "
            f"{len(causes)} candidate causes, noise {problem.noise_source}"
            + (f"; from the fitted soil {problem.soil.name}: the wheel's and the test's causes first" if plan.stages else ""))
    if getattr(data, "static", ()):
        line += (f"\n  with {len(data.static)} static tests (the wheel pushed straight down) as data, in every fold's "
                 "training data" + ("" if static_tests else "; --no-static-tests leaves them out"))
    elif static_tests is False:
        line += "\n  on the rows alone: the data's own static tests left out (--no-static-tests)"
    return line


def _checked_search(beam, max_causes, floor, swap, prune, passes, exclude) -> tuple:
    """The search's options checked before anything is read (None: the default); returns
    ``exclude`` as a tuple."""
    for name, v, hi, what in (("beam", beam, MAX_BEAM, "the cause sets kept per size"),
                              ("max_causes", max_causes, len(CATALOGUE), "the largest number of combined causes"),
                              ("passes", passes, MAX_PASSES, "the most passes of the search")):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= hi):
            raise MoonrakerError(f"{name} = {v!r}: {what} must be a whole number in [1, {hi}]")
    for name, v in (("floor", floor), ("swap", swap), ("prune", prune)):
        if not (isinstance(v, bool) or (v is None and name != "floor")):
            raise MoonrakerError(f"{name} = {v!r}: must be true or false")
    exclude = () if exclude is None else (exclude,) if isinstance(exclude, str) else tuple(exclude)
    unknown = [n for n in exclude if not isinstance(n, str) or n not in CATALOGUE]
    if unknown:
        raise MoonrakerError(f"exclude: {unknown[0]!r} is not a cause of the catalogue ({', '.join(CATALOGUE)})")
    return exclude


def _start_soil(start_from):
    """(the soil set to start from, the previous diagnosis to start from), one of them None:
    ``start_from`` is a soil set where it is a path ending in .toml or a name that is no file (a
    set name), else a diagnosis (its JSON file, or the result) or None."""
    if isinstance(start_from, (str, Path)):
        text = str(start_from)
        if text.endswith(".toml") or (not text.endswith(".json") and not Path(text).exists()):
            return load_soil(text).meta.path if text.endswith(".toml") else load_soil(text).name, None
    return None, start_from


def _dataset(data, static_tests, floor, swap, prune, start_soil=None):
    """The dataset read (a path) with its ``static_tests`` file (False: without static tests) and,
    where given, the soil set ``start_soil`` in place of its own; refused where a one-wheel option
    is given for traverses."""
    if isinstance(data, (str, Path)):
        data = load_dataset(data)
    if static_tests is not None and not isinstance(data, OneWheelDataset):
        flag = "--no-static-tests" if static_tests is False else "--static-tests"
        raise MoonrakerError(f"{data.name}: static tests ({flag}) go with one-wheel data (NAME.csv + NAME.toml, the "
                             "CMU folder), not traverses or tables of runs")
    if static_tests is False:  # the data's own static tests left out
        data = dataclasses.replace(data, static=())
    elif static_tests is not None:
        data = dataclasses.replace(data, static=load_static_tests(static_tests, data.wheel))
    if floor and not isinstance(data, OneWheelDataset):
        raise MoonrakerError(f"{data.name}: the model family's floor (--floor) is for one-wheel data, not traverses")
    for name, flag, v in (("swap refinement", "--swap", swap), ("backward check", "--prune", prune)):
        if v and not isinstance(data, OneWheelDataset):
            raise MoonrakerError(f"{data.name}: the {name} ({flag}) is for one-wheel data, not traverses "
                                 "(each of its fits would simulate every run many times)")
    if start_soil is not None:
        data = dataclasses.replace(data, soil=start_soil)
    return data


def _check_places(problem, data, report_dir, write_set, set_dir) -> None:
    """Refuse now, not after minutes of fitting: too few groups to hold one out, a report folder
    or a sets folder that cannot be written."""
    label, groups = problem.groups
    n_groups = len(np.unique(groups))
    need = getattr(problem, "min_measurements", 5)  # a summary table: two runs, one fitted, one held out
    if n_groups < 2 or problem.n_rows < need:
        raise MoonrakerError(f"{data.name}: the diagnosis needs at least {need} measurements in at least two "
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


def _final_prediction(problem, final):
    """The final set's prediction, soil set and run overrides (None each without one); its errors
    and held-out errors kept on it."""
    if final is None:
        return None, None, None
    soil_f, run_f = apply_causes(problem.soil, list(final.causes), final.values)
    final_pred = problem.predict(soil_f, run_f)
    final.error_after = problem.errors(final_pred)
    if final.cv_error is None or final.cv_quick:  # the search's quick folds: now fitted to convergence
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


def _extension(problem, data, final, run_f, base_err, base_pred, cause, verdict, set_dir, origin, ident):
    """The final set written as fitted sets where it helps on held-out data (a lower held-out
    force error, or, for a cause that moves no force such as the sinkage gauge's offset, the same
    one with a lower held-out χ²); None where it does not. The sets carry the verdict and the
    data's range: an unexplained residual makes them the catalogue's best approximation, not an
    explanation, and beyond the range they extrapolate; ``origin``: where they come from
    (:func:`record.provenance`); ``ident``: what the data cannot tell the set's causes from
    (:func:`_identifiability`), said among its warnings (:func:`confounding.ambiguity`)."""
    base_cv_err = base_err  # nothing fitted: held out = overall
    improves = final is not None and final.cv_error is not None and \
        helps_held_out(final, base_cv_err["error"], held_out_chi2(problem, base_pred))
    if not improves:  # an extension that does not help on held-out data is not written
        return None
    record = fit_record(cause, verdict, final, base_cv_err["error"], data, run_f, origin,
                        ambiguity(ident["confounded_with"]))
    return write_extension(problem, final, data, set_dir, record=record)


def _empirical(final) -> tuple:
    """The final set's causes whose laws are empirical (fitted to the CMU data's wheel and rig:
    "empirical" in the catalogue's words)."""
    return tuple(c.name for c in final.causes if "empirical" in c.description) if final is not None else ()


def _result(problem, data, base, base_err, singles, sel: Selection, cause, verdict, stderr_check, ident,
            extended, bins_before, bins_after, plan, exclude) -> dict:
    """The result's main part: the data, the base model, where it is wrong, the verdict, the
    search, the candidates and the selection path, what the data cannot tell apart (``ident``:
    :func:`_identifiability`), the gain and the extension."""
    final = sel.final
    return {
        "dataset": data.name, "kind": problem.kind, "rows": problem.n_rows, "noise": problem.noise_source,
        "soil": problem.soil.name, "options": problem.options,
        "baseline_error": base_err, "baseline_chi2_per_point": base.chi2 / max(base.n, 1),
        "baseline_bic": base.bic, "residuals_by_bin": bins_before,
        "residuals_by_bin_after": bins_after, "where": residual_reading(bins_before, bins_after),
        "cause": cause, "verdict": verdict,
        "search": {"beam": plan.beam, "max_causes": plan.max_causes, "swap": plan.swap, "swaps": sel.swaps,
                   "prune": plan.prune, "pruned": sel.pruned, "passes": plan.passes, "passes_made": sel.passes,
                   "stages": stage_names(plan), "screen": plan.screen, "excluded": sorted(exclude),
                   "start_from": sel.started},
        "causes": list(final.names) if final is not None else [],
        "fitted": final.display() if final is not None else {},
        "stderr_check": stderr_check,
        "candidates": [_candidate(f, base) for f in singles],
        "selection_path": [_candidate(f, base) for f in sel.selected],
        **ident,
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
            "correlation": f.correlation, "screened": f.screened or None,
            **({} if f.predicted_delta_bic is None else {"delta_bic_predicted": f.predicted_delta_bic}),
            **({} if f.noise is None or base.noise is None else  # traverses: the evidence as independent samples
               {"delta_bic_independent": base.bic_independent - f.bic_independent})}


def _records(problem, base, base_pred, base_err, final, final_pred, soil_f, run_f) -> dict:
    """The result's parts for the data: the reader's warnings and the rows it left out or merged
    (:func:`record.data_notes`), a traverse's noise record, the static tests, the sinkage split
    (:func:`_traverse_record`, :func:`_static_tests`, :func:`_sinkage_split`); a table of runs',
    the simulations run (its cost, free of the machine's load)."""
    return {**data_notes(problem.data), **_traverse_record(problem, base, final), **_static_tests(problem, base_pred, base_err, final, final_pred),
            **_sinkage_split(problem, base_pred, final_pred, soil_f, run_f),
            **({"simulated_runs": problem.simulated_runs} if problem.kind == "summary" else {})}


def _traverse_record(problem, base, final) -> dict:
    """Traverses: the noise model, the residual correlation of the verdict's model and the base
    model's, the wheel rates and the simulations run."""
    if problem.kind != "traverse":
        return {}
    verdict_model = final if final is not None else base
    return {"noise_model": (
                f"white measurement noise ({problem.noise_source}) plus an AR(1) drift per run and channel "
                "(a random walk for ρ → 1), ρ in [0, 0.99] and its variance by maximum likelihood for each "
                "model; the causes fitted by that likelihood (least squares of the whitened residuals, the "
                "noise re-estimated between fits), ΔBIC from its profile, standard errors of the generalised "
                "least squares"),
            "residual_correlation": {"of": " + ".join(verdict_model.names) or "base model",
                                     **problem.residual_correlation(verdict_model.noise)},
            "baseline_residual_correlation": problem.residual_correlation(base.noise),
            "wheel_rates": problem.wheel_rates, "measured_wheel_rates": problem.measured_rates(),
            "not_fitted": problem.not_fitted, "simulated_runs": problem.simulated_runs}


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
