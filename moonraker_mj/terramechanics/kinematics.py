"""Wheel kinematics: slip ratio, slip angle, rear sinkage ratio and the reverse mirror.

Inputs in the wheel frame: centre velocity (vx, vy) [m/s], spin ω [rad/s] about +y
(ω > 0 rolls forward). All regularised so they stay finite through ω → 0, vx → 0,
β = ±90° and a locked wheel (spec §4 steps 0–1, step 9).
"""

from __future__ import annotations

import numpy as np

V_EPS = 2e-3  # [m/s] regularising speed (rover speeds are 10-100 mm/s; spec suggests 1-5 mm/s)


def slip_ratio(r_omega, v_x, v_eps=V_EPS):
    r"""Longitudinal slip ratio, thesis eq 10 in one regularised expression:

    .. math:: s = \mathrm{clip}\left(\frac{r\omega - v_x}{\max(|r\omega|, |v_x|, v_\varepsilon)}, -1, 1\right)

    Driving (rω > vx): s = (rω − vx)/rω ∈ (0, 1]; braking: s = (rω − vx)/vx ∈ [−1, 0).
    Below v_ε the slip becomes proportional to the slip speed (regularised Coulomb), so a
    resting wheel has s → 0 instead of 0/0. For a grousered wheel pass r_eff·ω.
    """
    den = np.maximum(np.maximum(np.abs(r_omega), np.abs(v_x)), v_eps)
    return np.minimum(np.maximum((r_omega - v_x) / den, -1.0), 1.0)


def slip_angle(v_x, v_y, v_eps=V_EPS):
    r"""Slip angle :math:`\beta = \operatorname{atan2}(v_y, \max(|v_x|, v_\varepsilon))` [rad],
    thesis eq 11 regularised (singular at vx = 0 as written). Positive counter-clockwise
    about z: β > 0 when the wheel slides to its left. Range (−90°, 90°)."""
    return np.arctan2(v_y, np.maximum(np.abs(v_x), v_eps))


def total_slip(mu, mu_y, r_e):
    r"""Total slip: the rim's slip speed over the larger of the centre and rim speeds,

    .. math:: s_t = \frac{\sqrt{(\mu - r_e)^2 + \mu_y^2}}{\max(\sqrt{\mu^2 + \mu_y^2},\ r_e)} \in [0, 1]

    in the kinematic lengths μ = vx/ω, μ_y = vy/ω. It is |s| of eq 10 for β = 0, and stays a
    measure of slip at large slip angles, where eq 10 loses it (a locked wheel sliding sideways
    has s = 0 but s_t = 1). Used by the slip-sinkage submodel (deriv.).
    """
    num = np.sqrt((mu - r_e) ** 2 + mu_y**2)
    return np.minimum(num / np.maximum(np.sqrt(mu * mu + mu_y * mu_y), r_e), 1.0)


def sliding_share(mu, mu_y, r_e):
    r"""Sliding share: the part of the travel speed the rim does not cover by rolling,

    .. math:: w = \max\left(0,\ 1 - \frac{r\omega}{|v|}\right)
              = \max\left(0,\ 1 - \frac{r_e}{\sqrt{\mu^2 + \mu_y^2}}\right) \in [0, 1]

    in the kinematic lengths μ = vx/ω, μ_y = vy/ω. w = 1 for a locked wheel (a sled), w = 0 once
    the rim turns at least at the travel speed; at β = 0 it is −s of eq 10 for a braked wheel and
    0 for a driven one, and a wheel rolling freely at β has w = 1 − cos β. Used by the sliding and
    rolling slip-angle sinkage submodels (deriv.).

    It is computed from the same kinematic lengths as the shear, so that the tables (s, β) and the
    velocity form agree. Where eq 10 is regularised (|vx| < v_ε, β → 90°) a locked wheel and a
    free one both have s = 0 and w = 1 − cos β_reg (0.96 sliding sideways at 50 mm/s with the
    simulator's v_ε = 2 mm/s, 0.999 in a one-wheel diagnosis).
    """
    return np.maximum(1.0 - r_e / np.maximum(np.sqrt(mu * mu + mu_y * mu_y), 1e-300), 0.0)


def rim_excess_speed_ratio(mu, mu_y, r_e):
    r"""The rim's forward slip speed over the travel speed,

    .. math:: u = \frac{r\omega - v_x}{|v|} = \frac{r_e - \mu}{\sqrt{\mu^2 + \mu_y^2}}

    in the kinematic lengths μ = vx/ω, μ_y = vy/ω: how fast a driven rim carries the soil under
    and beside it backward, in units of the travel speed. u > 0 only when the rim turns faster
    than the centre moves along the heading (s > 0 of eq 10: u = cos β s/(1 − s)); 0 at free
    rolling straight ahead, −cos β for a locked wheel. Used by the side-wall relief submodel (deriv.).
    """
    return (r_e - mu) / np.maximum(np.sqrt(mu * mu + mu_y * mu_y), 1e-300)


def over_spin_weight(v_x, r_omega):
    r"""Position in the *over-spinning* quadrant, where the rim turns forward (rω > 0) while the
    centre moves backward (vx < 0): :math:`q = |v_x| / (|v_x| + |r\omega|)` ∈ [0, 1].

    Eq 10 gives |s| > 1 there, which the spec clips to s = 1 (Ishigami). Clipping makes the
    forces jump when a wheel reverses under a moving rover (ω through 0 at vx ≠ 0: locked on
    one side, "spinning in place" on the other), as in a spot turn. q = 0 is spinning in place
    (s = 1), q = 1 the mirrored locked wheel (s = −1); the model uses the continuous
    :math:`s_{eff} = 1 - 2q` for θm, κ(s) and the grouser s⁺, and the exact kinematic length
    μ = vx/ω < 0 for the shear displacement (deriv.).
    """
    return np.abs(v_x) / np.maximum(np.abs(v_x) + np.abs(r_omega), 1e-300)


def kinematic_lengths(s, beta, r_e):
    r"""Kinematic lengths μ = vx/ω and μ_y = vy/ω [m] implied by slip s and slip angle β:

    * driving (s ≥ 0): vx = r_e ω(1 − s)   → μ = r_e(1 − s);
    * braking (s < 0): rω = vx(1 + s)      → μ = r_e/(1 + s) (→ ∞ locked, capped at 1e30 r_e);
    * vy = |vx| tanβ                        → μ_y = μ tanβ.

    r_e is the slip radius (rim radius, or the grouser effective radius).
    """
    mu = r_e * (1.0 - np.maximum(s, 0.0)) / np.maximum(1.0 + np.minimum(s, 0.0), 1e-30)
    return mu, mu * np.tan(beta)


def rear_ratio_slip_dependent(s, k0, k1, k2):
    r"""Slip-dependent rear sinkage ratio (Ishigami's 2012 Terradyn, ``calc_dFb``):

    .. math:: \kappa(s) = \kappa_0 + \kappa_1 s + \kappa_2 s^2 \quad (s \ge 0),
              \qquad \kappa(s) = \kappa_0 (1 + s) \quad (s < 0)

    Toyoura: 2.1033s² − 1.9494s + 0.8151. For braking Ishigami's main.cpp uses κ = 1 + s;
    here it is scaled by κ0 so that κ is continuous at s = 0 (deriv.).
    """
    sp = np.maximum(s, 0.0)
    sn = np.minimum(s, 0.0)
    return (k0 + k1 * sp + k2 * sp * sp) * (1.0 + sn)


def needs_mirror(omega, v_x):
    r"""Reverse mirror (spec §4 step 0): a wheel rolling backward (ω < 0, or ω = 0 with
    vx < 0) is evaluated as its mirror image x → −x (vx, ω → −vx, −ω), after which
    Fx, My, Mz change sign and Fy, Fz, Mx keep it."""
    return (omega < 0.0) | ((omega == 0.0) & (v_x < 0.0))


def standstill_factor(v_x, r_omega, v_eps=V_EPS, v_y=0.0):
    r"""Weight of motion near standstill: a C¹ smoothstep of the largest of |vx|, |vy| and |rω|,

    .. math:: w = 3u^2 - 2u^3,\qquad u = \min\left(\frac{\max(|v_x|, |v_y|, |r\omega|)}{3 v_\varepsilon}, 1\right)

    At rest the slip variables regularise to s = 0, β = 0, which is *free rolling*: the
    model then returns the rolling resistance (Fx ≈ −2 N for PFM2, from the asymmetric
    Wong–Reece stress and the rolling shear; spec §3.2 item 9), which would push a resting
    rover. The simulator subtracts (1 − w) times the free-rolling forces F(0, 0, W), so a
    wheel at rest carries no tangential force, and one moving faster than 3 v_ε (6 mm/s)
    is untouched (w = 1 exactly). A wheel sliding sideways with its rim still (vx = 0, ω = 0,
    vy ≠ 0: a locked wheel at β = 90°) is not at rest: with |vy| in the test it keeps the
    forces of β → 90°, where without it the free-rolling forces of β = 0 at another sinkage were
    subtracted (the CMU wheel locked at 90°: Fx +28 N at β = 90° against −18 N at 89°).
    """
    u = np.minimum(np.maximum(np.maximum(np.abs(v_x), np.abs(v_y)), np.abs(r_omega)) / (3.0 * v_eps), 1.0)
    return u * u * (3.0 - 2.0 * u)


def lateral_rate_factor(speed, v_ref, k_speed, v_eps=V_EPS):
    r"""Rate sensitivity of the lateral soil force (an extension for speed-dependent data):

    .. math:: f = \max\left(0,\ 1 + k_v \ln\frac{\max(|v|, v_\varepsilon)}{v_{ref}}\right)

    multiplying Fy, Mx and Mz; granular shear strength grows roughly with the logarithm of
    the shear rate. k_v = 0 (the default) is the rate-independent model of the thesis.
    """
    return np.maximum(1.0 + k_speed * np.log(np.maximum(np.abs(speed), v_eps) / v_ref), 0.0)
