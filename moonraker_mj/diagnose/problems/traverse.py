"""The traverse problem: each measured run through the co-simulation, its residuals in x, y and yaw
at the measured times, their correlated-noise likelihood and the thesis's side-slip error."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ...batch import run_batch
from ...errors import MoonrakerError, SoilCannotCarry
from ...forcetable import build_force_table
from ...forcetable.build import default_grid_for
from ...measured import TraverseDataset, rate_profile
from ...parameters import ParameterSet, load_rover, load_soil, load_wheel
from ...sim import RunConfig, open_loop_rate, rover_slip_radius, scaled_rover, setup_overrides
from ...terramechanics import WheelSoilModel
from ...terramechanics.options import resolve_options
from ..catalogue import Cause, has_range
from ..noise import fit_series, whiten_series
from ..residuals import traverse_bins
from .common import FAR_OFF, dataset_options

PREDICTIONS_KEPT = 512          # traverse predictions a problem keeps for reuse (the most recent; 14 kB
                               # each for four runs of 30 s: a screening of every cause fits in it)
CHANNELS = ("x", "y", "yaw")    # a traverse's residual channels, in the order of its residuals
TABLES_KEPT = 64                # force tables a problem keeps (one per soil variant and load range)


class TraverseProblem:
    """Residuals of a traverse dataset: simulated against measured x, y, yaw at the measured times."""

    kind = "traverse"

    def __init__(self, data: TraverseDataset, options=None, position_sigma=0.003, yaw_sigma_deg=0.3, workers=None):
        self.data = data
        self.soil = load_soil(data.soil)
        self.rover = load_rover(data.rover)
        self._rover_ref = _set_reference(self.rover, load_rover)
        self.options = resolve_options(options) if options else dataset_options(data, self.soil)
        self.sig_pos, self.sig_yaw = position_sigma, math.radians(yaw_sigma_deg)
        self.workers = workers
        self.n_rows = sum(len(r.t) for r in data.runs)
        self.groups = ("run", np.concatenate([np.full(len(r.t), i) for i, r in enumerate(data.runs)]))
        self.noise_source = f"assumed ({position_sigma * 1e3:g} mm, {yaw_sigma_deg:g} deg)"
        k = sum(r.omega is not None for r in data.runs)
        self.wheel_rates = (f"measured (omega_<i>_rad_s), replayed in {k} of {len(data.runs)} runs" if k else
                            "commanded (the manifest's speed_m_s or wheel_rate_rad_s; no omega_<i>_rad_s columns)")
        self._tables = {}
        self._predictions = {}  # (soil content, run overrides) -> predict()'s list, most recent last
        self.simulated_runs = 0  # simulations run so far (a prediction found again runs none)
        # the causes the screening set aside, the runs unable to move them (name, reason, information)
        self.not_fitted = []

    def table(self, soil, mass_scale=1.0):
        """The force table of ``soil`` over the load range of the rover as simulated: a lighter
        rover (cause rover_weight) uses the rover's, a heavier one its own, the load axis
        stretched with the mass, so that no lookup is clipped and a prediction does not jump with
        the mass. (A table per 0.1 step of the scale made the model jump between 1 and 1.0001:
        the derivative at the base model, and a Gauss–Newton step with it, came out wrong.)"""
        bucket = 1.0 if mass_scale <= 1.0 else round(float(mass_scale), 6)
        key = (soil.content_hash, bucket)
        if key not in self._tables:
            model = WheelSoilModel(soil, self.rover.values.wheel_set, self.options)
            grid, nominal = default_grid_for(model, scaled_rover(self.rover, bucket))
            self._tables[key] = build_force_table(model, grid, progress=False)
            if len(self._tables) > TABLES_KEPT:
                self._tables.pop(next(iter(self._tables)))
        return self._tables[key]

    def configs(self, soil, run=None):
        """One run configuration per measured run, with ``soil`` and the run overrides ``run``."""
        run = run or {}
        cfgs = []
        for r in self.data.runs:
            T = float(r.t[-1]) + 0.05
            # measured wheel rates, where the run has them, are replayed instead of the commanded rate
            prof = None if r.omega is None else rate_profile(r.t, r.omega)
            cfgs.append(RunConfig(
                slope_deg=r.slope_deg, heading_deg=r.heading_deg,
                speed=r.speed if r.speed is not None else 0.03, wheel_rate=r.wheel_rate, duration=T,
                soil=soil, rover=self._rover_ref, model=self.options, record_hz=50.0, wheel_rate_profile=prof,
                **setup_overrides(run)))
        return cfgs

    def measured_rates(self) -> list:
        """Per run with logged wheel rates: their mean against the commanded open-loop rate (a
        wheel-speed bias measured directly) and the left − right difference (a steering imbalance)."""
        r_e = rover_slip_radius(self.data.rover)
        out = []
        for r, cfg in zip(self.data.runs, self.configs(self.soil)):
            if r.omega is None:
                continue
            mean = float(np.mean(r.omega))
            cmd = open_loop_rate(cfg, r_e)
            left, right = float(np.mean(r.omega[:, :2])), float(np.mean(r.omega[:, 2:]))
            out.append({"run": Path(r.file).name, "commanded_rad_s": cmd, "measured_mean_rad_s": mean,
                        "measured_over_commanded": mean / cmd,
                        "left_minus_right_over_mean": (left - right) / mean if mean else 0.0})
        return out

    def predict(self, soil, run=None):
        """Simulated x, y, yaw at the measured times, per run (None where a run could not be
        simulated). The simulations are deterministic, so a prediction already made for the
        same soil values and run overrides is returned again instead of simulated twice: the
        search meets the same model often (the base model at the start of every cause's fit,
        each fit's optimum again for its error and its held-out folds)."""
        key = _prediction_key(soil, run)
        if key in self._predictions:
            self._predictions[key] = self._predictions.pop(key)  # most recently used last
            return list(self._predictions[key])
        out = self._simulate(soil, run, self._table_or_none(soil, run))
        self._keep(key, out)
        return list(out)

    def prefetch(self, models) -> None:
        """Simulate every model (soil, run overrides) of ``models`` not predicted yet, so that
        :meth:`predict` finds it: the batch runner simulates each model's runs while a second
        thread builds the force tables of the models after it, so the table builds of a
        screening (one per soil variant) overlap its simulations instead of adding to them."""
        todo = {}
        for soil, run in models:
            key = _prediction_key(soil, run)
            if key not in self._predictions:
                todo.setdefault(key, (soil, run))
        if not todo:
            return
        with ThreadPoolExecutor(max_workers=1) as builder:
            tables = {key: builder.submit(self._table_or_none, soil, run) for key, (soil, run) in todo.items()}
            for key, (soil, run) in todo.items():
                self._keep(key, self._simulate(soil, run, tables[key].result()))

    def _keep(self, key, out) -> None:
        self._predictions[key] = out
        while len(self._predictions) > PREDICTIONS_KEPT:
            self._predictions.pop(next(iter(self._predictions)))

    def _table_or_none(self, soil, run):
        """The force table for a model, or None where its soil cannot carry the rover."""
        try:
            return self.table(soil, (run or {}).get("mass_scale", 1.0))
        except SoilCannotCarry:  # this variant of the soil cannot carry the rover: far off
            return None

    def _simulate(self, soil, run, table):
        cfgs = self.configs(soil, run)
        if table is None:
            return [None] * len(cfgs)
        results = run_batch(cfgs, workers=self.workers, progress=False, tables=[table] * len(cfgs))
        self.simulated_runs += len(cfgs)
        out = []
        for r, res in zip(self.data.runs, results):
            t = res.column("time_s")
            if len(t) < 2:
                out.append(None)
                continue
            x = np.interp(r.t, t, res.column("x_m"), right=np.nan)
            y = np.interp(r.t, t, res.column("y_m"), right=np.nan)
            yaw = np.interp(r.t, t, np.unwrap(res.column("yaw_rad")), right=np.nan)
            out.append({"x": x, "y": y, "yaw": yaw, "status": res.summary["status"]})
        return out

    def _runs_in(self, pred, mask):
        """(measured run, its prediction) of each run with a sample in ``mask`` (every run without)."""
        for i, (r, p) in enumerate(zip(self.data.runs, pred)):
            if mask is None or np.any(mask[self.groups[1] == i]):
                yield r, p

    def residuals(self, pred, mask=None):
        """(simulated − measured)/σ of x, y and yaw per run (``mask``: the runs with a sample in
        it); ``FAR_OFF`` where a run was not simulated or not reached."""
        parts = []
        for r, p in self._runs_in(pred, mask):
            if p is None:
                parts.append(np.full(3 * len(r.t), FAR_OFF))
                continue
            res = np.concatenate([(p["x"] - r.x) / self.sig_pos, (p["y"] - r.y) / self.sig_pos,
                                  (p["yaw"] - np.unwrap(r.yaw)) / self.sig_yaw])
            parts.append(np.where(np.isfinite(res), res, FAR_OFF))
        return np.concatenate(parts)

    def blocks(self, mask=None):
        """The series of the residual vector :meth:`residuals` gives with ``mask``: per run (with
        a sample in ``mask``; every run without) and channel (x, y, yaw) its run index, channel and
        slice."""
        out, i = [], 0
        for k, r in enumerate(self.data.runs):
            if mask is not None and not np.any(mask[self.groups[1] == k]):
                continue
            n = len(r.t)
            for ch in CHANNELS:
                out.append((k, ch, slice(i, i + n)))
                i += n
        return out

    def noise_fit(self, r, mask=None) -> dict:
        """The correlated-noise likelihood of the residual vector ``r`` (in σ; :meth:`residuals`
        with ``mask``): per run and channel white measurement noise plus an AR(1) drift, each
        model with its own noise (:func:`moonraker_mj.diagnose.noise.fit_series`, which says why)."""
        return fit_series(r, self.blocks(mask), FAR_OFF)

    def whiten(self, R, noise, mask=None) -> np.ndarray:
        """``R`` (the residuals of :meth:`residuals` with ``mask``, or their Jacobian) whitened by
        the noise parameters of ``noise`` (a :meth:`noise_fit` result with the same ``mask``): for
        those parameters Σ w² + Σ ln F is −2 ln L, so least squares of the whitened residuals is
        the likelihood's maximum (:func:`moonraker_mj.diagnose.noise.whiten_series`)."""
        return whiten_series(R, self.blocks(mask), noise)

    def residual_correlation(self, noise) -> dict:
        """The noise of a :meth:`noise_fit` per channel, a list over runs each: ``lag1`` the
        lag-1 correlation the fitted noise implies, ``lag1_sample`` the residuals' own lag-1
        autocorrelation (bounded to [0, 0.99]), ``drift_rho`` and ``drift_q`` (σ² a sample) the
        drift's AR(1) coefficient and innovation variance."""
        out = {"runs": [Path(r.file).name for r in self.data.runs]}
        for ch in CHANNELS:
            ss = [s for s in noise["series"] if s["channel"] == ch]
            out[ch] = {"lag1": [s["lag1"] for s in ss], "lag1_sample": [s["lag1_sample"] for s in ss],
                       "drift_rho": [s["rho"] for s in ss], "drift_q": [s["q"] for s in ss]}
        return out

    def errors(self, pred, mask=None):
        """The thesis's metric per run: |side slip sim − side slip test| / distance, and its mean."""
        per_run = []
        for r, p in self._runs_in(pred, mask):
            dist = float(np.sum(np.hypot(np.diff(r.x), np.diff(r.y))))
            if p is None or not np.isfinite(p["y"][-1]):
                per_run.append(1.0)
                continue
            per_run.append(abs((p["y"][-1] - p["y"][0]) - (r.y[-1] - r.y[0])) / max(dist, 1e-9))
        return {"side_slip_error_over_distance": per_run, "error": float(np.mean(per_run)),
                "model_error": float(np.mean(per_run))}

    def applicable(self, cause: Cause) -> bool:
        """Whether these runs can show ``cause``: it applies to traverses, the rover's wheels have
        grousers for their cause, speeds differ for the speed dependence, its parameters have room."""
        if cause.name == "grouser_effectiveness":
            return load_wheel(self.rover.values.wheel_set).values.grouser_count > 0
        if cause.name == "speed_dependence":
            speeds = {r.speed or r.wheel_rate for r in self.data.runs}
            return len(speeds) > 1
        return "traverse" in cause.applies and has_range(cause, self.soil)

    def bins(self, pred):
        """Where the residuals sit, per run and third of the run (:func:`residuals.traverse_bins`)."""
        return traverse_bins(self.data, self.sig_pos, pred)


def _prediction_key(soil, run):
    """What a prediction depends on: the soil's values and the run overrides."""
    return soil.content_hash, tuple(sorted((k, float(v)) for k, v in (run or {}).items()))


def _set_reference(pset: ParameterSet, loader):
    """How a run config names a loaded set: its name when that finds the same set, else its file."""
    try:
        if loader(pset.name).content_hash == pset.content_hash:
            return pset.name
    except MoonrakerError:
        pass
    return pset.meta.path or pset.name
