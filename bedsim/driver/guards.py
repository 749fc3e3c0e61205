"""Runtime guards: a run whose state is no longer physical stops, with a
message that says where, instead of writing frames that look like results.

Checked at every output frame (docs/output.md, "Runtime guards"):

- every position and velocity is finite;
- no two grains overlap by more than ``OVERLAP_TOLERANCES`` contact
  tolerances (``collisions.tolerance``), periodic images in x and y
  included. The engine keeps overlaps within one tolerance; ten is far
  beyond anything it does on purpose.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from bedsim.core.contacts import OVERLAP_TOLERANCES
from bedsim.core.state import STATE_MEANINGS

_NAMES = STATE_MEANINGS.split()


class GuardError(RuntimeError):
    """A run stopped by a runtime guard; the message names the grain, the
    step, its state and its neighbour."""


def state_name(state, i) -> str:
    """The name of grain ``i``'s state (``moving``, ``resting``, ...)."""
    s = int(state[i])
    return _NAMES[s - 1] if 1 <= s <= len(_NAMES) else f"state {s}"


def pair_gaps(pos, radius, length, width):
    """Surface gaps [m] of every pair of grains whose centres lie within
    twice the largest radius (periodic in x and y): ``(i, j, gap)``, each
    (P,), with ``i < j``; negative gaps are overlaps. pos : (N, 3) [m], x
    and y inside the box; radius : (N,) [m]."""
    empty = np.zeros(0, dtype=np.int64)
    if len(radius) < 2:
        return empty, empty, np.zeros(0)
    rmax = float(radius.max())
    z = pos[:, 2] - min(float(pos[:, 2].min()), 0.0)
    data = np.column_stack([np.mod(pos[:, 0], length), np.mod(pos[:, 1], width), z])
    # a box tall enough that no pair is found through the top and bottom
    tree = cKDTree(data, boxsize=[length, width, float(z.max()) + 4.0 * rmax + 1.0])
    pairs = tree.query_pairs(2.0 * rmax, output_type="ndarray")
    if pairs.size == 0:
        return empty, empty, np.zeros(0)
    i, j = pairs[:, 0], pairs[:, 1]
    d = pos[j] - pos[i]
    d[:, 0] -= length * np.round(d[:, 0] / length)
    d[:, 1] -= width * np.round(d[:, 1] / width)
    return i, j, np.sqrt((d * d).sum(axis=1)) - radius[i] - radius[j]


def first_fault(pos, vel, radius, state, sup, length, width, tol, step, time):
    """The first broken guard as a message, or None.

    pos, vel : (N, 3) [m], [m/s]; radius : (N,) [m]; state : (N,) int8;
    sup : (N, 2) supports of moving grains; length, width : box [m];
    tol : contact tolerance [m]; step, time : where the run is [-], [s].
    """
    where = f"at step {step} (t = {time:.6g} s)"
    finite = np.isfinite(pos).all(axis=1) & np.isfinite(vel).all(axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        near = [int(j) for j in sup[i] if j >= 0]
        return (f"grain {i} ({state_name(state, i)}) has a position or velocity that is not a "
                f"number {where}; its supports: {near if near else 'none'}")
    i, j, gap = pair_gaps(pos, radius, length, width)
    if gap.size == 0:
        return None
    k = int(np.argmin(gap))
    if gap[k] >= -OVERLAP_TOLERANCES * tol:
        return None
    a, b = int(i[k]), int(j[k])
    return (f"grain {a} ({state_name(state, a)}) overlaps grain {b} ({state_name(state, b)}) by "
            f"{-gap[k]:.3g} m, more than {OVERLAP_TOLERANCES:g} x collisions.tolerance "
            f"({tol:g} m), {where}")
