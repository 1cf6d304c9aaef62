"""The compiled time loop of a run: step 1, the soil wrenches of every wheel, the controller, the
run checks, step 2 and the record, with no Python per step (docs/performance.md).

``cp`` holds the run's control parameters (``CP_*``), ``st`` its scalar state (``ST_*``), the
per-wheel arrays are :mod:`moonraker_mj.sim.coupling`'s (``wi``, ``wf``, ``ws``). The small helpers
(``inline="always"``) are inlined by numba: a function less to compile each, and no call a step.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._jitcache import guard_module, step_jit
from . import _mujoco_c as C
from .coupling import (NB_COLS, NW_COLS, W_CMD, W_P, W_PX, W_QW, W_TAU, WF_KV, WF_OMEGA0, WF_RE, WI_ACT, WI_BODY,
                       WI_DOF, WI_LEFT, WS_CMD, WS_E, WS_S, WS_SF, cancel_damping, set_damping, soil_step)

# --- control parameter vector (float64) ------------------------------------------------
(CP_INPUT, CP_LAW, CP_VDES, CP_SREF, CP_HOLD, CP_KPSI, CP_GREF, CP_KP, CP_KD, CP_KI,
 CP_IMPLICIT, CP_IMPL_EVERY, CP_VEPS, CP_DT, CP_STALL_T, CP_SLIDE_T, CP_TIP_COS,
 CP_SLIP_TAU, CP_TURN_MODE, CP_TURN_RATE, CP_TURN_TARGET, CP_TURN_K, CP_STOP_X, CP_WHEEL_ACC,
 CP_TURN_SLOW, CP_XH0, CP_XH1, CP_XH2, CP_YH0, CP_YH1, CP_YH2, CP_ZH0, CP_ZH1, CP_ZH2,
 CP_X_LO, CP_X_HI, CP_Y_LO, CP_Y_HI) = range(38)
N_CP = 38
TURN_NONE, TURN_SPOT, TURN_SKID = 0, 1, 2
INPUT_VELOCITY, INPUT_TORQUE = 0, 1
LAW_OPEN_LOOP, LAW_EQ57, LAW_FEEDBACK = 0, 1, 2

# --- run status ---------------------------------------------------------------------------
OK, UNSTABLE, TIPPED, SUNK, STALLED, SLID_AWAY, ARRIVED, OFF_GROUND = range(8)
STATUS_NAMES = ("ok", "unstable", "tipped_over", "sunk", "stalled", "slid_away", "ok", "left_terrain")  # arrived: ok

# --- scalar loop state / summary vector ----------------------------------------------------
(ST_CLIP, ST_BOGGED, ST_STALL, ST_SLIDE, ST_INT, ST_VPREV, ST_MAXLOAD, ST_STEPS, ST_CHATTER, ST_PHASE,
 ST_TURN_SIGN, ST_X0, ST_TURN_END, ST_PROF) = range(14)
N_ST = 14
CHATTER_SLIP_STEP = 0.05   # mean |Δs| per step that no physical transient reaches at dt ≤ 5 ms
CHATTER_STEPS = 200        # ... sustained this many steps: a numerical limit cycle


@step_jit
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@step_jit(nogil=True)
def _profile_rate(prof, t, i, st):
    """Wheel i's rate in the profile at time t: linear between rows, held beyond the ends.
    st[ST_PROF] keeps the row reached, so a run walks the profile once."""
    n = prof.shape[0]
    j = int(st[ST_PROF])
    while j > 0 and prof[j, 0] > t:
        j -= 1
    while j < n - 1 and prof[j + 1, 0] <= t:
        j += 1
    st[ST_PROF] = j
    if t <= prof[0, 0]:
        return prof[0, 1 + i]
    if j >= n - 1:
        return prof[n - 1, 1 + i]
    u = (t - prof[j, 0]) / (prof[j + 1, 0] - prof[j, 0])
    return prof[j, 1 + i] + u * (prof[j + 1, 1 + i] - prof[j, 1 + i])


@step_jit(inline="always")
def horizon_attitude(xmat, root, qvel, root_dof, cp, with_yaw):
    """(γ, v_long): yaw from x_h toward y_h of the chassis's forward axis, and the speed along it;
    γ = 0 unless ``with_yaw`` (the open loop without a record needs none: an atan2 saved)."""
    R0 = xmat[root, 0]
    R3 = xmat[root, 3]
    R6 = xmat[root, 6]
    fx = R0 * cp[CP_XH0] + R3 * cp[CP_XH1] + R6 * cp[CP_XH2]
    fy = R0 * cp[CP_YH0] + R3 * cp[CP_YH1] + R6 * cp[CP_YH2]
    vxh = qvel[root_dof] * cp[CP_XH0] + qvel[root_dof + 1] * cp[CP_XH1] + qvel[root_dof + 2] * cp[CP_XH2]
    vyh = qvel[root_dof] * cp[CP_YH0] + qvel[root_dof + 1] * cp[CP_YH1] + qvel[root_dof + 2] * cp[CP_YH2]
    return math.atan2(fy, fx) if with_yaw else 0.0, vxh * fx + vyh * fy


@step_jit(inline="always")
def needs_yaw(cp):
    """Whether the commands use the yaw γ: a feedback law, the heading hold or a turn."""
    return cp[CP_LAW] != LAW_OPEN_LOOP or cp[CP_HOLD] > 0.0 or cp[CP_TURN_MODE] != TURN_NONE


@step_jit
def wheel_commands(k, t, gamma, cp, st, wi, wf, ws, prof, qvel, cmd):
    """Velocity input: the wheel-rate commands of the law (open loop, eq 57, feedback), heading
    hold, a turn manoeuvre, then the motor's acceleration limit; into ``cmd``."""
    dt = cp[CP_DT]
    n = wi.shape[0]
    cg = max(abs(math.cos(_wrap(gamma))), 0.5) if cp[CP_LAW] != LAW_OPEN_LOOP else 1.0  # the open loop: no γ
    # the feedback laws use the slip filtered over CP_SLIP_TAU (a rover's slip estimate)
    a_f = dt / (cp[CP_SLIP_TAU] + dt)
    for i in range(n):
        if k == 0 and st[ST_STEPS] == 0.0:
            ws[i, WS_SF] = cp[CP_SREF] if cp[CP_LAW] != LAW_OPEN_LOOP else ws[i, WS_S]
        ws[i, WS_SF] += a_f * (ws[i, WS_S] - ws[i, WS_SF])
        sf = ws[i, WS_SF]
        if cp[CP_LAW] == LAW_OPEN_LOOP:
            if prof.shape[0] > 0:
                w_i = wf[i, WF_OMEGA0] * _profile_rate(prof, t, i, st)
            else:
                w_i = wf[i, WF_OMEGA0]
        elif cp[CP_LAW] == LAW_EQ57:
            w_i = cp[CP_VDES] / (max(1.0 - (cp[CP_SREF] - sf), 0.05) * cg * wf[i, WF_RE])
        else:
            w_i = cp[CP_VDES] / (max(1.0 - sf, 0.05) * cg * wf[i, WF_RE])
        cmd[i] = w_i
    if cp[CP_HOLD] > 0.0:
        dw = cp[CP_KPSI] * _wrap(cp[CP_GREF] - gamma)
        for i in range(n):
            cmd[i] = cmd[i] - dw if wi[i, WI_LEFT] else cmd[i] + dw
    if cp[CP_TURN_MODE] != TURN_NONE:
        # manoeuvre: turn on the spot (left and right wheels opposite) or skid-steer (same
        # direction, different rates) to the target yaw, slowing down within CP_TURN_SLOW of it,
        # then drive
        e = _wrap(cp[CP_TURN_TARGET] - gamma)
        if k == 0 and st[ST_STEPS] == 0.0:
            st[ST_PHASE] = 0.0 if e != 0.0 else 1.0
            st[ST_TURN_SIGN] = 1.0 if e > 0.0 else -1.0
        if st[ST_PHASE] == 0.0 and e * st[ST_TURN_SIGN] <= 0.0:
            st[ST_PHASE] = 1.0
            st[ST_TURN_END] = t
        if st[ST_PHASE] == 0.0:
            w_t = cp[CP_TURN_RATE] * min(1.0, max(abs(e) / cp[CP_TURN_SLOW], 0.1))
            sg = 1.0 if e > 0.0 else -1.0
            if cp[CP_TURN_MODE] == TURN_SPOT:
                wl, wr_ = -sg * w_t, sg * w_t
            else:
                wl, wr_ = w_t * (1.0 - sg * cp[CP_TURN_K]), w_t * (1.0 + sg * cp[CP_TURN_K])
            for i in range(n):
                cmd[i] = wl if wi[i, WI_LEFT] else wr_
    # wheel-rate commands change at most CP_WHEEL_ACC per second (motor acceleration)
    for i in range(n):
        if k == 0 and st[ST_STEPS] == 0.0:
            ws[i, WS_CMD] = qvel[wi[i, WI_DOF]]
        dmax = cp[CP_WHEEL_ACC] * dt
        cmd[i] = min(max(cmd[i], ws[i, WS_CMD] - dmax), ws[i, WS_CMD] + dmax)
        ws[i, WS_CMD] = cmd[i]


@step_jit
def apply_controls(k, vlong, cp, st, wi, wf, qvel, ctrl, qfrc, cmd, tau):
    """Commands into the actuators (velocity input) or the speed law's torques into qfrc (torque
    input: thesis eq 56, PD on the longitudinal velocity plus an optional integral term)."""
    if cp[CP_INPUT] == INPUT_VELOCITY:
        for i in range(wi.shape[0]):
            a = wi[i, WI_ACT]
            if a >= 0:
                ctrl[a] = cmd[i]
                tau[i] = wf[i, WF_KV] * (cmd[i] - qvel[wi[i, WI_DOF]])
            else:
                tau[i] = 0.0
        return
    dt = cp[CP_DT]
    dv = cp[CP_VDES] - vlong
    acc = (vlong - st[ST_VPREV]) / dt if k > 0 else 0.0
    st[ST_INT] += dv * dt
    t_i = cp[CP_KP] * dv - cp[CP_KD] * acc + cp[CP_KI] * st[ST_INT]
    for i in range(wi.shape[0]):
        cmd[i] = 0.0
        a = wi[i, WI_ACT]
        tau[i] = t_i if a >= 0 else 0.0
        if a >= 0:
            ctrl[a] = 0.0
            qfrc[wi[i, WI_DOF]] = t_i


@step_jit
def record_step(r, t, gamma, qpos, qvel, xpos, xquat, root_qpos, root_dof, wi, cmd, tau, links, link_qpos):
    """The body's and the wheels' columns of one record row (the soil's are written by soil_step),
    then the links' poses and joint positions."""
    r[0] = t
    for j in range(3):
        r[1 + j] = qpos[root_qpos + j]
    for j in range(4):
        r[4 + j] = qpos[root_qpos + 3 + j]
    for j in range(6):
        r[8 + j] = qvel[root_dof + j]
    r[14] = gamma
    n = wi.shape[0]
    for i in range(n):
        o = NB_COLS + i * NW_COLS
        r[o + W_TAU] = tau[i]
        r[o + W_P] = tau[i] * qvel[wi[i, WI_DOF]]
        r[o + W_CMD] = cmd[i]
        for j in range(3):
            r[o + W_PX + j] = xpos[wi[i, WI_BODY], j]
        for j in range(4):
            r[o + W_QW + j] = xquat[wi[i, WI_BODY], j]
    o = NB_COLS + n * NW_COLS
    for L in range(links.shape[0]):
        for j in range(3):
            r[o + 7 * L + j] = xpos[links[L], j]
        for j in range(4):
            r[o + 7 * L + 3 + j] = xquat[links[L], j]
    o += 7 * links.shape[0]
    for j in range(link_qpos.shape[0]):
        r[o + j] = qpos[link_qpos[j]]


@step_jit
def run_checks(qpos, qvel, xmat, root, root_qpos, root_dof, cp, st, n, sum_s, sum_b, jump, turning):
    """The status after a step: finite and bounded, not tipped over (60° from z_h), not sunk, not
    chattering, stalled or sliding away (each for a while), not off the ground, not arrived."""
    for j in range(7):
        if not math.isfinite(qpos[root_qpos + j]):
            return UNSTABLE
    for j in range(6):
        if not math.isfinite(qvel[root_dof + j]):
            return UNSTABLE
    if abs(qvel[root_dof]) > 100.0 or abs(qvel[root_dof + 1]) > 100.0:
        return UNSTABLE
    if xmat[root, 2] * cp[CP_ZH0] + xmat[root, 5] * cp[CP_ZH1] + xmat[root, 8] * cp[CP_ZH2] < cp[CP_TIP_COS]:
        return TIPPED
    if st[ST_BOGGED] > 0.0:
        return SUNK
    st[ST_CHATTER] = st[ST_CHATTER] + 1.0 if jump > n * CHATTER_SLIP_STEP else 0.0
    if st[ST_CHATTER] > CHATTER_STEPS:
        return UNSTABLE
    if not turning:
        st[ST_STALL] = st[ST_STALL] + 1.0 if sum_s > n * 0.95 else 0.0
        st[ST_SLIDE] = st[ST_SLIDE] + 1.0 if sum_b > n * math.radians(60.0) else 0.0
    if st[ST_STALL] > int(cp[CP_STALL_T] / cp[CP_DT]):
        return STALLED
    if st[ST_SLIDE] > int(cp[CP_SLIDE_T] / cp[CP_DT]):
        return SLID_AWAY
    x, y = qpos[root_qpos], qpos[root_qpos + 1]
    if x < cp[CP_X_LO] or x > cp[CP_X_HI] or y < cp[CP_Y_LO] or y > cp[CP_Y_HI]:
        return OFF_GROUND
    if cp[CP_STOP_X] > 0.0 and not turning and abs(qpos[root_qpos] - st[ST_X0]) >= cp[CP_STOP_X]:
        return ARRIVED
    return OK


def loop_work(n_wheels: int, chain_depth: int, nv: int) -> tuple:
    """The work arrays of :func:`simulate_loop` (it cannot allocate): the soil step's rows, the
    commands and torques per wheel, the implicit slip damping per dof, clipped lookups and bogged."""
    return (np.zeros((4, max(7 + chain_depth, 64))), np.zeros(n_wheels), np.zeros(n_wheels), np.zeros(nv),
            np.zeros(2))


@step_jit(nogil=True, python_entry=True)
def simulate_loop(mp, dp, n_steps, rec_every, t0, rec,
                  xpos, xquat, xmat, xaxis, xanchor, cvel, subtree_com, sensordata, qpos, qvel, ctrl, xfrc, qfrc,
                  dof_damping, jnt_type, jnt_dofadr, root, root_qpos, root_dof, wi, wf, ws, chain, cdofs, wheel_dof,
                  model_damping, base_damping, links, link_qpos, mode, PF, GLX, GLW, s_ax, b_ax, w_ax, vals, odd,
                  model_of, codes, soil_geo, cp, st, prof, work, cmd, tau, dmp, cb):
    """Advance ``n_steps`` steps of dt, recording every ``rec_every`` steps into ``rec``.

    ``prof`` is a wheel-rate profile, rows (t, ω1, …, ωN) [s, rad/s] with t increasing, that the
    open-loop law follows as a factor on each wheel's WF_OMEGA0 (measured rates replayed); no rows: none.
    The last five arguments are :func:`loop_work`'s.

    Returns (status, steps done, records written). ``st`` and ``ws`` carry the state between calls.
    Runs without the GIL, so independent simulations advance in parallel threads
    (:mod:`moonraker_mj.batch`). Compiled without reference counting (:func:`step_jit`), called
    from Python: no compiled wrapper to build (a level of the call tree costs ~1.5 s of compile).
    """
    dt = cp[CP_DT]
    v_eps = cp[CP_VEPS]
    n = wi.shape[0]
    cb[0] = st[ST_CLIP]
    cb[1] = st[ST_BOGGED]
    n_rec = np.int64(0)  # not the literal 0: numba would compile soil_step once more for a literal record index
    status = OK
    steps = 0
    impl_every = max(1, int(cp[CP_IMPL_EVERY]))
    torque = cp[CP_INPUT] == INPUT_TORQUE
    steer = not torque and needs_yaw(cp)
    # k % rec_every and (steps + k) % impl_every as counters: an integer division each saved a step
    to_record = 0
    to_update = (impl_every - int(st[ST_STEPS]) % impl_every) % impl_every  # steps to the next update
    for k in range(n_steps):
        C.mj_step1(mp, dp)
        t = t0 + k * dt
        record = to_record == 0 and n_rec < rec.shape[0]
        to_record = to_record + 1 if to_record + 1 < rec_every else 0
        gamma, vlong = horizon_attitude(xmat, root, qvel, root_dof, cp, record or steer)
        update_d = cp[CP_IMPLICIT] > 0.0 and to_update == 0
        to_update = to_update - 1 if to_update > 0 else impl_every - 1
        if update_d:
            for j in range(cdofs.shape[0]):
                dmp[cdofs[j]] = 0.0
        ok, sum_s, sum_b, jump, wmax = soil_step(
            k, k == 0, record, n_rec, rec, xpos, xquat, xmat, xaxis, xanchor, cvel, subtree_com, sensordata, xfrc,
            jnt_type, jnt_dofadr, root, root_dof, wi, wf, ws, chain, mode, PF, GLX, GLW, s_ax, b_ax, w_ax, vals, odd,
            model_of, codes, soil_geo, v_eps, cp[CP_IMPLICIT], update_d, dmp, cb, work)
        st[ST_CLIP] = cb[0]
        st[ST_BOGGED] = cb[1]
        if wmax > st[ST_MAXLOAD]:
            st[ST_MAXLOAD] = wmax
        if not ok:
            status = UNSTABLE
            break
        if not torque:
            wheel_commands(k, t, gamma, cp, st, wi, wf, ws, prof, qvel, cmd)
        apply_controls(k, vlong, cp, st, wi, wf, qvel, ctrl, qfrc, cmd, tau)
        st[ST_VPREV] = vlong
        # implicit damping (slip forces, and the base hinge damping), cancelled explicitly:
        # mj_step1 already applied -D qvel with the damping in the model at that time, so
        # cancel with that D; the new D only enters the implicit integration in mj_step2
        cancel_damping(cdofs, wheel_dof, torque, dof_damping, model_damping, qvel, qfrc)
        if update_d:
            set_damping(cdofs, base_damping, dmp, dof_damping)
        if record:
            record_step(rec[n_rec], t, gamma, qpos, qvel, xpos, xquat, root_qpos, root_dof, wi, cmd, tau, links,
                        link_qpos)
            n_rec += 1
        C.mj_step2(mp, dp)
        steps += 1
        for i in range(n):
            ws[i, WS_E] += tau[i] * qvel[wi[i, WI_DOF]] * dt
        turning = cp[CP_TURN_MODE] != TURN_NONE and st[ST_PHASE] == 0.0
        status = run_checks(qpos, qvel, xmat, root, root_qpos, root_dof, cp, st, n, sum_s, sum_b, jump, turning)
        if status != OK:
            break
    st[ST_STEPS] += steps
    return status, steps, n_rec


_PKG = Path(__file__).parents[1]
guard_module(__name__, __file__, globals(), [Path(__file__), _PKG / "sim" / "coupling.py",
                                             _PKG / "forcetable" / "table.py", _PKG / "sim" / "_mujoco_c.py",
                                             *sorted((_PKG / "terramechanics").glob("*.py"))])
