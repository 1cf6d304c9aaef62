"""What a run is made of, put together from its configuration: the rover's scene on its ground,
the soils (a soil map), one wheel–soil model and force table per (soil, wheel set), and the
arrays the compiled coupling takes (:mod:`moonraker_mj.sim.coupling`, ``loop``).

Models are numbered m = soil · (number of wheel sets) + wheel set; ``model_of[soil, set]`` gives
m. The tables of a run share one grid shape, so they stack into one array per axis.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import MoonrakerError
from ..forcetable import get_table
from ..forcetable.grid import wheel_load_range
from ..parameters import load_rover, load_wheel
from ..terramechanics import WheelSoilModel
from . import coupling as CP
from .ground import parse_ground
from .scene import Scene, home_pose, load_scene
from .soilmap import SoilMap, load_soil_map, uniform_soil
from .wheels import check_wheel_sets


@dataclass
class Assembly:
    """A run's rover, scene, soils, models and tables (``tables`` None in direct mode)."""

    rover: object
    scene: Scene
    soil_map: SoilMap
    wheel_sets: list          # the wheel sets' names, in model order
    models: list              # WheelSoilModel per model m
    tables: list | None

    def model_of(self) -> np.ndarray:
        n = len(self.wheel_sets)
        return np.arange(len(self.soil_map.soils) * n, dtype=np.int64).reshape(-1, n)

    def wheel_set_index(self) -> np.ndarray:
        return np.array([self.wheel_sets.index(w.wheel_set) for w in self.scene.wheels], dtype=np.int64)

    @property
    def model(self) -> WheelSoilModel:
        """The model of the first wheel on the default soil (what a one-model run has)."""
        return self.models[self.model_of()[self.soil_map.default, self.wheel_set_index()[0]]]


def scaled_rover(rover, scale: float):
    """The rover set with every mass and inertia multiplied by ``scale`` (RunConfig.mass_scale)."""
    if scale == 1.0 or not rover.values.has_masses:
        return rover
    v = rover.values
    values = dataclasses.replace(v, body_mass=v.body_mass * scale, wheel_mass=v.wheel_mass * scale,
                                 body_inertia=tuple(x * scale for x in v.body_inertia) if v.body_inertia else None,
                                 wheel_inertia=tuple(x * scale for x in v.wheel_inertia) if v.wheel_inertia else None)
    return dataclasses.replace(rover, values=values)


def assemble(cfg, *, progress=True, table=None, scene=None, save_tables=True) -> Assembly:
    """Everything a run of ``cfg`` needs (``table``: a force table, or one per model, to use;
    ``scene``: a user's compiled model, :class:`moonraker_mj.sim.Terrain`'s, instead of the rover's;
    ``save_tables``: whether tables built for it go to the cache)."""
    asm = assemble_models(cfg, scene)
    rover, scene, soil_map, sets, models = asm.rover, asm.scene, asm.soil_map, asm.wheel_sets, asm.models
    if cfg.direct:
        tables = None  # the direct mode evaluates the models; a table given for the batch is not used
    elif table is not None:
        tables = list(table) if isinstance(table, (list, tuple)) else [table] * len(models)
        if len(tables) != len(models):
            raise MoonrakerError(f"{len(tables)} force tables given for {len(models)} models (soils × wheel sets)")
    else:
        tables = [get_table(**req, progress=progress, save=save_tables)[0] for req in table_requests(cfg, asm)]
    return Assembly(rover, scene, soil_map, sets, models, tables)


def assemble_models(cfg, scene=None) -> Assembly:
    """The rover, scene, soils and models of a run of ``cfg``, without tables (:func:`assemble`'s
    first half: what decides which tables a run needs)."""
    rover = load_rover(cfg.rover)
    if scene is None:
        scene = load_scene(math.radians(cfg.slope_deg + cfg.slope_offset_deg), gravity=cfg.gravity, timestep=cfg.dt,
                           rover=rover, ground=parse_ground(cfg.terrain, cfg.terrain_size), wheel=cfg.wheel)
    check_wheel_positions(rover, scene)
    sets = sorted({w.wheel_set for w in scene.wheels}, key=[w.wheel_set for w in scene.wheels].index)
    wheel_sets = {n: load_wheel(n) for n in sets}
    check_wheel_sets(scene.model, scene.wheels, wheel_sets, scene.rover_label)
    soil_map = load_soil_map(cfg.soil_map, cfg.soil) if cfg.soil_map else uniform_soil(cfg.soil)
    models = [WheelSoilModel(s, wheel_sets[w], cfg.model, gravity=cfg.gravity)
              for s in soil_map.soils for w in sets]
    if len({len(mo.params.gl_x) for mo in models}) > 1:
        raise MoonrakerError("the soils of the soil map are made for different quadrature nodes (model option "
                             "nodes); give --model nodes=N so that they share one")
    return Assembly(rover, scene, soil_map, sets, models, None)


def table_requests(cfg, asm: Assembly) -> list[dict]:
    """The :func:`moonraker_mj.forcetable.get_table` arguments of each model's table, in model
    order: over the loads its wheels meet, of a rover set of Moonraker's geometry as ever (from the
    set), else from the scene (:func:`wheel_loads`)."""
    reqs = []
    for model, wheel_set in zip(asm.models, asm.wheel_sets * len(asm.soil_map.soils)):
        # the table's load axis covers the rover as simulated (mass_scale included)
        over = ({"rover": scaled_rover(asm.rover, cfg.mass_scale)} if moonraker_geometry(asm.rover, asm.scene)
                else {"loads": wheel_loads(asm.scene, wheel_set, cfg)})
        reqs.append({"soil": model.soil, "wheel": model.wheel, "options": model.options, **over,
                     "directory": cfg.table_dir, "gravity": cfg.gravity})
    return reqs


def moonraker_geometry(rover, scene) -> bool:
    """A set with Moonraker's layout: masses, four wheel positions, wheels on the main body."""
    v = rover.values
    return v.has_masses and v.wheel_positions is not None and scene.n_wheels == 4 and not scene.links


def wheel_loads(scene, wheel_set, cfg) -> tuple:
    """(W_nominal, W_max) [N] of the wheels of ``wheel_set`` from the scene at its home pose: the
    plane-fit load transfer of :func:`moonraker_mj.forcetable.grid.wheel_load_range`."""
    m, d = scene.model, scene.data
    home_pose(m, d)
    mujoco.mj_comPos(m, d)
    R = d.xmat[scene.root_body].reshape(3, 3)
    o = d.xpos[scene.root_body]
    pos = np.array([R.T @ (d.xpos[w.body] - o) for w in scene.wheels])
    com = R.T @ (d.subtree_com[scene.root_body] - o)
    radii = np.array([w.radius for w in scene.wheels])
    h_cg = float(com[2] - np.mean(pos[:, 2] - radii))
    mass = float(m.body_subtreemass[scene.root_body]) * cfg.mass_scale
    nominal, w_max = wheel_load_range(mass, pos, h_cg, cfg.gravity)
    mine = [i for i, w in enumerate(scene.wheels) if w.wheel_set == wheel_set]
    return nominal, float(w_max[mine].max())


def check_wheel_positions(rover, scene) -> None:
    """A set that gives wheel positions drives an MJCF with its wheels there (to 1 mm): a rover set
    may change masses and inertias but not the geometry."""
    v = rover.values
    if v.wheel_positions is None:
        return
    m = scene.model
    if len(v.wheel_positions) != scene.n_wheels:
        raise MoonrakerError(f"rover {rover.name!r}: its wheel_positions list {len(v.wheel_positions)} wheels but "
                             f"the MJCF ({scene.mjcf}) has {scene.n_wheels}")
    mine = np.array([m.body_pos[w.body] for w in scene.wheels])
    dev = float(np.max(np.abs(np.asarray(v.wheel_positions, float) - mine)))
    if dev > 1e-3:
        raise MoonrakerError(f"rover {rover.name!r}: its wheel positions differ from the {scene.rover_label} model's by "
                             f"up to {dev * 1e3:.1f} mm ({scene.mjcf}); a rover set may change masses and inertias but "
                             "not the geometry (give the rover an MJCF of its own: docs/bring-your-rover.md)")


def apply_rover_masses(scene, rover, scale=1.0) -> bool:
    """Masses and principal inertias of the rover set (times ``scale``) on the MJCF's bodies, or the
    MJCF's own times ``scale``; True if anything changed (mj_setConst is then needed)."""
    m = scene.model
    v = rover.values
    before = (m.body_mass.copy(), m.body_inertia.copy())
    wheel_bodies = [w.body for w in scene.wheels]
    if v.body_mass is not None:
        m.body_mass[scene.root_body] = v.body_mass * scale
    if v.body_inertia is not None:
        m.body_inertia[scene.root_body] = np.asarray(v.body_inertia, float) * scale
    for b in wheel_bodies:
        if v.wheel_mass is not None:
            m.body_mass[b] = v.wheel_mass * scale
        if v.wheel_inertia is not None:
            m.body_inertia[b] = np.asarray(v.wheel_inertia, float) * scale
    if scale != 1.0:
        given = {scene.root_body} if v.body_mass is not None else set()
        given |= set(wheel_bodies) if v.wheel_mass is not None else set()
        rest = [b for b in range(1, m.nbody) if m.body_rootid[b] == scene.root_body and b not in given]
        m.body_mass[rest] *= scale
        m.body_inertia[rest] *= scale
    return not (np.array_equal(before[0], m.body_mass) and np.array_equal(before[1], m.body_inertia))


def rover_mass(rover, scene, scale) -> float:
    """The simulated rover's mass [kg]: the set's main body and wheels (as the set gives them, for
    Moonraker's layout), else the MJCF's rover tree as simulated."""
    v = rover.values
    if v.has_masses and not scene.links:
        return (v.body_mass + scene.n_wheels * v.wheel_mass) * scale
    return float(scene.model.body_subtreemass[scene.root_body])


def model_arrays(models) -> tuple:
    """(PF, GLX, GLW): the models' kernel parameters as rows (:func:`coupling.pack_params`)."""
    return (np.stack([CP.pack_params(mo.params) for mo in models]), np.stack([mo.params.gl_x for mo in models]),
            np.stack([mo.params.gl_w for mo in models]))


def table_arrays(tables, n_models) -> tuple:
    """(s, β, W axes, values, odd mask) of the models' tables, stacked; placeholders in direct mode."""
    if tables is None:
        z = np.zeros((n_models, 2))
        return z, z, z, np.zeros((n_models, 2, 2, 2, 6)), np.zeros(6, dtype=np.bool_)
    arrays = [t.arrays for t in tables]
    shapes = {a[3].shape for a in arrays}
    if len(shapes) > 1:
        raise MoonrakerError(f"the force tables of this run have different grids ({', '.join(map(str, shapes))}); "
                             "they must share one shape")
    return (np.stack([a[0] for a in arrays]), np.stack([a[1] for a in arrays]), np.stack([a[2] for a in arrays]),
            np.stack([a[3] for a in arrays]), arrays[0][4])


def wheel_arrays(asm: Assembly, cfg, omega0: np.ndarray) -> tuple:
    """(wi, wf, ws, chain): the wheels' indices, constants, initial state and passive chains."""
    sc = asm.scene
    m = sc.model
    n = sc.n_wheels
    wi = np.zeros((n, CP.N_WI), dtype=np.int64)
    wf = np.zeros((n, CP.N_WF))
    ws = np.zeros((n, CP.N_WS))
    depth = max([len(w.chain) for w in sc.wheels] + [1])
    chain = np.full((n, depth), -1, dtype=np.int64)
    sets = asm.wheel_set_index()
    for i, w in enumerate(sc.wheels):
        wi[i] = (w.body, w.joint, w.dof, w.qpos, sc.sensor_adr[i], w.actuator, int(w.left), sets[i])
        re = asm.models[sets[i]].slip_radius
        wf[i] = (m.actuator_gainprm[w.actuator, 0] if w.actuator >= 0 else 0.0, omega0[i], 0.9 * w.radius, re)
        ws[i, CP.WS_NZ] = 1.0  # until the first contact: the ground normal is +z
        ws[i, CP.WS_SOIL] = asm.soil_map.default
        chain[i, :len(w.chain)] = w.chain
    return wi, wf, ws, chain


def damping_arrays(scene, cfg) -> tuple:
    """(coupled dofs, wheel-dof flags, the model's own damping, base damping): the dofs the implicit
    slip damping acts on (root, passive chains, wheels) and what their damping returns to."""
    m = scene.model
    root = list(range(scene.root_dof, scene.root_dof + 6))
    chain = sorted({int(m.jnt_dofadr[j]) for w in scene.wheels for j in w.chain})
    wheels = [w.dof for w in scene.wheels]
    cdofs = np.array(root + chain + wheels, dtype=np.int64)
    is_wheel = np.zeros(m.nv, dtype=np.bool_)
    is_wheel[wheels] = True
    own = m.dof_damping.copy()
    base = own.copy()
    if cfg.input == "torque":
        base[wheels] += cfg.wheel_damping
    return cdofs, is_wheel, own, base


def link_arrays(scene) -> tuple:
    """(link bodies, qpos addresses of their joints) for the record."""
    m = scene.model
    return (np.array(scene.links, dtype=np.int64),
            np.array([m.jnt_qposadr[j] for j in scene.link_joints], dtype=np.int64))
