"""Bulk measures of a bed: solid fraction in a horizontal slab.

Used by the tests, the benchmark reports and (later) analysis; works on
plain arrays so it applies equally to bed files and run frames.
"""

from __future__ import annotations

import numpy as np


def sphere_volume_between(zc, radius, z_lo, z_hi):
    """Volume [m3] of spheres (centres at heights ``zc``, radii ``radius``)
    lying between the planes ``z = z_lo`` and ``z = z_hi``, cut exactly:
    ``V = pi (r^2 u - u^3 / 3)`` between the clipped offsets ``u``."""
    zc = np.asarray(zc, dtype=float)
    radius = np.asarray(radius, dtype=float)
    a = np.clip(z_lo - zc, -radius, radius)
    b = np.clip(z_hi - zc, -radius, radius)

    def primitive(u):
        return np.pi * (radius**2 * u - u**3 / 3.0)

    return primitive(b) - primitive(a)


def slab_packing_fraction(pos, diameter, length, width, z_lo, z_hi):
    """Solid fraction of the slab ``z_lo <= z <= z_hi`` [m] of the box."""
    solid = sphere_volume_between(pos[:, 2], diameter / 2.0, z_lo, z_hi).sum()
    return float(solid / (length * width * (z_hi - z_lo)))


def bulk_slab(pos, diameter, floor_margin=3.0, surface_margin=3.0):
    """The bulk slab ``(z_lo, z_hi)`` [m]: ``floor_margin`` D50-by-number above
    the floor (the floor orders the first layers) to ``surface_margin`` below
    the highest grain top (the rough surface)."""
    d = float(np.median(diameter))
    top = float((pos[:, 2] + diameter / 2.0).max())
    return floor_margin * d, top - surface_margin * d
