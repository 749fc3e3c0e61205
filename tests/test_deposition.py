"""Geometric sequential deposition: hand-built pockets and whole beds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedsim.build.geometric import REST, deposit_bed, first_crossing

from .oracles import contact_normals, lp_in_cone, min_image_vec, touching_pairs

D = 0.005


def test_first_crossing_finds_the_downward_root():
    # f = cos(th) - 0.5 crosses zero downward at pi/3
    assert first_crossing(1.0, 0.0, 0.5, math.pi) == pytest.approx(math.pi / 3)
    # f = -cos(th) + 0.5 goes up through zero at pi/3: first downward root is 5 pi / 3
    assert first_crossing(-1.0, 0.0, -0.5, 2 * math.pi) == pytest.approx(5 * math.pi / 3)
    assert first_crossing(-1.0, 0.0, -0.5, math.pi) == math.inf
    assert first_crossing(1.0, 0.0, 2.0, math.pi) == math.inf  # never reached
    # a start exactly on the root while leaving does not count as an event
    assert first_crossing(0.0, 1.0, 0.0, math.pi) == pytest.approx(math.pi)


def drop(fixed_pos, fixed_d, x, y, d=D, length=0.05, width=0.05):
    """Deposit the given grains in order, then one more at (x, y)."""
    pos = np.vstack([fixed_pos, [[x, y, 0.0]]])
    diam = np.r_[fixed_d, d]
    # the first grains are placed where given by dropping them straight down
    out, status, legs, _ = deposit_bed(diam, pos[:, :2], length, width, 1e-9)
    assert (status == REST).all()
    return out, legs


def test_first_grain_rests_on_the_floor():
    out, legs = drop(np.empty((0, 3)), np.empty(0), 0.02, 0.03)
    np.testing.assert_allclose(out[0], [0.02, 0.03, D / 2], atol=1e-15)
    assert legs[0] == 0


def triangle(cx, cy):
    """Three touching grains on the floor around (cx, cy)."""
    s = D / math.sqrt(3)
    return np.array([[cx + s * math.cos(a), cy + s * math.sin(a), D / 2]
                     for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)])


@pytest.mark.parametrize("dx, dy", [(0.0, 0.0), (0.0007, 0.0003), (-0.0011, 0.0004)])
def test_drop_into_a_tetrahedral_pocket(dx, dy):
    base = triangle(0.025, 0.025)
    out, legs = drop(base, np.full(3, D), 0.025 + dx, 0.025 + dy)
    # lands on one, rolls into the groove, then into the pocket
    np.testing.assert_allclose(out[3], [0.025, 0.025, D / 2 + D * math.sqrt(2 / 3)], atol=1e-12)
    assert legs[3] <= 3


def test_groove_on_the_floor_rolls_down_to_the_floor():
    # two touching grains along y; a grain dropped on the saddle slightly
    # downstream rolls off the saddle in +x and comes to rest on the floor
    base = np.array([[0.025, 0.025 - D / 2, D / 2], [0.025, 0.025 + D / 2, D / 2]])
    out, _legs = drop(base, np.full(2, D), 0.0251, 0.025)
    # The base's second grain lands on the first's flank (their centres are
    # D apart only to round-off) and rests there 1.6e-10 m above the floor:
    # within collisions.tolerance that is touching the floor. Hence 1e-9 m.
    assert out[2, 2] == pytest.approx(D / 2, abs=1e-9)
    assert out[2, 0] == pytest.approx(0.025 + D * math.sqrt(3) / 2, abs=1e-9)
    assert out[2, 1] == pytest.approx(0.025, abs=1e-9)


def test_pocket_across_a_periodic_corner():
    # the same triangle, centred on the corner of the box: every support is
    # reached through a periodic image
    length = width = 0.05
    base = triangle(0.0, 0.0)
    base[:, 0] %= length
    base[:, 1] %= width
    out, _legs = drop(base, np.full(3, D), 0.0002 % length, (-0.0001) % width)
    assert out[3, 2] == pytest.approx(D / 2 + D * math.sqrt(2 / 3), abs=1e-12)
    assert min(out[3, 0], length - out[3, 0]) < 1e-12
    assert min(out[3, 1], width - out[3, 1]) < 1e-12


def test_no_overlaps_in_built_beds(uniform_bed, mixed_bed):
    for pos, diameter, length, width in (uniform_bed, mixed_bed):
        pairs, gap, _sep = touching_pairs(pos, diameter, length, width, tol=1e-6)
        assert gap.min() > -1e-9
        # the periodic edges and corners were exercised
        raw = pos[pairs[:, 0]] - pos[pairs[:, 1]]
        across_x = np.abs(raw[:, 0]) > length / 2
        across_y = np.abs(raw[:, 1]) > width / 2
        assert across_x.sum() > 5 and across_y.sum() > 5
        assert (across_x & across_y).sum() >= 1 or len(pos) < 2000
        assert (pos[:, 0] >= 0).all() and (pos[:, 0] < length).all()
        assert (pos[:, 1] >= 0).all() and (pos[:, 1] < width).all()
        assert (pos[:, 2] >= diameter / 2 - 1e-12).all()


@pytest.mark.slow
def test_every_grain_rests_stably(uniform_bed, mixed_bed):
    for pos, diameter, length, width in (uniform_bed, mixed_bed):
        normals = contact_normals(pos, diameter, length, width, tol=1e-9)
        up = np.array([0.0, 0.0, 1.0])
        on_floor = pos[:, 2] - diameter / 2 < 1e-9
        for i, n in enumerate(normals):
            # docs/engine.md, "States": the upward vertical in the cone of the normals
            assert lp_in_cone(n, up), f"grain {i} is not stable"
            assert on_floor[i] or len(n) >= 3, f"grain {i} rests on {len(n)} grains off the floor"


def test_corner_contacts_in_a_small_box():
    # a box only 2.2 grains wide: most contacts cross an edge, many a corner
    n = 60
    rng = np.random.default_rng(5)
    side = 2.2 * D
    diameter = np.full(n, D)
    pos, status, _legs, _grid = deposit_bed(diameter, rng.random((n, 2)) * side, side, side, 1e-9)
    assert (status == REST).all()
    pairs, gap, _sep = touching_pairs(pos, diameter, side, side, tol=1e-6)
    assert gap.min() > -1e-9
    raw = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    assert ((np.abs(raw[:, 0]) > side / 2) & (np.abs(raw[:, 1]) > side / 2)).sum() >= 1
    sep = min_image_vec(raw, side, side)
    assert (np.linalg.norm(sep, axis=1) < 2 * D).all()


@pytest.mark.slow
def test_dynamic_builder_gives_a_valid_resting_bed():
    """The paper's procedure (bed.method: dynamic): every drop integrated by
    the engine until it rests; the bed is overlap-free and every grain rests
    stably (floor, or the upward vertical in the cone of its contacts)."""
    from bedsim.build.bed import build_bed
    from bedsim.edge.case import case_from_text

    case = case_from_text("seed: 2\ndomain: {length: 0.03, width: 0.03}\n"
                          "grains: {distribution: uniform, diameter: 0.005}\n"
                          "bed: {count: 60, method: dynamic}\n")
    bed = build_bed(case)
    pairs, gap, _sep = touching_pairs(bed.pos, bed.diameter, bed.length, bed.width, tol=1e-6)
    assert gap.min() > -2e-9
    normals = contact_normals(bed.pos, bed.diameter, bed.length, bed.width, tol=1e-9)
    up = np.array([0.0, 0.0, 1.0])
    for i, n in enumerate(normals):
        assert lp_in_cone(n, up, tol=1e-6), f"grain {i} is not stable"
    assert set(np.unique(bed.state)) <= {4, 5}
    assert (bed.pos[:, 2] > D).sum() > 10  # a bed, not one layer
