"""A rover's scene, compiled: its MJCF, the ground, the wheels found in it, gravity and time step.

The rover set names the MJCF scene (``models/<rover>/scene.xml``: the robot and a ground plane)
and its wheels (:mod:`moonraker_mj.sim.wheels`). On the plane, gravity is tilted about x by the
slope α, g = g0 (0, −sin α, −cos α), so the world frame is the thesis's horizon frame (x_h along
the traverse, y_h up-slope, z_h the terrain normal) and the slope changes per run without
recompiling (cosim-notes). A heightfield ground (:mod:`moonraker_mj.sim.ground`) replaces the
scene's plane; gravity stays tilted by ``slope`` (0 unless asked), and the horizon frame is the
ground's reference plane.

Each wheel gets a contact sensor ``soil_<wheel body>`` (``data="found force pos"``,
``reduce="netforce"``) if the MJCF has none: the net contact force of the wheel's contacts gives
its load W (the magnitude) and the ground's normal n under it (the direction), one step old, on
any ground; its centroid the contact point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from ..errors import MoonrakerError
from ..parameters import load_rover
from .ground import Ground, add_to_spec
from .wheels import Wheel, convention_wheels, find_wheels, root_of

SENSOR_DATA = 1 | 2 | 16   # contact sensor fields: found, force, pos (mjtConDataField bits)
SENSOR_NETFORCE = 3        # reduce="netforce"
SENSOR_DIM = 7             # found (1), force (3), pos (3)
HOME_KEY = "home"


def models_dir() -> Path:
    """The ``models/`` folder: inside an installed wheel, or the source checkout's."""
    here = Path(__file__).resolve().parents[1]
    for cand in (here / "_models", here.parent / "models"):
        if (cand / "moonraker" / "scene.xml").is_file():
            return cand
    raise MoonrakerError(f"the rover models were not found (looked in {here / '_models'} and {here.parent / 'models'})")


def rover_mjcf(rover) -> Path:
    """The MJCF scene a rover set names: relative to the set's file, else to ``models/``."""
    rel = rover.values.mjcf or "moonraker/scene.xml"
    p = Path(rel).expanduser()
    if p.is_absolute():
        cands = [p]
    else:
        cands = ([Path(rover.meta.path).parent / p] if rover.meta.path and rover.meta.path != "<memory>" else []) \
            + [models_dir() / p]
    for c in cands:
        if c.is_file():
            return c
    raise MoonrakerError(f"{rover.meta.path}: mjcf = {rel!r} was not found (looked at {', '.join(map(str, cands))})")


def rover_wheel_count(rover) -> int:
    """How many wheels a rover set has: its ``[[wheels]]``, else those its MJCF has by convention."""
    rover = load_rover(rover) if isinstance(rover, (str, Path)) else rover
    if rover.values.wheels:
        return len(rover.values.wheels)
    mjcf = rover_mjcf(rover)
    m, _ = compile_spec(scene_spec(mjcf, Ground()), mjcf)
    return len(convention_wheels(m, f"rover set {rover.meta.path} (MJCF {mjcf})"))


def sensor_name(wheel_body: str) -> str:
    return f"soil_{wheel_body}"


@dataclass
class Scene:
    """A compiled model and data with the indices the coupling needs."""

    model: mujoco.MjModel
    data: mujoco.MjData
    slope_rad: float
    gravity: float
    ground: Ground
    rover_label: str          # "Moonraker": how messages name the model
    mjcf: Path
    root_body: int
    root_joint: int
    root_qpos: int
    root_dof: int
    wheels: list[Wheel]
    sensor_adr: np.ndarray    # (N,) sensordata address of each wheel's contact sensor
    links: tuple = field(default=())        # bodies of the rover other than the root and the wheels
    link_joints: tuple = field(default=())  # their hinge and slide joints

    @property
    def n_wheels(self) -> int:
        return len(self.wheels)

    @property
    def wheel_names(self) -> list[str]:
        return [w.name for w in self.wheels]


def load_scene(slope_rad: float = 0.0, *, gravity: float = 9.80665, timestep: float = 1e-3, rover="moonraker",
               ground: Ground | None = None, wheel=None, path: str | Path | None = None) -> Scene:
    """Compile the rover's scene (a rover set or its name; ``path`` another MJCF) on ``ground`` (the
    plane by default), with gravity for the slope α [rad]; ``wheel`` a wheel set for every wheel."""
    rover = load_rover(rover) if isinstance(rover, (str, Path)) else rover
    ground = ground or Ground()
    mjcf = Path(path) if path else rover_mjcf(rover)
    where = f"rover set {rover.meta.path} (MJCF {mjcf})"
    spec = scene_spec(mjcf, ground)
    m, d = compile_spec(spec, mjcf)
    home_pose(m, d)
    wheels = find_wheels(m, d, rover, where, wheel)
    if add_soil_sensors(spec, [w.name for w in wheels]):
        m, d = compile_spec(spec, mjcf)
        home_pose(m, d)
        wheels = find_wheels(m, d, rover, where, wheel)
    root, jroot = root_of(m, wheels, where)
    m.opt.timestep = timestep
    m.opt.gravity[:] = gravity * np.array([0.0, -math.sin(slope_rad), -math.cos(slope_rad)])
    wheel_bodies = {w.body for w in wheels}
    links = tuple(b for b in range(m.nbody) if m.body_rootid[b] == root and b != root and b not in wheel_bodies)
    link_joints = tuple(j for b in links for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]))
    return Scene(model=m, data=mujoco.MjData(m), slope_rad=slope_rad, gravity=gravity, ground=ground,
                 rover_label=rover.name[:1].upper() + rover.name[1:], mjcf=mjcf, root_body=root, root_joint=jroot,
                 root_qpos=int(m.jnt_qposadr[jroot]), root_dof=int(m.jnt_dofadr[jroot]), wheels=wheels,
                 sensor_adr=soil_sensor_addresses(m, wheels, where), links=links, link_joints=link_joints)


def scene_spec(mjcf: Path, ground: Ground) -> "mujoco.MjSpec":
    try:
        spec = mujoco.MjSpec.from_file(str(mjcf))
    except ValueError as e:
        raise MoonrakerError(f"cannot read {mjcf}: {e}") from None
    add_to_spec(ground, spec)
    return spec


def compile_spec(spec, mjcf) -> tuple:
    try:
        m = spec.compile()
    except ValueError as e:
        raise MoonrakerError(f"cannot compile {mjcf}: {e}") from None
    return m, mujoco.MjData(m)


def home_pose(m, d) -> None:
    """``d`` at the model's ``home`` keyframe (its initial pose without one), positions computed."""
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    if k >= 0:
        mujoco.mj_resetDataKeyframe(m, d, k)
    else:
        mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)


def add_soil_sensors(spec, wheel_bodies) -> bool:
    """Add the contact sensor ``soil_<wheel>`` to each wheel that has none; True if any was added."""
    have = {s.name for s in spec.sensors}
    added = False
    for b in wheel_bodies:
        if sensor_name(b) not in have:
            spec.add_sensor(name=sensor_name(b), type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                            objname=b, intprm=[SENSOR_DATA, SENSOR_NETFORCE, 1])
            added = True
    return added


def soil_sensor_addresses(m, wheels, where) -> np.ndarray:
    """sensordata addresses of the wheels' ``soil_<wheel>`` contact sensors, their form checked."""
    adr = []
    for w in wheels:
        s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, sensor_name(w.name))
        line = (f'<contact name="{sensor_name(w.name)}" body1="{w.name}" data="found force pos" reduce="netforce"/>')
        if s < 0:
            raise MoonrakerError(f"{where}: no contact sensor {sensor_name(w.name)!r} for wheel {w.name!r}; add {line}")
        ok = (int(m.sensor_type[s]) == int(mujoco.mjtSensor.mjSENS_CONTACT) and m.sensor_dim[s] == SENSOR_DIM
              and list(m.sensor_intprm[s, :3]) == [SENSOR_DATA, SENSOR_NETFORCE, 1]
              and int(m.sensor_objtype[s]) == int(mujoco.mjtObj.mjOBJ_BODY) and m.sensor_objid[s] == w.body)
        if not ok:
            raise MoonrakerError(f"{where}: sensor {sensor_name(w.name)!r} is not the wheel's soil contact sensor; "
                                 f"make it {line}")
        adr.append(int(m.sensor_adr[s]))
    return np.array(adr, dtype=np.int64)


def place_rover(scene: Scene, heading_rad: float, speed: float, wheel_rate) -> None:
    """Home pose at the origin, yawed by γ, moving at ``speed`` along its heading; on a grid, the
    home pose is set into the horizon frame on the ground at the origin."""
    m, d = scene.model, scene.data
    home_pose(m, d)
    q, v = scene.root_qpos, scene.root_dof
    if scene.ground.is_plane:
        d.qpos[q + 3:q + 7] = [math.cos(heading_rad / 2), 0.0, 0.0, math.sin(heading_rad / 2)]
        d.qvel[v:v + 3] = [speed * math.cos(heading_rad), speed * math.sin(heading_rad), 0.0]
    else:
        R = scene.ground.horizon().T  # columns x_h, y_h, z_h
        yaw = np.array([math.cos(heading_rad / 2), 0.0, 0.0, math.sin(heading_rad / 2)])
        qh = np.zeros(4)
        mujoco.mju_mat2Quat(qh, np.ascontiguousarray(R).ravel())
        qr = np.zeros(4)
        mujoco.mju_mulQuat(qr, qh, yaw)
        mujoco.mju_mulQuat(qh, qr, np.array(d.qpos[q + 3:q + 7]))
        d.qpos[q:q + 3] = R @ d.qpos[q:q + 3] + np.array([0.0, 0.0, float(scene.ground.height_at(0.0, 0.0))])
        d.qpos[q + 3:q + 7] = qh
        d.qvel[v:v + 3] = R @ np.array([speed * math.cos(heading_rad), speed * math.sin(heading_rad), 0.0])
    d.qvel[[w.dof for w in scene.wheels]] = wheel_rate
    if any(w.chain for w in scene.wheels):
        # the first step's loads come from this mj_forward: with the servos at ctrl 0 a wheel
        # turning at its rate gets −kv ω of torque, which a suspension presses into the ground
        # (thousands of N on Sojourner's front wheels), so a rover with one starts commanded.
        # A rigid rover (Moonraker) keeps its placement as before (its runs stay as they were;
        # the first load differs at the 1e-6 level at most: docs/limitations.md)
        rates = np.broadcast_to(np.asarray(wheel_rate, float), (scene.n_wheels,))
        for w, rate in zip(scene.wheels, rates):
            if w.actuator >= 0:
                d.ctrl[w.actuator] = rate
    mujoco.mj_forward(m, d)


DRAWN = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
         int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
         int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid"}


def visual_primitives(scene) -> dict:
    """What a recording draws of the rover: per body (``chassis`` for the root, the links and the
    wheels by name) its visual geoms (no contype or conaffinity; all geoms of a body without any)
    as primitives: type, MuJoCo size, position and quaternion (wxyz) in the body frame, colour.
    Meshes and other shapes are left out."""
    m = scene.model
    bodies = {"chassis": scene.root_body, **{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}": b
                                             for b in scene.links}, **{w.name: w.body for w in scene.wheels}}
    out = {}
    for name, b in bodies.items():
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and int(m.geom_type[g]) in DRAWN]
        visual = [g for g in geoms if not (m.geom_contype[g] or m.geom_conaffinity[g])] or geoms
        out[name] = [{"type": DRAWN[int(m.geom_type[g])], "size": m.geom_size[g].tolist(), "pos": m.geom_pos[g].tolist(),
                      "quat": m.geom_quat[g].tolist(), "rgba": m.geom_rgba[g].tolist()} for g in visual]
    return out
