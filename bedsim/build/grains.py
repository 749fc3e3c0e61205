"""Grain-size mixtures: drawing diameters and the median sizes.

``uniform``: every grain has ``grains.diameter``.

``lognormal`` (docs/engine.md, "Decisions the paper leaves open"): ``grains.mean``
and ``grains.std`` are
the arithmetic mean ``m`` and standard deviation ``s`` of D on a *number*
basis of the parent (untruncated) lognormal, so

    sigma_ln^2 = ln(1 + s^2 / m^2),   mu_ln = ln(m) - sigma_ln^2 / 2

(the paper's 5 and 2 mm give sigma_ln = 0.385). The parent is truncated to
``[grains.min, grains.max]`` (defaults ``mean / 5`` and ``4 mean``) by
drawing its CDF uniformly between the two limits, so the truncated
distribution's mean and std differ slightly from ``m`` and ``s``.

D50 (the sieve convention) is the median by *volume*: the diameter below
which half the solid volume lies, 7.2 mm for the paper's mixture; the
median by number is 4.6 mm. Both are computed from the grains actually
drawn and stored in every output file.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr, ndtri

from bedsim.core.profile import size_by_volume


def lognormal_parameters(mean, std):
    """``(mu_ln, sigma_ln)`` of ln D for a number-basis mean and std [m]."""
    sigma2 = np.log1p((std / mean) ** 2)
    return float(np.log(mean) - sigma2 / 2.0), float(np.sqrt(sigma2))


def truncated_lognormal_cdf(d, mean, std, dmin, dmax):
    """CDF of the truncated number-basis lognormal at diameters ``d`` [m]."""
    mu, sigma = lognormal_parameters(mean, std)
    lo, hi = ndtr((np.log(dmin) - mu) / sigma), ndtr((np.log(dmax) - mu) / sigma)
    f = (ndtr((np.log(np.asarray(d, dtype=float)) - mu) / sigma) - lo) / (hi - lo)
    return np.clip(f, 0.0, 1.0)


def draw_diameters(grains, count, rng):
    """``count`` diameters [m] from the case's ``grains`` section.

    Parameters
    ----------
    grains : the validated ``grains`` section (``distribution`` and its keys).
    count : int
    rng : numpy.random.Generator

    Returns
    -------
    (count,) float64 [m]
    """
    if grains.distribution == "uniform":
        return np.full(count, float(grains.diameter))
    if grains.std == 0.0:
        return np.full(count, float(grains.mean))
    mu, sigma = lognormal_parameters(grains.mean, grains.std)
    lo = ndtr((np.log(grains.min) - mu) / sigma)
    hi = ndtr((np.log(grains.max) - mu) / sigma)
    u = lo + (hi - lo) * rng.random(count)
    d = np.exp(mu + sigma * ndtri(u))
    # ndtri(lo) can round a hair outside the truncation limits
    return np.clip(d, grains.min, grains.max)


def median_by_number(diameters):
    """Median diameter of the grains [m]."""
    return float(np.median(diameters))


def median_by_volume(diameters):
    """D50 by volume [m]: where the cumulative volume of grains sorted by size
    reaches one half, interpolated linearly between neighbouring grains."""
    return size_by_volume(diameters, 0.5)
