"""Physical invariants (spec §3.2) for every value of every model option.

Each test runs over the cartesian product of all option values on a soil that carries every
modulus (Reece and Bekker, anisotropic and isotropic, constant and slip-dependent κ), a
smooth and a grousered wheel, and checks a property that any correct implementation has.
"""

import functools
import itertools
import math

import numpy as np
import pytest

from moonraker_mj.errors import MoonrakerError
from moonraker_mj.parameters import load_soil, parse_set
from moonraker_mj.terramechanics import OPTIONS, WheelSoilModel

from ..conftest import W_NOMINAL

_combos = [dict(zip(OPTIONS, vals)) for vals in itertools.product(*OPTIONS.values())]
# grouser options only matter with grousers, the side-wall law only with a bulldozing rule, and the
# buried limit is exercised with the default grouser rule: the product stays small but covers
# every value of every option
COMBOS = [c for c in _combos
          if (c["grouser_lever"] == "exact" or c["grousers"] != "none")
          and (c["side_wall"] == "hegedus_strips" or c["bulldozing"] == "ishigami_code")
          and (c["sinkage_limit"] == "rim" or (c["grousers"] == "full_revolution" and c["grouser_lever"] == "exact"))]


def _all_moduli_soil():
    t = load_soil("toyoura")
    v = {k: getattr(t.values, k) for k in ("c", "phi", "n", "rho", "a0", "a1", "kappa", "k_x0", "k_x1", "k_x2",
                                          "k_y0", "beta_clip", "k_iso", "k_c_prime", "k_phi_prime", "X_c")}
    v["c"] = 300.0  # some cohesion exercises the c-terms
    v["kappa_poly"] = list(t.values.kappa_poly)
    v["k_c"] = 0.0
    v["k_phi"] = 1.0587e7  # Bekker equivalent of Toyoura for b = 0.08 (spec 2.1)
    return parse_set("soil", {"kind": "literature", "values": v}, default_name="all-moduli")


SOIL = _all_moduli_soil()


@pytest.fixture(scope="module", params=["pfm2-smooth", "pfm2"])
def wheel(request):
    return request.param


@functools.lru_cache(maxsize=2)
def _built(wheel):
    """Every option combination's model on ``wheel``, built once for all the tests that use them
    (the models hold no state that an evaluation changes; building the 960 again cost a quarter
    of a second in each of 24 tests)."""
    return tuple((c, WheelSoilModel(SOIL, wheel, c)) for c in COMBOS)


def _models(wheel):
    yield from _built(wheel)


S = np.array([-1.0, -0.6, -0.2, 0.0, 0.05, 0.2, 0.5, 0.8, 1.0])
B = np.radians([0.0, 3.0, 10.0, 30.0, 60.0, 89.0, 90.0])


@functools.lru_cache(maxsize=2)
def _on_the_grid(wheel):
    """Per option combination on ``wheel``: the model at the load on the S × B grid at +β and
    at −β, evaluated once for the two tests that check these results (each checks its own
    property on all of them)."""
    s, b = np.meshgrid(S, B, indexing="ij")
    return tuple((c, m.at_load(s, b, W_NOMINAL), m.at_load(s, -b, W_NOMINAL)) for c, m in _models(wheel))


def test_everything_finite_and_load_balanced(wheel):
    for c, *both_signs in _on_the_grid(wheel):
        for r in both_signs:
            for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "sinkage_m"):
                assert np.all(np.isfinite(getattr(r, name))), (c, name)
            assert np.allclose(r.Fz, W_NOMINAL, rtol=1e-9), c
            assert np.all(r.status == 0), c


def test_lateral_symmetry(wheel):
    """Fx, Fz, My even in β; Fy, Mx, Mz odd; Fy = Mz = 0 at β = 0."""
    for (c, p, n), (_, m) in zip(_on_the_grid(wheel), _models(wheel)):
        for even in ("Fx", "Fz", "My", "sinkage_m"):
            assert np.array_equal(getattr(p, even), getattr(n, even)), (c, even)
        for odd in ("Fy", "Mx", "Mz"):
            assert np.array_equal(getattr(p, odd), -getattr(n, odd)), (c, odd)
        z = m.at_load(S, 0.0, W_NOMINAL)
        assert np.all(z.Fy == 0) and np.all(z.Mz == 0) and np.all(z.Mx == 0), c


def test_side_force_opposes_sliding(wheel):
    for c, m in _models(wheel):
        r = m.at_load(np.array([0.0, 0.2, 0.5]), np.radians(10.0), W_NOMINAL)
        assert np.all(r.Fy < 0), c


def test_reverse_mirror_and_rate_independence(wheel):
    """(vx, ω) → (−vx, −ω) flips Fx, My, Mz; scaling all velocities by λ changes nothing."""
    for c, m in _models(wheel):
        vx, vy, om = 0.024, 0.004, 0.03 / m.slip_radius
        a, s_a, b_a = m.at_velocity(vx, vy, om, W=W_NOMINAL)
        b, s_b, b_b = m.at_velocity(-vx, vy, -om, W=W_NOMINAL)
        assert s_a == s_b and b_a == b_b
        for name in ("Fx", "My", "Mz"):
            assert getattr(b, name) == pytest.approx(-getattr(a, name), rel=1e-12, abs=1e-15), (c, name)
        for name in ("Fy", "Fz", "Mx", "sinkage_m"):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-12, abs=1e-15), (c, name)
        big, _, _ = m.at_velocity(10 * vx, 10 * vy, 10 * om, W=W_NOMINAL)
        for name in ("Fx", "Fy", "My", "Mz", "sinkage_m"):
            assert getattr(big, name) == pytest.approx(getattr(a, name), rel=1e-12, abs=1e-15), (c, name)


def test_velocity_form_equals_slip_form_when_moving(wheel):
    """Away from the regularisation (|vx| ≫ v_ε) both forms are the same function."""
    for c, m in _models(wheel):
        vx, beta = 0.03, math.radians(12.0)
        for s in (-0.4, 0.0, 0.3):
            om = vx / (m.slip_radius * (1 - s)) if s >= 0 else vx * (1 + s) / m.slip_radius
            v, s_v, b_v = m.at_velocity(vx, vx * math.tan(beta), om, W=W_NOMINAL)
            ref = m.at_load(s, beta, W_NOMINAL)
            assert s_v == pytest.approx(s, abs=1e-12) and b_v == pytest.approx(beta, abs=1e-12)
            for name in ("Fx", "Fy", "Mx", "My", "Mz"):
                assert getattr(v, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-9), (c, name)


def test_a_sinkage_guess_changes_where_the_solve_starts_not_its_answer(wheel):
    """at_velocity's h_guess (the rig's load solve passes the last prediction's sinkage): the same outputs
    to the solver's tolerance from a good guess, a poor one, or guesses outside (0, h_max)."""
    for c, m in _models(wheel):
        vx = np.array([0.03, 0.03, 0.0, 0.01])
        vy = np.array([0.0, 0.012, 0.02, 0.0])
        om = np.array([0.4, 0.3, 0.2, 0.0])
        ref, _, _ = m.at_velocity(vx, vy, om, W=W_NOMINAL)
        for guess in (ref.sinkage_m, 0.5 * ref.sinkage_m + 1e-3, np.array([0.0, -1.0, 10.0, np.nan])):
            got, _, _ = m.at_velocity(vx, vy, om, W=W_NOMINAL, h_guess=guess)
            for name in ("Fx", "Fy", "Fz", "My", "sinkage_m"):
                assert np.allclose(getattr(got, name), getattr(ref, name), rtol=1e-8, atol=1e-10), (c, name, guess)


def test_a_load_falling_with_the_sinkage_is_the_plain_solve_at_the_load_carried(wheel):
    """A test rig's load W0 − k h (load_stiffness k, solved with the sinkage in the kernel): at
    the answer Fz = W0 − k h, and every output is the plain solve's at that load, in the slip
    and the velocity form alike, for every option."""
    W0, k = 1.3 * W_NOMINAL, 0.3 * W_NOMINAL / 0.02  # a rig taking up 30 % of the load per 20 mm
    s = np.array([-0.5, 0.0, 0.3, 0.7, 0.0])
    beta = np.radians([20.0, 0.0, 45.0, 10.0, 0.0])
    vx = np.array([0.03, 0.03, 0.02, 0.01, 0.001])  # the last near rest: the standstill blend
    vy, om = vx * np.tan(beta), np.array([0.1, 0.4, 0.3, 0.6, 0.005])
    for c, m in _models(wheel):
        for rig, plain in ((m.at_load(s, beta, W0, load_stiffness=k), lambda W: m.at_load(s, beta, W)),
                           (m.at_velocity(vx, vy, om, W=W0, load_stiffness=k)[0],
                            lambda W: m.at_velocity(vx, vy, om, W=W)[0])):
            ok = rig.status == 0
            assert ok.any(), c
            assert np.allclose(rig.Fz[ok], W0 - k * rig.sinkage_m[ok], rtol=1e-9), c
            ref = plain(np.where(ok, rig.Fz, W_NOMINAL))
            for name in ("sinkage_m", "Fx", "Fy", "Fz", "Mx", "My", "Mz"):
                assert np.allclose(getattr(rig, name)[ok], getattr(ref, name)[ok], rtol=1e-7, atol=1e-9), (c, name)
        # over-spinning (rim forward, centre backward): each blended state carries its own rig load
        over, _, _ = m.at_velocity(-0.01, 0.002, 0.2, W=W0, load_stiffness=k)
        assert over.status == 0 and 0.0 < over.Fz < W0 and np.isfinite(over.Fx), c


def test_drawbar_pull_monotonic_and_rolling_resistance(wheel):
    """Fx(s = 0) < 0 (smooth wheel) and Fx grows with s on [0, 0.8].

    Not checked: a grousered wheel with grousers ignored, where the slip radius r_eff > r
    makes the rim brake at small s; with isotropic shear the slip-velocity direction then
    flips under an accumulated displacement and Fx dips near s = 1 − r/r_eff (a known
    property of the Terradyn 2012 form, docs/limitations.md)."""
    s = np.linspace(0.0, 0.8, 33)
    for c, m in _models(wheel):
        if wheel == "pfm2" and c["grousers"] == "none":
            continue
        r = m.at_load(s, 0.0, W_NOMINAL)
        if wheel == "pfm2-smooth":
            assert r.Fx[0] < 0, c
        assert np.all(np.diff(r.Fx) > 0), c


def test_vertical_force_monotonic_in_sinkage(wheel):
    h = np.linspace(0.002, 0.06, 60)
    for c, m in _models(wheel):
        for s, b in ((0.0, 0.0), (0.3, 0.2), (-0.5, 0.0), (1.0, 1.2)):
            fz = m.at_sinkage(s, b, h).Fz
            assert np.all(np.diff(fz) > 0), (c, s, b)


def test_locked_wheel_full_mobilisation(wheel):
    """ω = 0, vx > 0: τx = −τmax everywhere, the soil spins the wheel forward (My > 0)."""
    for c, m in _models(wheel):
        r, s, _ = m.at_velocity(0.03, 0.0, 0.0, W=W_NOMINAL)
        assert s == -1.0
        assert r.My > 0 and r.Fx < 0, c
        same = m.at_load(-1.0, 0.0, W_NOMINAL)
        assert r.Fx == pytest.approx(same.Fx, rel=1e-9), c


def test_pure_lateral_sliding_finite(wheel):
    for c, m in _models(wheel):
        for om in (0.0, 0.1):
            r, s, beta = m.at_velocity(0.0, 0.01, om, W=W_NOMINAL)
            assert np.isfinite([r.Fx, r.Fy, r.Mx, r.My, r.Mz]).all(), c
            assert r.Fy < 0, c



def test_a_wheel_sliding_sideways_with_its_rim_still_is_not_at_rest(wheel):
    """vx = 0, ω = 0, vy ≠ 0 (a locked wheel at β = 90°) keeps every force of its regularised
    slip state s = 0, β = atan2(vy, v_ε): the free-rolling forces are removed only at rest. The
    standstill test once looked at |vx| and |rω| alone and subtracted the free-rolling forces of
    β = 0 from this wheel (the CMU wheel locked at 90°: Fx +28 N against −18 N at 89°)."""
    h = 0.012
    v_eps = 0.002
    for c, m in _models(wheel):
        side, s, beta = m.at_velocity(0.0, 0.01, 0.0, h=h, v_eps=v_eps)
        ref = m.at_sinkage(0.0, math.atan2(0.01, v_eps), h)
        assert s == 0.0 and beta == pytest.approx(math.atan2(0.01, v_eps), rel=1e-12), c
        for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "Fx_sigma"):
            assert getattr(side, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-12), (c, name)
        # inside the band (|vy| < 3 v_ε) the blend to rest applies by the weight of |vy|: the
        # smoothstep of u = 1/6 (before the fix the weight was 0 whatever vy: all of it subtracted)
        slow, _, _ = m.at_velocity(0.0, 0.5 * v_eps, 0.0, h=h, v_eps=v_eps)
        ref_slow = m.at_sinkage(0.0, math.atan2(0.5 * v_eps, v_eps), h)
        u = 1.0 / 6.0
        w = u * u * (3.0 - 2.0 * u)
        free = m.at_sinkage(0.0, 0.0, h)
        assert slow.Fx == pytest.approx(ref_slow.Fx - (1.0 - w) * free.Fx, rel=1e-9, abs=1e-12), c

def test_zero_shear_gives_zero_torque(wheel):
    """Without friction and cohesion there is no shear: My only from grousers, Fy only from
    bulldozing (which also vanishes with φ → 0 and c = 0 once Rb's γ term is removed)."""
    soil = parse_set("soil", {"kind": "literature", "values": {
        "c": 0.0, "phi": {"value": 1e-7, "unit": "rad"}, "n": 1.2, "rho": 1500, "a0": 0.4, "a1": 0.1,
        "kappa": 0.5, "k_x0": 0.02, "k_y0": 0.02, "k_phi_prime": 100.0}}, default_name="frictionless")
    m = WheelSoilModel(soil, "pfm2-smooth", {"bulldozing": "none"})
    r = m.at_load(np.array([0.0, 0.5, 1.0]), np.radians(20.0), W_NOMINAL)
    assert np.allclose(r.My, 0.0, atol=1e-6) and np.allclose(r.Fy, 0.0, atol=1e-6)


QUADRATURE_COMBOS = [c for c in COMBOS if c["bulldozing"] == "ishigami_code" and c["yaw_moment"] == "exact"
                     and c["grouser_lever"] == "exact"]  # the options that change the integrands


def test_quadrature_converges(wheel):
    """20 against 160 Gauss–Legendre nodes per segment: agreement to 1e-6 of W (forces),
    W·r (moments) and r (sinkage) for every integrand option (spec §3.2 item 10), |β| ≤ 60°.
    (160 nodes agree with 800 to 1e-12 of W on these points: the reference is converged.)

    Near β = 90° while braking the lateral mobilisation has a boundary layer of width
    ky/|μ_y| at θf that 20 nodes do not resolve: the error there is 3e-5 W (checked below).
    """
    s, b = np.meshgrid(np.array([-0.9, 0.0, 0.2, 0.7, 1.0]), np.radians([0.0, 7.0, 30.0, 60.0]), indexing="ij")
    for c in QUADRATURE_COMBOS:
        a = WheelSoilModel(SOIL, wheel, {**c, "nodes": 20}).at_load(s, b, W_NOMINAL)
        ref = WheelSoilModel(SOIL, wheel, {**c, "nodes": 160}).at_load(s, b, W_NOMINAL)
        r = 0.09
        for name, scale in (("Fx", W_NOMINAL), ("Fy", W_NOMINAL), ("Mx", W_NOMINAL * r), ("My", W_NOMINAL * r),
                            ("Mz", W_NOMINAL * r), ("sinkage_m", r)):
            err = np.max(np.abs(getattr(a, name) - getattr(ref, name))) / scale
            assert err < 1e-6, (c, name, err)
        corner = [WheelSoilModel(SOIL, wheel, {**c, "nodes": n}).at_load(-0.9, np.radians(89.0), W_NOMINAL).Fy
                  for n in (20, 800)]
        assert abs(corner[0] - corner[1]) < 1e-4 * W_NOMINAL, c


def test_the_quadrature_is_split_where_the_shear_turns():
    """A skidding rim's slip velocity r − μ cosθ changes sign at cos θ* = r/μ inside the contact,
    where the isotropic shear turns round (a jump of 2τ at β = 0); in a deep contact j_x itself
    crosses zero (for a locked wheel sunk past its axle at π − θf, where the anisotropic τ_x
    jumps by 2τ). The quadrature is split at these points, so the 20-node rule agrees with a
    2000-node one and the forces are smooth in the sinkage. Unsplit, the 20-node rule was 2.7 N
    off at the turn (isotropic, small β), 1.0 N in Fx and 5 N in Fz for the locked wheel sunk
    past its axle (anisotropic), and jumped by 0.2 N as the nodes crossed θ*."""
    base = "b0,pressure=bekker,sinkage_limit=buried"
    cases = (("shear=isotropic", np.array([-0.5, -0.2, -0.05, -0.01, -0.001]), 0.03),
             ("shear=isotropic", np.array([-0.9, -0.5]), 0.07),
             ("shear=anisotropic", np.array([-1.0, -0.9, -0.5]), 0.07))
    for opts, s, h in cases:
        coarse = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth", f"{base},{opts}")
        fine = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth", f"{base},{opts},nodes=2000")
        for beta in (0.0, 0.02, 0.3):
            a, b = coarse.at_sinkage(s, beta, h), fine.at_sinkage(s, beta, h)
            for name in ("Fx", "Fz", "My"):
                assert np.max(np.abs(getattr(a, name) - getattr(b, name))) < 0.05, (opts, h, beta, name)
    coarse = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth", f"{base},shear=isotropic")
    h = np.linspace(0.014, 0.016, 201)
    fx = coarse.at_sinkage(-0.2, 0.0, h).Fx
    step = np.abs(np.diff(fx))
    assert step.max() < 3.0 * np.median(step)   # no jump among the small smooth steps (unsplit: 13 ×)


def test_buried_option_carries_what_bogs_the_rim_model():
    """sinkage_limit = buried: a load that would sink the wheel past its axle is carried deeper
    (up to 1.5 r) instead of being flagged bogged; below the axle both options agree."""
    rim = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth", "b0,pressure=bekker,shear=isotropic")
    deep = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth", "b0,pressure=bekker,shear=isotropic,sinkage_limit=buried")
    r = 0.058
    W_rim = rim.max_load(0.0, 0.0)
    assert deep.max_load(0.0, 0.0) > 1.5 * W_rim
    a, b = rim.at_load(0.3, 0.2, 0.5 * W_rim), deep.at_load(0.3, 0.2, 0.5 * W_rim)
    assert float(a.sinkage_m) == pytest.approx(float(b.sinkage_m), rel=1e-9)
    assert float(a.Fx) == pytest.approx(float(b.Fx), rel=1e-9)
    assert int(rim.at_load(0.0, 0.0, 1.2 * W_rim).status) == 2          # bogged
    d = deep.at_load(0.0, 0.0, 1.2 * W_rim)
    assert int(d.status) == 0 and r < float(d.sinkage_m) < 1.5 * r
    assert float(d.Fz) == pytest.approx(1.2 * W_rim, rel=1e-9)
    h = np.linspace(0.5 * r, 1.5 * r, 41)                                 # Fz(h) keeps rising
    assert np.all(np.diff(deep.at_sinkage(0.0, 0.0, h).Fz) > 0)


def test_slip_angle_sinkage_deepens_with_slip_angle_only():
    base = load_soil("toyoura")
    from moonraker_mj.variants import soil_variant

    m0 = WheelSoilModel(base, "pfm2-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"n_beta": 1.0}), "pfm2-smooth")
    b = np.radians([0.0, 15.0, 30.0, 60.0, 90.0])
    h0, h1 = m0.at_load(0.3, b, W_NOMINAL).sinkage_m, m1.at_load(0.3, b, W_NOMINAL).sinkage_m
    assert h1[0] == pytest.approx(h0[0], rel=1e-12)                        # β = 0: unchanged
    assert np.all(h1[1:] > h0[1:]) and np.all(np.diff(h1 / h0) > 0)
    assert np.allclose(m1.at_load(0.3, -b, W_NOMINAL).sinkage_m, h1)      # even in β


def test_rolling_sliding_slip_angle_sinkage_separates_the_locked_wheel():
    """Under slip_angle_sinkage = rolling_sliding, n_β deepens a wheel whose rim turns at least at
    the travel speed and leaves a locked one alone; n_βs does the opposite; both vanish at β = 0."""
    from moonraker_mj.variants import soil_variant

    base = load_soil("toyoura")
    opts = "b0,slip_angle_sinkage=rolling_sliding"
    m0 = WheelSoilModel(base, "pfm2-smooth", opts)
    rolling = WheelSoilModel(soil_variant(base, {"n_beta": 1.0}), "pfm2-smooth", opts)
    sliding = WheelSoilModel(soil_variant(base, {"n_beta_s": 1.0}), "pfm2-smooth", opts)
    b = np.radians([0.0, 30.0, 60.0])
    for s, deeper, same in ((0.5, rolling, sliding), (-1.0, sliding, rolling)):  # driven (w = 0 here), locked (w = 1)
        h0 = m0.at_load(s, b, W_NOMINAL).sinkage_m
        hd, hs = deeper.at_load(s, b, W_NOMINAL).sinkage_m, same.at_load(s, b, W_NOMINAL).sinkage_m
        assert hd[0] == pytest.approx(h0[0], rel=1e-12) and np.all(np.diff(hd / h0) > 0), (s, h0, hd)
        assert np.allclose(hs, h0, rtol=1e-12), (s, h0, hs)
    # the default option keeps n_β (1 − cos β) for every wheel state, the locked one included
    old = WheelSoilModel(soil_variant(base, {"n_beta": 1.0}), "pfm2-smooth")
    assert np.all(old.at_load(-1.0, b[1:], W_NOMINAL).sinkage_m > m0.at_load(-1.0, b[1:], W_NOMINAL).sinkage_m)


def test_skid_sinkage_deepens_the_braked_wheel_only():
    """n_w w deepens a wheel whose rim turns slower than it travels, more the slower it turns,
    whatever its slip angle, and leaves a driven one (w = 0) alone: at β = 0 the exponent is
    n + (n1 + n_w)|s| when braked, n + n1 s when driven."""
    from moonraker_mj.variants import soil_variant

    base = soil_variant(load_soil("toyoura"), {"n1": 0.3})
    m0 = WheelSoilModel(base, "pfm2-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"n_w": 0.5}), "pfm2-smooth")
    b = np.radians([0.0, 30.0, 60.0])
    for s in (0.0, 0.3, 0.8):  # driven or free rolling at β = 0: w = 0
        assert float(m1.at_load(s, 0.0, W_NOMINAL).sinkage_m) == pytest.approx(
            float(m0.at_load(s, 0.0, W_NOMINAL).sinkage_m), rel=1e-12)
    ratios = []
    for s in (-0.2, -0.5, -1.0):  # braked to locked: w = −s at β = 0, w = 1 locked at any β
        h0, h1 = m0.at_load(s, b, W_NOMINAL).sinkage_m, m1.at_load(s, b, W_NOMINAL).sinkage_m
        assert np.all(h1 > h0), (s, h0, h1)
        ratios.append(float(h1[0] / h0[0]))
    assert np.all(np.diff(ratios) > 0), ratios
    # the term is a parameter, not an option: the fitted soil file carries it
    with pytest.raises(MoonrakerError, match="n_w"):
        soil_variant(base, {"n_w": 9.0})


def test_rim_friction_limits_the_rim_shear_only():
    """δ < φ lowers the rim's shear strength c + σ tanδ: a driven wheel pulls less and a sliding
    one is pushed less sideways at the same sinkage, while the normal stresses and the grousers
    (soil on soil, φ) stay; δ = φ is the model without it, an absent δ follows φ, and a δ above φ
    acts as φ (a rim rougher than the soil shears the soil)."""
    from moonraker_mj.variants import soil_variant

    base = load_soil("toyoura")
    assert base.values.delta is None  # absent: the rim shears the soil, δ = φ
    low = soil_variant(base, {"delta": math.radians(22.0)})
    h, s, b = 0.01, 0.6, math.radians(20.0)
    for wheel in ("pfm2-smooth", "pfm2"):
        r0 = WheelSoilModel(base, wheel).at_sinkage(s, b, h)
        r1 = WheelSoilModel(low, wheel).at_sinkage(s, b, h)
        assert r1.Fx < r0.Fx and abs(r1.Fu) < abs(r0.Fu), (wheel, r0.Fx, r1.Fx, r0.Fu, r1.Fu)
        assert r1.Fx_sigma == pytest.approx(r0.Fx_sigma, rel=1e-12)
        assert r1.Fxg == pytest.approx(r0.Fxg, rel=1e-12) and r1.Fzg == pytest.approx(r0.Fzg, rel=1e-12)
    assert WheelSoilModel("toyoura", "pfm2").at_sinkage(s, b, h).Fxg > 0  # the grousers are there
    m0 = WheelSoilModel(base, "pfm2-smooth")
    for same in (soil_variant(base, {"delta": base.values.phi}), soil_variant(base, {"delta": math.radians(50.0)})):
        assert float(WheelSoilModel(same, "pfm2-smooth").at_load(0.3, 0.2, W_NOMINAL).Fx) == pytest.approx(
            float(m0.at_load(0.3, 0.2, W_NOMINAL).Fx), rel=1e-12)
    moved = soil_variant(base, {"phi": math.radians(33.0)})  # absent δ follows φ; a set δ stays
    assert moved.values.delta is None and WheelSoilModel(moved, "pfm2-smooth").params.delta == moved.values.phi
    assert WheelSoilModel(soil_variant(low, {"phi": math.radians(33.0)}), "pfm2-smooth").params.delta == \
        pytest.approx(math.radians(22.0))
    with pytest.raises(MoonrakerError, match="delta|δ"):
        soil_variant(base, {"delta": math.radians(70.0)})


def test_skid_bulldozing_acts_on_the_sliding_wheel_against_its_travel():
    """The front wall resists a braked or locked wheel along its travel direction (cos β, sin β),
    in proportion to the sliding share w, and leaves a wheel whose rim turns at least at the
    travel speed alone; at a given sinkage it adds w × scale × b (N_φ γ h²/2 + 2c√N_φ h), written
    out here. In the velocity form the same holds for β < 0 and for a wheel travelling backward."""
    from moonraker_mj.variants import soil_variant

    base = soil_variant(load_soil("toyoura"), {"c": 300.0})
    m0 = WheelSoilModel(base, "pfm2-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"front_wall_scale": 0.8}), "pfm2-smooth")
    h = 0.02
    v = base.values
    Np = math.tan(math.pi / 4 + v.phi / 2) ** 2
    gamma = v.rho * m0.gravity
    Fw = 0.8 * m0.wheel.values.b * (0.5 * Np * gamma * h * h + 2.0 * v.c * math.sqrt(Np) * h)
    for s in (0.0, 0.4, 1.0):  # rolling or driven at β = 0: w = 0
        a, b = m0.at_sinkage(s, 0.0, h), m1.at_sinkage(s, 0.0, h)
        assert b.Fx == pytest.approx(a.Fx, rel=1e-12) and b.Fy == pytest.approx(a.Fy, abs=1e-12)
    for s in (-0.3, -1.0):  # braked at β = 0: w = −s
        a, b = m0.at_sinkage(s, 0.0, h), m1.at_sinkage(s, 0.0, h)
        assert b.Fx - a.Fx == pytest.approx(s * Fw, rel=1e-9) and b.Fz == pytest.approx(a.Fz, rel=1e-12)
    for beta in np.radians([15.0, 45.0, 75.0]):  # locked: w = 1, against the travel direction
        a, b = m0.at_sinkage(-1.0, beta, h), m1.at_sinkage(-1.0, beta, h)
        assert b.Fx - a.Fx == pytest.approx(-Fw * math.cos(beta), rel=1e-6)
        assert b.Fy - a.Fy == pytest.approx(-Fw * math.sin(beta), rel=1e-6)
        am, bm = m0.at_sinkage(-1.0, -beta, h), m1.at_sinkage(-1.0, -beta, h)  # odd in β
        assert bm.Fy - am.Fy == pytest.approx(Fw * math.sin(beta), rel=1e-6)
    # velocity form: a locked wheel sliding at ±30°, forward and backward, is resisted against its travel
    speed = 0.03
    for vx, vy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        vel = (vx * speed * math.cos(math.radians(30.0)), vy * speed * math.sin(math.radians(30.0)), 0.0)
        a, b = m0.at_velocity(*vel, h=h)[0], m1.at_velocity(*vel, h=h)[0]
        dF = np.array([float(b.Fx - a.Fx), float(b.Fy - a.Fy)])
        assert dF == pytest.approx(-Fw * np.array(vel[:2]) / speed, rel=1e-6), (vel, dF)
        # no axle moment: the wall is bookkept as the side wall is, its lateral part at the rim point of
        # θm (Mx, Mz) and no torque about the axle (a simplification; a horizontal force applied below
        # the axle would add one)
        assert float(b.My) == pytest.approx(float(a.My), rel=1e-12, abs=1e-12)
    with pytest.raises(MoonrakerError, match="front_wall_scale"):
        soil_variant(base, {"front_wall_scale": -1.0})


def _driven_change_mirrors(m0, m1, speed, beta_deg, omega, h):
    """Velocity form at sinkage h: a driven wheel travelling at ``speed`` and slip angle
    ``beta_deg`` gains drawbar pull from m0 to m1, and the same wheel driven backward the mirrored
    change."""
    vx, vy = speed * math.cos(math.radians(beta_deg)), speed * math.sin(math.radians(beta_deg))
    fwd = [float(m.at_velocity(vx, vy, omega, h=h)[0].Fx) for m in (m0, m1)]
    back = [float(m.at_velocity(-vx, vy, -omega, h=h)[0].Fx) for m in (m0, m1)]
    assert fwd[1] - fwd[0] > 0.0 and back[1] - back[0] == pytest.approx(-(fwd[1] - fwd[0]), rel=1e-9)


def test_side_wall_relief_fades_only_the_driven_wheels_longitudinal_side_wall():
    """The relief multiplies the side wall's x part, −F_s|sin β| cos β, by exp(−k_r u) with
    u = cos β s/(1 − s) for a driven wheel, written out here; a braked, locked or freely rolling
    wheel (u ≤ 0) and every other output are untouched. Fx stays even in β, and a wheel driven
    backward gets the mirrored change."""
    from moonraker_mj.variants import soil_variant

    base = load_soil("toyoura")
    k = 1.5
    m0 = WheelSoilModel(base, "pfm2-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"side_wall_relief": k}), "pfm2-smooth")
    h = 0.02
    same = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    for s, beta in ((0.0, 30.0), (-0.4, 30.0), (-1.0, 45.0), (0.6, 0.0)):  # u ≤ 0, or no side wall at β = 0
        a, b = m0.at_sinkage(s, math.radians(beta), h), m1.at_sinkage(s, math.radians(beta), h)
        assert all(float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12) for o in same)
    for s, beta in ((0.2, 15.0), (0.5, 30.0), (0.9, 60.0)):
        bt = math.radians(beta)
        a, b = m0.at_sinkage(s, bt, h), m1.at_sinkage(s, bt, h)
        Fbx = -float(a.Fs) * math.sin(bt) * math.cos(bt)
        u = math.cos(bt) * s / (1.0 - s)
        assert float(b.Fx - a.Fx) == pytest.approx(Fbx * (math.exp(-k * u) - 1.0), rel=1e-6)
        assert float(b.Fx - a.Fx) > 0.0  # less drag
        for o in same[1:]:  # all but Fx
            assert float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12), o
        am, bm = m0.at_sinkage(s, -bt, h), m1.at_sinkage(s, -bt, h)
        assert float(bm.Fx - am.Fx) == pytest.approx(float(b.Fx - a.Fx), rel=1e-9)
    _driven_change_mirrors(m0, m1, 0.02, 30.0, 0.8, h)
    with pytest.raises(MoonrakerError, match="side_wall_relief"):
        soil_variant(base, {"side_wall_relief": -1.0})


def test_side_face_shear_acts_in_the_face_plane_only():
    """The leading side face's shear adds the law's ΔFx and ΔMy (written out here from the side
    wall's push |F_by| = F_s sin²β of the Ishigami combination), and −(b/2) ΔFx to Mz; the sinkage
    balance (Fz), Fy and Mx are untouched. A driven wheel is pushed forward, a freely rolling,
    braked or locked one held back; nothing at β = 0; Fx even and Mz odd in β; a wheel driven
    backward gets the mirrored change."""
    from moonraker_mj.terramechanics import bulldozing as bd
    from moonraker_mj.terramechanics import kinematics as km
    from moonraker_mj.variants import soil_variant

    base = load_soil("cmu-lab-sand")
    k = 0.8
    m0 = WheelSoilModel(base, "cmu-k10-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"side_face_shear": k}), "cmu-k10-smooth")
    P = m0.params
    h = 0.03
    a, b = m0.at_sinkage(0.5, 0.0, h), m1.at_sinkage(0.5, 0.0, h)
    assert all(float(getattr(b, o)) == float(getattr(a, o)) for o in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"))
    dfx = {}
    for s in (0.6, 0.0, -0.5, -1.0):
        bt = math.radians(45.0)
        a, b = m0.at_sinkage(s, bt, h), m1.at_sinkage(s, bt, h)
        mu, muy = km.kinematic_lengths(s, bt, P.r_e)
        N_f = float(a.Fs) * math.sin(bt) ** 2
        fx, my = bd.side_face_shear(N_f, bd.passive_side_wall_force(h, P.r, P.c, P.gamma, P.N_phi), h, P.r, P.c,
                                    P.delta, P.gamma, P.N_phi, float(mu), float(muy), P.gl_x, P.gl_w)
        dfx[s] = float(b.Fx - a.Fx)
        assert dfx[s] == pytest.approx(k * fx, rel=1e-9)
        assert float(b.My - a.My) == pytest.approx(k * my, rel=1e-9)
        assert float(b.Mz - a.Mz) == pytest.approx(-0.5 * m0.wheel.values.b * k * fx, rel=1e-9)
        for o in ("Fy", "Fz", "Mx"):
            assert float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12), o
        am, bm = m0.at_sinkage(s, -bt, h), m1.at_sinkage(s, -bt, h)
        assert float(bm.Fx - am.Fx) == pytest.approx(dfx[s], rel=1e-9)
        assert float(bm.Mz - am.Mz) == pytest.approx(-float(b.Mz - a.Mz), rel=1e-9)
    assert dfx[0.6] > 0.0 > dfx[0.0] and dfx[-1.0] < dfx[0.0]
    # the sinkage solved at a load is the same (the face's vertical shear cancels)
    a, b = m0.at_load(0.6, math.radians(45.0), 20.0), m1.at_load(0.6, math.radians(45.0), 20.0)
    assert float(b.sinkage_m) == pytest.approx(float(a.sinkage_m), rel=1e-12)
    _driven_change_mirrors(m0, m1, 0.01, 60.0, 0.5, h)
    with pytest.raises(MoonrakerError, match="side_face_shear"):
        soil_variant(base, {"side_face_shear": -1.0})


def test_strain_softening_lowers_the_shear_far_past_its_peak():
    """K_r = 1 is the Janosi–Hanamoto model exactly; below it the shear of a wheel at high slip
    (shear displacements of several j_s) falls toward K_r of its peak, clearly more than that of a
    wheel near free rolling, whose soil is sheared little."""
    from moonraker_mj.variants import soil_variant

    base = load_soil("toyoura")
    m0 = WheelSoilModel(base, "pfm2-smooth")
    same = WheelSoilModel(soil_variant(base, {"shear_residual_ratio": 1.0, "shear_softening_length": 0.01}),
                          "pfm2-smooth")
    soft = WheelSoilModel(soil_variant(base, {"shear_residual_ratio": 0.5, "shear_softening_length": 0.01}),
                          "pfm2-smooth")
    h = 0.015
    for s, bt in ((0.0, 0.0), (0.7, 0.3), (-0.6, 0.2)):
        a, b = m0.at_sinkage(s, bt, h), same.at_sinkage(s, bt, h)
        assert all(float(getattr(b, o)) == float(getattr(a, o)) for o in ("Fx", "Fy", "Fz", "My"))
    hi0, hi1 = m0.at_sinkage(0.8, 0.0, h), soft.at_sinkage(0.8, 0.0, h)
    lo0, lo1 = m0.at_sinkage(0.02, 0.0, h), soft.at_sinkage(0.02, 0.0, h)
    # the shear's part of the drawbar pull, Fx less the normal stresses' part
    thrust = [float(r.Fx - r.Fx_sigma) for r in (hi0, hi1, lo0, lo1)]
    assert 0.5 * thrust[0] < thrust[1] < 0.8 * thrust[0]
    assert thrust[1] / thrust[0] < thrust[3] / thrust[2] - 0.1  # softened more than at low slip
    assert abs(float(hi1.My)) < abs(float(hi0.My))
    with pytest.raises(MoonrakerError, match="shear_residual_ratio"):
        soil_variant(base, {"shear_residual_ratio": 1.5})


def test_slip_angle_power_shapes_only_the_rolling_slip_angle_term():
    """Option slip_angle_power p: the rolling term n_β (1 − w)(1 − cos β)^p. p = 2 is the default;
    p = 3 changes nothing at β = 0, nothing without n_β, and at 60° (1 − cos β = 1/2) adds half the
    exponent p = 2 adds, so the rolling wheel sinks less; an invalid power is refused by name."""
    from moonraker_mj.terramechanics.options import resolve_options
    from moonraker_mj.variants import soil_variant

    soil = soil_variant(load_soil("cmu-lab-sand"), {"n_beta": 0.5})
    opts = {**WheelSoilModel(soil, "cmu-k10-smooth").options}
    assert opts["slip_angle_power"] == 3  # the CMU sand is made for it
    two, three = ({**opts, "slip_angle_power": p} for p in (2, 3))
    m2, m3 = WheelSoilModel(soil, "cmu-k10-smooth", two), WheelSoilModel(soil, "cmu-k10-smooth", three)
    assert resolve_options()["slip_angle_power"] == 2
    for s in (0.0, 0.5):
        assert float(m3.at_load(s, 0.0, 20.0).sinkage_m) == float(m2.at_load(s, 0.0, 20.0).sinkage_m)
        assert float(m3.at_load(s, math.radians(60.0), 20.0).sinkage_m) < \
            float(m2.at_load(s, math.radians(60.0), 20.0).sinkage_m)
    plain = load_soil("cmu-lab-sand")
    a = WheelSoilModel(plain, "cmu-k10-smooth", two).at_load(0.5, math.radians(60.0), 20.0)
    b = WheelSoilModel(plain, "cmu-k10-smooth", three).at_load(0.5, math.radians(60.0), 20.0)
    assert float(a.sinkage_m) == float(b.sinkage_m) and float(a.Fy) == float(b.Fy)
    # at a given sinkage the smaller exponent gain carries more load
    h = 0.03
    free = (0.0, math.radians(60.0))  # free rolling at 60°: w = 1 − cos β = 1/2
    fz = {p: float(WheelSoilModel(soil, "cmu-k10-smooth", o).at_sinkage(*free, h).Fz) for p, o in ((2, two), (3, three))}
    assert fz[3] > fz[2]  # a smaller exponent gain: stiffer at h < 1 m
    with pytest.raises(MoonrakerError, match="slip_angle_power"):
        resolve_options(slip_angle_power=7)


def test_buried_side_wall_force_grows_with_sinkage():
    """Both side-wall laws stay positive and rising when the wheel sinks past its axle."""
    h = np.linspace(0.3, 1.5, 25) * 0.058
    for sw in ("hegedus_strips", "passive_segment"):
        m = WheelSoilModel("cmu-lab-sand", "cmu-k10-smooth",
                           f"b0,pressure=bekker,shear=isotropic,sinkage_limit=buried,side_wall={sw}")
        fs = m.at_sinkage(0.3, math.radians(60.0), h).Fs
        # the strips are cut at the axle and at zero width inside a quadrature segment: rising
        # to within 2 % (quadrature), the closed-form segment strictly
        tol = 0.02 if sw == "hegedus_strips" else 0.0
        assert np.all(fs > 0) and np.all(np.diff(fs) > -tol * fs[1:]), (sw, fs)
        assert fs[-1] > 1.4 * fs[len(h) // 2]  # still growing past the axle


def _sideways(m, beta_deg, h, rim_speed, speed=0.01):
    """Velocity form at sinkage h: a wheel travelling at ``speed`` and slip angle ``beta_deg``,
    its rim at ``rim_speed``, regularised as a testbed's steady rows are (v_ε = 10⁻⁴ of the
    speed: with the simulator's 2 mm/s a wheel sliding sideways at 10 mm/s is taken at 79°)."""
    bt = math.radians(beta_deg)
    return m.at_velocity(speed * math.cos(bt), speed * math.sin(bt), rim_speed / m.wheel.values.r, h=h,
                         v_eps=1e-4 * speed)[0]


def test_sideways_ploughing_removes_only_the_fore_aft_resistance_of_a_wheel_sliding_along_its_axle():
    """With the sideways-ploughing submodel (ε_p) a wheel that advances (β up to 75° at sinkages
    from a third of the radius to past the axle) keeps every output (to 10⁻⁶); one sliding along its axle
    (β = ±90°), locked or spinning, loses the normal stresses' x part Fx_σ and nothing else (Fy,
    Fz, the moments: the vertical balance and so the sinkage are unchanged). The change is even
    in β, continuous in β and across the axle (the law acts by the travel's direction, not by
    burial), and a wheel driven backward gets the mirrored change."""
    from moonraker_mj.variants import soil_variant

    base = load_soil("cmu-lab-sand")
    m0 = WheelSoilModel(base, "cmu-k10-smooth")  # made for sinkage_limit = buried
    m1 = WheelSoilModel(soil_variant(base, {"passive_mobilisation": 0.04}), "cmu-k10-smooth")
    r = m0.wheel.values.r
    outs = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "Fx_sigma")
    for beta in (0.0, 30.0, -60.0, 75.0):
        for h in (0.3 * r, 0.8 * r, 1.2 * r):
            for rim in (0.0, 0.01, 0.05):
                a, b = _sideways(m0, beta, h, rim), _sideways(m1, beta, h, rim)
                for o in outs[1:6]:
                    assert float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12), o
                for o in ("Fx", "Fx_sigma"):  # to 10⁻⁶ of Fx_σ (at 75° past the axle m = 1 − 4 × 10⁻⁷)
                    assert abs(float(getattr(b, o) - getattr(a, o))) <= 1e-6 * abs(float(a.Fx_sigma)), (beta, h, o)
    for beta in (90.0, -90.0):
        for h in (0.8 * r, 1.2 * r):
            for rim in (0.0, 0.05):
                a, b = _sideways(m0, beta, h, rim), _sideways(m1, beta, h, rim)
                # (regularised at 89.994°, b|cot β| = 5 μm: under 1 % of the resistance is left)
                assert abs(float(a.Fx_sigma)) > 0.5 and abs(float(b.Fx_sigma)) < 0.01 * abs(float(a.Fx_sigma))
                assert float(b.Fx - a.Fx) == pytest.approx(float(b.Fx_sigma - a.Fx_sigma), rel=1e-9)
                for o in ("Fy", "Fz", "Mx", "My", "Mz"):
                    assert float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12), o
    # even in β, continuous in β (falling to nothing over the last degrees) and across the axle
    d = [float(_sideways(m1, bt, 1.1 * r, 0.05).Fx - _sideways(m0, bt, 1.1 * r, 0.05).Fx)
         for bt in (80.0, 86.0, 88.0, 89.0, 89.5, 90.0)]
    assert abs(d[0]) < 1e-4 * d[-1] and np.all(np.diff(d) > 0.0), d
    assert d[-1] == pytest.approx(float(-_sideways(m0, 90.0, 1.1 * r, 0.05).Fx_sigma), rel=0.01)
    assert float(_sideways(m1, -89.0, 1.1 * r, 0.05).Fx) == pytest.approx(float(_sideways(m1, 89.0, 1.1 * r, 0.05).Fx),
                                                                         rel=1e-12)
    h = r * (1.0 + np.array([-1e-7, 0.0, 1e-7]))
    fx = _sideways(m1, 89.0, h, 0.05).Fx
    assert np.ptp(fx) < 1e-4 * np.max(np.abs(fx))
    # solved at a load, the sinkage of a wheel sliding along its axle is the same
    a = m0.at_velocity(0.0, 0.01, 0.05 / r, W=17.0, v_eps=1e-6)[0]
    b = m1.at_velocity(0.0, 0.01, 0.05 / r, W=17.0, v_eps=1e-6)[0]
    assert float(b.sinkage_m) == pytest.approx(float(a.sinkage_m), rel=1e-12)
    _driven_change_mirrors(m0, m1, 0.01, 89.0, 0.5, 1.1 * r)
    with pytest.raises(MoonrakerError, match="passive_mobilisation"):
        soil_variant(base, {"passive_mobilisation": -0.1})


def test_sideways_ploughing_keeps_the_invariants():
    """With the sideways-ploughing submodel on, rim and buried, smooth and grousered wheels: every
    output finite and the load balanced, Fx, Fz, My even and Fy, Mx, Mz odd in β, the reverse
    mirror and rate independence."""
    from moonraker_mj.variants import soil_variant

    # nearly sideways (89.7°, above v_ε): m(β) < 1
    assert_submodel_keeps_invariants(soil_variant(SOIL, {"passive_mobilisation": 0.04}), 0.0025, 0.5, 0.03)


def assert_submodel_keeps_invariants(soil, vx, vy, rim_speed):
    """The invariants of a submodel switched on in ``soil``, rim and buried, smooth and grousered
    wheels: every output finite and the load balanced, Fx, Fz, My even and Fy, Mx, Mz odd in β;
    at the velocity (vx, vy) with the rim at ``rim_speed``, the reverse mirror and rate independence."""
    s, b = np.meshgrid(S, B, indexing="ij")
    for wheel in ("pfm2-smooth", "pfm2"):
        for opts in ("b0", "b0,sinkage_limit=buried,shear=isotropic,side_wall=passive_segment"):
            m = WheelSoilModel(soil, wheel, opts)
            p, n = m.at_load(s, b, W_NOMINAL), m.at_load(s, -b, W_NOMINAL)
            for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "sinkage_m"):
                assert np.all(np.isfinite(getattr(p, name))), (opts, name)
            assert np.allclose(p.Fz, W_NOMINAL, rtol=1e-9) and np.all(p.status == 0), opts
            for even in ("Fx", "Fz", "My", "sinkage_m"):
                assert np.array_equal(getattr(p, even), getattr(n, even)), (opts, even)
            for odd in ("Fy", "Mx", "Mz"):
                assert np.array_equal(getattr(p, odd), -getattr(n, odd)), (opts, odd)
            om = rim_speed / m.slip_radius
            a = m.at_velocity(vx, vy, om, W=W_NOMINAL)[0]
            c = m.at_velocity(-vx, vy, -om, W=W_NOMINAL)[0]
            big = m.at_velocity(10 * vx, 10 * vy, 10 * om, W=W_NOMINAL)[0]
            for name in ("Fx", "My", "Mz"):
                assert float(getattr(c, name)) == pytest.approx(-float(getattr(a, name)), rel=1e-12, abs=1e-15)
            for name in ("Fx", "Fy", "My", "Mz", "sinkage_m"):
                assert float(getattr(big, name)) == pytest.approx(float(getattr(a, name)), rel=1e-12, abs=1e-15)
