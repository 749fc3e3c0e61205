"""The matrix-free projected Gauss-Seidel of the clusters' contact problems
(``bedsim.core.lcp.solve_pgs``), against the complementarity conditions and
against Gauss-Seidel on the matrix built here from the same bodies."""

from __future__ import annotations

import numpy as np
import pytest

from bedsim.core.lcp import solve_pgs


def problem(seed, n_bodies=4, n_contacts=6, frac_fixed=0.3):
    """Random bodies and contacts between two of them, or one of them and a
    fixed body. A body's response ``A`` is that of a grain: ``I / M`` in
    free flight, or ``P_T / M_t`` on one support (the projection off a
    random normal), with ``M`` between 1 and 2."""
    rng = np.random.default_rng(seed)
    resp = []
    for b in range(n_bodies):
        mass = 1.0 + rng.random()
        a = np.eye(3) / mass
        if b % 2:
            nrm = rng.normal(size=3)
            nrm /= np.linalg.norm(nrm)
            a = (np.eye(3) - np.outer(nrm, nrm)) / (1.4 * mass)
        resp.append(a)
    pa = np.empty(n_contacts, dtype=np.int64)
    pb = np.empty(n_contacts, dtype=np.int64)
    for p in range(n_contacts):
        a, b = rng.choice(n_bodies, size=2, replace=False)
        pa[p] = a
        pb[p] = -1 if rng.random() < frac_fixed else b
    pn = rng.normal(size=(n_contacts, 3))
    pn /= np.linalg.norm(pn, axis=1)[:, None]
    ana = np.array([resp[pa[p]] @ pn[p] for p in range(n_contacts)])
    anb = np.array([resp[pb[p]] @ pn[p] if pb[p] >= 0 else np.zeros(3)
                    for p in range(n_contacts)])
    # W = J A J^T, J the contacts' unit forces on the bodies
    jac = np.zeros((n_contacts, 3 * n_bodies))
    for p in range(n_contacts):
        jac[p, 3 * pa[p]:3 * pa[p] + 3] = pn[p]
        if pb[p] >= 0:
            jac[p, 3 * pb[p]:3 * pb[p] + 3] = -pn[p]
    big = np.zeros((3 * n_bodies, 3 * n_bodies))
    for b in range(n_bodies):
        big[3 * b:3 * b + 3, 3 * b:3 * b + 3] = resp[b]
    w = jac @ big @ jac.T
    q = rng.normal(size=n_contacts)
    return pa, pb, ana, anb, pn, w, q


def dense_pgs(w, q, sweeps=100, rtol=1e-10):
    lam = np.zeros(len(q))
    for _ in range(sweeps):
        change = big = 0.0
        for c in range(len(q)):
            new = max(0.0, lam[c] - (q[c] + w[c] @ lam) / w[c, c])
            change = max(change, abs(new - lam[c]))
            big = max(big, new)
            lam[c] = new
        if change <= rtol * big:
            break
    return lam


@pytest.mark.parametrize("seed", range(6))
def test_the_solution_is_complementary_and_equals_gauss_seidel_on_the_matrix(seed):
    pa, pb, ana, anb, pn, w, q = problem(seed)
    m = len(q)
    rows = np.arange(m, dtype=np.int64)
    lam = np.zeros(m)
    force = np.zeros((4, 3))
    sweeps = solve_pgs(pa, pb, ana, anb, pn, np.diag(w).copy(), q, rows, m, lam, force, 1e-12)
    assert sweeps < 100  # converged
    res = w @ lam + q
    scale = np.abs(q).max()
    assert np.all(lam >= 0.0)
    assert np.all(res > -1e-8 * scale)
    assert abs(lam @ res) < 1e-8 * scale * max(lam.max(), 1e-300)
    # the same iterates as Gauss-Seidel on the stored matrix
    assert np.allclose(lam, dense_pgs(w, q, rtol=1e-12), rtol=1e-9, atol=1e-12)
    # and the net forces it leaves are those of the solution
    expect = np.zeros((4, 3))
    for p in range(m):
        expect[pa[p]] += lam[p] * pn[p]
        if pb[p] >= 0:
            expect[pb[p]] -= lam[p] * pn[p]
    used = np.unique(np.concatenate([pa, pb[pb >= 0]]))
    assert np.allclose(force[used], expect[used], rtol=0, atol=1e-12 * max(1.0, lam.max()))


def test_a_held_unknown_stays_zero_and_the_others_solve_without_it():
    pa, pb, ana, anb, pn, w, q = problem(11)
    m = len(q)
    diag = np.diag(w).copy()
    diag[2] = 0.0  # held (a pair its supports lock)
    lam = np.full(m, 0.3)  # a warm start, the held one too
    solve_pgs(pa, pb, ana, anb, pn, diag, q, np.arange(m, dtype=np.int64), m, lam,
              np.zeros((4, 3)), 1e-12)
    assert lam[2] == 0.0
    keep = [c for c in range(m) if c != 2]
    sub = dense_pgs(w[np.ix_(keep, keep)], q[keep], rtol=1e-12)
    assert np.allclose(lam[keep], sub, rtol=1e-9, atol=1e-12)

