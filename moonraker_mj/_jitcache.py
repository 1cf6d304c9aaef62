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
import functools
import hashlib
import types
from pathlib import Path

import numba
from numba.core import config
from numba.core.caching import FunctionCache
from numba.core.cpu import CPUTargetOptions
from numba.core.registry import CPUDispatcher


def guard(module_file: str, dispatchers, sources) -> None:
    """Drop the cached machine code of ``module_file`` when any of ``sources`` changed."""
    caches = [d._cache for d in dispatchers if getattr(d, "_cache", None) is not None]
    if not caches or not hasattr(caches[0], "_cache_path"):
        return
    h = hashlib.sha256(numba.__version__.encode())
    h.update(Path(__file__).read_bytes())  # the compile options: numba's cache keys ignore them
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


def step_jit(fn=None, *, python_entry=False, **options):
    """``numba.njit(cache=True)`` for a function on the simulation's per-step path, without numba's
    reference counting and with NumPy's error model; compiled for compiled callers only unless
    ``python_entry`` (the loop and the user-loop step, which Python calls).

    numba increments and decrements the reference count of every array a compiled function takes,
    at each call, on both sides of the call: atomic operations that cost the N-wheel loop about
    2.5 µs a step (half of MuJoCo's own step on Moonraker). Such a function cannot allocate (numba
    refuses to compile ``np.zeros`` in it), so the arrays it uses live in its caller. NumPy's error
    model gives inf or NaN on a division by zero, where Python's raises: no raise path in every
    division (the loop's finite checks stop a run on a non-finite wrench or state).

    Without ``python_entry`` numba builds no Python wrapper (the unboxing of every argument, and
    its optimisation and machine code) for the function: half the compile time of the table-mode
    loop, whose ~30 per-step functions only the loop calls (:class:`StepDispatcher`)."""
    opts = {"cache": True, "error_model": "numpy", **_NO_REFCOUNT, **options}
    if python_entry:  # Python's wrapper only: numba's C-ABI one (for cfunc pointers) is never used
        return _njit(fn, {**opts, "no_cfunc_wrapper": True})
    decorate = functools.partial(_step_dispatcher, opts=opts)
    return decorate(fn) if fn is not None else decorate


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


_NO_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}


class StepDispatcher(CPUDispatcher):
    """A compiled function without numba's Python wrapper, for compiled callers (:func:`step_jit`).

    Compiled callers call its machine code as of any dispatcher. A call from Python, which numba
    cannot make without the wrapper, goes to a twin compiled with it on first use (a test or a
    benchmark timing one part; cached apart under its own name)."""

    def __call__(self, *args, **kwargs):
        twin = self.__dict__.get("python_twin")
        if twin is None:
            twin = self.__dict__["python_twin"] = python_twin(self)
        return twin(*args, **kwargs)


def python_twin(disp: StepDispatcher):
    """``disp``'s function compiled with the Python wrapper, its cache under another name (numba
    keys a cache entry by the function's name and signature, not by the wrapper flags)."""
    f = disp.py_func
    g = types.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__ = f"{f.__qualname__}_python"
    g.__doc__ = f.__doc__
    opts = {k: v for k, v in disp.targetoptions.items() if k not in _NO_WRAPPERS and k != "nopython"}
    return numba.njit(cache=isinstance(disp._cache, FunctionCache), **opts)(g)


def _step_dispatcher(fn, opts: dict):
    """``fn`` compiled as :func:`numba.njit` would, as a :class:`StepDispatcher` without wrappers."""
    if config.DISABLE_JIT:
        return fn
    opts = dict(opts)
    cache = opts.pop("cache", False)
    disp = StepDispatcher(py_func=fn, locals={}, targetoptions={"nopython": True, **opts, **_NO_WRAPPERS})
    if cache:
        disp.enable_caching()
    return disp
