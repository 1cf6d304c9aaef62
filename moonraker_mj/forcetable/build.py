"""Building force tables, measuring their interpolation error, and the table cache."""

from __future__ import annotations

import hashlib
import math
import os
import threading
import time
from pathlib import Path

import numpy as np

from .. import __version__
from .._io import check_output_dir
from .._progress import Progress
from ..errors import SoilCannotCarry
from ..parameters import load_rover
from ..terramechanics import WheelSoilModel
from ..terramechanics.kernel import BOGGED
from ..terramechanics.model import MODEL_REVISION
from .grid import TableGrid, rover_load_range
from .packaged import packaged_table_path
from .table import FORMAT, TABLE_OUTPUTS, UNITS, ForceTable, table_id

# The region a slope traverse visits (measured on 0–30° traverses, docs/model.md, "Force tables"):
# the interpolation error is reported, and kept under 1 % of the load, on this region.
TRAVERSE_REGION = {"slip_ratio": (-0.4, 0.7), "slip_angle_deg": (-50.0, 50.0), "load_fraction": (0.25, 1.75)}


def default_table_dir() -> Path:
    """``$MOONRAKER_MJ_TABLES``, else the checkout's ``forcetables/``, else the user cache."""
    env = os.environ.get("MOONRAKER_MJ_TABLES")
    if env:
        return Path(env).expanduser()
    checkout = Path(__file__).resolve().parents[2] / "forcetables"
    if (checkout / "README.md").is_file():
        return checkout
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return cache / "moonraker_mj" / "forcetables"


NOT_PHYSICS = ("condition.py",)  # terramechanics modules that word results and compute nothing new


def physics_source_files() -> list[Path]:
    """The wheel–soil model's source files, sorted: every module of terramechanics but the
    wording of :data:`NOT_PHYSICS`."""
    here = Path(__file__).resolve().parents[1] / "terramechanics"
    return sorted(f for f in here.glob("*.py") if f.name not in NOT_PHYSICS)


def physics_source_hash() -> str:
    """SHA-256 (16 hex) of the wheel–soil model's source files: any change to the physics code
    gives new table ids, so a cached table can never outlive the code that made it."""
    h = hashlib.sha256()
    for f in physics_source_files():
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def table_spec(model: WheelSoilModel, grid: TableGrid) -> dict:
    """Everything that determines the table values (hashed into the table id)."""
    return {
        "format": FORMAT,
        "model_revision": MODEL_REVISION,
        "physics_source": physics_source_hash(),
        "options": dict(model.options),
        "soil": {"name": model.soil.name, "content_hash": model.soil.content_hash},
        "wheel": {"name": model.wheel.name, "content_hash": model.wheel.content_hash},
        "gravity_m_s2": model.gravity,
        "grid": grid.to_json(),
        "outputs": list(TABLE_OUTPUTS),
    }


_BUILD_LOCK = threading.RLock()  # one build at a time: the build is itself parallel, and numba's
# fallback threading layer (workqueue) must not be entered from two threads at once


def build_force_table(model: WheelSoilModel, grid: TableGrid, *, progress=True, nominal_load=None) -> ForceTable:
    """Evaluate the model on every grid node (vectorised, in chunks for the progress bar)."""
    with _BUILD_LOCK:
        return _build(model, grid, progress, nominal_load)


def _build(model, grid, progress, nominal_load):
    model.at_load(0.0, 0.0, grid.load_N[-1])  # load (or, the first time, compile) the kernel
    t0 = time.perf_counter()
    S, B, Wg = np.meshgrid(grid.slip_ratio, grid.slip_angle_rad, grid.load_N, indexing="ij")
    s, b, W = S.ravel(), B.ravel(), Wg.ravel()
    out = np.empty((s.size, len(TABLE_OUTPUTS)))
    chunks = np.array_split(np.arange(s.size), min(40, s.size))
    bar = Progress(s.size, f"force table {model.soil.name}/{model.wheel.name}", enabled=progress)
    for idx in chunks:
        r = model.at_load(s[idx], b[idx], W[idx])
        if np.any(r.status == BOGGED):
            k = idx[np.argmax(r.status == BOGGED)]
            raise SoilCannotCarry(
                f"load W = {W[k]:g} N (at s = {s[k]:g}, beta = {math.degrees(b[k]):g} deg) is beyond what soil "
                f"{model.soil.name!r} can carry under wheel {model.wheel.name!r} (the table covers the loads of the "
                f"rover on 0–30° slopes with load transfer and a 1.6 margin): the rover is too heavy for this "
                f"soil, or give a grid with a smaller load range")
        for c, name in enumerate(TABLE_OUTPUTS):
            out[idx, c] = getattr(r, name)
        bar.update(idx.size)
    values = out.reshape(*grid.shape, len(TABLE_OUTPUTS))
    build_s = time.perf_counter() - t0
    spec = table_spec(model, grid)
    meta = {
        "format": FORMAT,
        "table_id": table_id(spec),
        "spec": spec,
        "provenance": model.provenance(),
        "units": {"axes": {"slip_ratio": "1", "slip_angle_rad": "rad", "load_N": "N"}, "outputs": UNITS},
        "frame": "soil on wheel, wheel frame (x forward, y left, z up), forward rolling; beta >= 0 stored",
        "code_version": __version__,
        "points": grid.points,
        "build_s": build_s,
        "nominal_load_N": nominal_load,
    }
    table = ForceTable(grid, values, meta)
    if nominal_load:
        table.meta["interpolation_error"] = interpolation_error(table, model, nominal_load)
    return table


def interpolation_error(table: ForceTable, model: WheelSoilModel, nominal_load: float, *, n=3000, seed=0,
                        region=None) -> dict:
    """Largest and RMS table error against direct evaluation at random off-grid points.

    Forces are normalised by the load W, moments by W·r, sinkage by r; the region is
    :data:`TRAVERSE_REGION` unless given. Returns {output: {max, rms}} and the region.
    """
    region = region or TRAVERSE_REGION
    rng = np.random.default_rng(seed)
    s = rng.uniform(*region["slip_ratio"], n)
    b = np.radians(rng.uniform(*region["slip_angle_deg"], n))
    W = nominal_load * rng.uniform(*region["load_fraction"], n)
    ref = model.at_load(s, b, W)
    got = table.lookup(s, b, W)
    r = model.wheel.values.r
    scale = {"Fx": W, "Fy": W, "Mx": W * r, "My": W * r, "Mz": W * r, "sinkage_m": r}
    out = {}
    for name in TABLE_OUTPUTS:
        e = np.abs(got[name] - getattr(ref, name)) / scale[name]
        out[name] = {"max": float(e.max()), "rms": float(np.sqrt(np.mean(e * e)))}
    return {"region": region, "points": n, "normalised_by": "W (forces), W*r (moments), r (sinkage)",
            "error": out}


def default_grid_for(model: WheelSoilModel, rover="moonraker", loads=None) -> tuple[TableGrid, float]:
    """The default grid over the loads of a rover set of Moonraker's geometry, or over ``loads`` =
    (W_nominal, W_max) [N] (a rover of its own MJCF: the simulator works them out of the model)."""
    if loads is None:
        rover_set = load_rover(rover) if isinstance(rover, str) else rover
        loads = rover_load_range(rover_set, model.gravity)
    nominal, w_max = loads
    return TableGrid.default(w_max), nominal


def table_request(soil="toyoura", wheel="pfm2", options=None, *, rover="moonraker", gravity=None, grid=None,
                  loads=None) -> tuple:
    """(model, grid, nominal load or None, table id) of the table :func:`get_table` gives for these
    arguments, without building it."""
    kw = {} if gravity is None else {"gravity": gravity}
    model = WheelSoilModel(soil, wheel, options, **kw)
    nominal = None
    if grid is None:
        grid, nominal = default_grid_for(model, rover, loads)
    return model, grid, nominal, table_id(table_spec(model, grid))


def get_table(soil="toyoura", wheel="pfm2", options=None, *, rover="moonraker", directory=None,
              rebuild=False, progress=True, gravity=None, grid=None, loads=None, save=True):
    """The force table for this model, from the cache, the package's shipped tables or freshly
    built (and saved, unless ``save`` is False: a diagnosis trying soil values keeps its tables in
    memory rather than fill the cache with tables nobody asks for again; path is then None).

    Returns (table, path, built). The cache is ``directory``, else :func:`default_table_dir`;
    without a ``directory`` a table the package ships under the same id is used next
    (:mod:`.packaged`; a given folder is the only place looked in). A file that fails
    verification is refused with a message (rebuild=True replaces it). ``loads`` (W_nominal,
    W_max) replaces the rover's.
    """
    model, grid, nominal, tid = table_request(soil, wheel, options, rover=rover, gravity=gravity, grid=grid,
                                              loads=loads)
    env = None if directory or not os.environ.get("MOONRAKER_MJ_TABLES") else "MOONRAKER_MJ_TABLES"
    shipped = None if directory or rebuild else packaged_table_path(tid)
    directory = Path(directory) if directory else default_table_dir()
    path = directory / f"{tid}.npz"
    with _BUILD_LOCK:  # threads asking for the same table build it once
        if not rebuild and (path.exists() or path.with_suffix(".json").exists()):
            return ForceTable.load(path), path, False
        if save and (env or shipped is None):  # before a build; a folder the user named even where a table ships
            check_output_dir(directory, "table folder", env=env, create=False)
        if shipped is not None:
            return ForceTable.load(shipped), shipped, False
        table = build_force_table(model, grid, progress=progress, nominal_load=nominal)
        return table, (table.save(directory) if save else None), True
