"""bedsim.analysis.surface.topmost_grains: hand-made scenes whose topmost
grains are known by construction, across the periodic sides too, and a
random scene against a brute-force double loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedsim.analysis.surface import topmost_grains

D = 0.004        # layer grain diameter [m]
N_SIDE = 6       # layer of N_SIDE x N_SIDE touching grains
SIDE = N_SIDE * D
Z_LAYER = 0.01   # height of the layer's centres [m]


def _pocket_height(d):
    """Centre height of a grain of diameter d resting in a pocket of four
    touching layer grains (its centre D/sqrt(2) from each of theirs)."""
    return Z_LAYER + math.sqrt(((D + d) / 2) ** 2 - D * D / 2)


def layer_scene():
    """A square layer of touching grains, three small grains (0.6 D) in
    pockets, one of them on the x = 0 side; a large grain (1.6 D, its
    radius more than the D/sqrt(2) to the layer centres around it) in the
    pocket at the corner (0, 0), over four layer grains on both periodic
    sides; a grain buried under a layer grain and one under a small pocket
    grain. Returns (pos, diameter, expected mask)."""
    pos, diameter, top = [], [], []
    corner = {(0, 0), (N_SIDE - 1, 0), (0, N_SIDE - 1), (N_SIDE - 1, N_SIDE - 1)}
    for i in range(N_SIDE):
        for j in range(N_SIDE):
            pos.append(((i + 0.5) * D, (j + 0.5) * D, Z_LAYER))
            diameter.append(D)
            top.append((i, j) not in corner)   # the large grain covers the four at the corner
    for x, y in ((2 * D, 2 * D), (4 * D, 3 * D), (0.0, 3 * D)):
        pos.append((x, y, _pocket_height(0.6 * D)))
        diameter.append(0.6 * D)
        top.append(True)
    pos.append((0.0, 0.0, _pocket_height(1.6 * D)))
    diameter.append(1.6 * D)
    top.append(True)
    pos.append((3.5 * D, 3.5 * D, Z_LAYER - D))        # right under layer grain (3, 3)
    diameter.append(D)
    top.append(False)
    pos.append((2 * D, 2 * D, Z_LAYER - 0.5 * D))      # under the pocket grain at (2D, 2D)
    diameter.append(0.5 * D)
    top.append(False)
    return np.array(pos), np.array(diameter), np.array(top)


def test_layer_with_pocket_grains_and_buried_grains():
    pos, diameter, want = layer_scene()
    got = topmost_grains(pos, diameter, SIDE, SIDE)
    np.testing.assert_array_equal(got, want)
    # the large grain covers layer grains on the far side of x = 0 and of
    # y = 0 only through the periodic images
    assert want.sum() == N_SIDE * N_SIDE - 4 + 4


def test_the_mask_does_not_depend_on_where_the_box_starts():
    pos, diameter, want = layer_scene()
    for shift in ((0.3 * D, 0.7 * D), (-2.2 * D, 5.1 * D), (SIDE, -3 * SIDE)):
        moved = pos + np.array([shift[0], shift[1], 0.0])  # x, y outside [0, L) too
        np.testing.assert_array_equal(topmost_grains(moved, diameter, SIDE, SIDE), want)
    # the pocket grain on x = 0 just below it: np.mod puts it on the box's side
    on_side = np.flatnonzero((pos[:, 0] == 0.0) & (diameter < D))
    assert on_side.size == 1
    pos[on_side, 0] = -1e-20
    assert np.mod(pos[on_side, 0], SIDE) == SIDE
    np.testing.assert_array_equal(topmost_grains(pos, diameter, SIDE, SIDE), want)


def test_equal_heights_do_not_cover_and_a_higher_grain_needs_its_radius():
    # two grains at one height over each other's centre: neither is higher
    pos = np.array([[0.01, 0.01, 0.005], [0.0105, 0.01, 0.005]])
    np.testing.assert_array_equal(topmost_grains(pos, [0.004, 0.004], 0.05, 0.05), [True, True])
    # a higher grain 1.9 mm away covers with a radius of 2 mm, not of 1.8 mm
    pos = np.array([[0.01, 0.01, 0.005], [0.0119, 0.01, 0.009]])
    assert list(topmost_grains(pos, [0.004, 0.004], 0.05, 0.05)) == [False, True]
    assert list(topmost_grains(pos, [0.004, 0.0036], 0.05, 0.05)) == [True, True]


def _brute_force(pos, diameter, length, width):
    n = len(diameter)
    top = np.ones(n, dtype=bool)
    for i in range(n):
        for j in range(n):
            if j == i or not pos[j, 2] > pos[i, 2]:
                continue
            dx = (pos[j, 0] - pos[i, 0]) % length
            dy = (pos[j, 1] - pos[i, 1]) % width
            dx, dy = min(dx, length - dx), min(dy, width - dy)
            if dx * dx + dy * dy < (diameter[j] / 2) ** 2:
                top[i] = False
                break
    return top


def test_random_scene_against_a_double_loop():
    rng = np.random.default_rng(3)
    length, width, n = 0.06, 0.04, 300
    diameter = rng.uniform(0.002, 0.009, n)
    pos = np.column_stack([rng.uniform(-0.01, 0.07, n), rng.uniform(0.0, 0.04, n),
                           rng.uniform(0.0, 0.02, n)])
    want = _brute_force(pos, diameter, length, width)
    assert 0 < want.sum() < n   # both kinds occur
    np.testing.assert_array_equal(topmost_grains(pos, diameter, length, width), want)


def test_bad_input():
    with pytest.raises(ValueError):
        topmost_grains(np.zeros((3, 3)), [0.004, 0.004], 0.05, 0.05)
    with pytest.raises(ValueError):
        topmost_grains(np.zeros((2, 3)), [0.004, 0.004], 0.05, 0.0)
    assert list(topmost_grains(np.zeros((1, 3)), [0.004], 0.05, 0.05)) == [True]
