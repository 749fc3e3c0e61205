"""The scratch buffers of one grain's work (reused from grain to grain), and
the report of one that overflowed.

Every buffer is sized so that it cannot overflow: a search gathers each grain
at most once (``N``), a grain's wake list holds at most its makers and its
burying grains (``2N + 2``), and its contacts at most
:func:`bedsim.core.contacts.contact_capacity`. A search that would overflow
anyway (grains overlapping far beyond the tolerance the capacity assumes) is
not passed over: it is recorded in ``scr.fault`` and the step loop stops
with ``BUFFER_OVERFLOW``.
"""

from __future__ import annotations

import numpy as np

from bedsim.core.contacts import contact_capacity
from bedsim.core.jit import jit
from bedsim.core.records import Scratch
from bedsim.core.step.momentum import N_SOURCES

OK, GRID_OVERFLOW, BUFFER_OVERFLOW = 0, 1, 2
"""Return codes of the step loop and the hiding sample: done; a grain rose
above the cell grid (the driver regrows it and goes on); a search overflowed
its buffer, which ``scr.fault`` names (the driver stops the run with an
error, never a silent fallback)."""

OVERFLOW_CANDIDATES, OVERFLOW_WAKE, OVERFLOW_CONTACTS = 1, 2, 3
"""Which buffer overflowed (``scr.fault[0]``): neighbour candidates, wake
candidates, contacts."""

OVERFLOW_NAMES = ("", "neighbour candidates", "wake candidates", "contacts")


@jit
def make_scratch(ns, n, cap):
    """A :class:`bedsim.core.records.Scratch` for a bed of ``n`` grains of
    ``ns`` slices with contact capacity ``cap``."""
    return Scratch(np.empty(max(n, 1), dtype=np.int64), np.empty(2 * n + 2, dtype=np.int64),
                   np.empty(cap, dtype=np.int64), np.empty((cap, 3)),
                   np.empty(cap), np.empty(ns), np.empty(ns, dtype=np.int64),
                   np.empty(ns), np.empty((12, 3)),
                   np.zeros((2, N_SOURCES, 3)), np.zeros((N_SOURCES, 3)),
                   np.zeros(2, dtype=np.int64), np.empty((3, 3)), np.empty(cap))


@jit
def report_overflow(scr, which, i):
    """Record that grain ``i``'s search overflowed buffer ``which`` (the
    first such report stands)."""
    if scr.fault[0] == 0:
        scr.fault[0] = which
        scr.fault[1] = i


@jit
def scratch_for(g, ns, tol):
    """:func:`make_scratch` for the grains ``g`` (GrainArrays) with contact
    tolerance ``tol`` [m]."""
    return make_scratch(ns, g.pos.shape[0], contact_capacity(g.radius, tol))
