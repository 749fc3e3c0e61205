"""Speed against error of the time step on the paper-size mixed bed.

For each time step ``dt`` in ``--dts`` and each member of a small ensemble
(case seeds 1..M: each seed is its own bed and its own turbulent series),
runs configs/paper_mixed.yaml for ``--duration`` simulated seconds and
measures, over ``[--skip, --duration]``:

- the mean transport rate q [m2/s] (net volume through x = L per unit width
  and time) and phi_s (Eq. 52);
- the mean number of grains in motion;
- the engine's jams and event-cap hits per moving grain-second (grains that
  stop in place: a model artefact whose rate can depend on dt);
- the deepest overlap at the end [m] and whether any position is NaN;
- simulated seconds per wall second (engine only, compiled code warm).

The forcing of one seed is sampled at 1e-4 s whatever dt is
(``make_forcing(case, sample_dt=1e-4)``), so every dt of a member sees the
same turbulent series and the same bed: the difference of a statistic
between two dt of one member is the error of the larger step plus the
chaotic divergence of two trajectories that differ from the first
collision on. The report gives, per dt, the mean over members of that
paired difference against the smallest dt with its standard error, next to
the spread of the statistic between members (what another realisation of
the same flow would give). A twin of each member at the smallest dt, with
``collisions.tolerance`` 1 % larger, measures the chaotic divergence alone:
a paired difference at a larger dt that is no bigger than the twin's is not
an error of the step. Writes a Markdown report (default
benchmarks/dt.md). Single thread per run; `--jobs` runs several at once.
"""

from __future__ import annotations

import argparse
import datetime as dt_
import os
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from bedsim.commands.run import initial_grains, phi_scale, shields  # noqa: E402
from bedsim.commands.run import load_forcing as make_forcing  # noqa: E402
from bedsim.driver.simulation import Simulation  # noqa: E402
from bedsim.edge.case import load_case  # noqa: E402
from report import write_report  # noqa: E402  (scripts/report.py)

SAMPLE_DT = 1.0e-4  # [s] spacing of the forcing samples, the same for every dt
TWIN_TOL = 1.01e-9  # [m] collisions.tolerance of the twins (the case's is 1e-9)
CASE = ROOT / "configs" / "paper_mixed.yaml"


def deepest_overlap(sim):
    """Largest overlap [m] between two grains or a grain and the floor (0 if none)."""
    L, W = sim.case.domain.length, sim.case.domain.width
    pos = sim.pos.copy()
    pos[:, 0] %= L
    pos[:, 1] %= W
    tree = cKDTree(pos, boxsize=[L, W, 1e6])
    pairs = tree.query_pairs(2.0 * float(sim.radius.max()), output_type="ndarray")
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d[:, 0] -= L * np.round(d[:, 0] / L)
    d[:, 1] -= W * np.round(d[:, 1] / W)
    gap = np.linalg.norm(d, axis=1) - sim.radius[pairs[:, 0]] - sim.radius[pairs[:, 1]]
    floor = pos[:, 2] - sim.radius
    return max(0.0, -float(gap.min()) if len(gap) else 0.0, -float(floor.min()))


def member(dt, seed, duration, skip, sets=()):
    """One run; its statistics over [skip, duration]."""
    case = load_case(CASE, [f"time.dt={dt}", f"seed={seed}", f"time.duration={duration}",
                            *sets])
    forcing = make_forcing(case, sample_dt=SAMPLE_DT)
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, forcing, d50)
    sim.classify()
    sim.advance(int(round(skip / dt)))
    sim.take_crossing()
    s0 = sim.stats_dict()
    steps = int(round((duration - skip) / dt))
    t0 = time.perf_counter()
    sim.advance(steps)
    wall = time.perf_counter() - t0
    s1 = sim.stats_dict()
    span = steps * dt
    moving_steps = s1["moving_grain_steps"] - s0["moving_grain_steps"]
    q = sim.take_crossing() / (case.domain.width * span)
    return dict(
        q=q, phi=q / phi_scale(case, d50), tau=shields(case, forcing, d50),
        moving=moving_steps / steps, rate=span / wall,
        jams=(s1["jams"] - s0["jams"]) / max(moving_steps * dt, 1e-300),
        caps=(s1["event_cap_hits"] - s0["event_cap_hits"]) / max(moving_steps * dt, 1e-300),
        overlap=deepest_overlap(sim), tol=case.collisions.tolerance,
        finite=bool(np.isfinite(sim.pos).all() and np.isfinite(sim.vel).all()))


def _member(task):
    return member(*task)


def ratio(a, b):
    """a / b, NaN where b is 0 (a window without transport)."""
    return a / b if b != 0 else float("nan")


def mean_se(values):
    """Mean and standard error of the mean."""
    a = np.asarray(list(values), dtype=float)
    se = a.std(ddof=1) / len(a) ** 0.5 if len(a) > 1 else float("nan")
    return float(a.mean()), float(se)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "dt.md"))
    ap.add_argument("--dts", default="1e-4,2e-4,5e-4,1e-3,2e-3",
                    help="time steps [s], comma-separated; the first is the reference")
    ap.add_argument("--members", type=int, default=4, help="ensemble size (case seeds 1..M)")
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run")
    ap.add_argument("--skip", type=float, default=0.5,
                    help="simulated seconds left out of the statistics (start-up transient)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs at once, each in its own process on one core (their speeds "
                         "are then measured side by side)")
    args = ap.parse_args()
    dts = [float(s) for s in args.dts.split(",")]
    seeds = list(range(1, args.members + 1))
    member(dts[-1], seeds[0], 0.02, 0.01)  # compiles the kernels outside the timings
    twin = "twin"
    keys = [(dt, seed) for dt in [*dts, twin] for seed in seeds]
    tasks = [(dts[0] if dt == twin else dt, seed, args.duration, args.skip,
              [f"collisions.tolerance={TWIN_TOL}"] if dt == twin else []) for dt, seed in keys]
    runs = {}
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for key, r in zip(keys, pool.map(_member, tasks)):
            runs[key] = r
            print(f"dt={key[0]} seed={key[1]}: q={r['q']:.3e} m2/s moving={r['moving']:.1f} "
                  f"rate={r['rate']:.4f} sim s/wall s", flush=True)
    ref = dts[0]
    tau = statistics.fmean(runs[ref, s]["tau"] for s in seeds)
    lines = [
        "# Speed against error of the time step (paper-size mixed bed)", "",
        f"- Date: {dt_.datetime.now(dt_.UTC).replace(microsecond=0).isoformat()}",
        f"- Machine: {platform.platform()}, {os.cpu_count()} logical CPUs, Python "
        f"{platform.python_version()}, numpy {np.__version__}; single thread per run, "
        f"{args.jobs} run(s) at once",
        f"- Case: configs/paper_mixed.yaml (1100 grains, synthetic forcing, intensity 0.29, "
        f"integral time 0.1 s), tau* = {tau:.3f} (mean over members)",
        f"- Ensemble: {len(seeds)} members (case seeds {seeds[0]}..{seeds[-1]}: each its own "
        f"bed and turbulent series); the forcing sampled at {SAMPLE_DT:g} s for every dt, so "
        f"all dt of a member see the same series and bed",
        f"- Each run: {args.duration:g} simulated s; statistics over "
        f"[{args.skip:g}, {args.duration:g}] s; speed is the engine's alone (no output frames)",
        f"- Made by `python scripts/bench_dt.py --dts {args.dts} --members {args.members} "
        f"--duration {args.duration:g} --skip {args.skip:g} --jobs {args.jobs}`",
        "",
        "Per dt: mean over members; `paired diff.` is the mean over members of the "
        f"member's value minus its value at dt = {ref:g} s, relative to the mean at "
        f"{ref:g} s, with its standard error; `spread` is the standard deviation between "
        "members at that dt, relative to its mean. The twin row is the smallest dt again with "
        f"`collisions.tolerance` {TWIN_TOL:g} m instead of 1e-9: its paired difference is "
        "the chaotic divergence of two runs of the same physics.",
        "",
        "| dt [s] | sim s / wall s | speed-up | q [m2/s] | phi_s | q paired diff. | q spread "
        "| moving grains | moving paired diff. | jams / moving grain-s | event caps / moving "
        "grain-s | deepest overlap / tol | all finite |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    rate_ref = statistics.median(runs[ref, s]["rate"] for s in seeds)
    for dt in [*dts, twin]:
        rs = [runs[dt, s] for s in seeds]
        rate = statistics.median(r["rate"] for r in rs)
        name = f"{ref:g} (twin)" if dt == twin else f"{dt:g}"
        cols = [name, f"{rate:.4f}", f"{rate / rate_ref:.1f}x"]
        q, _ = mean_se([r["q"] for r in rs])
        phi, _ = mean_se([r["phi"] for r in rs])
        q_ref = statistics.fmean(runs[ref, s]["q"] for s in seeds)
        dq, dq_se = mean_se([ratio(runs[dt, s]["q"] - runs[ref, s]["q"], q_ref) for s in seeds])
        spread = ratio(float(np.std([r["q"] for r in rs], ddof=1)), q)
        mv, _ = mean_se([r["moving"] for r in rs])
        m_ref = statistics.fmean(runs[ref, s]["moving"] for s in seeds)
        dm, dm_se = mean_se([ratio(runs[dt, s]["moving"] - runs[ref, s]["moving"], m_ref)
                             for s in seeds])
        cols += [f"{q:.3e}", f"{phi:.4f}",
                 "-" if dt == ref else f"{dq:+.1%} ± {dq_se:.1%}", f"{spread:.1%}",
                 f"{mv:.0f}", "-" if dt == ref else f"{dm:+.1%} ± {dm_se:.1%}",
                 f"{statistics.fmean(r['jams'] for r in rs):.0f}",
                 f"{statistics.fmean(r['caps'] for r in rs):.1f}",
                 f"{max(r['overlap'] / r['tol'] for r in rs):.2f}",
                 "yes" if all(r["finite"] for r in rs) else "**no**"]
        lines.append("| " + " | ".join(cols) + " |")
    lines += ["", "Per member (q [m2/s], grains moving, sim s / wall s):", "",
              "| dt [s] | " + " | ".join(f"seed {s}" for s in seeds) + " |",
              "|---:|" + "---|" * len(seeds)]
    for dt in [*dts, twin]:
        name = f"{ref:g} (twin)" if dt == twin else f"{dt:g}"
        lines.append(f"| {name} | " + " | ".join(
            f"{runs[dt, s]['q']:.3e}, {runs[dt, s]['moving']:.0f}, {runs[dt, s]['rate']:.4f}"
            for s in seeds) + " |")
    write_report(args.out, lines)


if __name__ == "__main__":
    main()
