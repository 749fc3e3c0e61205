"""Write the example velocity series that configs/paper_uniform_series.yaml reads.

The series is one realisation of bedsim's own synthetic forcing for the
uniform bed (configs/paper_uniform.yaml: mean 1.20 m/s, intensity 0.29,
integral time 0.1 s, seed 1), sampled every 2 ms over 10.6 s (a 10 s run
plus the advection time L / u_bar = 0.5 s across the box), unscaled. It is
an example of the file format (CSV, columns t [s] and u [m/s]), not a
measurement. Run from the repository root:

    python scripts/make_example_series.py
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bedsim.core.forcing import make_forcing  # noqa: E402
from bedsim.edge.case import load_case  # noqa: E402

OUT = ROOT / "configs" / "series" / "uniform_synthetic.csv"


def main():
    case = load_case(ROOT / "configs" / "paper_uniform.yaml",
                     ["time.duration=10.1", "time.dt=0.002"])
    forcing = make_forcing(case)
    lines = ["t,u"] + [f"{k * forcing.dt:.3f},{u:.5f}" for k, u in enumerate(forcing.u)]
    OUT.write_text("\n".join(lines) + "\n")
    print(f"{OUT}: {len(forcing.u)} samples, {forcing.dt * (len(forcing.u) - 1):.3f} s")


if __name__ == "__main__":
    main()
