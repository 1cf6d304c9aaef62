"""The traverse noise model: white measurement noise plus an AR(1) drift, per residual series.

A traverse's trajectory error is not a set of independent samples: a small error in a wheel rate
(replayed encoder noise) or in the model integrates into position, so the residuals of one run
and channel (x, y, yaw, in units of the stated measurement noise σ) are

    r_t = e_t + a_t,   e_t ~ N(0, 1) white (the measurement noise, σ as stated),
    a_t = ρ a_{t−1} + η_t,   η_t ~ N(0, q),   a_0 = 0,

white measurement noise plus a drift that starts at zero (the simulation starts at the measured
pose) and is a random walk for ρ → 1 (Harvey 1989, *Forecasting, structural time series models
and the Kalman filter*, ch. 2: the local-level model; ρ < 1 its stationary AR(1) variant; in Box
& Jenkins's terms an ARMA(1, 1)). q = 0 is white noise; ρ = 0 with q > 0 is extra white noise (the model
also allows the stated σ to be too small, which the diagnosis's within-noise test, on the
stated σ, still reports). Its exact Gaussian likelihood comes
from the Kalman filter's innovations v_t with variances F_t (the prediction-error decomposition,
Harvey 1989 ch. 3; Durbin & Koopman 2012 ch. 7):

    −2 ln L = Σ_t (v_t² / F_t + ln F_t) + n ln 2π,

and the standardised innovations w_t = v_t / √F_t are the residuals *prewhitened* (generalised
least squares): Σ w_t² = rᵀ Σ⁻¹ r, independent N(0, 1) under the model.

The plain lag-1 autocorrelation is reported beside it, not used for the likelihood: on white
measurement noise plus a small random walk it is small (0.05–0.3) while the correlation persists
to long lags, so an AR(1) fitted at lag 1 (Prais–Winsten prewhitening, the effective sample size
n(1 − ρ)/(1 + ρ)) undercorrects.

Sample times are taken as evenly spaced (the AR(1) step is one sample).
"""

from __future__ import annotations

import numpy as np

from ..errors import MoonrakerError

RHO_MAX = 0.99
# the grid of the drift model's maximum likelihood: ρ in [0, 0.99], q (per sample, in σ²) log-spaced
RHO_GRID = np.array([0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.93, 0.95, 0.96, 0.97, 0.98, 0.99])
Q_GRID = np.concatenate([[0.0], np.logspace(-6, 2, 81)])


def _series(r) -> np.ndarray:
    r = np.asarray(r, float)
    if r.ndim != 1 or r.size < 2:
        raise MoonrakerError(f"a residual series needs at least 2 samples in one dimension, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise MoonrakerError("a residual series holds NaN or infinite values")
    return r


def lag1_autocorrelation(r) -> float:
    """The lag-1 autocorrelation of a zero-mean residual series, bounded to [0, 0.99]:

        ρ̂ = Σ_{t≥2} r_t r_{t−1} / Σ_t r_t²   (Box & Jenkins 1976, ch. 2, about a known zero mean).

    Residuals of a model are zero-mean under it, so the mean is not removed (a removed mean
    would hide a constant offset, the very drift this measures). Negative values (sampling
    scatter of white noise) are taken as 0; 0.99 caps a drift that is a random walk."""
    r = _series(r)
    ss = float(r @ r)
    if ss == 0.0:
        return 0.0
    return float(min(max(float(r[1:] @ r[:-1]) / ss, 0.0), RHO_MAX))


def check_rho(rho) -> float:
    rho = float(rho)
    if not 0.0 <= rho <= RHO_MAX:
        raise MoonrakerError(f"autocorrelation ρ = {rho!r} is outside [0, {RHO_MAX}]")
    return rho


def drift_filter(r, rho, q, *, innovations=True):
    """Kalman filter of the white-plus-drift model (module docstring) on the series r for one or
    many (ρ, q) at once (arrays broadcast against each other). Returns the standardised
    innovations w (shape (n,) + broadcast shape: the prewhitened residuals) and Σ ln F_t; with
    ``innovations=False`` Σ w_t² instead of w (memory O(grid), not O(n × grid))."""
    r = _series(r)
    rho, q = np.broadcast_arrays(np.asarray(rho, float), np.asarray(q, float))
    if np.any((rho < 0) | (rho > RHO_MAX)) or np.any(q < 0):
        raise MoonrakerError(f"drift model needs 0 ≤ ρ ≤ {RHO_MAX} and q ≥ 0")
    a = np.zeros(rho.shape)          # filtered drift
    P = np.zeros(rho.shape)          # its variance (a_0 = 0 exactly)
    w = np.empty((r.size,) + rho.shape) if innovations else None
    chi2 = np.zeros(rho.shape)
    logdet = np.zeros(rho.shape)
    for t, y in enumerate(r):
        a_pred = rho * a
        P_pred = rho * rho * P + q
        F = P_pred + 1.0
        v = y - a_pred
        if innovations:
            w[t] = v / np.sqrt(F)
        chi2 += v * v / F
        logdet += np.log(F)
        K = P_pred / F
        a = a_pred + K * v
        P = P_pred * (1.0 - K)
    return (w if innovations else chi2), logdet


def drift_whiten(R, rho, q) -> np.ndarray:
    """W R, the standardised innovations of the white-plus-drift model for one fixed (ρ, q), of a
    series R (n,) or of each column of R (n, m) at once (a Jacobian): the Kalman filter of
    :func:`drift_filter`, whose gains K_t and variances F_t do not depend on the data, so that W
    is linear and Σ (W r)² = rᵀ C⁻¹ r (C of :func:`drift_covariance`). With the noise parameters
    fixed, −2 ln L = |W r|² + Σ ln F_t, the log-determinant a constant: least squares of W r is
    the likelihood's maximum over the causes (generalised least squares)."""
    R = np.asarray(R, float)
    rho = check_rho(rho)
    if q < 0:
        raise MoonrakerError(f"drift variance q = {q!r} is negative")
    if q == 0.0:
        return R.copy()
    out = np.empty_like(R)
    a = np.zeros(R.shape[1:])
    P = 0.0
    for t in range(R.shape[0]):
        a_pred = rho * a
        P_pred = rho * rho * P + q
        F = P_pred + 1.0
        v = R[t] - a_pred
        out[t] = v / np.sqrt(F)
        K = P_pred / F
        a = a_pred + K * v
        P = P_pred * (1.0 - K)
    return out


def fit_drift(r) -> dict:
    """Maximum-likelihood (ρ, q) of the white-plus-drift model for one residual series, on the
    grid RHO_GRID × Q_GRID (q from 10⁻⁶ to 100 σ² a sample in steps of 1.26×; q = 0 is white
    noise, where ρ is undefined and reported as 0). q = 0 is on the grid, so the −2 ln L is
    never above the white noise's Σ r². Returns rho, q, m2ll (−2 ln L less n ln 2π), chi2 (Σ w²
    of the prewhitened residuals), m2ll_white (Σ r²), lag1 (the mean lag-1 correlation the fitted
    model implies, comparable to a plain AR(1) coefficient) and lag1_sample
    (:func:`lag1_autocorrelation` of r)."""
    r = _series(r)
    R, Q = np.meshgrid(RHO_GRID, Q_GRID, indexing="ij")
    chi2, logdet = drift_filter(r, R, Q, innovations=False)
    m2 = chi2 + logdet
    i, j = np.unravel_index(int(np.argmin(m2)), m2.shape)
    rho, q = float(R[i, j]), float(Q[i, j])
    if q == 0.0:
        rho = 0.0
    return {"rho": rho, "q": q, "m2ll": float(m2[i, j]), "chi2": float(chi2[i, j]), "m2ll_white": float(r @ r),
            "lag1": implied_lag1(r.size, rho, q), "lag1_sample": lag1_autocorrelation(r)}


def _drift_variance(n, rho, q) -> np.ndarray:
    """Var(a_t) = q Σ_{k<t} ρ^{2k} = q (1 − ρ^{2t}) / (1 − ρ²), t = 1 … n (ρ ≤ 0.99)."""
    t = np.arange(1, n + 1)
    return q * (1.0 - rho ** (2 * t)) / (1.0 - rho * rho)


def drift_covariance(n, rho, q) -> np.ndarray:
    """Covariance (in σ²) of n residuals under the white-plus-drift model: I + Cov(a), with
    Var(a_t) as in :func:`_drift_variance` and Cov(a_s, a_t) = ρ^{|t−s|} Var(a_min(s,t)). Dense
    n × n: for checks; the diagnosis uses :func:`drift_quadratic_form`."""
    rho = check_rho(rho)
    if q < 0:
        raise MoonrakerError(f"drift variance q = {q!r} is negative")
    t = np.arange(1, n + 1)
    var = _drift_variance(n, rho, q)
    lag = np.abs(np.subtract.outer(t, t))
    return np.eye(n) + rho ** lag * var[np.minimum.outer(t, t) - 1]


def drift_quadratic_form(J, rho, q) -> np.ndarray:
    """Jᵀ C J for the residual covariance C of :func:`drift_covariance`, in O(n k): the drift is
    a = L η with L_tk = ρ^{t−k} (k ≤ t) and Var η = q, so C = I + q L Lᵀ and
    Jᵀ C J = JᵀJ + q UᵀU with U = LᵀJ, U_k = J_k + ρ U_{k+1} (a backward recursion)."""
    J = np.asarray(J, float)
    rho = check_rho(rho)
    out = J.T @ J
    if q > 0.0:
        U = np.empty_like(J)
        acc = np.zeros(J.shape[1:])
        for k in range(J.shape[0] - 1, -1, -1):
            acc = J[k] + rho * acc
            U[k] = acc
        out = out + q * (U.T @ U)
    return out


def implied_lag1(n, rho, q) -> float:
    """Mean lag-1 correlation of the residuals under the white-plus-drift model, in O(n):
    C_{t,t} = 1 + Var(a_t), C_{t,t+1} = ρ Var(a_t)."""
    if q == 0.0 or n < 2:
        return 0.0
    var = _drift_variance(n, rho, q)
    return float(np.mean(rho * var[:-1] / np.sqrt((1.0 + var[:-1]) * (1.0 + var[1:]))))


def fit_series(r, blocks, far_off) -> dict:
    """The correlated-noise likelihood of a residual vector ``r`` (in σ) made of series
    (``blocks``: (run, channel, slice) each): per series white measurement noise (σ as stated)
    plus an AR(1) drift a_t = ρ a_{t−1} + η_t, Var η = q, a_0 = 0, with (ρ, q) by maximum
    likelihood (:func:`fit_drift`; ρ in [0, 0.99], q = 0 is the independent-sample model).

    Why this model and why estimated per model: a trajectory's errors integrate (replayed
    encoder noise, any small model error), so its residuals are white noise plus a random
    walk. A plain AR(1) at lag 1 sees little of it: on replayed 0.005 rad/s encoder noise the
    lag-1 autocorrelations are 0–0.3 while the correlation stays flat to lag 20, and a 1 %
    grouser scale keeps ΔBIC 25–30 (36 as independent). ρ from the base model alone is not
    robust either: where an effect is hidden, the base residuals are the effect (ρ = 0.95–0.99
    in y for a 1.6° slope offset) and whitening with them leaves the true cause ΔBIC 33 instead
    of 14 194. So each model (base and every candidate) gets its own noise parameters and the
    comparison is the profile likelihood ratio (Harvey 1989, ch. 3): −2 ln L =
    Σ (w_t² + ln F_t) from the Kalman filter's innovations, the log-determinant included, so a
    drift the noise can carry costs its ln F_t instead of its Σ r². The noise parameters are
    2 per run and channel in every model, so their BIC penalty cancels. The causes are fitted
    by this same likelihood (:func:`whiten_series`: least squares of the residuals whitened by
    the noise fitted at the current values, the noise re-estimated between fits;
    :func:`moonraker_mj.diagnose.fitting.fit_causes`), so a candidate's −2 ln L is never above
    the base model's it contains. The price is power against drifts: the hidden 1.6° slope
    offset has ΔBIC 104 (14 195 as independent), still far above 10.

    A series holding ``far_off`` (a run whose simulation failed) is scored as independent
    samples, so that no drift absorbs a failure. Returns m2ll (−2 ln L less n ln 2π), chi2 (Σ w²
    of the prewhitened residuals) and per series its run, channel and :func:`fit_drift` result."""
    r = np.asarray(r, float)
    series, m2, chi2 = [], 0.0, 0.0
    for k, ch, sl in blocks:
        e = r[sl]
        if np.any(e == far_off) or e.size < 3:
            f = {"rho": 0.0, "q": 0.0, "m2ll": float(e @ e), "chi2": float(e @ e), "m2ll_white": float(e @ e),
                 "lag1": 0.0, "lag1_sample": 0.0}
        else:
            f = fit_drift(e)
        series.append({"run": k, "channel": ch, **f})
        m2 += f["m2ll"]
        chi2 += f["chi2"]
    return {"m2ll": m2, "chi2": chi2, "series": series}


def whiten_series(R, blocks, noise) -> np.ndarray:
    """R (a residual vector, or a Jacobian with its rows so ordered) whitened series by series
    (``blocks``: (run, channel, slice) each, as for :func:`fit_series`) with the noise parameters
    of ``noise`` (a :func:`fit_series` result on the same blocks): :func:`drift_whiten` of each."""
    R = np.asarray(R, float)
    series = noise["series"]
    if len(series) != len(blocks):
        raise MoonrakerError(f"whiten_series: {len(blocks)} series to whiten, a noise model of {len(series)}")
    out = np.empty_like(R)
    for (k, ch, sl), s in zip(blocks, series):
        if (s["run"], s["channel"]) != (k, ch):
            raise MoonrakerError(f"whiten_series: series {k}/{ch} whitened with the noise of {s['run']}/{s['channel']}")
        out[sl] = drift_whiten(R[sl], s["rho"], s["q"])
    return out
