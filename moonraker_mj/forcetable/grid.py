"""Force-table grids: slip ratio × slip angle × vertical load, graded near s = 0, β = 0.

Only β ≥ 0 is stored (Fx, Fz, My are even in β; Fy, Mx, Mz odd: exact symmetries of the
model). The load axis spans what a rover of the chosen set meets on 0–30° slopes, with
load transfer, plus margin; it starts at W = 0 (a lifted wheel: no force).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MoonrakerError
from ..parameters import load_wheel

MAX_SLOPE_DESIGN = math.radians(30.0)


def graded_axis(lo: float, hi: float, n: int, a: float, *, center: float = 0.0) -> np.ndarray:
    """n nodes on [lo, hi], denser near ``center``: x = c + L·sinh(a u)/sinh(a), u uniform.

    a → 0 gives uniform spacing; larger a concentrates nodes near the centre. The two
    sides of the centre are graded separately so that the centre is always a node.
    """
    if n < 2 or not hi > lo:
        raise MoonrakerError(f"graded axis needs n ≥ 2 and hi > lo (got n={n}, [{lo}, {hi}])")

    def side(length, m):
        u = np.linspace(0.0, 1.0, m)
        return length * (np.sinh(a * u) / math.sinh(a) if a > 1e-9 else u)

    if center <= lo:
        x = lo + side(hi - lo, n)
    elif center >= hi:
        x = hi - side(hi - lo, n)[::-1]
    else:
        frac = (center - lo) / (hi - lo)
        n_lo = max(2, int(round(frac * (n - 1))) + 1)
        n_hi = max(2, n - n_lo + 1)
        left = center - side(center - lo, n_lo)[::-1]
        right = center + side(hi - center, n_hi)
        x = np.concatenate([left, right[1:]])
    x[0], x[-1] = lo, hi
    return x


def rover_load_range(rover, gravity: float, max_slope: float = MAX_SLOPE_DESIGN, margin: float = 1.6):
    """(W_nominal, W_max) [N] for a rover set of Moonraker's geometry (its masses and four wheel
    positions) on slopes up to ``max_slope`` [rad]: :func:`wheel_load_range` with the centre of
    mass from the set (main body at the origin, the wheels' masses at their centres)."""
    v = rover.values
    m = v.total_mass
    pos = np.asarray(v.wheel_positions)
    r = _wheel_radius(rover)
    z_cg = (4 * v.wheel_mass * pos[:, 2].mean()) / m  # body origin at 0
    h_cg = -(pos[:, 2].mean() - r) + z_cg  # centre of mass above the ground
    nominal, w_max = wheel_load_range(m, pos, h_cg, gravity, max_slope, margin)
    return nominal, float(w_max.max())


def wheel_load_range(m, pos, h_cg, gravity: float, max_slope: float = MAX_SLOPE_DESIGN, margin: float = 1.6):
    """(W_nominal, W_max per wheel) [N] for a rover of mass m [kg], wheel centres ``pos`` (n, 3)
    [m] in its body frame, centre of mass h_cg [m] above the ground, on slopes up to ``max_slope``.

    Quasi-static per-wheel load with load transfer, for the worst heading: a plane-fit load
    distribution over the n wheels, W_i = m g [cos α/n + h sin α (a_x x_i/Σx² + a_y y_i/Σy²)]
    (x, y from the wheels' centroid) with the downhill direction (a_x, a_y) in the body frame,
    maximised over headings; times ``margin`` for dynamic load changes (start-up, pitching).
    A rocker-bogie spreads its load otherwise; the margin covers it and clipped lookups are
    counted and said (``clipped_lookups``).
    """
    pos = np.asarray(pos, float)
    n = len(pos)
    x, y = pos[:, 0] - pos[:, 0].mean(), pos[:, 1] - pos[:, 1].mean()
    sx, sy = np.sum(x * x), np.sum(y * y)
    sx, sy = (sx if sx > 0 else 1.0), (sy if sy > 0 else 1.0)  # wheels on one axle or one track: no transfer that way
    psi = np.linspace(0, 2 * np.pi, 361)
    w_max = np.zeros(n)
    for alpha in np.linspace(0, max_slope, 31):
        share = math.cos(alpha) / n + h_cg * math.sin(alpha) * (
            np.cos(psi)[:, None] * x[None, :] / sx + np.sin(psi)[:, None] * y[None, :] / sy)
        w_max = np.maximum(w_max, share.max(axis=0))
    nominal = m * gravity / n
    return nominal, margin * m * gravity * w_max


def _wheel_radius(rover):
    return load_wheel(rover.values.wheel_set).values.r


@dataclass(frozen=True)
class TableGrid:
    """Axes of a force table (SI): slip ratio [-], slip angle |β| [rad], load W [N]."""

    slip_ratio: np.ndarray
    slip_angle_rad: np.ndarray
    load_N: np.ndarray

    def __post_init__(self):
        for name, ax in self.axes().items():
            ax = np.asarray(ax, dtype=float)
            if ax.ndim != 1 or ax.size < 2 or not np.all(np.isfinite(ax)) or np.any(np.diff(ax) <= 0):
                raise MoonrakerError(f"table axis {name} must be a strictly increasing finite 1-D array")
        if self.slip_ratio[0] < -1 or self.slip_ratio[-1] > 1:
            raise MoonrakerError("table axis slip_ratio must lie in [-1, 1]")
        if self.slip_angle_rad[0] != 0.0 or self.slip_angle_rad[-1] > math.pi / 2 + 1e-12:
            raise MoonrakerError("table axis slip_angle_rad must start at 0 and end at ≤ π/2 (β ≥ 0 is stored)")
        if self.load_N[0] < 0:
            raise MoonrakerError("table axis load_N must be ≥ 0")

    def axes(self) -> dict:
        return {"slip_ratio": self.slip_ratio, "slip_angle_rad": self.slip_angle_rad, "load_N": self.load_N}

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.slip_ratio.size, self.slip_angle_rad.size, self.load_N.size)

    @property
    def points(self) -> int:
        return int(np.prod(self.shape))

    def to_json(self) -> dict:
        return {
            "slip_ratio": {"unit": "1", "values": self.slip_ratio.tolist()},
            "slip_angle": {"unit": "rad", "values": self.slip_angle_rad.tolist(), "stored": "beta >= 0"},
            "load": {"unit": "N", "values": self.load_N.tolist()},
        }

    @classmethod
    def default(cls, w_max: float, *, n_s: int = 49, n_beta: int = 31, n_load: int = 17) -> "TableGrid":
        """The default grid: s ∈ [−1, 1], β ∈ [0, 90°], W ∈ [0, w_max], graded.

        Node counts and grading were chosen from the measured interpolation error
        (``scripts/bench.py``, docs/model.md, "Force tables"): under 1 % of the load on the
        traverse region for every output.
        """
        s = graded_axis(-1.0, 1.0, n_s, 2.2)
        beta = graded_axis(0.0, math.pi / 2, n_beta, 2.6)
        load = np.concatenate([[0.0], np.linspace(0.1 * w_max, w_max, n_load - 1)])
        return cls(s, beta, load)
