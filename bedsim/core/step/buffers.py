"""The scratch buffers of one grain's work (reused from grain to grain)."""

from __future__ import annotations

import numpy as np

from bedsim.core.jit import jit
from bedsim.core.records import Scratch

CANDIDATES = 8192
"""Neighbour candidates one search can return."""

WAKE_CANDIDATES = 4096
"""Wake makers and burying grains one grain can have."""

STEP_CONTACTS = 24
"""Contacts a grain can hold in the step's buffers."""


@jit
def make_scratch(ns):
    """A :class:`bedsim.core.records.Scratch` for grains of ``ns`` slices."""
    return Scratch(np.empty(CANDIDATES, dtype=np.int64), np.empty(WAKE_CANDIDATES, dtype=np.int64),
                   np.empty(STEP_CONTACTS, dtype=np.int64), np.empty((STEP_CONTACTS, 3)),
                   np.empty(STEP_CONTACTS), np.empty(ns), np.empty(ns, dtype=np.int64),
                   np.empty(ns), np.empty((11, 3)))
