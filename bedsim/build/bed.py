"""Building a bed from a case: sizes, drops, deposition, rest states.

This is the orchestration layer of ``bedsim build-bed``: it draws from the
case's random streams, calls the compiled deposition and classification
kernels, and returns a :class:`Bed` of plain arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedsim.build.dynamic import deposit_dynamic
from bedsim.build.geometric import REST, deposit_bed
from bedsim.build.grains import draw_diameters, median_by_number, median_by_volume
from bedsim.core import rng
from bedsim.core.contacts import classify_rest, contact_capacity
from bedsim.core.neighbours import allocate, cell_size, fill


@dataclass(frozen=True)
class Bed:
    """A bed of N spheres at rest.

    Attributes
    ----------
    pos : (N, 3) float64, centres [m], x in [0, L), y in [0, W)
    diameter : (N,) float64 [m]
    state : (N,) int8, 4 (at rest, able to move) or 5 (locked)
    n_contacts : (N,) int16, touching neighbours, the floor counted as one
    fixed : (N,) int8, 1 for grains that never move
    legs : (N,) int32, fall and roll legs each drop took (diagnostic)
    length, width : float, the periodic box [m]
    d50, d50_number : float, median diameter by volume and by number [m]
    """

    pos: np.ndarray
    diameter: np.ndarray
    state: np.ndarray
    n_contacts: np.ndarray
    fixed: np.ndarray
    legs: np.ndarray
    length: float
    width: float
    d50: float
    d50_number: float

    @property
    def count(self) -> int:
        return int(self.diameter.shape[0])


class DepositionError(RuntimeError):
    """A drop that did not come to rest (an internal fault, not bad input)."""


def rest_states(pos, diameter, length, width, tol):
    """States 4/5 and contact counts of grains at rest.

    pos : (N, 3) [m]; diameter : (N,) [m]; tol : touching tolerance [m].
    Returns ``(state, n_contacts)``, (N,) int8 and int16.
    """
    n = len(diameter)
    radius = np.ascontiguousarray(diameter, dtype=np.float64) / 2.0
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    cell = cell_size(diameter)
    grid = allocate(length, width, cell, float(pos[:, 2].max()) + cell, n)
    fill(pos, n, grid.head, grid.nxt, grid.dims, grid.sizes)
    state = np.zeros(n, dtype=np.int8)
    ncontact = np.zeros(n, dtype=np.int64)
    bad = classify_rest(pos, radius, n, grid.head, grid.nxt, grid.dims, grid.sizes,
                        float(radius.max()), tol, state, ncontact)
    if bad >= 0:
        raise DepositionError(
            f"grain {bad} (D = {diameter[bad] * 1e3:.3g} mm) touches more grains than the "
            f"contact capacity of this mixture ({contact_capacity(radius, tol)}) allows: the "
            "grains overlap beyond the contact tolerance")
    return state, ncontact.astype(np.int16)


def build_bed(case, progress=None) -> Bed:
    """Build the bed a case describes (``bed.method``: geometric or dynamic).

    Sizes come from the ``sizes`` stream, drop positions from the ``drops``
    stream of ``case.seed``; grains are dropped in the order drawn.
    ``progress(done, total)`` is called now and then if given.
    """
    count = case.bed.count
    length, width = case.domain.length, case.domain.width
    diameter = draw_diameters(case.grains, count, rng.stream(case.seed, "sizes"))
    drops = rng.stream(case.seed, "drops").random((count, 2)) * (length, width)
    tol = case.collisions.tolerance
    if case.bed.method == "dynamic":
        pos, status, legs = deposit_dynamic(case, diameter, drops, progress)
    else:
        pos, status, legs, _grid = deposit_bed(diameter, drops, length, width, tol, progress)
    failed = np.flatnonzero(status != REST)
    if failed.size:
        raise DepositionError(
            f"{failed.size} of {count} drops did not come to rest "
            f"(first: grain {failed[0]}, status {status[failed[0]]})")
    state, ncontact = rest_states(pos, diameter, length, width, tol)
    return Bed(pos=pos, diameter=diameter, state=state, n_contacts=ncontact,
               fixed=np.zeros(count, dtype=np.int8), legs=legs, length=length,
               width=width, d50=median_by_volume(diameter),
               d50_number=median_by_number(diameter))
