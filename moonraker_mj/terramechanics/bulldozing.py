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


def passive_side_wall_force(h, r, c, gamma, N_phi):
    r"""Rankine passive resistance of the wheel's side face, the disc of radius r buried to
    depth h (0 ≤ h ≤ 2r), pushed sideways into the soil [N]:

    .. math:: F_s = \int_{A(h)} \left(N_\phi\,\gamma z + 2c\sqrt{N_\phi}\right) dA
              = N_\phi\gamma\left[(h - r)A + \tfrac23 (2rh - h^2)^{3/2}\right] + 2c\sqrt{N_\phi}\,A

    with z the depth below the soil surface, :math:`A = r^2\arccos\frac{r-h}{r} - (r-h)\sqrt{2rh-h^2}`
    the submerged circular segment and :math:`N_\phi = \tan^2(45° + \phi/2)` (Rankine; Terzaghi
    1943, ch. 4). The alternative to Ishigami's strip integral of the Hegedus blade law
    (:func:`hegedus_bulldozing_resistance`): the whole face as one retaining wall in passive
    failure, valid also when the wheel is buried above its axle. Plane-strain Rankine, so no
    3-D wedge (side) effect and no wall friction; the force is horizontal. (deriv.)
    """
    h = np.minimum(np.maximum(h, 0.0), 2.0 * r)
    q = np.sqrt(np.maximum(2.0 * r * h - h * h, 0.0))
    A = r * r * np.arccos(np.minimum(np.maximum((r - h) / r, -1.0), 1.0)) - (r - h) * q
    first_moment = (h - r) * A + 2.0 / 3.0 * q ** 3  # ∫ z dA
    return N_phi * gamma * first_moment + 2.0 * c * np.sqrt(N_phi) * A


def rankine_front_wall_force(h, b, c, gamma, N_phi):
    r"""Rankine passive resistance of the rim's front face, b wide and buried to depth h
    (0 ≤ h ≤ 2r), pushed forward into the soil [N]:

    .. math:: F_w = b\left(\tfrac12 N_\phi\,\gamma\,h^2 + 2c\sqrt{N_\phi}\,h\right)

    with :math:`N_\phi = \tan^2(45° + \phi/2)` (Rankine; Terzaghi 1943, ch. 4): the wedge a
    skidding wheel pushes ahead of its rim. The front-face counterpart of
    :func:`passive_side_wall_force`, plane-strain, no wall friction (h ≤ 1.5 r in the model).
    """
    h = np.maximum(h, 0.0)
    return b * (0.5 * N_phi * gamma * h * h + 2.0 * c * np.sqrt(N_phi) * h)


def skid_bulldozing(F_w, w, beta):
    r"""Skid bulldozing, the front wall's force on a braked or locked wheel (deriv.): the wedge
    is pushed only as far as the rim does not roll over it, so the passive force F_w
    (:func:`rankine_front_wall_force`) is mobilised by the sliding share w ∈ [0, 1]
    (:func:`kinematics.sliding_share`: 1 locked, 0 once the rim turns at the travel speed) and
    it acts against the travel direction (cos β, sin β):

    .. math:: F_{wx} = -w F_w \cos\beta,\qquad F_{wy} = -w F_w \sin\beta

    A wheel whose rim turns at least at the travel speed (w = 0) carries none: its rim drags the
    soil under the wheel instead of pushing it ahead. A wheel rolling freely at a slip angle has
    w = 1 − cos β > 0, so the term also resists its sideways sliding, on top of the side wall: it
    is an empirical sled term, isotropic in the travel direction and mobilised by w, from the CMU
    smooth-wheel data, where a locked wheel sunk to 50 mm meets about twice its load at every slip
    angle up to 75° (docs/findings/cmu.md); the ploughing that Pavlov & Johnson model for skid. The
    front face's normal stresses on the arc (θ up to θf) are also in the Wong–Reece σ(θ): the wall
    is the wedge's passive failure ahead of it, which the pressure–sinkage law does not hold.
    Returns (F_wx, F_wy) [N].
    """
    return -w * F_w * np.cos(beta), -w * F_w * np.sin(beta)


def skid_side_wall(F_s, w, beta, k_w):
    r"""Skid side wall (deriv.; empirical in its scale, CMU data): the extra lateral push of the side
    wall on a wheel whose rim does not roll with its travel. Ishigami's combination
    (:func:`bulldozing_ishigami_code`) projects the face onto the travel, F_s|sin β|, and turns the
    force along the travel, so only F_s sin²β of it pushes across; Pavlov & Johnson's side wall for
    skid pushes across with the projected force itself, F_s|sin β|. The sliding share w ∈ [0, 1]
    (:func:`kinematics.sliding_share`: 1 locked, 0 once the rim turns at the travel speed) moves the
    lateral part from the first toward the second,

    .. math:: \Delta F_{by} = -\operatorname{sgn}(\beta)\,k_w\,w\,F_s\,|\sin\beta|\,(1 - |\sin\beta|)

    (k_w = 1: the whole sliding share at Pavlov & Johnson's |sin β|). Zero straight ahead and
    sliding along the axle (where the two forms agree), zero for a rim that turns at least at the
    travel speed, continuous, odd in β; the longitudinal part F_s|sin β| cos β is unchanged. Why: in
    the CMU smooth-wheel data the locked wheel at 15–60° meets a force turned 3–6° further across
    its heading than the travel-aligned sled laws give, its side force 20–30 % of the load too
    small while its drawbar pull is too large (docs/findings/cmu.md). Returns ΔF_by [N].
    """
    sb = np.abs(np.sin(beta))
    return -np.sign(beta) * k_w * w * F_s * sb * (1.0 - sb)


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


def side_wall_relief(u, k_r):
    r"""Side-wall relief of a driven rim (deriv.; empirical in its rate, CMU data): the share of
    the side wall's longitudinal force F_bx that remains when the rim out-runs the travel,

    .. math:: F_{bx}' = F_{bx}\,e^{-k_r \max(u, 0)},\qquad u = \frac{r\omega - v_x}{|v|}

    with u the rim's forward slip speed over the travel speed
    (:func:`kinematics.rim_excess_speed_ratio`) and k_r ≥ 0 (0: off, Ishigami's side wall). A
    driven rim shears the soil under and beside it backward at its slip speed, so the soil the
    side face pushes is carried back with it and the face meets less resistance along the heading;
    a braked, locked or freely rolling wheel (u ≤ 0) keeps the whole wall. The lateral part, what
    the face pushes sideways, is unchanged. Why: in the CMU smooth-wheel data a wheel whose rim
    turns 4–10 times faster than it travels pulls 0.05–0.12 W forward at 45–75°, as much as at 0°,
    while Ishigami's wall F_s|sin β| cos β takes 0.16–0.19 W of its pull (docs/findings/cmu.md).
    Returns the factor on F_bx [-].
    """
    return np.exp(-k_r * np.maximum(u, 0.0))


def side_face_shear(N_f, F_s, h, r, c, delta, gamma, N_phi, mu, mu_y, nodes, weights):
    r"""Shear of the soil on the wheel's leading side face (deriv.; CMU data): the face that pushes
    the side wall carries, besides the wall's normal push N_f, a shear stress of the rim's
    interface strength that opposes the face's sliding in its own plane,

    .. math:: \boldsymbol\tau = -(c + p\tan\delta)\,\frac{(u_x, u_z)}{|\mathbf u|},\qquad
              \mathbf u/\omega = (\mu + z',\ \mu_y,\ -x')

    over the submerged circular segment of the face (x', z' about the axle, the soil surface at
    z' = h − r), with p(d) = (N_φ γ d + 2c√N_φ) N_f / F_s the Rankine passive pressure
    (F_s its integral, :func:`passive_side_wall_force` at the same h) rescaled to carry N_f, d = h − r − z' the
    depth. The face's velocity u relative to the soil is the wheel's travel (v_x, v_y) plus its
    spin ω about the axle; its normal part v_y is the push (carried by p), so it mobilises no
    traction of its own but takes its share of the direction, as the rim's lateral slip does in
    the isotropic shear (so a face that slides in its plane slower than it pushes carries
    proportionally less). A driven rim (rω > v_x) slides the face's lower part backward and is
    pushed forward; a braked or locked one slides it forward and is held back, and so is a freely
    rolling one (μ = r: every point of the face turns forward about the rim's lowest, the
    instantaneous centre; about 3/4 of the locked drag on a face buried to its axle). The vertical
    part cancels over the segment (symmetric in x').
    μ = v_x/ω, μ_y = |v_y|/ω are the kinematic lengths (:mod:`.shear`); nodes, weights a
    Gauss–Legendre rule on [−1, 1], used in z' on [−r, min(h − r, r)] and in x' on [0, √(r² − z'²)]
    (the integrand is even in x'). Scalar inputs (it is a quadrature; compiled into the kernel).

    Returns (ΔF_x [N], ΔM_y [N m]), soil on wheel, moment about the axle; zero for N_f ≤ 0.
    """
    h = min(max(h, 0.0), 2.0 * r)
    if not (N_f > 0.0 and h > 0.0 and F_s > 0.0):
        return 0.0, 0.0
    scale = N_f / F_s
    tan_d = np.tan(delta)
    z_s = h - r
    z_hi = min(z_s, r)
    hz = 0.5 * (z_hi + r)
    mz = 0.5 * (z_hi - r)
    fx = 0.0
    my = 0.0
    for i in range(nodes.shape[0]):
        z = mz + hz * nodes[i]
        a = np.sqrt(max(r * r - z * z, 0.0))
        p = scale * (N_phi * gamma * (z_s - z) + 2.0 * c * np.sqrt(N_phi))
        tau = c + p * tan_d
        ux = mu + z
        for j in range(nodes.shape[0]):
            x = 0.5 * a * (1.0 + nodes[j])
            wgt = 2.0 * hz * weights[i] * 0.5 * a * weights[j]  # both halves of the even integrand
            nrm = np.sqrt(ux * ux + mu_y * mu_y + x * x)
            if nrm > 0.0:
                fx -= wgt * tau * ux / nrm
                my -= wgt * tau * (z * ux + x * x) / nrm
    return fx, my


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
