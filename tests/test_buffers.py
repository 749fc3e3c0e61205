"""The engine's buffers hold what a scene needs, and never overflow silently.

- The contact capacity (``contacts.contact_capacity``) is a bound: dense
  shells of small spheres about a large one never exceed it.
- A grain with more contacts than the old fixed capacity (32) is counted,
  classified and stepped with all of them.
- A grain with more wake candidates than the old fixed capacity (4096) is
  shaded as it is with only its nearest upstream grains (the old engine
  took an overflow as "unshaded").
- A search that overflows anyway (grains overlapping far beyond the
  tolerance the capacity assumes) stops the run with an error naming the
  buffer and its size.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from bedsim.core.contacts import (
    GAP_TOLERANCES,
    OVERLAP_TOLERANCES,
    capacity_bound,
    contact_capacity,
    count_contacts,
)
from bedsim.core.forcing import make_forcing
from bedsim.core.records import Grains
from bedsim.core.state import LOCKED
from bedsim.driver.guards import pair_gaps
from bedsim.driver.simulation import BufferOverflow, Simulation
from bedsim.edge.case import case_from_text

from .oracles import lp_locked

OLD_MAX_CONTACTS = 32
OLD_WAKE_CANDIDATES = 4096
TOL = 1e-9


def _case(length, width, d, extra=""):
    text = f"""\
    seed: 1
    domain: {{length: {length}, width: {width}}}
    grains: {{distribution: uniform, diameter: {d}}}
    bed: {{count: 10}}
    forcing: {{kind: constant, mean: 0.5}}
    time: {{dt: 1.0e-4, duration: 0.01, output_interval: 0.01}}
    """
    return case_from_text(textwrap.dedent(text) + textwrap.dedent(extra))


def _sim(case, pos, diameter, fixed):
    n = len(diameter)
    grains = Grains(np.asarray(pos, float), np.zeros((n, 3)), np.asarray(diameter, float),
                    np.asarray(fixed, bool))
    return Simulation(case, grains, make_forcing(case), float(np.median(diameter)))


def _shell(big_r, small_r, rng, tries=20000, upper_only=False):
    """Centres of small spheres touching a sphere of radius ``big_r`` at the
    origin, none overlapping another: random sequential adsorption, then a
    greedy sweep of a fine spiral of directions to fill the gaps."""
    d = big_r + small_r
    dirs = rng.normal(size=(tries, 3))
    k = np.arange(20000) + 0.5
    phi = np.arccos(1 - 2 * k / k.size)
    spiral = np.column_stack([np.cos(np.pi * (1 + 5**0.5) * k) * np.sin(phi),
                              np.sin(np.pi * (1 + 5**0.5) * k) * np.sin(phi), np.cos(phi)])
    dirs = np.vstack([dirs / np.linalg.norm(dirs, axis=1)[:, None], spiral])
    if upper_only:
        dirs = dirs[dirs[:, 2] > 0.05]
    placed = []
    for u in dirs:
        c = d * u
        if all(np.sum((c - p) ** 2) >= (2 * small_r) ** 2 for p in placed):
            placed.append(c)
    return np.array(placed)


@pytest.mark.parametrize("ratio", [1.0, 2.0, 4.0])
def test_dense_shells_never_exceed_the_capacity_bound(ratio):
    rng = np.random.default_rng(3)
    small = 1e-3
    shell = _shell(ratio * small, small, rng, tries=3000)
    bound = capacity_bound(ratio * small, small, GAP_TOLERANCES * TOL, OVERLAP_TOLERANCES * TOL)
    assert len(shell) <= bound
    # and the bound is not absurdly loose (the caps cover at most ~91 % of
    # the sphere in a hexagonal packing; a greedy fill reaches well over half)
    assert bound < 2.2 * len(shell)
    if ratio == 1.0:
        assert bound == 14  # the kissing number is 12


def test_capacity_grows_with_the_size_ratio_and_counts_the_floor():
    r = np.array([1e-3, 1e-3])
    assert contact_capacity(np.full(100, 1e-3), TOL) == 14 + 1
    caps = [contact_capacity(np.r_[np.full(999, 1e-3), ratio * 1e-3], TOL)
            for ratio in (1.0, 2.0, 5.0, 10.0)]
    assert caps == sorted(caps) and caps[-1] > 400
    assert contact_capacity(r, TOL) == 3  # never more than every other grain and the floor


def _crowded_grain(overlap=0.0):
    """A free 12 mm grain on the floor with fixed 2 mm grains touching its
    upper part (more than the old capacity of 32); ``overlap`` pushes the
    small grains into the big one by that much [m]."""
    big_r, small_r = 6e-3, 1e-3
    shell = _shell(big_r, small_r, np.random.default_rng(7), tries=4000, upper_only=True)
    shell *= (big_r + small_r - overlap) / (big_r + small_r)
    centre = np.array([0.02, 0.02, big_r])
    pos = np.vstack([centre, centre + shell])
    diameter = np.r_[2 * big_r, np.full(len(shell), 2 * small_r)]
    fixed = np.r_[False, np.ones(len(shell), bool)]
    return pos, diameter, fixed


def test_a_grain_with_more_contacts_than_the_old_capacity_keeps_them_all():
    pos, diameter, fixed = _crowded_grain()
    n_touch = len(pos) - 1
    assert n_touch + 1 > OLD_MAX_CONTACTS
    sim = _sim(_case(0.04, 0.04, 0.002), pos, diameter, fixed)
    assert sim.contact_capacity >= n_touch + 1
    sim.classify()
    # every fixed grain and the floor carry it: the cone of its normals
    normals = [(pos[0] - p) / np.linalg.norm(pos[0] - p) for p in pos[1:]] + [np.array([0, 0, 1.0])]
    assert lp_locked(np.array(normals))
    assert sim.state[0] == LOCKED
    counts = sim.contacts_now()
    i, j, gap = pair_gaps(sim.pos, sim.radius, 0.04, 0.04)
    touching = np.bincount(np.r_[i[gap < TOL], j[gap < TOL]], minlength=len(pos))
    touching += sim.pos[:, 2] - sim.radius < TOL  # the floor
    np.testing.assert_array_equal(counts, touching)
    assert counts[0] == n_touch + 1
    sim.advance(20)
    np.testing.assert_array_equal(sim.pos[0], pos[0])


def test_a_search_that_overflows_stops_with_an_error_naming_the_buffer():
    # small grains pushed 40 % of their radius into the big one: far more
    # of them touch it than non-overlapping grains could
    pos, diameter, fixed = _crowded_grain()
    big_r, small_r = diameter[0] / 2, diameter[1] / 2
    dense = _shell(big_r, 0.45 * small_r, np.random.default_rng(2), tries=6000,
                   upper_only=True) * (big_r + small_r) / (big_r + 0.45 * small_r)
    pos = np.vstack([pos[0], pos[0] + dense])
    diameter = np.r_[diameter[0], np.full(len(dense), 2 * small_r)]
    fixed = np.r_[False, np.ones(len(dense), bool)]
    sim = _sim(_case(0.04, 0.04, 0.002), pos, diameter, fixed)
    assert len(dense) + 1 > sim.contact_capacity
    with pytest.raises(BufferOverflow, match=rf"grain 0 .*contacts .*{sim.contact_capacity} "
                                             "contacts per grain"):
        sim.classify()
    g = sim.filled_grid()
    out = np.zeros(len(diameter), dtype=np.int64)
    bad = count_contacts(sim.pos, sim.radius, len(diameter), g.head, g.nxt, g.dims, g.sizes,
                         float(sim.radius.max()), TOL, out)
    assert bad == 0  # the counting kernel reports it too


def _row_scene(length):
    """Fixed 0.5 mm grains on a cubic lattice, 4 rows across and 3 layers up,
    and a free 2 mm grain (index 0) mid-box in a hollow of the top layer,
    protruding above it: every lattice grain in its row, in all three layers,
    is a wake candidate."""
    d = 0.5e-3
    nx = int(round(length / d))
    x, y, z = np.meshgrid((np.arange(nx) + 0.5) * d, (np.arange(4) + 0.5) * d,
                          (np.arange(3) + 0.5) * d, indexing="ij")
    lattice = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    target = np.array([length / 2, 0.75e-3, 1.25e-3])
    keep = np.linalg.norm(lattice - target, axis=1) >= 1.25e-3
    lattice = lattice[keep]
    pos = np.vstack([target, lattice])
    diameter = np.r_[2e-3, np.full(len(lattice), d)]
    fixed = np.r_[False, np.ones(len(lattice), bool)]
    return pos, diameter, fixed


def _hiding_of_target(pos, diameter, fixed, length):
    case = _case(length, 2e-3, 0.0005, extra="""\
    wake: {search_d50: 4000, buried: exposed}
    """)
    sim = _sim(case, pos, diameter, fixed)
    sim.classify()
    sim.sample_hiding()
    return float(sim.hiding_ratio()[0])


def test_a_grain_with_more_wake_candidates_than_the_old_capacity_is_shaded():
    length = 0.8
    pos, diameter, fixed = _row_scene(length)
    target = pos[0]
    same_row = (np.abs(pos[1:, 1] - target[1]) < 0.25e-3) & (
        np.abs(pos[1:, 2] - target[2]) < 1.25e-3)
    assert same_row.sum() > OLD_WAKE_CANDIDATES
    full = _hiding_of_target(pos, diameter, fixed, length)
    # the same grain with only the lattice grains within 10 mm upstream of it
    # (its nearest makers; the rest are farther along the same row)
    dx = target[0] - pos[:, 0]
    near = np.r_[True, (dx[1:] > -2e-3) & (dx[1:] < 10e-3)]
    trimmed = _hiding_of_target(pos[near], diameter[near], fixed[near], length)
    assert full < 0.9  # shaded, not "unshaded"
    assert full == trimmed
