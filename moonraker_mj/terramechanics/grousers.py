"""Grousers: Sutoh's blade model revolution-averaged, and the effective (virtual) radius.

The grouser force acts tangentially (forward along (cosθ, sinθ) in the x–z plane) on the
wheel; its revolution average adds to Fx, Fz and the axle moment My (spec §4 step 7).
"""

from __future__ import annotations

import numpy as np


def passive_earth_pressure_coefficient(phi):
    r"""Rankine passive coefficient :math:`N_\phi = \tan^2(45° + \phi/2)` [-] (thesis eq 32
    with Xc = 45° − φ/2, **not** 45° − φ as the thesis text says; spec §1 row 31)."""
    return np.tan(0.25 * np.pi + 0.5 * phi) ** 2


def sutoh_grouser_force(sigma, s_plus, b, h_g, c, gamma, N_phi):
    r"""Force on one radial grouser at angle θ [N] (thesis eq 33, corrected; Sutoh 2012):

    .. math:: f_g = s^+\,b\left(\tfrac12\gamma h_g^2 N_\phi + \sigma h_g N_\phi + 2 c\,h_g\sqrt{N_\phi}\right)

    the passive pressure :math:`\sigma_g(z) = s^+(\gamma z N_\phi + q N_\phi + 2c\sqrt{N_\phi})`
    (eq 32) integrated over the grouser height with surcharge q = σ(θ). s⁺ = clip(s, 0, 1):
    the thesis's slip multiplier, which must not go negative when braking.
    """
    return s_plus * b * (0.5 * gamma * h_g * h_g * N_phi + sigma * h_g * N_phi + 2.0 * c * h_g * np.sqrt(N_phi))


def sutoh_grouser_moment(sigma, s_plus, b, r, h_g, c, gamma, N_phi):
    r"""Axle moment magnitude of one grouser at angle θ [N·m], exact lever r + z:

    .. math:: t_g = s^+ b\left[\gamma N_\phi\left(\frac{r h_g^2}{2} + \frac{h_g^3}{3}\right)
              + (\sigma N_\phi + 2c\sqrt{N_\phi})\left(r h_g + \frac{h_g^2}{2}\right)\right]

    (spec §4 step 7, derived from eq 32). The moment of the soil on the wheel is −t_g about +y.
    """
    return s_plus * b * (
        gamma * N_phi * (0.5 * r * h_g * h_g + h_g**3 / 3.0)
        + (sigma * N_phi + 2.0 * c * np.sqrt(N_phi)) * (r * h_g + 0.5 * h_g * h_g)
    )


def grouser_effective_radius(r, h_g, N):
    r"""Effective rolling radius of a grousered wheel on hard ground, r_eff = d_d/2π [m]
    (thesis eqs 37–41, **corrected**, spec §1 rows 37–41):

    * half tip chord :math:`l_t = (r+h_g)\sin(\pi/N)`; half pivot segment
      :math:`l_u = \sqrt{(r+h_g)^2 - r^2}`; grouser contact angle
      :math:`\theta_{f0} = \arccos(r/(r+h_g))`;
    * polygon (tips only touch) when l_t ≤ l_u: :math:`d_d = 2N l_t`;
    * otherwise rim and tips: :math:`d_d = 2N l_u + 2r(\pi - N\theta_{f0})`.

    Continuous at l_t = l_u and → 2π(r + h_g) as N → ∞. N = 0 or h_g = 0 gives r.
    """
    r = np.asarray(r, dtype=float)
    N = np.asarray(N, dtype=float)
    R = r + h_g
    Nsafe = np.maximum(N, 1.0)
    l_t = R * np.sin(np.pi / Nsafe)
    l_u = np.sqrt(np.maximum(R * R - r * r, 0.0))
    theta_f0 = np.arccos(r / R)
    d_polygon = 2.0 * Nsafe * l_t
    d_mixed = 2.0 * Nsafe * l_u + 2.0 * r * (np.pi - Nsafe * theta_f0)
    d_d = np.where(l_t <= l_u, d_polygon, d_mixed)
    return np.where((N > 0) & (h_g > 0), d_d / (2.0 * np.pi), r)
