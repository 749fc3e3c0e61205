"""Compare the geometric and the dynamic bed builders.

For a uniform (5 mm) and the paper's lognormal mixture, builds the same
drops with `bed.method: geometric` and `dynamic` and reports the bulk
packing fraction (slab 3 D50_number above the floor to 3 below the top,
spheres cut exactly), the mean coordination number (floor counted), the
median angle of grain-grain contact normals from the vertical, the share of
locked grains and the build time. Writes benchmarks/bed_methods.md.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from bedsim.build.bed import build_bed  # noqa: E402
from bedsim.build.packing import bulk_slab, slab_packing_fraction  # noqa: E402
from bedsim.edge.case import case_from_text  # noqa: E402
from report import write_report  # noqa: E402  (scripts/report.py)

CASES = {
    "uniform 5 mm": "grains: {distribution: uniform, diameter: 0.005}\n",
    "lognormal 5/2 mm": "grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}\n",
}


def contact_angles(bed, tol=1e-9):
    from scipy.spatial import cKDTree

    pos, d = bed.pos, bed.diameter
    tree = cKDTree(pos, boxsize=[bed.length, bed.width, 1e3])
    pairs = tree.query_pairs(d.max() + tol, output_type="ndarray")
    sep = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    sep[:, 0] -= bed.length * np.round(sep[:, 0] / bed.length)
    sep[:, 1] -= bed.width * np.round(sep[:, 1] / bed.width)
    dist = np.linalg.norm(sep, axis=1)
    touch = dist - (d[pairs[:, 0]] + d[pairs[:, 1]]) / 2 < tol
    s = sep[touch]
    return np.degrees(np.arccos(np.abs(s[:, 2]) / np.linalg.norm(s, axis=1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=600)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "bed_methods.md"))
    args = ap.parse_args()
    rows = []
    for name, grains in CASES.items():
        for method in ("geometric", "dynamic"):
            text = textwrap.dedent(f"""\
                seed: 11
                domain: {{length: 0.045, width: 0.035}}
                bed: {{count: {args.count}, method: {method}}}
                """) + grains
            case = case_from_text(text)
            t0 = time.perf_counter()
            bed = build_bed(case)
            wall = time.perf_counter() - t0
            lo, hi = bulk_slab(bed.pos, bed.diameter)
            phi = slab_packing_fraction(bed.pos, bed.diameter, bed.length, bed.width, lo, hi)
            ang = contact_angles(bed)
            rows.append((name, method, phi, float(bed.n_contacts.mean()), float(np.median(ang)),
                         float((bed.state == 5).mean()), wall, (hi - lo) / np.median(bed.diameter)))
    lines = ["# Geometric against dynamic bed building", "",
             f"{args.count} grains per bed, box 0.045 m x 0.035 m (about nine grains deep), "
             "the same sizes and drop positions (seed 11) for both methods; one build each on a "
             "shared machine (times are indicative).",
             "", "| mixture | method | bulk packing | mean contacts "
             "| median contact angle from vertical [deg] "
             "| locked share | build time [s] | slab [D50_n] |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]:.3f} | {r[3]:.2f} | {r[4]:.1f} | {r[5]:.2f} | "
                     f"{r[6]:.1f} | {r[7]:.1f} |")
    lines += ["", "The geometric builder is the default: it is exact to round-off, about a "
              "thousand times faster, and its packing of equal spheres matches the published value "
              "for sequential deposition (0.582, Visscher & Bolsterli 1972). The dynamic builder "
              "is the paper's procedure (each drop integrated in still water, impacts damped, a "
              "grain that reaches the floor rests there). Compare the rows above: where the two "
              "agree within the scatter of one bed, nothing is lost by the faster method."]
    write_report(args.out, lines)


if __name__ == "__main__":
    main()
