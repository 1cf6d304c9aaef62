"""How the project compiles with numba: the on-disk cache's guard and the per-step compile options.

numba keys a cached function on its own source file only. A compiled function that calls
functions from *other* files (the wheel kernel calls the laws; the simulation loop calls
the kernel and the table lookup) would keep its old machine code after only those files
changed. ``guard`` stores a digest of every source a module's compiled code depends on
next to numba's cache files and removes that module's cache entries when it changes.

:func:`step_jit` compiles the functions a simulation step runs (docs/performance.md), and
:func:`default_jit` the compiled functions those call into (the wheel–soil kernel and its laws).
"""

from __future__ import annotations

import contextlib
import hashlib
from pathlib import Path

import numba
from numba.core.cpu import CPUTargetOptions


def guard(module_file: str, dispatchers, sources) -> None:
    """Drop the cached machine code of ``module_file`` when any of ``sources`` changed."""
    caches = [d._cache for d in dispatchers if getattr(d, "_cache", None) is not None]
    if not caches or not hasattr(caches[0], "_cache_path"):
        return
    h = hashlib.sha256(numba.__version__.encode())
    for src in sorted(str(s) for s in sources):
        h.update(Path(src).read_bytes())
    digest = h.hexdigest()
    stem = Path(module_file).stem
    for cache_dir in {Path(c._cache_path) for c in caches}:
        stamp = cache_dir / f"{stem}.moonraker-deps"
        with contextlib.suppress(OSError):
            if stamp.is_file() and stamp.read_text() == digest:
                continue
            for f in list(cache_dir.glob(f"{stem}.*.nbi")) + list(cache_dir.glob(f"{stem}.*.nbc")):
                f.unlink(missing_ok=True)
            cache_dir.mkdir(parents=True, exist_ok=True)
            stamp.write_text(digest)


def guard_module(module_name: str, module_file: str, namespace: dict, sources) -> None:
    """:func:`guard` for every compiled function defined in a module (``guard_module(__name__,
    __file__, globals(), sources)`` at its end)."""
    dispatchers = [v for v in namespace.values() if hasattr(v, "_cache") and hasattr(v, "py_func")
                   and v.py_func.__module__ == module_name]
    guard(module_file, dispatchers, sources)


# numba's switch for its reference counting (a target option of its own, numba >= 0.4x)
_HAS_NRT_OPTION = hasattr(CPUTargetOptions, "_nrt")
_NO_REFCOUNT = {"_nrt": False} if _HAS_NRT_OPTION else {}
_REFCOUNT = {"_nrt": True} if _HAS_NRT_OPTION else {}


def step_jit(fn=None, **options):
    """``numba.njit(cache=True)`` for a function on the simulation's per-step path, without numba's
    reference counting and with NumPy's error model.

    numba increments and decrements the reference count of every array a compiled function takes,
    at each call, on both sides of the call: atomic operations that cost the N-wheel loop about
    2.5 µs a step (half of MuJoCo's own step on Moonraker). Such a function cannot allocate (numba
    refuses to compile ``np.zeros`` in it), so the arrays it uses live in its caller. NumPy's error
    model gives inf or NaN on a division by zero, where Python's raises: no raise path in every
    division (the loop's finite checks stop a run on a non-finite wrench or state)."""
    return _njit(fn, {"cache": True, "error_model": "numpy", **_NO_REFCOUNT, **options})


def default_jit(fn=None, **options):
    """``numba.njit(cache=True)`` with numba's defaults set explicitly (reference counting, Python's
    error model), for a compiled function that a :func:`step_jit` function may call.

    numba compiles a callee with the flags its caller left unset taken from the caller, and caches
    it under its signature alone: without this, the kernel's laws would compile with or without
    reference counting and raise or not on a division by zero depending on which caller compiled
    them first (and the kernel's allocations would not compile under a step function)."""
    return _njit(fn, {"cache": True, "error_model": "python", **_REFCOUNT, **options})


def _njit(fn, opts: dict):
    """``numba.njit(**opts)`` applied to ``fn``, or the decorator itself when ``fn`` is None (used
    as ``@step_jit(nogil=True)``)."""
    decorate = numba.njit(**opts)
    return decorate(fn) if fn is not None else decorate
