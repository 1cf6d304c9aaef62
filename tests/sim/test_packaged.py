"""The force tables the package ships: current with the code, found by id, never used stale."""

import json

import pytest

from moonraker_mj.forcetable import build as B
from moonraker_mj.forcetable import get_table
from moonraker_mj.forcetable import packaged as FP
from moonraker_mj.sim import RunConfig
from moonraker_mj.sim.packaged import PACKAGED_RUNS, REGENERATE, packaged_problems, run_table_ids


def test_the_shipped_tables_are_the_ones_the_current_code_asks_for():
    """Each packaged run's table ships under the id the current code computes for it (the id
    hashes the physics sources, the parameter sets and the grid), and nothing else ships: a
    change to any of them fails here until the tables are regenerated."""
    problems = packaged_problems()
    assert not problems, (f"the shipped force tables are not the current code's: {'; '.join(problems)}. "
                          f"Regenerate them: {REGENERATE}")


def test_the_shipped_sidecars_name_no_builders_path():
    """The provenance's parameter-set paths are package-relative (the builder's checkout means
    nothing after install) and the arrays are compressed."""
    for tid in FP.packaged_ids():
        side = (FP.PACKAGED_DIR / f"{tid}.json").read_text()
        assert '"/' not in side and ":\\\\" not in side, tid
        assert json.loads(side)["table_id"] == tid
        assert (FP.PACKAGED_DIR / f"{tid}.npz").stat().st_size < 1.2e6


def test_a_first_run_takes_the_shipped_table_without_building(tmp_path, monkeypatch):
    """With an empty cache the default run's table comes from the package (verified on load), not
    from a build; a given folder is the only place looked in (nothing found there: built)."""
    monkeypatch.setenv("MOONRAKER_MJ_TABLES", str(tmp_path / "cache"))
    (tmp_path / "cache").mkdir()
    monkeypatch.setattr(B, "build_force_table", _no_build)
    (tid,) = run_table_ids(PACKAGED_RUNS["the default moonraker run"])
    table, path, built = get_table(progress=False)  # the default run's model: toyoura, pfm2, Moonraker
    assert not built and path.parent == FP.PACKAGED_DIR and table.table_id == tid
    assert list((tmp_path / "cache").iterdir()) == []  # nothing copied or written
    with pytest.raises(_Built):
        get_table(directory=tmp_path / "own", progress=False)


def test_a_stale_shipped_table_is_never_used(tmp_path, monkeypatch):
    """After a change to the physics sources (here: their hash) the shipped table's id is no longer
    the one asked for: the check names it with the command that regenerates it, and a run builds
    its table as without a shipped one."""
    monkeypatch.setenv("MOONRAKER_MJ_TABLES", str(tmp_path))
    monkeypatch.setattr(B, "physics_source_hash", lambda: "0" * 16)
    monkeypatch.setattr(B, "build_force_table", _no_build)
    problems = packaged_problems()
    assert any("no shipped force table" in p for p in problems) and any("(stale)" in p for p in problems)
    assert run_table_ids(RunConfig())[0] not in FP.packaged_ids()
    with pytest.raises(_Built):
        get_table(progress=False)


class _Built(Exception):
    pass


def _no_build(*args, **kwargs):
    raise _Built


def test_a_shipped_table_this_user_cannot_read_is_built_instead(tmp_path, monkeypatch):
    """An install whose data files this user may not read (another user's umask): the shipped
    table is passed over with a notice naming the file, and the run builds its table into the
    cache, instead of a PermissionError from the sidecar's read. (As root every file reads, so
    the check is given the answer a non-root user gets.)"""
    from moonraker_mj.errors import MoonrakerNotice

    monkeypatch.setenv("MOONRAKER_MJ_TABLES", str(tmp_path))
    monkeypatch.setattr(B, "build_force_table", _no_build)
    (tid,) = run_table_ids(PACKAGED_RUNS["the default moonraker run"])
    real = FP.os.access
    monkeypatch.setattr(FP.os, "access", lambda p, mode: not str(p).endswith(".json") and real(p, mode))
    with pytest.warns(MoonrakerNotice, match=rf"the shipped force table {tid}\.json cannot be read by this user"):
        assert FP.packaged_table_path(tid) is None
        with pytest.raises(_Built):
            get_table(progress=False)
