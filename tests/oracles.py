"""Plain-Python reference implementations the compiled kernels are tested against.

They use different methods on purpose (scipy's KD-tree and linear
programmes), so agreement is evidence rather than repetition.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import cKDTree


def min_image_vec(d, length, width):
    d = np.array(d, dtype=float)
    d[..., 0] -= length * np.round(d[..., 0] / length)
    d[..., 1] -= width * np.round(d[..., 1] / width)
    return d


def pair_gap(sim, i, j):
    """Surface gap [m] between grains ``i`` and ``j`` of a simulation,
    through the nearest periodic image."""
    dom = sim.case.domain
    sep = min_image_vec(sim.pos[i] - sim.pos[j], dom.length, dom.width)
    return float(np.linalg.norm(sep) - sim.radius[i] - sim.radius[j])


def touching_pairs(pos, diameter, length, width, tol):
    """All pairs (i < j) whose surfaces are closer than ``tol`` [m], with
    their gaps, found by a periodic KD-tree in x and y."""
    zspan = 10.0 * (pos[:, 2].max() + diameter.max()) + 1.0
    tree = cKDTree(np.c_[pos[:, 0], pos[:, 1], pos[:, 2]], boxsize=[length, width, zspan])
    pairs = tree.query_pairs(diameter.max() + tol, output_type="ndarray")
    sep = min_image_vec(pos[pairs[:, 0]] - pos[pairs[:, 1]], length, width)
    gap = np.linalg.norm(sep, axis=1) - (diameter[pairs[:, 0]] + diameter[pairs[:, 1]]) / 2
    keep = gap < tol
    return pairs[keep], gap[keep], sep[keep]


def contact_normals(pos, diameter, length, width, tol):
    """Per grain, the (K, 3) array of unit normals from its contacts (floor
    included as +z)."""
    pairs, _gap, sep = touching_pairs(pos, diameter, length, width, tol)
    normals = [[] for _ in range(len(diameter))]
    for (i, j), s in zip(pairs, sep):
        u = s / np.linalg.norm(s)
        normals[i].append(u)
        normals[j].append(-u)
    for i in np.flatnonzero(pos[:, 2] - diameter / 2 < tol):
        normals[i].append(np.array([0.0, 0.0, 1.0]))
    return [np.array(n).reshape(-1, 3) for n in normals]


def lp_in_cone(normals, v, tol=1e-9):
    """Is ``v`` a non-negative combination of the normals? (LP feasibility)"""
    k = len(normals)
    if k == 0:
        return bool(np.linalg.norm(v) < tol)
    res = linprog(np.zeros(k), A_eq=normals.T, b_eq=v, bounds=[(0, None)] * k, method="highs")
    return res.status == 0


def lp_locked(normals):
    """Locked criterion by LP: is there d != 0 with d . n_j >= 0 for all j?

    Maximise sum_j s_j with N d = s, s >= 0, -1 <= d <= 1. A positive optimum
    gives a free direction. A zero optimum leaves only d with N d = 0, which
    is nonzero iff the normals do not span R^3. Locked iff neither.
    """
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    k = len(normals)
    if k == 0 or np.linalg.matrix_rank(normals, tol=1e-9) < 3:
        return False
    # variables [d (3), s (k)]
    c = np.r_[np.zeros(3), -np.ones(k)]
    a_eq = np.c_[normals, -np.eye(k)]
    bounds = [(-1, 1)] * 3 + [(0, None)] * k
    res = linprog(c, A_eq=a_eq, b_eq=np.zeros(k), bounds=bounds, method="highs")
    assert res.status == 0
    return -res.fun < 1e-9


def paper_triplet_locked(contact_points, centre):
    """The paper's test ("Algorithm" section): for each triplet of contact
    points, a plane; if any remaining contact point lies on the other side of
    the parallel plane through the centre, the grain "cannot move"."""
    pts = np.asarray(contact_points, dtype=float)
    k = len(pts)
    if k < 4:
        return False
    from itertools import combinations

    for a, b, c in combinations(range(k), 3):
        nrm = np.cross(pts[b] - pts[a], pts[c] - pts[a])
        if np.linalg.norm(nrm) < 1e-14:
            continue
        side_triplet = np.sign(np.dot(pts[a] - centre, nrm))
        for m in range(k):
            if m in (a, b, c):
                continue
            if np.sign(np.dot(pts[m] - centre, nrm)) == -side_triplet:
                return True
    return False
