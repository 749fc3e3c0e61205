"""The scratch buffers of one grain's work (reused from grain to grain)."""

from __future__ import annotations

import numpy as np

from bedsim.core.contacts import MAX_CONTACTS
from bedsim.core.jit import jit
from bedsim.core.records import Scratch
from bedsim.core.step.momentum import N_SOURCES

CANDIDATES = 8192
"""Neighbour candidates one search can return."""

WAKE_CANDIDATES = 4096
"""Wake makers and burying grains one grain can have."""


@jit
def make_scratch(ns):
    """A :class:`bedsim.core.records.Scratch` for grains of ``ns`` slices."""
    return Scratch(np.empty(CANDIDATES, dtype=np.int64), np.empty(WAKE_CANDIDATES, dtype=np.int64),
                   np.empty(MAX_CONTACTS, dtype=np.int64), np.empty((MAX_CONTACTS, 3)),
                   np.empty(MAX_CONTACTS), np.empty(ns), np.empty(ns, dtype=np.int64),
                   np.empty(ns), np.empty((12, 3)),
                   np.zeros((2, N_SOURCES, 3)), np.zeros((N_SOURCES, 3)))
