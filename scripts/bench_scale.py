"""Cost against bed size: the paper's mixture from 1,000 to 100,000 grains.

Each size is a bed of the paper's lognormal mixture (configs/paper_mixed.yaml)
at the shipped bed's grains per unit area (1100 on 0.20 x 0.05 m), in a box
four times as long as wide, under its forcing (synthetic, u_bar = 0.70 m/s,
tau* about 0.12) at its 2 ms step. Writing no frames (the engine alone, as
``Simulation.advance``), each size runs ``--spin-up`` simulated seconds, then
``--stretch`` seconds timed with the process's CPU clock. Per size it
reports the CPU seconds per simulated second and per grain-step, per moving
grain-step and per resting grain looked at (the engine's event counters over
the timed stretch divide the CPU time by phase, from its cycle counters),
the fraction of grains moving, and the peak resident memory per grain. Each
size runs in its own process (``--one N``), so its memory is its own and the
compiled code is loaded from the cache, not counted; the first process may
compile it.

    python scripts/bench_scale.py                    # benchmarks/scale.md
    python scripts/bench_scale.py --sizes 1000 3000
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

AREA_PER_GRAIN = 0.20 * 0.05 / 1100  # [m2] the shipped paper bed's
SIZES = (1000, 3000, 10000, 30000, 100000)


def box_for(n):
    """``(L, W)`` [m] of a box with L = 4 W holding ``n`` grains at the paper
    bed's grains per unit area."""
    width = math.sqrt(n * AREA_PER_GRAIN / 4.0)
    return 4.0 * width, width


def one(n, spin_up, stretch):
    """Measure one size in this process; returns a dict."""
    import numpy as np

    from bedsim.commands.run import initial_grains
    from bedsim.commands.run import load_forcing as make_forcing
    from bedsim.core.step import diagnostics
    from bedsim.driver.simulation import Simulation
    from bedsim.edge.case import load_case

    length, width = box_for(n)
    sets = [f"domain.length={length!r}", f"domain.width={width!r}", f"bed.count={n}",
            f"time.duration={spin_up + stretch + 0.1!r}"]
    case = load_case(ROOT / "configs" / "paper_mixed.yaml", sets)
    t0 = time.process_time()
    grains, d50, _ = initial_grains(case)
    build_s = time.process_time() - t0
    sim = Simulation(case, grains, make_forcing(case), d50)
    sim.classify()
    sim.advance(int(round(spin_up / sim.dt)))
    before = sim.stats.copy()
    steps = int(round(stretch / sim.dt))
    moving = []
    t0 = time.process_time()
    for _ in range(10):
        sim.advance(steps // 10)
        moving.append(float(np.mean(sim.state < 4)))
    cpu = time.process_time() - t0
    d = sim.stats - before
    names = diagnostics.STAT_NAMES
    stat = {name: int(d[k]) for k, name in enumerate(names)}
    cycles = d[diagnostics.N_STATS:diagnostics.N_COUNTERS].astype(float)
    total = cycles[diagnostics.PHASE_GRID - diagnostics.N_STATS] + \
        cycles[diagnostics.PHASE_REST - diagnostics.N_STATS] + \
        cycles[diagnostics.PHASE_MOVING - diagnostics.N_STATS]
    share = {"grid": cycles[diagnostics.PHASE_GRID - diagnostics.N_STATS] / total,
             "rest": cycles[diagnostics.PHASE_REST - diagnostics.N_STATS] / total,
             "moving": cycles[diagnostics.PHASE_MOVING - diagnostics.N_STATS] / total}
    simulated = (steps // 10) * 10 * sim.dt
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"n": n, "length": length, "width": width, "build_cpu_s": build_s,
            "cpu_s": cpu, "simulated_s": simulated, "cpu_per_sim_s": cpu / simulated,
            "per_grain_step_us": 1e6 * cpu / (n * simulated / sim.dt),
            "per_moving_step_us": 1e6 * cpu * share["moving"] / max(stat["moving_grain_steps"], 1),
            "per_rest_eval_us": 1e6 * cpu * share["rest"] / max(stat["rest_evaluations"], 1),
            "moving_fraction": float(np.mean(moving)), "share": share,
            "moving_grain_steps": stat["moving_grain_steps"],
            "rest_evaluations": stat["rest_evaluations"],
            "peak_mb": peak_kb / 1024.0, "bytes_per_grain": peak_kb * 1024.0 / n}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--spin-up", type=float, default=0.2, help="simulated s before timing")
    ap.add_argument("--stretch", type=float, default=0.2, help="simulated s timed")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--note", default="", help="a sentence on the conditions, for the report")
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "scale.md"))
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.spin_up, args.stretch)))
        return
    rows = []
    for n in args.sizes:
        wall = time.perf_counter()
        proc = subprocess.run([sys.executable, __file__, "--one", str(n), "--spin-up",
                               str(args.spin_up), "--stretch", str(args.stretch)],
                              capture_output=True, text=True, check=True)
        row = json.loads(proc.stdout.strip().splitlines()[-1])
        row["wall_s"] = time.perf_counter() - wall
        rows.append(row)
        print(f"{n} grains: {row['cpu_per_sim_s']:.1f} CPU s per simulated s, "
              f"{row['per_moving_step_us']:.0f} us per moving grain-step", flush=True)
    import numpy as np
    lines = [
        "# Cost against bed size", "",
        f"Made by `scripts/bench_scale.py` on {platform.node() or 'this machine'} "
        f"({platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}), {time.strftime('%Y-%m-%d')}. The paper's mixture at the "
        "shipped bed's grains per unit area, boxes with L = 4 W, its synthetic forcing "
        f"(tau* about 0.12) at 2 ms; {args.spin_up:g} s of spin-up, then {args.stretch:g} s "
        "timed with the process's CPU clock, no frames written, one process per size "
        "(single thread). Per moving grain-step and per resting grain looked at: the CPU "
        "time of the moving and the resting phases (the engine's cycle counters) over the "
        "engine's counts of each. One measurement per size, on a shared machine. "
        + args.note, "",
        "| grains | box L x W [m] | moving | CPU s per simulated s | us per grain-step "
        "| us per moving grain-step | us per resting grain looked at | moving / resting / "
        "cell list share | peak memory [MB] | kB per grain | bed build CPU s |",
        "|---:|---|---:|---:|---:|---:|---:|---|---:|---:|---:|"]
    for r in rows:
        sh = r["share"]
        lines.append(
            f"| {r['n']} | {r['length']:.2f} x {r['width']:.3f} "
            f"| {100 * r['moving_fraction']:.1f} % "
            f"| {r['cpu_per_sim_s']:.1f} | {r['per_grain_step_us']:.2f} "
            f"| {r['per_moving_step_us']:.0f} | {r['per_rest_eval_us']:.1f} "
            f"| {100 * sh['moving']:.0f} / {100 * sh['rest']:.0f} / {100 * sh['grid']:.0f} % "
            f"| {r['peak_mb']:.0f} | {r['bytes_per_grain'] / 1e3:.1f} | {r['build_cpu_s']:.1f} |")
    lo = min(rows, key=lambda r: r["n"])
    hi = max(rows, key=lambda r: r["n"])
    lines += ["", f"From {lo['n']} to {hi['n']} grains the cost per moving grain-step changes "
              f"{hi['per_moving_step_us'] / lo['per_moving_step_us']:.2f} times and per resting "
              f"grain looked at {hi['per_rest_eval_us'] / lo['per_rest_eval_us']:.2f} times."]
    if hi["n"] > lo["n"]:
        # the interpreter, numpy and the compiled code take the same at every
        # size: the memory a grain costs is the slope between the sizes
        slope = (hi["peak_mb"] - lo["peak_mb"]) * 1024.0 ** 2 / (hi["n"] - lo["n"])
        lines.append(f"The peak memory grows by {slope / 1e3:.1f} kB per grain between them "
                     f"(the first size's {lo['peak_mb']:.0f} MB being mostly the interpreter "
                     "and the compiled code).")
    lines.append("")
    Path(args.output).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
