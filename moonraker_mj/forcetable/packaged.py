"""The force tables shipped inside the package: found by table id, as in the cache, so never stale.

A first run after ``pip install`` would otherwise compile the wheel–soil kernel and build its
table (about 12 CPU s of a 25 s first run, docs/performance.md). The package carries the tables
of the runs a new user starts with (which runs: :mod:`moonraker_mj.sim.packaged`) in
``forcetable/data/`` as compressed ``<table_id>.npz`` with their ``.json`` sidecars.

A table is looked up here by the id the current code computes, and the id hashes the physics
sources (:func:`.build.table_spec`): after any change to the model a shipped table's id is no
longer asked for, and the table is built as before. Loading verifies the id and the data hash as
for any cached table. ``python scripts/package_tables.py`` regenerates the folder.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import notice
from .table import ForceTable

PACKAGED_DIR = Path(__file__).resolve().parent / "data"


def packaged_table_path(tid: str, directory=None) -> Path | None:
    """The shipped table ``tid`` (its ``.npz``), or None when the package has none by that id, or
    one this user cannot read (an install with other permissions: a notice, and the run builds
    its table as without it)."""
    npz = Path(directory or PACKAGED_DIR) / f"{tid}.npz"
    files = (npz, npz.with_suffix(".json"))
    if not all(f.is_file() for f in files):
        return None
    unreadable = [f.name for f in files if not os.access(f, os.R_OK)]
    if unreadable:
        notice(f"{npz.parent}: the shipped force table {', '.join(unreadable)} cannot be read by this user (the "
               "install's file permissions); the table is built into the cache instead")
        return None
    return npz


def packaged_ids(directory=None) -> list[str]:
    """The ids of the tables in the package's folder (sorted)."""
    d = Path(directory or PACKAGED_DIR)
    return sorted(p.stem for p in d.glob("*.npz")) if d.is_dir() else []


def write_packaged(tables: list[ForceTable], directory=None) -> list[Path]:
    """Save ``tables`` compressed into the package's folder and remove every other table there
    (a shipped table no run asks for is dead weight in the wheel). Returns the ``.npz`` paths."""
    d = Path(directory or PACKAGED_DIR)
    root = str(Path(__file__).resolve().parents[2]) + os.sep
    paths = [ForceTable(t.grid, t.values, portable_paths(t.meta, root)).save(d, compressed=True) for t in tables]
    keep = {p.stem for p in paths}
    for f in list(d.glob("*.npz")) + list(d.glob("*.json")):
        if f.stem not in keep:
            f.unlink()
    return paths


def portable_paths(obj, root: str):
    """``obj`` (a sidecar's JSON) with every path under ``root`` written relative to it (the
    parameter sets' paths in the provenance: the builder's checkout means nothing after install)."""
    if isinstance(obj, dict):
        return {k: portable_paths(v, root) for k, v in obj.items()}
    if isinstance(obj, list):
        return [portable_paths(v, root) for v in obj]
    return obj[len(root):] if isinstance(obj, str) and obj.startswith(root) else obj
