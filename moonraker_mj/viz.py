"""Rerun recordings of runs, and the replay viewer. The only module that imports rerun.

Layout of a recording (one ``sim_time`` timeline, columnar ``send_columns`` logging):

* ``/world/slope`` — the ground frame, rotated by the slope α about x (the tilted gravity), so
  the viewer shows the real tilt; under it ``ground`` (a heightfield as a mesh, the plane as a
  sheet under the path; coloured by soil, the soils named in ``ground/soils``), ``rover/chassis``,
  ``rover/<link>`` and ``rover/<wheel>`` (their MJCF's visual geoms, moving), ``forces`` (soil
  force on each wheel incl. the normal load, 1 cm per N), ``contact_patches`` (each wheel's
  contact, in its soil's colour) and ``trajectory`` (the chassis path, logged once).
* ``/signals/<quantity>`` — one plot per quantity with a line per wheel (slip ratio, slip
  angle [deg], load [N], Fx, Fy [N], Mz [N·m], sinkage [mm], motor torque [N·m]), and
  ``/signals/body/*`` (speed, yaw, side slip in the horizon frame).

Recordings are content-deterministic: fixed recording id from the run configuration, no
wall-clock timelines or properties (two identical runs give identical record batches).
"""

from __future__ import annotations

import ipaddress
import json
import os
import socket
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np

from ._io import atomic_path, check_output_path
from .errors import MoonrakerError, check_range

WHEELS = ("wheel_fl", "wheel_rl", "wheel_rr", "wheel_fr")
COLORS = [(230, 70, 60), (240, 170, 30), (90, 180, 90), (60, 150, 230), (170, 90, 200), (60, 190, 190),
          (200, 120, 160), (130, 130, 60)]  # a colour per wheel (cycled beyond eight)
SIGNALS = {  # entity name -> (record column, scale, unit label)
    "slip_ratio": ("slip", 1.0, "1"),
    "slip_angle_deg": ("slip_angle_rad", 180.0 / np.pi, "deg"),
    "load_N": ("load_N", 1.0, "N"),
    "Fx_N": ("Fx_N", 1.0, "N"),
    "Fy_N": ("Fy_N", 1.0, "N"),
    "Mz_Nm": ("Mz_Nm", 1.0, "N m"),
    "sinkage_mm": ("sinkage_m", 1e3, "mm"),
    "torque_Nm": ("torque_Nm", 1.0, "N m"),
}
FORCE_SCALE = 0.01  # [m per N] for the arrows
SOIL_COLORS = [(200, 180, 140), (140, 100, 60), (110, 130, 150), (170, 130, 170), (120, 160, 110), (210, 150, 100)]
MESH_NODES = 256  # a grid is drawn with at most this many nodes a side


def _rr():
    """rerun and its blueprint module, imported on first use: rerun is heavy to import, and only
    a recording or its reading needs it (not ``replay``, which starts the viewer binary)."""
    try:
        import rerun as rr
        import rerun.blueprint as rrb
    except ImportError as e:  # pragma: no cover - rerun-sdk is a dependency
        raise MoonrakerError(f"rerun-sdk is needed for recordings ({e})") from None
    return rr, rrb


def blueprint():
    _, rrb = _rr()
    plots = [rrb.TimeSeriesView(origin=f"/signals/{q}", name=q) for q in SIGNALS]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="/world", name="rover on the slope"),
                         rrb.TimeSeriesView(origin="/signals/body", name="body"), row_shares=[3, 1]),
            rrb.Grid(*plots, grid_columns=2), column_shares=[3, 2]),
        collapse_panels=True)


def _xyzw(q):
    return np.ascontiguousarray(q[..., [1, 2, 3, 0]], dtype=np.float32)


def write_recording(res, path) -> Path:
    """Write the run ``res`` (a :class:`moonraker_mj.sim.RunResult`) to ``path`` (.rrd)."""
    rr, _ = _rr()
    path = Path(path)
    if path.suffix != ".rrd":
        raise MoonrakerError(f"--rrd {path}: the file name must end in .rrd")
    if len(res.data) == 0:
        raise MoonrakerError("the run has no samples to record")
    check_output_path(path, (".rrd",), "--rrd")
    cfg_key = json.dumps(res.meta.get("config", {}), sort_keys=True, default=str)
    rid = uuid.uuid5(uuid.NAMESPACE_URL, f"moonraker_mj/{cfg_key}")
    with atomic_path(path, suffix=".rrd") as tmp:
        rec = rr.RecordingStream("moonraker_mj", recording_id=rid, send_properties=False)
        rec.set_log_time_enabled(False)
        rec.save(str(tmp), default_blueprint=blueprint())
        try:
            _log_run(rr, rec, res)
        finally:
            rec.disconnect()  # writes the footer
    return path


def _log_run(rr, rec, res):
    """Log the scene, the moving poses, the wheel forces and contact patches, the signals and the
    summary of ``res``."""
    from .sim import down_slope  # heavy (numba, MuJoCo: 1.5 s), which `moonraker replay` does not need
    from .sim.metrics import horizon_path, horizon_slope_deg

    c = res.column
    t = c("time_s")
    tc = [rr.TimeColumn("sim_time", duration=np.round(t * 1e9).astype(np.int64).astype("timedelta64[ns]"))]
    names = wheel_names(res)
    colors = [COLORS[i % len(COLORS)] for i in range(len(names))]
    S = "/world/slope"
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(S, rr.Transform3D(rotation_axis_angle=rr.RotationAxisAngle(axis=(1, 0, 0),
                                                                      radians=float(np.radians(res.config.slope_deg)))),
            static=True)
    _log_ground(rr, rec, res, S)
    _log_rover(rr, rec, res, S, tc, names, colors)
    _log_contacts(rr, rec, res, S, tc, colors)
    pos = np.column_stack([c("x_m"), c("y_m"), c("z_m")]).astype(np.float32)
    rec.log(f"{S}/trajectory", rr.LineStrips3D([pos], colors=[(250, 220, 40)], radii=0.004), static=True)
    n, k = len(t), len(names)
    for name, (col, scale, _unit) in SIGNALS.items():
        e = f"/signals/{name}"
        rec.log(e, rr.SeriesLines(names=list(names), colors=colors, widths=1.5), static=True)
        vals = np.column_stack([res.wheel(col, i) for i in range(1, k + 1)]) * scale
        rec.send_columns(e, indexes=tc, columns=rr.Scalars.columns(scalars=vals.reshape(-1)).partition([k] * n))
    _, yh, _ = horizon_path(res)
    body = {"speed_m_s": np.hypot(c("vx_m_s"), c("vy_m_s")), "yaw_deg": np.degrees(np.unwrap(c("yaw_rad"))),
            "side_slip_m": down_slope(res.config, horizon_slope_deg(res)) * (yh[0] - yh)}
    for name, v in body.items():
        rec.log(f"/signals/body/{name}", rr.SeriesLines(names=[name], widths=1.5), static=True)
        rec.send_columns(f"/signals/body/{name}", indexes=tc, columns=rr.Scalars.columns(scalars=v))
    timing = ("wall_s", "rtf")  # not part of the run's content: keeps recordings of one run identical
    summary = {k: v for k, v in res.summary.items() if k not in timing}
    rec.log("/run", rr.TextDocument(json.dumps(summary, indent=1, default=str), media_type="text/plain"),
            static=True)


def wheel_names(res) -> list[str]:
    """The run's wheels by name, in its numbering (Moonraker's four when the metadata has none)."""
    names = res.meta.get("wheel_names")
    return [names[k] for k in sorted(names, key=int)] if names else list(WHEELS)


def _log_ground(rr, rec, res, S):
    """The ground: a grid as a mesh, the plane as a sheet under the path; coloured by soil (a soil
    map's regions, each soil its colour), the plane without one in sand colour."""
    from .sim import load_soil_map, parse_ground, uniform_soil  # heavy, as in _log_run

    cfg = res.config
    ground = parse_ground(cfg.terrain, cfg.terrain_size)
    soil_map = load_soil_map(cfg.soil_map, cfg.soil) if cfg.soil_map else uniform_soil(cfg.soil)
    if ground.is_plane and soil_map.is_uniform:
        x, y = res.column("x_m"), res.column("y_m")
        lo = np.array([min(x.min(), -0.5) - 0.5, min(y.min(), -0.5) - 0.5])
        hi = np.array([max(x.max(), 0.5) + 0.5, max(y.max(), 0.5) + 0.5])
        rec.log(f"{S}/ground", rr.Boxes3D(half_sizes=[[*(0.5 * (hi - lo)), 0.005]], centers=[[*(0.5 * (hi + lo)), -0.005]],
                                          colors=[SOIL_COLORS[0]], fill_mode="solid"), static=True)
        return
    if ground.is_plane:
        x, y = res.column("x_m"), res.column("y_m")
        gx = np.linspace(min(x.min(), soil_map.origin[0]) - 0.5, max(x.max(), 0.5) + 0.5, 121)
        gy = np.linspace(min(y.min(), -0.5) - 0.5, max(y.max(), 0.5) + 0.5, 81)
        z = np.zeros((len(gy), len(gx)))
    else:
        step = max(1, int(np.ceil(max(ground.shape) / MESH_NODES)))
        gx, gy = (a[::step] for a in ground.axes())
        z = ground.elevation[::step, ::step]
    X, Y = np.meshgrid(gx, gy)
    codes = soil_map.soil_at(X.ravel(), Y.ravel())
    colors = np.array([SOIL_COLORS[k % len(SOIL_COLORS)] for k in range(len(soil_map.soils))], dtype=np.uint8)[codes]
    ny, nx = z.shape
    i = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    tri = np.concatenate([np.column_stack([i, i + 1, i + nx + 1]), np.column_stack([i, i + nx + 1, i + nx])])
    rec.log(f"{S}/ground", rr.Mesh3D(vertex_positions=np.column_stack([X.ravel(), Y.ravel(), z.ravel()]).astype(np.float32),
                                     triangle_indices=tri.astype(np.uint32), vertex_colors=colors), static=True)
    rec.log(f"{S}/ground/soils", rr.TextDocument("\n".join(f"{k}: {n}" for k, n in enumerate(soil_map.names())),
                                                 media_type="text/plain"), static=True)


def _log_rover(rr, rec, res, S, tc, names, colors):
    """The rover's bodies (its MJCF's visual geoms, drawn once) and their poses over time."""
    drawing = res.meta.get("drawing") or {"chassis": [{"type": "box", "size": [0.20, 0.18, 0.06], "pos": [0, 0, 0],
                                                        "quat": [1, 0, 0, 0], "rgba": [0.82, 0.82, 0.84, 1]}]}
    c = res.column
    poses = {"chassis": (np.column_stack([c("x_m"), c("y_m"), c("z_m")]), np.column_stack([c(k) for k in ("qw", "qx", "qy", "qz")]))}
    for i, w in enumerate(names, start=1):
        poses[w] = (np.column_stack([res.wheel(k, i) for k in ("px_m", "py_m", "pz_m")]),
                    np.column_stack([res.wheel(k, i) for k in ("pqw", "pqx", "pqy", "pqz")]))
    for body in drawing:
        if body not in poses and f"{body}_px_m" in res.columns:
            poses[body] = (np.column_stack([c(f"{body}_{k}") for k in ("px_m", "py_m", "pz_m")]),
                           np.column_stack([c(f"{body}_{k}") for k in ("pqw", "pqx", "pqy", "pqz")]))
    tint = dict(zip(names, colors))
    for body, (p, q) in poses.items():
        _log_primitives(rr, rec, f"{S}/rover/{body}", drawing.get(body, []), tint.get(body))
        rec.send_columns(f"{S}/rover/{body}", indexes=tc,
                         columns=rr.Transform3D.columns(translation=p.astype(np.float32), quaternion=_xyzw(q)))


def _log_primitives(rr, rec, entity, prims, tint=None):
    """A body's visual geoms under ``entity``/boxes, /cylinders, /capsules, /spheres (static);
    a wheel in its plot colour."""
    def rgba(pr):
        return tint or tuple(int(255 * v) for v in pr["rgba"][:3])

    by = {k: [pr for pr in prims if pr["type"] == k] for k in ("box", "cylinder", "capsule", "sphere", "ellipsoid")}
    if by["box"]:
        rec.log(f"{entity}/boxes", rr.Boxes3D(half_sizes=[pr["size"] for pr in by["box"]], centers=[pr["pos"] for pr in by["box"]],
                                              quaternions=[_xyzw(np.array(pr["quat"])) for pr in by["box"]],
                                              colors=[rgba(pr) for pr in by["box"]], fill_mode="solid"), static=True)
    if by["cylinder"]:
        cy = by["cylinder"]
        rec.log(f"{entity}/cylinders", rr.Cylinders3D(lengths=[2 * pr["size"][1] for pr in cy], radii=[pr["size"][0] for pr in cy],
                                                      centers=[pr["pos"] for pr in cy],
                                                      quaternions=[_xyzw(np.array(pr["quat"])) for pr in cy],
                                                      colors=[rgba(pr) for pr in cy], fill_mode="solid"), static=True)
    if by["capsule"]:
        ca = by["capsule"]
        # MuJoCo's capsule is centred on its position along its z; Rerun's starts at its translation
        starts = [np.array(pr["pos"]) - _rotate(pr["quat"], [0.0, 0.0, pr["size"][1]]) for pr in ca]
        rec.log(f"{entity}/capsules", rr.Capsules3D(lengths=[2 * pr["size"][1] for pr in ca], radii=[pr["size"][0] for pr in ca],
                                                    translations=starts, quaternions=[_xyzw(np.array(pr["quat"])) for pr in ca],
                                                    colors=[rgba(pr) for pr in ca], fill_mode="solid"), static=True)
    spheres = by["sphere"] + by["ellipsoid"]
    if spheres:
        rec.log(f"{entity}/spheres", rr.Ellipsoids3D(
            half_sizes=[[pr["size"][0]] * 3 if pr["type"] == "sphere" else pr["size"] for pr in spheres],
            centers=[pr["pos"] for pr in spheres], colors=[rgba(pr) for pr in spheres], fill_mode="solid"), static=True)


def _rotate(q, v):
    """v rotated by the quaternion(s) q (wxyz; one, or rows)."""
    q = np.asarray(q, float)
    w, u = q[..., :1], q[..., 1:]
    v = np.broadcast_to(np.asarray(v, float), u.shape)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def _log_contacts(rr, rec, res, S, tc, colors):
    """Each wheel's soil force (Fx x_c + Fy y_c + W n at its centre, 1 cm per N) and its contact
    patch: a sheet at the contact point in the ground's plane under it, b wide and as long as the
    chord of the sunk rim, 2 √(2 r h − h²) (front and rear taken alike), in the soil's colour."""
    meta = res.meta.get("wheels") or [{"radius_m": 0.09, "width_m": 0.08, "axis": [0.0, 1.0, 0.0]}] * 4
    n, k = len(res.column("time_s")), len(meta)
    origins = np.zeros((n, k, 3), dtype=np.float32)
    force = np.zeros((n, k, 3), dtype=np.float32)
    centres, halves = np.zeros((n, k, 3), dtype=np.float32), np.zeros((n, k, 3), dtype=np.float32)
    quats = np.zeros((n, k, 4), dtype=np.float32)
    soil_col = np.zeros((n, k, 4), dtype=np.uint8)
    for i, wm in enumerate(meta, start=1):
        w = lambda q: res.wheel(q, i)  # noqa: E731
        nrm = np.column_stack([w("normal_x"), w("normal_y"), w("normal_z")])
        axle = _rotate(np.column_stack([w(f"pq{a}") for a in "wxyz"]), wm["axis"])
        xc = np.cross(axle, nrm)
        xc /= np.maximum(np.linalg.norm(xc, axis=1, keepdims=True), 1e-9)
        yc = np.cross(nrm, xc)
        load = w("load_N")
        origins[:, i - 1] = np.column_stack([w("px_m"), w("py_m"), w("pz_m")])
        force[:, i - 1] = w("Fx_N")[:, None] * xc + w("Fy_N")[:, None] * yc + load[:, None] * nrm
        r, h = wm["radius_m"], np.clip(w("sinkage_m"), 0.0, wm["radius_m"])
        half = np.where(load > 0, np.sqrt(np.maximum(2 * r * h - h * h, 0.0)), 0.0)
        centres[:, i - 1] = np.column_stack([w("contact_x_m"), w("contact_y_m"), w("contact_z_m")])
        halves[:, i - 1] = np.column_stack([half, np.where(load > 0, wm["width_m"] / 2, 0.0), np.full(n, 0.002)])
        quats[:, i - 1] = _frame_quat_xyzw(xc, yc, nrm)
        soil_col[:, i - 1, :3] = np.array(SOIL_COLORS)[w("soil").astype(int) % len(SOIL_COLORS)]
        soil_col[:, i - 1, 3] = 255
    rec.log(f"{S}/forces", rr.Arrows3D.from_fields(colors=colors, radii=0.004), static=True)
    rec.send_columns(f"{S}/forces", indexes=tc, columns=rr.Arrows3D.columns(
        origins=origins.reshape(-1, 3), vectors=(FORCE_SCALE * force).reshape(-1, 3)).partition([k] * n))
    rec.log(f"{S}/contact_patches", rr.Boxes3D.from_fields(fill_mode="solid"), static=True)
    rec.send_columns(f"{S}/contact_patches", indexes=tc, columns=rr.Boxes3D.columns(
        centers=centres.reshape(-1, 3), half_sizes=halves.reshape(-1, 3), quaternions=quats.reshape(-1, 4),
        colors=soil_col.reshape(-1, 4)).partition([k] * n))


def _frame_quat_xyzw(x, y, z) -> np.ndarray:
    """Quaternions (xyzw, for Rerun) of the rotations whose columns are x, y, z (each (n, 3), orthonormal)."""
    m00, m10, m20 = x.T
    m01, m11, m21 = y.T
    m02, m12, m22 = z.T
    w = 0.5 * np.sqrt(np.maximum(0.0, 1.0 + m00 + m11 + m22))
    qx = 0.5 * np.sqrt(np.maximum(0.0, 1.0 + m00 - m11 - m22)) * np.where(m21 - m12 < 0, -1.0, 1.0)
    qy = 0.5 * np.sqrt(np.maximum(0.0, 1.0 - m00 + m11 - m22)) * np.where(m02 - m20 < 0, -1.0, 1.0)
    qz = 0.5 * np.sqrt(np.maximum(0.0, 1.0 - m00 - m11 + m22)) * np.where(m10 - m01 < 0, -1.0, 1.0)
    return np.column_stack([qx, qy, qz, w])


# --- reading back (tests, tools) ------------------------------------------------------------
def read_entity_paths(path) -> list[str]:
    """The entity paths a recording holds, sorted."""
    from rerun.chunk import RrdReader  # heavy (rerun): only where a recording is read back

    return sorted(str(p) for p in RrdReader(str(path)).store().schema().entity_paths())


def read_series(path, entity, timeline="sim_time", component="Scalars:scalars"):
    """(times [s], values) of a time series in a recording; values (N,) or (N, k)."""
    import pyarrow as pa  # heavy (pyarrow, rerun): only where a recording is read back
    from rerun.chunk import RrdReader

    src = RrdReader(str(path)).store().stream()
    ts, vs = [], []
    for ch in src.filter(content=entity, is_static=False, components=component):
        if str(ch.entity_path) != entity:
            continue
        rb = ch.to_record_batch()
        ts.append(rb.column(timeline).cast(pa.int64()).to_numpy())
        col = rb.column(component)
        vals = col.flatten()
        dims = []
        while pa.types.is_fixed_size_list(vals.type):
            dims.append(vals.type.list_size)
            vals = vals.flatten()
        vs.append(vals.to_numpy(zero_copy_only=False).reshape(len(col), -1, *dims))
    if not ts:
        raise MoonrakerError(f"{path}: no time series {entity!r}")
    t, v = np.concatenate(ts), np.concatenate(vs)
    o = np.argsort(t, kind="stable")
    v = v[o]
    return t[o] * 1e-9, (v[:, 0] if v.shape[1:] == (1,) else v)


# --- replay -----------------------------------------------------------------------------
def _viewer_exe() -> str:
    try:
        import rerun_cli  # the viewer binary's package, looked for only when a replay starts it
    except ImportError as e:  # pragma: no cover
        raise MoonrakerError(f"the Rerun viewer is not installed ({e})") from None
    exe = Path(rerun_cli.__file__).parent / "rerun"
    if not exe.exists():  # pragma: no cover
        raise MoonrakerError(f"the Rerun viewer binary is missing ({exe})")
    return str(exe)


def has_display() -> bool:
    if not sys.platform.startswith("linux"):
        return True
    return any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


RRD_MAGIC = b"RRF2"  # the FourCC a recording starts with (12-byte header) in the pinned rerun-sdk 0.41


def check_recording(path) -> Path:
    """``path`` as a Path if it is a file that starts like a Rerun recording, else raise."""
    path = Path(path)
    if path.is_dir():
        raise MoonrakerError(f"{path} is a folder, not a recording; give an .rrd file")
    if not path.is_file():
        raise MoonrakerError(f"no such recording: {path}")
    if path.suffix != ".rrd":
        raise MoonrakerError(f"{path} is not a Rerun recording (.rrd)")
    with open(path, "rb") as f:
        head = f.read(12)
    if head[:3] == b"RRF" and head[:4] != RRD_MAGIC:
        raise MoonrakerError(f"{path} is a recording of an older Rerun (header {head[:4].decode(errors='replace')}) "
                             f"that this viewer cannot read; record it again with `moonraker run --rrd`")
    if len(head) < 12 or head[:4] != RRD_MAGIC:
        what = ("empty file" if not head else "truncated header" if head[:4] == RRD_MAGIC
                else f"starts with {head[:4]!r}, not {RRD_MAGIC!r}")
        raise MoonrakerError(f"{path} is not a Rerun recording ({what})")
    return path


def check_serve_args(bind, web_port, grpc_port) -> None:
    """One-line errors for what the Rerun server would refuse (with its usage text) or fail on."""
    for flag, port in (("--web-port", web_port), ("--port", grpc_port)):
        if isinstance(port, bool) or not isinstance(port, int):
            raise MoonrakerError(f"{flag} = {port!r} must be an integer port in [1, 65535]")
        check_range(flag, port, 1, 65535)
    if web_port == grpc_port:
        raise MoonrakerError(f"--web-port and --port are both {web_port}; the web viewer and the data need two ports")
    try:
        addr = ipaddress.ip_address(bind)
    except ValueError:
        raise MoonrakerError(f"--bind {bind!r} is not an IP address (e.g. 127.0.0.1, 0.0.0.0 or ::1)") from None
    family = socket.AF_INET6 if addr.version == 6 else socket.AF_INET
    for flag, port in (("--web-port", web_port), ("--port", grpc_port)):
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server does
            try:
                s.bind((str(addr), port))
            except OSError as e:
                raise MoonrakerError(f"--bind {bind} {flag} {port}: cannot serve there ({e.strerror or e})") from None


def replay_command(path, *, web=False, bind="127.0.0.1", web_port=9090, grpc_port=9876) -> list[str]:
    path = check_recording(path)
    if web:
        check_serve_args(bind, web_port, grpc_port)
    exe = _viewer_exe()
    if web:
        return [exe, "--serve-web", "--bind", bind, "--web-viewer-port", str(web_port), "--port", str(grpc_port),
                str(path)]
    if not has_display():
        raise MoonrakerError("no display (DISPLAY/WAYLAND_DISPLAY unset) for the native viewer; use "
                             "`moonraker replay --web FILE.rrd` and open the printed URL, or copy the file to a "
                             "machine with a display")
    return [exe, str(path)]


def replay(path, *, web=False, bind="127.0.0.1", web_port=9090, grpc_port=9876) -> int:
    cmd = replay_command(path, web=web, bind=bind, web_port=web_port, grpc_port=grpc_port)
    if web:
        host = f"[{bind}]" if ":" in bind else bind
        quoted = host.replace("[", "%5B").replace("]", "%5D")
        url = f"http://{host}:{web_port}/?url=rerun%2Bhttp%3A%2F%2F{quoted}%3A{grpc_port}%2Fproxy"
        print(f"serving the web viewer: open {url}  (Ctrl-C to stop; from another machine: ssh -L {web_port}:"
              f"localhost:{web_port} -L {grpc_port}:localhost:{grpc_port} HOST)", file=sys.stderr)
    try:
        rc = subprocess.run(cmd).returncode
    except KeyboardInterrupt:
        return 0
    if rc not in (0, 130):
        if web:
            raise MoonrakerError(f"the web viewer server exited with code {rc} (its messages are above; a port "
                                 f"taken meanwhile? try other --web-port/--port)")
        raise MoonrakerError(f"the viewer exited with code {rc} (no usable display or GPU?); try --web")
    return 0
