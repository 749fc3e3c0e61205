"""The restitution laws of bedsim against the collision Stokes number.

Draws e(St) of ``collisions.law: step`` (the paper: e = 0.65 above St_c =
105, where Schmeeckle et al. (2001) found critical Stokes numbers of 39-105
for natural grains) and of ``measured`` (Legendre, Daniel & Guiraud 2005:
e / e_dry = exp(-35 / St_L), none below St_L = 10, where Joseph et al. (2001)
saw no rebound; near the dry value above about 500, as they also found),
on the Stokes number of Eq. 45 and on Legendre et al.'s, which counts the
added mass. The points are the check values the fit itself gives at St_L =
10, 35, 100 and 500 (0.030, 0.368, 0.705, 0.932): no measured points are
drawn, because none were published as numbers that this project could
ship.

    python scripts/plot_restitution.py docs/figures/restitution.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RHO_S, RHO_F, E_DRY, ST_C = 2650.0, 1000.0, 0.65, 105.0


def main(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st_l = np.logspace(0, 4, 400)
    measured = np.where(st_l >= 10.0, E_DRY * np.exp(-35.0 / st_l), 0.0)
    st = st_l * RHO_S / (RHO_S + 0.5 * RHO_F)           # Eq. 45, solid mass only
    step = np.where(st > ST_C, E_DRY, 0.0)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.axvspan(39 * (RHO_S + 0.5 * RHO_F) / RHO_S, 105 * (RHO_S + 0.5 * RHO_F) / RHO_S,
               color="0.9", label="critical St of natural grains, 39-105\n"
               "(Schmeeckle et al. 2001)")
    ax.plot(st_l, step, "C0-", lw=2, label=f"step (paper): e = {E_DRY} above St = {ST_C:g}")
    ax.plot(st_l, measured, "C1-", lw=2,
            label="measured: e_dry exp(-35 / St_L), none below 10\n(Legendre et al. 2005)")
    check = np.array([10.0, 35.0, 100.0, 500.0])
    ax.plot(check, E_DRY * np.array([0.030, 0.368, 0.705, 0.932]), "ko", ms=5,
            label="the fit's check values")
    ax.axvline(10.0, color="k", ls=":", lw=1)
    ax.text(10.5, 0.02, "no rebound below\n(Joseph et al. 2001)", fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel(r"$St_L = (\rho_s + \rho_f/2)\,V_n D / (9\mu)$  "
                  r"(= St of Eq. 45 $\times (\rho_s + \rho_f/2)/\rho_s$)")
    ax.set_ylabel("coefficient of restitution e [-]")
    ax.set_ylim(0, 0.75)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"Immersed collisions, quartz in water, e_dry = {E_DRY}", fontsize=9)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "docs" / "figures" / "restitution.png"))
