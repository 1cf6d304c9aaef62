"""Side-wall bulldozing resistance (Hegedus 1960, as used by Ishigami) and how it combines
with the shear forces.  Soil on wheel, wheel frame; the force opposes the sliding."""

from __future__ import annotations

import numpy as np


def hegedus_bulldozing_coefficients(phi, X_c):
    r"""Bulldozing coefficients of Hegedus (1960) as used by Ishigami (J05 eq 15):

    .. math:: D_1 = \cot X_c + \tan(X_c + \phi), \qquad
              D_2 = \cot X_c + \frac{\cot^2 X_c}{\cot\phi}

    Returns (D1, D2) [-]. For Toyoura (φ = 38°, Xc = 26°): 4.1006, 5.3346. J05's tabulated
    "D2 = 2.55" is D2/2 (it already holds the ½ of eq 24). Ishigami's C code evaluates
    cot²Xc·cotφ by a macro bug (spec §1, 'defects'); this is the intended form.
    """
    cot_xc = 1.0 / np.tan(X_c)
    return cot_xc + np.tan(X_c + phi), cot_xc + cot_xc * cot_xc * np.tan(phi)


def hegedus_bulldozing_resistance(h, c, gamma, D1, D2):
    r"""Bulldozing resistance per unit width of a blade of depth h [N/m] (thesis eq 24):

    .. math:: R_b(h) = D_1\left(c\,h + \tfrac12\,\gamma\,h^2 D_2\right)

    with γ = ρg the **weight** density (the thesis writes ρ). h < 0 gives 0.
    """
    h = np.maximum(h, 0.0)
    return D1 * (c * h + 0.5 * gamma * h * h * D2)


def bulldozing_ishigami_code(F_s, beta):
    r"""Bulldozing force components, Ishigami's Terradyn combination (spec §1 row 26):
    the projected side area scales the force by |sinβ| and it acts against the travel
    direction (cosβ, sinβ):

    .. math:: F_{bx} = -F_s|\sin\beta|\cos\beta,\qquad F_{by} = -\mathrm{sgn}(\beta)F_s\sin^2\beta

    Continuous, zero at β = 0 (the wall does not bulldoze moving parallel to itself).
    Returns (F_bx, F_by) [N].
    """
    sb = np.sin(beta)
    return -F_s * np.abs(sb) * np.cos(beta), -F_s * sb * np.abs(sb)


def bulldozing_jfr07(F_s, beta, beta0):
    r"""JFR 2007 / J05 form: the full bulldozing force laterally, no longitudinal part,
    :math:`F_{by} = -F_s\tanh(\beta/\beta_0)`, where the tanh (β0 [rad]) smooths the
    published sgn(β) jump at β = 0 (spec §4 step 6). Returns (F_bx, F_by) [N]."""
    return 0.0 * F_s, -F_s * np.tanh(beta / beta0)


def bulldozing_thesis_eq26(F_s, beta):
    r"""Thesis eq 26 with the lateral sign made to oppose the sliding:
    :math:`F_{bx} = -F_s\cos\beta,\ F_{by} = -F_s\sin\beta`. It keeps a spurious full drag
    F_s at β = 0 (about 9 % of the load for PFM2); kept only to reproduce the thesis."""
    return -F_s * np.cos(beta), -F_s * np.sin(beta)
