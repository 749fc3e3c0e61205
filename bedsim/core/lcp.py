"""A small linear complementarity problem: the normal forces (or impulses)
among touching moving grains (docs/engine.md, "Clusters of touching moving
grains").

Find ``lam >= 0`` with ``w = W lam + q >= 0`` and ``lam . w = 0``, ``W``
(m, m) symmetric positive semi-definite (the contacts' Delassus matrix).
Projected Gauss-Seidel: each sweep sets every unknown in turn to the value
that makes its own row zero, clipped at zero. It converges for such ``W``
(Cottle, Pang & Stone 1992, "The Linear Complementarity Problem", Sec. 5.2)
and, where contacts are redundant (a ring of three grains), to one of the
equivalent force sets; the motion they give is the same.
"""

from __future__ import annotations

from bedsim.core.jit import jit

PGS_SWEEPS = 100
"""Sweeps at most; a problem of a few contacts converges in a handful."""


@jit
def solve_pgs(wmat, q, m, lam, rtol):
    """Projected Gauss-Seidel on the first ``m`` rows of ``wmat`` (M, M) and
    ``q`` (M,), from the warm start ``lam`` (M,) (overwritten with the
    solution). Stops when no unknown changes by more than ``rtol`` times the
    largest; returns the sweeps used."""
    for sweep in range(PGS_SWEEPS):
        change = 0.0
        big = 0.0
        for c in range(m):
            d = wmat[c, c]
            if d <= 0.0:
                lam[c] = 0.0
                continue
            r = q[c]
            for e in range(m):
                r += wmat[c, e] * lam[e]
            new = lam[c] - r / d
            if new < 0.0:
                new = 0.0
            change = max(change, abs(new - lam[c]))
            big = max(big, new)
            lam[c] = new
        if change <= rtol * big:
            return sweep + 1
    return PGS_SWEEPS
