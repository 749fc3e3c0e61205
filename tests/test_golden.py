"""Golden trajectories: the engine's results, bit for bit.

Positions, velocities and states of two shipped cases after a fixed number
of steps, hashed. The hashes were taken before the code was moved into
layers (commit e319adb) and must not change under any refactoring; a change
of the model that moves them updates them in a commit of its own that says
why (as the one contact capacity did, below).

Floating-point results depend on the machine's arithmetic (numpy's and
glibc's vectorised exp, sin and log pick their code by the CPU's features,
and numba compiles for the host CPU), so each case has one hash per kind of
machine it was recorded on, each from the same code: the trajectory must
give one of them. A code change that moves a trajectory matches none; a
new kind of machine adds its hash here, computed with a commit whose
hashes were checked on a known machine, and says so.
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

MACHINES = {
    "epyc-avx2": ("AMD EPYC with AVX2 and FMA and no AVX-512, numpy 2.4.6, numba 0.68.1 "
                  "(2026-12-17: the same hashes from 7bebd83 and from 66fc62d; 2026-12-20: "
                  "recorded again after the change to impacts between moving grains, and again "
                  "when the forcing got its own 1 ms sample grid). The "
                  "x86-64 CI machines of the stops up to 2026-12-16 had hashes of their own, "
                  "which that change retired; such a machine adds its hash from this commit"),
    "epyc-znver3": ("AMD EPYC family 25 model 1 (LLVM host CPU znver3) with AVX2 and FMA and no "
                    "AVX-512, numpy 2.4.6, numba 0.68.1 (2026-12-22: the same hashes from "
                    "ebd4d34, whose epyc-avx2 hashes CI had checked, and from 45e28b5; recorded "
                    "again when the collision search began to meet a touching contact "
                    "inside the leg, which retired the epyc-avx2 hashes). Its "
                    "trajectories differ from epyc-avx2's although both report the same "
                    "features: numba compiles for the host CPU by name"),
    "epyc-znver5": ("AMD EPYC family 26 model 2 (LLVM host CPU znver5) with AVX2, FMA and "
                    "AVX-512, numpy 2.4.6, numba 0.68.1 (2026-12-24: commit 1f16d58, whose "
                    "epyc-znver3 hashes CI had checked, gives b33376eee0c45696 for the demo "
                    "and 4ca18a0ceaa2c8b4 for the paper bed here, and so does the binary "
                    "engine after it; recorded when clusters became the default engine for "
                    "moving contacts, which retired the epyc-znver3 hashes; recorded again "
                    "when slow cluster members came to rest on the contacts their cluster "
                    "holds at a gap)"),
}

GOLDEN = {
    # case file, steps, sha256 of pos, vel, state (first 16 hex digits) by machine
    # 200 steps at its 2 ms: 0.4 s. Was 68f82684f9c3fb6b (e319adb and the move
    # into layers) while the step's buffers held 24 contacts: grain 38, the
    # largest of the bed (16.4 mm), touches 27 small ones, overflowed them and
    # stayed unclassified (state 4); with the one capacity of 32 it is locked.
    # Was 95207e146b88ef2a (ci-2026-12-16) and 3ef9094d3b9c5440 (epyc-avx2)
    # until a grain that hits a moving grain stopped losing its motion toward
    # it (it waits for that grain's step, or its step ends at the contact:
    # docs/engine.md, "Collisions"); recorded again on epyc-avx2 only.
    # Was d36b00d792daad17 until the forcing was sampled on its own grid
    # (forcing.sample_interval, 1 ms) instead of the run's 2 ms step: another
    # realisation of the synthetic series, the same for every dt.
    # Was 2b82f9f4710d0acb (epyc-avx2) and b4738e50634eb547 (epyc-znver3)
    # until a contact a grain touches, penetrated later in a leg whose gap
    # stayed open for a while first, was met inside the leg instead of at
    # its start (docs/engine.md, "Collision search"); recorded again on
    # epyc-znver3 only.
    # Was 9cde1f20aa9c249a (epyc-znver3) until clusters of touching moving
    # grains, their events met where the step ends, became the default
    # (collisions.moving: cluster, cluster_events: step_end) instead of
    # binary impacts; recorded on epyc-znver5 only (the machine of that change).
    # Was 9daa09c5bbd70c09 (epyc-znver5) until a slow cluster member held at
    # a gap by its cluster came to rest on the grains it is held on
    # (docs/engine.md, "Clusters of touching moving grains", coming to rest).
    "paper_mixed": (200, {"ec2a9a0efb8d5957": "epyc-znver5"}),
    # 500 steps at its 0.1 ms: 0.05 s. Was c28f427d8b81c02c and
    # 1e8a59656341dc8e until the same change; 13b1fea6661a88b1 until the
    # forcing's own grid (1 ms here, where the step is 0.1 ms);
    # 76fba7a661b98000 (epyc-avx2) and 1d7f747a5205a42d (epyc-znver3) until
    # the change to the collision search named above.
    # f29d41a9c5da0e04 (epyc-znver3) until clusters became the default;
    # 353c5c8f21bc40e4 (epyc-znver5) until members rested on held contacts.
    "demo": (500, {"e16f15fe4f944618": "epyc-znver5"}),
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
    assert trajectory_digest(sim) in expected, f"none of {expected}"


def test_every_golden_hash_names_its_machine():
    for _steps, hashes in GOLDEN.values():
        assert set(hashes.values()) <= set(MACHINES)
