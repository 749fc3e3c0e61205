"""Random streams: every random choice derives from the case's ``seed``.

Each purpose gets its own independent stream (numpy ``SeedSequence`` with a
fixed spawn key), so adding draws for one purpose never changes another:
the grain sizes of a bed do not change when the drop positions do.
"""

from __future__ import annotations

import numpy as np

_STREAMS = {"sizes": 0, "drops": 1, "forcing": 2, "engine": 3}


def stream(seed: int, purpose: str) -> np.random.Generator:
    """The generator for ``purpose`` (one of ``sizes``, ``drops``,
    ``forcing``, ``engine``) under ``seed``."""
    return np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(_STREAMS[purpose],))))
