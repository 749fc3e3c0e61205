"""The mean velocity above the bed top: ``forcing.profile`` (docs/engine.md,
"Velocity above the bed").

``uniform`` (the paper): every grain sees the forcing velocity ``u(x, t)``
whatever its height. ``log``: above the bed top ``z_top`` the mean velocity
grows as over a rough wall,

    u(x, z, t) = u(x, t) + (u* / kappa) ln(1 + (z - z_top) / z0)      z > z_top

and is ``u(x, t)`` at and below ``z_top`` [m/s]. The forcing series stays
the velocity at the bed top; ``u* = forcing.ustar_ratio u_bar`` [m/s],
``kappa = 0.41`` (von Karman), ``z0 = forcing.z0_d84 D84`` [m]. The
increment is a mean-flow one: the wake law (Eqs. 1-3) scales the mean part
of a shaded slice's velocity, ``u_bar + du``, and leaves the fluctuation
``u - u_bar`` as it is, so below the top nothing changes.

The ``1 +`` puts the log law's origin at ``z_top - z0`` (the bed top is the
level where the log profile equals the forcing), so that the increment is 0
at the top and continuous; over ``(z - z_top) >> z0`` it is the rough-wall
law ``(u*/kappa) ln((z - z_top)/z0)`` plus the velocity at the top.

The bed top is fixed for a run (:func:`bed_top`, from the grains the run
starts from), so that a resting grain's cached thresholds, which depend on
the velocity its slices see, stay valid.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.jit import jit

KAPPA = 0.41
"""The von Karman constant."""


@jit
def increment(z, prm):
    """The mean-velocity increment [m/s] at height ``z`` [m] above the bed
    top ``prm.z_top`` (0 at and below it, and with ``forcing.profile:
    uniform``, where ``prm.ustar_kappa`` is 0)."""
    dz = z - prm.z_top
    if dz <= 0.0 or prm.ustar_kappa == 0.0:
        return 0.0
    return prm.ustar_kappa * math.log(1.0 + dz / prm.z0)


def bed_top(pos, radius, length, width, cell):
    """The bed top [m]: the mean over vertical columns of about ``cell`` [m]
    a side (the box cut into ``length // cell`` by ``width // cell`` equal
    columns) of the highest grain top ``z + r`` whose centre lies in the
    column; columns holding no centre are left out. ``pos`` (N, 3) [m] wrapped into the box
    ``length`` x ``width`` [m], ``radius`` (N,) [m]. 0 for no grains."""
    pos = np.asarray(pos, dtype=float)
    if len(pos) == 0:
        return 0.0
    nx = max(1, int(length // cell))
    ny = max(1, int(width // cell))
    ix = np.minimum((pos[:, 0] % length) / length * nx, nx - 1).astype(np.intp)
    iy = np.minimum((pos[:, 1] % width) / width * ny, ny - 1).astype(np.intp)
    col = ix * ny + iy
    top = np.full(nx * ny, -np.inf)
    np.maximum.at(top, col, pos[:, 2] + np.asarray(radius, dtype=float))
    return float(np.mean(top[np.isfinite(top)]))


def size_by_volume(diameters, fraction):
    """The diameter [m] below which ``fraction`` (0-1) of the grains' volume
    lies: grains sorted by size, cumulative volume interpolated linearly
    between neighbouring grains (D50 for 0.5, D84 for 0.84)."""
    d = np.sort(np.asarray(diameters, dtype=float))
    cum = np.cumsum(d**3)
    cum /= cum[-1]
    return float(np.interp(fraction, cum, d))
