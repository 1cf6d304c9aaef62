"""The compile options of the simulation step and of what it calls (moonraker_mj._jitcache)."""

import numpy as np
import pytest

from moonraker_mj._jitcache import default_jit, step_jit


@default_jit
def _allocates_and_divides(x, d):
    out = np.empty(2)  # needs numba's reference counting
    out[0] = x / d     # Python's error model: raises on d == 0
    out[1] = x
    return out[0] + out[1]


@step_jit
def _step_calls_it(x, d):
    return _allocates_and_divides(x, d)


@step_jit
def _step_divides(x, d):
    return x / d


def test_a_kernel_function_first_compiled_under_a_step_function_keeps_its_own_flags():
    """numba hands a caller's unset flags to the callees it compiles: without default_jit's explicit
    defaults, a kernel function compiled first from a step function (no reference counting) could
    not allocate, and would give inf where it raises on its own. Compiled here from the step
    function first, it allocates and raises ZeroDivisionError as when called alone."""
    assert _step_calls_it(3.0, 2.0) == pytest.approx(4.5)
    with pytest.raises(ZeroDivisionError):
        _step_calls_it(1.0, 0.0)
    with pytest.raises(ZeroDivisionError):
        _allocates_and_divides(1.0, 0.0)


def test_a_step_function_gives_inf_on_a_division_by_zero():
    """step_jit's NumPy error model: no raise path in every division; the loop's finite checks stop
    a run on the non-finite value instead."""
    assert _step_divides(1.0, 0.0) == np.inf


@step_jit
def _inner(x):
    return 2.0 * x


@step_jit(python_entry=True)
def _entry(x):
    return _inner(x) + 1.0


def test_per_step_functions_compile_without_a_python_wrapper_and_python_calls_reach_a_twin():
    """A step_jit function is compiled for compiled callers only (no Python wrapper: half the
    table-mode loop's compile); a call from Python, which numba would crash on, goes to a twin
    compiled with the wrapper, with the same result. The functions Python calls every chunk or
    step, the loop and the user-loop step, keep their wrapper (``python_entry``)."""
    from moonraker_mj.sim import coupling, loop

    assert _entry(1.5) == 4.0
    assert _inner(1.5) == 3.0
    assert _inner.targetoptions["no_cpython_wrapper"] and _inner.python_twin.py_func.__qualname__ == "_inner_python"
    assert coupling.soil_step.targetoptions["no_cpython_wrapper"]
    for entry in (_entry, loop.simulate_loop, coupling.couple):
        assert "no_cpython_wrapper" not in entry.targetoptions
