"""Cell lists: O(N) neighbour search in the periodic box.

Space is cut into ``nx * ny * nz`` cells of size ``hx * hy * hz`` (x and y
periodic, z from the floor up). Each cell holds a linked list of grains
(``head[cell]``, ``nxt[grain]``), so grains can be inserted one at a time
while a bed is built. Following JAX-MD, allocation is Python's and may grow
buffers (:func:`allocate`); the compiled ``insert``/``gather`` never grow
anything and report overflow instead (a grain above the top layer of cells,
a candidate buffer too small), so Python regrows and retries.

Grid layout (all arrays caller-owned):

- ``dims``  int64 (3,): ``nx, ny, nz``
- ``sizes`` float64 (5,): ``hx, hy, hz, L, W`` [m]
- ``head``  int64 (nx*ny*nz,): first grain in each cell, -1 if empty
- ``nxt``   int64 (N,): next grain in the same cell, -1 at the end
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedsim.core.jit import jit


@dataclass
class CellGrid:
    """Arrays of a cell list; see the module docstring for shapes and units."""

    dims: np.ndarray
    sizes: np.ndarray
    head: np.ndarray
    nxt: np.ndarray

    @property
    def height(self) -> float:
        """Top of the highest layer of cells [m]."""
        return float(self.dims[2] * self.sizes[2])


def allocate(length, width, cell, height, capacity):
    """A cell list for a box ``length x width`` [m] up to ``height`` [m].

    ``cell`` [m] is the smallest allowed cell edge; cells are stretched so an
    integer number fits the periodic box exactly. ``capacity`` is the number
    of grains the ``nxt`` array can hold.
    """
    nx = max(1, int(length // cell))
    ny = max(1, int(width // cell))
    hz = cell
    nz = max(1, int(np.ceil(height / hz)))
    dims = np.array([nx, ny, nz], dtype=np.int64)
    sizes = np.array([length / nx, width / ny, hz, length, width])
    head = np.full(nx * ny * nz, -1, dtype=np.int64)
    nxt = np.full(capacity, -1, dtype=np.int64)
    return CellGrid(dims, sizes, head, nxt)


@jit
def cell_coords(x, y, z, dims, sizes):
    """Integer cell coordinates ``(ix, iy, iz)`` of a wrapped point [m]."""
    ix = int(x / sizes[0])
    iy = int(y / sizes[1])
    iz = int(z / sizes[2])
    # a wrapped x can equal L - tiny, which rounds into cell nx
    if ix >= dims[0]:
        ix = dims[0] - 1
    if iy >= dims[1]:
        iy = dims[1] - 1
    if iz < 0:
        iz = 0
    return ix, iy, iz


@jit
def insert(i, pos, head, nxt, dims, sizes):
    """Put grain ``i`` into its cell. Returns False (and inserts nothing) when
    the grain lies above the top layer of cells: the caller must regrow."""
    ix, iy, iz = cell_coords(pos[i, 0], pos[i, 1], pos[i, 2], dims, sizes)
    if iz >= dims[2]:
        return False
    c = (iz * dims[1] + iy) * dims[0] + ix
    nxt[i] = head[c]
    head[c] = i
    return True


@jit
def fill(pos, count, head, nxt, dims, sizes):
    """Insert grains ``0 .. count-1``. Returns -1, or the first grain that
    did not fit (overflow)."""
    for c in range(head.shape[0]):
        head[c] = -1
    for i in range(count):
        if not insert(i, pos, head, nxt, dims, sizes):
            return i
    return -1


@jit
def axis_range(lo, hi, h, n):
    """First cell and number of cells covering ``[lo, hi]`` on a periodic
    axis of ``n`` cells of size ``h``; never visits a cell twice."""
    i0 = int(np.floor(lo / h))
    i1 = int(np.floor(hi / h))
    cnt = i1 - i0 + 1
    if cnt >= n:
        return 0, n
    return i0, cnt


@jit
def gather(px, py, reach, z_lo, z_hi, head, nxt, dims, sizes, out):
    """Grains in the cells that cover the column ``|x - px|, |y - py| <= reach``
    between heights ``z_lo`` and ``z_hi`` [m] (a superset of the grains whose
    centres lie there). See :func:`gather_box` for the arguments."""
    return gather_box(px - reach, px + reach, py - reach, py + reach, z_lo, z_hi,
                      head, nxt, dims, sizes, out)


@jit
def gather_box(x_lo, x_hi, y_lo, y_hi, z_lo, z_hi, head, nxt, dims, sizes, out):
    """Grains in the cells that cover the box ``[x_lo, x_hi] x [y_lo, y_hi] x
    [z_lo, z_hi]`` [m] (x and y periodic, so the limits may leave the box).

    Writes their indices to ``out`` (int64, caller-owned) and returns their
    number, or -1 if ``out`` is too small.
    """
    nx, ny, nz = dims[0], dims[1], dims[2]
    x0, cx = axis_range(x_lo, x_hi, sizes[0], nx)
    y0, cy = axis_range(y_lo, y_hi, sizes[1], ny)
    z0 = max(0, int(np.floor(z_lo / sizes[2])))
    z1 = min(nz - 1, int(np.floor(z_hi / sizes[2])))
    count = 0
    for iz in range(z0, z1 + 1):
        for jy in range(cy):
            iy = (y0 + jy) % ny
            for jx in range(cx):
                ix = (x0 + jx) % nx
                k = head[(iz * ny + iy) * nx + ix]
                while k >= 0:
                    if count >= out.shape[0]:
                        return -1
                    out[count] = k
                    count += 1
                    k = nxt[k]
    return count


def cell_size(diameters):
    """Cell edge [m] for a bed of these diameters: at least the largest
    diameter would make a mixed bed's cells crowded, so the searches reach
    over several cells instead (cost stays O(N) either way)."""
    return float(max(np.percentile(diameters, 90), diameters.max() / 3.0))
