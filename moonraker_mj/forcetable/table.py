"""Force tables: versioned, hash-checked artifacts with a vectorised (and compiled) lookup.

Files: ``<table_id>.npz`` (arrays only, loaded with ``allow_pickle=False``) and
``<table_id>.json`` (sidecar: model options, parameter sets and content hashes, gravity,
grid axes with units, code version, build time, measured interpolation error, and the
SHA-256 of the arrays). ``table_id`` is a content hash of everything that determines the
values, so ``forcetables/`` works as a cache keyed by it; loading verifies both hashes.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numba as nb
import numpy as np

from .._io import atomic_path, canonical_hash, write_json_atomic
from .._jitcache import step_jit
from ..errors import MoonrakerError
from .grid import TableGrid

FORMAT = "moonraker_mj.forcetable/1"
# outputs stored per grid point; Fy, Mx, Mz are odd in β (flipped for β < 0)
TABLE_OUTPUTS = ("Fx", "Fy", "Mx", "My", "Mz", "sinkage_m")
ODD_IN_BETA = ("Fy", "Mx", "Mz")
UNITS = {"Fx": "N", "Fy": "N", "Mx": "N*m", "My": "N*m", "Mz": "N*m", "sinkage_m": "m"}
T_FX, T_FY, T_MX, T_MY, T_MZ, T_H = range(len(TABLE_OUTPUTS))
ODD_MASK = np.array([name in ODD_IN_BETA for name in TABLE_OUTPUTS])


@step_jit
def _cell(ax, x):
    """(index i, fraction t, clamped) with ax[i] ≤ x ≤ ax[i+1]; x outside the axis is clamped.

    The bisection is ``np.searchsorted(ax, x, side="right") - 1`` written out: the same index, and
    numba compiles none of searchsorted's generic machinery into the simulation loop."""
    clamped = x < ax[0] or x > ax[-1]
    x = min(max(x, ax[0]), ax[-1])
    lo, hi = 0, ax.shape[0]
    while lo < hi:  # lo = the number of axis values ≤ x
        mid = (lo + hi) // 2
        if ax[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    i = min(max(lo - 1, 0), ax.shape[0] - 2)
    return i, (x - ax[i]) / (ax[i + 1] - ax[i]), clamped


@step_jit
def lookup_point(s_ax, b_ax, w_ax, vals, odd, s, beta, W, out):
    """Trilinear interpolation at (s, β, W); values outside the axes are clamped.

    Returns the number of clamped axes (0 when the query was inside the table).
    ``odd`` marks outputs that change sign with β. ``out`` receives the outputs.
    """
    i, ts, c1 = _cell(s_ax, s)
    j, tb, c2 = _cell(b_ax, abs(beta))
    k, tw, c3 = _cell(w_ax, W)
    clipped = int(c1) + int(c2) + int(c3)
    sg = -1.0 if beta < 0.0 else 1.0
    for c in range(vals.shape[3]):
        v = _trilinear(vals, i, j, k, ts, tb, tw, c)
        out[c] = sg * v if odd[c] else v
    return clipped


@step_jit
def lookup_output(s_ax, b_ax, w_ax, vals, odd, s, beta, W, c):
    """Output ``c`` alone of :func:`lookup_point` at (s, β, W), the same value to the bit: a sixth of
    its interpolation where a caller needs one output."""
    i, ts, _ = _cell(s_ax, s)
    j, tb, _ = _cell(b_ax, abs(beta))
    k, tw, _ = _cell(w_ax, W)
    v = _trilinear(vals, i, j, k, ts, tb, tw, c)
    return -v if odd[c] and beta < 0.0 else v


@step_jit
def _trilinear(vals, i, j, k, ts, tb, tw, c):
    """Output c interpolated in the cell (i, j, k) at the fractions (ts, tb, tw): along W, β, then s."""
    v00 = vals[i, j, k, c] * (1 - tw) + vals[i, j, k + 1, c] * tw
    v01 = vals[i, j + 1, k, c] * (1 - tw) + vals[i, j + 1, k + 1, c] * tw
    v10 = vals[i + 1, j, k, c] * (1 - tw) + vals[i + 1, j, k + 1, c] * tw
    v11 = vals[i + 1, j + 1, k, c] * (1 - tw) + vals[i + 1, j + 1, k + 1, c] * tw
    return (v00 * (1 - tb) + v01 * tb) * (1 - ts) + (v10 * (1 - tb) + v11 * tb) * ts


@nb.njit(cache=True)
def _lookup_many(s_ax, b_ax, w_ax, vals, odd, s, beta, W, out):
    n_clipped = 0
    for i in range(s.shape[0]):
        if lookup_point(s_ax, b_ax, w_ax, vals, odd, s[i], beta[i], W[i], out[i]) > 0:
            n_clipped += 1
    return n_clipped


@dataclass
class ForceTable:
    """Tabulated wheel–soil outputs over (s, |β|, W), with provenance.

    ``values[i, j, k, c]`` holds output ``TABLE_OUTPUTS[c]`` at slip ``s[i]``, slip angle
    ``β[j] ≥ 0`` and load ``W[k]``, soil on wheel, wheel frame, forward rolling.
    """

    grid: TableGrid
    values: np.ndarray
    meta: dict = field(default_factory=dict)
    clip_count: int = 0  # lookups that were clamped (with clip=True)

    @property
    def table_id(self) -> str:
        return self.meta["table_id"]

    @property
    def arrays(self):
        """(s axis, β axis, W axis, values, odd mask) for the compiled lookup."""
        g = self.grid
        return g.slip_ratio, g.slip_angle_rad, g.load_N, self.values, ODD_MASK

    def lookup(self, s, beta, W, *, clip=False) -> dict:
        """Outputs at (s, β [rad], W [N]); arrays broadcast. Raises outside the table
        unless ``clip=True``, in which case queries are clamped and counted."""
        s, beta, W = (np.asarray(a, dtype=float) for a in (s, beta, W))
        shape = np.broadcast_shapes(s.shape, beta.shape, W.shape)
        # new writable vectors: a read-only broadcast view would have numba compile the lookup again
        sf, bf, Wf = (np.array(np.broadcast_to(a, shape), order="C").reshape(-1) for a in (s, beta, W))
        if not (np.all(np.isfinite(sf)) and np.all(np.isfinite(bf)) and np.all(np.isfinite(Wf))):
            raise MoonrakerError("force-table lookup: s, beta and W must be finite")
        if not clip:
            g = self.grid
            for name, x, lo, hi in (
                ("slip ratio s", sf, g.slip_ratio[0], g.slip_ratio[-1]),
                ("|slip angle| [rad]", np.abs(bf), 0.0, g.slip_angle_rad[-1]),
                ("load W [N]", Wf, g.load_N[0], g.load_N[-1]),
            ):
                bad = (x < lo) | (x > hi)
                if np.any(bad):
                    raise MoonrakerError(
                        f"force-table lookup: {name} = {x[bad][0]:g} outside the table range [{lo:g}, {hi:g}] "
                        f"(table {self.table_id}); pass clip=True to clamp")
        out = np.empty((sf.size, len(TABLE_OUTPUTS)))
        self.clip_count += int(_lookup_many(*self.arrays, sf, bf, Wf, out))
        return {name: out[:, c].reshape(shape) for c, name in enumerate(TABLE_OUTPUTS)}

    # --- files --------------------------------------------------------------------------
    def data_hash(self) -> str:
        return _data_hash(self.grid, self.values)

    def save(self, directory, *, compressed=False) -> Path:
        """Write ``<id>.npz`` then ``<id>.json`` atomically; the sidecar marks completeness.
        ``compressed``: a zip-deflated npz (the tables the package ships; about 15 % smaller)."""
        directory = Path(directory)
        npz = directory / f"{self.table_id}.npz"
        write = np.savez_compressed if compressed else np.savez
        with atomic_path(npz, suffix=".npz") as tmp:
            with open(tmp, "wb") as f:
                write(f, values=self.values, **self.grid.axes())
        meta = dict(self.meta)
        meta["data_sha256"] = self.data_hash()
        write_json_atomic(directory / f"{self.table_id}.json", meta)
        self.meta = meta
        return npz

    @classmethod
    def load(cls, path) -> "ForceTable":
        """Load ``<id>.npz`` (or its ``.json``) and verify the id and the data hash."""
        path = Path(path)
        npz, side = path.with_suffix(".npz"), path.with_suffix(".json")
        if not npz.is_file() or not side.is_file():
            raise MoonrakerError(f"force table {npz.stem}: need both {npz.name} and {side.name} in {path.parent}")
        try:
            meta = json.loads(side.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise MoonrakerError(f"force table sidecar {side} is not valid JSON ({e}); rebuild the table") from None
        except OSError as e:  # unreadable (permissions, a folder of that name)
            raise MoonrakerError(f"force table sidecar {side} cannot be read ({e.strerror or e}); fix its "
                                 "permissions or rebuild it (moonraker table --rebuild)") from None
        if not isinstance(meta, dict):
            raise MoonrakerError(f"force table sidecar {side} is not a JSON object; rebuild the table")
        if meta.get("format") != FORMAT:
            raise MoonrakerError(f"force table {side}: format {meta.get('format')!r}, expected {FORMAT!r}; rebuild it")
        try:
            with np.load(npz, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("values", "slip_ratio", "slip_angle_rad", "load_N")}
        except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as e:
            raise MoonrakerError(f"force table {npz} is truncated or corrupt ({type(e).__name__}: {e}); "
                                 "rebuild it (moonraker table --rebuild)") from None
        grid = TableGrid(arrays["slip_ratio"], arrays["slip_angle_rad"], arrays["load_N"])
        values = arrays["values"]
        if values.shape != (*grid.shape, len(TABLE_OUTPUTS)) or values.dtype != np.float64:
            raise MoonrakerError(f"force table {npz}: values have shape {values.shape}, expected "
                                 f"{(*grid.shape, len(TABLE_OUTPUTS))}; rebuild it")
        if _data_hash(grid, values) != meta.get("data_sha256"):
            raise MoonrakerError(f"force table {npz}: data hash does not match its sidecar (modified or mixed "
                                 "files); rebuild it (moonraker table --rebuild)")
        if not isinstance(meta.get("spec"), dict):
            raise MoonrakerError(f"force table sidecar {side}: no \"spec\" object (what the table was built "
                                 "from); rebuild it (moonraker table --rebuild)")
        if table_id(meta["spec"]) != meta.get("table_id") or npz.stem != meta.get("table_id"):
            raise MoonrakerError(f"force table {npz}: id {meta.get('table_id')!r} does not match its content "
                                 f"or file name; rebuild it")
        return cls(grid, values, meta)


def _data_hash(grid: TableGrid, values: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in (grid.slip_ratio, grid.slip_angle_rad, grid.load_N, values):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def table_id(spec: dict) -> str:
    """Content hash of the table specification (what determines every value)."""
    return canonical_hash(spec, n=20)
