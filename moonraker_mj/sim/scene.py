"""The MJCF scene: load it, set slope, gravity and time step per run, find elements by name.

Slope handling: the ground is the plane z = 0 and gravity is tilted about x by the slope
angle α, g = g0 (0, −sin α, −cos α). The world frame is then the thesis's horizon frame
(x_h along the traverse, y_h up-slope, z_h along the terrain normal), and the slope can
change per run (or per simulation in a batch) without recompiling (cosim-notes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..errors import MoonrakerError

WHEEL_NAMES = ("wheel_fl", "wheel_rl", "wheel_rr", "wheel_fr")  # thesis numbering 1..4
LEFT = np.array([True, True, False, False])


def models_dir() -> Path:
    """The ``models/`` folder: inside an installed wheel, or the source checkout's."""
    here = Path(__file__).resolve().parents[1]
    for cand in (here / "_models", here.parent / "models"):
        if (cand / "moonraker" / "scene.xml").is_file():
            return cand
    raise MoonrakerError(f"the Moonraker MJCF model was not found (looked in {here / '_models'} and "
                         f"{here.parent / 'models'})")


@dataclass
class Scene:
    """A compiled model and data with the indices the coupling needs."""

    model: mujoco.MjModel
    data: mujoco.MjData
    slope_rad: float
    gravity: float
    root_body: int
    root_qpos: int
    root_dof: int
    wheel_body: np.ndarray   # (4,) body ids, thesis order
    wheel_joint: np.ndarray  # (4,) hinge joint ids
    wheel_dof: np.ndarray    # (4,) dof addresses
    wheel_qpos: np.ndarray   # (4,) qpos addresses
    wheel_act: np.ndarray    # (4,) actuator ids
    load_adr: np.ndarray     # (4,) sensordata addresses of the touch (normal load) sensors
    wheel_radius: float
    belly_geom: int


def load_scene(slope_rad: float = 0.0, *, gravity: float = 9.80665, timestep: float = 1e-3,
               path: str | Path | None = None) -> Scene:
    """Compile ``models/moonraker/scene.xml`` and set gravity for the slope α [rad]."""
    path = Path(path) if path else models_dir() / "moonraker" / "scene.xml"
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as e:
        raise MoonrakerError(f"cannot compile {path}: {e}") from None
    m.opt.timestep = timestep
    m.opt.gravity[:] = gravity * np.array([0.0, -math.sin(slope_rad), -math.cos(slope_rad)])
    d = mujoco.MjData(m)
    root = m.body("chassis").id
    jroot = m.joint("root").id
    wb = np.array([m.body(n).id for n in WHEEL_NAMES], dtype=np.int64)
    wj = np.array([m.joint(n).id for n in WHEEL_NAMES], dtype=np.int64)
    la = np.array([m.sensor_adr[m.sensor(f"load_{n[6:]}").id] for n in WHEEL_NAMES], dtype=np.int64)
    geom = m.geom(WHEEL_NAMES[0])
    return Scene(
        model=m, data=d, slope_rad=slope_rad, gravity=gravity,
        root_body=root, root_qpos=int(m.jnt_qposadr[jroot]), root_dof=int(m.jnt_dofadr[jroot]),
        wheel_body=wb, wheel_joint=wj,
        wheel_dof=np.array(m.jnt_dofadr[wj], dtype=np.int64), wheel_qpos=np.array(m.jnt_qposadr[wj], dtype=np.int64),
        wheel_act=np.array([m.actuator(n).id for n in WHEEL_NAMES], dtype=np.int64), load_adr=la,
        wheel_radius=float(geom.size[0]), belly_geom=m.geom("belly").id,
    )


def place_rover(scene: Scene, heading_rad: float, speed: float, wheel_rate: float | np.ndarray) -> None:
    """Home pose at the origin, yawed by γ, moving at ``speed`` along its heading."""
    m, d = scene.model, scene.data
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    q = scene.root_qpos
    d.qpos[q + 3:q + 7] = [math.cos(heading_rad / 2), 0.0, 0.0, math.sin(heading_rad / 2)]
    v = scene.root_dof
    d.qvel[v:v + 3] = [speed * math.cos(heading_rad), speed * math.sin(heading_rad), 0.0]
    d.qvel[scene.wheel_dof] = wheel_rate
    mujoco.mj_forward(m, d)
