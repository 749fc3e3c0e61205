"""Periodic geometry and cell lists."""

from __future__ import annotations

import numpy as np
import pytest

from bedsim.core.geometry import min_image, periodic_images, wrap
from bedsim.core.neighbours import allocate, fill, gather, insert

from .oracles import min_image_vec


def test_wrap_and_min_image():
    assert wrap(0.25, 0.2) == pytest.approx(0.05)
    assert wrap(-0.05, 0.2) == pytest.approx(0.15)
    assert 0.0 <= wrap(-1e-20, 0.2) < 0.2
    assert min_image(0.19, 0.2) == pytest.approx(-0.01)
    assert min_image(-0.11, 0.2) == pytest.approx(0.09)


@pytest.mark.parametrize(
    "x, y, expected",
    [
        (0.10, 0.025, 1),  # interior
        (0.001, 0.025, 2),  # overlaps the upstream edge
        (0.199, 0.025, 2),  # the downstream edge
        (0.10, 0.049, 2),  # a side
        (0.001, 0.001, 4),  # a corner: present at all four corners
        (0.199, 0.049, 4),
    ],
)
def test_periodic_images(x, y, expected):
    imgs = periodic_images(x, y, 0.0025, 0.2, 0.05)
    assert len(imgs) == expected
    assert tuple(imgs[0]) == (x, y)
    # every image is the same point modulo the box
    np.testing.assert_allclose(np.mod(imgs[:, 0], 0.2), x, atol=1e-15)
    np.testing.assert_allclose(np.mod(imgs[:, 1], 0.05), y, atol=1e-15)


@pytest.mark.parametrize("cell", [0.004, 0.011, 0.03])
def test_gather_is_a_superset_of_the_neighbourhood(cell):
    rng = np.random.default_rng(4)
    length, width, n = 0.06, 0.04, 3000
    pos = np.c_[rng.random(n) * length, rng.random(n) * width, rng.random(n) * 0.03]
    grid = allocate(length, width, cell, 0.031, n)
    assert fill(pos, n, grid.head, grid.nxt, grid.dims, grid.sizes) == -1
    out = np.empty(n, dtype=np.int64)
    for _ in range(50):
        p = np.r_[rng.random() * length, rng.random() * width, rng.random() * 0.03]
        reach = 0.006
        m = gather(p[0], p[1], reach, p[2] - reach, p[2] + reach, grid.head, grid.nxt,
                   grid.dims, grid.sizes, out)
        found = set(out[:m].tolist())
        assert len(found) == m  # no cell visited twice
        sep = min_image_vec(pos - p, length, width)
        near = np.flatnonzero(np.linalg.norm(sep, axis=1) <= reach)
        assert set(near.tolist()) <= found
        if grid.dims[0] >= 5 and grid.dims[1] >= 5:
            assert m < n / 3  # a local search, not all grains


def test_cell_list_reports_overflow():
    pos = np.array([[0.01, 0.01, 0.005], [0.01, 0.01, 0.5]])
    grid = allocate(0.05, 0.05, 0.01, 0.02, 2)
    assert insert(0, pos, grid.head, grid.nxt, grid.dims, grid.sizes)
    assert not insert(1, pos, grid.head, grid.nxt, grid.dims, grid.sizes)
    assert fill(pos, 2, grid.head, grid.nxt, grid.dims, grid.sizes) == 1
    tiny = np.empty(0, dtype=np.int64)
    assert gather(0.01, 0.01, 0.01, 0.0, 0.01,
                  grid.head, grid.nxt, grid.dims, grid.sizes, tiny) == -1
