"""A wheel sliding along its axle without rolling is moving, not at rest."""

import math

import pytest

from moonraker_mj.terramechanics import WheelSoilModel


@pytest.mark.parametrize("beta_deg", [70.0, 75.0])  # vx = 3.4, 2.6 mm/s: above v_ε, below 3 v_ε
def test_locked_wheel_sliding_sideways_slowly_forward_is_not_standstill(beta_deg):
    """vx = 10 mm/s · cos β is below the standstill band (3 v_ε = 6 mm/s), the travel speed is
    not: the velocity form must equal the slip form of the locked wheel (s = −1), with no
    free-rolling forces subtracted (they were, through |vx| alone)."""
    m = WheelSoilModel("toyoura", "pfm2-smooth", "b0")
    b, v, h = math.radians(beta_deg), 0.01, 0.02
    moving, s, _ = m.at_velocity(v * math.cos(b), v * math.sin(b), 0.0, h=h)
    locked = m.at_sinkage(-1.0, b, h)
    assert s == -1.0
    for k in ("Fx", "Fy", "My", "Fx_sigma"):
        assert getattr(moving, k) == pytest.approx(getattr(locked, k), rel=1e-9, abs=1e-12), k
