"""Fitting causes to a problem, with BIC, AIC and standard errors: least squares for one-wheel
rows, the correlated-noise likelihood's maximum for traverses (Gauss–Newton steps of the
whitened residuals, the noise re-estimated at every point); and the check that the standard errors
rest on a smooth model."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, lsq_linear

from .catalogue import Param, apply_causes, base_value, param_range


@dataclass
class Fit:
    """A fit of causes to a problem (:func:`fit_causes`): values and standard errors (SI), χ², BIC
    and AIC, and what the selection adds to it (held-out errors, the errors after)."""

    causes: tuple
    values: dict                  # SI
    stderr: dict                  # SI
    chi2: float
    n: int
    k: int
    bic: float
    aic: float
    at_bound: list
    correlation: list = field(default_factory=list)
    cv_error: float | None = None
    cv_chi2: float | None = None
    cv_model_error: float | None = None
    cv_errors: dict = field(default_factory=dict)  # every held-out error (problem.errors of cv_pred)
    cv_quick: bool = False        # held out by quick folds (linearised.quick_folds), not folds fitted to convergence
    # the held-out predictions, each group's from the fit without it (one-wheel: outputs row by
    # row; traverses: per run), for the report's plots
    cv_pred: object = field(default=None, repr=False)
    error_after: dict = field(default_factory=dict)
    # traverses: the correlated-noise likelihood (TraverseProblem.noise_fit) the bic, aic and
    # stderr rest on, and the bic the samples taken as independent would give
    noise: dict | None = field(default=None, repr=False)
    bic_independent: float | None = None
    # the optimum in the fit's coordinates (:func:`z_space`), its residuals and their Jacobian
    # there: what a Gauss–Newton step from this fit needs (a one-wheel neighbour's screening and
    # quick folds, :mod:`.linearised`; a held-out run's fold fit,
    # :func:`moonraker_mj.diagnose.traverse_screen.fold_values`)
    z: np.ndarray | None = field(default=None, repr=False)
    resid: np.ndarray | None = field(default=None, repr=False)
    jac: np.ndarray | None = field(default=None, repr=False)
    # traverses, a single not fitted to convergence (:func:`moonraker_mj.diagnose.traverse_screen.screen_causes`):
    # "step" (one Gauss–Newton step from the base model, scored by the likelihood) or "prediction"
    # (ranked by that step's linearised gain alone; the fit is the base model's point); "" fitted.
    # predicted_delta_bic: the step's linearised ΔBIC (the noise held at the base model's)
    screened: str = ""
    predicted_delta_bic: float | None = None

    @property
    def names(self):
        return tuple(c.name for c in self.causes)

    @property
    def reduced_chi2(self):
        return self.chi2 / max(self.n - self.k, 1)

    def display(self):
        out = {}
        for c in self.causes:
            for p in c.params:
                out[p.name] = {"value": self.values[p.name] * p.display, "stderr": self.stderr[p.name] * p.display,
                               "unit": p.display_unit or p.unit}
        return out


def _to_u(p: Param, x):
    return math.log(x) if p.log else x


def _from_u(p: Param, u):
    return math.exp(u) if p.log else u


def z_space(problem, causes):
    """The causes' parameters and the fit's coordinates z = (u − lo)/(hi − lo) ∈ [0, 1], u the
    parameter (its log for a log parameter) and [lo, hi] its range for this problem, so that a
    finite-difference step is a fixed share of each parameter's range (a cohesion step must be
    pascals, not micro-pascals). Returns (params, span, z_of(values), values_of(z))."""
    params = [p for c in causes for p in c.params]
    loads = getattr(getattr(problem, "data", None), "load", None)  # one-wheel data: what the rig's law scales with
    load = float(np.median(loads)) if loads is not None else None
    ranges = [param_range(p, problem.soil, getattr(problem.data, "wheel", None), load) for p in params]
    lo = np.array([_to_u(p, a if not p.log else max(a, 1e-12)) for p, (a, _) in zip(params, ranges)])
    span = np.array([_to_u(p, b) for p, (_, b) in zip(params, ranges)]) - lo

    def z_of(values):
        u = np.array([_to_u(p, max(values[p.name], 1e-12) if p.log else values[p.name]) for p in params])
        return (u - lo) / span

    def values_of(z):
        return {p.name: _from_u(p, lo_i + zi * s) for p, zi, lo_i, s in zip(params, z, lo, span)}

    return params, span, z_of, values_of


def fd_column(fun, z, f0, i, h):
    """d fun / d z_i by a one-sided difference of step h, taken away from the upper bound z = 1."""
    step = h if z[i] + h <= 1.0 else -h
    zi = z.copy()
    zi[i] += step
    return (fun(zi) - f0) / step


FD_STEP_ONE_WHEEL = 1e-5  # the finite-difference step in z for one-wheel rows (a share of the range)
FD_STEP_TRAVERSE = 2e-3   # ... and for data simulated through the co-simulation (traverses, tables of runs)
FD_STEPS = {"one_wheel": FD_STEP_ONE_WHEEL, "traverse": FD_STEP_TRAVERSE, "summary": FD_STEP_TRAVERSE}
ROUGH_STEP_RATIO = 10.0   # smoothness_check: the second step, × the fit's
ROUGH_TOLERANCE = 0.25    # ... and the relative disagreement of the two derivatives that flags a parameter


def fd_step(problem) -> float:
    """The finite-difference step in z (a share of each parameter's range) for ``problem``'s kind:
    the one place that knows it, for every Jacobian a diagnosis differences (fits, screenings,
    refinements, quick folds, profiles, the confounding check, the smoothness check), so that a
    fit's standard errors and the checks made from its Jacobian rest on the same derivative.
    One-wheel rows are steady solutions (1e-5 of a range); a traverse or a table of runs is a
    co-simulation per evaluation (2e-3, a secant over 0.2 % of the range; on Table 5's two 60 s
    runs every cause's derivative by steps of 1e-6 to 2e-3 agrees to 3 %: the simulation is
    smooth there, and the step decides little)."""
    try:
        return FD_STEPS[problem.kind]
    except KeyError:
        raise ValueError(f"fd_step: no finite-difference step for a problem of kind {problem.kind!r} "
                         f"(known: {', '.join(FD_STEPS)})") from None


def smoothness_check(problem, fit: Fit) -> dict:
    """Whether the standard errors of a one-wheel fit rest on a smooth model: each parameter's
    derivative of the residuals, by finite differences with the fit's step and with
    ROUGH_STEP_RATIO × it (one-sided, away from the upper bound), at the fitted values. Where the
    two disagree by more than ROUGH_TOLERANCE (relative norm), the model is not smooth there on
    the scale of the step (a jump, a kink, a bisection's tolerance) and the linearised standard
    error means little; so it does where a derivative is not finite (d = ∞). Returns
    {"steps": [h, ratio h], "disagreement": {name: d}, "rough": [names]} (steps as shares of each
    parameter's range)."""
    h = fd_step(problem)
    steps = [h, ROUGH_STEP_RATIO * h]
    params, _, z_of, values_of = z_space(problem, fit.causes)
    if not params:
        return {"steps": steps, "disagreement": {}, "rough": []}

    def fun(z):
        soil, run = apply_causes(problem.soil, list(fit.causes), values_of(z))
        return problem.residuals(problem.predict(soil, run))

    z = z_of(fit.values)
    f0 = fun(z)
    dis = {}
    for i, p in enumerate(params):
        cols = [fd_column(fun, z, f0, i, step) for step in steps]
        diff, scale = np.linalg.norm(cols[0] - cols[1]), max(np.linalg.norm(cols[0]), np.linalg.norm(cols[1]))
        if not (math.isfinite(diff) and math.isfinite(scale)):
            dis[p.name] = math.inf  # a non-finite derivative: flagged (null in JSON)
        else:
            dis[p.name] = float(diff / scale) if scale > 0.0 else 0.0
    return {"steps": steps, "disagreement": dis, "rough": [k for k, d in dis.items() if d > ROUGH_TOLERANCE]}


def rough_warning(check) -> str:
    """One sentence on the parameters :func:`smoothness_check` flags ('' when none)."""
    if not check or not check["rough"]:
        return ""
    d = check["disagreement"]
    return ("the model is not smooth at the fitted " + ", ".join(check["rough"]) + " (finite-difference "
            "derivatives with steps of " + " and ".join(f"{s:g}" for s in check["steps"]) + " of the range disagree by "
            + ", ".join(f"{100 * d[k]:.0f} %" if math.isfinite(d[k]) else "a non-finite value" for k in check["rough"])
            + "): their standard errors mean little")



def fit_causes(problem, causes, *, mask=None, start=None, max_nfev=60, ftol=1e-8) -> Fit:
    """Maximum likelihood of the causes' parameters, bounded, on the noise-normalised residuals.

    BIC = −2 ln L + k ln n, AIC = −2 ln L + 2k (n residuals, k fitted parameters). For a one-wheel
    problem −2 ln L = χ² (independent samples): bounded least squares, with the standard errors
    of the linearised least squares, cov = (JᵀJ)⁻¹ max(1, χ²/(n − k)). For a traverse (a problem
    with a noise model, :meth:`TraverseProblem.noise_fit`), −2 ln L is its correlated-noise
    likelihood, and the causes are fitted by that same likelihood (:func:`_fit_likelihood`);
    the covariance is that of generalised least squares, (J_wᵀ J_w)⁻¹ max(1, χ²_w/(n − k)) with
    J_w and χ²_w the whitened Jacobian and residuals. The χ² kept in the fit is always the
    independent-sample one (the test of the stated noise). ``ftol`` is the least squares' (one-wheel
    rows); a traverse fit stops by LIKELIHOOD_TOL."""
    params, _, z_of, values_of = z_space(problem, causes)
    x0 = {p.name: base_value(p.name, problem.soil, getattr(problem, "start_values", None)) for p in params}
    if start:
        x0.update({k: v for k, v in start.items() if k in x0})
    # (a start on a bound stalls the trust-region steps, which scale with the distance to it)
    z0 = np.clip(z_of(x0), 0.01, 0.99)
    rows = None if mask is None else mask

    def fun(z):
        soil, run = apply_causes(problem.soil, causes, values_of(z))
        r = problem.residuals(problem.predict(soil, run), rows)
        return np.concatenate([r, prior_residuals(problem, values_of(z))])  # what the user knows (priors.py)

    correlated = hasattr(problem, "noise_fit")
    n_pri = n_priors(problem, causes)
    lik = PenalisedNoise(problem, n_pri) if correlated and n_pri else problem
    if not params:
        r = fun(z0)
        if not correlated:  # one-wheel rows: no Jacobian kept, nothing to screen from (linearised.can_screen)
            return fit_at(problem, causes, z0, r, None)
        return fit_at(lik, causes, z0, r, np.zeros((r.size, 0)), lik.noise_fit(r, rows), rows)
    h = fd_step(problem)
    if correlated:
        z, r, J, noise = _fit_likelihood(lik, fun, z0, z_of(x0), h, max_nfev, rows)
    else:
        sol = _least_squares(fun, z0, h, max_nfev, ftol)
        z, r, J, noise = sol.x, sol.fun, sol.jac, None
    return fit_at(lik, causes, z, r, J, noise, rows)


class PenalisedNoise:
    """A problem with correlated noise (a traverse) whose fit's residuals end with the priors'
    ``n_priors`` penalty residuals (:func:`prior_residuals`): its noise model is fitted on the
    data's residuals alone, and −2 ln L gains the penalty's sum of squares (kept as the noise
    fit's ``penalty``, which :func:`fit_at` takes out again so as to add it once); whitening
    leaves the penalty rows as they are (already divided by their σ). Everything else is the
    problem's, so that the likelihood's steps (:func:`likelihood_step`) count the priors exactly
    as the least squares of one-wheel data do."""

    def __init__(self, problem, n_priors: int):
        self.problem, self.n_priors = problem, n_priors

    def __getattr__(self, name):
        return getattr(self.problem, name)

    def noise_fit(self, r, mask=None):
        data, pen = r[: r.size - self.n_priors], r[r.size - self.n_priors:]
        noise = dict(self.problem.noise_fit(data, mask))
        noise["penalty"] = float(pen @ pen)
        noise["m2ll"] += noise["penalty"]
        return noise

    def whiten(self, x, noise, mask=None):
        n = x.shape[0] - self.n_priors
        return np.concatenate([self.problem.whiten(x[:n], noise, mask), x[n:]], axis=0)


def fit_at(problem, causes, z, r, J, noise=None, mask=None, *, screened="") -> Fit:
    """The fit of ``causes`` at the point ``z`` of the fit's coordinates (:func:`z_space`), with
    its raw residuals ``r``, their Jacobian ``J`` (for the standard errors; None: not kept) and,
    for a problem with correlated noise, the ``noise`` fit there (:meth:`TraverseProblem.noise_fit`
    with ``mask``): values, standard errors, χ², BIC and AIC as :func:`fit_causes` defines them.
    The point is an optimum (of :func:`fit_causes`, or of the quick refinement the one-wheel
    searches make, :func:`linearised.refine`) or, ``screened``, a traverse cause's screening
    (:func:`traverse_screen.screen_causes`; its Jacobian not kept). r ends with the priors'
    penalty residuals (:func:`prior_residuals`, J with their rows): their sum of squares enters
    −2 ln L (BIC, AIC) and the covariance, not the χ² that tests the noise."""
    params, span, _, values_of = z_space(problem, causes)
    n_data = r.size - n_priors(problem, causes)
    chi2, penalty = float(r[:n_data] @ r[:n_data]), float(r[n_data:] @ r[n_data:])
    n, k = n_data, len(params)
    m2 = (noise["m2ll"] - noise.get("penalty", 0.0) if noise else chi2) + penalty
    vals = values_of(z)
    se, corr = _standard_errors(problem, params, span, vals, J, _covariance_z(problem, J, chi2, n, k, noise, mask)) \
        if k else ({}, [])
    at_bound = [p.name for p, zi in zip(params, z) if min(zi, 1 - zi) < 1e-6]
    return Fit(tuple(causes), vals, se, chi2, n, k, m2 + k * math.log(n), m2 + 2 * k, at_bound, corr,
               noise=noise, bic_independent=chi2 + k * math.log(n), z=np.asarray(z, float), resid=r,
               jac=None if screened else J, screened=screened)


LIKELIHOOD_TOL = 0.1  # a correlated-noise fit stops once a step gains less in −2 ln L (ΔBIC decides at 6 and 10)
STATIONARY = 0.02     # ... or once one is predicted to gain less (the fixed-noise prediction understates up to ~3×)
HALVINGS = 3          # ... halves a step that does not gain at most this often
EXPANSIONS = 3        # ... and doubles one that gains over EXPAND_RATIO × the prediction at most this often
EXPAND_RATIO = 1.2


def _fit_likelihood(problem, fun, z0, z_start, h, max_nfev, mask):
    """The causes fitted by the problem's correlated-noise likelihood, from ``z0``: Gauss–Newton
    steps of its profile over the noise (:func:`likelihood_step`), the noise re-estimated at every
    point, the Jacobian by one-sided differences of step ``h`` at every point taken, until a step
    gains less than LIKELIHOOD_TOL in −2 ln L (the last point's Jacobian is then its
    predecessor's), or none is predicted to gain STATIONARY (the gradient, the profile's too by the
    envelope theorem, is nil), or none gains, or ``max_nfev`` evaluations are spent. ``z_start``
    is the start before it was moved off a bound: where it is the likelier, it is the fit, so that
    a fit is never less likely than its start (the base model, for a single cause). Returns z, the
    raw residuals there, their Jacobian and the noise fit."""
    def jac(z, r):
        return np.column_stack([fd_column(fun, z, r, i, h) for i in range(z.size)])

    z, r = z0, fun(z0)
    noise, J = problem.noise_fit(r, mask), jac(z0, r)
    spent = 1 + z.size
    while spent + 1 + z.size <= max_nfev:
        step = likelihood_step(problem, fun, z, r, noise, J, mask, expansions=EXPANSIONS)
        spent += step["evaluations"]
        if step["z"] is None:
            break
        z, r, noise = step["z"], step["r"], step["noise"]
        if step["gain"] < LIKELIHOOD_TOL:  # converged: a step this small leaves the Jacobian as it was
            break
        J = jac(z, r)
        spent += z.size
    if np.any(z_start != z0):
        r_s = fun(z_start)
        start = problem.noise_fit(r_s, mask)
        if start["m2ll"] < noise["m2ll"]:
            z, r, noise, J = np.asarray(z_start, float), r_s, start, jac(np.asarray(z_start, float), r_s)
    return z, r, J, noise


def gauss_newton_step(problem, z, r, noise, J, mask=None) -> tuple[np.ndarray, float]:
    """The bounded Gauss–Newton step of the correlated-noise likelihood's profile from ``z`` (raw
    residuals ``r``, their Jacobian ``J``, the ``noise`` fitted there) and its linearised gain in
    −2 ln L: with the noise parameters fixed, −2 ln L = |W r|² + Σ ln F_t, the log-determinant a
    constant, so the step is that of least squares on the whitened residuals and Jacobian
    (:meth:`TraverseProblem.whiten`; generalised least squares), bounded to z ∈ [0, 1]; by the
    envelope theorem it is also the Gauss–Newton step of the profile likelihood (the noise
    re-estimated, log-determinant included). A parameter that moves no residual is not stepped."""
    step = np.zeros(z.size)
    moves = np.any(J != 0.0, axis=0)
    if not np.any(moves):
        return step, 0.0
    w = problem.whiten(r, noise, mask)
    sol = lsq_linear(problem.whiten(J[:, moves], noise, mask), -w, bounds=(-z[moves], 1.0 - z[moves]))
    step[moves] = sol.x
    return step, float(w @ w - 2.0 * sol.cost)


def likelihood_step(problem, fun, z, r, noise, J, mask=None, halvings=HALVINGS, expansions=0) -> dict:
    """One step of the correlated-noise likelihood from ``z`` along :func:`gauss_newton_step`'s
    direction, its length searched on the profile −2 ln L itself (``fun``'s residuals at the
    step's end, the noise re-estimated, :meth:`TraverseProblem.noise_fit`): halved (at most
    ``halvings`` times) until −2 ln L is below that at ``z``; where the full step gains more than
    predicted (the noise, re-estimated, carries less of the misfit, which the fixed-noise
    Gauss–Newton model cannot see), doubled (at most ``expansions`` times) while it gains more.
    Returns {z, r, noise (None each where no step gains, or where the predicted gain is below
    STATIONARY: a stationary point), gain (in −2 ln L), predicted (the linearised gain),
    evaluations}."""
    step, predicted = gauss_newton_step(problem, z, r, noise, J, mask)
    out = {"z": None, "r": None, "noise": None, "gain": 0.0, "predicted": predicted, "evaluations": 0}
    if predicted < STATIONARY:
        return out

    def at(t):
        zt = np.clip(z + step * t, 0.0, 1.0)
        rt = fun(zt)
        out["evaluations"] += 1
        return zt, rt, problem.noise_fit(rt, mask)

    t, best = 1.0, None
    for _ in range(halvings + 1):
        zt, rt, nt = at(t)
        if nt["m2ll"] < noise["m2ll"]:
            best = (zt, rt, nt)
            break
        t *= 0.5
    if best is not None and t == 1.0 and noise["m2ll"] - best[2]["m2ll"] > EXPAND_RATIO * predicted:
        for _ in range(expansions):
            zt = np.clip(z + step * 2.0 * t, 0.0, 1.0)
            if np.array_equal(zt, best[0]):  # on a bound: no longer step
                break
            zt, rt, nt = at(2.0 * t)
            if nt["m2ll"] >= best[2]["m2ll"]:
                break
            t, best = 2.0 * t, (zt, rt, nt)
    if best is not None:
        out.update(z=best[0], r=best[1], noise=best[2], gain=noise["m2ll"] - best[2]["m2ll"])
    return out


def _least_squares(fun, z0, h, max_nfev, ftol):
    """scipy's trust-region least squares of ``fun`` over z ∈ [0, 1]ⁿ from ``z0``, its Jacobian
    by one-sided differences of step ``h`` (:func:`fd_column`), each point evaluated once."""
    cache = {}

    def fun_cached(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = fun(z)
        return cache[key]

    def jac(z):
        f0 = fun_cached(z)
        J = np.empty((f0.size, z.size))
        for i in range(z.size):
            J[:, i] = fd_column(fun, z, f0, i, h)
        return J

    return least_squares(fun_cached, z0, jac=jac, bounds=(np.zeros(z0.size), np.ones(z0.size)),
                         max_nfev=max_nfev, method="trf", ftol=ftol)


def _covariance_z(problem, J, chi2, n, k, noise, mask=None) -> np.ndarray:
    """The fit's covariance in z: (JᵀJ)⁻¹ max(1, χ²/(n − k)), or under correlated ``noise`` that of
    generalised least squares, (J_wᵀ J_w)⁻¹ max(1, χ²_w/(n − k)), J_w the Jacobian whitened by it
    (:func:`fit_causes`)."""
    try:
        if noise is None:
            return np.linalg.pinv(J.T @ J) * max(1.0, chi2 / max(n - k, 1))
        Jw = problem.whiten(J, noise, mask)
        return np.linalg.pinv(Jw.T @ Jw) * max(1.0, noise["chi2"] / max(n - k, 1))
    except np.linalg.LinAlgError:  # pragma: no cover
        return np.full((k, k), np.nan)


def _standard_errors(problem, params, span, vals, J, cov_z):
    """The parameters' standard errors (SI) and correlation matrix from the covariance in z."""
    k = len(params)
    # a parameter that moves no residual at the optimum (the rim's δ above a fitted φ, where the
    # rim acts as the soil) is undetermined: an infinite standard error (null in JSON), not the 0
    # the pseudo-inverse gives it
    moves = np.any(J != 0.0, axis=0)
    se = {}
    for i, p in enumerate(params):
        d = span[i] * (vals[p.name] if p.log else 1.0)  # dx/dz
        se[p.name] = float(abs(d) * math.sqrt(max(cov_z[i, i], 0.0))) if moves[i] else math.inf
    sd = np.sqrt(np.maximum(np.diag(cov_z), 1e-300))
    corr = (cov_z / np.outer(sd, sd)).tolist() if k > 1 else []
    return se, corr


def prior_residuals(problem, values: dict) -> np.ndarray:
    """The penalty residuals (θ − μ)/σ of the fitted ``values`` that the user knows
    (``problem.priors``, {param: (μ, σ)} in SI, :mod:`moonraker_mj.diagnose.priors`; none
    without): appended to a fit's noise-normalised residuals, a Gaussian prior's −2 ln p."""
    priors = getattr(problem, "priors", None) or {}
    return np.array([(values[k] - mu) / sig for k, (mu, sig) in priors.items() if k in values], float)


def n_priors(problem, causes) -> int:
    """How many penalty residuals the priors add to a fit of ``causes`` (:func:`prior_residuals`)."""
    priors = getattr(problem, "priors", None) or {}
    return sum(p.name in priors for c in causes for p in c.params)


def prior_jacobian(problem, causes, z) -> np.ndarray:
    """The rows of the priors' penalty residuals (:func:`prior_residuals`, in its order) in the
    Jacobian of a fit of ``causes`` at z, exactly: d((θ − μ)/σ)/dz = (dθ/dz)/σ, dθ/dz the span of
    θ's range (θ × the span for a log parameter, :func:`z_space`)."""
    priors = getattr(problem, "priors", None) or {}
    params, span, _, values_of = z_space(problem, causes)
    vals, col = values_of(z), {p.name: i for i, p in enumerate(params)}
    J = np.zeros((n_priors(problem, causes), len(params)))
    for row, (name, (_, sig)) in enumerate((k, v) for k, v in priors.items() if k in col):
        i = col[name]
        J[row, i] = span[i] * (vals[name] if params[i].log else 1.0) / sig
    return J
