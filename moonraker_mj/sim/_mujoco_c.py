"""MuJoCo's C entry points for compiled (numba) code.

The simulation loop runs entirely in numba and calls ``mj_step1``/``mj_step2`` of the same
``libmujoco`` the Python bindings use (bound by symbol name, so the compiled loop is
cacheable). ``MjModel._address`` / ``MjData._address`` are the C pointers.
"""

from __future__ import annotations

import glob
import os

import llvmlite.binding as llvm
import mujoco
from numba import types

_libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*"))
               + glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib")))
if not _libs:  # pragma: no cover - depends on the wheel layout
    raise ImportError(f"libmujoco not found next to {mujoco.__file__}")
LIBRARY = _libs[0]
llvm.load_library_permanently(LIBRARY)

mj_step1 = types.ExternalFunction("mj_step1", types.void(types.uint64, types.uint64))
mj_step2 = types.ExternalFunction("mj_step2", types.void(types.uint64, types.uint64))
mj_step = types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))
