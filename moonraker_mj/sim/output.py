"""Writing runs: trajectory CSV (and NPZ) with a JSON sidecar of parameters and summary.

CSV columns (SI; angles in degrees where the name says ``_deg``), one row per sample:
``time_s, x_m, y_m, z_m`` (horizon frame: the world on the plane, a grid's reference plane
otherwise), ``yaw_deg, roll_deg, pitch_deg``, body-frame velocity ``v_forward_m_s,
v_left_m_s``, ``yaw_rate_deg_s``, and per wheel i = 1..N (Moonraker: 1 front-left, 2 rear-left,
3 rear-right, 4 front-right; another rover in its set's order): ``slip_i, slip_angle_i_deg,
load_i_N, Fx_i_N, Fy_i_N, Mx_i_Nm, My_i_Nm, Mz_i_Nm, sinkage_i_m, omega_i_rad_s, torque_i_Nm,
power_i_W`` (forces and moments of the soil on the wheel, wheel frame); then per wheel its
contact point ``contact_{x,y,z}_i_m`` (horizon frame) and ``soil_i`` (the index of its soil in
the sidecar's ``soils``), and each passive joint's position ``joint_<name>_deg`` (or ``_m``).
"""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np

from .._io import atomic_path, jsonable, write_json_atomic
from ..errors import MoonrakerError
from .metrics import horizon_path


def quat_to_euler(q):
    """(roll, pitch, yaw) [rad] from MuJoCo quaternions (w, x, y, z), z-y-x convention."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def horizon_attitude(res, q):
    """Quaternions (w, x, y, z) of the chassis relative to the horizon frame (the world's on the plane)."""
    H = res.meta.get("horizon_frame")
    if H is None:
        return q
    h = np.zeros(4)
    mujoco.mju_mat2Quat(h, np.ascontiguousarray(np.asarray(H, float)).ravel())  # world → horizon
    w0, x0, y0, z0 = h
    w, x, y, z = q.T
    return np.column_stack([w0 * w - x0 * x - y0 * y - z0 * z, w0 * x + x0 * w + y0 * z - z0 * y,
                            w0 * y - x0 * z + y0 * w + z0 * x, w0 * z + x0 * y - y0 * x + z0 * w])


def trajectory_table(res) -> dict:
    """The run as named columns in the CSV's units, positions and attitude in the horizon frame."""
    c = res.column
    q = horizon_attitude(res, res.data[:, [res.columns.index(k) for k in ("qw", "qx", "qy", "qz")]])
    roll, pitch, _ = quat_to_euler(q)
    yaw = np.unwrap(c("yaw_rad"))
    x, y, z = horizon_path(res)
    H = res.meta.get("horizon_frame")
    v = np.column_stack([c("vx_m_s"), c("vy_m_s"), c("vz_m_s")])
    vx, vy, _ = (v if H is None else v @ np.asarray(H).T).T
    cy, sy = np.cos(yaw), np.sin(yaw)
    # body angular velocity (free-joint qvel is in the body frame); yaw rate about z_h
    yaw_rate = c("wz_rad_s") * np.cos(roll) * np.cos(pitch) + c("wy_rad_s") * np.sin(roll) * np.cos(pitch) \
        - c("wx_rad_s") * np.sin(pitch)
    out = {
        "time_s": c("time_s"), "x_m": x, "y_m": y, "z_m": z,
        "yaw_deg": np.degrees(yaw), "roll_deg": np.degrees(roll), "pitch_deg": np.degrees(pitch),
        "v_forward_m_s": vx * cy + vy * sy, "v_left_m_s": -vx * sy + vy * cy,
        "yaw_rate_deg_s": np.degrees(yaw_rate),
    }
    for i in range(1, res.n_wheels + 1):
        w = lambda k: res.wheel(k, i)  # noqa: E731
        out.update({
            f"slip_{i}": w("slip"), f"slip_angle_{i}_deg": np.degrees(w("slip_angle_rad")),
            f"load_{i}_N": w("load_N"), f"Fx_{i}_N": w("Fx_N"), f"Fy_{i}_N": w("Fy_N"),
            f"Mx_{i}_Nm": w("Mx_Nm"), f"My_{i}_Nm": w("My_Nm"), f"Mz_{i}_Nm": w("Mz_Nm"),
            f"sinkage_{i}_m": w("sinkage_m"), f"omega_{i}_rad_s": w("omega_rad_s"),
            f"torque_{i}_Nm": w("torque_Nm"), f"power_{i}_W": w("power_W"),
        })
    for i in range(1, res.n_wheels + 1):  # after Moonraker's columns of old: where each wheel touches, on what
        p = np.column_stack([res.wheel(k, i) for k in ("contact_x_m", "contact_y_m", "contact_z_m")])
        p = p if H is None else p @ np.asarray(H).T
        out.update({f"contact_x_{i}_m": p[:, 0], f"contact_y_{i}_m": p[:, 1], f"contact_z_{i}_m": p[:, 2],
                    f"soil_{i}": res.wheel("soil", i)})
    for name, kind in res.meta.get("link_joints", {}).items():
        col = c(f"joint_{name}")
        out[f"joint_{name}_deg" if kind == "hinge" else f"joint_{name}_m"] = np.degrees(col) if kind == "hinge" else col
    return out


def run_metadata(res) -> dict:
    return jsonable({"summary": res.summary, **res.meta})


def write_csv(res, path) -> Path:
    """Trajectory CSV at ``path`` plus ``<path>.json`` (parameters, table id, version, summary).

    A ``.npz`` path writes the same columns as NumPy arrays (no pickle) instead of text.
    """
    path = Path(path)
    if path.suffix.lower() not in (".csv", ".npz"):
        raise MoonrakerError(f"--out {path}: use a .csv or .npz file name")
    table = trajectory_table(res)
    if path.suffix.lower() == ".npz":
        with atomic_path(path, suffix=".npz") as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **table)
    else:
        names = list(table)
        arr = np.column_stack([table[k] for k in names])
        buf = io.StringIO()
        buf.write(",".join(names) + "\n")
        np.savetxt(buf, arr, delimiter=",", fmt="%.10g")
        with atomic_path(path, suffix=".csv") as tmp:
            tmp.write_text(buf.getvalue(), encoding="utf-8")
    write_json_atomic(path.with_name(path.name + ".json"), run_metadata(res))
    return path
