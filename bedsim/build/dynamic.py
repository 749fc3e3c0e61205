"""The paper's bed generation (``bed.method: dynamic``): each grain dropped
in still water and integrated by the engine until it rests."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bedsim.build.grains import median_by_volume
from bedsim.core.forcing import make_forcing
from bedsim.core.records import Grains
from bedsim.core.state import RESTING
from bedsim.driver.simulation import Simulation


def deposit_dynamic(case, diameter, drops, progress=None):
    """The paper's bed generation: drop one grain at a time, integrating its
    motion with the engine in still water until it rests; every impact is
    damped (critical Stokes number infinite) and the grains already down are
    held fixed. Each grain starts at rest, a tenth of its diameter above the
    highest grain top (or the floor). Returns ``(pos, status, legs)``:
    status 0 when the drop came to rest within ``bed.drop_time``, 1 if not
    (then it stays where it got to); legs is the number of steps it took. As
    in the paper, a grain that reaches the floor rests there at once.
    """
    n = len(diameter)
    quiet = replace(case, forcing=replace(case.forcing, kind="constant", mean=0.0),
                    collisions=replace(case.collisions, critical_stokes=float("inf")),
                    scene=replace(case.scene, particles=None))
    forcing = make_forcing(quiet)
    pos = np.zeros((n, 3))
    status = np.zeros(n, dtype=np.int8)
    steps = np.zeros(n, dtype=np.int32)
    dt = case.time.dt
    chunk = max(1, int(round(0.005 / dt)))
    limit = int(round(case.bed.drop_time / dt))
    d50 = median_by_volume(diameter)
    top = 0.0
    for i in range(n):
        r = diameter[i] / 2.0
        pos[i] = (drops[i, 0], drops[i, 1], top + 1.1 * r + 0.1 * diameter[i])
        fixed = np.ones(i + 1, dtype=bool)
        fixed[i] = False
        vel = np.zeros((i + 1, 3))
        vel[i, 2] = -1e-9  # moving from the start: a free drop, not a resting grain
        sim = Simulation(quiet, Grains(pos[: i + 1], vel, diameter[: i + 1], fixed), forcing, d50)
        sim.classify()
        while sim.state[i] < RESTING and sim.step < limit:
            near_floor = sim.pos[i, 2] - r < 2.0 * r
            sim.advance(1 if near_floor else chunk)
            if sim.pos[i, 2] - r < case.collisions.tolerance:
                break  # "they come to rest when the height of the centre equals the radius"
        pos[i] = sim.pos[i]
        on_floor = sim.pos[i, 2] - r < case.collisions.tolerance
        status[i] = 0 if (sim.state[i] >= RESTING or on_floor) else 1
        steps[i] = sim.step
        top = max(top, pos[i, 2] + r)
        if progress is not None and (i % 20 == 0 or i == n - 1):
            progress(i + 1, n)
    return pos, status, steps
