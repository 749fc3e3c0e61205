"""Cone tests on contact normals: NNLS kernel, stability, the locked state."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls as scipy_nnls

from bedsim.build.bed import rest_states
from bedsim.core.contacts import descent_direction, is_locked, is_stable, nnls

from .oracles import contact_normals, lp_in_cone, lp_locked, paper_triplet_locked


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def random_normals(rng, k):
    return np.array([unit(v) for v in rng.normal(size=(k, 3))])


@pytest.mark.parametrize("k", [1, 2, 3, 4, 6, 9])
def test_nnls_matches_scipy(k):
    rng = np.random.default_rng(k)
    for _ in range(200):
        normals = random_normals(rng, k)
        b = unit(rng.normal(size=3))
        lam = np.empty(k)
        res = nnls(normals, k, b, lam)
        ref_lam, ref_res = scipy_nnls(normals.T, b)
        assert res == pytest.approx(ref_res, abs=1e-10)
        assert (lam >= 0).all()
        # the optimum is unique in residual, not always in lam: compare the fit
        np.testing.assert_allclose(normals.T @ lam, normals.T @ ref_lam, atol=1e-9)


def test_locked_agrees_with_lp_on_random_sets():
    rng = np.random.default_rng(3)
    seen = {True: 0, False: 0}
    for _ in range(600):
        k = int(rng.integers(1, 9))
        normals = random_normals(rng, k)
        expected = lp_locked(normals)
        assert is_locked(normals, k) == expected
        seen[expected] += 1
    # both outcomes were exercised
    assert seen[True] > 30 and seen[False] > 30


def tetrahedral_pocket(side_height=None):
    """Normals of a grain on three touching equal spheres (the pocket of a
    triangle), optionally with a fourth equal neighbour beside it whose
    centre is ``side_height`` diameters above the grain's centre."""
    d = 1.0
    below = []
    for ang in (0.0, 2 * np.pi / 3, 4 * np.pi / 3):
        # support centres at horizontal distance d / sqrt(3), depth sqrt(2/3) d
        below.append(np.array([np.cos(ang) / np.sqrt(3), np.sin(ang) / np.sqrt(3),
                               -np.sqrt(2 / 3)]) * d)
    supports = list(below)
    if side_height is not None:
        h = side_height * d
        supports.append(np.array([-np.sqrt(d * d - h * h), 0.0, h]))
    centre = np.zeros(3)
    normals = np.array([unit(centre - s) for s in supports])
    points = np.array([s / 2 for s in supports])  # contact points of equal spheres
    return normals, points, centre


def test_pocket_where_the_triplet_test_errs():
    # a side neighbour touching above the equator: the paper calls it locked,
    # yet the grain can move up and away from that neighbour
    normals, points, centre = tetrahedral_pocket(side_height=0.2)
    assert paper_triplet_locked(points, centre)
    assert not lp_locked(normals)
    assert not is_locked(normals, len(normals))
    free = np.array([0.5, 0.0, 1.0])  # away from the side neighbour, upward
    assert (normals @ free >= 0).all()


def test_closed_cage_is_locked():
    # the pocket plus a neighbour straight above: every direction is blocked
    normals, _points, _centre = tetrahedral_pocket()
    normals = np.vstack([normals, [0.0, 0.0, -1.0]])
    assert lp_locked(normals)
    assert is_locked(normals, len(normals))


def test_stability_is_the_upward_vertical_in_the_cone():
    normals, _p, _c = tetrahedral_pocket()
    assert is_stable(normals, 3) and lp_in_cone(normals, np.array([0, 0, 1.0]))
    # two supports only: the vertical is not in their cone
    assert not is_stable(normals[:2], 2)
    floor = np.array([[0.0, 0.0, 1.0]])
    assert is_stable(floor, 1)
    # a single support off the apex
    assert not is_stable(np.array([unit([0.3, 0.0, 1.0])]), 1)


def test_descent_is_zero_at_rest_and_tangent_on_one_support():
    normals, _p, _c = tetrahedral_pocket()
    lam, d = np.empty(3), np.empty(3)
    g = np.array([0.0, 0.0, -1.0])
    assert descent_direction(normals, 3, g, lam, d) < 1e-12
    assert (lam > 0).all()
    # on one support the descent is gravity's tangential part, and the
    # normal force is its normal part (the "tempting" formula holds for one)
    n = unit([0.4, 0.1, 1.0])
    lam1 = np.empty(1)
    descent_direction(n[None, :], 1, g, lam1, d)
    np.testing.assert_allclose(d, g - np.dot(g, n) * n, atol=1e-14)
    assert lam1[0] == pytest.approx(-np.dot(g, n))


def test_groove_normal_forces_do_not_lift_the_grain():
    # docs/engine.md, "Constrained motion": with non-orthogonal normals, sum_j (F.n_j) n_j is
    # wrong; the NNLS forces balance gravity's normal part exactly
    n1, n2 = unit([1.0, 0.0, 1.0]), unit([-1.0, 0.0, 1.5])
    normals = np.array([n1, n2])
    lam, d = np.empty(2), np.empty(2 + 1)
    g = np.array([0.0, 0.3, -1.0])
    descent_direction(normals, 2, g, lam, d)
    np.testing.assert_allclose(normals @ d, 0.0, atol=1e-12)  # no motion off the supports
    assert (lam > 0).all()


@pytest.mark.slow
def test_bed_states_agree_with_lp_oracle(mixed_bed):
    pos, diameter, length, width = mixed_bed
    state, ncontact = rest_states(pos, diameter, length, width, 1e-9)
    assert set(np.unique(state)) <= {4, 5}
    normals = contact_normals(pos, diameter, length, width, 1e-9)
    expected = np.array([5 if lp_locked(n) else 4 for n in normals])
    np.testing.assert_array_equal(state, expected)
    np.testing.assert_array_equal(ncontact, [len(n) for n in normals])
    assert (state == 4).sum() > 50 and (state == 5).sum() > 50


@pytest.mark.slow
def test_contact_counts_recounted_around_moved_grains_equal_a_full_count():
    # Output frames recount contacts only around the grains that moved since
    # the last frame; under a flow that moves grains, every frame must equal
    # a count of every grain afresh.
    import numpy as np

    from bedsim.core.contacts import count_contacts

    from .enginekit import MIXED_BED, sim_from_case_text

    sim = sim_from_case_text(MIXED_BED, sets=["forcing.mean=0.9"])
    changed = 0
    before = sim.contacts_now()
    for _ in range(6):
        sim.advance(100)
        got = sim.contacts_now()
        g = sim.filled_grid()
        full = np.zeros(len(sim.radius), dtype=np.int64)
        count_contacts(sim.pos, sim.radius, len(sim.radius), g.head, g.nxt, g.dims, g.sizes,
                       float(sim.radius.max()), sim.case.collisions.tolerance, full)
        np.testing.assert_array_equal(got, full)
        changed += int((got != before).sum())
        before = got
    assert changed > 20  # the flow did change contacts
