"""Many runs: a batch runner, resumable sweeps, and scale-out on a Dask cluster.

Batch: the simulation loop is compiled without the GIL, so independent simulations advance in
parallel threads of one process (one MjModel/MjData each, the force table shared read-only).
Each simulation runs exactly the code of ``moonraker run``, so a batch gives bit-identical
results to running each case alone.

Scale-out: given a scheduler address, the same cases run on an existing Dask distributed
cluster (Dask rather than Ray: pure Python and pip-installable like the rest of the project,
a LocalCluster for tests, and nothing to run besides ``dask scheduler``/``dask worker``).
The workers need moonraker_mj installed; they build or load force tables in their own cache.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import hashlib
import io
import itertools
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from . import __version__
from ._io import atomic_path, canonical_hash, check_output_dir, write_json_atomic
from ._progress import Progress
from .errors import MoonrakerError, check_range
from .forcetable.build import physics_source_files
from .parameters import load_rover, load_soil, load_wheel
from .sim import RunConfig, RunResult, prepare, simulate
from .sim.output import write_csv
from .units import radians_notice

SUMMARY_COLUMNS = ("case_id", "slope_deg", "heading_deg", "speed_m_s", "soil", "input", "status", "duration_s",
                   "distance_m", "side_slip_m", "drift_angle_deg", "side_slip_ratio", "mean_slip",
                   "mean_slip_angle_deg", "heading_creep_deg_s", "energy_J", "table_id", "wall_s")


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def check_workers(workers) -> int | None:
    """``workers`` as an int if it is None or in [1, 1024] threads, else a one-line refusal."""
    if workers is None:
        return None
    check_range("--workers", workers, 1, 1024)
    return int(workers)


def _table_key(cfg: RunConfig):
    return (cfg.soil, cfg.wheel, json.dumps(cfg.model, sort_keys=True, default=str), cfg.gravity, cfg.table_dir,
            cfg.rover, cfg.mass_scale, cfg.soil_map)  # a soil map's soils have tables of their own


def tables_for(configs, progress=False) -> dict:
    """The force table of every distinct model among ``configs`` (built or loaded once)."""
    out = {}
    for cfg in configs:
        key = _table_key(cfg)
        if key not in out and not cfg.direct:
            out[key] = prepare(cfg, progress=progress)[2]
    return out


def run_batch(configs, *, workers=None, progress=True, on_result=None, tables=None, label="batch") -> list[RunResult]:
    """Run every configuration; threads over independent simulations. Results in input order.

    ``tables``: None (found or built per distinct model), a dict from :func:`tables_for`, or a
    list with one table per configuration. ``on_result(index, result)`` is called in the
    calling thread as each run completes.
    """
    configs = [c.validate() for c in configs]
    workers = check_workers(workers) or default_workers()
    if tables is None:
        tables = tables_for(configs)
    per_run = tables if isinstance(tables, list) else [tables.get(_table_key(c)) for c in configs]
    if len(per_run) != len(configs):
        raise MoonrakerError("run_batch: one table per configuration is needed")
    results = [None] * len(configs)
    bar = Progress(len(configs), label, enabled=progress)
    if workers == 1 or len(configs) == 1:
        for i, cfg in enumerate(configs):
            results[i] = simulate(cfg, table=per_run[i])
            if on_result:
                on_result(i, results[i])
            bar.update(1)
        return results
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(simulate, cfg, table=per_run[i]): i for i, cfg in enumerate(configs)}
        try:
            for f in as_completed(futs):
                i = futs[f]
                results[i] = f.result()
                if on_result:
                    on_result(i, results[i])
                bar.update(1)
        except BaseException:
            for f in futs:
                f.cancel()
            raise
    return results


# --- sweeps -----------------------------------------------------------------------------------
def parse_values(flag, text, *, kind=float):
    """``"0:20:5"`` (start:stop:step, stop included) or ``"0.03,0.1"`` or ``"toyoura"``."""
    text = str(text).strip()
    if kind is str:
        vals = [v.strip() for v in text.split(",") if v.strip()]
    elif ":" in text:
        parts = text.split(":")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            a, b, step = (float(x) for x in parts) if len(parts) == 3 else (float(parts[0]), float(parts[1]), 1.0)
        except ValueError:
            raise MoonrakerError(f"{flag} {text!r}: use start:stop:step (or start:stop, step 1), e.g. 0:20:5") from None
        if not all(np.isfinite([a, b, step])):
            raise MoonrakerError(f"{flag} {text!r}: start, stop and step must be finite numbers")
        if step <= 0 or b < a:
            raise MoonrakerError(f"{flag} {text!r}: need stop >= start and step > 0")
        n = int(np.floor((b - a) / step + 1e-9)) + 1
        if n > 10000:
            raise MoonrakerError(f"{flag} {text!r}: {n} values is too many")
        vals = [round(a + k * step, 12) for k in range(n)]
        if abs(vals[-1] - b) > 1e-9 * max(1.0, abs(b)):
            raise MoonrakerError(f"{flag} {text!r}: the steps of {step:g} from {a:g} miss the stop {b:g} (last "
                                 f"{vals[-1]:g}); use a step that divides {b - a:g}, or list the values")
    else:
        try:
            vals = [kind(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise MoonrakerError(f"{flag} {text!r}: give numbers separated by commas, or start:stop:step") from None
        if not all(np.isfinite(vals)):
            raise MoonrakerError(f"{flag} {text!r}: the values must be finite numbers")
    if not vals:
        raise MoonrakerError(f"{flag}: no values")
    return vals


def expand_grid(base: RunConfig, axes: dict) -> list[RunConfig]:
    """Cartesian product of ``axes`` (RunConfig field -> list of values) on top of ``base``."""
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    for k in axes:
        if k not in fields:
            raise MoonrakerError(f"sweep axis {k!r} is not a run setting")
    names = list(axes)
    return [dataclasses.replace(base, **dict(zip(names, combo))).validate()
            for combo in itertools.product(*(axes[n] for n in names))]


def case_id(cfg: RunConfig) -> str:
    """Stable id of a case: the hash of its configuration, of the content of the soil, wheel
    and rover sets it names, and of the simulation code, so the same case resumes but an
    edited parameter set or a new code version runs again. Numbers are compared as floats,
    so ``duration=20`` and ``20.0`` are the same case."""
    d = dataclasses.asdict(cfg)
    d.pop("table_dir", None)
    rover = load_rover(cfg.rover)
    d["_content"] = {"soil": load_soil(cfg.soil).content_hash,
                     "wheel": load_wheel(cfg.wheel or rover.values.wheel_set).content_hash,
                     "rover": rover.content_hash, "code": _code_hash()}
    return canonical_hash(_numbers_as_float(json.loads(json.dumps(d, default=str))), n=12)


SIM_NOT_SIMULATION = ("summary.py",)  # sim modules that word results and simulate nothing


@functools.lru_cache(maxsize=1)
def _code_hash() -> str:
    """Version and the source of the wheel–soil model and the co-simulation (not the modules
    that only word results: editing them does not change a case)."""
    h = hashlib.sha256(__version__.encode())
    sim = Path(__file__).resolve().parent / "sim"
    for f in sorted([*physics_source_files(), *(f for f in sim.glob("*.py") if f.name not in SIM_NOT_SIMULATION)]):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _numbers_as_float(x):
    if isinstance(x, dict):
        return {k: _numbers_as_float(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_numbers_as_float(v) for v in x]
    if isinstance(x, int) and not isinstance(x, bool):
        return float(x)
    return x


def _summary_row(cid, res_summary, cfg_dict) -> dict:
    row = {k: res_summary.get(k) for k in SUMMARY_COLUMNS}
    row.update(case_id=cid, soil=cfg_dict["soil"], input=cfg_dict["input"], speed_m_s=cfg_dict["speed"])
    return row


def _write_summary(out: Path, rows: list):
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in SUMMARY_COLUMNS})
    with atomic_path(out / "summary.csv", suffix=".csv") as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")


def completed_cases(out: Path) -> dict:
    """Finished cases in a sweep folder: id -> summary row (a run's sidecar marks completion)."""
    done = {}
    runs = out / "runs"
    if runs.is_dir():
        for side in runs.glob("*.csv.json"):
            try:
                meta = json.loads(side.read_text(encoding="utf-8"))
                cid = side.name[: -len(".csv.json")]
                trajectory = runs / f"{cid}.csv"
                if trajectory.is_file() and trajectory.stat().st_size > 0:
                    done[cid] = _summary_row(cid, meta["summary"], meta["config"])
            except (OSError, ValueError, KeyError):
                continue  # a damaged sidecar: the case runs again
    return done


def sweep(base: RunConfig, axes: dict, out_dir, *, workers=None, scheduler=None, progress=True) -> dict:
    """Run the cartesian product of ``axes``, writing each case as it completes; resumable.

    Folder layout: ``sweep.json`` (the request), ``summary.csv`` (one row per finished case,
    rewritten atomically after each), ``runs/<case_id>.csv`` + ``.csv.json`` (trajectory and
    metadata; the sidecar is written last and marks the case finished). Rerunning the same
    command skips finished cases, so an interrupted sweep loses at most the cases in flight.
    """
    check_workers(workers)
    out, configs, ids = _checked_sweep(base, axes, out_dir)
    wanted = set(ids)
    done = {k: v for k, v in completed_cases(out).items() if k in wanted}  # other sweeps' cases stay on disk
    todo = [(cid, c) for cid, c in zip(ids, configs) if cid not in done]
    t0 = time.perf_counter()
    # the runs' own checks (prepare: the rover and wheel the scene takes) and their force tables, before
    # anything is written (on a Dask cluster the workers build their own)
    tables = None if scheduler else tables_for([c for _, c in todo], progress=progress)
    check_output_dir(out, "--out")
    write_json_atomic(out / "sweep.json", {"base": dataclasses.asdict(base), "axes": axes, "cases": len(configs)})
    rows = dict(done)
    (out / "runs").mkdir(exist_ok=True)

    def in_grid_order():
        return [rows[i] for i in ids if i in rows]

    def store(cid, res):
        write_csv(res, out / "runs" / f"{cid}.csv")  # its sidecar, written last, marks the case done
        rows[cid] = _summary_row(cid, res.summary, dataclasses.asdict(res.config))
        _write_summary(out, in_grid_order())

    interrupted = False
    try:
        if scheduler:
            for cid, res in run_on_dask([c for _, c in todo], scheduler, ids=[i for i, _ in todo],
                                        progress=progress):
                store(cid, res)
        else:
            run_batch([c for _, c in todo], workers=workers, progress=progress, tables=tables,
                      on_result=lambda i, res: store(todo[i][0], res), label="sweep")
    except KeyboardInterrupt:
        interrupted = True
    _write_summary(out, in_grid_order())
    return {"out": str(out), "cases": len(configs), "skipped": len(done), "ran": len(rows) - len(done),
            "finished": len(rows), "interrupted": interrupted, "wall_s": time.perf_counter() - t0,
            "summary_csv": str(out / "summary.csv")}


def _checked_sweep(base, axes, out_dir) -> tuple:
    """(the output folder, the cases, their ids), every refusal of the request made before anything
    is created: a folder that cannot be written or holds a file where the sweep writes, a case
    outside the valid ranges, a set no one has (``case_id`` loads every set a case names)."""
    out = check_output_dir(out_dir, "--out", create=False)
    for name, is_dir in (("sweep.json", False), ("summary.csv", False), ("runs", True)):
        p = out / name
        if p.exists() and p.is_dir() != is_dir:  # found now, not after the runs
            raise MoonrakerError(f"--out {out}: {p} is a {'file' if is_dir else 'folder'}, where the sweep writes "
                                 f"its {'runs folder' if is_dir else name}; move it away")
    for axis, flag in (("slope_deg", "--slope"), ("heading_deg", "--heading")):
        radians_notice(flag, axes.get(axis, ()))
    configs = expand_grid(base, axes)
    ids = [case_id(c) for c in configs]
    if len(set(ids)) != len(ids):
        raise MoonrakerError("the sweep has duplicate cases (repeated values on an axis)")
    return out, configs, ids


def sweep_lines(result: dict) -> list[str]:
    """What a sweep did, as ``moonraker sweep`` says it (one line)."""
    state = "interrupted" if result["interrupted"] else "done"
    return [(f"sweep {state}: {result['finished']}/{result['cases']} cases finished ({result['skipped']} from an "
             f"earlier run), {result['wall_s']:.1f} s -> {result['summary_csv']}")]


# --- Dask -------------------------------------------------------------------------------------
def _remote_run(cfg_dict):
    """Run one case on a Dask worker; returns plain data (columns, records, summary, meta)."""
    res = simulate(RunConfig(**cfg_dict))
    return {"columns": list(res.columns), "data": res.data, "summary": res.summary, "meta": res.meta}


def run_on_dask(configs, scheduler, *, ids=None, progress=True):
    """Yield (id, RunResult) as the cases finish on the Dask cluster at ``scheduler``."""
    try:  # Dask is optional (the "cluster" extra): imported only for a sweep that asks for it
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise MoonrakerError("--scheduler needs Dask: pip install 'moonraker_mj[cluster]'") from None
    ids = ids or [case_id(c) for c in configs]
    try:
        client = scheduler if hasattr(scheduler, "submit") else Client(scheduler, timeout=20)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise MoonrakerError(f"cannot reach the Dask scheduler {scheduler!r} ({e})") from None
    own = client is not scheduler
    bar = Progress(len(configs), "sweep (dask)", enabled=progress)
    try:
        futs = {client.submit(_remote_run, dataclasses.asdict(c), pure=False): (i, c) for i, c in zip(ids, configs)}
        for f in dask_completed(list(futs)):
            cid, cfg = futs[f]
            d = f.result()
            yield cid, RunResult(cfg, tuple(d["columns"]), d["data"], d["summary"], d["meta"])
            bar.update(1)
    finally:
        if own:
            client.close()
