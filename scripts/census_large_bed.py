"""The paper's 1.00 x 0.10 m bed from a stored frame: a census of the moving
grains every 0.05 s (benchmarks/large_bed.md, "Clusters without a cap").

Loads ``--frame`` (an ``.npz`` with ``pos``, ``vel``, ``diameter`` and
``fixed``; by default the crowded frame of the test data, t = 3.2 s of a
run of ``configs/paper_mixed_large.yaml``), applies ``--set`` overrides to
that case (the synthetic series starts again from its beginning), and
advances ``--duration`` seconds. At every census: the grains in the moving
states in both frames, those of them whose position changed by less than
1e-9 m (unmoved), their mean downstream move [mm] and the largest group of
moving grains that the engine's ``find_clusters`` forms. At the end, the
engine's event counters, the ledger's remainder, the wall time and the
wall time per moving grain-step, written as JSON to ``-o``.

``--tree`` runs the ``bedsim`` of another source tree (a copy of an earlier
commit, say), so that two engines can be run side by side from one frame:

    python scripts/census_large_bed.py --set forcing.scale=1.2047 -o new.json &
    python scripts/census_large_bed.py --tree ../before --set forcing.scale=1.2047 \\
        -o before.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STEPS_PER_CENSUS = 25  # 0.05 s at the case's 2 ms
STILL = 1e-9  # [m] a move below it is none


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frame", type=Path, default=ROOT / "tests/data/paper_mixed_large_t3.2.npz")
    ap.add_argument("--case", type=Path, default=ROOT / "configs/paper_mixed_large.yaml")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a case key to override (repeatable)")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated seconds [s]")
    ap.add_argument("--tree", type=Path, help="the source tree whose bedsim runs")
    ap.add_argument("-o", "--out", type=Path, required=True, help="JSON results")
    args = ap.parse_args(argv)
    if args.tree:
        # the installed (editable) bedsim would shadow the other tree's
        sys.meta_path = [f for f in sys.meta_path if "editable" not in type(f).__module__]
        sys.path.insert(0, str(args.tree.resolve()))
    import numpy as np

    from bedsim.build.grains import median_by_volume
    from bedsim.core.forcing import make_forcing
    from bedsim.core.records import Grains
    from bedsim.core.step.cluster import ROOT as CL_ROOT
    from bedsim.core.step.cluster import find_clusters
    from bedsim.core.step.loop import step_slack
    from bedsim.driver.simulation import Simulation
    from bedsim.edge.case import load_case

    case = load_case(args.case, sets=args.set)
    a = np.load(args.frame)
    grains = Grains(pos=a["pos"], vel=a["vel"], diameter=a["diameter"], fixed=a["fixed"])
    sim = Simulation(case, grains, make_forcing(case), median_by_volume(a["diameter"]))
    sim.classify()
    sim.advance(1)  # compiled before the clock starts
    n, length = len(sim.radius), case.domain.length
    rows = []
    wall0 = time.perf_counter()
    steps0 = sim.stats_dict()["moving_grain_steps"]
    for f in range(int(round(args.duration / (STEPS_PER_CENSUS * sim.prm.dt)))):
        before, moving_before = sim.pos.copy(), sim.state < 4
        tw = time.perf_counter()
        sim.advance(STEPS_PER_CENSUS)
        wall = time.perf_counter() - tw
        moving = moving_before & (sim.state < 4)
        unmoved = (np.max(np.abs(sim.pos - before), axis=1) < STILL) & moving
        dx = (sim.pos[moving, 0] - before[moving, 0] + 0.5 * length) % length - 0.5 * length
        cl = np.zeros((5, n), dtype=np.int64)
        find_clusters(sim.grains, sim.filled_grid(), sim.prm, step_slack(sim.grains, sim.prm),
                      np.empty(n, dtype=np.int64), cl, np.zeros_like(sim.stats))
        now = sim.state < 4
        # t: since the census began (one step after the frame)
        rows.append(dict(t_s=round((f + 1) * STEPS_PER_CENSUS * sim.prm.dt, 6),
                         moving=int(moving.sum()), unmoved=int(unmoved.sum()),
                         move_mm=float(dx.mean() * 1e3) if moving.any() else 0.0,
                         largest_cluster=int(np.bincount(cl[CL_ROOT][now]).max()) if now.any()
                         else 0, wall_s=wall))
        print(rows[-1], flush=True)
    stats = sim.stats_dict()
    wall = time.perf_counter() - wall0
    steps = stats["moving_grain_steps"] - steps0
    out = dict(frame=str(args.frame), sets=args.set, tree=str(args.tree or ROOT), rows=rows,
               wall_s=wall, moving_grain_steps=steps,
               us_per_moving_grain_step=1e6 * wall / max(steps, 1),
               stats={k: float(v) for k, v in stats.items()},
               ledger_unaccounted_relative=float(sim.momentum_budget()["unaccounted_relative"]))
    args.out.write_text(json.dumps(out, indent=1))
    print(f"{wall:.0f} s, {out['us_per_moving_grain_step']:.0f} us per moving grain-step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
