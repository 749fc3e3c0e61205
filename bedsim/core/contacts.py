"""Contacts of a resting or moving grain, and the cone tests on their normals.

A contact of grain ``i`` is a neighbour ``j`` with surface gap
``|x_i - x_j| - (r_i + r_j) < tol`` (``collisions.tolerance``, 1e-9 m by
default), or the floor when ``z_i - r_i < tol``. Its unit normal ``n_j``
points from the support toward the centre of ``i`` (``+z`` for the floor).
Normals are stored as rows of a ``(K, 3)`` array.

Everything here rests on one small non-negative least-squares problem
(:func:`nnls`): ``min_{lam >= 0} |sum_j lam_j n_j - b|``.

- *Stable* (docs/engine.md, "States"): gravity can be balanced by non-negative
  normal forces, i.e. the upward vertical lies in the cone of the normals:
  residual of ``b = +z`` is zero.
- *Locked* (state 5): no direction ``d != 0`` with ``d . n_j >= 0`` for all
  contacts, i.e. the origin lies strictly inside the convex hull of the
  normals. Equivalently the cone of the normals is all of R^3, which holds
  iff it contains the six directions ``+-e_x, +-e_y, +-e_z``. (The paper's
  triplet-plane test is not equivalent; see tests/test_contacts.py.)
- *Quasi-static descent*: the steepest direction of motion that does not push
  into any contact is the projection of the gravity direction ``g`` onto the
  cone ``{d : d . n_j >= 0}``. By Moreau's decomposition it is
  ``d = g + sum_j lam_j n_j`` with ``lam = argmin_{lam>=0} |sum lam_j n_j + g|``,
  and ``lam_j`` are the quasi-static normal forces per unit weight; ``d = 0``
  means the grain rests stably.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.geometry import moved, separation
from bedsim.core.jit import jit
from bedsim.core.neighbours import gather
from bedsim.core.records import ContactFilter, Grid
from bedsim.core.state import FLOOR, LOCKED, RESTING

CONE_TOL = 1e-9
"""Residual below which a unit vector counts as inside a cone of unit normals."""

GAP_TOLERANCES = 10.0
"""Largest surface gap, in contact tolerances, that any search of the engine
counts as a contact (a grain just hit by a moving one: the event loop's
``TOUCH_TOL_SCALE``)."""

OVERLAP_TOLERANCES = 10.0
"""Largest overlap of two grains, in contact tolerances, that a run goes on
with (the runtime guard stops it beyond; the engine keeps overlaps within
one)."""


@jit
def capacity_bound(r_big, r_small, gap, overlap):
    """Most neighbours of radius at least ``r_small`` [m] that a sphere of
    radius ``r_big`` [m] can touch, with gaps below ``gap`` [m] and no two of
    them (nor one and the sphere) overlapping by more than ``overlap`` [m].

    Shrink every neighbour to the ball of radius ``rho = r_small`` inside it
    that touches it where it is nearest the sphere. Two such balls overlap by
    no more than their neighbours do (their common part lies in the
    neighbours' lens, a slab ``overlap`` thick), so their centres lie at least
    ``s = 2 rho - overlap`` apart, at distances ``a`` from the sphere's
    centre within ``[A - overlap, A + gap]``, ``A = r_big + rho``. From
    ``s^2 = (a - b)^2 + 2ab (1 - cos theta)`` the directions of two
    neighbours are at least ``theta`` apart with
    ``1 - cos theta >= c = (s^2 - (overlap + gap)^2) / (2 (A + gap)^2)``.
    Caps of half-angle ``theta / 2`` about them are disjoint on the unit
    sphere, each of solid angle ``2 pi (1 - cos(theta / 2))``, so at most
    ``2 / (1 - sqrt(1 - c / 2))`` fit. (Equal spheres: 14, against the
    kissing number 12; large ratios approach hexagonal packing of the caps
    within 10 %.) Returns -1 when no bound follows (``c <= 0``)."""
    rho = r_small
    a_big = r_big + rho
    s = 2.0 * rho - overlap
    c = (s * s - (overlap + gap) ** 2) / (2.0 * (a_big + gap) ** 2)
    if s <= 0.0 or c <= 0.0:
        return -1
    c = min(c, 2.0)
    return int(math.floor(2.0 / (1.0 - math.sqrt(1.0 - 0.5 * c)) + 1e-9))


@jit
def contact_capacity(radius, tol):
    """Capacity of the per-grain contact buffers for grains of radii
    ``radius`` (N,) [m] and contact tolerance ``tol`` [m]: the neighbours the
    largest grain can touch (:func:`capacity_bound`, gaps up to
    ``GAP_TOLERANCES`` and overlaps up to ``OVERLAP_TOLERANCES`` tolerances)
    plus the floor, and never more than there are grains plus the floor.
    More contacts than this cannot occur while the grains keep within those
    overlaps, so no search overflows silently: one that would is reported."""
    n = radius.shape[0]
    if n == 0:
        return 1
    return capacity_for(radius.max(), radius.min(), n, tol)


@jit
def capacity_for(r_big, r_small, n, tol):
    """:func:`contact_capacity` of ``n`` grains of radii from ``r_small`` to
    ``r_big`` [m]: :func:`capacity_bound` plus the floor, at most ``n + 1``."""
    bound = capacity_bound(r_big, r_small, GAP_TOLERANCES * tol, OVERLAP_TOLERANCES * tol)
    if bound < 0 or bound > n:
        return n + 1
    return bound + 1


@jit
def _solve_small(m, rhs, n, out):
    """Solve the ``n x n`` system ``m x = rhs`` (n <= 4) by Gaussian
    elimination with partial pivoting; ``m`` and ``rhs`` are overwritten.
    Returns False when the system is singular."""
    for col in range(n):
        piv = col
        big = abs(m[col, col])
        for r in range(col + 1, n):
            if abs(m[r, col]) > big:
                big = abs(m[r, col])
                piv = r
        if big < 1e-14:
            return False
        if piv != col:
            for c in range(n):
                m[col, c], m[piv, c] = m[piv, c], m[col, c]
            rhs[col], rhs[piv] = rhs[piv], rhs[col]
        for r in range(col + 1, n):
            f = m[r, col] / m[col, col]
            for c in range(col, n):
                m[r, c] -= f * m[col, c]
            rhs[r] -= f * rhs[col]
    for col in range(n - 1, -1, -1):
        s = rhs[col]
        for c in range(col + 1, n):
            s -= m[col, c] * out[c]
        out[col] = s / m[col, col]
    return True


@jit
def _normal_equations(normals, active, na, b, m, rhs):
    """Gram matrix ``m`` and right-hand side ``rhs`` of the least-squares
    problem over the ``na`` rows listed in ``active``."""
    for p in range(na):
        jp = active[p]
        rhs[p] = normals[jp, 0] * b[0] + normals[jp, 1] * b[1] + normals[jp, 2] * b[2]
        for q in range(na):
            jq = active[q]
            m[p, q] = (normals[jp, 0] * normals[jq, 0] + normals[jp, 1] * normals[jq, 1]
                       + normals[jp, 2] * normals[jq, 2])


@jit
def _lstsq_subset(normals, active, na, b, out):
    """Least squares ``min |sum_{a in active} s_a n_a - b|`` over the
    ``na`` rows listed in ``active``; solution written to ``out[:na]``.

    Normal equations plus one step of iterative refinement: nearly parallel
    normals (a grain held at the equators of its supports) square the
    condition number, and the refinement restores the lost digits.
    """
    m = np.empty((4, 4))
    rhs = np.empty(4)
    _normal_equations(normals, active, na, b, m, rhs)
    if not _solve_small(m, rhs, na, out):
        return False
    res = np.empty(3)
    for c in range(3):
        res[c] = b[c]
        for p in range(na):
            res[c] -= out[p] * normals[active[p], c]
    delta = np.empty(4)
    _normal_equations(normals, active, na, res, m, rhs)
    if _solve_small(m, rhs, na, delta):
        for p in range(na):
            out[p] += delta[p]
    return True


@jit
def nnls(normals, k, b, lam):
    """Lawson-Hanson non-negative least squares in three dimensions.

    Minimises ``|sum_j lam_j n_j - b|`` over ``lam >= 0``.

    normals : (>=k, 3) unit rows; k : number used; b : (3,); lam : (>=k,)
    output. Returns the residual norm. At most three normals are active at
    the optimum (Caratheodory), so the inner systems are at most 3 x 3.
    """
    return nnls_work(normals, k, b, lam, np.empty(4, dtype=np.int64),
                     np.empty(max(k, 1), dtype=np.bool_), np.empty(max(k, 1), dtype=np.bool_))


@jit
def nnls_work(normals, k, b, lam, active, in_p, banned):
    """:func:`nnls` with caller-owned work arrays (``active`` (4,) int64,
    ``in_p`` and ``banned`` (>=k,) bool), for callers that solve many."""
    for j in range(k):
        lam[j] = 0.0
    if k == 0:
        return np.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    na = 0
    for j in range(k):
        in_p[j] = False
        banned[j] = False
    s = np.empty(4)
    res = np.empty(3)
    for _outer in range(3 * k + 6):
        for c in range(3):
            res[c] = b[c]
        for j in range(k):
            for c in range(3):
                res[c] -= lam[j] * normals[j, c]
        best = -1
        wbest = 1e-13
        for j in range(k):
            if in_p[j] or banned[j]:
                continue
            w = normals[j, 0] * res[0] + normals[j, 1] * res[1] + normals[j, 2] * res[2]
            if w > wbest:
                wbest = w
                best = j
        if best < 0 or na >= 3:
            break
        active[na] = best
        na += 1
        in_p[best] = True
        for _inner in range(k + 2):
            if not _lstsq_subset(normals, active, na, b, s):
                # dependent on the active ones: it cannot lower the residual
                na -= 1
                in_p[best] = False
                banned[best] = True
                break
            ok = True
            for p in range(na):
                if s[p] <= 0.0:
                    ok = False
            if ok:
                for p in range(na):
                    lam[active[p]] = s[p]
                break
            alpha = 1.0
            for p in range(na):
                if s[p] <= 0.0:
                    x = lam[active[p]]
                    a = x / (x - s[p]) if x - s[p] > 0.0 else 0.0
                    if a < alpha:
                        alpha = a
            for p in range(na):
                jp = active[p]
                lam[jp] += alpha * (s[p] - lam[jp])
            keep = 0
            for p in range(na):
                jp = active[p]
                if lam[jp] > 1e-15:
                    active[keep] = jp
                    keep += 1
                else:
                    lam[jp] = 0.0
                    in_p[jp] = False
            na = keep
            if na == 0:
                break
    for c in range(3):
        res[c] = b[c]
    for j in range(k):
        for c in range(3):
            res[c] -= lam[j] * normals[j, c]
    return np.sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2])


@jit
def in_cone(normals, k, v):
    """True if the unit vector ``v`` lies in the cone of the ``k`` normals."""
    lam = np.empty(max(k, 1))
    return nnls(normals, k, v, lam) < CONE_TOL


@jit
def is_stable(normals, k):
    """Gravity (along ``-z``) balanced by non-negative normal forces."""
    up = np.array([0.0, 0.0, 1.0])
    return in_cone(normals, k, up)


_TETRA = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0],
                   [-1.0, -1.0, 1.0]]) / np.sqrt(3.0)
"""Vertices of a regular tetrahedron: their positive combinations are all of R^3."""


@jit
def is_locked(normals, k):
    """State 5 test: the cone of the normals is all of R^3.

    A convex cone is all of R^3 iff it holds four directions whose positive
    combinations are (the vertices of a regular tetrahedron): four small
    NNLS problems. A direction that pushes into no contact (``d . n_j >= 0``
    for all j) along an axis settles "not locked" first, without any."""
    if k < 4:
        return False
    for axis in range(3):
        for sign in (1.0, -1.0):
            free = True
            for j in range(k):
                if sign * normals[j, axis] < 0.0:
                    free = False
                    break
            if free:
                return False
    lam = np.empty(k)
    active = np.empty(4, dtype=np.int64)
    in_p = np.empty(k, dtype=np.bool_)
    banned = np.empty(k, dtype=np.bool_)
    e = np.empty(3)
    for v in range(4):
        for c in range(3):
            e[c] = _TETRA[v, c]
        if nnls_work(normals, k, e, lam, active, in_p, banned) >= CONE_TOL:
            return False
    return True


@jit
def descent_direction(normals, k, g, lam, d):
    """Steepest admissible direction ``d`` for gravity direction ``g``.

    ``d = g + sum_j lam_j n_j``, ``lam = argmin_{lam >= 0} |sum lam_j n_j + g|``
    (projection of ``g`` onto the polar of the contact cone). ``lam`` (per unit
    weight) are the quasi-static normal forces; returns ``|d|``.
    """
    mg = np.empty(3)
    for c in range(3):
        mg[c] = -g[c]
    nnls(normals, k, mg, lam)
    for c in range(3):
        d[c] = g[c]
    for j in range(k):
        for c in range(3):
            d[c] += lam[j] * normals[j, c]
    return np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])


@jit
def settled_filter(n_settled):
    """Contacts with grains ``0 .. n_settled - 1`` only, whatever their
    state (the settled grains of a deposition; all grains with N)."""
    return ContactFilter(n_settled, np.empty(0, dtype=np.int8), np.empty(0, dtype=np.bool_),
                         np.empty((0, 3)), 0.0)


@jit
def contacts_near(i, x, r, reach, tol, pos, radius, grid, flt, rows):
    """Contacts of a sphere of radius ``r`` [m] centred at ``x`` (3,) [m]:
    the one contact search of bedsim.

    Every grain of the cell list ``grid`` (a :class:`bedsim.core.records.Grid`)
    within ``reach`` [m] of ``x`` whose surface gap is below ``tol`` [m],
    grain ``i`` itself excluded, that the filter ``flt``
    (:class:`bedsim.core.records.ContactFilter`) accepts: an index below
    ``flt.limit``, and, when ``flt.state`` is not empty, at rest or fixed or
    moving slower than ``sqrt(flt.slow2)`` [m/s]. Then the floor, if within
    ``tol``. Candidates are taken in cell-list order, so ties break the same
    way everywhere. Writes into ``rows = (cand, idx, nrm, dinv)``: neighbour
    indices (``FLOOR`` for the floor), unit normals toward the sphere and
    ``1 / (r + r_j)`` (0 for the floor). Returns the number of contacts, or
    -1 if a buffer overflowed.
    """
    cand, idx, nrm, dinv = rows
    length = grid.sizes[3]
    width = grid.sizes[4]
    m = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, grid.head, grid.nxt, grid.dims,
               grid.sizes, cand)
    if m < 0:
        return -1
    by_state = flt.state.shape[0] > 0
    vel = flt.vel
    k = 0
    for p in range(m):
        j = cand[p]
        if j == i or j >= flt.limit:
            continue
        if by_state and flt.state[j] < RESTING and not flt.fixed[j]:
            if vel[j, 0] ** 2 + vel[j, 1] ** 2 + vel[j, 2] ** 2 >= flt.slow2:
                continue
        dx, dy, dz = separation(x, pos, j, length, width)
        d = r + radius[j]
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        if dist - d < tol:
            if k >= idx.shape[0]:
                return -1
            idx[k] = j
            nrm[k, 0] = dx / dist
            nrm[k, 1] = dy / dist
            nrm[k, 2] = dz / dist
            dinv[k] = 1.0 / d
            k += 1
    if x[2] - r < tol:
        if k >= idx.shape[0]:
            return -1
        idx[k] = FLOOR
        nrm[k, 0] = 0.0
        nrm[k, 1] = 0.0
        nrm[k, 2] = 1.0
        dinv[k] = 0.0
        k += 1
    return k


@jit
def contact_buffers(radius, tol):
    """Work arrays of :func:`contacts_of` for the grains of radii ``radius``
    (N,) [m] with contact tolerance ``tol`` [m]: ``(cand, idx, normals, dinv,
    filter)``, room for every grain as a candidate (a search never visits a
    grain twice) and :func:`contact_capacity` contacts; the filter made once
    here rather than at every search."""
    n = radius.shape[0]
    cap = contact_capacity(radius, tol)
    return (np.empty(max(n, 1), dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty((cap, 3)), np.empty(cap), settled_filter(n))


@jit
def contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs):
    """Contacts of grain ``i`` where it is, among all grains (gap below
    ``tol`` [m]); indices and normals land in ``bufs[1]`` and ``bufs[2]``
    (:func:`contact_buffers`)."""
    r = radius[i]
    return contacts_near(i, pos[i], r, r + r_max + tol, tol, pos, radius,
                         Grid(head, nxt, dims, sizes), bufs[4],
                         (bufs[0], bufs[1], bufs[2], bufs[3]))


@jit
def classify_rest(pos, radius, n, head, nxt, dims, sizes, r_max, tol, state, ncontact):
    """States of grains at rest: 5 (locked) or 4 (able to move), and their
    number of contacts (floor included). Returns -1, or the first grain whose
    contact buffers overflowed."""
    bufs = contact_buffers(radius, tol)
    normals = bufs[2]
    for i in range(n):
        k = contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs)
        if k < 0:
            return i
        ncontact[i] = k
        state[i] = LOCKED if is_locked(normals, k) else RESTING
    return -1


@jit
def count_contacts(pos, radius, n, head, nxt, dims, sizes, r_max, tol, out):
    """Touching neighbours of every grain (the floor counted as one) into
    ``out`` (n,). Returns -1, or the first grain whose buffers overflowed.
    (The contacts of :func:`classify_rest` without its locked test, which
    costs most of it: this runs at every output frame.)"""
    bufs = contact_buffers(radius, tol)
    for i in range(n):
        k = contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs)
        if k < 0:
            return i
        out[i] = k
    return -1


@jit
def recount_contacts(pos, old, radius, n, head, nxt, dims, sizes, r_max, tol, out):
    """Bring the contact counts ``out`` (n,) of :func:`count_contacts`, made
    when the grains were at ``old`` (n, 3) [m], up to date at ``pos``.

    A count changes only when the grain or one it touches (before or after)
    moved, so every grain within reach of where a moved grain was or now is
    is counted afresh, and the rest keep theirs. Returns -1, or the first
    grain whose buffers overflowed (then count everything afresh)."""
    bufs = contact_buffers(radius, tol)
    cand = bufs[0]
    dirty = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if not moved(pos, old, i):
            continue
        dirty[i] = True
        reach = radius[i] + r_max + tol
        for where in (pos[i], old[i]):
            m = gather(where[0], where[1], reach, where[2] - reach, where[2] + reach, head, nxt,
                       dims, sizes, cand)
            if m < 0:
                return count_contacts(pos, radius, n, head, nxt, dims, sizes, r_max, tol, out)
            for p in range(m):
                dirty[cand[p]] = True
    for i in range(n):
        if dirty[i]:
            k = contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs)
            if k < 0:
                return i
            out[i] = k
    return -1
