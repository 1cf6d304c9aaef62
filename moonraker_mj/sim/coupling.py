"""Per-step coupling of MuJoCo and the wheel–soil model, compiled with numba, for N wheels.

Recipe of spec §5.3, hybrid variant: MuJoCo's frictionless contact carries the load; each
wheel's contact sensor (``soil_<wheel>``, :mod:`moonraker_mj.sim.scene`, one step old) gives its
load W = |F| and the ground normal under it n = −F/|F|; the soil wrench (Fx, Fy, Mx, My, Mz)
goes into ``xfrc_applied`` at the wheel centre (= the wheel body's centre of mass). The soil
under a wheel is the soil map's at its contact point, and the wheel's model (soil × wheel set)
its row of the stacked tables or parameters.

Contact frame per wheel: x_c = normalize(a × n) (forward, in the ground's plane), y_c = n × x_c
(left), z_c = n, with a the world-frame hinge axis. Spin relative to the ground ω = ω_wheel · a.

:func:`soil_step` does one step of every wheel; the compiled loop (:mod:`moonraker_mj.sim.loop`)
and a user's own loop (:class:`moonraker_mj.sim.Terrain`) call the same function, so both give
the same trajectory. Its small helpers (``inline="always"``) are inlined into it by numba: each
compiled function costs numba's pipeline and LLVM's code of its callees once more, and the loop's
compile is most of a first run (docs/performance.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._jitcache import guard_module, step_jit
from ..forcetable.table import T_FX, T_FY, lookup_output, lookup_point
from ..terramechanics import kernel as K

# The mode travels as None (table) or MODE_DIRECT. numba compiles a function once per argument type
# and drops the branch of ``mode is not None`` when the mode is None, so a table-mode run compiles
# none of the direct mode's code (the sinkage solve and the contact integrals, most of a first run's
# compile time). An integer mode (0: table) works too, with both modes compiled.
MODE_TABLE, MODE_DIRECT = None, 1

# --- per-wheel integer indices (rows of ``wi``) --------------------------------------------
WI_BODY, WI_JOINT, WI_DOF, WI_QPOS, WI_SENSOR, WI_ACT, WI_LEFT, WI_SET = range(8)
N_WI = 8
# --- per-wheel constants (rows of ``wf``): servo gain, open-loop rate, sinkage limit, slip radius
WF_KV, WF_OMEGA0, WF_HMAX, WF_RE = range(4)
N_WF = 4
# --- per-wheel state (rows of ``ws``): sinkage (warm start), energy, slip, filtered slip, last
# command, ground normal and contact point (kept when the wheel is in the air), soil code, slip
# angle and load of the last step
(WS_H, WS_E, WS_S, WS_SF, WS_CMD, WS_NX, WS_NY, WS_NZ, WS_PX, WS_PY, WS_PZ, WS_SOIL, WS_B, WS_W) = range(14)
N_WS = 14

# --- record layout ------------------------------------------------------------------------
BODY_COLS = ("time_s", "x_m", "y_m", "z_m", "qw", "qx", "qy", "qz",
             "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s", "yaw_rad")
WHEEL_COLS = ("slip", "slip_angle_rad", "load_N", "Fx_N", "Fy_N", "Mx_Nm", "My_Nm", "Mz_Nm", "sinkage_m",
              "omega_rad_s", "torque_Nm", "power_W", "cmd_rad_s", "px_m", "py_m", "pz_m", "pqw", "pqx", "pqy", "pqz",
              "contact_x_m", "contact_y_m", "contact_z_m", "normal_x", "normal_y", "normal_z", "soil")
NB_COLS = len(BODY_COLS)
NW_COLS = len(WHEEL_COLS)
(W_S, W_B, W_W, W_FX, W_FY, W_MX, W_MY, W_MZ, W_H, W_OM, W_TAU, W_P, W_CMD,
 W_PX, W_PY, W_PZ, W_QW, W_QX, W_QY, W_QZ, W_CX, W_CY, W_CZ, W_NX, W_NY, W_NZ, W_SOIL) = range(NW_COLS)

# --- the kernel parameters of several models as rows of one array ---------------------------
# numba indexes a tuple of parameter sets at run time only by compiling the loop once per tuple
# length, and unboxes each of them on every call from Python. So the models of a run travel as
# rows of floats (plus the shared quadrature nodes) and :func:`params_at` rebuilds one: a
# constructor generated from ``KernelParams``'s own fields, so it follows the kernel's changes.
PARAM_ARRAYS = ("gl_x", "gl_w")
PARAM_FIELDS = tuple(f for f in K.KernelParams._fields if f not in PARAM_ARRAYS)
PARAM_INTS = tuple(f for f in PARAM_FIELDS if str(K.KernelParams.__annotations__[f]) in ("int", "<class 'int'>"))


def pack_params(P) -> np.ndarray:
    """The scalar fields of ``KernelParams`` P as one float row (integers are exact)."""
    return np.array([float(getattr(P, f)) for f in PARAM_FIELDS])


def _generate_params_at():
    args = [f"int(row[{i}])" if f in PARAM_INTS else f"row[{i}]" for i, f in enumerate(PARAM_FIELDS)]
    args += list(PARAM_ARRAYS)
    src = f"def params_at(row, gl_x, gl_w):\n    return K.KernelParams({', '.join(args)})\n"
    ns = {"K": K}
    exec(src, ns)  # noqa: S102 - the source is built from KernelParams's field names only
    return step_jit(ns["params_at"], cache=False, inline="always")  # no source to cache by; inlined (1 s less compile)


params_at = _generate_params_at()


@step_jit
def direct_wrench(P, vx, vy, omega, W, h_prev, v_eps, out, tab):
    """Soil wrench on one wheel in its contact frame, out = (Fx, Fy, Mx, My, Mz, h), from the kernel
    (velocity form, sinkage solved from h_prev); returns (s, β, clipped, bogged); ``tab``
    receives the kernel's outputs."""
    s, beta = K.point_velocity(P, vx, vy, omega, W, h_prev, v_eps, tab)
    out[0] = tab[K.I_FX]
    out[1] = tab[K.I_FY]
    out[2] = tab[K.I_MX]
    out[3] = tab[K.I_MY]
    out[4] = tab[K.I_MZ]
    out[5] = tab[K.I_H]
    return s, beta, 0, tab[K.I_STATUS] == K.BOGGED


@step_jit
def table_wrench(r_e, k_speed, v_ref, s_ax, b_ax, w_ax, vals, odd, vx, vy, omega, W, v_eps, out, tab, free):
    """:func:`direct_wrench` from the table at (s, β, W), with the same reverse mirror and standstill
    treatment as the direct (velocity-form) evaluation; ``tab`` keeps the lookup at (s, β, W).
    The model's three numbers it needs (slip radius, rate factor), not the model: a call passes
    its arguments one by one, and the model has 58."""
    mirror, lat, s, ab, wgt, q = K.velocity_slip(r_e, vx, vy, omega, v_eps)
    beta = -ab if lat else ab
    if q > 0.0:
        # over-spinning quadrant, outside the table's s axis: blend spinning in place (s = 1)
        # and the mirrored locked wheel (s = -1), continuous at both edges
        clipped = lookup_point(s_ax, b_ax, w_ax, vals, odd, 1.0, beta, W, tab)
        lookup_point(s_ax, b_ax, w_ax, vals, odd, -1.0, beta, W, free)
        for c in range(6):
            sign = -1.0 if (c == 0 or c == 3 or c == 4) else 1.0
            out[c] = (1.0 - q) * tab[c] + q * sign * free[c]
        s = 1.0  # reported slip: eq 10 clipped (the rim turns forward while the centre moves back)
    else:
        clipped = lookup_point(s_ax, b_ax, w_ax, vals, odd, s, beta, W, tab)
        for c in range(6):
            out[c] = tab[c]
    if wgt < 1.0:
        lookup_point(s_ax, b_ax, w_ax, vals, odd, 0.0, 0.0, W, free)
        out[0] -= (1.0 - wgt) * free[0]
        out[3] -= (1.0 - wgt) * free[3]
    if k_speed != 0.0:
        K.apply_rate_factor(v_ref, k_speed, out, math.sqrt(vx * vx + vy * vy), v_eps, 1, 2, 4, -1)
    if mirror:
        out[0] = -out[0]
        out[3] = -out[3]
        out[4] = -out[4]
    return s, beta, clipped, False


@step_jit(inline="always")
def slip_steps(s, beta):
    """(ds, dβ) of the implicit slip damping's one-sided differences, away from the nearer bound."""
    return (0.01 if s < 0.99 else -0.01), (0.01 if abs(beta) < 1.5 else -0.01)


@step_jit
def table_slip_damping(s_ax, b_ax, w_ax, vals, odd, s, beta, W, at_state):
    """(∂Fx/∂s, ∂Fy/∂β) at the wheel's state (s, β, W) from the table, by one-sided differences
    (:func:`slip_steps`); ``at_state``: the table's outputs at (s, β, W), the wrench's own lookup.
    Not the wheel's model: numba passes its 58 fields one by one at each call."""
    ds, db = slip_steps(s, beta)
    sb = beta if beta >= 0.0 else -beta
    fx0 = at_state[T_FX]
    fy0 = at_state[T_FY] if beta >= 0.0 else -at_state[T_FY]  # Fy at |β| (odd in β)
    # the lookups in a function of their own: inlined here, LLVM made them 3x slower
    fx1, fy1 = table_slip_forces(s_ax, b_ax, w_ax, vals, odd, s, sb, W, ds, db)
    return abs((fx1 - fx0) / ds), abs((fy1 - fy0) / db)


@step_jit
def kernel_slip_damping(P, s, beta, h, work):
    """(∂Fx/∂s, ∂Fy/∂β) at the wheel's state from the kernel at the current sinkage h, by one-sided
    differences (:func:`slip_steps`); ``work`` receives the kernel's outputs."""
    ds, db = slip_steps(s, beta)
    fx0, fy0, fx1, fy1 = kernel_slip_forces(P, s, beta if beta >= 0.0 else -beta, h, ds, db, work)
    return abs((fx1 - fx0) / ds), abs((fy1 - fy0) / db)


@step_jit
def table_slip_forces(s_ax, b_ax, w_ax, vals, odd, s, sb, W, ds, db):
    """(Fx at s + ds, Fy at |β| + db) from the table at load W, each output looked up alone."""
    i_fx, i_fy = np.int64(T_FX), np.int64(T_FY)  # not literals: numba would compile lookup_output for each
    return (lookup_output(s_ax, b_ax, w_ax, vals, odd, s + ds, sb, W, i_fx),
            lookup_output(s_ax, b_ax, w_ax, vals, odd, s, sb + db, W, i_fy))


@step_jit
def kernel_slip_forces(P, s, sb, h, ds, db, tab):
    """(Fx, Fy) at (s, |β|), Fx at s + ds and Fy at |β| + db, from the kernel at sinkage h."""
    K.point_at_sinkage(P, s, sb, h, tab)
    fx0 = tab[K.I_FX]
    fy0 = tab[K.I_FY]
    K.point_at_sinkage(P, s + ds, sb, h, tab)
    fx1 = tab[K.I_FX]
    K.point_at_sinkage(P, s, sb + db, h, tab)
    return fx0, fy0, fx1, tab[K.I_FY]


@step_jit(inline="always")
def soil_at(codes, geo, x, y):
    """The soil code of the raster ``codes`` (rows along y from y0, columns along x from x0, cells
    dx × dy: ``geo`` = x0, y0, dx, dy, default) at (x, y); the default outside it."""
    if codes.shape[0] == 1 and codes.shape[1] == 1 and codes[0, 0] == int(geo[4]):
        return codes[0, 0]  # one soil everywhere (the common case): two divisions a wheel saved
    fx = (x - geo[0]) / geo[2]
    fy = (y - geo[1]) / geo[3]
    if fx >= 0.0 and fy >= 0.0 and fx < codes.shape[1] and fy < codes.shape[0]:
        return codes[int(fy), int(fx)]
    return int(geo[4])


@step_jit(inline="always")
def contact_frame(ax, ay, az, nx, ny, nz):
    """(x_c, y_c) of the contact frame, x_c = normalize(a × n), y_c = n × x_c; (nrm, …) with
    nrm < 1e-6 when the axle stands along the normal (a wheel on its side)."""
    tx = ay * nz - az * ny
    ty = az * nx - ax * nz
    tz = ax * ny - ay * nx
    nrm = math.sqrt(tx * tx + ty * ty + tz * tz)
    if nrm < 1e-6:
        return nrm, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    xcx = tx / nrm
    xcy = ty / nrm
    xcz = tz / nrm
    return nrm, xcx, xcy, xcz, ny * xcz - nz * xcy, nz * xcx - nx * xcz, nx * xcy - ny * xcx


@step_jit(inline="always")
def ground_contact(sensordata, adr, ws_i):
    """(W, nx, ny, nz, px, py, pz) of a wheel from its net-force contact sensor: W = |F|, the ground's
    normal n = −F/W (the sensor's force points from the wheel into the ground), the contact point;
    without a contact W = 0 and the last normal and point are kept."""
    fx = sensordata[adr + 1]
    fy = sensordata[adr + 2]
    fz = sensordata[adr + 3]
    W = math.sqrt(fx * fx + fy * fy + fz * fz)
    if sensordata[adr] > 0.0 and W > 0.0:
        ws_i[WS_NX] = -fx / W
        ws_i[WS_NY] = -fy / W
        ws_i[WS_NZ] = -fz / W
        ws_i[WS_PX] = sensordata[adr + 4]
        ws_i[WS_PY] = sensordata[adr + 5]
        ws_i[WS_PZ] = sensordata[adr + 6]
    else:
        W = 0.0
    return W, ws_i[WS_NX], ws_i[WS_NY], ws_i[WS_NZ]


@step_jit
def add_slip_damping(dmp, ck, depth, ex, ey, ez, nx, ny, nz, ax, ay, az, b, root, root_dof, wdof, chain,
                     xpos, xmat, xaxis, xanchor, jnt_type, jnt_dofadr, jrow):
    """Linearly implicit slip force: the slip damping ck along e at the point ``depth`` below the
    wheel centre, bounded per dof (Gershgorin: ck |J_j| Σ|J|) and added to ``dmp`` (per dof).

    J: translation (world), the root's rotation (body frame: R^T (d × e)), the passive chain
    joints (e · (a_j × (p − anchor_j)) for hinges, e · a_j for slides), the wheel's hinge
    (e · (a × (−depth n))); d = the point relative to the root body's origin."""
    px = xpos[b, 0] - depth * nx
    py = xpos[b, 1] - depth * ny
    pz = xpos[b, 2] - depth * nz
    dx_ = px - xpos[root, 0]
    dy_ = py - xpos[root, 1]
    dz_ = pz - xpos[root, 2]
    jrow[0] = ex
    jrow[1] = ey
    jrow[2] = ez
    cxw = dy_ * ez - dz_ * ey
    cyw = dz_ * ex - dx_ * ez
    czw = dx_ * ey - dy_ * ex
    for j in range(3):
        jrow[3 + j] = xmat[root, j] * cxw + xmat[root, 3 + j] * cyw + xmat[root, 6 + j] * czw
    nc = 0
    for c in range(chain.shape[0]):
        jj = chain[c]
        if jj < 0:
            break
        gx, gy, gz = xaxis[jj, 0], xaxis[jj, 1], xaxis[jj, 2]
        if jnt_type[jj] == 3:  # hinge: a_j × (p − anchor)
            rx = px - xanchor[jj, 0]
            ry = py - xanchor[jj, 1]
            rz = pz - xanchor[jj, 2]
            jrow[6 + c] = ex * (gy * rz - gz * ry) + ey * (gz * rx - gx * rz) + ez * (gx * ry - gy * rx)
        else:  # slide
            jrow[6 + c] = ex * gx + ey * gy + ez * gz
        nc += 1
    jrow[6 + nc] = -depth * (ex * (ay * nz - az * ny) + ey * (az * nx - ax * nz) + ez * (ax * ny - ay * nx))
    rs = 0.0
    for j in range(7 + nc):
        rs += abs(jrow[j])
    for j in range(6):
        dmp[root_dof + j] += ck * abs(jrow[j]) * rs
    for c in range(nc):
        d = jnt_dofadr[chain[c]]
        dmp[d] += ck * abs(jrow[6 + c]) * rs
    dmp[wdof] += ck * abs(jrow[6 + nc]) * rs


@step_jit(inline="always")
def wheel_velocity(cvel, xpos, c0, b, xcx, xcy, xcz, ycx, ycy, ycz, ax, ay, az):
    """(vx, vy, ω): the wheel centre's velocity along x_c and y_c (from ``cvel`` at the centre, as
    ``mj_objectVelocity(mjOBJ_XBODY)``) and its spin relative to the ground, ω_world · a."""
    wx = cvel[b, 0]
    wy = cvel[b, 1]
    wz = cvel[b, 2]
    rx = xpos[b, 0] - c0[0]
    ry = xpos[b, 1] - c0[1]
    rz = xpos[b, 2] - c0[2]
    vxw = cvel[b, 3] + wy * rz - wz * ry
    vyw = cvel[b, 4] + wz * rx - wx * rz
    vzw = cvel[b, 5] + wx * ry - wy * rx
    return (vxw * xcx + vyw * xcy + vzw * xcz, vxw * ycx + vyw * ycy + vzw * ycz, wx * ax + wy * ay + wz * az)


@step_jit(inline="always")
def record_wheel(r, o, s, beta, W, wr, om, ws_i):
    """A wheel's soil columns of a record row from column ``o`` on: slip, slip angle, load, the
    wrench and sinkage, ω, the contact point, the ground's normal and the soil code."""
    r[o + W_S] = s
    r[o + W_B] = beta
    r[o + W_W] = W
    for c in range(6):
        r[o + W_FX + c] = wr[c]
    r[o + W_OM] = om
    r[o + W_CX] = ws_i[WS_PX]
    r[o + W_CY] = ws_i[WS_PY]
    r[o + W_CZ] = ws_i[WS_PZ]
    r[o + W_NX] = ws_i[WS_NX]
    r[o + W_NY] = ws_i[WS_NY]
    r[o + W_NZ] = ws_i[WS_NZ]
    r[o + W_SOIL] = ws_i[WS_SOIL]


@step_jit(inline="always")
def implicit_slip(dmp, cx, cy, r_e, frame, b, root, root_dof, wdof, chain, xpos, xmat, xaxis, xanchor, jnt_type,
                  jnt_dofadr, jrow):
    """The slip damping of one wheel into ``dmp`` (:func:`add_slip_damping`), as implicit dof damping
    the caller cancels explicitly: c_x along x_c at the point r_e below its centre (the
    longitudinal slip velocity vx − r_e ω is that point's, a point of the wheel body), c_y along y_c
    at its centre (the lateral vy is the centre's); ``frame`` = x_c, y_c, n, axle. Inlined into
    :func:`soil_step` by numba: one function and one level of the call tree less to compile."""
    xcx, xcy, xcz, ycx, ycy, ycz, nx, ny, nz, ax, ay, az = frame
    add_slip_damping(dmp, cx, r_e, xcx, xcy, xcz, nx, ny, nz, ax, ay, az, b, root, root_dof, wdof, chain,
                     xpos, xmat, xaxis, xanchor, jnt_type, jnt_dofadr, jrow)
    add_slip_damping(dmp, cy, 0.0, ycx, ycy, ycz, nx, ny, nz, ax, ay, az, b, root, root_dof, wdof, chain,
                     xpos, xmat, xaxis, xanchor, jnt_type, jnt_dofadr, jrow)


@step_jit(inline="always")
def finite_wrench(wr):
    """Whether the forces and moments of a wrench (Fx, Fy, Mx, My, Mz, …) are finite."""
    return (math.isfinite(wr[0]) and math.isfinite(wr[1]) and math.isfinite(wr[2]) and math.isfinite(wr[3])
            and math.isfinite(wr[4]))


@step_jit
def soil_step(k, first, record, n_rec, rec, xpos, xquat, xmat, xaxis, xanchor, cvel, subtree_com, sensordata, xfrc,
              jnt_type, jnt_dofadr, root, root_dof, wi, wf, ws, chain, mode, PF, GLX, GLW, s_ax, b_ax, w_ax, vals, odd,
              model_of, codes, soil_geo, v_eps, implicit, update_d, dmp, st_clip_bogged, work):
    """One step of every wheel at the current state: contact frame, velocities, slip, load, soil
    (map), wrench into ``xfrc`` and (``update_d``) the implicit slip damping into ``dmp``.

    Returns (ok, Σ slip, Σ |β|, Σ |Δs|, max load): ok False for a non-finite wrench (the step's
    wrenches are then zeroed). ``st_clip_bogged`` counts clipped lookups [0] and flags a bogged
    wheel [1]; ``record`` writes the wheels' columns into ``rec[n_rec]``. ``first``: no Δs yet.
    """
    wr, tab, free, jrow = work[0], work[1], work[2], work[3]
    m_prev = 0  # the model of the last wheel: its parameters and table are rebuilt only on a change
    P = params_at(PF[0], GLX[0], GLW[0])
    sa, ba, wa, va = s_ax[0], b_ax[0], w_ax[0], vals[0]
    c0 = subtree_com[root]
    sum_s = 0.0
    sum_b = 0.0
    jump = 0.0
    wmax = 0.0
    for i in range(wi.shape[0]):
        b = wi[i, WI_BODY]
        ax = xaxis[wi[i, WI_JOINT], 0]
        ay = xaxis[wi[i, WI_JOINT], 1]
        az = xaxis[wi[i, WI_JOINT], 2]
        W, nx, ny, nz = ground_contact(sensordata, wi[i, WI_SENSOR], ws[i])
        nrm, xcx, xcy, xcz, ycx, ycy, ycz = contact_frame(ax, ay, az, nx, ny, nz)
        if nrm < 1e-6:  # wheel on its side: no soil wrench
            for c in range(6):
                xfrc[b, c] = 0.0
            continue
        vx, vy, om = wheel_velocity(cvel, xpos, c0, b, xcx, xcy, xcz, ycx, ycy, ycz, ax, ay, az)
        if W > wmax:
            wmax = W
        soil = soil_at(codes, soil_geo, ws[i, WS_PX], ws[i, WS_PY]) if W > 0.0 else int(ws[i, WS_SOIL])
        ws[i, WS_SOIL] = soil
        m = model_of[soil, wi[i, WI_SET]]
        if m != m_prev:
            P = params_at(PF[m], GLX[m], GLW[m])
            sa, ba, wa, va = s_ax[m], b_ax[m], w_ax[m], vals[m]
            m_prev = m
        if mode is not None and mode == MODE_DIRECT:  # table mode without the model: numba passes it field by field
            s_i, b_i, clipped, bogged = direct_wrench(P, vx, vy, om, W, ws[i, WS_H], v_eps, wr, tab)
        else:
            s_i, b_i, clipped, bogged = table_wrench(P.r_e, P.k_speed, P.v_ref, sa, ba, wa, va, odd, vx, vy, om, W,
                                                     v_eps, wr, tab, free)
        if not finite_wrench(wr):
            for j in range(wi.shape[0]):  # a non-finite soil wrench (bad table or state): stop, never record it
                for c in range(6):
                    xfrc[wi[j, WI_BODY], c] = 0.0
            return False, sum_s, sum_b, jump, wmax
        if clipped > 0:
            st_clip_bogged[0] += 1.0
        if bogged or wr[5] > wf[i, WF_HMAX]:
            st_clip_bogged[1] = 1.0
        ws[i, WS_H] = wr[5]
        jump += 0.0 if first else abs(s_i - ws[i, WS_S])
        ws[i, WS_S] = s_i
        ws[i, WS_B] = b_i
        ws[i, WS_W] = W
        sum_s += s_i
        sum_b += abs(b_i)
        if update_d:
            # linearly implicit slip forces (implicit_slip): stable where the explicit step is not
            if mode is not None and mode == MODE_DIRECT:
                dfx, dfy = kernel_slip_damping(P, s_i, b_i, wr[5], free)
            else:
                dfx, dfy = table_slip_damping(sa, ba, wa, va, odd, s_i, b_i, W, tab)
            frame = (xcx, xcy, xcz, ycx, ycy, ycz, nx, ny, nz, ax, ay, az)
            implicit_slip(dmp, implicit * dfx / max(max(abs(P.r_e * om), abs(vx)), v_eps),
                          implicit * dfy / max(abs(vx), v_eps), P.r_e, frame, b, root, root_dof, wi[i, WI_DOF],
                          chain[i], xpos, xmat, xaxis, xanchor, jnt_type, jnt_dofadr, jrow)
        xfrc[b, 0] = wr[0] * xcx + wr[1] * ycx
        xfrc[b, 1] = wr[0] * xcy + wr[1] * ycy
        xfrc[b, 2] = wr[0] * xcz + wr[1] * ycz
        xfrc[b, 3] = wr[2] * xcx + wr[3] * ycx + wr[4] * nx
        xfrc[b, 4] = wr[2] * xcy + wr[3] * ycy + wr[4] * ny
        xfrc[b, 5] = wr[2] * xcz + wr[3] * ycz + wr[4] * nz
        if record:
            record_wheel(rec[n_rec], NB_COLS + i * NW_COLS, s_i, b_i, W, wr, om, ws[i])
    return True, sum_s, sum_b, jump, wmax


@step_jit(inline="always")
def cancel_damping(cdofs, wheel_dof, torque_input, dof_damping, model_damping, qvel, qfrc):
    """Cancel the damping the coupling added (dof_damping − the model's own) explicitly, as mj_step1
    applied it: the root's, the passive chain's and the wheels' dofs (``cdofs``; the wheels', under
    torque input, on top of the torque already in ``qfrc``)."""
    for j in range(cdofs.shape[0]):
        d = cdofs[j]
        f = (dof_damping[d] - model_damping[d]) * qvel[d]
        if torque_input and wheel_dof[d]:
            qfrc[d] += f
        else:
            qfrc[d] = f


@step_jit(inline="always")
def set_damping(cdofs, base_damping, dmp, dof_damping):
    """The damping MuJoCo integrates implicitly in the next mj_step2: base (the model's own, plus
    the wheels' hinge damping under torque input) + the slip damping of this step."""
    for j in range(cdofs.shape[0]):
        d = cdofs[j]
        dof_damping[d] = base_damping[d] + dmp[d]


@step_jit(python_entry=True)
def couple(k, xpos, xquat, xmat, xaxis, xanchor, cvel, subtree_com, sensordata, qvel, xfrc, qfrc, dof_damping,
           jnt_type, jnt_dofadr, root, root_dof, wi, wf, ws, chain, cdofs, wheel_dof, model_damping, base_damping,
           mode, PF, GLX, GLW, s_ax, b_ax, w_ax, vals, odd, model_of, codes, soil_geo, v_eps, implicit, impl_every,
           dmp, cb, work):
    """Step ``k`` of a user's loop (between ``mj_step1`` and ``mj_step2``): the wheels' soil wrenches,
    the implicit slip damping and its explicit cancellation, exactly as the compiled loop does them
    under velocity input (the actuators are the user's). Returns soil_step's ok."""
    update_d = implicit > 0.0 and (k % impl_every) == 0
    if update_d:
        for j in range(cdofs.shape[0]):
            dmp[cdofs[j]] = 0.0
    ok, _, _, _, _ = soil_step(k, True, False, 0, work, xpos, xquat, xmat, xaxis, xanchor, cvel, subtree_com,
                               sensordata, xfrc, jnt_type, jnt_dofadr, root, root_dof, wi, wf, ws, chain, mode, PF, GLX,
                               GLW, s_ax, b_ax, w_ax, vals, odd, model_of, codes, soil_geo, v_eps, implicit, update_d,
                               dmp, cb, work)
    cancel_damping(cdofs, wheel_dof, False, dof_damping, model_damping, qvel, qfrc)
    if update_d:
        set_damping(cdofs, base_damping, dmp, dof_damping)
    return ok


_PKG = Path(__file__).parents[1]
guard_module(__name__, __file__, globals(), [Path(__file__), _PKG / "forcetable" / "table.py",
                                             *sorted((_PKG / "terramechanics").glob("*.py"))])
