"""Shared fixtures: small beds built once per test session."""

from __future__ import annotations

import os

# Reading a run file while `bedsim run` writes it (docs/output.md)
# needs HDF5's file locking off, and HDF5 reads this once, when it starts.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from bedsim.build.geometric import deposit_bed  # noqa: E402


def box_for(n, diameter, depth_grains=5.0, phi=0.58):
    """Side [m] of a square box holding ``n`` grains about ``depth_grains`` deep."""
    return float(np.sqrt(n * np.pi / 6 * diameter**3 / (phi * depth_grains * diameter)))


@pytest.fixture(scope="session")
def uniform_bed():
    """3000 uniform 5 mm grains, about five deep: (pos, diameter, L, W)."""
    n, d = 3000, 0.005
    side = box_for(n, d)
    rng = np.random.default_rng(12345)
    diameter = np.full(n, d)
    pos, status, _legs, _grid = deposit_bed(diameter, rng.random((n, 2)) * side, side, side, 1e-9)
    assert (status == 0).all()
    return pos, diameter, side, side


@pytest.fixture(scope="session")
def mixed_bed():
    """1500 grains of the paper's lognormal mixture: (pos, diameter, L, W)."""
    from bedsim.build.grains import draw_diameters

    class G:
        distribution, mean, std, min, max = "lognormal", 0.005, 0.002, 0.001, 0.02

    rng = np.random.default_rng(777)
    diameter = draw_diameters(G, 1500, rng)
    length, width = 0.12, 0.06
    pos, status, _legs, _grid = deposit_bed(diameter, rng.random((1500, 2)) * (length, width),
                                            length, width, 1e-9)
    assert (status == 0).all()
    return pos, diameter, length, width
