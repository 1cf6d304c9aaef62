"""Shared fixtures, and how the suite shares the machine. Measured data are read from
../shared/data (never copied here)."""

from __future__ import annotations

import math
import os
from pathlib import Path


def _threads_per_worker() -> None:
    """Under pytest-xdist, one compiled-kernel and BLAS thread per core a worker has, unless the
    user chose: each worker's numba (OpenMP layer) and BLAS pools would otherwise start a thread
    per core of the machine, and their spinning threads, waiting on threads the other workers
    hold, cost several times the work (the invariants of one wheel: 20 CPU s against 3 with two
    workers on two cores). Set before numba and numpy are imported; subprocesses inherit it."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "0") or 0)
    if workers < 1:
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, str(max(1, cores // workers)))


_threads_per_worker()

import pytest  # noqa: E402  (after the thread counts, which must be set before numba and numpy load)

from moonraker_mj import MoonrakerError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"

# Moonraker on flat ground: 6.928 kg x g / 4 (spec 3.4)
W_NOMINAL = 6.928 * 9.80665 / 4


def deg(x):
    return math.radians(x)


@pytest.fixture(scope="session")
def b0_smooth():
    from moonraker_mj.terramechanics import WheelSoilModel

    return WheelSoilModel("toyoura", "pfm2-smooth", "b0")


@pytest.fixture(scope="session")
def b0_grousered():
    from moonraker_mj.terramechanics import WheelSoilModel

    return WheelSoilModel("toyoura", "pfm2", "b0")


@pytest.fixture
def user_home(tmp_path, monkeypatch):
    """An empty user folder for parameter sets (MOONRAKER_MJ_HOME)."""
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    return tmp_path / "home"


def refuses_edit(load, write, good, change, pattern) -> None:
    """A good file with one edit ``change`` = (old, new) is refused: ``load(write(text))`` raises
    the error ``pattern`` (the tables of bad edits of the data and parameter readers)."""
    with pytest.raises(MoonrakerError, match=pattern):
        load(write(good.replace(*change)))


def shared_data_or_skip(*parts) -> Path:
    p = SHARED_DATA.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"measured data not available at {p} (see README: Data)")
    return p


def pytest_collection_modifyitems(config, items):
    """The few ``slow`` tests first (in their order), the rest as collected. pytest-xdist
    (``--dist worksteal``) gives each worker a run of tests in this order, so the first starts
    with the long tests while the others run the short ones and then take from the back of its
    queue: a long test never runs alone at the end of the suite."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
