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


def report(args):
    base = load(args.results, "base")
    lines = ["# The paper beds with each physics option on alone", "",
             "Made by `scripts/compare_options.py`: `bedsim run` of configs/paper_mixed.yaml "
             "(tau* = 0.124) and configs/paper_uniform.yaml (D = 28.6 mm, synthetic forcing "
             "at 1.20 m/s, tau* = 0.090), seeds 1-4, dt = 2 ms, 3 s, phi_s over 0.5-3 s. "
             "Each seed is one bed and one turbulent series for every option; the ratio is "
             "phi_s with the option over phi_s of the defaults, seed by seed: their geometric "
             "mean (a seed whose phi_s is 0 with the option is left out of it and shows in "
             "the range), their range, and the ratio of the means over the seeds. On the "
             "uniform bed phi_s counts few grains: one 28.6 mm grain through the box in "
             "2.5 s is 0.0017.", "",
             "| bed | option | phi_s, mean of seeds | ratio, geometric mean of seeds "
             "| range of the per-seed ratios | ratio of the means |",
             "|---|---|---:|---:|---:|---:|"]
    for cond in CONDITIONS:
        for label, setting in OPTIONS.items():
            rows = load(args.results, label)
            seeds = sorted(s for (c, s) in rows if c == cond and (c, s) in base)
            if not seeds:
                continue
            phi = [rows[(cond, s)]["phi_s"] for s in seeds]
            ratios = [rows[(cond, s)]["phi_s"] / base[(cond, s)]["phi_s"] for s in seeds
                      if base[(cond, s)]["phi_s"] > 0]
            gm = math.exp(statistics.fmean(math.log(r) for r in ratios if r > 0))
            of_means = statistics.fmean(phi) / statistics.fmean(
                base[(cond, s)]["phi_s"] for s in seeds)
            lines.append(f"| {cond} | {setting or 'defaults'} | {statistics.fmean(phi):.4f} "
                         f"| {gm:.2f} | {min(ratios):.2f}-{max(ratios):.2f} "
                         f"| {of_means:.2f} |")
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
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "options.md"))
    args = ap.parse_args()
    if args.run:
        run(args)
    report(args)


if __name__ == "__main__":
    main()
