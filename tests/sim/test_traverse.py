"""The co-simulation: model sanity, regression on side slip per slope, physics, statuses.

Regression values (side slip after 30 s at 3 cm/s, heading 0, default model, table mode)
are justified three ways, checked below: (1) the direct mode at dt = 0.25 ms gives the same
side slip to 0.1 mm; (2) the simulated steady slip angle is the one at which the quasi-static
lateral force balance 4 Fy(s, β, m g cos α / 4) = m g sin α holds (within 0.2°); (3) the
total normal load equals m g cos α.
"""

import math

import mujoco
import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.parameters import load_rover
from moonraker_mj.sim import RunConfig, load_scene, simulate
from moonraker_mj.terramechanics import WheelSoilModel

M_TOT = 6.928
G = 9.80665
# side slip [m] after 30 s at 3 cm/s (see module docstring)
SIDE_SLIP_30S = {0: 0.0, 5: 0.09349, 10: 0.20164, 15: 0.33092, 20: 0.49209}

_cache = {}


def run(**kw):
    key = tuple(sorted(kw.items()))
    if key not in _cache:
        _cache[key] = simulate(RunConfig(**{"duration": 30.0, **kw}))
    return _cache[key]


def test_scene_compiles_steps_without_warnings_and_matches_the_rover_set():
    sc = load_scene(math.radians(20.0))
    m, d = sc.model, sc.data
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    rover = load_rover("moonraker").values
    assert m.body("chassis").mass[0] == pytest.approx(rover.body_mass)
    assert np.allclose(m.body("chassis").inertia, rover.body_inertia)
    for name, pos in zip(("wheel_fl", "wheel_rl", "wheel_rr", "wheel_fr"), rover.wheel_positions):
        b = m.body(name)
        assert b.mass[0] == pytest.approx(rover.wheel_mass) and np.allclose(b.inertia, rover.wheel_inertia)
        assert np.allclose(m.body_pos[b.id], pos)
    for g in ("wheel_fl", "belly"):
        assert m.geom(g).condim[0] == 1  # frictionless contact carries the load only
    assert np.allclose(m.opt.gravity, G * np.array([0, -math.sin(math.radians(20)), -math.cos(math.radians(20))]))


@pytest.mark.parametrize("slope", sorted(SIDE_SLIP_30S))
def test_side_slip_regression(slope):
    s = run(slope_deg=slope).summary
    assert s["status"] == "ok"
    assert s["side_slip_m"] == pytest.approx(SIDE_SLIP_30S[slope], rel=5e-3, abs=5e-4)
    assert s["mean_total_load_N"] == pytest.approx(M_TOT * G * math.cos(math.radians(slope)), rel=1e-6)
    assert s["clipped_lookups"] == 0


@pytest.mark.parametrize("slope", [10, 20])
def test_steady_slip_angle_is_the_quasi_static_lateral_balance(slope):
    from scipy.optimize import brentq

    s = run(slope_deg=slope).summary
    model = WheelSoilModel("toyoura", "pfm2", "b0")
    a = math.radians(slope)
    W, F = M_TOT * G * math.cos(a) / 4, M_TOT * G * math.sin(a) / 4
    beta = brentq(lambda b: float(model.at_load(s["mean_slip"], -b, W).Fy) - F, 1e-6, 1.4)
    assert s["mean_slip_angle_deg"] == pytest.approx(-math.degrees(beta), abs=0.15)


@pytest.mark.slow
def test_direct_mode_reference_integration_matches_regression():
    ref = simulate(RunConfig(slope_deg=20, duration=30, direct=True, dt=2.5e-4)).summary
    assert ref["side_slip_m"] == pytest.approx(SIDE_SLIP_30S[20], abs=1e-4)


def test_table_mode_against_direct_mode():
    t, d = run(slope_deg=20).summary, run(slope_deg=20, direct=True).summary
    assert d["mode"] == "direct" and d["table_id"] is None
    assert abs(t["drift_angle_deg"] - d["drift_angle_deg"]) < 0.02  # issue: 0.2; measured 0.004
    # its speed (issue target 10× real time) is measured by scripts/bench.py, not timed here: on a
    # shared machine a test run beside other work measured 9.7× for the ~20× it runs at alone


def test_flat_ground_no_drift_and_mirrored_heading():
    flat = run(slope_deg=0).summary
    assert abs(flat["side_slip_m"]) < 1e-9 and abs(flat["heading_creep_deg_s"]) < 1e-6
    plus, minus = run(slope_deg=0, heading_deg=10).summary, run(slope_deg=0, heading_deg=-10).summary
    assert plus["drift_angle_deg"] == pytest.approx(-minus["drift_angle_deg"], abs=1e-9)
    assert plus["drift_angle_deg"] == pytest.approx(-10.0, abs=1e-3)  # straight along the heading


def test_reversed_traverse_on_a_slope_is_the_mirror_image():
    fwd = run(slope_deg=15).summary
    back = run(slope_deg=15, heading_deg=180).summary
    assert back["displacement_x_m"] == pytest.approx(-fwd["displacement_x_m"], rel=1e-6)
    assert back["side_slip_m"] == pytest.approx(fwd["side_slip_m"], rel=1e-6)
    assert back["mean_slip_angle_deg"] == pytest.approx(-fwd["mean_slip_angle_deg"], abs=1e-6)


def test_a_negative_slope_is_the_mirror_image_with_side_slip_still_down_slope():
    pos = run(slope_deg=15).summary
    neg = run(slope_deg=-15).summary
    assert neg["side_slip_m"] == pytest.approx(pos["side_slip_m"], rel=1e-6) and neg["side_slip_m"] > 0.1
    assert neg["drift_angle_deg"] == pytest.approx(pos["drift_angle_deg"], rel=1e-6)
    assert neg["mean_slip_angle_deg"] == pytest.approx(-pos["mean_slip_angle_deg"], abs=1e-6)


def test_drift_angle_independent_of_speed_over_the_same_distance():
    """The thesis's result (3 against 10 cm/s): drift angle within 0.5° over the same path."""
    d3 = run(slope_deg=20, speed=0.03, duration=1.0 / 0.03).summary
    d10 = run(slope_deg=20, speed=0.10, duration=1.0 / 0.10).summary
    assert abs(d3["drift_angle_deg"] - d10["drift_angle_deg"]) < 0.5
    assert abs(d3["mean_slip_angle_deg"] - d10["mean_slip_angle_deg"]) < 0.1


@pytest.mark.parametrize("slope", [0, 20, 30])
def test_stable_at_1ms_from_1_to_10_cm_s(slope):
    """dt = 1 ms against 0.25 ms; at 1 cm/s the explicit coupling had a period-2 limit cycle."""
    for v in (0.01, 0.10):
        a = run(slope_deg=slope, speed=v, duration=0.5 / v).summary
        b = run(slope_deg=slope, speed=v, duration=0.5 / v, dt=2.5e-4).summary
        assert a["status"] == b["status"] == "ok"
        assert abs(a["drift_angle_deg"] - b["drift_angle_deg"]) < 0.02
        assert abs(a["mean_slip"] - b["mean_slip"]) < 1e-3


def test_explicit_coupling_limit_cycle_is_reported_as_unstable():
    res = simulate(RunConfig(slope_deg=20, speed=0.01, duration=10, implicit_slip=0.0))
    assert res.summary["status"] == "unstable" and res.summary["duration_s"] < 1.0
    assert np.all(np.isfinite(res.data))


def test_slip_angle_settles_and_heading_creep_is_measured():
    """Figs 33–35: β settles to a constant; the heading creeps slowly down-slope (measured:
    about −0.08°/s at 3 cm/s on 20°, i.e. −2.7° per metre), which heading hold removes."""
    r = run(slope_deg=20)
    s = r.summary
    assert s["slip_angle_std_deg"] < 0.1
    assert -0.12 < s["heading_creep_deg_s"] < -0.04
    held = run(slope_deg=20, heading_hold=True).summary
    assert abs(held["heading_creep_deg_s"]) < 0.005 and abs(held["final_heading_deg"]) < 0.3
    assert held["drift_angle_deg"] < s["drift_angle_deg"]


def test_deterministic():
    a = simulate(RunConfig(slope_deg=10, duration=5))
    b = simulate(RunConfig(slope_deg=10, duration=5))
    assert np.array_equal(a.data, b.data)


def test_the_trajectory_does_not_depend_on_the_record_rate():
    """The loop runs in chunks of whole records (994 steps at 70 Hz, not a multiple of the implicit
    damping's 5-step update) and computes the yaw only where it records: at the times both records
    share (every 70 ms), the states of a 70 Hz and a 100 Hz run are the same to the bit."""
    a = simulate(RunConfig(slope_deg=20, duration=3, record_hz=100))
    b = simulate(RunConfig(slope_deg=20, duration=3, record_hz=70))
    body = [a.columns.index(c) for c in ("time_s", "x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "vx_m_s")]
    assert np.array_equal(a.data[::7, body][:40], b.data[::5, body][:40])


def test_statuses_slide_and_stall_stop_cleanly():
    slide = run(slope_deg=45, duration=20).summary
    assert slide["status"] == "slid_away" and slide["duration_s"] < 10
    stall = run(slope_deg=30, heading_deg=90, wheel="pfm2-smooth", duration=20)
    assert stall.summary["status"] == "stalled"
    assert np.all(np.isfinite(stall.data))


def test_bogged_in_soft_soil_is_reported_as_sunk(tmp_path):
    soft = tmp_path / "mud.toml"
    soft.write_text('kind = "measured"\nsource = "test"\n[values]\nc = 0\nphi = { value = 30, unit = "deg" }\n'
                    'n = 1.0\nrho = 1000\na0 = 0.4\na1 = 0.15\nkappa = 0.5\nk_x0 = 0.02\nk_y0 = 0.02\n'
                    'k_phi_prime = 0.4\n')
    res = simulate(RunConfig(slope_deg=0, duration=5, soil=str(soft), direct=True))
    assert res.summary["status"] == "sunk"
    assert np.all(np.isfinite(res.data))
    with pytest.raises(MoonrakerError, match="can carry"):  # no table can be built for it
        simulate(RunConfig(slope_deg=0, duration=5, soil=str(soft)))


def test_torque_input_reaches_the_speed_and_reports_torques():
    r = run(slope_deg=10, input="torque")
    s = r.summary
    assert s["status"] == "ok"
    v = np.hypot(r.column("vx_m_s"), r.column("vy_m_s"))[len(r.data) // 2:]
    vfwd = v * np.cos(np.radians(s["mean_slip_angle_deg"]))
    assert np.mean(vfwd) == pytest.approx(0.03, rel=0.02)
    tau = np.array([r.wheel("torque_Nm", i) for i in range(1, 5)])
    assert np.all(tau[:, len(r.data) // 2:] > 0) and s["energy_J"] > 0
    # the torque run's average wheel rate is the velocity input that gives the same traverse
    omega = np.mean([r.wheel("omega_rad_s", i)[len(r.data) // 2:] for i in range(1, 5)])
    assert 0.25 < omega < 0.35


@pytest.mark.parametrize("law", ["eq57", "feedback"])
def test_wheel_rate_laws(law):
    s = run(slope_deg=10, wheel_rate_law=law).summary
    assert s["status"] == "ok"
    if law == "feedback":  # ω = v/(r(1 − s)cosγ): the x_h speed is the desired one
        assert s["displacement_x_m"] / 30.0 == pytest.approx(0.03, rel=0.02)


@pytest.mark.parametrize("kw, pattern", [
    ({"slope_deg": 90}, r"--slope = 90 deg is outside the valid range \(-90, 90\)"),
    ({"speed": -0.01}, r"--speed = -0.01 m/s is outside"),
    ({"duration": -1}, r"--duration = -1 s is outside"),
    ({"input": "thrust"}, "--input 'thrust' is not valid"),
    ({"wheel_rate_law": "magic"}, "--wheel-rate-law 'magic' is not valid"),
    ({"model": "b0,shear=foo"}, "model option shear"),
    ({"wheel": "cmu-k10-smooth"}, "r = 0.058 m but the Moonraker model"),
    ({"input": "torque", "heading_hold": True}, "heading-hold and turns work with --input velocity only"),
    ({"speed": 0.001}, r"--speed = 0.001 m/s is inside the standstill band \(below 3 v_eps = 0.006 m/s\)"),
])
def test_bad_input(kw, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        simulate(RunConfig(**{"duration": 1.0, **kw}))


@pytest.mark.parametrize("mass_scale", [0.8, 1.25])
def test_a_rescaled_rover_starts_at_its_heading_and_speed(mass_scale):
    """Rover masses other than the MJCF's are set before the rover is placed: MuJoCo's
    mj_setConst resets the positions to qpos0, which had turned the heading back to 0 (a fitted
    rover set simulated at heading 10° ran at 0°, its velocity still along 10°)."""
    res = simulate(RunConfig(slope_deg=20, heading_deg=10, speed=0.06, duration=0.5, mass_scale=mass_scale,
                             record_hz=50))
    assert math.degrees(res.column("yaw_rad")[0]) == pytest.approx(10.0, abs=1e-6)
    ref = simulate(RunConfig(slope_deg=20, heading_deg=10, speed=0.06, duration=0.5, record_hz=50))

    def start_speed(r):  # over the first record interval
        x, y, t = r.column("x_m"), r.column("y_m"), r.column("time_s")
        return math.hypot(x[1] - x[0], y[1] - y[0]) / (t[1] - t[0])

    assert start_speed(res) == pytest.approx(start_speed(ref), rel=0.05)
    assert abs(res.column("y_m")[-1] - ref.column("y_m")[-1]) < 0.002  # a lighter/heavier rover, same start
