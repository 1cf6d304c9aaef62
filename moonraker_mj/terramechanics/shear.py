"""Shear laws: Mohr–Coulomb strength, Janosi–Hanamoto mobilisation, shear displacements.

Sign convention (soil on wheel, wheel frame): τx > 0 pushes the wheel forward (driving,
the rim slips backward over the soil); τy opposes the lateral sliding, τy < 0 for vy > 0.
"""

from __future__ import annotations

import numpy as np

MIN_SHEAR_MODULUS = 1e-4  # [m]; spec §4 step 9: keep k ≥ 1e-4 m


def mohr_coulomb_shear_strength(sigma, c, phi):
    r"""Maximum shear stress :math:`\tau_{max} = c + \sigma\tan\phi` [Pa] (thesis eq 14;
    Coulomb 1776, Terzaghi). σ normal stress [Pa], c cohesion [Pa], φ friction angle [rad]."""
    return c + sigma * np.tan(phi)


def janosi_hanamoto_shear(tau_max, j, k):
    r"""Janosi & Hanamoto (1961) shear mobilisation, odd in the displacement:

    .. math:: \tau = \tau_{max}\,\mathrm{sgn}(j)\,\left(1 - e^{-|j|/k}\right)

    Thesis eqs 14–15, 18 **corrected**: applied to |j| with sgn(j); the literal form
    :math:`1 - e^{-j/k}` diverges exponentially for j < 0 (braking). j, k in [m]; τ in [Pa].
    """
    return tau_max * np.sign(j) * (1.0 - np.exp(-np.abs(j) / k))


def strain_softening(j, K_r, j_s):
    r"""Strain softening of a dense sand sheared past its peak: the share of the mobilised shear
    stress that remains after a shear displacement j,

    .. math:: f(j) = K_r + (1 - K_r)\,e^{-|j|/j_s}

    multiplying the Janosi–Hanamoto stress (:func:`janosi_hanamoto_shear`): the peak strength
    c + σ tanφ falls toward the residual (critical-state) strength K_r (c + σ tanφ) over the
    softening length j_s [m]. It is the hump of Wong's shear–displacement curve for dense soils
    (Wong & Preston-Thomas 1983; Wong, *Theory of Ground Vehicles*, 4th ed., §2.5) written as a
    factor on the Janosi–Hanamoto curve, so that K_r = 1 (the default) is that curve unchanged.
    A wheel at high slip, or a braked or locked one, shears its soil far past the peak. j [m];
    returns the factor [-]."""
    return K_r + (1.0 - K_r) * np.exp(-np.abs(j) / j_s)


def longitudinal_shear_displacement(theta, theta_f, r, mu):
    r"""Longitudinal shear displacement of the soil at angle θ [m]:

    .. math:: j_x(\theta) = r(\theta_f - \theta) - \mu\,(\sin\theta_f - \sin\theta),
              \qquad \mu = v_x/\omega\ \ [m]

    The time integral of the rim slip velocity rω − vx cosθ over the contact time
    (θf − θ)/ω (thesis eqs 16–17; J05 eq 11) in its general form, valid for driving and
    braking. With driving slip μ = r(1 − s) gives the thesis's
    :math:`r[\theta_f-\theta-(1-s)(\sin\theta_f-\sin\theta)]`; with the braking slip of eq 10,
    μ = r/(1 + s) (spec §1 rows 16–17); a locked wheel has μ → ∞ (full mobilisation).
    """
    return r * (theta_f - theta) - mu * (np.sin(theta_f) - np.sin(theta))


def lateral_shear_displacement(theta, theta_f, mu_y):
    r"""Lateral shear displacement :math:`j_y(\theta) = \mu_y(\theta_f - \theta)` [m],
    :math:`\mu_y = v_y/\omega_c` [m] (thesis eq 19 with its typo v cosβ = vx; J05 eq 12).
    In slip variables μ_y = μ tanβ, i.e. r(1 − s) tanβ when driving. Below a regularising
    spin rate ω_c = max(ω, ω_ε) replaces ω (spec §4 step 9)."""
    return mu_y * (theta_f - theta)


def ishigami_shear_modulus(beta, k0, k1, k2, beta_clip):
    r"""Slip-angle dependent shear deformation modulus (Ishigami's Terradyn code):

    .. math:: k(\beta) = k_0 + k_1|\beta_c| + k_2\beta_c^2,\quad |\beta_c| = \min(|\beta|, \beta_{clip})

    For Toyoura kx(β) = 0.07 − 0.0403|β| − 0.0073β² [m] with |β| clipped at 45° (spec §2.1);
    a constant modulus is k1 = k2 = 0. Floored at 1e-4 m (spec §4 step 9). β in [rad].
    """
    bc = np.minimum(np.abs(beta), beta_clip)
    return np.maximum(k0 + k1 * bc + k2 * bc * bc, MIN_SHEAR_MODULUS)
