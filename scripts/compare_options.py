"""The transport of the paper beds with each physics option switched on alone.

Runs (through ``scripts/compare_moving.py``, one process and one JSON file per
member, resumable) the paper's mixed bed at tau* = 0.124 and its uniform bed
at tau* = 0.090, for case seeds 1..4 at the shipped 2 ms step, 3 s each with
a spin-up of 0.5 s: the defaults (``base``) and each option alone
(``forcing.profile=log``, ``physics.lift=true``, ``collisions.law=measured``,
``collisions.friction=0.5``, ``forcing.intensity=auto``,
``forcing.spectrum=vonkarman``). Each seed is its own bed and turbulent series,
the same for every option, so the ratios are paired by seed.

    python scripts/compare_options.py --run --jobs 2
    python scripts/compare_options.py -o benchmarks/options.md
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OPTIONS = {"base": None, "log": "forcing.profile=log", "lift": "physics.lift=true",
           "measured": "collisions.law=measured", "friction": "collisions.friction=0.5",
           "auto": "forcing.intensity=auto", "vonkarman": "forcing.spectrum=vonkarman"}
CONDITIONS = ("mixed-0.12", "uniform-0.09")


def run(args):
    for label, setting in OPTIONS.items():
        cmd = [sys.executable, str(ROOT / "scripts" / "compare_moving.py"), "--label",
               f"opt-{label}", "--results", args.results, "--conditions", *CONDITIONS,
               "--seeds", str(args.seeds), "--jobs", str(args.jobs), "--tree", args.tree]
        if setting:
            cmd += ["--set", setting]
        subprocess.run(cmd, check=True)


def load(results, label):
    rows = {}
    for f in sorted((Path(results) / f"opt-{label}").glob("*.json")):
        r = json.loads(f.read_text())
        if "phi_s" in r:
            rows[(r["cond"], r["seed"])] = r
    return rows


def paired(results, cond, label):
    """phi_s with option ``label`` and its per-seed ratios to the defaults on
    ``cond``, over the seeds both ran: (phi_s list, ratio list, ratio of the
    means), or None where none did."""
    base, rows = load(results, "base"), load(results, label)
    seeds = sorted(s for (c, s) in rows if c == cond and (c, s) in base)
    if not seeds:
        return None
    phi = [rows[(cond, s)]["phi_s"] for s in seeds]
    ratios = [rows[(cond, s)]["phi_s"] / base[(cond, s)]["phi_s"] for s in seeds
              if base[(cond, s)]["phi_s"] > 0]
    of_means = statistics.fmean(phi) / statistics.fmean(base[(cond, s)]["phi_s"] for s in seeds)
    return phi, ratios, of_means


def geometric(ratios):
    return math.exp(statistics.fmean(math.log(r) for r in ratios if r > 0))


def engine_of(results):
    """The engine the members ran (``collisions.moving`` of their counters:
    cluster steps taken or not), as a word for the report."""
    rows = load(results, "base")
    if not rows:
        return "?"
    clustered = any(r["stats"].get("cluster_steps", 0) > 0 for r in rows.values())
    return "cluster" if clustered else "binary"


def report(args):
    engine = engine_of(args.results)
    lines = ["# The paper beds with each physics option on alone", "",
             "Made by `scripts/compare_options.py`: `bedsim run` of configs/paper_mixed.yaml "
             "(tau* = 0.124) and configs/paper_uniform.yaml (D = 28.6 mm, synthetic forcing "
             "at 1.20 m/s, tau* = 0.090), seeds 1-4, dt = 2 ms, 3 s, phi_s over 0.5-3 s, "
             f"with `collisions.moving: {engine}`. "
             "Each seed is one bed and one turbulent series for every option; the ratio is "
             "phi_s with the option over phi_s of the defaults, seed by seed: their geometric "
             "mean (a seed whose phi_s is 0 with the option is left out of it and shows in "
             "the range), their range, and the ratio of the means over the seeds. On the "
             "uniform bed phi_s counts few grains: one 28.6 mm grain through the box in "
             "2.5 s is 0.0017."]
    head = ("| bed | option | phi_s, mean of seeds | ratio, geometric mean of seeds "
            "| range of the per-seed ratios | ratio of the means |")
    rule = "|---|---|---:|---:|---:|---:|"
    if args.beside:
        other = engine_of(args.beside)
        lines[-1] += (f" The last two columns are the same members with `collisions.moving: "
                      f"{other}` ({Path(args.beside).name}/), for comparison.")
        head += f" phi_s, {other} | ratio, geometric mean, {other} |"
        rule += "---:|---:|"
    lines += ["", head, rule]
    for cond in CONDITIONS:
        for label, setting in OPTIONS.items():
            got = paired(args.results, cond, label)
            if got is None:
                continue
            phi, ratios, of_means = got
            line = (f"| {cond} | {setting or 'defaults'} | {statistics.fmean(phi):.4f} "
                    f"| {geometric(ratios):.2f} | {min(ratios):.2f}-{max(ratios):.2f} "
                    f"| {of_means:.2f} |")
            if args.beside:
                far = paired(args.beside, cond, label)
                line += (" |  |" if far is None else
                         f" {statistics.fmean(far[0]):.4f} | {geometric(far[1]):.2f} |")
            lines.append(line)
    lines.append("")
    Path(args.output).write_text("\n".join(lines))
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="store_true", help="run the members first")
    ap.add_argument("--tree", default=str(ROOT))
    ap.add_argument("--results", default=str(ROOT / "benchmarks" / "options"))
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--beside", help="results of the same members on another engine, "
                    "set beside in the report")
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "options.md"))
    args = ap.parse_args()
    if args.run:
        run(args)
    report(args)


if __name__ == "__main__":
    main()
