"""Single-grain saltation against Sklar & Dietrich's (2004) fits.

One grain of diameter D is released over a fixed bed of grains of the same
size under a constant flow, at transport stages T = tau*/tau*_c - 1 from
1.5 to 5 (tau*_c = 0.03, Sklar & Dietrich's value; tau* from bedsim's
u* = forcing.ustar_ratio x u_bar and D, so u_bar = u* / ustar_ratio). Its
hops are taken from the engine's impact log (bedsim.analysis.saltation: a
hop runs from a rebound on the bed to the next impact from free flight).
When the grain comes to rest it is released again, at rest, one diameter
above the bed top at a new place, until a stage has ``--hops`` hops or
``--budget`` simulated seconds.

For each combination of ``forcing.profile`` (uniform, log), ``physics.lift``
(off, on) and ``collisions.law`` (step, measured) it writes the mean hop
height, length and speed (with standard errors), their ratios to the fits,
one JSON file per combination and stage under ``--out`` (a finished one is
not run again: the study resumes), a Markdown table and a PNG plot.

    python scripts/validate_saltation.py                # every combination
    python scripts/validate_saltation.py --only uniform,off,step --stages 3
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bedsim import __version__  # noqa: E402
from bedsim.analysis.saltation import (  # noqa: E402
    hop_summary,
    hops_from_impacts,
    shields_of_stage,
    sklar_dietrich,
)
from bedsim.build.bed import build_bed  # noqa: E402
from bedsim.core.forcing import make_forcing  # noqa: E402
from bedsim.core.records import Grains  # noqa: E402
from bedsim.core.state import RESTING  # noqa: E402
from bedsim.driver.simulation import Simulation  # noqa: E402
from bedsim.edge.case import case_from_text  # noqa: E402

D = 0.005          # grain diameter [m]
LENGTH = 0.30      # box [m]
WIDTH = 0.04
BED_COUNT = 900    # about two layers of fixed grains
DT = 2.0e-4        # [s]
CHUNK = 5          # steps between samples of the track (1 ms)
STAGES = (1.5, 2.0, 3.0, 4.0, 5.0)
COMBOS = tuple(itertools.product(("uniform", "log"), ("off", "on"), ("step", "measured")))
RECOMMENDED = ("log", "off", "measured")

CASE = """\
seed: {seed}
domain: {{length: {length}, width: {width}}}
grains: {{distribution: uniform, diameter: {d}}}
bed: {{count: {count}}}
forcing: {{kind: constant, mean: {u_bar!r}, profile: {profile}}}
physics: {{lift: {lift}}}
collisions: {{law: {law}}}
time: {{dt: {dt}, duration: 1.0, output_interval: {dt}}}
"""


def case_for(stage, profile="uniform", lift="off", law="step", seed=1, dt=DT):
    """The case of one stage and combination (its bed is built from it)."""
    probe = case_from_text(CASE.format(seed=seed, length=LENGTH, width=WIDTH, d=D,
                                       count=BED_COUNT, u_bar=1.0, profile=profile,
                                       lift=str(lift == "on").lower(), law=law, dt=dt))
    r_g = (probe.sediment.density / probe.fluid.density - 1.0) * probe.gravity.g
    ustar = math.sqrt(float(shields_of_stage(stage)) * r_g * D)
    u_bar = ustar / probe.forcing.ustar_ratio
    return case_from_text(CASE.format(seed=seed, length=LENGTH, width=WIDTH, d=D,
                                      count=BED_COUNT, u_bar=u_bar, profile=profile,
                                      lift=str(lift == "on").lower(), law=law, dt=dt)), r_g


def fixed_bed(case):
    """The bed of the case, every grain fixed."""
    bed = build_bed(case)
    return bed.pos.copy(), bed.diameter.copy()


def release(case, bed_pos, bed_d, z_top, rng):
    """A simulation with one free grain at rest one diameter above the bed
    top at a random place; returns it and the free grain's index."""
    x = rng.uniform(0.0, LENGTH)
    y = rng.uniform(0.0, WIDTH)
    pos = np.vstack([bed_pos, [x, y, z_top + 1.5 * D]])
    diameter = np.append(bed_d, D)
    fixed = np.append(np.ones(len(bed_d), dtype=bool), False)
    grains = Grains(pos=pos, vel=np.zeros_like(pos), diameter=diameter, fixed=fixed)
    sim = Simulation(case, grains, make_forcing(case), D, impact_log=4096)
    sim.classify()
    return sim, len(bed_d)


def run_stage(stage, combo, hops_wanted, budget, seed=1, dt=DT):
    """Release after release until ``hops_wanted`` hops or ``budget`` s."""
    profile, lift, law = combo
    case, r_g = case_for(stage, profile, lift, law, seed, dt)
    bed_pos, bed_d = fixed_bed(case)
    rng = np.random.default_rng(seed)
    all_hops = []
    simulated = 0.0
    releases = 0
    z_top = None
    wall = time.perf_counter()
    while simulated < budget and sum(len(h) for h in all_hops) < hops_wanted:
        sim, i = release(case, bed_pos, bed_d, z_top if z_top is not None else
                         float(np.max(bed_pos[:, 2])) + D / 2, rng)
        z_top = sim.bed_top
        releases += 1
        t, xu, z = [sim.time], [sim.xu[i]], [sim.pos[i, 2]]
        rows = []
        have = sum(len(h) for h in all_hops)
        rebounds = 0
        while simulated + sim.time < budget and have + rebounds <= hops_wanted:
            sim.advance(CHUNK)
            t.append(sim.time)
            xu.append(sim.xu[i])
            z.append(sim.pos[i, 2])
            rows.append(sim.take_impacts())
            rebounds += int(rows[-1][:, 7].sum())
            if sim.state[i] >= RESTING:
                break
        simulated += sim.time
        imp = np.vstack(rows) if rows else np.zeros((0, 9))
        all_hops.append(hops_from_impacts(imp[imp[:, 1] == i], t, xu, z, D / 2, z_top, LENGTH))
    merged = merge(all_hops)
    out = hop_summary(merged, D, r_g)
    h, l_, u = sklar_dietrich(stage)
    out.update(stage=stage, tau_star=float(shields_of_stage(stage)), profile=profile,
               lift=lift, law=law, releases=releases, simulated_s=simulated,
               wall_s=time.perf_counter() - wall, z_top=z_top, dt=dt, seed=seed,
               u_bar=float(case.forcing.mean), fit_height_d=float(h), fit_length_d=float(l_),
               fit_speed_rgd=float(u))
    for name, fit in (("height_d", h), ("length_d", l_), ("speed_rgd", u)):
        out[name + "_ratio"] = out[name] / float(fit) if out["n"] else math.nan
    return out


def merge(hops_list):
    from bedsim.analysis.saltation import Hops
    cat = lambda name: np.concatenate([getattr(h, name) for h in hops_list])  # noqa: E731
    return Hops(t_start=cat("t_start"), duration=cat("duration"), length=cat("length"),
                height=cat("height"), speed=cat("speed"),
                impacts=sum(h.impacts for h in hops_list),
                rebounds=sum(h.rebounds for h in hops_list))


def label(combo):
    profile, lift, law = combo
    return f"profile {profile}, lift {lift}, e {law}"


def write_report(results, out_dir, report):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stages = np.linspace(1.0, 5.5, 50)
    fits = sklar_dietrich(stages)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    names = (("height_d", "hop height $H_s/D$"), ("length_d", "hop length $L_s/D$"),
             ("speed_rgd", r"hop speed $u_s/\sqrt{RgD}$"))
    for ax, (name, title), fit in zip(axes, names, fits):
        ax.plot(stages, fit, "k-", lw=2, label="Sklar & Dietrich (2004)")
        for c, combo in enumerate(COMBOS):
            rows = [r for r in results if (r["profile"], r["lift"], r["law"]) == combo
                    and r["n"] > 0]
            if not rows:
                continue
            ax.errorbar([r["stage"] for r in rows], [r[name] for r in rows],
                        yerr=[r[name + "_se"] for r in rows], fmt="o", ms=4, capsize=2,
                        color=f"C{c}", label=label(combo))
        ax.set_xlabel(r"transport stage $T = \tau^*/\tau^*_c - 1$ ($\tau^*_c$ = 0.03)")
        ax.set_title(title)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7)
    fig.suptitle(f"Single {D * 1e3:g} mm grain over a fixed bed of equal grains, constant "
                 "flow; tau* from bedsim's u* (heights below 0: the bottom stays below the "
                 "bed top)", fontsize=9)
    fig.tight_layout(rect=(0, 0.14, 1, 1))
    png = out_dir / "saltation.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)

    lines = [
        "# Single-grain saltation against Sklar & Dietrich (2004)",
        "",
        f"Made by `scripts/validate_saltation.py` (bedsim {__version__}, Python "
        f"{platform.python_version()}, {platform.machine()}). One {D * 1e3:g} mm grain over "
        f"{BED_COUNT} fixed grains of the same size in a {LENGTH} x {WIDTH} m box, constant "
        f"flow, dt = {DT:g} s, re-released at rest when it stops. T = tau*/0.03 - 1; a hop "
        "runs from a rebound to the next impact from free flight (engine events); H_s is the "
        "greatest height of the grain's bottom above the bed top. Means +- standard errors; "
        "ratio = bedsim / fit.",
        "",
        "| profile | lift | e(St) | T | tau* | hops | releases | rebound fraction | H_s/D | "
        "ratio | L_s/D | ratio | u_s/sqrt(RgD) | ratio |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    def cell(r, name):
        return f"{r[name]:.2f} +- {r[name + '_se']:.2f}" if r["n"] > 1 else "-"

    def ratio(r, name):
        return f"{r[name + '_ratio']:.2f}" if r["n"] else "-"

    for r in results:
        lines.append(
            f"| {r['profile']} | {r['lift']} | {r['law']} | {r['stage']:g} | "
            f"{r['tau_star']:.3f} | {r['n']} | {r['releases']} | "
            f"{r['rebound_fraction']:.2f} | {cell(r, 'height_d')} | {ratio(r, 'height_d')} | "
            f"{cell(r, 'length_d')} | {ratio(r, 'length_d')} | {cell(r, 'speed_rgd')} | "
            f"{ratio(r, 'speed_rgd')} |")
    lines += ["", f"![saltation]({png.name})", ""]
    Path(report).write_text("\n".join(lines))
    return png


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stages", type=float, nargs="+", default=list(STAGES))
    ap.add_argument("--only", help="one combination: profile,lift,law (e.g. log,off,measured)")
    ap.add_argument("--hops", type=int, default=60, help="hops wanted per stage")
    ap.add_argument("--budget", type=float, default=40.0,
                    help="most simulated seconds per stage [s]")
    ap.add_argument("--dt", type=float, default=DT, help="time step [s]")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "saltation"))
    args = ap.parse_args(argv)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    combos = [tuple(args.only.split(","))] if args.only else list(COMBOS)
    results = []
    for combo in combos:
        for stage in args.stages:
            f = out_dir / f"{'_'.join(combo)}_T{stage:g}.json"
            if f.exists():
                results.append(json.loads(f.read_text()))
                continue
            r = run_stage(stage, combo, args.hops, args.budget, dt=args.dt)
            tmp = f.with_suffix(".tmp")
            tmp.write_text(json.dumps(r, indent=1))
            os.replace(tmp, f)
            print(f"{label(combo)} T={stage:g}: {r['n']} hops, H/D {r['height_d']:.2f}, "
                  f"L/D {r['length_d']:.2f}, u {r['speed_rgd']:.2f} "
                  f"({r['wall_s']:.0f} s)", flush=True)
            results.append(r)
    done = [json.loads(p.read_text()) for p in sorted(out_dir.glob("*_T*.json"))]
    done.sort(key=lambda r: (COMBOS.index((r["profile"], r["lift"], r["law"])), r["stage"]))
    write_report(done, out_dir, out_dir.parent / "saltation.md")


if __name__ == "__main__":
    main()
