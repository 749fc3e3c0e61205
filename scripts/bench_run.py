"""Benchmark of `bedsim run` on the paper-size mixed bed.

Measures, for configs/paper_mixed.yaml (1100 grains of the paper's lognormal
mixture, L = 0.20 m, W = 0.05 m; synthetic forcing, intensity 0.29, integral
time 0.1 s, u_bar = 0.70 m/s, tau* about 0.12):

- simulated seconds per wall second of one whole `bedsim run` of 5
  simulated seconds (what the target asks for; `--no-whole` skips it);
- simulated seconds per wall second and grain-steps per second over timed
  stretches (median of R repetitions of a stretch of simulated time, after
  a warm-up that compiles the kernels), at the case's dt and at the others
  of `--dts`;
- the mean fraction of grains in motion;
- the share of the time per phase: the engine's phases from cycle counters
  inside the compiled step (bedsim.jit.cycles), and the per-frame work of
  `bedsim run` (contact counts and the hiding sample) timed from Python;
- the engine's event counters per moving grain-step;
- the same for a bed three times as deep (3300 grains, same box): resting and
  locked grains should add next to nothing;
- the engines for contacts among moving grains side by side (`--engines`):
  the binary engine and clusters of touching moving grains, at the case's
  dt and at 0.1 ms, on one forcing series: simulated s per wall s, cost
  per moving grain-step, binary impacts and jams.

Single thread, shared machine: numbers are medians, and the two beds are
measured in one run so their ratio is fair. Writes a Markdown report
(default benchmarks/run.md).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from bedsim.commands.run import initial_grains, shields  # noqa: E402
from bedsim.commands.run import load_forcing as make_forcing  # noqa: E402
from bedsim.core.jit import cycles  # noqa: E402
from bedsim.driver.simulation import Schedule, Simulation  # noqa: E402
from bedsim.edge.case import load_case  # noqa: E402
from report import ENGINES, write_report  # noqa: E402  (scripts/report.py)


def measure(sets, stretch, repeats, warmup, sample_dt=None):
    """Timed stretches of the paper case with ``--set`` overrides ``sets``;
    ``sample_dt`` [s] spaces the forcing samples (default forcing.sample_interval)."""
    case = load_case(ROOT / "configs" / "paper_mixed.yaml", sets)
    forcing = make_forcing(case, sample_dt)
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, forcing, d50)
    sim.classify()
    steps = int(round(stretch / sim.dt))
    every = max(1, int(round(case.time.output_interval / sim.dt)))
    sim.advance(int(round(warmup / sim.dt)))
    sim.sample_hiding()  # compiles the per-frame kernels outside the timed stretches
    sim.contacts_now()
    rates, moving, stopped = [], [], []
    stats0 = sim.stats_dict()
    phases0 = sim.phase_cycles()
    engine_cycles = 0
    frame_wall = engine_wall = 0.0
    for _ in range(repeats):
        before = sim.stats_dict()["moving_grain_steps"]
        in_frames = [0.0, 0]  # wall s and cycles spent at the frames

        def frame(in_frames=in_frames):
            t1, c1 = time.perf_counter(), cycles()
            sim.sample_hiding()  # what `bedsim run` does at every output frame
            sim.contacts_now()
            moving_now = sim.state < 4
            stopped_now = int((moving_now & ~sim.vel.any(axis=1)).sum())
            stopped.append(stopped_now / max(int(moving_now.sum()), 1))
            in_frames[0] += time.perf_counter() - t1
            in_frames[1] += cycles() - c1

        # the driver's own schedule: frames every output_interval, no flushes
        schedule = Schedule(total=sim.step + steps, frame_every=every, bin_every=steps,
                            flush_frames=2**62)
        t0, c0 = time.perf_counter(), cycles()
        sim.run(schedule, on_frame=frame)
        wall = time.perf_counter() - t0
        engine_cycles += cycles() - c0 - in_frames[1]
        engine_wall += wall - in_frames[0]
        frame_wall += in_frames[0]
        rates.append(stretch / wall)
        moving.append((sim.stats_dict()["moving_grain_steps"] - before) / steps / len(sim.radius))
    counts = {k: v - stats0[k] for k, v in sim.stats_dict().items()}
    total = engine_wall + frame_wall
    shares = {k: (v - phases0[k]) / engine_cycles * engine_wall / total
              for k, v in sim.phase_cycles().items()}
    shares["output frames (contacts, hiding sample; Python)"] = frame_wall / total
    return dict(n=len(sim.radius), tau=shields(case, forcing, d50), rate=statistics.median(rates),
                rates=rates, moving=float(np.mean(moving)), counts=counts, shares=shares,
                grain_steps=statistics.median(rates) / sim.dt * len(sim.radius), dt=sim.dt,
                fixed=int(grains.fixed.sum()), wall=total, stopped=float(np.mean(stopped)),
                budget=sim.momentum_budget(), simulated=sim.time)


def whole_run(sets=()):
    """Wall time [s] of one whole `bedsim run` of configs/paper_mixed.yaml
    with ``--set`` overrides ``sets`` (5 simulated s, output included, from
    a built bed), and its simulated s."""
    import subprocess
    import tempfile

    case_file = str(ROOT / "configs" / "paper_mixed.yaml")
    case = load_case(case_file, list(sets))
    extra = [a for s in sets for a in ("--set", s)]
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "bedsim"]
        subprocess.run(cmd + ["build-bed", case_file, "-o", f"{tmp}/bed.nc", "-q"] + extra,
                       check=True)
        t0 = time.perf_counter()
        subprocess.run(cmd + ["run", case_file, "--bed", f"{tmp}/bed.nc", "-o", f"{tmp}/run.nc",
                              "-q"] + extra, check=True)
        return time.perf_counter() - t0, case.time.duration


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "run.md"))
    ap.add_argument("--stretch", type=float, default=0.5,
                    help="simulated seconds per repetition (250 steps at dt = 2 ms)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--warmup", type=float, default=0.02, help="simulated seconds before timing")
    ap.add_argument("--whole", action=argparse.BooleanOptionalAction, default=True,
                    help="time one whole `bedsim run` of each bed (5 simulated s) at the case's "
                         "dt, the measure the target asks for (about 1 minute at dt = 2 ms, "
                         "10 at 0.1 ms)")
    ap.add_argument("--dts", default="1e-4,1e-3,2e-3",
                    help="time steps [s], comma-separated, timed on the paper bed over the "
                         "same simulated stretches and one forcing series, sampled at the "
                         "smallest (empty: none)")
    ap.add_argument("--engines", default=",".join(ENGINES),
                    help="engines for contacts among moving grains timed side by side "
                         f"(of {', '.join(ENGINES)}; empty: none)")
    ap.add_argument("--engine-dts", default="2e-3,1e-4",
                    help="time steps [s] of the engine table; the stretch at the smallest "
                         "is --fine-stretch")
    ap.add_argument("--fine-stretch", type=float, default=0.1,
                    help="simulated seconds per repetition at the engine table's smallest dt")
    ap.add_argument("--note", default="",
                    help="a line on the conditions of the measurement, under the header")
    args = ap.parse_args()
    base = measure([], args.stretch, args.repeats, args.warmup)  # also warms the code cache
    deep = measure(["bed.count=3300"], args.stretch, args.repeats, args.warmup)
    ratio = base["rate"] / deep["rate"]
    case_dt = base["dt"]
    full = (whole_run(), whole_run(["bed.count=3300"])) if args.whole else None
    dts = [float(d) for d in args.dts.split(",") if d.strip()]
    series_dt = min(dts + [case_dt]) if dts else case_dt
    others = [(d, measure([f"time.dt={d}"], args.stretch, args.repeats, args.warmup,
                          sample_dt=series_dt)) for d in dts]
    target = 0.2
    lines = [
        "# `bedsim run` benchmark (paper-size mixed bed)", "",
        f"- Date: {dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat()}",
        f"- Machine: {platform.platform()}, {os.cpu_count()} logical CPUs, Python "
        f"{platform.python_version()}, numpy {np.__version__}",
        "- Case: configs/paper_mixed.yaml (synthetic forcing, intensity 0.29, integral time "
        f"0.1 s), tau* = {base['tau']:.3f}; dt = {case_dt:g} s",
        f"- Timing: single thread, shared noisy machine. Whole runs: one `bedsim run` of "
        f"each bed (output frames included, from a built bed, start-up included). Stretches: "
        f"median of {args.repeats} stretches of {args.stretch} s simulated each, after "
        f"{args.warmup} s of warm-up (compilation and the start of the transient, with the "
        "most grains moving), with the engine's cycle counters for the phases below.",
        "",
    ] + ([f"Conditions: {args.note}", ""] if args.note else [])
    if full is not None:
        (wall, sim_s), (wall_deep, _) = full
        whole_ratio = wall_deep / wall
        lines += [
            f"One whole `bedsim run` of each bed ({sim_s:g} simulated s, frames every 0.01 s): "
            f"paper size {wall:.1f} s wall, **{sim_s / wall:.3f} simulated s / wall s**; 3x "
            f"deeper {wall_deep:.1f} s wall, {sim_s / wall_deep:.3f} simulated s / wall s "
            f"({whole_ratio:.2f}x).",
            "",
            f"Target: at least {target} simulated s per wall s over 5 simulated s at the case's "
            f"dt = {case_dt:g} s: **{'PASS' if sim_s / wall >= target else 'FAIL'}** "
            f"({sim_s / wall:.3f}).",
            f"Cost when only the buried layers grow (3x deeper bed, same box), whole runs: "
            f"{whole_ratio:.2f}x; target within 1.5x: "
            f"**{'PASS' if whole_ratio <= 1.5 else 'FAIL'}**.",
            "",
        ]
    lines += [
        "Timed stretches:",
        "",
        "| bed | grains (fixed) | simulated s / wall s | grain-steps / s | mean fraction moving "
        "| of them stopped in place |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in (("paper size", base), ("3x deeper", deep)):
        lines.append(f"| {name} | {r['n']} ({r['fixed']}) | {r['rate']:.4f} "
                     f"| {r['grain_steps']:.3g} | {r['moving']:.3f} | {r['stopped']:.3f} |")
    lines += ["", "`stopped in place`: moving grains at zero speed at the output frames, jammed "
              "grains that could not rest (docs/engine.md, 'Events inside a step'); "
              "they count as moving.",
              "",
              f"Over the stretches (the start-up transient, more grains moving than later): "
              f"{base['rate']:.4f} simulated s / wall s "
              f"({'at or above' if base['rate'] >= target else 'below'} the target's {target}); "
              f"the 3x deeper bed {ratio:.2f}x slower "
              f"(**{'PASS' if ratio <= 1.5 else 'FAIL'}** within 1.5x)."]
    if others:
        lines += [
            "",
            "The same stretches of the paper bed at other time steps (`--set time.dt=...`; the "
            f"forcing sampled every {series_dt:g} s for all of them, so they see one series). "
            "What the step costs in accuracy (flux, grains moving, overlaps, jams, against "
            "dt = 1e-4 s and against the chaotic divergence of two runs) is measured by "
            "`make bench-dt` in benchmarks/dt.md.",
            "",
            "| dt [s] | simulated s / wall s | speed-up | mean fraction moving | ms per step |",
            "|---:|---:|---:|---:|---:|",
        ]
        ref = others[0][1]["rate"]
        for d, r in others:
            lines.append(f"| {d:g} | {r['rate']:.4f} | {r['rate'] / ref:.1f}x | "
                         f"{r['moving']:.3f} | {1e3 * r['wall'] / r['counts']['steps']:.3g} |")
    lines += [
        "",
        "Share of the wall time per phase (indented rows are parts of the row above them; "
        "the rest of the moving-grain time is the bookkeeping between them: jams, coming to "
        "rest on a third support, write-back).",
        "",
        "| phase | paper size | 3x deeper |",
        "|---|---:|---:|",
    ]
    for key in base["shares"]:
        lines.append(f"| {key.replace(' ', '&nbsp;', 2) if key.startswith(' ') else key} "
                     f"| {base['shares'][key]:.1%} | {deep['shares'][key]:.1%} |")
    lines += [
        "",
        "Cost per unit of work over the timed stretches (wall time of the phase over its count).",
        "",
        "| | paper size | 3x deeper |",
        "|---|---:|---:|",
    ]
    units = (
        ("moving grains per step",
         lambda r: r["counts"]["moving_grain_steps"] / r["counts"]["steps"]),
        ("resting grains looked at per step",
         lambda r: r["counts"]["rest_evaluations"] / r["counts"]["steps"]),
        ("µs per moving grain-step (all of advance)",
         lambda r: 1e6 * r["shares"]["moving grains (all of advance)"] * r["wall"]
         / r["counts"]["moving_grain_steps"]),
        ("µs per resting grain looked at (verdicts, thresholds, starts)",
         lambda r: 1e6 * r["shares"]["resting grains (verdicts, thresholds, starts)"] * r["wall"]
         / r["counts"]["rest_evaluations"]),
        ("ms per step", lambda r: 1e3 * r["wall"] / r["counts"]["steps"]),
    )
    for name, f in units:
        lines.append(f"| {name} | {f(base):.3g} | {f(deep):.3g} |")
    lines += [
        "",
        "Events per moving grain-step (engine counters over the timed stretches).",
        "",
        "| counter | paper size | 3x deeper |",
        "|---|---:|---:|",
    ]
    for key in base["counts"]:
        a = base["counts"][key] / max(1, base["counts"]["moving_grain_steps"])
        b = deep["counts"][key] / max(1, deep["counts"]["moving_grain_steps"])
        lines.append(f"| {key} | {a:.3g} | {b:.3g} |")
    lines += momentum_lines(base)
    engines = [e for e in args.engines.split(",") if e.strip()]
    if engines:
        lines += engine_lines(engines, [float(d) for d in args.engine_dts.split(",")], args)
    write_report(args.out, lines)


def engine_lines(engines, dts, args):
    """The engine table: each engine at each dt over the same stretches,
    the forcing sampled at the smallest dt for all of them."""
    fine = min(dts)
    rows = []
    for name in engines:
        for d in dts:
            stretch = args.fine_stretch if d == fine and len(dts) > 1 else args.stretch
            r = measure(ENGINES[name] + [f"time.dt={d}"], stretch, args.repeats, args.warmup,
                        sample_dt=fine)
            rows.append((name, d, stretch, r))
    lines = ["", "The engines for contacts among moving grains side by side (docs/engine.md, "
             "\"Contacts among moving grains\"; `--set` keys as listed), on the paper bed "
             f"over the same stretches after {args.warmup} s of warm-up, the forcing sampled "
             f"every {fine:g} s for all. Per moving grain-step: wall time of all of advance "
             "(clusters included), binary impacts, and jams (with the event-cap hits).", "",
             "| engine | `--set` | dt [s] | stretch [s] | simulated s / wall s | ms per step "
             "| moving grains per step | µs per moving grain-step | binary impacts | jams |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, d, stretch, r in rows:
        c = r["counts"]
        n = max(1, c["moving_grain_steps"])
        us = 1e6 * r["shares"]["moving grains (all of advance)"] * r["wall"] / n
        sets = " ".join(ENGINES[name]) or "(defaults)"
        lines.append(f"| {name} | {sets} | {d:g} | {stretch:g} | {r['rate']:.4f} "
                     f"| {1e3 * r['wall'] / c['steps']:.3g} | {n / c['steps']:.1f} | {us:.3g} "
                     f"| {c['binary_impacts'] / n:.3g} "
                     f"| {(c['jams'] + c['event_cap_hits']) / n:.3g} |")
    return lines


def momentum_lines(r):
    """The momentum ledger of the paper-size bed over all it simulated
    (warm-up and stretches), per source (docs/engine.md, "The momentum ledger")."""
    b = r["budget"]
    lines = ["", f"Momentum ledger of the paper-size bed over its {r['simulated']:.3g} simulated s "
             "(solid momentum p = sum rho_s G v of the unfixed grains; impulses in N s, each "
             "booked from its own force or impulse). Unaccounted (change of p minus the sum "
             f"of the sources, over the magnitude of the drag's impulse): "
             f"**{b['unaccounted_relative']:.2e}**.", "",
             "| source | x | y | z |", "|---|---:|---:|---:|"]
    rows = list(b["sources"].items()) + [("change of p", b["change"]),
                                         ("unaccounted", b["unaccounted"])]
    for name, v in rows:
        lines.append(f"| {name} | {v[0]:.4g} | {v[1]:.4g} | {v[2]:.4g} |")
    return lines


if __name__ == "__main__":
    main()
