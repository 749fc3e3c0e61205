"""The mean velocity above the bed top: ``forcing.profile`` (docs/engine.md,
"Velocity above the bed").

``uniform`` (the paper): every grain sees the forcing velocity ``u(x, t)``
whatever its height. ``log``: the mean velocity follows the rough-wall law
``U(z) = (u* / kappa) ln((z - d) / z0)`` (Nikuradse; ``d`` the zero-plane
level, ``z0`` the roughness length), with ``d`` placed so that the law gives
the forcing's mean ``u_bar`` at the bed top ``z_top``:
``z_top - d = z_ref = z0 exp(kappa u_bar / u*)``. Above the top, then,

    u(x, z, t) = u(x, t) + (u* / kappa) ln(1 + (z - z_top) / z_ref)      z > z_top

and ``u(x, t)`` at and below it [m/s]. The forcing series stays the velocity
at the bed top; ``u* = forcing.ustar_ratio u_bar``, so
``z_ref = z0 exp(kappa / ustar_ratio)`` (11.2 z0 with the default 0.17);
``kappa = 0.41`` (von Karman), ``z0 = forcing.z0_d84 D84`` [m]. The
increment is a mean-flow one: the wake law (Eqs. 1-3) scales the mean part
of a shaded slice's velocity, ``u_bar + du``, and leaves the fluctuation
``u - u_bar`` as it is, so below the top nothing changes.

Placing the law's origin at ``z_top - z0`` instead (``ln(1 + (z - z_top) /
z0)``) would add a whole boundary layer on top of a bed-top velocity that
already belongs to one: the gradient just above the top would be that of
the wall itself, 11 times steeper, and the mean velocity one D50 above the
top of the paper bed 0.59 m/s higher instead of 0.14 m/s.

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


def reference_height(z0, ustar_ratio):
    """``z_ref = z0 exp(kappa / ustar_ratio)`` [m]: the height of the bed top
    above the log law's zero plane, where the law with roughness length
    ``z0`` [m] gives ``u_bar = u* / ustar_ratio``."""
    return z0 * math.exp(KAPPA / ustar_ratio)


@jit
def increment(z, prm):
    """The mean-velocity increment [m/s] at height ``z`` [m] above the bed
    top ``prm.z_top``: ``(u*/kappa) ln(1 + (z - z_top) / z_ref)``, 0 at and
    below the top, and with ``forcing.profile: uniform`` (where
    ``prm.ustar_kappa`` is 0)."""
    dz = z - prm.z_top
    if dz <= 0.0 or prm.ustar_kappa == 0.0:
        return 0.0
    return prm.ustar_kappa * math.log(1.0 + dz / prm.z_ref)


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
