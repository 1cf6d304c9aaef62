"""The skid side wall (soil ``skid_side_wall``, k_w): a rim that does not roll with its travel pushes
its side wall across at Pavlov & Johnson's F_s|sin β| rather than Ishigami's F_s sin²β, by its
sliding share. Its limits (nothing straight ahead, sliding along the axle, or once the rim turns at
the travel speed; continuous; odd in β), what it changes in the model, and the invariants with it on."""

import math

import numpy as np
import pytest

from moonraker_mj.errors import MoonrakerError
from moonraker_mj.parameters import load_soil
from moonraker_mj.terramechanics import WheelSoilModel
from moonraker_mj.terramechanics import bulldozing as bd
from moonraker_mj.variants import soil_variant

from .test_invariants import SOIL, assert_submodel_keeps_invariants

K_W = 0.7


def _moving(m, beta_deg, h, rim_speed, speed=0.01):
    """Velocity form at sinkage h: travel at ``speed`` and slip angle ``beta_deg``, rim at
    ``rim_speed``, regularised as a testbed's steady rows are (v_ε = 10⁻⁴ of the speed)."""
    bt = math.radians(beta_deg)
    return m.at_velocity(speed * math.cos(bt), speed * math.sin(bt), rim_speed / m.wheel.values.r, h=h,
                         v_eps=1e-4 * speed)[0]


def test_the_law_moves_the_sliding_share_from_ishigami_to_pavlov_johnson():
    """ΔF_by = −sgn β k_w w F_s |sin β|(1 − |sin β|): with Ishigami's −F_s sin²β it gives
    −F_s |sin β| sgn β (Pavlov & Johnson's) at k_w w = 1; zero at β = 0, ±90° and w = 0, odd in β,
    linear in k_w, w and F_s, largest at 30° (a quarter of F_s)."""
    F_s = 12.0
    for beta in np.radians([10.0, 30.0, 45.0, 75.0]):
        _, fby = bd.bulldozing_ishigami_code(F_s, beta)
        assert fby + bd.skid_side_wall(F_s, 1.0, beta, 1.0) == pytest.approx(-F_s * math.sin(beta), rel=1e-12)
        assert bd.skid_side_wall(F_s, 0.4, -beta, 0.5) == pytest.approx(-bd.skid_side_wall(F_s, 0.4, beta, 0.5))
        assert bd.skid_side_wall(F_s, 0.4, beta, 0.5) == pytest.approx(0.2 * bd.skid_side_wall(F_s, 1.0, beta, 1.0))
    for beta, w in ((0.0, 1.0), (0.5 * math.pi, 1.0), (-0.5 * math.pi, 1.0), (0.5, 0.0)):
        assert abs(bd.skid_side_wall(F_s, w, beta, 1.0)) < 1e-12 * F_s
    assert bd.skid_side_wall(F_s, 1.0, math.radians(30.0), 1.0) == pytest.approx(-0.25 * F_s)
    grid = np.radians(np.linspace(0.0, 90.0, 181))
    assert np.argmin(bd.skid_side_wall(F_s, 1.0, grid, 1.0)) == 60
    assert np.max(np.abs(np.diff(bd.skid_side_wall(F_s, 1.0, grid, 1.0)))) < 0.01 * F_s  # continuous


def test_skid_side_wall_adds_only_the_sliding_wheels_lateral_push():
    """On the CMU sand (Ishigami's combination, the Rankine side face): a locked and a braked wheel
    at 30° get ΔFy of the law (written out with the model's own F_s and sliding share) and the
    moments of a lateral force at the rim point of θm; Fx, Fz, My are untouched (no side-face shear
    in the set), and so is the sinkage at a load. Nothing changes straight ahead, sliding along the
    axle, or once the rim turns at the travel speed; the change is odd in β, continuous in the rim
    speed through the travel speed and across the axle."""
    base = load_soil("cmu-lab-sand")
    m0 = WheelSoilModel(base, "cmu-k10-smooth")
    m1 = WheelSoilModel(soil_variant(base, {"skid_side_wall": K_W}), "cmu-k10-smooth")
    r = m0.wheel.values.r
    for rim, w in ((0.0, 1.0), (0.004, 0.6)):
        for h in (0.5 * r, 1.1 * r):
            a, b = _moving(m0, 30.0, h, rim), _moving(m1, 30.0, h, rim)
            dfy = K_W * w * float(a.Fs) * 0.5 * 0.5
            assert float(a.Fy - b.Fy) == pytest.approx(dfy, rel=1e-6)  # more push against the sliding (Fy < 0)
            thm = float(a.theta_m)
            assert float(b.Mx - a.Mx) == pytest.approx(float(b.Fy - a.Fy) * r * math.cos(thm), rel=1e-6)
            assert float(b.Mz - a.Mz) == pytest.approx(float(b.Fy - a.Fy) * r * math.sin(thm), rel=1e-6)
            for o in ("Fx", "Fz", "My"):
                assert float(getattr(b, o)) == pytest.approx(float(getattr(a, o)), rel=1e-12, abs=1e-12), o
            an, bn = _moving(m0, -30.0, h, rim), _moving(m1, -30.0, h, rim)
            assert float(bn.Fy - an.Fy) == pytest.approx(-float(b.Fy - a.Fy), rel=1e-9)
    for beta, rim in ((0.0, 0.0), (90.0, 0.0), (30.0, 0.01), (30.0, 0.05), (60.0, 0.02)):
        a, b = _moving(m0, beta, 0.8 * r, rim), _moving(m1, beta, 0.8 * r, rim)
        assert abs(float(b.Fy - a.Fy)) <= 1e-6 * max(abs(float(a.Fy)), 1.0), (beta, rim)
    near = [float(_moving(m1, 45.0, 0.8 * r, v).Fy - _moving(m0, 45.0, 0.8 * r, v).Fy)
            for v in (0.0099, 0.00999, 0.01)]
    assert abs(near[0]) < 2e-2 * abs(float(_moving(m1, 45.0, 0.8 * r, 0.0).Fy - _moving(m0, 45.0, 0.8 * r, 0.0).Fy))
    assert abs(near[1]) < abs(near[0]) and abs(near[2]) < 1e-9 * abs(near[0])
    h = r * (1.0 + np.array([-1e-7, 0.0, 1e-7]))
    fy = _moving(m1, 45.0, h, 0.0).Fy
    assert np.ptp(fy) < 1e-4 * np.max(np.abs(fy))
    a = m0.at_velocity(0.0087, 0.005, 0.0, W=20.0, v_eps=1e-6)[0]
    b = m1.at_velocity(0.0087, 0.005, 0.0, W=20.0, v_eps=1e-6)[0]
    assert float(b.sinkage_m) == pytest.approx(float(a.sinkage_m), rel=1e-12)
    with pytest.raises(MoonrakerError, match="skid_side_wall"):
        soil_variant(base, {"skid_side_wall": -1.0})


def test_skid_side_wall_keeps_the_invariants():
    """With the skid side wall on, rim and buried, smooth and grousered wheels: every output finite
    and the load balanced, Fx, Fz, My even and Fy, Mx, Mz odd in β, the reverse mirror and rate
    independence of a braked wheel at a slip angle."""
    # braked at 37°: w = 0.6
    assert_submodel_keeps_invariants(soil_variant(SOIL, {"skid_side_wall": 1.5}), 0.04, 0.03, 0.02)


def test_the_parameter_names_the_option_it_needs():
    """The soil field's description names the model option it acts under as the option table
    spells it (``bulldozing = ishigami_code``), not a value of another option."""
    import re

    from moonraker_mj.parameters.schema import SoilParameters, field_specs
    from moonraker_mj.terramechanics.options import OPTIONS

    text = field_specs(SoilParameters)["skid_side_wall"].description
    named = re.findall(r"(\w+) = (\w+) only", text)
    assert named == [("bulldozing", "ishigami_code")] and named[0][1] in OPTIONS[named[0][0]], text
