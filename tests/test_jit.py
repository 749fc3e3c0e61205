"""The compiled-code cache is keyed on every source file of the package."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba

import bedsim
import bedsim.core.jit
from bedsim.core.jit import cache_folder

PACKAGE = Path(bedsim.__file__).resolve().parent


def test_cache_folder_changes_with_any_source_file(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    copy = tmp_path / "src"
    copy.mkdir()
    for f in PACKAGE.rglob("*.py"):
        dst = copy / f.relative_to(PACKAGE)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(f, dst)
    same = cache_folder(copy)
    assert Path(same).name == Path(cache_folder(PACKAGE)).name  # same text, same cache
    assert Path(same).parent == tmp_path / "cache" and Path(same).is_dir()
    # a change to a file whose kernels are inlined elsewhere (the wake law)
    wake = copy / "core" / "wake.py"
    wake.write_text(wake.read_text() + "\n# edited\n")
    assert cache_folder(copy) != same


def test_numba_uses_the_digest_folder():
    if bedsim.core.jit._CACHE:  # BEDSIM_JIT_CACHE=0 turns caching, and the folder, off
        assert Path(numba.config.CACHE_DIR).name == Path(cache_folder()).name
