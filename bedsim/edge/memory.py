"""Memory a case will need, estimated before anything is allocated, so that a
request too large for the machine is refused with the estimate instead of
failing half-way with numpy's allocation error."""

from __future__ import annotations

import os

from bedsim.edge.errors import InputError

BYTES_PER_GRAIN = 600
"""Engine arrays of one grain [bytes], wake slices and contacts apart: the
grain records (about 90), the resting grain's cached verdict and contacts,
the hiding sums and memories, the cell list, and the builder's arrays, with
room to spare."""

BYTES_PER_FRAME_GRAIN = 60
"""One grain in one buffered output frame [bytes] (positions, velocities,
unwrapped x, state and contact count)."""


def available_memory() -> int | None:
    """Memory the system can give this process now [bytes] (Linux's
    ``MemAvailable``; the physical memory elsewhere; None if unknown)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def contacts_per_grain(case) -> int:
    """The engine's contact capacity for the case's size range
    (:func:`bedsim.core.contacts.contact_capacity`): a resting grain's
    cached contacts take 8 bytes a slot."""
    from bedsim.core.contacts import capacity_for

    g = case.grains
    lo, hi = (g.diameter, g.diameter) if g.distribution == "uniform" else (g.min, g.max)
    return int(capacity_for(hi / 2.0, lo / 2.0, int(case.bed.count), case.collisions.tolerance))


def estimate(case, build: bool) -> dict[str, float]:
    """Bytes the case needs, by the key that sets them: ``bed.count`` (the
    grains, when a bed is built: ``build``) and ``time.duration`` (the
    forcing samples, 8 bytes each, one per ``forcing.sample_interval``; a von
    Karman series is drawn on an FFT grid of up to 4 times as many samples,
    some 50 bytes each while it is drawn)."""
    samples = case.time.duration / case.forcing.sample_interval
    if getattr(case.forcing, "spectrum", None) == "vonkarman":
        samples *= 1.0 + 4.0 * 50.0 / 8.0
    need = {"time.duration": 8.0 * samples}
    if build:
        per_grain = (BYTES_PER_GRAIN + 16 * case.wake.slices + 8 * contacts_per_grain(case)
                     + BYTES_PER_FRAME_GRAIN * case.output.flush_frames)
        need["bed.count"] = float(case.bed.count) * per_grain
    return need


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_memory(case, build: bool) -> None:
    """An :class:`InputError` naming the key whose request cannot fit in the
    memory available now."""
    avail = available_memory()
    if avail is None:
        return
    need = estimate(case, build)
    total = sum(need.values())
    if total <= avail:
        return
    key = max(need, key=need.get)
    raise InputError(case.source, key, f"needs about {_size(need[key])} of memory, more than "
                     f"the {_size(avail)} available now (the case in all: {_size(total)})")
