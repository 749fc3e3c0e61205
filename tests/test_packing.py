"""Bulk packing fraction of deposited beds against published values."""

from __future__ import annotations

import numpy as np
import pytest

from bedsim.build.geometric import deposit_bed
from bedsim.build.grains import draw_diameters
from bedsim.build.packing import bulk_slab, slab_packing_fraction, sphere_volume_between

from .conftest import box_for
from .test_grains import Lognormal


def test_slab_volume_cuts_spheres_exactly():
    r = 1.0
    whole = 4 / 3 * np.pi
    assert sphere_volume_between(0.0, r, -5, 5) == pytest.approx(whole)
    assert sphere_volume_between(0.0, r, 0, 5) == pytest.approx(whole / 2)
    # a cap of height h = 0.5: pi h^2 (3r - h) / 3
    assert sphere_volume_between(0.0, r, 0.5, 5) == pytest.approx(np.pi * 0.25 * 2.5 / 3)
    assert sphere_volume_between(3.0, r, -1, 1) == 0.0


def test_uniform_bed_packing_matches_sequential_deposition_literature():
    """Steepest-descent sequential deposition of equal spheres packs to a bulk
    solid fraction of 0.582 (Visscher & Bolsterli 1972, Nature 239, 504;
    about 0.58 also in Jullien, Pavlovitch & Meakin 1992, J. Phys. A 25,
    4103). Six beds of 6000 grains here give 0.580-0.582; the window allows
    for the sampling scatter of one bed (about +-0.002)."""
    n, d = 6000, 0.005
    side = box_for(n, d, depth_grains=12)
    diameter = np.full(n, d)
    drops = np.random.default_rng(21).random((n, 2)) * side
    pos, status, _legs, _grid = deposit_bed(diameter, drops, side, side, 1e-9)
    assert (status == 0).all()
    z_lo, z_hi = bulk_slab(pos, diameter)
    assert z_hi - z_lo > 6 * d  # a real bulk, away from floor and surface
    phi = slab_packing_fraction(pos, diameter, side, side, z_lo, z_hi)
    assert 0.574 < phi < 0.590


def test_lognormal_bed_packing_is_reported():
    """The paper's mixture (number-basis mean 5 mm, std 2 mm, truncated to
    1-20 mm) packs denser than equal spheres: small grains fill the pockets.
    The value is printed (run pytest -s) and quoted in docs/validation.md."""
    g = Lognormal()
    rng = np.random.default_rng(8)
    diameter = draw_diameters(g, 8000, rng)
    side = 0.12
    pos, status, _legs, _grid = deposit_bed(diameter, rng.random((8000, 2)) * side,
                                            side, side, 1e-9)
    assert (status == 0).all()
    z_lo, z_hi = bulk_slab(pos, diameter)
    phi = slab_packing_fraction(pos, diameter, side, side, z_lo, z_hi)
    print(f"\nlognormal (5 mm, 2 mm) bulk packing fraction: {phi:.4f} "
          f"in a slab of {(z_hi - z_lo) / np.median(diameter):.1f} D50_number")
    assert 0.582 < phi < 0.66
