"""Periodic geometry of the bed: the box, wrapping and images.

The domain is periodic in x (downstream, length ``L``) and y (cross-stream,
width ``W``), with a floor at ``z = 0``. Positions are kept wrapped into
``[0, L) x [0, W)``. Two grains interact through the minimum image, which is
unique because the case loader requires ``L, W > 2 * D_max``: a centre
distance below ``D_max`` is then shorter than half the box.

A grain that overlaps an edge is present on both sides of it, and one that
overlaps a corner at all four corners: :func:`periodic_images` lists those
copies (for rendering, export and tests); kernels use :func:`min_image`.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.jit import jit
from bedsim.core.state import FLOOR


@jit
def dot3(a, b):
    """``a . b`` of two (3,) vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def min_image(d, period):
    """Minimum-image component of a separation ``d`` [m] in a period [m]."""
    return d - period * np.floor(d / period + 0.5)


@jit
def moved(pos, old, i):
    """Is grain ``i`` anywhere else than at ``old[i]`` (exact comparison:
    a grain that did not move keeps its coordinates bit for bit)?"""
    return pos[i, 0] != old[i, 0] or pos[i, 1] != old[i, 1] or pos[i, 2] != old[i, 2]


@jit
def wrap(x, period):
    """Wrap a coordinate [m] into ``[0, period)``."""
    y = x - period * np.floor(x / period)
    # floor can round x = -tiny up to exactly `period`
    if y >= period:
        y -= period
    return y


@jit
def separation(x, pos, j, length, width):
    """Minimum-image separation ``(dx, dy, dz)`` [m] from grain ``j`` (centre
    ``pos[j]``, ``pos`` (N, 3) [m]) to the point ``x`` (3,) [m]: the one
    helper every contact and gap computation uses."""
    return (min_image(x[0] - pos[j, 0], length), min_image(x[1] - pos[j, 1], width),
            x[2] - pos[j, 2])


@jit
def surface_gap(x, r, j, pos, radius, length, width):
    """Surface gap [m] between a grain of radius ``r`` at ``x`` and grain
    ``j`` (or the floor, ``j == FLOOR``), through the nearest periodic image;
    negative for an overlap."""
    if j == FLOOR:
        return x[2] - r
    dx, dy, dz = separation(x, pos, j, length, width)
    return math.sqrt(dx * dx + dy * dy + dz * dz) - (r + radius[j])


def periodic_images(x, y, radius, length, width):
    """All copies of a grain that overlap the box ``[0, L) x [0, W)``.

    Parameters
    ----------
    x, y : float
        Wrapped centre [m].
    radius : float
        [m].
    length, width : float
        Box size [m].

    Returns
    -------
    (K, 2) ndarray of image centres [m], the grain itself first; K is 1, 2
    (overlaps one edge) or 4 (overlaps a corner).
    """
    shifts_x = [0.0]
    if x - radius < 0.0:
        shifts_x.append(length)
    elif x + radius > length:
        shifts_x.append(-length)
    shifts_y = [0.0]
    if y - radius < 0.0:
        shifts_y.append(width)
    elif y + radius > width:
        shifts_y.append(-width)
    return np.array([[x + sx, y + sy] for sx in shifts_x for sy in shifts_y])
