"""Compiled wheel–soil model (spec §4): the slip state of a wheel, its sinkage under a load,
and the entry points the force tables and the simulator call.

Built on :mod:`.contact` (one contact at a given sinkage) and the compiled laws
(:mod:`.compiled`): the slip and velocity forms of the kinematics (spec §4 steps 0–1), the
sinkage solve Fz(h) + Fzg(h) = W (step 2), the lateral symmetry and the reverse mirror, and the
vectorised ``many_*`` forms (threads over points). The option codes, output layout and status
flags (:data:`CODES`, :data:`OUTPUTS`, ``I_*``, ``OK``, ``BOGGED``, ...) are importable from here.

Frame and signs: wheel frame x forward, y left along the axle, z up the terrain normal;
forces and moments of the soil on the wheel, moments about the wheel centre.
"""

from __future__ import annotations

import math
from pathlib import Path

import numba as nb
import numpy as np

from .._jitcache import default_jit, guard_module, step_jit
from .compiled import (
    kinematic_lengths, lateral_rate_factor, needs_mirror, over_spin_weight, rig_load_law, slip_angle, slip_ratio,
    standstill_factor)
from .contact import (  # noqa: F401  (the codes, layout and flags: re-exported for the callers)
    BOGGED, CODES, H_MAX_FRACTION, H_MAX_FRACTION_BURIED, I_FU, I_FX, I_FXG, I_FXSIG, I_FY, I_FZ, I_FZG, I_H, I_MX,
    I_MY, I_MYG, I_MZ, I_STATUS, I_THF, I_THM, I_THR, LAW_SOURCES, NO_CONTACT, NOUT, OK, OUTPUTS, KernelParams,
    evaluate_contact)


@default_jit
def _flip(out, lateral, longitudinal):
    """Lateral symmetry (Fy, Mx, Mz, Fu odd in β) and reverse mirror (Fx, My, Mz odd in x)."""
    if lateral:
        out[I_FY] = -out[I_FY]
        out[I_MX] = -out[I_MX]
        out[I_MZ] = -out[I_MZ]
        out[I_FU] = -out[I_FU]
    if longitudinal:
        for i in (I_FX, I_MY, I_MZ, I_FXSIG, I_FXG, I_MYG):
            out[i] = -out[i]


@default_jit
def slip_kinematics(P, s, beta):
    """(|β|, μ, μ_y) of a forward-rolling wheel at slip s, slip angle β (table axes)."""
    ab = abs(beta)
    mu, muy = kinematic_lengths(s, ab, P.r_e)
    return ab, mu, muy


@step_jit
def velocity_kinematics(P, vx, vy, omega, v_eps):
    """Slip variables and kinematic lengths from wheel-frame velocities (spec §4 steps 0–1).

    Returns (mirror, lateral_flip, s, |β|, μ, μ_y, standstill weight, q).
    Longitudinally μ follows from the regularised slip ratio, exactly as in the slip form
    of the tables (so a locked sliding wheel saturates and a resting one does not);
    laterally μ_y = max(|vy|/max(ω, v_ε/r_e), μ tanβ): the two are equal whenever
    |vx| > v_ε, the first also covers a spinning wheel sliding sideways (s → 1, which
    (s, β) cannot express) and the second a locked one (μ → ∞, as in the slip form).
    In the over-spinning quadrant (ω > 0, vx < 0 after the mirror) q > 0 and s = 1: the
    callers blend the s = 1 and the mirrored s = −1 states (:func:`kinematics.over_spin_weight`).
    """
    mirror, lat, s, ab, wgt, q = velocity_slip(P.r_e, vx, vy, omega, v_eps)
    if mirror:
        omega = -omega
    mu, muy_slip = kinematic_lengths(s, ab, P.r_e)
    muy = max(abs(vy) / max(omega, v_eps / P.r_e), muy_slip)
    return mirror, lat, s, ab, mu, muy, wgt, q


@step_jit
def velocity_slip(r_e, vx, vy, omega, v_eps):
    """:func:`velocity_kinematics` without the kinematic lengths (what a table lookup needs), for a
    slip radius r_e: (mirror, lateral_flip, s, |β|, standstill weight, q)."""
    mirror = needs_mirror(omega, vx)
    if mirror:
        vx = -vx
        omega = -omega
    ab = abs(slip_angle(vx, vy, v_eps))
    q = 0.0
    if vx < 0.0:
        q = over_spin_weight(vx, r_e * omega)
        s = 1.0
    else:
        s = slip_ratio(r_e * omega, vx, v_eps)
    wgt = standstill_factor(vx, r_e * omega, v_eps, vy)
    return mirror, vy < 0.0, s, ab, wgt, q


@default_jit
def _fz(P, s, ab, mu, muy, h, work):
    evaluate_contact(P, s, ab, mu, muy, h, work, False)
    return work[I_FZ]


@default_jit
def _load(W, k_load, h):
    """The load at sinkage h: W, or with k_load > 0 the rig's W − k_load h (W its load at zero
    sinkage; :func:`loading.rig_load_law`)."""
    if k_load == 0.0:
        return W
    return rig_load_law(h, W, k_load)


@default_jit
def solve_sinkage(P, s, ab, mu, muy, W, k_load, h_guess, work):
    """Rim sinkage h with Fz(h) + Fzg(h) = W(h) (spec §4 step 2), and a status flag. W(h) is the
    load W, or with k_load > 0 a test rig's load falling with the sinkage (:func:`_load`), solved
    together with it: Fz grows with h and W(h) falls, so the root stays single.

    Safeguarded secant on log(Fz/W(h)) against log h (nearly linear, so 2–4 evaluations from a
    warm start), falling back to bisection in log h inside the bracket (0, h_max), h_max
    0.999 r or 1.5 r (option sinkage_limit), and to bisection alone if the secant stalls. If
    even h_max cannot carry W(h_max), returns h_max with status BOGGED.
    """
    if not W > 0.0:
        return 0.0, NO_CONTACT
    h_max = P.h_max
    x_hi = math.log(h_max)
    x_lo = math.log(1e-9 * P.r)
    f_hi_known = False
    x = math.log(h_guess) if (h_guess > 0.0 and h_guess < h_max) else math.log(0.1 * P.r)
    x_prev = 0.0
    g_prev = 0.0
    have_prev = False
    p_est = P.n + 0.5  # Fz ~ h^(n + 1/2) for small sinkage (Bekker)
    for _ in range(100):
        h = math.exp(x)
        F = _fz(P, s, ab, mu, muy, h, work)
        Wh = _load(W, k_load, h)
        if F > Wh:
            x_hi = x
            f_hi_known = True
        else:
            x_lo = x
        if abs(F - Wh) <= 1e-11 * Wh:
            return h, OK
        if F > 0.0:
            g = math.log(F / Wh)
            slope = p_est
            if W - k_load * h > 1e-6 * W:  # d ln W(h)/d ln h = −k h / W(h); 0 where floored
                slope += k_load * h / Wh
            if have_prev and x != x_prev:
                sl = (g - g_prev) / (x - x_prev)
                if sl > 0.0:
                    slope = sl
            x_new = x - g / slope
            x_prev = x
            g_prev = g
            have_prev = True
        else:
            x_new = x + 1.0
            have_prev = False
        if not f_hi_known and x_new >= x_hi:
            # test the deepest admissible sinkage once
            F_max = _fz(P, s, ab, mu, muy, h_max, work)
            if F_max < _load(W, k_load, h_max):
                return h_max, BOGGED
            f_hi_known = True
        if not (x_lo < x_new < x_hi):
            x_new = 0.5 * (x_lo + x_hi)
        if abs(x_new - x) < 1e-14:
            return math.exp(x_new), OK
        x = x_new
    # the secant stalled (as at the kink where a rig's load W − k h meets its floor): bisection
    # in log h on the bracket the steps above have narrowed, to the tolerance or to 1e-15 in
    # log h (the kink's h to that precision)
    if not f_hi_known:
        F_max = _fz(P, s, ab, mu, muy, h_max, work)
        if F_max < _load(W, k_load, h_max):
            return h_max, BOGGED
    for _ in range(200):
        x = 0.5 * (x_lo + x_hi)
        h = math.exp(x)
        F = _fz(P, s, ab, mu, muy, h, work)
        Wh = _load(W, k_load, h)
        if abs(F - Wh) <= 1e-11 * Wh or x_hi - x_lo < 1e-15:
            return h, OK
        if F > Wh:
            x_hi = x
        else:
            x_lo = x
    return math.exp(0.5 * (x_lo + x_hi)), OK


@default_jit
def _at_load(P, s, ab, mu, muy, W, h_guess, out):
    _at_load_k(P, s, ab, mu, muy, W, P.k_load, h_guess, out)


@default_jit
def _at_load_k(P, s, ab, mu, muy, W, k_load, h_guess, out):
    h, status = solve_sinkage(P, s, ab, mu, muy, W, k_load, h_guess, out)
    if status == NO_CONTACT:
        for i in range(NOUT):
            out[i] = 0.0
        out[I_STATUS] = NO_CONTACT
        return
    evaluate_contact(P, s, ab, mu, muy, h, out, True)
    out[I_STATUS] = status


@default_jit
def point_at_load(P, s, beta, W, h_guess, out):
    """Slip form: solve the sinkage for load W, then evaluate everything there."""
    ab, mu, muy = slip_kinematics(P, s, beta)
    _at_load(P, s, ab, mu, muy, W, h_guess, out)
    _flip(out, beta < 0.0, False)


@default_jit
def point_at_sinkage(P, s, beta, h, out):
    """Slip form at a given sinkage."""
    ab, mu, muy = slip_kinematics(P, s, beta)
    evaluate_contact(P, s, ab, mu, muy, h, out, True)
    _flip(out, beta < 0.0, False)


@step_jit
def apply_rate_factor(v_ref, k_speed, out, speed, v_eps, i_fy, i_mx, i_mz, i_fu):
    """Multiply the lateral outputs by :func:`kinematics.lateral_rate_factor` (P.v_ref, P.k_speed)."""
    f = lateral_rate_factor(speed, v_ref, k_speed, v_eps)
    out[i_fy] *= f
    out[i_mx] *= f
    out[i_mz] *= f
    if i_fu >= 0:
        out[i_fu] *= f


@default_jit
def _slip_state(P, s, ab, W, h, out):
    """Slip form at (s, |β|): at load W (h = first guess) or, if W < 0, at sinkage h."""
    _, mu, muy = slip_kinematics(P, s, ab)
    if W >= 0.0:
        _at_load(P, s, ab, mu, muy, W, h, out)
    else:
        evaluate_contact(P, s, ab, mu, muy, h, out, True)


@default_jit
def point_velocity(P, vx, vy, omega, W, h, v_eps, out):
    """Velocity form (direct simulation): load W (h = initial guess) or, if W < 0, sinkage h.

    Near standstill (weight w < 1, :func:`kinematics.standstill_factor`) the free-rolling
    forces F(0, 0) at the same load are subtracted with weight 1 − w (spec §3.2 item 9); under a
    rig's load (``P.k_load`` > 0) at the load the wheel carries. In the over-spinning quadrant
    each of the two blended states carries its own rig load.
    Returns the slip ratio of eq 10 clipped to [−1, 1] and the regularised β.
    """
    mirror, lat, s, ab, mu, muy, wgt, q = velocity_kinematics(P, vx, vy, omega, v_eps)
    if q > 0.0:
        # over-spinning quadrant, as in the table mode: (1 − q) F(s = 1) + q mirror(F(s = −1))
        _slip_state(P, 1.0, ab, W, h, out)
        locked = np.empty(NOUT)
        _slip_state(P, -1.0, ab, W, h, locked)
        _flip(locked, False, True)
        status = max(out[I_STATUS], locked[I_STATUS])
        for i in range(NOUT):
            out[i] = (1.0 - q) * out[i] + q * locked[i]
        out[I_STATUS] = status
    elif W >= 0.0:
        _at_load(P, s, ab, mu, muy, W, h, out)
    else:
        evaluate_contact(P, s, ab, mu, muy, h, out, True)
    if wgt < 1.0:
        free = np.empty(NOUT)
        if W >= 0.0:
            _at_load_k(P, 0.0, 0.0, P.r_e, 0.0, _load(W, P.k_load, out[I_H]), 0.0, out[I_H], free)
        else:
            evaluate_contact(P, 0.0, 0.0, P.r_e, 0.0, h, free, True)
        for i in (I_FX, I_MY, I_FXSIG):
            out[i] -= (1.0 - wgt) * free[i]
    if P.k_speed != 0.0:
        apply_rate_factor(P.v_ref, P.k_speed, out, math.sqrt(vx * vx + vy * vy), v_eps, I_FY, I_MX, I_MZ, I_FU)
    _flip(out, lat, mirror)
    # reported slip: eq 10 clipped to [-1, 1] (the over-spinning quadrant has s > 1 -> 1)
    return (1.0 if q > 0.0 else s), (ab if not lat else -ab)


@default_jit(parallel=True)
def many_at_load(P, s, beta, W, h_guess, out):
    """``point_at_load`` over 1-D arrays (threads over points)."""
    for i in nb.prange(s.shape[0]):
        point_at_load(P, s[i], beta[i], W[i], h_guess[i], out[i])


@default_jit(parallel=True)
def many_at_sinkage(P, s, beta, h, out):
    for i in nb.prange(s.shape[0]):
        point_at_sinkage(P, s[i], beta[i], h[i], out[i])


@default_jit(parallel=True)
def many_velocity(P, vx, vy, omega, W, h, v_eps, out, slip):
    for i in nb.prange(vx.shape[0]):
        s, b = point_velocity(P, vx[i], vy[i], omega[i], W[i], h[i], v_eps, out[i])
        slip[i, 0] = s
        slip[i, 1] = b


guard_module(__name__, __file__, globals(), [Path(__file__), Path(__file__).with_name("contact.py"), *LAW_SOURCES])
