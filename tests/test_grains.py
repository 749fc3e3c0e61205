"""Grain-size mixtures and the median sizes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from bedsim.build.grains import (
    draw_diameters,
    lognormal_parameters,
    median_by_number,
    median_by_volume,
    truncated_lognormal_cdf,
)


class Lognormal:
    distribution = "lognormal"

    def __init__(self, mean=0.005, std=0.002, dmin=0.001, dmax=0.02):
        self.mean, self.std, self.min, self.max = mean, std, dmin, dmax


class Uniform:
    distribution, diameter = "uniform", 0.0286


def test_paper_mixture_parameters():
    mu, sigma = lognormal_parameters(0.005, 0.002)
    assert sigma == pytest.approx(0.385, abs=5e-4)  # docs/engine.md, "Drag and wake"
    # parent lognormal: number median exp(mu), volume median exp(mu + 3 sigma^2)
    assert np.exp(mu) == pytest.approx(0.0046, abs=5e-5)
    assert np.exp(mu + 3 * sigma**2) == pytest.approx(0.0072, abs=1e-4)


@pytest.mark.parametrize("g", [Lognormal(), Lognormal(dmin=0.003, dmax=0.008),
                               Lognormal(mean=0.01, std=0.006, dmin=0.004, dmax=0.02)])
def test_truncated_lognormal_goodness_of_fit(g):
    d = draw_diameters(g, 20000, np.random.default_rng(11))
    assert d.min() >= g.min and d.max() <= g.max
    ks = stats.kstest(d, lambda x: truncated_lognormal_cdf(x, g.mean, g.std, g.min, g.max))
    assert ks.pvalue > 0.01
    # a wrong distribution (the untruncated parent, or a shifted one) is rejected
    wrong = stats.kstest(d, lambda x: truncated_lognormal_cdf(x, g.mean * 1.05, g.std,
                                                              g.min, g.max))
    assert wrong.pvalue < 1e-6


def test_uniform_and_degenerate():
    assert (draw_diameters(Uniform, 10, np.random.default_rng(0)) == 0.0286).all()
    assert (draw_diameters(Lognormal(std=0.0), 10, np.random.default_rng(0)) == 0.005).all()


def test_medians_by_volume_and_number():
    d = np.array([1.0, 2.0, 3.0])
    assert median_by_number(d) == 2.0
    # volumes 1, 8, 27 of 36: cumulative 1/36, 9/36, 1 -> half lies between 2 and 3
    assert median_by_volume(d) == pytest.approx(2.0 + (0.5 - 9 / 36) / (1 - 9 / 36))
    # one large grain holds 10/11 of the volume: the volume median lies on
    # the interpolated stretch up to it (1 + 9 * (0.5 - 1/11) / (10/11))
    assert median_by_volume(np.r_[np.full(100, 1.0), 10.0]) == pytest.approx(5.05)


def test_d50_of_a_large_sample_matches_the_truncated_distribution():
    g = Lognormal()
    d = draw_diameters(g, 200000, np.random.default_rng(2))
    mu, sigma = lognormal_parameters(g.mean, g.std)
    pdf = lambda x: stats.lognorm.pdf(x, sigma, scale=np.exp(mu))
    vol = lambda x: x**3 * pdf(x)
    total = integrate.quad(vol, g.min, g.max)[0]
    from scipy.optimize import brentq
    d50 = brentq(lambda x: integrate.quad(vol, g.min, x)[0] / total - 0.5, g.min, g.max)
    assert median_by_volume(d) == pytest.approx(d50, rel=0.01)
    assert 0.0069 < d50 < 0.0073  # the paper's mixture: about 7.2 mm (truncation trims it a little)
