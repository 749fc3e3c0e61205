"""Empirical transport laws and the shipped Meyer-Peter & Mueller data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedsim.analysis import transport_laws as laws


def test_laws_at_hand_computed_points():
    # 0.04^1.5 = 0.008, 0.09^1.5 = 0.027, 0.01^1.5 = 0.001
    assert laws.fernandez_luque_van_beek(0.10) == pytest.approx(5.7 * 0.008, rel=1e-12)
    assert laws.fernandez_luque_van_beek(0.06, tau_c=0.05) == pytest.approx(5.7 * 0.001, rel=1e-9)
    assert laws.meyer_peter_mueller(0.087) == pytest.approx(8 * 0.008, rel=1e-9)
    assert laws.wong_parker(0.1395) == pytest.approx(3.97 * 0.027, rel=1e-9)


def test_laws_are_zero_at_and_below_threshold_and_vectorised():
    tau = np.array([0.0, 0.03, 0.047, 0.0495, 0.06, 0.2, np.nan])
    mpm = laws.meyer_peter_mueller(tau)
    wp = laws.wong_parker(tau)
    fl = laws.fernandez_luque_van_beek(tau)
    assert mpm.shape == wp.shape == fl.shape == tau.shape
    assert list(mpm[:3]) == [0.0, 0.0, 0.0] and mpm[4] > 0
    assert list(wp[:4]) == [0.0, 0.0, 0.0, 0.0] and wp[4] > 0
    assert list(fl[:5]) == [0.0] * 5 and fl[5] == pytest.approx(5.7 * 0.14**1.5)
    assert np.isnan(mpm[-1]) and np.isnan(wp[-1]) and np.isnan(fl[-1])
    assert isinstance(laws.wong_parker(0.01), float)


def test_mpm_1948_data_ships_with_the_package():
    tau, phi = laws.load_mpm_1948()
    assert tau.shape == phi.shape == (105,)
    # first and last rows of the file
    assert (tau[0], phi[0]) == (0.081, 0.0172)
    assert (tau[-1], phi[-1]) == (0.07, 0.0174)
    assert tau.min() == 0.047 and tau.max() == 0.252
    assert np.all(phi > 0) and not math.isnan(phi.sum())
