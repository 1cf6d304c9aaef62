"""A run's summary metrics, in the horizon frame: distance, side slip, drift angle, slip, loads.

On the plane the world frame is the horizon frame. Over a grid (:mod:`moonraker_mj.sim.ground`)
the chassis path is first expressed in the ground's reference plane (x_h, y_h, z_h), so that a
ramp of α under vertical gravity is measured as the tilted plane of α is. Side slip is the
down-slope displacement (along −y_h, or +y_h where the slope is negative), the drift angle the
angle of the travel direction below x_h, the thesis's error metric side slip / distance.
"""

from __future__ import annotations

import math

import numpy as np

from ..parameters import outside_domain_of
from . import loop as L
from .coupling import WS_E


def horizon_slope_deg(res) -> float:
    """The slope α of the horizon frame under gravity [deg]: the true slope (with its offset) on the
    plane; over a grid the tilt of y_h against the level, from the run's gravity."""
    cfg = res.config
    meta = getattr(res, "meta", {})  # a run's result, or anything with its config and columns
    if meta.get("horizon_frame") is None:
        return cfg.slope_deg + cfg.slope_offset_deg
    return meta["horizon_slope_deg"]


def down_slope(cfg, slope_deg: float | None = None) -> float:
    """+1 where y_h points up-slope (α ≥ 0, the true slope with its offset, or ``slope_deg``), −1 on
    a negative slope, whose up-slope side is −y_h: side slip is down-slope displacement on either."""
    a = cfg.slope_deg + cfg.slope_offset_deg if slope_deg is None else slope_deg
    return 1.0 if a >= 0.0 else -1.0


def horizon_path(res) -> tuple:
    """(x_h, y_h, z_h) of the chassis [m]: the recorded positions, in the horizon frame over a grid."""
    x, y, z = res.column("x_m"), res.column("y_m"), res.column("z_m")
    H = getattr(res, "meta", {}).get("horizon_frame")
    if H is None:
        return x, y, z
    p = np.column_stack([x, y, z]) @ np.asarray(H).T
    return p[:, 0], p[:, 1], p[:, 2]


def side_slip_at(res, distance: float) -> float:
    """Down-slope side slip [m] of a run when it has progressed ``distance`` along x_h (linear
    between samples); NaN for a run that did not get that far."""
    x, y, _ = horizon_path(res)
    prog = np.abs(x - x[0])
    if prog[-1] < distance - 1e-3:
        return float("nan")
    return float(-down_slope(res.config, horizon_slope_deg(res)) * (np.interp(distance, prog, y) - y[0]))


def beyond_fitted_domain(res, soils, rover, wheels=()) -> list[str]:
    """Where a run took a fitted soil, wheel or rover set beyond the range of the data it was
    fitted on (:func:`moonraker_mj.parameters.outside_domain_of`): the wheels' recorded slip, slip
    angle and load (wheels in contact; a quantity only where at least 1 % of the samples lie
    beyond, not the start's transient alone), the true slope and the commanded speed. Empty for
    literature sets."""
    cfg = res.config
    sets = [s for s in (*soils, *wheels, rover) if s is not None and s.meta.fit.get("domain")]
    if not sets:
        return []
    out = []
    if len(res.data):
        wheels_i = range(1, res.n_wheels + 1)
        load = np.concatenate([res.wheel("load_N", i) for i in wheels_i])
        touch = load > 0.0
        out += outside_domain_of(
            sets, min_share=0.01, load=load[touch],
            slip_ratio=np.concatenate([res.wheel("slip", i) for i in wheels_i])[touch],
            slip_angle=np.concatenate([res.wheel("slip_angle_rad", i) for i in wheels_i])[touch])
    return out + outside_domain_of(sets, slope=math.radians(horizon_slope_deg(res)), speed=cfg.speed)


def summarize(res, *, status: str, steps: int, wall_s: float, st: np.ndarray, ws: np.ndarray, mass: float) -> dict:
    """The summary of a run (``RunResult.summary``): what ran, how it ended, the traverse's metrics."""
    cfg = res.config
    n = res.n_wheels
    t = res.column("time_s")
    x, y, _ = horizon_path(res)
    yaw = np.unwrap(res.column("yaw_rad"))
    sim_s = steps * cfg.dt
    slope = horizon_slope_deg(res)
    sgn = down_slope(cfg, slope)
    out = {
        "slope_deg": cfg.slope_deg, "heading_deg": cfg.heading_deg, "speed_m_s": cfg.speed,
        # a setup calibration (moonraker diagnose): what the physics ran at
        "true_slope_deg": cfg.slope_deg + cfg.slope_offset_deg, "true_heading_deg": cfg.heading_deg + cfg.heading_offset_deg,
        "wheel_rate_scale": cfg.wheel_rate_scale,
        "duration_s": sim_s, "requested_duration_s": cfg.duration, "status": status,
        "input": cfg.input, "mode": "direct" if cfg.direct else "table",
        "wall_s": wall_s, "rtf": sim_s / wall_s if wall_s > 0 else float("inf"),
        "clipped_lookups": int(st[L.ST_CLIP]), "max_load_N": float(st[L.ST_MAXLOAD]),
        "energy_J": float(np.sum(ws[:, WS_E])),
        "turn_end_s": float(st[L.ST_TURN_END]) if cfg.turn != "none" else None,
        "energy_per_wheel_J": [float(e) for e in ws[:, WS_E]],
    }
    if len(t) < 2:
        out.update({"distance_m": 0.0, "side_slip_m": 0.0, "drift_angle_deg": 0.0, "side_slip_ratio": 0.0,
                    "mean_slip": float("nan"), "mean_slip_angle_deg": float("nan")})
        return out
    dx, dy = x[-1] - x[0], sgn * (y[-1] - y[0])  # dy: toward up-slope
    dist = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    steady = t >= t[0] + 0.5 * (t[-1] - t[0])
    slips = np.stack([res.wheel("slip", i) for i in range(1, n + 1)], axis=1)
    betas = np.stack([res.wheel("slip_angle_rad", i) for i in range(1, n + 1)], axis=1)
    ts = t[steady]
    # steady drift from the velocity direction over the second half
    sx, sy = x[steady], y[steady]
    drift_steady = math.degrees(math.atan2(-sgn * (sy[-1] - sy[0]), sx[-1] - sx[0])) if len(ts) > 1 else float("nan")
    yaw_rate = float(np.polyfit(ts, np.degrees(yaw[steady]), 1)[0]) if len(ts) > 2 else 0.0
    out.update({
        "distance_m": dist,
        "displacement_x_m": float(dx),
        "side_slip_m": float(-dy),
        "drift_angle_deg": math.degrees(math.atan2(-dy, dx)),
        "steady_drift_angle_deg": drift_steady,
        "side_slip_ratio": float(-dy / dist) if dist > 0 else 0.0,
        "mean_slip": float(np.mean(slips[steady])),
        "mean_slip_per_wheel": [float(v) for v in np.mean(slips[steady], axis=0)],
        "mean_slip_angle_deg": float(np.degrees(np.mean(betas[steady]))),
        "slip_angle_std_deg": float(np.degrees(np.std(np.mean(betas[steady], axis=1)))),
        "final_heading_deg": float(np.degrees(yaw[-1])),
        "heading_creep_deg_s": yaw_rate,
        "mean_speed_m_s": dist / (t[-1] - t[0]) if t[-1] > t[0] else 0.0,
        "mean_total_load_N": float(np.mean(sum(res.wheel("load_N", i)[steady] for i in range(1, n + 1)))),
        "expected_total_load_N": mass * cfg.gravity * math.cos(math.radians(slope)),
    })
    return out
