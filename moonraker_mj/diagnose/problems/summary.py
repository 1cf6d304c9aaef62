"""The summary problem: a table of runs (slope, heading, speed, duration and the measured side slip
or drift angle, :mod:`moonraker_mj.measured.summary`) through the co-simulation, one residual per
run and outcome; the thesis's side-slip error; and the run that would separate two explanations.

So few numbers cannot tell many causes apart: with one outcome per run, any one-parameter cause
that moves the side slip can meet two runs, and the causes that do are reported as confounded,
each with the run (slope, heading) where their fitted predictions differ most."""

from __future__ import annotations

import math

import numpy as np

from ...batch import run_batch
from ...errors import SoilCannotCarry
from ...measured import SummaryDataset
from ...parameters import load_rover, load_soil, load_wheel
from ...sim import RunConfig, prepare, setup_overrides
from ...terramechanics.options import resolve_options
from ..catalogue import Cause, apply_causes, has_range
from .common import FAR_OFF, dataset_options

# the uncertainty assumed where a table gives none: 1 % of the distance, 0.5° of drift
ASSUMED_SIDE_SLIP_SD = 0.01
ASSUMED_DRIFT_SD_DEG = 0.5
PREDICTIONS_KEPT = 64           # predictions a problem keeps for reuse (the most recent)
# the runs a separating run is chosen from: slopes × headings at the data's median speed and duration
SEPARATING_SLOPES_DEG = (5.0, 10.0, 20.0, 30.0)
SEPARATING_HEADINGS_DEG = (0.0, 15.0, 30.0)
OUTCOMES = (("side_slip", "side_slip_sd", "side_slip_pct", 100.0), ("drift_angle_deg", "drift_angle_sd_deg",
                                                                    "drift_angle_deg", 1.0))


class SummaryProblem:
    """Residuals of a summary table: each run simulated, its side slip (share of the distance) and
    drift angle against the measured ones in units of their SD."""

    kind = "summary"
    min_measurements = 2        # a run to fit, a run to hold out (the procedure's default needs 5)

    def __init__(self, data: SummaryDataset, options=None, workers=None):
        self.data = data
        self.soil = load_soil(data.soil)
        self.rover = load_rover(data.rover)
        self.options = resolve_options(options) if options else dataset_options(data, self.soil)
        self.workers = workers
        self.n_rows = len(data.runs)
        self.groups = ("run", np.arange(self.n_rows))
        self.sigma = {key: np.array([_sd(r, key, sd_key) for r in data.runs]) for key, sd_key, _, _ in OUTCOMES}
        given = [label for key, _, label, _ in OUTCOMES if any(getattr(r, key) is not None for r in data.runs)]
        assumed = [label for label in given if label in data.assumed_sd]
        self.noise_source = ("measured" if not assumed else
                             f"assumed for {', '.join(assumed)} (1 % of the distance, 0.5°: the table gives no SD)"
                             if len(assumed) < len(given) else "assumed (1 % of the distance, 0.5°)")
        self._predictions = {}
        self._tables = {}
        self.simulated_runs = 0

    def configs(self, soil, run=None, conditions=None):
        """One run configuration per run of the table (or per (slope, heading, speed, duration) of
        ``conditions``), with ``soil`` and the run overrides ``run``."""
        conditions = conditions or [(r.slope_deg, r.heading_deg, r.speed, r.duration) for r in self.data.runs]
        return [RunConfig(slope_deg=a, heading_deg=h, speed=v, duration=T, soil=soil, rover=self.data.rover,
                          model=self.options, record_hz=10.0, **setup_overrides(run or {}))
                for a, h, v, T in conditions]

    def predict(self, soil, run=None, conditions=None):
        """Each run's simulated side slip (share of the distance), drift angle [deg] and status
        (None where it could not be simulated); a prediction made before for the same soil values
        and run overrides is returned again (the simulations are deterministic)."""
        key = (soil.content_hash, tuple(sorted((k, float(v)) for k, v in (run or {}).items())),
               tuple(conditions or ()))
        if key not in self._predictions:
            self._predictions[key] = self._simulate(soil, run, conditions)
            while len(self._predictions) > PREDICTIONS_KEPT:
                self._predictions.pop(next(iter(self._predictions)))
        return list(self._predictions[key])

    def _simulate(self, soil, run, conditions):
        cfgs = self.configs(soil, run, conditions)
        key = (soil.content_hash, cfgs[0].mass_scale)  # every run of a prediction shares its model and rover
        if key not in self._tables:
            try:
                # the latest soil's table alone, kept in memory: a soil value tried is not asked for again
                self._tables = {key: prepare(cfgs[0], progress=False, save_tables=False)[2]}
            except SoilCannotCarry:  # this variant of the soil cannot carry the rover: far off
                return [None] * len(cfgs)
        results = run_batch(cfgs, workers=self.workers, progress=False, tables=[self._tables[key]] * len(cfgs))
        self.simulated_runs += len(cfgs)
        out = []
        for res in results:
            s = res.summary
            ok = s.get("status") == "ok" and math.isfinite(s.get("side_slip_ratio", math.nan))
            out.append({"side_slip": float(s["side_slip_ratio"]), "drift_angle_deg": float(s["drift_angle_deg"]),
                        "status": s["status"]} if ok else None)
        return out

    def residuals(self, pred, mask=None):
        """(simulated − measured)/σ of each run's given outcomes (``mask``: some runs); ``FAR_OFF``
        where a run was not simulated."""
        parts = []
        for i, (r, p) in enumerate(zip(self.data.runs, pred)):
            if mask is not None and not mask[i]:
                continue
            for key, _, _, _ in OUTCOMES:
                m = getattr(r, key)
                if m is not None:
                    parts.append(FAR_OFF if p is None else (p[key] - m) / self.sigma[key][i])
        return np.asarray(parts, float)

    def run_rows(self, mask):
        """Which entries of :meth:`residuals` (all runs) belong to the runs ``mask``: each run's
        given outcomes, in the same order."""
        return np.array([bool(mask[i]) for i, r in enumerate(self.data.runs) for key, _, _, _ in OUTCOMES
                         if getattr(r, key) is not None], bool)

    def errors(self, pred, mask=None):
        """The thesis's metric per run, |side slip sim − test| / distance (where only the drift
        angle is given, |tan δ_sim − tan δ_test|, its equivalent over the distance along the axis),
        and its mean; 1 for a run not simulated."""
        per = []
        for i, (r, p) in enumerate(zip(self.data.runs, pred)):
            if mask is not None and not mask[i]:
                continue
            if p is None:
                per.append(1.0)
            elif r.side_slip is not None:
                per.append(abs(p["side_slip"] - r.side_slip))
            else:
                per.append(abs(math.tan(math.radians(p["drift_angle_deg"])) - math.tan(math.radians(r.drift_angle_deg))))
        return {"side_slip_error_over_distance": per, "error": float(np.mean(per)), "model_error": float(np.mean(per))}

    def applicable(self, cause: Cause) -> bool:
        """Whether these runs can show ``cause``: a traverse cause, grousers for their cause, more
        than one speed for the speed dependence, room for its parameters."""
        if "traverse" not in cause.applies:
            return False
        if cause.name == "grouser_effectiveness":
            return load_wheel(self.rover.values.wheel_set).values.grouser_count > 0
        if cause.name == "speed_dependence":
            return len({r.speed for r in self.data.runs}) > 1
        return has_range(cause, self.soil)

    def bins(self, pred):
        """Where the residuals sit: per slope, each outcome's mean and RMS in σ and in its unit
        (side slip in % of the distance, drift in degrees)."""
        slopes = np.array([r.slope_deg for r in self.data.runs])
        rows = []
        for a in np.unique(slopes):
            idx = np.flatnonzero(slopes == a)
            row = {"range": [float(a), float(a)], "n": int(idx.size), "label": f"{a:g}°",
                   "bogged": int(sum(pred[i] is None for i in idx))}
            for key, _, label, scale in OUTCOMES:
                e = [(pred[i][key] - getattr(self.data.runs[i], key), self.sigma[key][i]) for i in idx
                     if pred[i] is not None and getattr(self.data.runs[i], key) is not None]
                row[label] = None if not e else {
                    "mean_sigma": float(np.mean([d / s for d, s in e])),
                    "rms_sigma": float(np.sqrt(np.mean([(d / s) ** 2 for d, s in e]))),
                    "mean": float(scale * np.mean([d for d, _ in e])),
                    "rms": float(scale * np.sqrt(np.mean([d * d for d, _ in e]))),
                    "unit": "%" if scale == 100.0 else "deg"}
            rows.append(row)
        return {"slope_deg": rows}

    def separating_run(self, a, b) -> dict:
        """The run (slope, heading; the data's median speed and duration) where the side slips of
        the two fitted explanations ``a`` and ``b`` (fits) differ most, in units of the data's median
        side-slip SD: the run that would tell them apart."""
        speed = float(np.median([r.speed for r in self.data.runs]))
        T = float(np.median([r.duration for r in self.data.runs]))
        cond = [(s, h, speed, T) for s in SEPARATING_SLOPES_DEG for h in SEPARATING_HEADINGS_DEG]
        preds = [self.predict(*apply_causes(self.soil, list(f.causes), f.values), conditions=cond) for f in (a, b)]
        sd = float(np.median(self.sigma["side_slip"]))
        diffs = [abs(pa["side_slip"] - pb["side_slip"]) / sd if pa is not None and pb is not None else 0.0
                 for pa, pb in zip(*preds)]
        k = int(np.argmax(diffs))
        return {"measure": f"side slip of a {T:g} s run at {speed:g} m/s", "slope_deg": cond[k][0],
                "heading_deg": cond[k][1], "difference_sigma": float(diffs[k]),
                "side_slips_pct": [100.0 * p[k]["side_slip"] if p[k] is not None else None for p in preds]}


def _sd(run, key, sd_key) -> float:
    """A run's SD of an outcome: measured, else the assumed one (the drift angle's in degrees)."""
    v = getattr(run, sd_key)
    if v is not None:
        return float(v)
    return ASSUMED_SIDE_SLIP_SD if key == "side_slip" else ASSUMED_DRIFT_SD_DEG
