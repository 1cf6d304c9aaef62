"""Pressure–sinkage laws, contact angles and the Wong–Reece normal-stress distribution.

Pure functions of NumPy scalars or arrays (broadcasting), SI units.  They contain no
branching on values beyond ``np.minimum``/``np.maximum`` so that the JIT-compiled wheel
kernel (:mod:`moonraker_mj.terramechanics.kernel`) compiles the very same functions.

Angles θ are measured at the wheel centre from the downward terrain normal, positive
toward the front: the entry angle θf > 0, the exit angle θr < 0.
"""

from __future__ import annotations

import numpy as np


def reece_pressure_modulus(c, k_c_prime, k_phi_prime, gamma, b, n):
    r"""Reece (1965) pressure modulus in the common power-law form p = k·hⁿ.

    .. math:: p = (c\,k'_c + \gamma\,b\,k'_\phi)\left(\frac{h}{b}\right)^n
              \;\Rightarrow\; k = \frac{c\,k'_c + \gamma\,b\,k'_\phi}{b^n}

    Thesis eq 3 *corrected*: γ = ρg is the **weight** density [N/m³]; with the mass density
    the soil is about 10× too soft (spec §1 row 3).

    Parameters
    ----------
    c : cohesion [Pa];  k_c_prime, k_phi_prime : Reece moduli [-]
    gamma : weight density ρg [N/m³];  b : wheel width [m];  n : sinkage exponent [-]

    Returns
    -------
    k : pressure modulus [Pa/mⁿ]
    """
    return (c * k_c_prime + gamma * b * k_phi_prime) / b**n


def bekker_pressure_modulus(k_c, k_phi, b):
    r"""Bekker (1956) pressure modulus, thesis eq 2: :math:`p = (k_c/b + k_\phi)\,h^n`.

    Parameters: k_c [N/m^(n+1)], k_phi [N/m^(n+2)], b: plate (wheel) width [m].
    Returns k = k_c/b + k_phi [Pa/mⁿ].
    """
    return k_c / b + k_phi


def pressure_sinkage(h, k, n):
    r"""Power-law pressure–sinkage relation :math:`p = k\,\max(h, 0)^n` [Pa].

    Thesis eqs 2–3 with the modulus from :func:`reece_pressure_modulus` or
    :func:`bekker_pressure_modulus`; negative depth (no contact) gives zero pressure.
    """
    return k * np.maximum(h, 0.0) ** n


def entry_angle(h, r):
    r"""Entry angle :math:`\theta_f = \arccos(1 - h/r)` [rad], thesis eq 8 (J05 eq 4).

    Valid for 0 ≤ h ≤ r; h is clipped to that range (a buried wheel is flagged by the caller).
    """
    return np.arccos(1.0 - np.minimum(np.maximum(h, 0.0), r) / r)


def exit_angle(h, r, kappa):
    r"""Exit angle :math:`\theta_r = -\arccos(1 - \min(\kappa h, r)/r)` [rad].

    Thesis eq 9 **with the sign corrected**: θr lies behind the vertical (θr ≤ 0).
    κ is the rear/front sinkage ratio (Ishigami JFR 2007; Terradyn code).
    """
    return -np.arccos(1.0 - np.minimum(np.maximum(kappa * h, 0.0), r) / r)


def entry_angle_buried(h, r):
    r"""Entry angle of a wheel that may sink above its axle, :math:`\theta_f = \arccos(1 - h/r)`
    for 0 ≤ h ≤ 2r [rad] (> π/2 when h > r).

    The same geometry as :func:`entry_angle` (thesis eq 8) on the whole rim: Pavlov & Johnson
    (J. Terramechanics, github.com/robomechanics/3d-terramechanics) let the sinkage reach 1.5 r,
    and the CMU smooth wheel was measured 62–75 mm deep on its 58 mm radius when sliding sideways.
    """
    return np.arccos(1.0 - np.minimum(np.maximum(h, 0.0), 2.0 * r) / r)


def exit_angle_buried(h, r, kappa):
    r"""Exit angle :math:`\theta_r = -\arccos(1 - \min(\kappa h, 2r)/r)` [rad]: :func:`exit_angle`
    on the whole rim (the rear sinkage κh may pass the axle, see :func:`entry_angle_buried`)."""
    return -np.arccos(1.0 - np.minimum(np.maximum(kappa * h, 0.0), 2.0 * r) / r)


def max_stress_angle(theta_f, theta_r, s, a0, a1, eps=1e-9):
    r"""Angle of maximum normal stress :math:`\theta_m = (a_0 + a_1 s)\,\theta_f` [rad].

    Thesis eq 13 (Wong & Reece 1967; J05 eq 8), clamped strictly inside (θr, θf) so that
    the rear branch of the stress distribution stays defined (spec §4 step 3).
    """
    theta_m = (a0 + a1 * s) * theta_f
    return np.minimum(np.maximum(theta_m, theta_r + eps), theta_f - eps)


def fore_aft_mobilisation(beta, h, b, eps_p):
    r"""Share of the normal stresses' fore–aft resistance that a wheel travelling at slip angle β
    mobilises (sideways-ploughing submodel; deriv.):

    .. math:: m = 1 - \exp\left(-\frac{3\,b\,|\cot\beta|}{\varepsilon_p\,h}\right) \in [0, 1]

    The Wong–Reece stress leans toward the front of the contact (θm > 0, κ ≠ 1) because the wheel
    advances into the soil ahead of it: its front arc pushes that soil forward into passive
    failure, and the stresses' horizontal resultant −r b ∫σ sinθ dθ is the resistance of that
    front (the compaction and bulldozing resistance of a rolling wheel). A wheel travelling at a
    slip angle stays in front of a given strip of soil (a line along its heading) only while its
    width b crosses the strip, for b/|v_y|, and advances toward it meanwhile by
    b|v_x|/|v_y| = b|cot β|. Passive earth pressure is reached only after the soil is pushed by a
    share ε_p of the depth h (Δ/H ≈ 0.01 dense, 0.02 medium-dense, 0.04 loose sand: Clough &
    Duncan 1991, *Foundation Engineering Handbook*, ch. 6; Terzaghi 1943, ch. 4), mobilised here
    in the exponential form of Janosi & Hanamoto's shear (95 % at b|cot β| = ε_p h). So a wheel
    that rolls ahead (b cot β ≫ ε_p h: every slip angle but the last few degrees before 90°) meets
    the whole fore–aft resistance, and one sliding along its axle (β = ±90°, the soil met by its
    side face only) none: its contact is fore–aft symmetric. Rate independent, as the soil is: the
    direction of the travel counts, not its speed. The stresses' vertical part, and so the
    sinkage, are unchanged: for the normal stress mirrored fore and aft, ½(1 + m) σ(θ) +
    ½(1 − m) σ(−θ), the vertical resultant is the same and the horizontal one m times it.
    ε_p = 0 gives m = 1 (the base model). b, h [m]; β [rad]. Returns m [-].
    """
    d = eps_p * h * np.abs(np.sin(beta))
    return 1.0 - np.exp(-3.0 * b * np.abs(np.cos(beta)) / np.maximum(d, 1e-300))


def lateral_travel_share(beta):
    r"""Share of the travel that is sideways, :math:`1 - \cos\beta` ∈ [0, 1] (0 rolling straight,
    1 sliding along the axle), in the slip-angle sinkage submodel: the exponent of the
    pressure–sinkage law becomes :math:`n_{eff} = n + n_1 s_t + n_\beta (1 - \cos\beta)` (deriv.).

    Empirical, from the CMU smooth-wheel data (Pavlov & Johnson): at a given slip the sinkage
    grows from 26 mm at β = 0 to 75 mm at 90°; the exponent that reproduces each measured
    sinkage (other parameters as fitted up to 60°) grows with β as 0.6 (1 − cos β), RMS deviation
    0.10, except at the locked wheel, whose sinkage (50–62 mm) hardly depends on β. Sliding
    sideways, the wheel keeps ploughing into soil its side wall has loosened.
    """
    return 1.0 - np.cos(beta)


def rolling_travel_share(beta, w, p=2.0):
    r"""Slip-angle sinkage of the wheel whose rim turns, :math:`(1 - w)(1 - \cos\beta)^p` ∈ [0, 1],
    w the sliding share (:func:`kinematics.sliding_share`): the term of the exponent under the
    option ``slip_angle_sinkage = rolling_sliding``, :math:`n_{eff} = n + n_1 s_t + n_\beta
    (1 - w)(1 - \cos\beta)^p + n_{\beta s} w \sin|\beta|` (deriv.), p the option
    ``slip_angle_power`` (default 2; the CMU sand is made for 3: a steeper growth between 60° and
    75° predicts the 75° sinkage from the other slip angles, docs/findings/cmu.md).

    Empirical, from the CMU smooth-wheel data (Pavlov & Johnson): at the measured sinkage the soil
    under a driven wheel (s > 0) is too stiff by a factor that grows slowly up to β = 45° and fast
    beyond (1.0–1.4 at 45°, 2.5–3.6 at 75°), while a locked wheel's grows as sin β (1.4 at 15°, 1.8
    at 75°); 1 − cos β, one law for both, fits neither (docs/findings/cmu.md).
    """
    return (1.0 - w) * (1.0 - np.cos(beta)) ** p


def sliding_travel_share(beta, w):
    r"""Slip-angle sinkage of the sliding wheel, :math:`w \sin|\beta|` ∈ [0, 1], w the sliding
    share (:func:`kinematics.sliding_share`; 1 for a locked wheel): the exponent gains
    :math:`n_{\beta s} w \sin|\beta|` (sliding-sinkage submodel; empirical, CMU data, see
    :func:`rolling_travel_share`). Zero at β = 0, where the slip sinkage n1 s_t and the skid
    sinkage n_w w (:func:`skid_share`) cover the braked wheel."""
    return w * np.abs(np.sin(beta))


def skid_share(w):
    r"""Skid sinkage, :math:`w` ∈ [0, 1], the sliding share (:func:`kinematics.sliding_share`):
    the exponent gains :math:`n_w w` (skid-sinkage submodel, deriv.), so that at β = 0 it is
    :math:`n + (n_1 + n_w)|s|` for a braked wheel (w = −s) and :math:`n + n_1 s` for a driven one
    (w = 0): a separate skid coefficient, as in Pavlov & Johnson's model for skid (the CMU
    authors' repository, github.com/robomechanics/3d-terramechanics).

    Empirical, from the CMU smooth-wheel data: at β = 0 a locked wheel sinks 50 mm, a driven one at
    slip 0.9 only 26 mm (n1 |s| alone gives them the same exponent), and the locked wheel's
    sinkage hardly depends on β (50–53 mm from 0° to 75°), which the sliding term w sin|β| alone
    cannot give (docs/findings/cmu.md)."""
    return w


def wong_reece_front_depth(theta, theta_f, r):
    r"""Equivalent depth in front of the max-stress angle, θm ≤ θ ≤ θf:
    :math:`h(\theta) = r(\cos\theta - \cos\theta_f)` [m] (thesis eq 12, first branch),
    clipped at 0 (the bracket may round slightly negative, spec §1 row 12)."""
    return np.maximum(r * (np.cos(theta) - np.cos(theta_f)), 0.0)


def wong_reece_rear_depth(theta, theta_f, theta_r, theta_m, r):
    r"""Equivalent depth behind the max-stress angle, θr ≤ θ < θm (thesis eq 12, second branch):

    .. math:: h(\theta) = r\left[\cos\left(\theta_f - \frac{\theta-\theta_r}{\theta_m-\theta_r}
              (\theta_f-\theta_m)\right) - \cos\theta_f\right]

    Wong & Reece (1967): the rear stress is the front stress mapped linearly from
    [θr, θm] onto [θf, θm], so that σ(θr) = 0 and σ is continuous at θm. Clipped at 0.
    """
    theta_eq = theta_f - (theta - theta_r) / (theta_m - theta_r) * (theta_f - theta_m)
    return np.maximum(r * (np.cos(theta_eq) - np.cos(theta_f)), 0.0)


def wong_reece_normal_stress(theta, theta_f, theta_r, theta_m, r, k, n):
    r"""Normal stress under a rigid wheel, σ(θ) [Pa] (thesis eq 12; Wong & Reece 1967):
    the pressure–sinkage law evaluated at the equivalent depth of
    :func:`wong_reece_front_depth` (θ ≥ θm) or :func:`wong_reece_rear_depth` (θ < θm).
    With the Reece modulus this is σ = (c k'c + γ b k'φ)(r/b)ⁿ [cosθ − cosθf]ⁿ.
    Zero outside [θr, θf]. Array convenience; the kernel calls the two branches directly.
    """
    theta = np.asarray(theta, dtype=float)
    front = wong_reece_front_depth(theta, theta_f, r)
    rear = wong_reece_rear_depth(theta, theta_f, theta_r, theta_m, r)
    h = np.where(theta >= theta_m, front, rear)
    inside = (theta >= theta_r) & (theta <= theta_f)
    return np.where(inside, pressure_sinkage(h, k, n), 0.0)


def static_load_linear(theta_s, r, b, k):
    r"""Closed form of thesis eq 6 for n = 1 (symmetric static contact, no shear):

    .. math:: W = \int_{-\theta_s}^{\theta_s} k\,r(\cos\theta-\cos\theta_s)\,b\,r\cos\theta\,d\theta
              = b\,r^2 k\,(\theta_s - \sin\theta_s\cos\theta_s)

    Used to check the numerical static-sinkage solver (spec §3.1 a). Returns W [N].
    """
    return b * r * r * k * (theta_s - np.sin(theta_s) * np.cos(theta_s))


def bekker_towed_wheel_sinkage(W, r, b, k_c, k_phi, n):
    r"""Bekker's small-sinkage closed form for a towed rigid wheel (front contact only):

    .. math:: z_0 = \left[\frac{3W}{(3-n)(k_c + b k_\phi)\sqrt{D}}\right]^{2/(2n+1)},\quad D = 2r

    Bekker (1956); Wong, *Theory of Ground Vehicles*, eq 2.57. A sanity bound only: its
    error grows with sinkage and with n (spec §3.1 c). Returns z0 [m].
    """
    return (3.0 * W / ((3.0 - n) * (k_c + b * k_phi) * np.sqrt(2.0 * r))) ** (2.0 / (2.0 * n + 1.0))


def bekker_compaction_resistance(z0, b, k_c, k_phi, n):
    r"""Bekker compaction (motion) resistance of a rigid wheel at sinkage z0:
    :math:`R_c = b\,(k_c/b + k_\phi)\,z_0^{n+1}/(n+1)` [N] (Bekker 1956; Wong eq 2.59)."""
    return b * (k_c / b + k_phi) * z0 ** (n + 1.0) / (n + 1.0)
