"""The traverse's cheap steps under its correlated-noise likelihood: every candidate cause screened
by one Gauss–Newton step from the base model, the causes the runs cannot move set aside, and a
held-out run's fold fit as one Gauss–Newton step from the fit on all runs.

A traverse evaluation simulates every run (and builds a force table for a soil cause), so the
search pays per evaluation. Screening a cause costs one run set at a small step from the base
model (its derivative), which gives the bounded Gauss–Newton step of the residuals whitened by
the base model's noise (generalised least squares linearised at the base model) and that step's
predicted gain in −2 ln L. For the contenders (the leading by prediction, and every one predicted
to gain at least a third of the best's) the step's end is simulated too, where the likelihood that
ranks the causes is evaluated, its noise re-estimated. Where that end is less likely than the
base model, the step is halved (at most twice); where no point beats the base model, the screened
fit is the base model itself, so a cause never ranks below the model it contains. The leading
screened causes are then fitted to convergence by the same likelihood
(:func:`moonraker_mj.diagnose.fitting.fit_causes`).

A cause whose parameters cannot move the runs is not fitted: where the derivative at the base
model and the change at the far end of the range carry less than one unit of information over
the whole range (Σ_t (∂r_t/∂z)² < 1, r in units of the stated noise σ, z the share of the
range), even white noise of the stated σ, the least any noise model of the likelihood allows,
would leave its standard error beyond its range. Sliding and skid sinkage on runs whose wheels
never slide, or a parameter of a law the runs do not reach, are of this kind."""

from __future__ import annotations

import numpy as np

from .catalogue import Cause, apply_causes, base_value
from .fitting import (STATIONARY, Fit, fd_column, fd_step, fit_at, fit_causes,
                      gauss_newton_step, likelihood_step, z_space)

INFORMATION_FLOOR = 1.0  # Σ (∂r/∂z)² over the whole range below which the runs cannot determine a parameter
HALVINGS = 2             # the most times a screening step that does not raise the likelihood is halved
PREDICTED_SHARE = 1 / 3  # a screened cause's step is evaluated where its predicted gain is this share of the best's


def can_step(problem) -> bool:
    """Whether the traverse's cheap steps apply (:func:`screen_causes`, :func:`fold_values`): a
    traverse without priors (the steps' residuals leave the priors' penalty out; with them, fitted)."""
    return problem.kind == "traverse" and not getattr(problem, "priors", None)


def screen_causes(problem, causes, base: Fit, say, keep=2) -> list[Fit]:
    """Every cause in ``causes`` screened from the ``base`` fit (the base model: its residuals and
    noise), in the order given; the causes the runs cannot move are left out of the list and
    recorded in ``problem.not_fitted`` (name, reason, largest shift, information).

    Every cause's probe is simulated (its derivative at the base model, so its Gauss–Newton step
    and that step's linearised gain in −2 ln L, the noise held at the base model's); the step's
    end is simulated and scored by the likelihood only for the contenders (:func:`contenders`:
    the ``keep`` leading by predicted gain and every one within PREDICTED_SHARE of the best). The
    others are ranked by their prediction alone (``screened`` "prediction", their fit the base
    model's point, a lower bound). The runs of every probe, then of every step, are simulated
    together (:meth:`TraverseProblem.prefetch`: the force tables built while earlier runs simulate)."""
    screens = [CauseScreen(problem, c, base) for c in causes]
    problem.prefetch([m for sc in screens for m in sc.models(sc.probes())])
    stepped = contenders(screens, keep)
    problem.prefetch([m for sc in screens if sc in stepped for m in sc.models(sc.next_points())])
    singles = []
    problem.not_fitted = []
    for i, sc in enumerate(screens, start=1):
        f = sc.result() if sc in stepped else sc.predicted_fit()
        if isinstance(f, dict):
            problem.not_fitted.append(f)
            say(f"  [{i}/{len(causes)}] {sc.cause.name}: not fitted, {f['reason']}")
            continue
        singles.append(f)
        if f.screened == "prediction":
            say(f"  [{i}/{len(causes)}] {sc.cause.name}: predicted ΔBIC {f.predicted_delta_bic:+.1f} (its step not "
                f"simulated: under {PREDICTED_SHARE:.2g} of the best's predicted gain)")
        else:
            say(f"  [{i}/{len(causes)}] {sc.cause.name}: ΔBIC {base.bic - f.bic:+.1f}, χ²/dof {f.reduced_chi2:.2f} "
                "(one Gauss–Newton step)")
    return singles


def contenders(screens, keep) -> list:
    """The screens whose step's end is simulated: those the runs may not move (the far end of the
    range decides), laws without a parameter (the law switched on is their one point), and of the
    rest the ``keep`` leading by predicted gain and every one whose predicted gain is at least
    PREDICTED_SHARE of the best's. The gain a step reaches is 1–3× its prediction (the drift,
    re-estimated, carries less of what the cause explains; 2–3× for the hidden cause of each of
    the four blind traverse cases, which led the prediction every time), so a cause predicted
    under a third of the best's would need three times the best's ratio to reach it."""
    plain = [sc for sc in screens if sc.zb.size and not sc.immovable()]
    ranked = sorted(plain, key=lambda sc: -sc.prediction()[1])
    best = ranked[0].prediction()[1] if ranked else 0.0
    lead = {id(sc) for sc in ranked[:keep]} | {id(sc) for sc in ranked
                                              if sc.prediction()[1] >= PREDICTED_SHARE * best}
    return [sc for sc in screens if sc not in plain or id(sc) in lead]


class CauseScreen:
    """One cause screened from the base model (:func:`screen_causes`): its probes (a step of
    :func:`~.fitting.fd_step` from the base model per parameter), then its next point (the Gauss–Newton
    step's end, or where no parameter carries information at the base model the far end of the
    range), then the screened :class:`Fit`, or where the runs cannot move it the record of why."""

    def __init__(self, problem, cause: Cause, base: Fit):
        self.problem, self.cause, self.base = problem, cause, base
        params, _, z_of, self.values_of = z_space(problem, [cause])
        self.zb = np.clip(z_of({p.name: base_value(p.name, problem.soil, getattr(problem, "start_values", None))
                                for p in params}), 0.0, 1.0)
        self._jac = self._step = None

    def models(self, zs) -> list:
        """(soil, run overrides) of the cause at each point of ``zs``."""
        return [apply_causes(self.problem.soil, [self.cause], self.values_of(z)) for z in zs]

    def fun(self, z):
        return self.problem.residuals(self.problem.predict(*self.models([z])[0]))

    def probes(self) -> list:
        """The points of the derivative at the base model (one-sided, away from the upper bound)."""
        out, h = [], fd_step(self.problem)
        for i in range(self.zb.size):
            z = self.zb.copy()
            z[i] += h if z[i] + h <= 1.0 else -h
            out.append(z)
        return out

    def jacobian(self):
        """The residuals' derivative at the base model and each parameter's information over its
        whole range, Σ_t (∂r_t/∂z)² (the probes' simulations: once :meth:`probes` are predicted)."""
        if self._jac is None:
            if not self.zb.size:  # a law without a free parameter
                self._jac = np.zeros((self.base.resid.size, 0)), np.zeros(0)
            else:
                J = np.column_stack([fd_column(self.fun, self.zb, self.base.resid, i, fd_step(self.problem))
                                     for i in range(self.zb.size)])
                self._jac = J, np.sum(J * J, axis=0)
        return self._jac

    def immovable(self) -> bool:
        """No parameter carries information at the base model (the far end of the range decides)."""
        return bool(np.all(self.jacobian()[1] < INFORMATION_FLOOR))

    def prediction(self):
        """The Gauss–Newton step from the base model (parameters without information not stepped)
        and its linearised gain in −2 ln L (:func:`gauss_newton_step`)."""
        if self._step is None:
            J, info = self.jacobian()
            self._step = gauss_newton_step(self.problem, self.zb, self.base.resid, self.base.noise,
                                           np.where(info >= INFORMATION_FLOOR, J, 0.0))
        return self._step

    def predicted_fit(self) -> Fit:
        """The cause ranked by its prediction alone: the fit at the base model's point (evaluated:
        a lower bound of the cause's maximum), with the predicted ΔBIC beside it."""
        f = fit_at(self.problem, [self.cause], self.zb, self.base.resid, self.jacobian()[0], self.base.noise,
                   screened="prediction")
        f.predicted_delta_bic = self.prediction()[1] - f.k * np.log(f.n)
        return f

    def far_end(self):
        return np.where(self.zb < 0.5, 1.0, 0.0)

    def next_points(self) -> list:
        if not self.zb.size:  # a law without a free parameter: the cause as it is
            return [self.zb]
        if self.immovable():
            return [self.far_end()]
        step, predicted = self.prediction()
        return [np.clip(self.zb + step, 0.0, 1.0)] if predicted >= STATIONARY else []

    def result(self):
        """The screened fit (at the base model where no point is more likely), or the not-fitted record."""
        problem, base, zb, r0 = self.problem, self.base, self.zb, self.base.resid
        if not zb.size:
            return self.switched_on()
        J, info = self.jacobian()
        if np.all(info < INFORMATION_FLOOR):  # nothing moves at the base model: does anything at the far end?
            z_far = self.far_end()
            r_far = self.fun(z_far)
            far_info = float(np.sum((r_far - r0) ** 2) / np.sum((z_far - zb) ** 2))
            if far_info < INFORMATION_FLOOR:
                return _not_fitted(self.cause, self.values_of, r_far - r0, max(far_info, float(np.max(info))))
            noise = problem.noise_fit(r_far)
            if noise["m2ll"] < base.noise["m2ll"]:
                return fit_at(problem, [self.cause], z_far, r_far, J, noise, screened="step")
            return fit_at(problem, [self.cause], zb, r0, J, base.noise, screened="step")
        # a parameter that carries no information is not stepped
        step = likelihood_step(problem, self.fun, zb, r0, base.noise, np.where(info >= INFORMATION_FLOOR, J, 0.0),
                               halvings=HALVINGS)
        if step["z"] is None:  # no point more likely than the base model: the base model it is
            f = fit_at(problem, [self.cause], zb, r0, J, base.noise, screened="step")
        else:
            f = fit_at(problem, [self.cause], step["z"], step["r"], J, step["noise"], screened="step")
        f.predicted_delta_bic = step["predicted"] - f.k * np.log(f.n)
        return f

    def switched_on(self):
        """A law without a free parameter: its fit is the law switched on (nothing to step), or
        the not-fitted record where that moves no simulated sample by information 1."""
        r = self.fun(self.zb)
        info = float(np.sum((r - self.base.resid) ** 2))
        if info < INFORMATION_FLOOR:
            return _not_fitted(self.cause, self.values_of, r - self.base.resid, info)
        return fit_at(self.problem, [self.cause], self.zb, r, np.zeros((r.size, 0)), self.problem.noise_fit(r))


def _not_fitted(cause, values_of, shift, info) -> dict:
    """The record of a cause the runs cannot move: its range, the largest change of a simulated
    sample across it (σ) and the information over it."""
    lo, hi = values_of(np.zeros(len(cause.params))), values_of(np.ones(len(cause.params)))
    rng = ", ".join(f"{p.name} {lo[p.name] * p.display:.4g} to {hi[p.name] * p.display:.4g}"
                    + ("" if (p.display_unit or p.unit) == "1" else f" {p.display_unit or p.unit}")
                    for p in cause.params)
    largest = float(np.max(np.abs(shift))) if shift.size else 0.0
    where = f"across its whole range ({rng})" if cause.params else "switched on (it has no free parameter)"
    why = ("even with white noise of the stated σ its standard error would exceed the range" if cause.params else
           "it cannot change the fit's −2 ln L by 1")
    return {"name": cause.name, "largest_shift_sigma": largest, "information": info,
            "reason": (f"the runs cannot move it: {where} no simulated sample moves by more than {largest:.2g} σ "
                       f"(information {info:.2g} < {INFORMATION_FLOOR:g}: {why})")}


def fold_values(problem, causes, fit: Fit, train) -> dict:
    """The causes' values (SI) refitted to the runs in ``train`` (a mask over the samples): one
    Gauss–Newton step of the training runs' correlated-noise likelihood from ``fit``, the fit on
    all runs (its residuals and Jacobian there, the noise of the training runs' series), the
    one-step estimator of the fold's maximum (the held-out run unused). Where the step is
    predicted to gain less than STATIONARY, the fold's maximum is ``fit``'s; where it gains
    nothing, the fold is fitted to convergence from ``fit``. The step's simulations (every run)
    hold the held-out run's prediction too."""
    values_of = z_space(problem, causes)[3]
    runs = {k for k, _, _ in problem.blocks(train)}
    rows = np.concatenate([np.arange(sl.start, sl.stop) for k, _, sl in problem.blocks() if k in runs])

    def fun(z):
        soil, run = apply_causes(problem.soil, causes, values_of(z))
        return problem.residuals(problem.predict(soil, run), train)

    r = fit.resid[rows]
    step = likelihood_step(problem, fun, fit.z, r, problem.noise_fit(r, train), fit.jac[rows], train, halvings=0)
    if step["z"] is not None:
        return values_of(step["z"])
    if step["predicted"] < STATIONARY:
        return dict(fit.values)
    return fit_causes(problem, causes, mask=train, start=fit.values, max_nfev=25).values
