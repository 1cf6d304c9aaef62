"""Which force tables the package ships: those of the runs a new user starts with, the ids the
current code computes for them, and writing them (``python scripts/package_tables.py``).

The default ``moonraker run`` (and ``moonraker compensate``, whose traverses use the same table:
the slope, heading and speed do not enter it) runs on ``toyoura`` under Moonraker's ``pfm2``
wheels. Its table ships (about 1 MB compressed); a run whose table the package does not carry
builds it once into the cache, as before (:mod:`moonraker_mj.forcetable.packaged`).
"""

from __future__ import annotations

import tempfile

from ..forcetable import get_table
from ..forcetable.build import table_request
from ..forcetable.packaged import packaged_ids, write_packaged
from .assembly import assemble_models, table_requests
from .run import RunConfig

# the runs whose tables ship: the default run (the quick start, moonraker compensate's traverses)
PACKAGED_RUNS = {"the default moonraker run": RunConfig()}
REGENERATE = "python scripts/package_tables.py"


def run_table_ids(cfg: RunConfig) -> list[str]:
    """The ids of the force tables a run of ``cfg`` looks up (none in direct mode), as the
    current code computes them: nothing is built."""
    if cfg.validate().direct:
        return []
    reqs = table_requests(cfg, assemble_models(cfg))
    return [table_request(**{k: v for k, v in r.items() if k != "directory"})[3] for r in reqs]


def packaged_problems(directory=None) -> list[str]:
    """What is wrong with the shipped tables against the current code: a run of
    :data:`PACKAGED_RUNS` whose table is missing (its id changed with the physics sources, a
    parameter set or the grid), or a shipped table no run asks for. Empty when they are current."""
    have = set(packaged_ids(directory))
    want = {tid: name for name, cfg in PACKAGED_RUNS.items() for tid in run_table_ids(cfg)}
    problems = [f"no shipped force table {tid} for {name} (the current code's id)"
                for tid, name in want.items() if tid not in have]
    problems += [f"shipped force table {tid} is not the table of any packaged run (stale)"
                 for tid in sorted(have - set(want))]
    return problems


def write_packaged_tables(directory=None, *, progress=True) -> list:
    """Build the tables of :data:`PACKAGED_RUNS` afresh and write them compressed into the
    package's folder, removing the stale ones; returns the paths written."""
    tables = {}
    with tempfile.TemporaryDirectory() as tmp:
        for cfg in PACKAGED_RUNS.values():
            for req in table_requests(cfg.validate(), assemble_models(cfg)):
                table = get_table(**{**req, "directory": tmp}, rebuild=True, progress=progress)[0]
                tables[table.table_id] = table
    return write_packaged(list(tables.values()), directory)
