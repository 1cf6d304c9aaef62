"""One traverse: configuration, simulation, trajectory and summary.

>>> from moonraker_mj.sim import RunConfig, simulate
>>> res = simulate(RunConfig(slope_deg=20, heading_deg=0, speed=0.03, duration=30))
>>> res.summary["status"], round(res.summary["side_slip_ratio"], 3)   # doctest: +SKIP

Frames: the horizon frame has x_h along the traverse, y_h up-slope, z_h the terrain normal; on
the plane it is the world frame, over a grid the ground's reference plane (sim/ground.py). Yaw γ
is measured from x_h toward y_h. Side slip is the down-slope displacement (positive down-slope),
the drift angle the angle of the travel direction below x_h, and the thesis's error metric is
side slip / travelled distance (sim/metrics.py).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .. import __version__
from .._progress import Progress
from ..errors import MoonrakerError, check_range
from ..parameters import BuiltinName, load_rover, load_wheel
from ..terramechanics.grousers import grouser_effective_radius
from ..terramechanics.kinematics import V_EPS
from ..units import MAX_SPEED, check_speed, check_wheel_rate, rate_beyond_cap
from . import coupling as CP
from . import loop as L
from .assembly import (apply_rover_masses, assemble, damping_arrays, link_arrays, model_arrays, rover_mass, table_arrays,
                       wheel_arrays)
from .calibration import CALIBRATION_RANGES, load_calibration, with_calibration  # noqa: F401 (also sim.run's, as before)
from .ground import USAGE as GROUND_USAGE
from .ground import parse_size
from .metrics import beyond_fitted_domain, summarize
from .scene import place_rover, rover_wheel_count, visual_primitives

MAX_DURATION_S = 7200.0  # the longest run a configuration may ask for [s]

INPUTS = ("velocity", "torque")
TURNS = {"none": L.TURN_NONE, "spot": L.TURN_SPOT, "skid": L.TURN_SKID}
WHEEL_RATE_LAWS = {
    "open_loop": "ω = v_des / (r_e (1 − s_ref) cos γ0), constant (spec §5.2 item 5)",
    "eq57": "thesis eq 57 as printed: ω_i = v_des / ((1 − (s_ref − s_i)) cos γ r_e), fed back",
    "feedback": "ω_i = v_des / (r_e (1 − s_i) cos γ), fed back (spec §5.2 item 5)",
    # all: |cos γ| floored at 0.5 (the compensation is meant for small γ); s_i filtered over 0.25 s
}
LAW_CODES = {"open_loop": L.LAW_OPEN_LOOP, "eq57": L.LAW_EQ57, "feedback": L.LAW_FEEDBACK}


@dataclass
class RunConfig:
    """Everything that defines a traverse (SI inside; the ``*_deg`` fields are degrees)."""

    slope_deg: float = 20.0            # slope α
    heading_deg: float = 0.0           # initial heading γ0 from x_h toward y_h (nose up-slope > 0)
    speed: float = 0.03                # desired speed v_des [m/s]
    duration: float = 60.0             # [s]
    input: str = "velocity"            # velocity | torque
    wheel_rate_law: str = "open_loop"  # velocity input: open_loop | eq57 | feedback
    slip_ref: float = 0.2              # reference slip s_ref of the wheel-rate law
    heading_hold: bool = False         # skid-steer heading hold (off: the thesis's open loop)
    heading_gain: float = 2.0          # heading hold Δω = K (γ_ref − γ) [rad/s per rad]
    initial_speed: float | None = None  # [m/s]; None: start at the desired speed
    soil: str = BuiltinName("toyoura")
    wheel: str | None = None           # None: the rover's wheel set
    rover: str = BuiltinName("moonraker")
    model: str | dict | None = None    # model preset/options (None: those the soil set was made for)
    direct: bool = False               # evaluate the wheel–soil model every step (no table)
    gravity: float = 9.80665           # [m/s²]
    dt: float = 1e-3                   # time step [s]
    record_hz: float = 100.0           # trajectory sampling [Hz]
    v_eps: float = V_EPS               # regularising speed [m/s]
    kp: float = 60.0                   # torque input, eq 56: [N·m per m/s]
    kd: float = 0.0                    # [N·m per m/s²]
    ki: float = 300.0                  # integral term (0 = eq 56 exactly) [N·m per m]
    wheel_damping: float = 15.0        # torque input: implicit hinge damping, cancelled [N·m·s]
    implicit_slip: float = 1.0         # factor on the linearly implicit slip damping (0: explicit)
    table_dir: str | None = None
    turn: str = "none"                 # manoeuvre before the traverse: none | spot | skid
    turn_to_deg: float = 0.0           # heading the turn ends at [deg]
    turn_rate: float = 0.3             # wheel rate during the turn [rad/s]
    skid_ratio: float = 0.5            # skid turn: left/right rates ω(1 ∓ k)
    hold_heading_deg: float | None = None  # heading-hold target (default: the initial heading)
    stop_distance: float = 0.0         # stop after this progress along x_h [m] (0: run the duration)
    wheel_acceleration: float = 2.0    # largest change of a wheel-rate command [rad/s²]
    wheel_rate: float | None = None    # open-loop wheel rate [rad/s] instead of the speed law
    wheel_rate_scale: float = 1.0      # factor on the open-loop wheel rate (a speed bias)
    wheel_rate_profile: tuple | None = None  # rows (t, ω1..ω4) [s, rad/s]: measured rates to replay
    mass_scale: float = 1.0            # factor on every mass and inertia of the rover
    slope_offset_deg: float = 0.0      # setup calibration: true slope = slope_deg + this [deg]
    heading_offset_deg: float = 0.0    # setup calibration: true initial heading = heading_deg + this [deg]
    terrain: str = "plane"             # plane | ramp:DEG | bump:H,W | crater:D,R | FILE.npy | FILE.png (sim/ground.py)
    terrain_size: tuple | None = None  # (X, Y[, Z]) [m] of a terrain file (or an analytic grid's extent)
    soil_map: str | None = None        # a soil map file (sim/soilmap.py); None: --soil everywhere

    def validate(self) -> "RunConfig":
        check_range("--slope", self.slope_deg, -90.0, 90.0, unit="deg", lo_open=True, hi_open=True)
        check_range("--heading", self.heading_deg, -180.0, 180.0, unit="deg")
        check_speed("--speed", self.speed)
        check_range("--duration", self.duration, 0.0, MAX_DURATION_S, unit="s", lo_open=True)
        check_range("--dt", self.dt, 1e-5, 5e-3, unit="s")
        check_range("--record-hz", self.record_hz, 1.0, 1.0 / self.dt, unit="Hz")
        if self.duration < 1.0 / self.record_hz:
            raise MoonrakerError(f"--duration = {self.duration:g} s is shorter than one sample "
                                 f"(1/record_hz = {1.0 / self.record_hz:g} s)")
        check_range("--slip-ref", self.slip_ref, 0.0, 0.9)
        check_range("heading_gain", self.heading_gain, 0.0, 100.0)
        check_range("--gravity", self.gravity, 0.1, 30.0, unit="m/s^2")
        check_range("v_eps", self.v_eps, 1e-5, 0.05, unit="m/s")
        if self.speed < 3.0 * self.v_eps and self.wheel_rate is None and self.wheel_rate_profile is None:
            raise MoonrakerError(f"--speed = {self.speed:g} m/s is inside the standstill band (below 3 v_eps = "
                                 f"{3.0 * self.v_eps:g} m/s), where the wheel forces are blended to rest: the "
                                 f"run would not be physical; use --speed >= {3.0 * self.v_eps:g} m/s")
        if self.initial_speed is not None:
            check_range("--initial-speed", self.initial_speed, 0.0, 1.0, unit="m/s")
        if self.input not in INPUTS:
            raise MoonrakerError(f"--input {self.input!r} is not valid; valid: {', '.join(INPUTS)}")
        if self.wheel_rate_law not in WHEEL_RATE_LAWS:
            raise MoonrakerError(f"--wheel-rate-law {self.wheel_rate_law!r} is not valid; valid: "
                                 f"{', '.join(WHEEL_RATE_LAWS)}")
        if self.input == "torque" and (self.heading_hold or self.turn != "none"):
            raise MoonrakerError("--heading-hold and turns work with --input velocity only")
        if self.turn not in TURNS:
            raise MoonrakerError(f"turn {self.turn!r} is not valid; valid: {', '.join(TURNS)}")
        check_range("turn_to_deg", self.turn_to_deg, -180.0, 180.0, unit="deg")
        radius = self.rim_radius()  # a given wheel rate turns the rim no faster than --speed may travel
        check_wheel_rate("turn_rate", self.turn_rate, radius)
        check_range("skid_ratio", self.skid_ratio, 0.0, 1.0, lo_open=True)
        check_range("stop_distance", self.stop_distance, 0.0, 1000.0, unit="m")
        check_range("wheel_acceleration", self.wheel_acceleration, 1e-3, 1e4, unit="rad/s^2")
        if self.wheel_rate is not None:
            check_wheel_rate("wheel_rate", self.wheel_rate, radius)
        check_range("wheel_rate_scale", self.wheel_rate_scale, *CALIBRATION_RANGES["wheel_rate_scale"])
        if self.wheel_rate_scale != 1.0 and (self.input != "velocity" or self.wheel_rate_law != "open_loop"):
            raise MoonrakerError(f"wheel_rate_scale = {self.wheel_rate_scale:g} (a wheel-speed calibration) scales the "
                                 "open-loop wheel rate; it does not apply with "
                                 f"{'--input torque' if self.input != 'velocity' else '--wheel-rate-law ' + self.wheel_rate_law}")
        if self.wheel_rate_profile is not None:
            self._check_profile(radius)
        check_range("mass_scale", self.mass_scale, 0.05, 20.0)
        check_range("slope_offset_deg", self.slope_offset_deg, *CALIBRATION_RANGES["slope_offset"], unit="deg")
        check_range("heading_offset_deg", self.heading_offset_deg, *CALIBRATION_RANGES["heading_offset"], unit="deg")
        check_range("true slope (slope + offset)", self.slope_deg + self.slope_offset_deg, -90.0, 90.0,
                    unit="deg", lo_open=True, hi_open=True)
        if self.hold_heading_deg is not None:
            check_range("hold_heading_deg", self.hold_heading_deg, -180.0, 180.0, unit="deg")
        if not isinstance(self.terrain, str) or not self.terrain.strip():
            raise MoonrakerError(f"--terrain {self.terrain!r}: give {GROUND_USAGE}")
        parse_size(self.terrain_size)
        if self.soil_map is not None and (not isinstance(self.soil_map, str) or not self.soil_map):
            raise MoonrakerError(f"--soil-map {self.soil_map!r}: give the path of a soil map file")
        return self

    def rim_radius(self) -> float:
        """The largest slip radius [m] of the run's wheels (--wheel, else each wheel's set): the rim
        a given wheel rate turns fastest, which the speed cap judges."""
        rover = load_rover(self.rover)
        sets = {self.wheel} if self.wheel else (
            {w.wheel_set or rover.values.wheel_set for w in rover.values.wheels} or {rover.values.wheel_set})
        return max(float(grouser_effective_radius(w.r, w.grouser_height, w.grouser_count))
                   for w in (load_wheel(name).values for name in sorted(sets)))

    def _check_profile(self, radius):
        """A wheel-rate profile: rows (t, ω1, …, ωN) for the rover's N wheels (in its order; Moonraker:
        the thesis's numbering 1..4), t from 0 increasing, finite rates whose rim speed (``radius``) is
        within the speed cap, replayed by the open-loop velocity law."""
        n = rover_wheel_count(self.rover)
        shape = f"rows of {n + 1} numbers (t, omega_1..omega_{n})"
        try:
            prof = np.asarray(self.wheel_rate_profile, dtype=float)
        except (TypeError, ValueError):
            raise MoonrakerError(f"wheel_rate_profile must be {shape}") from None
        if prof.ndim != 2 or prof.shape[1] != n + 1 or prof.shape[0] < 1:
            raise MoonrakerError(f"wheel_rate_profile must be {shape}, got shape {prof.shape}")
        if not np.all(np.isfinite(prof)):
            raise MoonrakerError("wheel_rate_profile has a value that is not finite (NaN or inf)")
        if prof[0, 0] < 0.0 or np.any(np.diff(prof[:, 0]) <= 0.0):
            raise MoonrakerError("wheel_rate_profile: times must start at t ≥ 0 and increase")
        top = float(np.max(np.abs(prof[:, 1:])))
        if top * radius > MAX_SPEED:
            raise MoonrakerError(f"wheel_rate_profile: a rate of {top:g} rad/s {rate_beyond_cap(top, radius)}")
        if self.input != "velocity" or self.wheel_rate_law != "open_loop" or self.turn != "none" or self.heading_hold:
            raise MoonrakerError("--wheel-rates (wheel_rate_profile, measured rates) replaces the wheel-rate law: it needs "
                                 "--input velocity, --wheel-rate-law open_loop, no turn and no heading hold")

    def profile_array(self) -> np.ndarray:
        """The wheel-rate profile as an (n, 1 + wheels) array; (0, 5) without one."""
        if self.wheel_rate_profile is None:
            return np.zeros((0, 5))
        return np.ascontiguousarray(np.asarray(self.wheel_rate_profile, dtype=float))


@dataclass
class RunResult:
    config: RunConfig
    columns: tuple
    data: np.ndarray           # (n_records, n_columns), SI; positions in the world frame
    summary: dict
    meta: dict = field(default_factory=dict)

    def column(self, name) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def wheel(self, quantity, i) -> np.ndarray:
        """Column ``quantity`` of wheel i (1..N, the rover's numbering; Moonraker's is the thesis's)."""
        return self.column(f"{quantity}_{i}")

    @property
    def n_wheels(self) -> int:
        return sum(1 for c in self.columns if c.startswith("slip_angle_rad_"))


def record_columns(n_wheels: int = 4, links=(), link_joints=()) -> tuple:
    """The record's columns: the body's, each wheel's (``{quantity}_{i}``), each link body's pose
    (``{body}_{px_m…pqz}``) and each link joint's position (``joint_{name}``, rad or m)."""
    cols = list(CP.BODY_COLS)
    for i in range(1, n_wheels + 1):
        cols += [f"{c}_{i}" for c in CP.WHEEL_COLS]
    for b in links:
        cols += [f"{b}_{c}" for c in ("px_m", "py_m", "pz_m", "pqw", "pqx", "pqy", "pqz")]
    cols += [f"joint_{j}" for j in link_joints]
    return tuple(cols)


def prepare(cfg: RunConfig, *, progress=True, table=None, save_tables=True):
    """(rover, model, table, scene) of a run (shared by single and batched runs): ``model`` the first
    wheel's on the default soil, ``table`` its force table, or one per model (soils × wheel sets)
    where a run has several; None in direct mode. ``save_tables``: whether tables built go to the
    cache."""
    cfg.validate()
    asm = assemble(cfg, progress=progress, table=table, save_tables=save_tables)
    tables = None if asm.tables is None else (asm.tables[0] if len(asm.tables) == 1 else tuple(asm.tables))
    return asm.rover, asm.model, tables, asm.scene


def open_loop_rate(cfg: RunConfig, r_e: float) -> float:
    """The commanded open-loop wheel rate [rad/s]: ``wheel_rate``, or ω = v/(r_e (1 − s_ref) cos γ0)
    (spec §5.2; cos γ0 floored at 0.5), γ0 the heading the traverse drives at."""
    if cfg.wheel_rate is not None:
        return cfg.wheel_rate
    g0 = math.radians(cfg.turn_to_deg if cfg.turn != "none" else cfg.heading_deg)
    return cfg.speed / (r_e * (1.0 - cfg.slip_ref) * max(abs(math.cos(g0)), 0.5))


def wheel_rates(cfg: RunConfig, slip_radii) -> np.ndarray:
    """Each wheel's open-loop rate [rad/s] (with the wheel-rate scale); 1 × the scale with a measured
    profile, which the loop follows as a factor (each wheel's slip radius: mixed wheel sets run at
    one speed)."""
    if cfg.wheel_rate_profile is not None:
        return np.full(len(slip_radii), 1.0 * cfg.wheel_rate_scale)
    return np.array([open_loop_rate(cfg, r) * cfg.wheel_rate_scale for r in slip_radii])


def control_vector(cfg: RunConfig, scene) -> np.ndarray:
    cp = np.zeros(L.N_CP)
    g0 = math.radians(cfg.turn_to_deg if cfg.turn != "none" else cfg.heading_deg)
    cp[L.CP_INPUT] = L.INPUT_VELOCITY if cfg.input == "velocity" else L.INPUT_TORQUE
    cp[L.CP_LAW] = LAW_CODES[cfg.wheel_rate_law]
    cp[L.CP_VDES] = cfg.speed
    cp[L.CP_SREF] = cfg.slip_ref
    cp[L.CP_SLIP_TAU] = 0.25  # [s] slip filter of the feedback wheel-rate laws
    cp[L.CP_HOLD] = 1.0 if cfg.heading_hold else 0.0
    cp[L.CP_KPSI] = cfg.heading_gain
    cp[L.CP_GREF] = math.radians(cfg.hold_heading_deg) if cfg.hold_heading_deg is not None else g0
    cp[L.CP_KP], cp[L.CP_KD], cp[L.CP_KI] = cfg.kp, cfg.kd, cfg.ki
    cp[L.CP_IMPLICIT] = cfg.implicit_slip
    cp[L.CP_IMPL_EVERY] = implicit_every(cfg)
    cp[L.CP_VEPS] = cfg.v_eps
    cp[L.CP_DT] = cfg.dt
    cp[L.CP_STALL_T] = 3.0
    cp[L.CP_SLIDE_T] = 3.0
    cp[L.CP_TIP_COS] = math.cos(math.radians(60.0))
    cp[L.CP_TURN_MODE] = TURNS[cfg.turn]
    cp[L.CP_TURN_RATE] = cfg.turn_rate
    cp[L.CP_TURN_TARGET] = g0
    cp[L.CP_TURN_K] = cfg.skid_ratio
    cp[L.CP_STOP_X] = cfg.stop_distance
    cp[L.CP_WHEEL_ACC] = cfg.wheel_acceleration
    cp[L.CP_TURN_SLOW] = math.radians(5.0)  # the turn slows down linearly over its last 5 deg, to 10 %
    cp[L.CP_XH0:L.CP_ZH2 + 1] = scene.ground.horizon().ravel()
    # a run ends (left_terrain) when the chassis comes within its reach of a grid's edge
    d = scene.data  # at the start pose
    reach = max(float(np.linalg.norm(d.xpos[w.body] - d.xpos[scene.root_body])) + w.radius for w in scene.wheels)
    x_lo, x_hi, y_lo, y_hi = scene.ground.bounds()
    cp[L.CP_X_LO:L.CP_Y_HI + 1] = (x_lo + reach, x_hi - reach, y_lo + reach, y_hi - reach)
    return cp


def implicit_every(cfg: RunConfig) -> int:
    """Every how many steps the implicit slip damping is updated: it changes slowly (the direct
    mode's kernel evaluations cost more, so it updates less often)."""
    return 10 if cfg.direct else 5


def check_servos(scene, cfg) -> None:
    """Velocity input drives each driven wheel's velocity servo (τ = kv (ω_cmd − ω)): the actuator
    must be one (gain kv, bias −kv ω, no activation dynamics)."""
    if cfg.input != "velocity":
        return
    m = scene.model
    for w in scene.wheels:
        a = w.actuator
        if a < 0:
            continue
        kv = m.actuator_gainprm[a, 0]
        ok = (int(m.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
              and int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
              and int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE) and kv > 0
              and m.actuator_biasprm[a, 0] == 0.0 and m.actuator_biasprm[a, 1] == 0.0 and m.actuator_biasprm[a, 2] == -kv)
        if not ok:
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
            raise MoonrakerError(f"{scene.mjcf}: actuator {name!r} of wheel {w.name!r} is not a velocity servo "
                                 '(<velocity kv="..."/>); --input velocity commands wheel rates (or use --input torque)')


def simulate(cfg: RunConfig | None = None, *, progress=False, table=None, **kw) -> RunResult:
    """Run one traverse. Keyword arguments override fields of ``cfg`` (or the defaults)."""
    cfg = dataclasses.replace(cfg or RunConfig(), **kw)
    cfg.validate()
    asm = assemble(cfg, progress=progress, table=table)
    scene, rover = asm.scene, asm.rover
    m, d = scene.model, scene.data
    check_servos(scene, cfg)
    omega0 = wheel_rates(cfg, [asm.models[j].slip_radius for j in asm.wheel_set_index()])
    v0 = cfg.speed if cfg.initial_speed is None else cfg.initial_speed
    omega_init = omega0 * (v0 / cfg.speed) if cfg.input == "velocity" else v0 / asm.model.slip_radius
    prof = cfg.profile_array()
    if prof.shape[0]:
        omega_init = omega0 * prof[0, 1:]  # the measured rates at the start
    if cfg.turn != "none":
        v0, omega_init = 0.0, 0.0  # a manoeuvre starts at rest
    if apply_rover_masses(scene, rover, cfg.mass_scale):
        mujoco.mj_setConst(m, d)  # before placing: it resets d.qpos to qpos0 (heading 0)
    place_rover(scene, math.radians(cfg.heading_deg + cfg.heading_offset_deg), v0, omega_init)
    acts = [w.actuator for w in scene.wheels if w.actuator >= 0]
    if cfg.input == "torque":
        m.actuator_gainprm[acts, 0] = 0.0
        m.actuator_biasprm[acts, 1:3] = 0.0
    cp = control_vector(cfg, scene)
    wi, wf, ws, chain = wheel_arrays(asm, cfg, omega0)
    before, after = compiled_arrays(asm, cfg, scene)
    mode = CP.MODE_DIRECT if cfg.direct else CP.MODE_TABLE
    n_steps = int(round(cfg.duration / cfg.dt))
    rec_every = max(1, int(round(1.0 / (cfg.record_hz * cfg.dt))))
    cols = record_columns(scene.n_wheels, scene_link_names(scene), scene_joint_names(scene))
    rec = np.zeros((n_steps // rec_every + 2, len(cols)))
    st = np.zeros(L.N_ST)
    st[L.ST_X0] = d.qpos[scene.root_qpos]
    chunk = rec_every * max(1, int(round(1.0 / (cfg.dt * rec_every))))  # ~1 s of simulated time

    def advance(n, t0, out):
        return L.simulate_loop(
            m._address, d._address, n, rec_every, t0, out,
            d.xpos, d.xquat, d.xmat, d.xaxis, d.xanchor, d.cvel, d.subtree_com, d.sensordata, d.qpos, d.qvel, d.ctrl,
            d.xfrc_applied, d.qfrc_applied, m.dof_damping, m.jnt_type, m.jnt_dofadr,
            scene.root_body, scene.root_qpos, scene.root_dof, wi, wf, ws, chain, *before, mode, *after, cp, st, prof,
            *L.loop_work(scene.n_wheels, chain.shape[1], m.nv))

    advance(0, 0.0, rec)  # load (or, the first time, compile) the loop before timing: no state change
    bar = Progress(n_steps, f"traverse {cfg.slope_deg:g} deg", enabled=progress)
    t_wall = time.perf_counter()
    done = n_rec = 0
    status = L.OK
    while done < n_steps and status == L.OK:
        status, k, nr = advance(min(chunk, n_steps - done), done * cfg.dt, rec[n_rec:])
        done += k
        n_rec += nr
        bar.update(k)
        if status == L.OK and any(w.number > 0 for w in d.warning):
            status = L.UNSTABLE  # MuJoCo warned (e.g. bad accelerations, auto-reset)
    wall = time.perf_counter() - t_wall
    res = RunResult(cfg, cols, rec[:n_rec].copy(), {})
    res.meta = run_meta(cfg, asm)
    res.summary = summarize(res, status=L.STATUS_NAMES[status], steps=done, wall_s=wall, st=st, ws=ws,
                            mass=rover_mass(rover, scene, cfg.mass_scale))
    res.summary.update(run_words(cfg, asm, res))
    return res


def compiled_arrays(asm, cfg, scene) -> tuple:
    """The loop's arguments around the mode, in :func:`loop.simulate_loop`'s order: (damping and
    links, before the mode; models, tables and the soil raster, after it)."""
    cdofs, is_wheel, own, base = damping_arrays(scene, cfg)
    links, link_qpos = link_arrays(scene)
    PF, GLX, GLW = model_arrays(asm.models)
    after = (PF, GLX, GLW, *table_arrays(asm.tables, len(asm.models)), asm.model_of(),
             np.ascontiguousarray(asm.soil_map.codes), asm.soil_map.geometry())
    return (cdofs, is_wheel, own, base, links, link_qpos), after


def scene_link_names(scene) -> list[str]:
    return [mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}" for b in scene.links]


def scene_joint_names(scene) -> list[str]:
    return [mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"j{j}" for j in scene.link_joints]


def run_meta(cfg, asm) -> dict:
    """The run's metadata (the sidecar's): configuration, tables, models, rover, wheels, ground."""
    sc = asm.scene
    H = sc.ground.horizon()
    g = sc.model.opt.gravity / np.linalg.norm(sc.model.opt.gravity)
    meta = {
        "code_version": __version__,
        "config": dataclasses.asdict(cfg),
        "table_id": table_ids(asm),
        "mode": "direct" if cfg.direct else "table",
        "model": asm.model.provenance(),
        "models": [mo.provenance() for mo in asm.models] if len(asm.models) > 1 else None,
        "rover": asm.rover.provenance(),
        "mjcf": str(sc.mjcf),
        "wheel_names": {i + 1: w.name for i, w in enumerate(sc.wheels)},
        "wheels": [{"name": w.name, "wheel_set": w.wheel_set, "side": "left" if w.left else "right", "radius_m": w.radius,
                    "width_m": load_wheel(w.wheel_set).values.b, "axis": sc.model.jnt_axis[w.joint].tolist()}
                   for w in sc.wheels],
        "drawing": visual_primitives(sc),
        "link_joints": {n: ("hinge" if int(sc.model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE) else "slide")
                        for n, j in zip(scene_joint_names(sc), sc.link_joints)},
        "slip_radius_m": asm.model.slip_radius,
        "ground": sc.ground.describe(),
        "soils": asm.soil_map.describe(),
        "horizon_frame": None if sc.ground.is_plane else H.tolist(),
    }
    if not sc.ground.is_plane:
        meta["horizon_slope_deg"] = math.degrees(math.asin(max(-1.0, min(1.0, -float(g @ H[1]))))) + 0.0  # no −0
    return meta


def table_ids(asm):
    """The force table's id; a list of the ids where a run has several (soils × wheel sets); None direct."""
    if asm.tables is None:
        return None
    ids = [t.table_id for t in asm.tables]
    return ids[0] if len(set(ids)) == 1 else ids


def run_words(cfg, asm, res) -> dict:
    """What the summary says of the rover, its wheels, the ground and soils, and the warnings."""
    words = {"beyond_fitted_domain": beyond_fitted_domain(res, [mo.soil for mo in asm.models], asm.rover,
                                                          [mo.wheel for mo in asm.models]),
             "table_id": res.meta["table_id"]}
    if asm.rover.name != "moonraker" or asm.scene.n_wheels != 4 or not asm.scene.ground.is_plane or cfg.soil_map:
        words.update({"rover": asm.rover.name, "wheels": asm.scene.n_wheels, "terrain": cfg.terrain})
    else:  # the keys every run has, after Moonraker's (its summary as ever, then these)
        words.update({"rover": "moonraker", "wheels": 4, "terrain": "plane"})
    if not asm.scene.ground.is_plane:
        words["horizon_slope_deg"] = res.meta["horizon_slope_deg"]
    if cfg.soil_map:
        words["soils"] = asm.soil_map.names()
    if asm.scene.ground.warnings:
        words["setup_warnings"] = list(asm.scene.ground.warnings)
    return words


def rover_slip_radius(rover) -> float:
    """The slip radius [m] of a rover set's wheels: the rim radius of a smooth wheel, the grouser
    effective radius of a grousered one (the radius the wheel rates are reckoned with)."""
    return RunConfig(rover=rover).rim_radius()  # r when smooth
