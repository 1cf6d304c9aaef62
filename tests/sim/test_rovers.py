"""Rovers from their MJCF: the six-wheel Sojourner (compiles cleanly, matches its model card, stands
still, crosses and climbs 0–20°, its suspension follows a bump), mixed wheel sets, the wheel-set
radius check, and bad rover sets and MJCFs refused in one line naming the file and the item."""

import json
import math
import re

import mujoco
import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.parameters import load_rover
from moonraker_mj.sim import RunConfig, Terrain, load_scene, parse_ground, simulate
from moonraker_mj.sim.scene import models_dir

G = 9.80665
SOJOURNER = dict(rover="sojourner", soil="jsme2005-regolith")  # a firm regolith: its smooth rim drives


def test_sojourner_compiles_without_warnings_and_matches_its_model_card(capfd):
    """The scene compiles and steps at rest without a MuJoCo warning; the masses, wheel radii,
    centres and the rocker-bogie chains are the model card's."""
    sc = load_scene(0.0, rover="sojourner")
    m, d = sc.model, sc.data
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_step(m, d, nstep=1000)
    assert all(w.number == 0 for w in d.warning)
    assert capfd.readouterr().err == ""
    assert m.body_subtreemass[sc.root_body] == pytest.approx(11.5)
    assert sc.wheel_names == ["wheel_lf", "wheel_lm", "wheel_lr", "wheel_rr", "wheel_rm", "wheel_rf"]
    assert [w.left for w in sc.wheels] == [True] * 3 + [False] * 3
    assert all(w.radius == 0.065 and w.width == pytest.approx(0.07) for w in sc.wheels)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_kinematics(m, d)
    centres = np.array([d.xpos[w.body] for w in sc.wheels])
    assert np.allclose(centres[:, 0], [0.25, 0.0, -0.25, -0.25, 0.0, 0.25]) and np.allclose(centres[:, 2], 0.065)
    assert np.allclose(np.abs(centres[:, 1]), 0.205)
    chains = [[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in w.chain] for w in sc.wheels]
    assert chains[0] == ["rocker_left", "bogie_left"] and chains[2] == ["rocker_left"]
    assert chains[3] == ["rocker_right"] and chains[5] == ["rocker_right", "bogie_right"]


def test_sojourner_stands_still_on_flat_ground_with_its_weight_spread_evenly():
    """Wheels held at rest on flat ground: the rover does not creep (the resting soil wrench is
    faded out), each wheel carries m g / 6 on average, the suspension stays straight. (At rest the
    loads jitter from step to step, a few N about the mean: docs/limitations.md.)"""
    sc = load_scene(0.0, rover="sojourner")
    m, d = sc.model, sc.data
    terrain = Terrain(m, rover="sojourner", soil="jsme2005-regolith")
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    x0 = d.qpos[:3].copy()
    terrain.step(m, d, nstep=1000)
    loads = []
    for _ in range(1000):
        terrain.step(m, d)
        loads.append(terrain.wheel_state()["load_N"])
    loads = np.mean(loads, axis=0)
    assert np.linalg.norm(d.qpos[:3] - x0) < 1e-3
    assert loads.sum() == pytest.approx(11.5 * G, rel=5e-3)
    assert np.allclose(loads, 11.5 * G / 6, rtol=0.1)
    assert np.all(np.abs(d.qpos[[m.jnt_qposadr[j] for j in sc.link_joints]]) < math.radians(0.5))


@pytest.fixture(scope="module")
def crossings():
    return {slope: simulate(RunConfig(slope_deg=slope, duration=8, **SOJOURNER)).summary for slope in (0, 10, 20)}


@pytest.mark.parametrize("slope", [0, 10, 20])
def test_sojourner_crosses_slopes_of_0_to_20_deg(crossings, slope):
    """Across the slope at 3 cm/s commanded: it drives on, its six loads sum to m g cos α, and it
    slides down-slope more the steeper it is (none on the flat)."""
    s = crossings[slope]
    assert s["status"] == "ok" and s["wheels"] == 6 and s["rover"] == "sojourner"
    assert s["displacement_x_m"] > 0.2
    assert s["mean_total_load_N"] == pytest.approx(11.5 * G * math.cos(math.radians(slope)), rel=2e-3)
    assert s["clipped_lookups"] == 0
    if slope == 0:
        assert abs(s["side_slip_m"]) < 1e-6
    else:
        lower = crossings[slope - 10]
        assert s["side_slip_m"] > lower["side_slip_m"] + 0.02
        assert s["mean_slip_angle_deg"] < lower["mean_slip_angle_deg"] - 5.0


def test_sojourner_climbs_a_20_deg_slope():
    """Nose up-slope on 20°: it gains height (up-slope displacement), with more slip than across."""
    s = simulate(RunConfig(slope_deg=20, heading_deg=90, duration=8, **SOJOURNER)).summary
    assert s["status"] == "ok" and s["side_slip_m"] < -0.05  # side slip is down-slope: negative is up
    assert 0.3 < s["mean_slip"] < 0.95


def test_rockers_and_bogies_follow_a_bump_the_rockers_through_the_differential(tmp_path):
    """A bump under the left wheels only (an elevation file): the left bogie tilts as its wheels
    pass, the rockers turn opposite ways (the differential), the right bogie hardly moves."""
    x, y = np.meshgrid(np.linspace(-2, 2, 101), np.linspace(2, -2, 101))  # row 0 is the +y edge
    z = np.where((np.abs(x - 0.6) < 0.15) & (y > 0.1) & (y < 0.3), 0.04 * np.cos(math.pi * (x - 0.6) / 0.3) ** 2, 0.0)
    np.save(tmp_path / "bump.npy", z)
    res = simulate(RunConfig(slope_deg=0, duration=35, terrain=str(tmp_path / "bump.npy"), terrain_size=(4.0, 4.0),
                             **SOJOURNER))
    assert res.summary["status"] == "ok" and res.summary["displacement_x_m"] > 1.0
    q = {j: np.degrees(res.column(f"joint_{j}")) for j in ("rocker_left", "rocker_right", "bogie_left", "bogie_right")}
    assert np.ptp(q["bogie_left"]) > 5.0 and np.ptp(q["bogie_right"]) < 0.5 * np.ptp(q["bogie_left"])
    assert np.ptp(q["rocker_left"]) > 1.0
    assert np.allclose(q["rocker_right"], -q["rocker_left"], atol=0.05)


def _rover_file(tmp_path, name, text):
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return p


def _moonraker_set(tmp_path, name, wheels):
    body = 'kind = "measured"\nsource = "test"\n[values]\nwheel_set = "pfm2"\nmjcf = "%s"\n' % (
        models_dir() / "moonraker" / "scene.xml")
    return _rover_file(tmp_path, name, body + "".join(f'[[wheels]]\nbody = "{b}"\n' + (f'wheel_set = "{w}"\n' if w else "")
                                                      for b, w in wheels))


def test_mixed_wheel_sets_get_a_table_each(tmp_path):
    """Grousered front wheels and smooth rear ones (same size): one table per wheel set, each wheel's
    rate from its own slip radius, and the grousered wheels pull while the smooth ones are pushed."""
    mixed = _moonraker_set(tmp_path, "mixed", [("wheel_fl", ""), ("wheel_rl", "pfm2-smooth"),
                                               ("wheel_rr", "pfm2-smooth"), ("wheel_fr", "")])
    res = simulate(RunConfig(rover=str(mixed), slope_deg=0, duration=8))
    s = res.summary
    assert s["status"] == "ok" and isinstance(s["table_id"], list) and len(s["table_id"]) == 2
    steady = res.column("time_s") > 4.0
    fx = [np.mean(res.wheel("Fx_N", i)[steady]) for i in range(1, 5)]
    assert min(fx[0], fx[3]) > 0.5 > -0.5 > max(fx[1], fx[2])
    omega = [np.mean(res.wheel("omega_rad_s", i)[steady]) for i in range(1, 5)]
    assert omega[1] > 1.1 * omega[0]  # the smooth wheels' slip radius is the rim's, 0.09 m, not r_eff
    assert [w["wheel_set"] for w in res.meta["wheels"]] == ["pfm2", "pfm2-smooth", "pfm2-smooth", "pfm2"]


def test_a_wheel_set_of_another_size_is_refused_naming_both_radii():
    with pytest.raises(MoonrakerError, match=r"wheel set 'pfm2' has r = 0\.09 m but the Sojourner model's wheel "
                                             r"'wheel_lf' has r = 0\.065 m"):
        simulate(RunConfig(rover="sojourner", wheel="pfm2", duration=1))


def _mjcf_with(tmp_path, old, new):
    """Moonraker's MJCF with one edit, as a scene next to a rover set naming it."""
    robot = (models_dir() / "moonraker" / "moonraker.xml").read_text()
    assert old in robot
    (tmp_path / "robot.xml").write_text(robot.replace(old, new))
    scene = (models_dir() / "moonraker" / "scene.xml").read_text().replace("moonraker.xml", "robot.xml")
    (tmp_path / "scene.xml").write_text(scene)
    return _rover_file(tmp_path, "edited", 'kind = "measured"\nsource = "t"\n[values]\nwheel_set = "pfm2"\n'
                                           'mjcf = "scene.xml"\n')


@pytest.mark.parametrize("make, pattern", [
    (lambda p: _moonraker_set(p, "typo", [("wheel_fl", ""), ("wheel_xx", "")]),
     r"typo\.toml.*wheels\[2\]\.body 'wheel_xx' is not a body of the MJCF"),
    (lambda p: _mjcf_with(p, '<geom name="wheel_rl" class="collision" type="sphere" size="0.09"/>', ""),
     r"edited\.toml.*wheel 'wheel_rl' has no collision geom"),
    (lambda p: _mjcf_with(p, '<geom name="wheel_fr" class="collision" type="sphere" size="0.09"/>',
                          '<geom name="wheel_fr" class="collision" type="sphere" size="0.09" condim="3" friction="1"/>'),
     r"wheel 'wheel_fr': collision geom has condim 3 .*give it condim=\"1\""),
    (lambda p: _mjcf_with(p, '<velocity name="wheel_rr" class="wheel_servo" joint="wheel_rr"/>', ""),
     r"wheel 'wheel_rr': 0 actuators drive its hinge 'wheel_rr'"),
    (lambda p: _rover_file(p, "nomodel", 'kind = "measured"\nsource = "t"\n[values]\nwheel_set = "pfm2"\n'
                                         'mjcf = "nowhere/scene.xml"\n'), r"nomodel\.toml: mjcf = 'nowhere/scene\.xml' was not found"),
])
def test_bad_rover_sets_and_mjcfs_are_one_line_errors(tmp_path, capsys, make, pattern):
    rover = make(tmp_path)
    assert main(["run", "--rover", str(rover), "--duration", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(pattern, err[0]), err


def test_cli_runs_sojourner_and_says_rover_wheels_and_terrain(capsys):
    assert main(["run", "--rover", "sojourner", "--soil", "jsme2005-regolith", "--slope", "10", "--duration", "2",
                 "--quiet", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["rover"], d["wheels"], d["terrain"], d["status"]) == ("sojourner", 6, "plane", "ok")
    assert len(d["mean_slip_per_wheel"]) == 6 and len(d["energy_per_wheel_J"]) == 6
    assert load_rover("sojourner").values.mjcf == "sojourner/scene.xml"


def test_the_ground_of_a_scene_is_replaced_by_a_heightfield():
    sc = load_scene(0.0, rover="sojourner", ground=parse_ground("ramp:10"))
    m = sc.model
    assert m.nhfield == 1 and m.geom("terrain").condim[0] == 1 and "ground" not in [m.geom(i).name for i in range(m.ngeom)]


def test_the_template_rover_drives_as_it_is():
    """models/template (what docs/bring-your-rover.md starts from) compiles, is found by its rover
    set's path and drives."""
    s = simulate(RunConfig(rover=str(models_dir() / "template" / "rover.toml"), slope_deg=10, duration=3)).summary
    assert s["status"] == "ok" and s["wheels"] == 4 and s["displacement_x_m"] > 0.05


# main's results before rovers had MJCFs (7d205e6, this machine kind): side slip, mean slip, energy,
# final heading of 4 s runs, to the last bit
MOONRAKER_BEFORE = [
    (dict(slope_deg=20), (0.06296818737171272, 0.08309926018126408, 1.601175054567256, -0.3279843797791518)),
    (dict(slope_deg=10, input="torque"), (0.024332776157080675, 0.07839062464288757, 1.3073081143366294, -1.921037914091967)),
    (dict(slope_deg=15, direct=True), (0.04216152576879203, 0.08054577479588615, 1.575152421628607, -0.24079289162355685)),
    (dict(slope_deg=10, heading_deg=10, heading_hold=True),
     (0.0011529831167040548, 0.08881140237287094, 1.8442941431319673, 9.943990856964358)),
]


@pytest.mark.parametrize("kw, before", MOONRAKER_BEFORE)
def test_moonraker_on_the_plane_is_bit_identical_to_before_rovers_had_mjcfs(kw, before):
    """The N-wheel coupling, contact-sensor loads and horizon frame change nothing of Moonraker on the
    plane: velocity, torque and direct input and heading hold give the same summary, bit for bit."""
    s = simulate(RunConfig(duration=4, **kw)).summary
    assert (s["side_slip_m"], s["mean_slip"], s["energy_J"], s["final_heading_deg"]) == before
