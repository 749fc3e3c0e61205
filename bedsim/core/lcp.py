"""A small linear complementarity problem: the normal forces (or impulses)
among touching moving grains (docs/engine.md, "Clusters of touching moving
grains").

Find ``lam >= 0`` with ``w = W lam + q >= 0`` and ``lam . w = 0``, ``W``
(m, m) symmetric positive semi-definite (the contacts' Delassus matrix).
Projected Gauss-Seidel: each sweep sets every unknown in turn to the value
that makes its own row zero, clipped at zero; the rows are formed from the
bodies' net contact forces, not from a stored matrix (:func:`solve_pgs`).
It converges for such ``W`` (Cottle, Pang & Stone 1992, "The Linear
Complementarity Problem", Sec. 5.2) and, where contacts are redundant (a
ring of three grains), to one of the equivalent force sets; the motion they
give is the same.
"""

from __future__ import annotations

from bedsim.core.geometry import dot3
from bedsim.core.jit import jit

PGS_SWEEPS = 100
"""Sweeps at most; a problem of a few contacts converges in a handful."""


@jit
def solve_pgs(pa, pb, ana, anb, pn, diag, q, rows, m, lam, force, rtol):
    """Projected Gauss-Seidel for contacts between bodies, without the
    matrix: contact ``p`` pushes body ``pa[p]`` along its unit normal
    ``pn[p]`` (3,) and body ``pb[p]`` against it (``pb < 0``: a body that
    does not move), and a body's response to a force ``F`` is linear,
    ``A F``. The contact's row of ``W lam`` is then

        (W lam)_p = (A_a n_p) . F_a - (A_b n_p) . F_b

    with ``F_a = sum_e s_ae lam_e n_e`` the contacts' net force on body
    ``a`` (``s = +1`` on ``pa``, ``-1`` on ``pb``; ``A`` symmetric), so
    that a sweep costs O(contacts) rather than O(contacts^2): each unknown
    that changes moves the net forces of its two bodies (the "sequential
    impulses" of rigid-body engines, with the same iterates as Gauss-Seidel
    on the stored matrix).

    ``rows`` (m,): the contacts of the problem; ``ana``, ``anb`` (P, 3):
    ``A n_p`` of each side; ``diag`` (m,) ``W_pp`` (0 or less: the unknown
    is held at 0); ``q`` (m,) the free terms; ``lam`` (m,) the warm start,
    overwritten with the solution; ``force`` (B, 3) work space for the net
    forces, all bodies named in ``pa``/``pb`` (zeroed here). Stops when no
    unknown changes by more than ``rtol`` times the largest; returns the
    sweeps used."""
    for u in range(m):
        p = rows[u]
        for k in range(3):
            force[pa[p], k] = 0.0
            if pb[p] >= 0:
                force[pb[p], k] = 0.0
    for u in range(m):
        _push(pa, pb, pn, rows[u], lam[u], force)
    for sweep in range(PGS_SWEEPS):
        change = 0.0
        big = 0.0
        for u in range(m):
            p = rows[u]
            new = 0.0
            if diag[u] > 0.0:
                r = q[u] + dot3(ana[p], force[pa[p]])
                if pb[p] >= 0:
                    r -= dot3(anb[p], force[pb[p]])
                new = max(0.0, lam[u] - r / diag[u])
            delta = new - lam[u]
            if delta != 0.0:
                _push(pa, pb, pn, p, delta, force)
                lam[u] = new
            change = max(change, abs(delta))
            big = max(big, new)
        if change <= rtol * big:
            return sweep + 1
    return PGS_SWEEPS


@jit
def _push(pa, pb, pn, p, amount, force):
    for k in range(3):
        force[pa[p], k] += amount * pn[p, k]
        if pb[p] >= 0:
            force[pb[p], k] -= amount * pn[p, k]
