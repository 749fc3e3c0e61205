"""The one place that owns numba's compile flags.

Every compiled kernel in bedsim is decorated with :func:`jit`, never with
``numba.njit`` directly, so that flags stay consistent. Small pointwise laws
are ordinary jitted functions: LLVM inlines them into the loop kernels.

Caching: compiled code is cached on disk (``cache=True``) so that a second
``bedsim`` call starts quickly. Numba keys its cache on the source file's
path and modification time, so a fresh clone never reuses an old build; CI
additionally points ``NUMBA_CACHE_DIR`` at an empty temporary folder. Set
``BEDSIM_JIT_CACHE=0`` to turn caching off.
"""

from __future__ import annotations

import os

import numba

_CACHE = os.environ.get("BEDSIM_JIT_CACHE", "1") != "0"


def jit(func=None, **overrides):
    """``numba.njit`` with bedsim's flags (no fastmath: results must be exact
    IEEE arithmetic so that runs are reproducible bit for bit)."""
    flags = dict(cache=_CACHE, nogil=True, fastmath=False, error_model="numpy")
    flags.update(overrides)
    if func is None:
        return lambda f: numba.njit(**flags)(f)
    return numba.njit(**flags)(func)



def _make_cycle_counter():
    """A compiled ``cycles()`` returning the CPU's cycle counter (LLVM's
    ``readcyclecounter``, RDTSC on x86; 0 where the target has none). Used
    only to split the engine's time into phases for the benchmark report;
    its values never reach an output file."""
    from llvmlite import ir
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    @intrinsic
    def _read(typingctx):
        def codegen(context, builder, signature, args):
            fnty = ir.FunctionType(ir.IntType(64), [])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
            return builder.call(fn, [])
        return types.int64(), codegen

    @jit
    def cycles():
        return _read()

    return cycles


cycles = _make_cycle_counter()
