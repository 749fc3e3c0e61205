"""Benchmark of bed building: geometric sequential deposition and rest states.

Measures, for N = 1,000, 10,000 and 100,000 uniform 5 mm grains dropped into
a square periodic box sized so the bed is about five grains deep
(L = W = sqrt(N (pi/6) D^3 / (phi 5 D)), phi = 0.58):

- wall time of ``bedsim.deposition.deposit_bed`` (median of R repetitions,
  a different drop seed each; ``time.perf_counter``), as grains per second
  and microseconds per grain;
- wall time of one ``bedsim.bed.rest_states`` call on the first bed;
- mean fall/roll legs per grain, and that every drop came to rest (status 0);
- the bulk packing fraction in the slab z = 2D .. z_top - 3D (z_top: highest
  grain top), sphere volumes cut exactly at the slab faces (spherical caps);
- peak resident memory (``ru_maxrss``) of the process.

Each N runs in a fresh subprocess (``--one N --repeat R``), so the peak memory
is per size; the JIT is warmed up on a 200-grain bed before timing. The
parent collects the JSON lines, prints a Markdown report and writes it to
``--out``. The requirement checked (reported, never failing the exit status):
cost per grain flat within 1.5x from 1,000 to 100,000 grains.

    python scripts/bench_build.py [--quick] [--out benchmarks/build_bed.md]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

D = 5e-3  # m, grain diameter
PHI = 0.58  # packing fraction used to size the box
DEPTH = 5  # bed depth in grains
TOL = 1e-9  # m, touching tolerance
RATIO_LIMIT = 1.5
REQUIREMENT = "cost per grain flat within 1.5x from 1,000 to 100,000 (no all-pairs search)"


def box_length(n):
    """Edge [m] of the square box that holds ``n`` grains about DEPTH grains deep."""
    return float(np.sqrt(n * (np.pi / 6.0) * D**3 / (PHI * DEPTH * D)))


def slab_packing(pos, radius, z0, z1):
    """Solid fraction of the slab ``z0 <= z <= z1`` of the box (exact caps)."""
    def below(h):  # volume of each sphere under the plane z = h
        t = np.clip(h - (pos[:, 2] - radius), 0.0, 2.0 * radius)
        return np.pi * t * t * (3.0 * radius - t) / 3.0
    return float(np.sum(below(z1) - below(z0)))


def run_one(n, repeat):
    """Time one size in this process; print one JSON line."""
    from bedsim.build.bed import rest_states
    from bedsim.build.geometric import deposit_bed

    warm = 200
    lw = box_length(warm)
    rng = np.random.default_rng(12345)
    deposit_bed(np.full(warm, D), rng.random((warm, 2)) * lw, lw, lw, TOL)
    p, _, _, _ = deposit_bed(np.full(warm, D), rng.random((warm, 2)) * lw, lw, lw, TOL)
    rest_states(p, np.full(warm, D), lw, lw, TOL)
    rss_warm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    length = box_length(n)
    diam = np.full(n, D)
    times, legs, bad, first = [], [], 0, None
    for rep in range(repeat):
        drops = np.random.default_rng(1000 + rep).random((n, 2)) * length
        t0 = time.perf_counter()
        pos, status, leg, _grid = deposit_bed(diam, drops, length, length, TOL)
        times.append(time.perf_counter() - t0)
        legs.append(float(leg.mean()))
        bad += int(np.count_nonzero(status))
        if first is None:
            first = pos
    t0 = time.perf_counter()
    state, ncont = rest_states(first, diam, length, length, TOL)
    t_rest = time.perf_counter() - t0

    radius = diam / 2.0
    z_top = float(np.max(first[:, 2] + radius))
    z0, z1 = 2.0 * D, z_top - 3.0 * D
    phi = (slab_packing(first, radius, z0, z1) / (length * length * (z1 - z0))
           if z1 > z0 else float("nan"))
    t_med = float(np.median(times))
    print(json.dumps(dict(
        n=n, repeat=repeat, length=length, t_median=t_med, t_all=times, t_rest=t_rest,
        legs=float(np.mean(legs)), bad=bad, phi=phi, slab=[z0 / D, z1 / D],
        z_top=z_top / D, mean_contacts=float(ncont.mean()), rss_warm_mib=rss_warm,
        rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)))


def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def report(results, quick):
    import numba

    lines = [
        "# Bed building benchmark (geometric sequential deposition)", "",
        f"- Date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}",
        f"- Machine: {platform.platform()}; CPU: {cpu_model()} ({os.cpu_count()} logical CPUs)",
        f"- Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}",
        f"- Grains: uniform D = {D * 1e3:g} mm, square periodic box L = W = "
        f"sqrt(N (pi/6) D^3 / ({PHI} * {DEPTH} D)), tol = {TOL:g} m, drops from "
        "numpy.random.default_rng(1000 + repetition)",
        "- Times are medians of R repetitions (different seeds) of `deposit_bed`, "
        "on a shared, noisy machine, single thread, after a 200-grain JIT warm-up; "
        "`rest_states` is timed once. Peak RSS is per size (one subprocess each; "
        "a priming run fills numba's disk cache first, and the RSS high-water mark "
        "after the warm-up is shown too, so the bed's own memory is the difference).",
        "- Packing fraction: slab z = 2D .. z_top - 3D of the first bed "
        "(z_top = highest grain top), spheres cut exactly at the slab faces.",
        "",
        "| N | L [mm] | R | deposit_bed median [s] | grains/s | us/grain | rest_states [s] "
        "| legs/grain | slab [D] | packing | RSS warm / peak [MiB] | status |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---|",
    ]
    for r in results:
        ok = "all 0" if r["bad"] == 0 else f"FAIL: {r['bad']} non-zero"
        lines.append(
            f"| {r['n']:,} | {r['length'] * 1e3:.1f} | {r['repeat']} | {r['t_median']:.3f} "
            f"| {r['n'] / r['t_median']:,.0f} | {1e6 * r['t_median'] / r['n']:.1f} "
            f"| {r['t_rest']:.3f} | {r['legs']:.2f} | {r['slab'][0]:.1f}-{r['slab'][1]:.1f} "
            f"| {r['phi']:.3f} | {r['rss_warm_mib']:.0f} / {r['rss_mib']:.0f} | {ok} |")
    lines.append("")
    by_n = {r["n"]: r for r in results}
    if 1000 in by_n and 100000 in by_n:
        per = {n: by_n[n]["t_median"] / n for n in (1000, 100000)}
        ratio = per[100000] / per[1000]
        verdict = "PASS" if ratio <= RATIO_LIMIT else "FAIL"
        lines += [f"Cost per grain, 100,000 vs 1,000: {ratio:.2f}x "
                  f"({1e6 * per[100000]:.1f} vs {1e6 * per[1000]:.1f} us/grain).", "",
                  f"**{verdict}**: {REQUIREMENT}.", ""]
    elif quick:
        big = max(by_n)
        ratio = (by_n[big]["t_median"] / big) / (by_n[1000]["t_median"] / 1000)
        lines += [f"Quick run: cost per grain, {big:,} vs 1,000: {ratio:.2f}x "
                  f"(no verdict; the requirement is checked at 100,000).", ""]
    if any(r["bad"] for r in results):
        lines += ["**FAIL**: some drops did not come to rest (status != 0).", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--one", type=int, help="run one size in this process (internal)")
    ap.add_argument("--repeat", type=int, help="repetitions per size")
    ap.add_argument("--quick", action="store_true", help="N = 1,000 and 10,000, R = 3")
    ap.add_argument("--out", default="benchmarks/build_bed.md")
    args = ap.parse_args()
    if args.one is not None:
        run_one(args.one, args.repeat or (5 if args.one <= 10000 else 3))
        return 0
    sizes = [1000, 10000] if args.quick else [1000, 10000, 100000]
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [sys.executable, os.path.abspath(__file__), "--one"]
    subprocess.run(cmd + ["200", "--repeat", "1"], env=env, check=True,
                   capture_output=True)  # compile once, so every size loads from cache
    results = []
    for n in sizes:
        repeat = args.repeat or (3 if args.quick else (5 if n <= 10000 else 3))
        print(f"N = {n:,}, R = {repeat} ...", file=sys.stderr, flush=True)
        out = subprocess.run(cmd + [str(n), "--repeat", str(repeat)], env=env, check=True,
                             capture_output=True, text=True).stdout
        results.append(json.loads(out.strip().splitlines()[-1]))
    text = report(results, args.quick)
    print(text)
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "\n")
    print(f"written {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
