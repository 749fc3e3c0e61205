"""A long run under steady forcing: does transport hold up?

The paper found that "longer time series result in reduced transport rates"
as grains that met each other jammed one after another. This runs
``bedsim run`` of the shipped paper bed (configs/paper_mixed.yaml, tau* about
0.12, its synthetic series statistically steady) for ``--duration``
simulated seconds with each engine of ``--engines`` (one process each, the
same bed and series), and compares the mean phi_s over the last third of the
window after ``flux.spin_up`` with that over the first third: the
difference, and two standard errors of it, each third's standard error from
its bins' variance over an effective number of bins ``n (1 - rho) / (1 + rho)``
(``rho`` the lag-1 autocorrelation of the window's bins;
:func:`bedsim.analysis.summary.drift_of_thirds`). The test
``tests/test_engine_runs.py::test_a_long_run_under_steady_forcing_keeps_its_transport``
makes the same comparison over 12 s; this resolves a smaller drift.
Jams per moving grain-step are those of the whole run (the run file does
not hold them by third). Writes a Markdown report.

    python scripts/long_run.py --duration 60 --engines cluster-step-end -o benchmarks/long_run.md
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bedsim.analysis.summary import drift_of_thirds  # noqa: E402
from bedsim.io.netcdf import after_spin_up  # noqa: E402
from report import ENGINES, write_report  # noqa: E402  (scripts/report.py)

SPIN_UP = 0.5  # s


def run_engine(name, args, work):
    """One ``bedsim run`` of the engine; its results as a dict (also kept
    as JSON beside the report, so that a report can be written again)."""
    import netCDF4

    out = work / f"{name}-s{args.seed}-{args.duration:g}s.json"
    if out.exists():
        return json.loads(out.read_text())
    nc = work / f"{name}.nc"
    sets = ENGINES[name] + [f"seed={args.seed}", f"time.duration={args.duration}",
                            f"flux.spin_up={SPIN_UP}", "time.output_interval=0.5"]
    cmd = [sys.executable, "-m", "bedsim", "run", str(ROOT / "configs" / "paper_mixed.yaml"),
           "-q", "-o", str(nc)]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env)
    wall = time.perf_counter() - t0
    with netCDF4.Dataset(nc) as ds:
        t_end = ds["flux_time"][:].filled(np.nan)
        phi = ds["phi_s"][:].filled(np.nan)
        width = float(t_end[1] - t_end[0])
        row = {"engine": name, "sets": sets, "wall_s": wall,
               "t_end": t_end.tolist(), "phi_s": phi.tolist(), "bin": width,
               "tau_star": float(ds.getncattr("tau_star")),
               "jams": int(ds.getncattr("stat_jams")),
               "moving_grain_steps": int(ds.getncattr("stat_moving_grain_steps")),
               "unaccounted": float(ds.getncattr("momentum_unaccounted"))}
    nc.unlink()
    out.write_text(json.dumps(row))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated s per run")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--engines", default="cluster-step-end",
                    help=f"comma-separated, of {', '.join(ENGINES)}")
    ap.add_argument("--work", default=str(ROOT / "benchmarks" / "long_run"),
                    help="folder of the per-run JSON results (runs already there are reused)")
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "long_run.md"))
    args = ap.parse_args()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    rows = [run_engine(e.strip(), args, work) for e in args.engines.split(",") if e.strip()]
    lines = ["# A long run under steady forcing", "",
             f"Written by `scripts/long_run.py`. The shipped paper bed (configs/paper_mixed.yaml, "
             f"synthetic forcing, tau* {rows[0]['tau_star']:.3f}), seed {args.seed}, "
             f"{args.duration:g} simulated s at its dt = 2 ms, spin-up 0.5 s. phi_s per flux bin "
             "of the run file; the window's first and last thirds compared, with two standard "
             "errors of their difference (each third's bin variance over n (1 - rho) / (1 + rho) "
             "effective bins, rho the lag-1 autocorrelation of the window).", "",
             "| engine | bins | phi_s window | first third | last third | last - first "
             "| 2 s.e. | rho | verdict | jams per moving grain-step | ledger remainder "
             "| wall s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"]
    courses = []
    for r in rows:
        t_end, phi = np.asarray(r["t_end"]), np.asarray(r["phi_s"])
        window = phi[after_spin_up(t_end, 0.0, SPIN_UP)]  # a fresh run starts at 0
        first, last, noise, rho = drift_of_thirds(window)
        verdict = ("lower beyond noise" if last - first < -noise else
                   "higher beyond noise" if last - first > noise else "within noise")
        lines.append(f"| {r['engine']} | {len(window)} | {window.mean():.4f} | {first:.4f} "
                     f"| {last:.4f} | {last - first:+.4f} | {noise:.4f} | {rho:.2f} | {verdict} "
                     f"| {r['jams'] / max(1, r['moving_grain_steps']):.2e} "
                     f"| {r['unaccounted']:.1e} | {r['wall_s']:.0f} |")
        # the window in blocks of about 10 % of it, to show the course
        k = max(1, len(window) // 10)
        blocks = [window[i:i + k].mean() for i in range(0, len(window) - k + 1, k)]
        courses.append(f"- {r['engine']}, mean phi_s in blocks of {k * r['bin']:g} s: "
                       + ", ".join(f"{b:.3f}" for b in blocks))
    lines += ["", "The window's course:", ""] + courses
    write_report(args.output, lines)


if __name__ == "__main__":
    main()
