"""The soil under a rover in your own loop: :class:`Terrain`, a coupling a controller, a learning
environment or any Python loop calls each step.

    import mujoco
    from moonraker_mj.sim import Terrain, load_scene

    scene = load_scene(rover="sojourner")                      # or your own compiled model
    m, d = scene.model, scene.data
    terrain = Terrain(m, rover="sojourner", soil="jsme2005-regolith")
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(5000):
        d.ctrl[:] = 2.0                                         # your controller: wheel rates [rad/s]
        mujoco.mj_step1(m, d)
        terrain.apply(m, d)                                     # soil wrenches at the current state
        mujoco.mj_step2(m, d)

``apply`` writes the wheels' soil wrenches into ``data.xfrc_applied`` and, for the linearly
implicit slip damping the compiled loop uses (docs/cosim.md), the damping of the rover's dofs
into ``model.dof_damping`` with its explicit cancellation into ``data.qfrc_applied`` (those dofs'
entries are the coupling's; drive the wheels through actuators). Called between ``mj_step1``
and ``mj_step2`` it uses the current state; it is the compiled loop's own step function, so the
trajectory is the compiled loop's (bit-identical under the same commands:
``tests/sim/test_terrain.py``). Its cost per step: docs/performance.md.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ..errors import MoonrakerError
from ..parameters import load_rover
from ..terramechanics.kinematics import V_EPS
from . import coupling as CP
from .assembly import assemble, wheel_arrays
from .ground import Ground
from .loop import loop_work
from .run import RunConfig, compiled_arrays, implicit_every
from .scene import Scene, home_pose, soil_sensor_addresses
from .wheels import find_wheels, root_of


class Terrain:
    """The soil (or a soil map) under the wheels of ``model``'s rover (a rover set: its ``[[wheels]]``
    or the ``wheel*`` convention), with the model's own ground geometry."""

    def __init__(self, model, rover="moonraker", soil="toyoura", *, soil_map=None, options=None, direct=False,
                 wheel=None, gravity=None, implicit_slip=1.0, v_eps=V_EPS, table_dir=None, progress=False):
        self.model = model
        self.rover = load_rover(rover) if isinstance(rover, (str, Path)) else rover
        # the soil's weight density and the tables' loads take |g| (default: the model's, to 10 digits,
        # so that a tilted g of 9.80665 m/s² finds the tables the compiled loop uses)
        gravity = float(f"{np.linalg.norm(model.opt.gravity):.10g}") if gravity is None else float(gravity)
        self.config = RunConfig(rover=self.rover.meta.path or self.rover.name, soil=soil, soil_map=soil_map,
                                model=options, direct=direct, wheel=wheel, gravity=gravity, table_dir=table_dir,
                                implicit_slip=implicit_slip, v_eps=v_eps, dt=float(model.opt.timestep),
                                record_hz=1.0 / float(model.opt.timestep), duration=1.0)
        self.config.validate()
        self.scene = user_scene(model, self.rover, wheel)
        asm = assemble(self.config, progress=progress, scene=self.scene)
        self.wheel_names = self.scene.wheel_names
        self.soils = asm.soil_map.names()
        self._wi, self._wf, self._ws, self._chain = wheel_arrays(asm, self.config, np.zeros(self.scene.n_wheels))
        before, after = compiled_arrays(asm, self.config, self.scene)  # the compiled loop's (the links aside)
        self._fixed = (self._wi, self._wf, self._ws, self._chain, *before[:4],
                       CP.MODE_DIRECT if direct else CP.MODE_TABLE, *after, float(v_eps), float(implicit_slip),
                       implicit_every(self.config))
        work, _cmd, _tau, dmp, cb = loop_work(self.scene.n_wheels, self._chain.shape[1], model.nv)
        self._scratch = (dmp, cb, work)
        self._data = None
        self._args = None
        self.steps = 0
        self.table_ids = None if asm.tables is None else [t.table_id for t in asm.tables]

    def apply(self, model, data) -> None:
        """The soil wrenches of every wheel at ``data``'s current state (after ``mj_step1``)."""
        if model is not self.model:
            raise MoonrakerError("Terrain.apply: this Terrain was made for another MjModel; make one per model")
        if data is not self._data:
            self._bind(data)
        if not CP.couple(self.steps, *self._args):
            raise MoonrakerError("Terrain.apply: a soil wrench is not finite (a bad table, or the state blew up)")
        self.steps += 1

    def step(self, model, data, nstep: int = 1) -> None:
        """``nstep`` steps of ``mj_step1``, :meth:`apply`, ``mj_step2`` (the actuators as they are)."""
        for _ in range(nstep):
            mujoco.mj_step1(model, data)
            self.apply(model, data)
            mujoco.mj_step2(model, data)

    def reset(self) -> None:
        """Forget the wheels' state (warm-start sinkage, soil, step count), as for a new episode."""
        self._ws[:] = 0.0
        self._ws[:, CP.WS_NZ] = 1.0
        self.steps = 0

    def wheel_state(self) -> dict:
        """The last step's slip, slip angle [rad], load [N], sinkage [m] and soil of each wheel."""
        ws = self._ws
        return {"wheel": list(self.wheel_names), "slip": ws[:, CP.WS_S].copy(), "slip_angle_rad": ws[:, CP.WS_B].copy(),
                "load_N": ws[:, CP.WS_W].copy(), "sinkage_m": ws[:, CP.WS_H].copy(),
                "soil": [self.soils[int(c)] for c in ws[:, CP.WS_SOIL]]}

    def _bind(self, data) -> None:
        """The views of ``data`` the compiled step reads and writes, taken once per MjData."""
        m, d = self.model, data
        wi, wf, ws, chain, cdofs, is_wheel, own, base, mode, *rest = self._fixed
        dmp, cb, work = self._scratch
        self._args = (d.xpos, d.xquat, d.xmat, d.xaxis, d.xanchor, d.cvel, d.subtree_com, d.sensordata, d.qvel,
                      d.xfrc_applied, d.qfrc_applied, m.dof_damping, m.jnt_type, m.jnt_dofadr, self.scene.root_body,
                      self.scene.root_dof, wi, wf, ws, chain, cdofs, is_wheel, own, base, mode, *rest, dmp, cb, work)
        self._data = data


def user_scene(model, rover, wheel=None) -> Scene:
    """A :class:`Scene` of a user's compiled ``model``: its wheels (checked), root and soil sensors."""
    where = f"rover set {rover.meta.path or rover.name} (the given MjModel)"
    d = mujoco.MjData(model)
    home_pose(model, d)
    wheels = find_wheels(model, d, rover, where, wheel)
    root, jroot = root_of(model, wheels, where)
    g = float(np.linalg.norm(model.opt.gravity))
    return Scene(model=model, data=d, slope_rad=0.0, gravity=g, ground=Ground(),
                 rover_label=rover.name[:1].upper() + rover.name[1:], mjcf=Path("<MjModel>"), root_body=root,
                 root_joint=jroot, root_qpos=int(model.jnt_qposadr[jroot]), root_dof=int(model.jnt_dofadr[jroot]),
                 wheels=wheels, sensor_adr=soil_sensor_addresses(model, wheels, where))
