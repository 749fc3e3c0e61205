"""A second process loads the compiled kernels from the disk cache.

Two fresh processes, one after the other, build the same tiny scene and advance
it in an empty temporary ``NUMBA_CACHE_DIR``. The first compiles and saves the
kernels; the second must load the engine's step loop from the cache (numba's
dispatcher statistics: cache hits, no cache miss) and compile no bedsim kernel
at all. No timing is asserted. Both run a copy of the package taken when the
test starts, so that an edit to the sources meanwhile (which starts a new
cache folder, see bedsim.core.jit) cannot fail the test.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow

CHILD = textwrap.dedent('''
    import importlib.util
    import json
    import sys

    from numba.core.registry import CPUDispatcher

    from bedsim.commands.run import initial_grains
    from bedsim.core.forcing import make_forcing
    from bedsim.core.jit import cache_folder
    from bedsim.driver.simulation import Simulation
    from bedsim.edge.case import case_from_text

    CASE = """\\
    domain: {length: 0.05, width: 0.05}
    time: {dt: 1.0e-4, duration: 0.01, output_interval: 0.001}
    forcing: {kind: constant, mean: 0.3}
    scene:
      particles:
        - {x: 0.010, y: 0.020, z: 0.0025, diameter: 0.005}
        - {x: 0.015, y: 0.020, z: 0.0025, diameter: 0.005}
        - {x: 0.0125, y: 0.020, z: 0.0070, diameter: 0.005}
    """

    case = case_from_text(CASE)
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case), d50)
    sim.classify()
    sim.advance(5)

    if importlib.util.find_spec("bedsim.core.step.loop") is not None:
        from bedsim.core.step.loop import run_steps
        where = "bedsim.core.step.loop.run_steps"
    else:
        from bedsim.core.engine import run_steps
        where = "bedsim.core.engine.run_steps"

    # every compiled kernel of bedsim loaded in this process
    compiled = {}
    for name, module in list(sys.modules.items()):
        if name == "bedsim" or name.startswith("bedsim."):
            for attr, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.__module__ == name:
                    compiled[f"{name}.{attr}"] = obj

    def counts(d):
        return {"hits": sum(d.stats.cache_hits.values()),
                "misses": sum(d.stats.cache_misses.values())}

    import bedsim

    print(json.dumps({
        "bedsim": bedsim.__file__,
        "where": where,
        "folder": cache_folder(),
        "step_loop": counts(run_steps),
        "missed": sorted(k for k, d in compiled.items() if d.stats.cache_misses),
    }))
''')


def run_child(src, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), BEDSIM_JIT_CACHE="1",
               PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", CHILD], cwd=src, env=env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert Path(out["bedsim"]).resolve().is_relative_to(src.resolve()), out["bedsim"]
    return out


def test_second_process_loads_the_step_loop_from_the_cache(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT / "bedsim", src / "bedsim",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    cache_dir = tmp_path / "numba-cache"
    first = run_child(src, cache_dir)
    second = run_child(src, cache_dir)
    assert first["folder"] == second["folder"]
    assert Path(first["folder"]).parent == cache_dir
    # the first process, on an empty cache, compiled the loop (and saved it)
    assert first["step_loop"]["misses"] > 0 and first["step_loop"]["hits"] == 0, first
    assert first["where"] in first["missed"], first  # the scan of bedsim's kernels sees it
    assert any(Path(first["folder"]).rglob("*.nbi")), "nothing was written to the cache"
    # the second one loaded it
    assert second["step_loop"]["hits"] > 0, second
    assert second["step_loop"]["misses"] == 0, second
    assert not second["missed"], f"compiled again in the second process: {second['missed']}"
