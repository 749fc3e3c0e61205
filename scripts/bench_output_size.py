"""Size of run files against `output.compression` and `output.variables`.

Runs one case (default: configs/paper_mixed.yaml for 1 simulated second from
its own built bed, seed 1) once per setting, each into its own file, and
reports the bytes per grain-frame (file size over grains x frames), the
size against the uncompressed file, and the wall time of the whole run
(median of `--repeat` runs, which include compiling nothing once the kernel
cache is warm: the first setting is run once beforehand to warm it). The
values stored are the same at every level (tests/test_output_options.py),
so only size and time change. Writes a Markdown report (default
benchmarks/output_size.md).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

from report import write_report  # noqa: E402

ALL = "[x, y, z, vx, vy, vz, state, n_contacts, xu]"
SETTINGS = (
    ("0", ALL), ("1", ALL), ("4", ALL), ("9", ALL), ("4", "[x, y, z, state]"),
)


def run(case, out, sets):
    cmd = [sys.executable, "-m", "bedsim", "run", str(case), "-o", str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT)
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "configs" / "paper_mixed.yaml"))
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds [s]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output_size.md"))
    args = ap.parse_args()
    import netCDF4

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        common = [f"time.duration={args.duration}"]
        run(args.case, Path(tmp) / "warm.nc", common)
        for level, variables in SETTINGS:
            sets = common + [f"output.compression={level}", f"output.variables={variables}"]
            walls, path = [], Path(tmp) / f"run_{level}_{len(variables)}.nc"
            for _ in range(args.repeat):
                path.unlink(missing_ok=True)
                walls.append(run(args.case, path, sets))
            with netCDF4.Dataset(path) as ds:
                grains, frames = len(ds.dimensions["particle"]), len(ds.dimensions["time"])
            size = path.stat().st_size
            rows.append((level, variables, size, size / (grains * frames),
                         statistics.median(walls), grains, frames))
    base = rows[0][2]
    lines = [
        "# Run-file size against output.compression and output.variables",
        "",
        f"Written by `scripts/bench_output_size.py` on {dt.date.today().isoformat()}, "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}. "
        f"Case `{Path(args.case).name}`, {args.duration:g} simulated s, "
        f"{rows[0][5]} grains, {rows[0][6]} frames; wall time: median of {args.repeat} "
        "whole `bedsim run` processes (bed building included).",
        "",
        "| output.compression | output.variables | file [bytes] | bytes per grain-frame | "
        "of uncompressed | wall [s] |",
        "|---:|---|---:|---:|---:|---:|",
    ]
    for level, variables, size, per, wall, _g, _f in rows:
        lines.append(f"| {level} | `{variables}` | {size} | {per:.1f} | {size / base:.2f} | "
                     f"{wall:.2f} |")
    lines += ["", "Uncompressed, a grain-frame holds 7 float64 (x, y, z, vx, vy, vz, xu), an "
              "int8 and an int16: 59 bytes; the rest is the per-grain and flux variables and "
              "the attributes."]
    os.makedirs(Path(args.out).parent, exist_ok=True)
    write_report(args.out, lines)


if __name__ == "__main__":
    main()
