"""Contacts among moving grains: one engine against another, paired by seed.

Runs ``bedsim run`` of the paper's mixed bed at tau* of about 0.08, 0.12 and
0.18 and of the paper's uniform bed (D = 28.6 mm) at tau* of about 0.09 and
0.12, for case seeds 1..``--seeds`` (each seed its own bed and turbulent
series, the same for both engines), at ``--dt``, and stores per member:
phi_s over the window after ``flux.spin_up``, tau*, the engine's event
counters, the ledger's remainder, the share of moving grains frozen at zero
speed in the output frames, and the wall time of the process.

``--tree`` is the source tree whose ``bedsim`` runs (a git worktree of the
commit before a change, say); ``--label`` names its results. Each member
is one process and one JSON file under ``--results/LABEL``; members already
there are skipped, so the study resumes where it was stopped.
``--report`` then writes a Markdown table comparing two labels, paired by
member.

    python scripts/compare_moving.py --tree ../before --label before --jobs 2
    python scripts/compare_moving.py --label after --jobs 2
    python scripts/compare_moving.py --label after-refuse --conditions mixed-0.12 \
        --set collisions.moving=refuse --jobs 2
    python scripts/compare_moving.py --report before after --against after-refuse \
        -o benchmarks/moving.md
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# tau* = rho_f (0.17 u_bar)^2 / ((rho_s - rho_f) g D50): the mixed bed's
# shipped u_bar = 0.70 m/s gives 0.124 (D50 of about 7 mm); the uniform bed
# (D = 28.6 mm) needs u_bar = 1.200 m/s for 0.09 and 1.386 m/s for 0.12.
CONDITIONS = {
    "mixed-0.08": ("paper_mixed.yaml", ["forcing.scale=0.8032"]),
    "mixed-0.12": ("paper_mixed.yaml", []),
    "mixed-0.18": ("paper_mixed.yaml", ["forcing.scale=1.2047"]),
    "uniform-0.09": ("paper_uniform.yaml", ["forcing.kind=synthetic", "forcing.mean=1.200"]),
    "uniform-0.12": ("paper_uniform.yaml", ["forcing.kind=synthetic", "forcing.mean=1.386"]),
}


def member_sets(cond, seed, args):
    _cfg, extra = CONDITIONS[cond]
    return extra + [f"seed={seed}", f"time.dt={args.dt}", f"time.duration={args.duration}",
                    f"flux.spin_up={args.spin_up}", "time.output_interval=0.05"] + args.set


def read_run(path):
    """The run file's attributes, and over the frames after the first: the
    share of the moving, unfixed grains at zero speed (a jammed grain stopped
    in place), the share of those moving in two successive frames that stand
    exactly where they stood, and the mean number moving."""
    import netCDF4
    import numpy as np
    with netCDF4.Dataset(path) as ds:
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
        state = ds["state"][:].filled(0)
        vel = np.stack([ds[f"v{q}"][:].filled(0.0) for q in "xyz"], axis=-1)
        pos = np.stack([ds[q][:].filled(0.0) for q in "xyz"], axis=-1)
        fixed = ds["fixed"][:].astype(bool)
    moving = (state < 4) & ~fixed[None, :]
    still = moving[1:] & (np.abs(vel[1:]).sum(axis=-1) == 0.0)
    both = moving[1:] & moving[:-1]
    unmoved = both & (np.abs(pos[1:] - pos[:-1]).sum(axis=-1) == 0.0)
    return (attrs, float(still.sum() / max(moving[1:].sum(), 1)),
            float(unmoved.sum() / max(both.sum(), 1)), float(moving[1:].sum(axis=1).mean()))


def run_member(cond, seed, args, out_dir):
    out = out_dir / f"{cond}_s{seed}.json"
    if out.exists():
        return json.loads(out.read_text())
    cfg, _extra = CONDITIONS[cond]
    tree = Path(args.tree).resolve()
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        nc = Path(tmp) / "run.nc"
        cmd = [sys.executable, "-m", "bedsim", "run", str(tree / "configs" / cfg), "-q",
               "-o", str(nc)]
        for s in member_sets(cond, seed, args):
            cmd += ["--set", s]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            row = {"cond": cond, "seed": seed, "failed": proc.stderr.strip()[-400:]}
        else:
            attrs, frozen, unmoved, n_moving = read_run(nc)
            row = {"cond": cond, "seed": seed, "wall_s": wall,
                   "phi_s": float(attrs["phi_s_mean"]), "tau_star": float(attrs["tau_star"]),
                   "unaccounted": float(attrs["momentum_unaccounted"]),
                   "frozen_share": frozen, "unmoved_share": unmoved, "moving_mean": n_moving,
                   "stats": {k[5:]: int(v) for k, v in attrs.items() if k.startswith("stat_")}}
    row["protocol"] = f"dt {args.dt} s, {args.duration} s runs, spin-up {args.spin_up} s"
    row["sets"] = args.set
    out.write_text(json.dumps(row, indent=1))
    return row


def per_step(row, name):
    steps = row["stats"].get("moving_grain_steps", 0)
    return row["stats"].get(name, 0) / steps if steps else float("nan")


def share(rs, key):
    vals = [r[key] for r in rs if key in r]
    return f"{100 * statistics.fmean(vals):.2g} %" if vals else "n/a"


def events_row(cond, label, rs):
    """One row of the events table: the means over members ``rs``."""
    binary = statistics.fmean(per_step(r, "binary_impacts") for r in rs)
    start = [r["stats"]["binary_at_leg_start"] / max(r["stats"]["binary_impacts"], 1)
             for r in rs if "binary_at_leg_start" in r["stats"]]
    start_s = f"{100 * statistics.fmean(start):.0f} %" if start else "n/a"
    jams = statistics.fmean(per_step(r, "jams") + per_step(r, "event_cap_hits") for r in rs)
    return (f"| {cond} | {label} | {binary:.3g} | {start_s} | {jams:.3g} "
            f"| {share(rs, 'frozen_share')} | {share(rs, 'unmoved_share')} "
            f"| {max(r['unaccounted'] for r in rs):.2g} "
            f"| {statistics.fmean(r['wall_s'] for r in rs):.1f} |")


def gmean(xs):
    xs = [x for x in xs if x > 0]
    return math.exp(statistics.fmean(math.log(x) for x in xs)) if xs else float("nan")


def report(labels, results, out, extras=(), notes=""):
    a, b = labels
    lines = [f"# Contacts among moving grains: `{a}` against `{b}`", "",
             "Written by `scripts/compare_moving.py --report`. Each member is one case seed "
             "(its own bed and series, the same for both engines); phi_s is the mean over the "
             "flux bins after `flux.spin_up`. Ratios are paired by seed: arithmetic mean of "
             "the per-seed ratios and their geometric mean.", ""] + ([notes, ""] if notes else [])
    rows = {lab: {(r["cond"], r["seed"]): r for r in map(json.loads, map(Path.read_text,
            sorted((results / lab).glob("*.json"))))} for lab in labels}
    first = next(iter(rows[a].values()), {})
    sys.path.insert(0, str(ROOT))
    from bedsim.analysis.transport_laws import fernandez_luque_van_beek
    lines += ["| bed, tau* | seeds | phi_s " + a + " | phi_s " + b + " | ratio (arith.) "
              "| ratio (geom.) | seeds higher | FLvB (tau*_c 0.06) |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
    keys = sorted({k for k in rows[a] if k in rows[b]})
    conds = sorted({k[0] for k in keys}, key=list(CONDITIONS).index)
    for c in conds:
        pairs = [(rows[a][k], rows[b][k]) for k in keys if k[0] == c
                 and "failed" not in rows[a][k] and "failed" not in rows[b][k]]
        if not pairs:
            continue
        pa = [p[0]["phi_s"] for p in pairs]
        pb = [p[1]["phi_s"] for p in pairs]
        ratios = [y / x for x, y in zip(pa, pb) if x > 0]
        tau = statistics.fmean(p[0]["tau_star"] for p in pairs)
        lines.append(f"| {c.split('-')[0]}, {tau:.3f} | {len(pairs)} | {statistics.fmean(pa):.4g} "
                     f"| {statistics.fmean(pb):.4g} | {statistics.fmean(ratios):.3g} "
                     f"| {gmean(ratios):.3g} | {sum(y > x for x, y in zip(pa, pb))} "
                     f"| {float(fernandez_luque_van_beek(tau)):.3g} |")
    lines += ["", "Events per moving grain-step, frozen grains and the ledger (means over "
              "members). Frozen: moving grains at zero speed in the output frames; unmoved: "
              "grains moving in two successive frames (0.05 s apart) that stand exactly "
              "where they stood. Wall time: one process per member, two at a time.", "",
              "| bed, tau* | engine | binary impacts | of them at a leg's start | jams | "
              "frozen | unmoved | ledger remainder (max) | wall s per member |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    loaded = {extra: list(map(json.loads, map(Path.read_text,
                                              sorted((results / extra).glob("*.json")))))
              for extra in extras}
    for c in conds:
        for lab in labels:
            rs = [r for k, r in rows[lab].items() if k[0] == c and "failed" not in r]
            if rs:
                lines.append(events_row(c, lab, rs))
        for extra in extras:
            rs = [r for r in loaded[extra] if r["cond"] == c and "failed" not in r]
            if rs:
                lines.append(events_row(c, extra, rs))
    for extra in extras:
        rs = loaded[extra]
        base = a if extra.startswith(a) else b
        pairs = [(rows[base].get((r["cond"], r["seed"])), r) for r in rs if "failed" not in r]
        pairs = [p for p in pairs if p[0] is not None and "failed" not in p[0]]
        if not pairs:
            continue
        sets = next((p[1]["sets"] for p in pairs if p[1].get("sets")), [])
        lines += ["", f"`{extra}` against `{base}`, paired by seed (extra keys: "
                  f"{', '.join(sets) or 'none'}):", "",
                  "| bed | seeds | phi_s " + base + " | phi_s " + extra + " | ratio (geom.) "
                  "| refused steps per moving grain-step | met standing per moving grain-step "
                  "| mean grains moving |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for c in conds:
            ps = [p for p in pairs if p[1]["cond"] == c]
            if ps:
                ratio = gmean([p[1]["phi_s"] / p[0]["phi_s"] for p in ps if p[0]["phi_s"] > 0])
                met = statistics.fmean(per_step(p[1], "refusals_met_standing") for p in ps)
                lines.append(
                    f"| {c} | {len(ps)} | {statistics.fmean(p[0]['phi_s'] for p in ps):.4g} "
                    f"| {statistics.fmean(p[1]['phi_s'] for p in ps):.4g} "
                    f"| {ratio:.3g} "
                    f"| {statistics.fmean(per_step(p[1], 'refused_steps') for p in ps):.3g} "
                    f"| {met:.3g} "
                    f"| {statistics.fmean(p[1]['moving_mean'] for p in ps):.0f} |")
    failed = [(lab, r["cond"], r["seed"], r["failed"]) for lab in labels
              for r in rows[lab].values() if "failed" in r]
    if failed:
        lines += ["", "Members that failed:", ""]
        lines += [f"- {lab} {c} seed {s}: `{msg.splitlines()[-1]}`" for lab, c, s, msg in failed]
    lines += ["", f"dt, duration and spin-up as run: {first.get('protocol', '')}"]
    Path(out).write_text("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", default=str(ROOT), help="source tree to run (default: this one)")
    ap.add_argument("--label", default="after")
    ap.add_argument("--results", default=str(ROOT / "benchmarks" / "moving"))
    ap.add_argument("--conditions", nargs="*", default=list(CONDITIONS))
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--dt", type=float, default=2e-3)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--spin-up", type=float, default=0.5)
    ap.add_argument("--set", action="append", default=[], help="extra KEY=VALUE for every member")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--report", nargs=2, metavar=("LABEL_A", "LABEL_B"))
    ap.add_argument("--against", nargs="*", default=[],
                    help="with --report: labels (a variant such as refuse) set beside LABEL_B")
    ap.add_argument("--notes", default="", help="with --report: a paragraph on what was compared")
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "moving.md"))
    args = ap.parse_args()
    results = Path(args.results)
    if args.report:
        report(args.report, results, args.output, args.against, args.notes)
        return
    out_dir = results / args.label
    out_dir.mkdir(parents=True, exist_ok=True)
    members = [(c, s) for s in range(1, args.seeds + 1) for c in args.conditions]
    with ThreadPoolExecutor(args.jobs) as pool:
        for row in pool.map(lambda m: run_member(m[0], m[1], args, out_dir), members):
            status = row.get("failed", f"phi_s {row.get('phi_s', float('nan')):.4g}")
            print(f"{args.label} {row['cond']} seed {row['seed']}: {status}", flush=True)


if __name__ == "__main__":
    main()
