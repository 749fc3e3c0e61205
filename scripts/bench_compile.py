"""Compile time and warm run time of the golden cases, side by side.

For each checkout given (a folder holding a bedsim source tree, e.g. a git
worktree of an older commit), runs in a fresh process with an empty
compiled-kernel cache (cold: compiling every kernel) and then again with that
cache (warm), ``--rounds`` times, alternating checkouts, and reports medians:
the whole process's wall time and the time of the stepping alone. The cases
are those of tests/test_golden.py: the paper bed for 200 steps at 2 ms and the
demo case for 500 steps at 0.1 ms. Both layouts of the package are
understood (before and after the move into layers), so an old commit can be
timed beside this one.

    python scripts/bench_compile.py --out benchmarks/compile.md OLD_CHECKOUT .
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report import write_report  # noqa: E402

PROBE = r"""
import sys, time
root = sys.argv[1]
try:
    from bedsim.edge.case import load_case
    from bedsim.core.forcing import make_forcing
    from bedsim.commands.run import initial_grains
    from bedsim.driver.simulation import Simulation
except ImportError:  # the layout before the move into layers
    from bedsim.case import load_case
    from bedsim.forcing import make_forcing
    from bedsim.run import initial_grains
    from bedsim.simulation import Simulation
for name, steps in (("paper_mixed", 200), ("demo", 500)):
    case = load_case(f"{root}/configs/{name}.yaml")
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case), d50)
    sim.classify()
    t = time.perf_counter()
    sim.advance(steps)
    print(name, time.perf_counter() - t)
"""


def one(root: Path, cache: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=cache)
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", PROBE, str(root)], cwd=root, env=env,
                         capture_output=True, text=True, check=True).stdout
    res = {"process": time.perf_counter() - t}
    for line in out.splitlines():
        name, sec = line.split()
        res[name] = float(sec)
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkouts", nargs="+", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/compile.md"))
    args = ap.parse_args()
    rows = {c: {"cold": [], "warm": []} for c in args.checkouts}
    for _ in range(args.rounds):
        for c in args.checkouts:
            with tempfile.TemporaryDirectory() as cache:
                rows[c]["cold"].append(one(c.resolve(), cache))
                rows[c]["warm"].append(one(c.resolve(), cache))
    med = lambda runs, key: statistics.median(r[key] for r in runs)  # noqa: E731
    lines = ["# Compile time and warm run time", "",
             f"Medians of {args.rounds} rounds, checkouts alternating, one process each "
             "(python scripts/bench_compile.py). Cold: an empty kernel cache; warm: the "
             "same cache again. Seconds of wall time on this machine, one thread.", "",
             "| checkout | cold process | warm process | paper, 200 steps (warm) | "
             "demo, 500 steps (warm) |", "|---|---|---|---|---|"]
    for c, r in rows.items():
        lines.append(f"| {c} | {med(r['cold'], 'process'):.1f} | {med(r['warm'], 'process'):.1f}"
                     f" | {med(r['warm'], 'paper_mixed'):.2f} | {med(r['warm'], 'demo'):.2f} |")
    lines += ["", "Each round (seconds: cold and warm process, paper and demo stepping):",
              "", "| round | " + " | ".join(str(c) for c in rows) + " |",
              "|---|" + "---|" * len(rows)]
    for k in range(args.rounds):
        cells = [" / ".join(f"{rows[c][w][k][key]:.1f}" for w, key in
                            (("cold", "process"), ("warm", "process"), ("warm", "paper_mixed"),
                             ("warm", "demo"))) for c in rows]
        lines.append(f"| {k + 1} | " + " | ".join(cells) + " |")
    write_report(args.out, lines)


if __name__ == "__main__":
    main()
