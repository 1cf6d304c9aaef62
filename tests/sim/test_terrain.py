"""The coupling inside a user's own loop (``Terrain.apply`` between ``mj_step1`` and ``mj_step2``)
against the compiled loop: the same trajectory, bit for bit, on the plane and on a heightfield;
and what it refuses."""

import math

import mujoco
import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.parameters import load_wheel
from moonraker_mj.sim import RunConfig, Terrain, load_scene, parse_ground, simulate
from moonraker_mj.sim.run import open_loop_rate
from moonraker_mj.sim.scene import place_rover
from moonraker_mj.terramechanics import WheelSoilModel


def user_loop(cfg):
    """The run of ``cfg`` (open-loop rate, started at it) stepped from Python with a Terrain:
    the chassis position at every step, as the compiled loop records it (after mj_step1)."""
    sc = load_scene(math.radians(cfg.slope_deg), rover=cfg.rover, ground=parse_ground(cfg.terrain, cfg.terrain_size))
    m, d = sc.model, sc.data
    terrain = Terrain(m, rover=cfg.rover, soil=cfg.soil)
    r_e = WheelSoilModel(cfg.soil, load_wheel(sc.wheels[0].wheel_set)).slip_radius
    rate = open_loop_rate(cfg, r_e)
    place_rover(sc, 0.0, cfg.speed, rate)
    acts = [w.actuator for w in sc.wheels]
    out = np.zeros((int(round(cfg.duration / cfg.dt)), 3))
    for k in range(len(out)):
        d.ctrl[acts] = rate
        mujoco.mj_step1(m, d)
        out[k] = d.qpos[sc.root_qpos:sc.root_qpos + 3]
        terrain.apply(m, d)
        mujoco.mj_step2(m, d)
    return out, terrain


@pytest.mark.parametrize("kw", [
    dict(slope_deg=20.0),
    dict(slope_deg=0.0, rover="sojourner", soil="jsme2005-regolith", terrain="bump:0.03,0.3", terrain_size=(4.0, 3.0)),
])
def test_the_user_loop_gives_the_compiled_loops_trajectory_bit_for_bit(kw):
    cfg = RunConfig(**{"duration": 2.0, "record_hz": 1000.0, **kw})
    ref = simulate(cfg)
    mine, terrain = user_loop(cfg)
    path = np.column_stack([ref.column(c) for c in ("x_m", "y_m", "z_m")])
    assert ref.summary["status"] == "ok" and len(path) == len(mine)
    assert np.array_equal(path, mine)
    state = terrain.wheel_state()
    assert np.array_equal(state["slip"], np.array([ref.wheel("slip", i)[-1] for i in range(1, len(state["slip"]) + 1)]))
    assert terrain.steps == len(mine)


def test_a_model_without_soil_sensors_is_told_what_to_add():
    """A user's own model (here Moonraker's robot without its soil sensors) is refused with the line to add."""
    from moonraker_mj.sim.scene import models_dir

    xml = (models_dir() / "moonraker" / "scene.xml").read_text()
    robot = (models_dir() / "moonraker" / "moonraker.xml").read_text()
    robot = "\n".join(line for line in robot.splitlines() if "soil_wheel" not in line)
    spec = mujoco.MjSpec.from_string(xml.replace('<include file="moonraker.xml"/>', robot[robot.index("<compiler"):robot.rindex("</mujoco>")]))
    m = spec.compile()
    with pytest.raises(MoonrakerError, match=r"no contact sensor 'soil_wheel_fl' for wheel 'wheel_fl'; add <contact "
                                             r"name=\"soil_wheel_fl\" body1=\"wheel_fl\" data=\"found force pos\" "
                                             r"reduce=\"netforce\"/>"):
        Terrain(m)


def test_apply_refuses_another_model():
    a, b = load_scene(0.0), load_scene(0.0)
    terrain = Terrain(a.model)
    with pytest.raises(MoonrakerError, match="made for another MjModel"):
        terrain.apply(b.model, b.data)
