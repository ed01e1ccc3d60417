"""MuJoCo's C API for compiled loops: ``mj_step1`` and ``mj_step2`` callable from numba, and the
model's ``opt.timestep`` as an array a compiled loop can write.

A digital controller that picks its own period steps its arm millions of times per run; from
Python each period cost ten interpreter-level calls. Compiled code calls the C functions of the
``libmujoco`` that the ``mujoco`` package ships (loaded into numba's symbol table, so the cached
machine code finds them by name in any process) and reads and writes MjData through the
bindings' own array views (``qpos``, ``qvel``, ``ctrl``, ``site_xpos``, ...), which alias the C
struct.

The ``mjModel*`` and ``mjData*`` travel as integers (``MjModel._address``): the functions are
declared ``void(intp, intp)``, the same 64-bit argument registers as two pointers.
"""

import ctypes
from pathlib import Path

import llvmlite.binding as llvm
import mujoco
import numpy as np
from numba import types


def _library() -> Path:
    """The shared library of the installed ``mujoco`` package."""
    folder = Path(mujoco.__file__).parent
    found = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    found = [p for p in found if "filament" not in p.name]
    if not found:
        raise ImportError(f"no libmujoco shared library in {folder}")
    return found[0]


llvm.load_library_permanently(str(_library()))
mj_step1 = types.ExternalFunction("mj_step1", types.void(types.intp, types.intp))
mj_step2 = types.ExternalFunction("mj_step2", types.void(types.intp, types.intp))

_TIMESTEP_OFFSET: list[int] = []  # found once per process (the struct layout of this library)


def _timestep_offset(model: mujoco.MjModel) -> int:
    """Byte offset of ``opt.timestep`` in ``mjModel``: the one double of the struct's head that
    follows two distinct values set through the bindings."""
    head = (ctypes.c_double * 8192).from_address(model._address)
    old = model.opt.timestep
    try:
        found = []
        for probe in (0.0123456789012345, 0.0987654321098765):
            model.opt.timestep = probe
            at = {i for i in range(len(head)) if head[i] == probe}
            found.append(at)
        places = found[0] & found[1]
    finally:
        model.opt.timestep = old
    if len(places) != 1:
        raise RuntimeError(f"cannot find opt.timestep in mjModel (candidates {sorted(places)})")
    return 8 * places.pop()


def timestep(model: mujoco.MjModel) -> np.ndarray:
    """A (1,) float array aliasing ``model.opt.timestep`` (the model must outlive it)."""
    if not _TIMESTEP_OFFSET:
        _TIMESTEP_OFFSET.append(_timestep_offset(model))
    view = np.ctypeslib.as_array(
        (ctypes.c_double * 1).from_address(model._address + _TIMESTEP_OFFSET[0])
    )
    old = model.opt.timestep
    view[0] = old + 1.0  # checked through the bindings, then restored
    ok = model.opt.timestep == view[0]
    view[0] = old
    if not ok:
        raise RuntimeError("the opt.timestep view does not alias the model")
    return view
