"""A software renderer of spheres for run frames: orthographic views, a
depth buffer and Lambert shading, in numpy (the fallback of ``bedsim
render`` when OVITO is not installed; docs/render.md).

A view maps a world point ``p`` [m] to screen coordinates ``(u, v)`` [m] and a
depth ``w`` [m] (larger is nearer the viewer) by a rotation ``R`` (3, 3):
``(u, v, w) = R p``. Spheres stay circles of their own radius under it. A
pixel of a sphere of screen centre ``(u_c, v_c)``, radius ``r`` and depth
``w_c`` at offset ``(du, dv)`` sees the surface at depth
``w_c + sqrt(r^2 - du^2 - dv^2)`` with unit normal ``(du, dv, sqrt(...)) / r``
in view coordinates, and the nearest surface wins. Shading is
``ambient + (1 - ambient) max(0, n . l)`` times the grain's colour, with the
light ``l`` from the viewer's upper left.
"""

from __future__ import annotations

import math

import numpy as np

AMBIENT = 0.35
"""Share of a grain's colour seen where the light does not reach."""

LIGHT = np.array([-0.35, 0.45, 0.82]) / np.linalg.norm([-0.35, 0.45, 0.82])
"""Direction toward the light in view coordinates (u right, v up, w toward
the viewer)."""


def view_rotation(view: str) -> np.ndarray:
    """Rows: the screen's u (right) and v (up) axes and the direction w
    toward the viewer, in world coordinates (x downstream, y across, z up).

    - ``plan``: looking down, x to the right, y up the screen;
    - ``side``: looking across the flow in +y, x to the right, z up;
    - ``oblique``: from upstream-left and above (azimuth 30 deg from -y toward
      -x, elevation 35 deg), x to the right and z up as far as they can be.
    """
    if view == "plan":
        return np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    if view == "side":
        return np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    if view == "oblique":
        az, el = math.radians(30.0), math.radians(35.0)
        w = np.array([-math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])
        u = np.cross([0.0, 0.0, 1.0], w)
        u /= np.linalg.norm(u)
        v = np.cross(w, u)
        return np.array([u, v, w])
    raise ValueError(f"unknown view {view!r}")


def periodic_images(pos, radius, length, width):
    """Centres (M, 3) and source indices (M,) of the grains and of their
    periodic images in x and y that reach into the box ``[0, L) x [0, W)``."""
    centres = [pos]
    which = [np.arange(len(pos))]
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            if sx == 0 and sy == 0:
                continue
            shifted = pos + np.array([sx * length, sy * width, 0.0])
            keep = ((shifted[:, 0] + radius > 0) & (shifted[:, 0] - radius < length)
                    & (shifted[:, 1] + radius > 0) & (shifted[:, 1] - radius < width))
            centres.append(shifted[keep])
            which.append(np.nonzero(keep)[0])
    return np.vstack(centres), np.concatenate(which)


class Canvas:
    """Pixels of a screen rectangle ``[u0, u1] x [v0, v1]`` [m], ``nu x nv``
    pixels (square), with a colour image and a depth buffer."""

    def __init__(self, u0, u1, v0, v1, nu, nv, background=(1.0, 1.0, 1.0)):
        self.u0, self.v1 = u0, v1
        self.scale = min(nu / (u1 - u0), nv / (v1 - v0))  # pixels per metre
        self.nu, self.nv = nu, nv
        self.rgb = np.empty((nv, nu, 3))
        self.rgb[:] = background
        self.depth = np.full((nv, nu), -np.inf)

    def pixel(self, u, v):
        """Column and row (floats; pixel centres at integers) of a screen point."""
        return (u - self.u0) * self.scale - 0.5, (self.v1 - v) * self.scale - 0.5

    def sphere(self, u, v, w, r, colour, keep=None):
        """Draw a sphere of screen centre ``(u, v)``, depth ``w`` and radius
        ``r`` [m]; ``keep(u, v, w)`` (boolean, of the screen coordinates and
        depth [m] of the surface each pixel sees) limits the pixels drawn."""
        cu, cv = self.pixel(u, v)
        rp = r * self.scale
        c0, c1 = max(0, int(math.floor(cu - rp))), min(self.nu - 1, int(math.ceil(cu + rp)))
        r0, r1 = max(0, int(math.floor(cv - rp))), min(self.nv - 1, int(math.ceil(cv + rp)))
        if c0 > c1 or r0 > r1:
            return
        cols = np.arange(c0, c1 + 1)[None, :]
        rows = np.arange(r0, r1 + 1)[:, None]
        du = (cols - cu) / rp
        dv = -(rows - cv) / rp
        d2 = du * du + dv * dv
        inside = d2 < 1.0
        if not inside.any():
            return
        dw = np.sqrt(np.maximum(0.0, 1.0 - d2))
        depth = w + r * dw
        if keep is not None:
            inside &= keep(u + r * du, v + r * dv, depth)
        window = self.depth[r0:r1 + 1, c0:c1 + 1]
        near = inside & (depth > window)
        if not near.any():
            return
        shade = AMBIENT + (1.0 - AMBIENT) * np.maximum(
            0.0, du * LIGHT[0] + dv * LIGHT[1] + dw * LIGHT[2])
        window[near] = depth[near]
        self.rgb[r0:r1 + 1, c0:c1 + 1][near] = shade[near][:, None] * np.asarray(colour)[None, :3]
