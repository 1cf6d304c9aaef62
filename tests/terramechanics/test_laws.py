"""Each law on scalars and arrays, against hand-computed values (spec §3.1 e, §1)."""

import math

import numpy as np
import pytest

from moonraker_mj.terramechanics import bulldozing as bd
from moonraker_mj.terramechanics import grousers as gr
from moonraker_mj.terramechanics import kinematics as km
from moonraker_mj.terramechanics import pressure_sinkage as ps
from moonraker_mj.terramechanics import shear as sh

PHI = math.radians(38.0)
XC = math.radians(26.0)


def test_derived_constants_toyoura():
    D1, D2 = bd.hegedus_bulldozing_coefficients(PHI, XC)
    assert D1 == pytest.approx(4.100608, abs=1e-6)
    assert D2 == pytest.approx(5.334630, abs=1e-6)
    N_phi = gr.passive_earth_pressure_coefficient(PHI)
    assert N_phi == pytest.approx(4.203746, abs=1e-6)
    assert math.sqrt(N_phi) == pytest.approx(1 / math.tan(XC), abs=1e-6)  # √Nφ = cot Xc


def test_derived_constants_j05_regolith():
    D1, D2 = bd.hegedus_bulldozing_coefficients(math.radians(37.2), math.radians(26.4))
    assert D1 == pytest.approx(4.02897, abs=1e-5)
    assert D2 / 2 == pytest.approx(2.54740, abs=1e-5)  # J05 Table 1 tabulates D2/2 = 2.55


@pytest.mark.parametrize(
    "r, hg, N, r_eff",
    [(0.09, 0.02, 15, 0.109198), (0.10, 0.0225, 15, 0.121606), (0.125, 0.025, 12, 0.148292),
     (0.09, 0.005, 8, 0.092761)],
)
def test_grouser_effective_radius(r, hg, N, r_eff):
    assert gr.grouser_effective_radius(r, hg, N) == pytest.approx(r_eff, abs=1e-6)


def test_grouser_effective_radius_limits_and_continuity():
    # smooth wheel → rim radius; N → ∞ → r + h_g
    assert gr.grouser_effective_radius(0.09, 0.0, 0) == 0.09
    assert gr.grouser_effective_radius(0.09, 0.02, 5000) == pytest.approx(0.11, rel=1e-6)
    # continuous where the polygon mode switches to rim+tips (N treated as continuous)
    r, hg = 0.09, 0.005
    R = r + hg
    n_star = math.pi / math.asin(math.sqrt(R * R - r * r) / R)  # l_t = l_u
    lo, hi = gr.grouser_effective_radius(r, hg, [n_star - 1e-7, n_star + 1e-7])
    assert abs(hi - lo) < 1e-9
    vals = gr.grouser_effective_radius(r, hg, np.arange(3, 60))
    assert np.all(np.diff(vals) > 0) and np.all((vals >= r) & (vals <= R))


def test_janosi_hanamoto_is_odd_and_saturates():
    j = np.array([-1.0, -0.01, 0.0, 0.01, 1.0])
    tau = sh.janosi_hanamoto_shear(10.0, j, 0.02)
    assert np.allclose(tau, -tau[::-1])
    assert tau[2] == 0.0
    assert tau[-1] == pytest.approx(10.0, rel=1e-12)
    # the thesis-literal form diverges for j < 0; the corrected one stays bounded
    assert np.all(np.abs(tau) <= 10.0)
    assert sh.janosi_hanamoto_shear(10.0, 0.02, 0.02) == pytest.approx(10 * (1 - math.exp(-1)))


def test_shear_displacement_matches_thesis_form_for_driving():
    r, thf, s = 0.09, math.radians(33), 0.3
    th = np.linspace(-0.3, thf, 7)
    jx = sh.longitudinal_shear_displacement(th, thf, r, r * (1 - s))
    thesis = r * (thf - th - (1 - s) * (math.sin(thf) - np.sin(th)))  # eq 17
    assert np.allclose(jx, thesis, rtol=0, atol=1e-15)
    assert np.all(jx >= -1e-15)  # driving: soil displaced backward everywhere
    beta = math.radians(10)
    jy = sh.lateral_shear_displacement(th, thf, r * (1 - s) * math.tan(beta))
    assert np.allclose(jy, r * (thf - th) * (1 - s) * math.tan(beta))  # eq 19


def test_ishigami_shear_modulus_toyoura():
    kx = lambda b: sh.ishigami_shear_modulus(math.radians(b), 0.07, -0.0403, -0.0073, math.radians(45))
    assert kx(0) == pytest.approx(0.07)
    assert kx(30) == pytest.approx(0.0469, abs=1e-4)  # spec 2.1
    assert kx(-30) == kx(30)
    assert kx(80) == kx(45)  # clipped
    assert sh.ishigami_shear_modulus(1.5, 0.001, -1.0, 0.0, 1.5) == sh.MIN_SHEAR_MODULUS


def test_contact_angles():
    r, h = 0.09, 0.0143
    thf = ps.entry_angle(h, r)
    assert math.cos(thf) == pytest.approx(1 - h / r)
    thr = ps.exit_angle(h, r, 0.5)
    assert thr < 0 and math.cos(thr) == pytest.approx(1 - 0.5 * h / r)
    assert ps.exit_angle(h, r, 0.0) == 0.0
    assert ps.entry_angle(2 * r, r) == pytest.approx(math.pi / 2)  # h clipped to r: no NaN
    thm = ps.max_stress_angle(thf, thr, 1.0, 0.9, 0.9)
    assert thr < thm < thf


def test_wong_reece_stress_continuous_and_zero_at_edges():
    r, thf, thr, thm, k, n = 0.09, 0.57, -0.40, 0.23, 1.0e7, 1.703
    th = np.linspace(thr, thf, 2001)
    sig = ps.wong_reece_normal_stress(th, thf, thr, thm, r, k, n)
    assert sig[0] == 0.0 and sig[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.argmax(sig) == pytest.approx(np.searchsorted(th, thm), abs=2)
    assert np.max(np.abs(np.diff(sig))) < 0.01 * sig.max()  # no jump at θm
    assert np.all(ps.wong_reece_normal_stress(np.array([-1.0, 1.0]), thf, thr, thm, r, k, n) == 0.0)


def test_reece_modulus_uses_weight_density():
    # Reece with n = 1, c = 0: p = γ k'φ h
    k = ps.reece_pressure_modulus(0.0, 0.0, 122.7, 14612.0, 0.08, 1.0)
    assert ps.pressure_sinkage(0.01, k, 1.0) == pytest.approx(14612.0 * 122.7 * 0.01)
    assert ps.pressure_sinkage(-0.01, k, 1.7) == 0.0
    assert ps.bekker_pressure_modulus(1.37e3, 8.14e5, 0.1) == pytest.approx(1.37e4 + 8.14e5)


def test_slip_ratio_and_angle_regularised():
    assert km.slip_ratio(0.1, 0.08) == pytest.approx(0.2)  # driving
    assert km.slip_ratio(0.08, 0.1) == pytest.approx(-0.2)  # braking: (rω - v)/v
    assert km.slip_ratio(0.1, 0.0) == 1.0
    assert km.slip_ratio(0.0, 0.1) == -1.0  # locked
    assert km.slip_ratio(0.0, 0.0) == 0.0  # standstill: finite
    assert km.slip_ratio(0.1, -0.1) == 1.0  # opposite signs: clipped
    assert km.slip_angle(0.0, 0.1) < math.pi / 2  # finite at vx = 0
    assert km.slip_angle(0.1, 0.1) == pytest.approx(math.pi / 4)
    assert km.slip_angle(-0.1, 0.1) == pytest.approx(math.pi / 4)  # |vx|: backward rolling mirrored
    a = km.slip_ratio(np.array([0.1, 0.08]), np.array([0.08, 0.1]))
    assert a.shape == (2,)


def test_kinematic_lengths():
    mu, muy = km.kinematic_lengths(0.2, math.radians(10), 0.09)
    assert mu == pytest.approx(0.09 * 0.8)
    assert muy == pytest.approx(0.09 * 0.8 * math.tan(math.radians(10)))
    mu, _ = km.kinematic_lengths(-0.5, 0.0, 0.09)
    assert mu == pytest.approx(0.09 / 0.5)
    mu, _ = km.kinematic_lengths(-1.0, 0.0, 0.09)
    assert np.isfinite(mu) and mu > 1e20  # locked: capped, never inf/NaN


def test_rear_ratio_slip_dependent_toyoura():
    k = lambda s: km.rear_ratio_slip_dependent(s, 0.8151, -1.9494, 2.1033)
    assert k(0) == pytest.approx(0.8151)
    assert k(0.2) == pytest.approx(0.509, abs=1e-3)
    assert k(0.46) == pytest.approx(0.363, abs=1e-3)
    assert k(1.0) == pytest.approx(0.969, abs=1e-3)
    assert k(-1e-12) == pytest.approx(k(0.0))  # continuous at s = 0
    assert k(-1.0) == 0.0


def test_bulldozing_combinations():
    Fs = 1.5
    fx, fy = bd.bulldozing_ishigami_code(Fs, 0.0)
    assert fx == 0.0 and fy == 0.0  # no spurious drag at β = 0
    b = math.radians(30)
    fx, fy = bd.bulldozing_ishigami_code(Fs, b)
    assert fx == pytest.approx(-Fs * 0.5 * math.cos(b)) and fy == pytest.approx(-Fs * 0.25)
    fx, fy = bd.bulldozing_ishigami_code(Fs, -b)
    assert fy == pytest.approx(Fs * 0.25)  # opposes the sliding
    fx, fy = bd.bulldozing_thesis_eq26(Fs, 0.0)
    assert fx == -Fs  # the thesis's spurious drag, kept only as an option
    _, fy = bd.bulldozing_jfr07(Fs, math.radians(30), math.radians(2))
    assert fy == pytest.approx(-Fs, rel=1e-6)
    assert bd.hegedus_bulldozing_resistance(-0.01, 0, 1e4, 4, 5) == 0.0


def test_grouser_force_and_moment():
    b, hg, gam, N = 0.08, 0.02, 14612.0, 4.2037
    assert gr.sutoh_grouser_force(0.0, 0.0, b, hg, 0.0, gam, N) == 0.0  # no slip, no force
    fg = gr.sutoh_grouser_force(1000.0, 0.5, b, hg, 0.0, gam, N)
    assert gr.sutoh_grouser_force(1000.0, 1.0, b, hg, 0.0, gam, N) == pytest.approx(2 * fg)  # linear in s+
    # exact lever lies between r and r + h_g (the integral itself: test_independent_assembly.py)
    tg = gr.sutoh_grouser_moment(1000.0, 0.5, b, 0.09, hg, 0.0, gam, N)
    assert 0.09 * fg < tg < 0.11 * fg


def test_buried_contact_angles_extend_the_rim_geometry():
    r = 0.058
    h = np.array([0.0, 0.02, 0.058, 0.07, 0.087])
    thf = ps.entry_angle_buried(h, r)
    below = h <= r
    assert np.allclose(thf[below], ps.entry_angle(h[below], r))   # the same law up to the axle
    assert np.all(thf[~below] > math.pi / 2)                      # soil above the axle
    assert np.allclose(r * (1 - np.cos(thf)), h)
    assert np.allclose(ps.exit_angle_buried(h, r, 1.0), -thf)
    assert ps.exit_angle(0.087, r, 1.0) == pytest.approx(-math.pi / 2)  # the rim law stops at the axle


def test_lateral_travel_share():
    b = np.radians([0.0, 60.0, 90.0])
    assert np.allclose(ps.lateral_travel_share(b), [0.0, 0.5, 1.0])
    assert np.allclose(ps.lateral_travel_share(-b), ps.lateral_travel_share(b))


def test_sliding_share():
    r_e = 0.1
    # (μ, μ_y) = (vx, vy)/ω: locked (ω → 0, μ capped), braked, free rolling, driven, at β = 0 and 60°
    mu, muy = km.kinematic_lengths(np.array([-1.0, -0.5, 0.0, 0.5]), 0.0, r_e)
    assert np.allclose(km.sliding_share(mu, muy, r_e), [1.0, 0.5, 0.0, 0.0])  # −s of eq 10 when braked
    b = math.radians(60.0)
    mu, muy = km.kinematic_lengths(np.array([-1.0, 0.0]), b, r_e)
    # rolling freely at 60° the rim covers vx = |v| cos β: the other half of the travel slides
    assert np.allclose(km.sliding_share(mu, muy, r_e), [1.0, 0.5])
    assert km.sliding_share(0.5 * r_e, -0.1, r_e) == km.sliding_share(0.5 * r_e, 0.1, r_e)
    assert 0.0 <= km.sliding_share(1e30 * r_e, 1e30 * r_e, r_e) <= 1.0


def test_rim_excess_speed_ratio_and_side_wall_relief():
    r_e = 0.1
    b = math.radians(40.0)
    s = np.array([-1.0, -0.5, 0.0, 0.5, 0.8])
    mu, muy = km.kinematic_lengths(s, b, r_e)
    u = km.rim_excess_speed_ratio(mu, muy, r_e)
    # driven: (rω − vx)/|v| = cos β s/(1 − s); free rolling 0; braked negative, locked −cos β
    assert np.allclose(u[2:], math.cos(b) * s[2:] / (1.0 - s[2:]))
    assert u[1] < 0.0 and u[0] == pytest.approx(-math.cos(b), rel=1e-6)
    assert np.allclose(bd.side_wall_relief(u, 2.0), np.where(u > 0, np.exp(-2.0 * u), 1.0))
    assert np.all(bd.side_wall_relief(u, 0.0) == 1.0)
    assert bd.side_wall_relief(np.inf, 1.0) == 0.0  # spinning in place: none of the x part is left


def test_rolling_and_sliding_travel_shares():
    b = np.radians([0.0, 60.0, 90.0])
    assert np.allclose(ps.rolling_travel_share(b, 0.0), [0.0, 0.25, 1.0])
    assert np.allclose(ps.rolling_travel_share(b, 1.0), 0.0)            # a sliding wheel: no rolling term
    assert np.allclose(ps.rolling_travel_share(b, 0.0, 3.0), [0.0, 0.125, 1.0])  # option slip_angle_power
    assert np.allclose(ps.rolling_travel_share(b, 0.5, 3.0), [0.0, 0.0625, 0.5])
    assert np.allclose(ps.sliding_travel_share(b, 1.0), [0.0, math.sin(b[1]), 1.0])
    assert np.allclose(ps.sliding_travel_share(b, 0.0), 0.0)
    assert np.allclose(ps.sliding_travel_share(-b, 0.5), ps.sliding_travel_share(b, 0.5))


def test_passive_side_wall_force_closed_form():
    r, c, gamma, N = 0.058, 800.0, 13000.0, 3.0
    # half and full disc: areas πr²/2, πr²; first moments 2r³/3 (about the diameter) and r·πr²
    half = bd.passive_side_wall_force(r, r, c, gamma, N)
    assert half == pytest.approx(N * gamma * 2 * r**3 / 3 + 2 * c * math.sqrt(N) * math.pi * r**2 / 2, rel=1e-12)
    full = bd.passive_side_wall_force(2 * r, r, c, gamma, N)
    assert full == pytest.approx(N * gamma * r * math.pi * r**2 + 2 * c * math.sqrt(N) * math.pi * r**2, rel=1e-12)
    # against a numerical integral over the submerged segment, also above the axle
    for h in (0.01, 0.04, 0.07):
        y = np.linspace(-r, h - r, 200001)
        w = 2 * np.sqrt(np.maximum(r * r - y * y, 0.0))
        p = N * gamma * ((h - r) - y) + 2 * c * math.sqrt(N)
        assert bd.passive_side_wall_force(h, r, c, gamma, N) == pytest.approx(np.trapezoid(p * w, y), rel=1e-6)
    assert bd.passive_side_wall_force(0.0, r, c, gamma, N) == 0.0
    assert bd.passive_side_wall_force(3 * r, r, c, gamma, N) == pytest.approx(full)  # clipped at 2r


def test_the_rig_load_law_and_the_sinkage_solved_under_it():
    """W = W0 − k h, floored above 0; the kernel solves the sinkage under it: Fz = W0 − k h at
    the answer, the same state as the plain solve at that load; a rig so stiff that it would
    take up the whole load leaves the floor's load; a load the soil cannot carry even at h_max is
    flagged bogged there; a negative or non-finite stiffness, or one with a given sinkage, is
    refused by name."""
    from moonraker_mj.errors import MoonrakerError
    from moonraker_mj.parameters import load_soil, load_wheel
    from moonraker_mj.terramechanics import WheelSoilModel
    from moonraker_mj.terramechanics.kernel import BOGGED, OK
    from moonraker_mj.terramechanics.loading import rig_load_law

    assert np.allclose(rig_load_law(np.array([0.0, 0.05, 1.0]), 26.0, 140.0), [26.0, 19.0, 26e-6])
    m = WheelSoilModel(load_soil("cmu-lab-sand"), load_wheel("cmu-k10-smooth"))
    s, beta = np.array([-1.0, -0.3, 0.0, 0.5, 0.9]), np.radians([0.0, 30.0, 60.0, 15.0, 75.0])
    W0, k = 25.6, 120.0
    rig = m.at_load(s, beta, W0, load_stiffness=k)
    assert np.all(rig.status == OK)
    assert np.allclose(rig.Fz, W0 - k * rig.sinkage_m, rtol=1e-10)
    plain = m.at_load(s, beta, rig.Fz)
    for name in ("sinkage_m", "Fx", "Fy", "Mz"):
        assert np.allclose(getattr(plain, name), getattr(rig, name), rtol=1e-8, atol=1e-10), name
    assert np.all(m.at_load(s, beta, W0, load_stiffness=0.0).Fz == pytest.approx(W0, rel=1e-10))
    stiff = m.at_load(0.0, 0.0, W0, load_stiffness=1e9)     # the rig takes up all but 1e-6 W0
    assert stiff.status == OK and stiff.Fz == pytest.approx(1e-6 * W0, rel=1e-6)
    stiff = m.at_load(0.0, 0.0, W0, load_stiffness=1e12, h_guess=0.08)  # from a start on the floor
    assert stiff.status == OK and stiff.Fz == pytest.approx(1e-6 * W0, rel=1e-6)
    # rigs whose load meets its floor near the answer (a kink of W(h)): seeded rows, any start
    rng = np.random.default_rng(3)
    n = 600
    k_r, W_r = 10 ** rng.uniform(3.0, 9.0, n), W0 * rng.uniform(0.2, 3.0, n)
    for i in range(0, n, 60):
        sl = slice(i, i + 60)
        r = m.at_load(rng.uniform(-1, 1, 60), rng.uniform(-1.5, 1.5, 60), W_r[sl], load_stiffness=k_r[i],
                      h_guess=np.where(rng.random(60) < 0.5, 0.0, 10 ** rng.uniform(-6, -1, 60)))
        ok = r.status == OK
        assert ok.mean() > 0.9
        carried = rig_load_law(r.sinkage_m, W_r[sl], k_r[i])
        assert np.allclose(r.Fz[ok], carried[ok], rtol=1e-7), k_r[i]
    heavy = m.at_load(0.0, 0.0, 1e5, load_stiffness=10.0)   # 100 kN on a 58 mm wheel: bogged
    assert heavy.status == BOGGED and heavy.sinkage_m == pytest.approx(m.params.h_max)
    for bad in (-1.0, float("nan")):
        with pytest.raises(MoonrakerError, match="load_stiffness"):
            m.at_load(0.0, 0.0, W0, load_stiffness=bad)
    with pytest.raises(MoonrakerError, match="load_stiffness needs the load"):
        m.at_velocity(0.01, 0.0, 0.1, h=0.02, load_stiffness=k)


def test_side_face_shear_against_closed_forms():
    """The face's shear on simple stress fields, integrated by hand: uniform shear strength τ (no
    friction, δ → 0, so τ = c) over the half-buried face (h = r) and the buried one (h = 2r)."""
    x, w = np.polynomial.legendre.leggauss(40)
    r, c, gamma, N_phi = 0.05, 800.0, 15000.0, 3.0
    tiny = 1e-12
    F_half = bd.passive_side_wall_force(r, r, c, gamma, N_phi)
    F_full = bd.passive_side_wall_force(2 * r, r, c, gamma, N_phi)
    # spinning in place (μ = μ_y = 0), τ = c: the lower half slides backward and is pushed forward
    # by ∫(−z'/ρ) dA = r², against the spin by ∫ρ dA = π r³/3
    fx, my = bd.side_face_shear(F_half, F_half, r, r, c, tiny, gamma, N_phi, 0.0, 0.0, x, w)
    assert fx == pytest.approx(c * r * r, rel=2e-3)
    assert my == pytest.approx(-c * math.pi * r ** 3 / 3.0, rel=2e-3)
    # the whole face spinning: no net push, the torque doubles
    fx, my = bd.side_face_shear(F_full, F_full, 2 * r, r, c, tiny, gamma, N_phi, 0.0, 0.0, x, w)
    assert fx == pytest.approx(0.0, abs=1e-3 * c * r * r)
    assert my == pytest.approx(-2.0 * c * math.pi * r ** 3 / 3.0, rel=2e-3)
    # locked, sliding forward (μ → ∞): the full strength backward, c A + tanδ N_f, whatever the spin
    d = math.radians(25.0)
    for N_f in (F_half, 3.0 * F_half):
        fx, _ = bd.side_face_shear(N_f, F_half, r, r, c, d, gamma, N_phi, 1e30 * r, 0.0, x, w)
        assert fx == pytest.approx(-(c * math.pi * r * r / 2.0 + math.tan(d) * N_f), rel=2e-5)  # the rule on the arc
    # the push (μ_y) takes its share of the direction: sliding forward at μ while pushing at μ_y = μ
    # leaves 1/√2 of the locked value (μ ≫ r, so the spin's part is negligible)
    fx_push, _ = bd.side_face_shear(F_half, F_half, r, r, c, d, gamma, N_phi, 1e6 * r, 1e6 * r, x, w)
    fx_slide, _ = bd.side_face_shear(F_half, F_half, r, r, c, d, gamma, N_phi, 1e6 * r, 0.0, x, w)
    assert fx_push == pytest.approx(fx_slide / math.sqrt(2.0), rel=1e-5)
    # rolling freely (μ = r) every point of the face but the rim's lowest turns about that point
    # with a forward velocity (r + z', −x'): held back, less than when locked
    fx_free, _ = bd.side_face_shear(F_half, F_half, r, r, c, d, gamma, N_phi, r, 0.0, x, w)
    assert fx_slide < fx_free < 0.5 * fx_slide
    # no push, no contact: nothing
    assert bd.side_face_shear(0.0, F_half, r, r, c, d, gamma, N_phi, 0.0, 0.0, x, w) == (0.0, 0.0)
    assert bd.side_face_shear(F_half, F_half, 0.0, r, c, d, gamma, N_phi, 0.0, 0.0, x, w) == (0.0, 0.0)


def test_strain_softening():
    j = np.array([-0.3, -0.02, 0.0, 0.02, 0.3, np.inf])
    f = sh.strain_softening(j, 0.6, 0.02)
    assert np.allclose(f, [0.6 + 0.4 * math.exp(-15), 0.6 + 0.4 / math.e, 1.0, 0.6 + 0.4 / math.e,
                           0.6 + 0.4 * math.exp(-15), 0.6])
    assert np.all(sh.strain_softening(j, 1.0, 0.02) == 1.0)  # K_r = 1: Janosi–Hanamoto unchanged


def test_fore_aft_mobilisation():
    """The sideways-ploughing share m = 1 − exp(−3b|cot β|/(ε_p h)): 1 for a wheel rolling ahead,
    0 for one sliding along its axle, 95 % where the advance b|cot β| per crossing of a soil strip
    reaches ε_p h; even in β, falling with |β|, continuous in h (across the axle too), 1 when off."""
    b, h, eps = 0.05, 0.062, 0.04
    beta = np.radians([0.0, 30.0, 60.0, 75.0, 85.0, 89.0, 89.9, 90.0])
    m = ps.fore_aft_mobilisation(beta, h, b, eps)
    assert m[0] == 1.0 and np.allclose(m[:4], 1.0, rtol=0, atol=1e-6) and m[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(m) <= 0.0) and 0.0 < m[-2] < m[-3] < 1.0
    assert np.array_equal(ps.fore_aft_mobilisation(-beta, h, b, eps), m)
    bt = math.radians(89.0)  # closed form, and 95 % where b cot β = ε_p h
    assert ps.fore_aft_mobilisation(bt, h, b, eps) == pytest.approx(
        1.0 - math.exp(-3.0 * b / math.tan(bt) / (eps * h)), rel=1e-12)
    at = math.atan(b / (eps * h))
    assert ps.fore_aft_mobilisation(at, h, b, eps) == pytest.approx(1.0 - math.exp(-3.0), rel=1e-12)
    r = 0.058  # continuous across the axle: nothing in the law looks at h = r
    near = ps.fore_aft_mobilisation(bt, np.array([r * (1 - 1e-9), r, r * (1 + 1e-9)]), b, eps)
    assert np.ptp(near) < 1e-8
    assert np.all(ps.fore_aft_mobilisation(beta, h, b, 0.0) == 1.0)  # off: the base model
