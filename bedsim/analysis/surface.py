"""Which grains lie at the top of the bed, from one frame's positions.

Schmeeckle & Nelson (2003) give the hiding of their Fig. 10 for the grains
at the top of the bed only; :func:`topmost_grains` picks them. This module
reads no file and never imports the compiled core (``bedsim analyze`` runs
where numba is not installed). The tilt test's selection
(:func:`bedsim.commands.tilt.surface_mask`) is another one: it looks up
from each grain's highest point rather than its centre, and then keeps only
grains that carry no other, which a pocket angle needs.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def topmost_grains(pos, diameter, length, width):
    """The topmost grains of one frame.

    Grain ``i`` is topmost when the vertical line through its centre meets
    no grain ``j`` whose centre is higher: there is no ``j`` with
    ``z_j > z_i`` and a horizontal distance between the centres below
    ``r_j``. The box is periodic in x and y, so the horizontal distance is
    that of the nearest periodic images (the minimum image). Every grain
    given takes part, fixed or moving, as a grain that covers another; the
    caller drops those it does not want (``bedsim analyze`` the fixed ones).

    Parameters
    ----------
    pos : array_like, shape (N, 3)
        Centres [m]: x and y anywhere (wrapped into the box here), z up.
    diameter : array_like, shape (N,)
        Grain diameters [m], positive.
    length, width : float
        The periodic box along x and y [m], positive; each more than one
        diameter of the largest grain, so that a grain meets at most one
        image of another.

    Returns
    -------
    numpy.ndarray of bool, shape (N,)
        True for the topmost grains. At least the highest grain is one.
    """
    pos = np.asarray(pos, dtype=float).reshape(-1, 3)
    radius = 0.5 * np.asarray(diameter, dtype=float).ravel()
    if radius.size != len(pos):
        raise ValueError(f"{len(pos)} positions and {radius.size} diameters")
    box = np.array([length, width], dtype=float)
    if not (np.all(np.isfinite(box)) and np.all(box > 0)):
        raise ValueError(f"the box must be positive, got {length} x {width}")
    covered = np.zeros(len(radius), dtype=bool)
    if radius.size < 2:
        return ~covered
    xy = np.mod(pos[:, :2], box)
    # np.mod of a tiny negative number rounds up to the box itself, which
    # the periodic tree refuses: that point is 0.
    xy[xy >= box] = 0.0
    # Pairs closer than the largest radius hold every pair where one grain
    # can meet the line through the other's centre; the tree measures them
    # across the periodic sides.
    tree = cKDTree(xy, boxsize=box)
    pairs = tree.query_pairs(float(radius.max()), output_type="ndarray")
    if pairs.size == 0:
        return ~covered
    a, b = pairs[:, 0], pairs[:, 1]
    d = xy[b] - xy[a]
    d -= box * np.round(d / box)            # the minimum image
    h2 = np.einsum("ij,ij->i", d, d)
    z = pos[:, 2]
    covered[a[(z[b] > z[a]) & (h2 < radius[b] ** 2)]] = True
    covered[b[(z[a] > z[b]) & (h2 < radius[a] ** 2)]] = True
    return ~covered
