"""The one place that owns numba's compile flags.

Every compiled kernel in bedsim is decorated with :func:`jit`, never with
``numba.njit`` directly, so that flags stay consistent. Small pointwise laws
are ordinary jitted functions: LLVM inlines them into the loop kernels.

Caching: compiled code is cached on disk (``cache=True``) so that a second
``bedsim`` call starts quickly. Numba keys each cached kernel on its own
source file only, but LLVM inlines kernels of other files into it (a change
to ``wake.py`` alone would leave ``engine.py``'s cached loop running the old
wake law). So the cache lives in a folder named by a digest of every bedsim
source file, in every subpackage (:func:`cache_folder`): any change to any of them starts a
fresh cache. The folder is ``numba-<digest>`` under ``NUMBA_CACHE_DIR`` if
that is set (CI points it at an empty temporary folder), else under the
package's ``__pycache__``, else under the system's temporary folder. Set
``BEDSIM_JIT_CACHE=0`` to turn caching off.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba

_CACHE = os.environ.get("BEDSIM_JIT_CACHE", "1") != "0"


def cache_folder(source: str | os.PathLike | None = None) -> str:
    """The compiled-code cache folder for this exact bedsim source (every
    ``*.py`` file below ``source``, in every subpackage; by default the
    ``bedsim`` package)."""
    here = Path(source or Path(__file__).resolve().parent.parent)
    digest = hashlib.sha256()
    for f in sorted(here.rglob("*.py")):
        digest.update(f.relative_to(here).as_posix().encode())
        digest.update(f.read_bytes())
    name = f"numba-{digest.hexdigest()[:20]}"
    for base in (os.environ.get("NUMBA_CACHE_DIR"), here / "__pycache__", tempfile.gettempdir()):
        if not base:
            continue
        folder = Path(base) / name
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(folder, os.W_OK):
            return str(folder)
    return str(Path(tempfile.gettempdir()) / name)


if _CACHE:
    # read by numba when each kernel below is decorated, so set it first
    numba.config.CACHE_DIR = cache_folder()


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
