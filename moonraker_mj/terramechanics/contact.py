"""Compiled evaluation of one wheel–soil contact at a given sinkage (spec §4 steps 3–7).

What the compiled code shares: the option codes (:data:`CODES`), the layout of one evaluation's
outputs (:data:`OUTPUTS`, ``I_*``), its status flags, and the parameter record
(:class:`KernelParams`); then the contact itself: the entry, exit and max-stress angles, the
stresses on Gauss–Legendre nodes of the contact's segments (split where the integrand turns
sharply: :func:`breakpoints`), their forces and moments, side-wall and skid bulldozing, the
grousers (:func:`evaluate_contact`). The sinkage solve and the entry points are in :mod:`.kernel`.

Frame and signs: wheel frame x forward, y left along the axle, z up the terrain normal;
forces and moments of the soil on the wheel, moments about the wheel centre. The contact is
evaluated for |β| and forward rolling; the callers apply the exact lateral symmetry (Fy, Mx,
Mz odd in β) and the reverse mirror.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numba as nb
import numpy as np

from .._jitcache import guard_module
from .compiled import (
    bulldozing_ishigami_code, bulldozing_jfr07, bulldozing_thesis_eq26, entry_angle, entry_angle_buried, exit_angle,
    exit_angle_buried, fore_aft_mobilisation,
    hegedus_bulldozing_resistance, ishigami_shear_modulus, janosi_hanamoto_shear, lateral_shear_displacement,
    lateral_travel_share, longitudinal_shear_displacement, max_stress_angle, mohr_coulomb_shear_strength,
    passive_side_wall_force, pressure_sinkage, rankine_front_wall_force, rear_ratio_slip_dependent,
    rim_excess_speed_ratio, rolling_travel_share, side_face_shear, side_wall_relief, skid_bulldozing, skid_share,
    skid_side_wall,
    sliding_share, sliding_travel_share, strain_softening, sutoh_grouser_force, sutoh_grouser_moment, total_slip,
    wong_reece_front_depth, wong_reece_rear_depth)

# option codes (strings of options.OPTIONS -> ints for the compiled code)
CODES = {
    "shear": {"anisotropic": 0, "isotropic": 1},
    "rear_ratio": {"constant": 0, "slip_dependent": 1},
    "bulldozing": {"ishigami_code": 0, "jfr07": 1, "thesis_eq26": 2, "none": 3},
    "yaw_moment": {"exact": 0, "theta_m_lever": 1},
    "side_wall": {"hegedus_strips": 0, "passive_segment": 1},
    "grousers": {"none": 0, "full_revolution": 1, "thesis_window": 2},
    "grouser_lever": {"exact": 0, "two_thirds": 1},
    "sinkage_limit": {"rim": 0, "buried": 1},
    "slip_angle_sinkage": {"one_minus_cos": 0, "rolling_sliding": 1},
}

# output layout of one evaluation
OUTPUTS = (
    "sinkage_m", "theta_f", "theta_r", "theta_m",
    "Fx", "Fy", "Fz", "Mx", "My", "Mz",
    "Fu", "Fs", "Fx_sigma", "Fxg", "Fzg", "Myg", "status",
)
NOUT = len(OUTPUTS)
(I_H, I_THF, I_THR, I_THM, I_FX, I_FY, I_FZ, I_MX, I_MY, I_MZ,
 I_FU, I_FS, I_FXSIG, I_FXG, I_FZG, I_MYG, I_STATUS) = range(NOUT)

# status values (bit flags)
OK, NO_CONTACT, BOGGED = 0, 1, 2

H_MAX_FRACTION = 0.999  # sinkage is solved on (0, 0.999 r) (option sinkage_limit = rim)
H_MAX_FRACTION_BURIED = 1.5  # ... or on (0, 1.5 r) (sinkage_limit = buried)


class KernelParams(NamedTuple):
    """Everything the compiled kernel needs, SI, with option codes (see :data:`CODES`)."""

    r: float          # rim radius [m]
    b: float          # width [m]
    r_e: float        # slip radius: r, or the grouser effective radius [m]
    n_g: float        # number of grousers
    h_g: float        # grouser height [m]
    c: float          # cohesion [Pa]
    phi: float        # friction angle [rad]
    delta: float      # the rim's friction angle [rad]: δ ≤ φ, φ unless set (SoilParameters.rim_friction_angle)
    n: float          # sinkage exponent
    k: float          # pressure modulus, p = k h^n [Pa/m^n]
    k_num: float      # Reece: c k'c + γ b k'φ [Pa], so that k = k_num / b^n (0 for Bekker)
    n1: float         # slip-sinkage: n_eff = n + n1 s_t (Ding et al. 2011; 0: off)
    n_beta: float     # slip-angle sinkage: n_eff += n_beta (1 − cos β), or (1 − w)(1 − cos β)² (0: off)
    n_beta_s: float   # sliding sinkage: n_eff += n_beta_s w sin|β|, w the sliding share (0: off)
    n_w: float        # skid sinkage: n_eff += n_w w (0: off)
    fs_scale: float   # side-wall bulldozing scale (1: as modelled)
    fw_scale: float   # skid bulldozing: scale of the front wall's passive force (0: off)
    k_relief: float   # side-wall relief: rate k_r of the x part's fade with the rim's slip speed (0: off)
    face_shear: float  # side-face shear: scale of the leading side face's interface strength (0: off)
    k_skid_wall: float  # skid side wall: share k_w of the sliding share's side wall pushing across at F_s|sin β| (0: off)
    eps_p: float      # fore–aft mobilisation: the passive mobilisation strain ε_p of the normal stresses' x part (0: off)
    k_res: float      # strain softening: residual share K_r of the shear strength (1: off)
    j_soft: float     # its softening length j_s [m]
    g_scale: float    # grouser effectiveness (1: as modelled)
    k_speed: float    # lateral rate sensitivity k_v (0: rate independent)
    v_ref: float      # its reference speed [m/s]
    gamma: float      # weight density ρg [N/m^3]
    a0: float
    a1: float
    kappa: float
    kp0: float        # κ(s) polynomial
    kp1: float
    kp2: float
    kx0: float
    kx1: float
    kx2: float
    ky0: float
    ky1: float
    ky2: float
    beta_clip: float
    k_iso: float
    D1: float
    D2: float
    N_phi: float
    beta0: float      # smoothing angle of the jfr07 bulldozing form [rad]
    shear: int
    rear: int
    bulldozing: int
    yaw: int
    side_wall: int    # 0 Hegedus strips, 1 passive segment
    grousers: int
    lever: int
    buried: int       # sinkage_limit: 0 rim (h < 0.999 r), 1 buried (h < 1.5 r)
    sas: int          # slip_angle_sinkage: 0 one_minus_cos, 1 rolling_sliding
    sas_p: float      # its power p of (1 − w)(1 − cos β)^p (option slip_angle_power)
    h_max: float      # largest sinkage solved for [m]
    k_load: float     # the load falls with the sinkage, W − k_load h (a test rig's, :func:`loading.rig_load_law`) [N/m]; 0: constant
    gl_x: np.ndarray  # Gauss–Legendre nodes on [-1, 1]
    gl_w: np.ndarray  # and weights


@nb.njit(cache=True)
def _stress(P, k, n, th, thf, thr, thm):
    """σ(θ), Wong–Reece: front branch on [θm, θf], rear branch on [θr, θm)."""
    if th >= thm:
        hq = wong_reece_front_depth(th, thf, P.r)
    else:
        hq = wong_reece_rear_depth(th, thf, thr, thm, P.r)
    return pressure_sinkage(hq, k, n)


@nb.njit(cache=True)
def _pressure_law(P, mu, muy, ab):
    """(k, n) of the pressure–sinkage law: with the slip-sinkage submodel n = n0 + n1 s_t
    (Ding et al. 2011, with the total slip s_t of :func:`kinematics.total_slip`), the slip-angle
    sinkage n_β (1 − cos β) (:func:`pressure_sinkage.lateral_travel_share`) or, under the option
    slip_angle_sinkage = rolling_sliding, n_β (1 − w)(1 − cos β)^p
    (:func:`pressure_sinkage.rolling_travel_share`), the sliding sinkage n_βs w sin|β|
    (:func:`pressure_sinkage.sliding_travel_share`), the skid sinkage n_w w
    (:func:`pressure_sinkage.skid_share`), w the sliding share, and for Reece
    k = (c k'c + γ b k'φ)/b^n."""
    if P.n1 == 0.0 and P.n_beta == 0.0 and P.n_beta_s == 0.0 and P.n_w == 0.0:
        return P.k, P.n
    n = P.n
    if P.n1 != 0.0:
        n += P.n1 * total_slip(mu, muy, P.r_e)
    if P.n_beta != 0.0 and P.sas == 0:
        n += P.n_beta * lateral_travel_share(ab)
    if P.n_beta_s != 0.0 or P.n_w != 0.0 or (P.n_beta != 0.0 and P.sas == 1):
        w = sliding_share(mu, muy, P.r_e)
        if P.sas == 1:
            n += P.n_beta * rolling_travel_share(ab, w, P.sas_p)
        n += P.n_beta_s * sliding_travel_share(ab, w) + P.n_w * skid_share(w)
    n = max(n, 0.05)
    if P.k_num > 0.0:
        return P.k_num / P.b ** n, n
    return P.k, n


@nb.njit(cache=True)
def _grouser_terms(P, sig, s_plus, th):
    """(fg cosθ, fg sinθ, axle-moment magnitude) of one grouser at angle θ."""
    fg = sutoh_grouser_force(sig, s_plus, P.b, P.h_g, P.c, P.gamma, P.N_phi)
    if P.lever == 0:
        tg = sutoh_grouser_moment(sig, s_plus, P.b, P.r, P.h_g, P.c, P.gamma, P.N_phi)
    else:
        tg = (P.r + 2.0 * P.h_g / 3.0) * fg
    return fg * math.cos(th), fg * math.sin(th), tg


@nb.njit(cache=True)
def _jx_root(P, thf, mu, a, b, rising):
    """The zero of j_x(θ) = r(θf − θ) − μ(sinθf − sinθ) in (a, b), where j_x is monotone
    (rising or falling in θ), by bisection; NaN where it has none there."""
    ga = longitudinal_shear_displacement(a, thf, P.r, mu)
    gb = longitudinal_shear_displacement(b, thf, P.r, mu)
    if not (b > a and ((ga < 0.0 < gb) if rising else (gb < 0.0 < ga))):
        return math.nan
    for _ in range(44):  # (b − a) < π: to 2⁻⁴⁴ π, 2 × 10⁻¹³ rad
        m = 0.5 * (a + b)
        if (longitudinal_shear_displacement(m, thf, P.r, mu) < 0.0) == rising:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


@nb.njit(cache=True)
def breakpoints(P, thr, thf, mu):
    """Angles inside (θr, θf), besides θm, where the integrand turns sharply (NaN where absent);
    the quadrature is split at each.

    A skidding rim (μ = v_x/ω > r) has a slip velocity r − μ cosθ = −ω⁻¹ dj_x/dθ that changes
    sign at ±θ*, cos θ* = r/μ. The isotropic shear's direction follows it and turns round there
    (a jump of 2τ at β = 0, a steep turn at small β). j_x itself, monotone between ±θ* and
    beyond them, can cross zero inside a deep contact, once in (−θ*, θ*) and once below −θ*:
    there the anisotropic τ_x changes sign steeply (for a locked wheel sunk past its axle, at
    θ = π − θf, it jumps by 2τ) and the isotropic |j| has a V. The
    Hegedus strips of a wheel sunk past its axle stop at ±π/2. A Gauss–Legendre rule across such
    a point is off by up to a node's weight × the jump, and its error jumps whenever a parameter
    moves a node across it (0.2–0.3 N, about 1 % of the load, at θ* on the CMU wheel near free
    rolling).
    """
    nan = math.nan
    ts_lo, ts_hi, r_a, r_b = nan, nan, nan, nan
    if mu > P.r:
        ts = math.acos(P.r / mu)
        if P.shear != 0:
            ts_lo, ts_hi = -ts, ts
        if thf > ts:  # j_x > 0 on (θ*, θf): falls below 0 toward −θ*?
            r_a = _jx_root(P, thf, mu, max(-ts, thr), ts, True)
        if thr < -ts:  # and back above 0 toward θr?
            r_b = _jx_root(P, thf, mu, thr, -ts, False)
    strips = P.buried != 0 and P.side_wall == 0 and P.bulldozing != 3
    h_lo = -0.5 * math.pi if strips else nan
    h_hi = 0.5 * math.pi if strips else nan
    return (ts_lo, ts_hi, r_a, r_b, h_lo, h_hi)


@nb.njit(cache=True)
def evaluate_contact(P, s, ab, mu, muy, h, out, full):
    """All outputs at slip s, |slip angle| ab, rim sinkage h (spec §4 steps 3–7).

    mu, muy are the kinematic lengths μ = vx/ω, μ_y = |vy|/ω of :mod:`.shear`; the outputs
    are for β ≥ 0 and forward rolling (the callers apply the lateral symmetry and the
    reverse mirror).
    ``full=False`` computes only what the sinkage balance needs (Fz + Fzg).

    A compiled kernel whose length is the physics: the steps of spec §4 in order, each
    commented (angles; moduli; the quadrature of σ and τ over the contact's segments with the
    grousers; the stresses' forces and moments; side-wall, skid and side-face bulldozing). It is
    the innermost loop of a table build and of a direct simulation, so it keeps its
    accumulators in registers rather than in arrays passed between functions.
    """
    for i in range(NOUT):
        out[i] = 0.0
    out[I_H] = h
    if h <= 0.0:
        out[I_STATUS] = NO_CONTACT
        return
    # step 3: angles
    kap = P.kappa if P.rear == 0 else rear_ratio_slip_dependent(s, P.kp0, P.kp1, P.kp2)
    if P.buried == 0:
        thf = entry_angle(h, P.r)
        thr = exit_angle(h, P.r, kap)
    else:
        thf = entry_angle_buried(h, P.r)
        thr = exit_angle_buried(h, P.r, kap)
    thm = max_stress_angle(thf, thr, s, P.a0, P.a1, 1e-9)
    out[I_THF] = thf
    out[I_THR] = thr
    out[I_THM] = thm
    if thf - thr < 1e-9:
        out[I_STATUS] = NO_CONTACT
        return
    # step 4: shear moduli, stresses on Gauss–Legendre nodes of the contact's segments
    kp, npw = _pressure_law(P, mu, muy, ab)
    if P.shear == 0:
        kx = ishigami_shear_modulus(ab, P.kx0, P.kx1, P.kx2, P.beta_clip)
        ky = ishigami_shear_modulus(ab, P.ky0, P.ky1, P.ky2, P.beta_clip)
    else:
        kx = P.k_iso
        ky = P.k_iso
    grousers = P.grousers != 0 and P.n_g > 0.0 and s > 0.0
    window = False
    if grousers and P.grousers == 2:
        window = 2.0 * math.pi / P.n_g < thf - thr
    s_plus = min(max(s, 0.0), 1.0)
    fx_tau = 0.0
    fx_sig = 0.0
    fz = 0.0
    fu = 0.0
    t_int = 0.0
    mz_int = 0.0
    mx_int = 0.0
    fs = 0.0
    gx = 0.0
    gz = 0.0
    gm = 0.0
    nn = P.gl_x.shape[0]
    # segments: [θr, θf] split at θm, where σ has its kink, and at the breakpoints inside it
    # (each next end the least of them above the last; no array, this is the inner loop)
    cuts = breakpoints(P, thr, thf, mu)
    hi = thr
    while hi < thf:
        lo = hi
        hi = thf
        if lo + 1e-12 < thm < hi:
            hi = thm
        for t in cuts:
            if lo + 1e-12 < t < hi - 1e-12:
                hi = t
        half = 0.5 * (hi - lo)
        mid = 0.5 * (hi + lo)
        for i in range(nn):
            th = mid + half * P.gl_x[i]
            w = half * P.gl_w[i]
            cth = math.cos(th)
            sth = math.sin(th)
            sig = _stress(P, kp, npw, th, thf, thr, thm)
            tmax = mohr_coulomb_shear_strength(sig, P.c, P.delta)
            jx = longitudinal_shear_displacement(th, thf, P.r, mu)
            jy = lateral_shear_displacement(th, thf, muy)
            if P.shear == 0:
                tx = janosi_hanamoto_shear(tmax, jx, kx)
                ty = -janosi_hanamoto_shear(tmax, jy, ky)
                if P.k_res != 1.0:
                    tx *= strain_softening(jx, P.k_res, P.j_soft)
                    ty *= strain_softening(jy, P.k_res, P.j_soft)
            else:
                # isotropic: magnitude from |j|, direction along the slip velocity
                jt = math.sqrt(jx * jx + jy * jy)
                tau = janosi_hanamoto_shear(tmax, jt, kx)
                if P.k_res != 1.0:
                    tau *= strain_softening(jt, P.k_res, P.j_soft)
                vsx = P.r - mu * cth
                vsy = muy
                nrm = math.sqrt(vsx * vsx + vsy * vsy)
                if nrm > 0.0:
                    tx = tau * vsx / nrm
                    ty = -tau * vsy / nrm
                else:
                    tx = 0.0
                    ty = 0.0
            fx_tau += w * tx * cth
            fx_sig -= w * sig * sth
            fz += w * (tx * sth + sig * cth)
            if full:
                fu += w * ty
                t_int += w * tx
                mz_int += w * ty * sth
                mx_int += w * ty * cth
                if P.bulldozing != 3 and P.side_wall == 0 and (P.buried == 0 or cth > 0.0):
                    hg = wong_reece_front_depth(th, thf, P.r)
                    # strip width r − h cosθ; it only turns negative for a wheel buried past its axle
                    fs += w * hegedus_bulldozing_resistance(hg, P.c, P.gamma, P.D1, P.D2) * max(P.r - hg * cth, 0.0)
            if grousers and not window:
                a, bz, m = _grouser_terms(P, sig, s_plus, th)
                gx += w * a
                gz += w * bz
                gm += w * m
    if window:
        # thesis eq 36, second case: one grouser pitch centred on θm, inside the contact
        # (split at θm, where σ has its kink)
        for seg in range(2):
            lo = max(thm - math.pi / P.n_g, thr) if seg == 0 else thm
            hi = thm if seg == 0 else min(thm + math.pi / P.n_g, thf)
            half = 0.5 * (hi - lo)
            mid = 0.5 * (hi + lo)
            for i in range(nn):
                th = mid + half * P.gl_x[i]
                w = half * P.gl_w[i]
                a, bz, m = _grouser_terms(P, _stress(P, kp, npw, th, thf, thr, thm), s_plus, th)
                gx += w * a
                gz += w * bz
                gm += w * m
    rb = P.r * P.b
    avg = P.g_scale * P.n_g / (2.0 * math.pi)
    out[I_FZG] = avg * gz
    out[I_FZ] = rb * fz + out[I_FZG]
    if not full:
        return
    # step 5: forces and moments of the stresses
    if P.eps_p != 0.0:
        # fore–aft mobilisation: the stresses' x part needs the wheel to advance into the soil
        fx_sig *= fore_aft_mobilisation(ab, h, P.b, P.eps_p)
    out[I_FXSIG] = rb * fx_sig
    out[I_FXG] = avg * gx
    out[I_MYG] = -avg * gm
    fu *= rb
    fx = rb * (fx_tau + fx_sig) + out[I_FXG]
    my = -P.r * rb * t_int + out[I_MYG]
    mz = P.r * rb * mz_int
    mx = P.r * rb * mx_int
    # step 6: side-wall bulldozing
    if P.side_wall == 1 and P.bulldozing != 3:
        fs = passive_side_wall_force(h, P.r, P.c, P.gamma, P.N_phi)
    fs_tot = P.fs_scale * fs
    fbx = 0.0
    fby = 0.0
    if P.bulldozing == 0:
        fbx, fby = bulldozing_ishigami_code(fs_tot, ab)
    elif P.bulldozing == 1:
        fbx, fby = bulldozing_jfr07(fs_tot, ab, P.beta0)
    elif P.bulldozing == 2:
        fbx, fby = bulldozing_thesis_eq26(fs_tot, ab)
    if P.k_skid_wall != 0.0 and P.bulldozing == 0:
        # skid side wall: a rim that does not roll with its travel pushes its side wall across at
        # the projected force F_s|sin β| (Pavlov & Johnson) rather than F_s sin²β, by its sliding share
        fby += skid_side_wall(fs_tot, sliding_share(mu, muy, P.r_e), ab, P.k_skid_wall)
    fby_wall = fby  # the side wall's push on the face (the skid side wall's with it), without the front wall's
    if P.k_relief != 0.0:
        # side-wall relief: the x part fades as a driven rim carries the soil back
        fbx *= side_wall_relief(rim_excess_speed_ratio(mu, muy, P.r_e), P.k_relief)
    if P.fw_scale != 0.0:
        # skid bulldozing: the front wall a braked or locked rim pushes ahead, taken with the side
        # wall (so its moments are the side wall's approximation: its lateral part at the rim point
        # of θm, no axle moment My; in the over-spinning quadrant the callers' blend gives it q ×
        # its locked value)
        w_s = sliding_share(mu, muy, P.r_e)
        if w_s > 0.0:
            fw = P.fw_scale * rankine_front_wall_force(h, P.b, P.c, P.gamma, P.N_phi)
            fwx, fwy = skid_bulldozing(fw, w_s, ab)
            fbx += fwx
            fby += fwy
    fy = fu + fby
    fx += fbx
    # bulldozing resultant taken at the rim point of θm (lever r sinθm for Mz, r cosθm for Mx)
    mx += fby * P.r * math.cos(thm)
    if P.yaw == 0:
        mz += fby * P.r * math.sin(thm)
    else:
        mz = fy * P.r * math.sin(thm)
    if P.face_shear != 0.0 and fby_wall != 0.0:
        # side-face shear: the face pushing the side wall (at y = +b/2 for β ≥ 0) slides in its plane
        f_rankine = passive_side_wall_force(h, P.r, P.c, P.gamma, P.N_phi)
        dfx, dmy = side_face_shear(abs(fby_wall), f_rankine, h, P.r, P.c, P.delta, P.gamma, P.N_phi, mu, muy, P.gl_x, P.gl_w)
        fx += P.face_shear * dfx
        my += P.face_shear * dmy
        mz -= 0.5 * P.b * P.face_shear * dfx
    out[I_FX] = fx
    out[I_FY] = fy
    out[I_MX] = mx
    out[I_MY] = my
    out[I_MZ] = mz
    out[I_FU] = fu
    out[I_FS] = fs_tot


_HERE = Path(__file__).parent
LAW_SOURCES = [_HERE / f for f in ("pressure_sinkage.py", "shear.py", "bulldozing.py", "grousers.py", "kinematics.py",
                                   "loading.py", "compiled.py")]
guard_module(__name__, __file__, globals(), [Path(__file__), *LAW_SOURCES])
