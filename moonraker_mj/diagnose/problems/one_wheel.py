"""The one-wheel problem: a testbed's rows through the wheel–soil model, their residuals against
the measurement noise and their physical errors."""

from __future__ import annotations

import numpy as np

from ...measured import OneWheelDataset
from ...measured.one_wheel import leave_out_of_domain
from ...parameters import ParameterSet, load_soil
from ...terramechanics import WheelSoilModel
from ...terramechanics.kernel import H_MAX_FRACTION as K_H_MAX_FRACTION
from ...terramechanics.kinematics import V_EPS
from ...terramechanics.loading import rig_load_law
from ...terramechanics.options import resolve_options
from ...variants import soil_variant
from ..catalogue import GEOMETRY_CAUSES, Cause, has_range, rig_of, sinkage_offset_of, wheel_of
from ..residuals import one_wheel_bins
from .common import FAR_OFF, dataset_options
from .force_split import force_split_of
from .sinkage_split import sinkage_split_of
from .static_block import STATIC_NODES, static_block, static_residuals, static_sinkage_rmse

# regularising speed of a one-wheel diagnosis, as a share of the data's median travel speed
DATA_V_EPS_SHARE = 1e-3


def measurement_noise(data: OneWheelDataset, outputs) -> tuple[dict, str]:
    """σ of each output (and of the measured load, where its SD is given: data for the rig's load
    law, cause ``rig_load``) and how it was found: the measured SDs floored at half their median
    (a 3-trial SD can be accidentally tiny), else 2 % of the load (moments × the radius) and
    0.5 mm of sinkage."""
    W = data.load
    r = data.wheel.values.r
    sigma = {}
    for k in outputs:
        default = {"sinkage_m": np.full_like(W, 5e-4)}.get(k, 0.02 * W * (r if k.endswith("Nm") else 1.0))
        sd = data.sd.get(k)
        if sd is None:
            sigma[k] = default
        else:  # measured SDs, floored (a 3-trial SD can be accidentally tiny)
            sigma[k] = np.maximum(sd, 0.5 * np.median(sd[sd > 0]) if np.any(sd > 0) else default)
    # the measured load's SD, floored alike: data for the rig's load law (cause rig_load)
    sw = data.sd.get("load_N")
    if sw is not None and np.any(sw > 0):
        sigma["load_N"] = np.maximum(sw, 0.5 * np.median(sw[sw > 0]))
    assumed = [k for k in outputs if k not in data.sd or not np.any(data.sd[k] > 0)]
    source = ("assumed (2 % of the load, 0.5 mm)" if len(assumed) == len(outputs) else
              "measured" + (f" (assumed for {', '.join(assumed)}: no SD given above 0)" if assumed else ""))
    return sigma, source


class OneWheelProblem:
    """Residuals of a one-wheel dataset: (prediction − measurement)/σ for Fx, Fy (and sinkage,
    Fz, moments where measured)."""

    kind = "one_wheel"

    def __init__(self, data: OneWheelDataset, options=None):
        self.soil = load_soil(data.soil)
        self.options = resolve_options(options) if options else dataset_options(data, self.soil)
        # the rows these options solve: beyond them (a sinkage past the options' limit) a row is
        # left out of the fit and the error, and listed (data.excluded); the reader left out those
        # beyond the dataset's own options
        self.data = data = leave_out_of_domain(data, WheelSoilModel(self.soil, data.wheel, self.options))
        self.outputs = [k for k in ("Fx_N", "Fy_N", "sinkage_m", "Mx_Nm", "My_Nm", "Mz_Nm") if k in data.outputs]
        self.sigma, self.noise_source = measurement_noise(data, self.outputs)
        self.n_rows = len(data)
        self.groups = self._cv_groups()
        # steady-state rows need no regularisation at the simulator's scale (v_ε = 2 mm/s, the
        # standstill band 6 mm/s): a testbed's speed components can be smaller (the CMU wheel
        # locked at β = 75° moves 2.6 mm/s forward, and with the simulator's v_ε was taken as 60 %
        # at rest: Fx +8.8 N instead of the locked wheel's −19.9 N). Regularise only far below
        # the data's speeds.
        moving = data.speed[data.speed > 0] if data.speed is not None else np.empty(0)
        self.v_eps = DATA_V_EPS_SHARE * float(np.median(moving)) if moving.size else V_EPS
        # where a fit of a data-scaled cause parameter starts: the rig's load at the median load
        self.start_values = {"rig_load_N": float(np.median(data.load))}
        self.static = static_block(data)

    def _cv_groups(self):
        """The held-out groups: slip angles where there are three or more, else loads, else five
        interleaved folds of the conditions."""
        b = np.round(np.degrees(self.data.beta), 0)
        if len(np.unique(b)) >= 3:
            return "slip angle", b
        w = np.round(self.data.load / max(np.median(self.data.load), 1e-9), 1)
        if len(np.unique(w)) >= 3:
            return "load", w
        return "condition", np.arange(self.n_rows) % 5

    def predict(self, soil: ParameterSet, run=None):
        """The model at every row: the velocity form where travel and rim speeds are known (it
        keeps vy/ω, which eq 10's slip loses at large slip angles), else the slip form. The load
        is each row's measured load, or with the cause ``rig_load`` (run overrides rig_load_N,
        rig_stiffness) the rig's (:func:`rig_load_law`), solved with the sinkage it causes and
        returned as ``load_N``. The sinkage is the gauge's reading: the wheel's + its zero error
        (cause ``sinkage_offset``)."""
        m = self.model(soil, run)
        rig = rig_of(run)
        if rig is not None:
            # the kernel solves the sinkage under the rig's law, from the last prediction's
            # sinkage (a fit's next step is close to it)
            W0, k = rig
            res = self.evaluate(m, W=np.full(self.n_rows, W0), load_stiffness=k,
                                h_guess=getattr(self, "_rig_sinkage", None), slip_ref=self.slip_reference(m, run))
            self._rig_sinkage = res.sinkage_m
            W = self.load_at(res.sinkage_m, run)
        else:
            W, res = None, self.evaluate(m, W=self.data.load, slip_ref=self.slip_reference(m, run))
        out = {"Fx_N": res.Fx, "Fy_N": res.Fy, "sinkage_m": res.sinkage_m + sinkage_offset_of(run), "Mx_Nm": res.Mx,
               "My_Nm": res.My, "Mz_Nm": res.Mz, "status": res.status}
        if W is not None:
            out["load_N"] = W
        if self.static is not None:  # the wheel pushed straight down (NaN: a load the soil does not carry)
            out["static_sinkage_m"] = self._static_sinkages(m)
            out["static_sinkage_limit_m"] = m.wheel.values.r * K_H_MAX_FRACTION
        return out

    def _static_sinkages(self, m: WheelSoilModel):
        """The model's static sinkage at the static block's loads, kept while what it depends on
        (the pressure–sinkage law and the wheel) stays the same."""
        key = (m.params.k, m.params.n, m.wheel.values.r, m.wheel.values.b)  # all it depends on
        if getattr(self, "_static_key", None) != key:
            self._static_key = key
            self._static_pred = m.static_sinkages(self.static["loads_N"], STATIC_NODES)[0]
        return self._static_pred

    def model(self, soil: ParameterSet, run=None):
        """The wheel–soil model of the rows, its wheel with the wheel causes' factors in ``run``
        (:func:`~..catalogue.wheel_of`: radius, width, slip radius). The kinematics stay as
        measured: the rows' slip (referred to the radius :meth:`slip_reference` gives), travel
        speed and rim speed rω (so the spin is rim speed over the radius of the model's wheel)."""
        return WheelSoilModel(soil, wheel_of(self.data.wheel, run), self.options)

    @staticmethod
    def slip_reference(m: WheelSoilModel, run=None) -> float:
        """The radius the rows' slip ratio refers to [m]: the model's slip radius, without the
        factor of the cause ``slip_radius`` (the slip was measured with the wheel's own radius)."""
        return m.slip_radius / float((run or {}).get("slip_radius_scale", 1.0))

    def evaluate(self, m: WheelSoilModel, *, W=None, h=None, h_guess=None, load_stiffness=0.0, slip_ref=None):
        """The model at every row at the given load (sinkage solved, from ``h_guess`` where
        given; with ``load_stiffness`` k the load W − k h of :meth:`WheelSoilModel.at_load`) or
        the given sinkage. The velocity form where the rows' speeds say more than their slip, or
        where the model's slip radius is not the one the slip refers to (``slip_ref``, default the
        model's): the spin then follows from the slip with ``slip_ref`` (at the rows' speed, or
        a unit speed: the model is rate-independent without a speed dependence)."""
        d = self.data
        ref = m.slip_radius if slip_ref is None else slip_ref
        if (d.speed is not None and (d.rim_speed is not None or m.soil.values.k_speed != 0.0)) or ref != m.slip_radius:
            V = d.speed if d.speed is not None else np.ones(self.n_rows)
            vx, vy = V * np.cos(d.beta), V * np.sin(d.beta)
            if d.rim_speed is not None:
                om = d.rim_speed / m.wheel.values.r
            else:
                om = np.where(d.slip >= 0, vx / (ref * np.maximum(1 - d.slip, 1e-9)), vx * (1 + d.slip) / ref)
            return m.at_velocity(vx, vy, om, W=W, h=h, v_eps=self.v_eps if d.speed is not None else DATA_V_EPS_SHARE,
                                 h_guess=h_guess if h is None else None, load_stiffness=load_stiffness)[0]
        if h is None:
            return m.at_load(d.slip, d.beta, W, h_guess=h_guess, load_stiffness=load_stiffness)
        return m.at_sinkage(d.slip, d.beta, h)

    def at_measured_sinkage(self, soil: ParameterSet, run=None):
        """The model at the measured sinkage, with its pressure–sinkage modulus corrected row by
        row so that the measured sinkage carries the measured load: at a given sinkage every
        output is affine in a modulus factor f (σ ∝ f, τ = (c + σ tanφ)(1 − e^(−j/K)), the side
        wall and bulldozing do not depend on it), so two evaluations give each row's f and
        outputs exactly; f < 0 (the load carried even without the modulus) is floored at 0.
        The measured sinkage is the gauge's reading less its zero error (cause ``sinkage_offset``).
        Returns (model, h, the uncorrected result, ``at_f(name)`` → the corrected output)."""
        m = self.model(soil, run)
        h = np.clip(self.wheel_sinkage(run), 0.0, m.h_bound)
        ref = self.slip_reference(m, run)
        res = self.evaluate(m, h=h, slip_ref=ref)
        res2 = self.evaluate(WheelSoilModel(soil_variant(soil, {"k_scale": 2.0}), m.wheel, self.options), h=h,
                             slip_ref=ref)
        dz = res2.Fz - res.Fz
        W = self.load_at(h, run)
        f = np.maximum(1.0 + (W - res.Fz) / np.where(np.abs(dz) > 1e-12, dz, np.inf), 0.0)

        def at_f(name):
            a, b = getattr(res, name), getattr(res2, name)
            return a + (f - 1.0) * (b - a)

        return m, h, res, at_f

    def wheel_sinkage(self, run=None):
        """The rows' measured sinkage as the wheel's: the gauge's reading less its zero error
        (cause ``sinkage_offset``)."""
        return self.data.outputs["sinkage_m"] - sinkage_offset_of(run)

    def load_at(self, h, run=None):
        """The load at sinkage h: the rig's (cause ``rig_load``) or else each row's reading."""
        rig = rig_of(run)
        return self.data.load if rig is None else rig_load_law(h, *rig)

    def sinkage_split(self, soil: ParameterSet, run=None, pred=None) -> dict | None:
        """Which law the error lies in, where the sinkage is measured (:func:`sinkage_split_of`)."""
        return sinkage_split_of(self, soil, run, pred)

    def force_split(self, soil: ParameterSet, run=None, at_measured=None) -> dict | None:
        """Which force law, row by row, where the sinkage is measured (:func:`force_split_of`)."""
        return force_split_of(self, soil, run, at_measured)

    def residuals(self, pred, mask=None, static=True):
        """(prediction − measurement)/σ of the rows (``mask``: some of them), then the rig's
        readings (cause ``rig_load``) and, with ``static``, the static tests' sinkage."""
        parts = []
        for k in self.outputs:
            r = (pred[k] - self.data.outputs[k]) / self.sigma[k]
            r = np.where(pred["status"] == 2, FAR_OFF, r)  # bogged: far off
            parts.append(r if mask is None else r[mask])
        if "load_N" in pred:  # the rig's load law must explain the measured loads too
            r = (pred["load_N"] - self.data.load) / self.sigma["load_N"]
            r = np.where(pred["status"] == 2, FAR_OFF, r)
            parts.append(r if mask is None else r[mask])
        if static and self.static is not None:
            parts.append(static_residuals(self.static, pred))
        return np.concatenate(parts)

    def residual_rows(self, pred, mask):
        """Which entries of ``residuals(pred)`` belong to the rows ``mask`` (and the static tests'
        entries, which belong to every fold's training data), in :meth:`residuals`' order."""
        blocks = len(self.outputs) + ("load_N" in pred)
        static = static_residuals(self.static, pred).size if self.static is not None else 0
        return np.concatenate([np.tile(mask, blocks), np.ones(static, bool)])

    def held_out_residuals(self, pred, mask):
        """The residuals of the held-out rows ``mask`` alone: the static tests are in every
        fold's training data, never held out."""
        return self.residuals(pred, mask, static=False)

    def row_mask_of(self, groups_selected):
        """The rows in the held-out groups ``groups_selected``."""
        return np.isin(self.groups[1], groups_selected)

    def errors(self, pred, mask=None):
        """Physical errors: RMSE of Fx/W, Fy/W (pooled 'force_rmse_over_load'), sinkage [m]."""
        m = np.ones(self.n_rows, bool) if mask is None else mask
        W = self.data.load[m]
        out = {}
        for k in ("Fx_N", "Fy_N"):
            out[f"{k[:2]}_rmse_over_load"] = float(np.sqrt(np.mean(((pred[k][m] - self.data.outputs[k][m]) / W) ** 2)))
        out["force_rmse_over_load"] = float(np.sqrt(0.5 * (out["Fx_rmse_over_load"] ** 2 + out["Fy_rmse_over_load"] ** 2)))
        noise = float(np.sqrt(0.5 * np.mean((self.sigma["Fx_N"][m] / W) ** 2 + (self.sigma["Fy_N"][m] / W) ** 2)))
        out["force_noise_over_load"] = noise
        # the part of the error that is the model's: noise removed in quadrature
        out["model_error"] = float(np.sqrt(max(out["force_rmse_over_load"] ** 2 - noise ** 2, 0.0)))
        if "sinkage_m" in self.outputs:
            out["sinkage_rmse_m"] = float(np.sqrt(np.mean((pred["sinkage_m"][m] - self.data.outputs["sinkage_m"][m]) ** 2)))
        if "load_N" in pred:
            out["load_rmse_N"] = float(np.sqrt(np.mean((pred["load_N"][m] - self.data.load[m]) ** 2)))
        if "static_sinkage_m" in pred:  # every test at every load it reaches that the model's soil carries
            out["static_sinkage_rmse_m"] = static_sinkage_rmse(self.static, pred)
        out["error"] = out["force_rmse_over_load"]
        return out

    def applicable(self, cause: Cause) -> bool:
        """Whether these rows can show ``cause``: it applies to one-wheel data, what it needs is
        measured (the load's SD, the sinkage, grousers, speeds), the model's options let it act (the
        skid side wall: Ishigami's side wall, rows at a slip angle between 0 and 90°) and its
        parameters have room. The wheel's geometry (radius, width) is a cause only where it was
        typed into the dataset's ``[wheel]`` table: a literature wheel set's (the CMU reader's) was
        measured."""
        if "one_wheel" not in cause.applies:
            return False
        if cause.name in GEOMETRY_CAUSES and self.data.wheel.meta.kind == "literature":
            return False
        if cause.name == "rig_load":  # the measured loads become data: it needs their SD
            return "load_N" in self.sigma
        if cause.name == "grouser_effectiveness":
            return self.data.wheel.values.grouser_count > 0
        if cause.name == "sinkage_offset":
            return "sinkage_m" in self.outputs
        if cause.name == "skid_side_wall":  # Ishigami's side wall only, on rows at a slip angle short of 90°
            at_an_angle = np.abs(np.sin(2.0 * self.data.beta)) > 1e-6
            return (self.options["bulldozing"] == "ishigami_code" and bool(np.any(at_an_angle))
                    and has_range(cause, self.soil, self.data.wheel))
        if cause.name == "speed_dependence":
            return self.data.speed is not None and np.ptp(np.log(np.maximum(self.data.speed, 1e-6))) > 0.3
        return has_range(cause, self.soil, self.data.wheel)

    def bins(self, pred):
        """Where the residuals sit, by slip, slip angle, load, wheel state and sliding share
        (:func:`moonraker_mj.diagnose.residuals.one_wheel_bins`)."""
        return one_wheel_bins(self.data, self.outputs, self.sigma, pred)
