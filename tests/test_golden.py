"""Golden trajectories: the engine's results, bit for bit.

Positions, velocities and states of two shipped cases after a fixed number
of steps, hashed. The hashes were taken before the code was moved into
layers (commit e319adb) and must not change under any refactoring; a change
of the model that moves them updates them in a commit of its own that says
why (as the one contact capacity did, below). Floating-point results depend
on the machine's arithmetic, so these are the values of the x86-64 machines
CI runs on.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from bedsim.commands.run import initial_grains
from bedsim.core.forcing import make_forcing
from bedsim.driver.simulation import Simulation
from bedsim.edge.case import load_case

CONFIGS = Path(__file__).resolve().parent.parent / "configs"

GOLDEN = {
    # case file, steps, sha256 of pos, vel, state (first 16 hex digits)
    # 200 steps at its 2 ms: 0.4 s. Was 68f82684f9c3fb6b (e319adb and the move
    # into layers) while the step's buffers held 24 contacts: grain 38, the
    # largest of the bed (16.4 mm), touches 27 small ones, overflowed them and
    # stayed unclassified (state 4); with the one capacity of 32 it is locked.
    "paper_mixed": (200, "95207e146b88ef2a"),
    "demo": (500, "c28f427d8b81c02c"),         # 500 steps at its 0.1 ms: 0.05 s
}


def trajectory_digest(sim) -> str:
    h = hashlib.sha256()
    for a in (sim.pos, sim.vel, sim.state):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_trajectories_are_bit_identical_to_the_golden_run(name):
    steps, expected = GOLDEN[name]
    case = load_case(CONFIGS / f"{name}.yaml")
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case), d50)
    sim.classify()
    sim.advance(steps)
    assert sim.step == steps
    assert trajectory_digest(sim) == expected
