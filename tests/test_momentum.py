"""The momentum ledger (docs/engine.md, "The momentum ledger").

The grains' momentum ``p = sum rho_s G v`` changes over a run by exactly the
impulses the engine books, source by source, from their own forces and
impulses; what remains is what the engine changed without booking. These
tests show that the remainder is round-off on the paper bed and that a
small deliberate, unbooked loss (``planted_sink``) shows in it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bedsim.commands.run import initial_grains
from bedsim.core.forcing import make_forcing
from bedsim.driver.simulation import Simulation
from bedsim.edge.case import load_case

from .enginekit import particles, sim_from_yaml

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
D = 0.005


def paper_bed(sets=(), planted_sink=0.0):
    case = load_case(CONFIGS / "paper_mixed.yaml", sets=sets)
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case), d50, planted_sink=planted_sink)
    sim.classify()
    return sim


def test_the_ledger_closes_on_the_paper_bed_and_reports_a_planted_sink():
    # the sink is planted at binary impacts: the engine that has thousands
    binary = ("collisions.moving=binary",)
    clean = paper_bed(binary)
    sunk = paper_bed(binary, planted_sink=1e-3)
    clean.advance(200)  # 0.4 s at 2 ms
    sunk.advance(200)
    ok, bad = clean.momentum_budget(), sunk.momentum_budget()
    assert clean.stats_dict()["binary_impacts"] > 1000
    # every source took part, the impulses are not a handful of zeros
    for name in ("weight", "drag", "support_reactions", "impacts_on_rest",
                 "impacts_between_moving"):
        assert np.linalg.norm(ok["sources"][name]) > 0.0, name
    assert ok["unaccounted_relative"] < 1e-9
    drag = np.linalg.norm(ok["sources"]["drag"])
    assert np.allclose(ok["change"], sum(ok["sources"].values()), rtol=0, atol=1e-9 * drag)
    # 0.1 % of a grain's velocity at each of the thousands of binary impacts
    assert bad["unaccounted_relative"] > 1e-6
    assert bad["unaccounted_relative"] > 1e3 * ok["unaccounted_relative"]


@pytest.mark.slow
@pytest.mark.parametrize("dt", [2e-3, 1e-4])
def test_the_ledger_closes_over_two_seconds(dt):
    sim = paper_bed(sets=(f"time.dt={dt}",))
    sim.advance(int(round(2.0 / dt)))
    budget = sim.momentum_budget()
    assert sim.stats_dict()["moving_grain_steps"] > 0
    assert budget["unaccounted_relative"] < 1e-9


def test_a_binary_impact_books_one_impulse_on_both_grains():
    # two grains in free flight, head on, no fluid and no gravity to speak of
    sim = sim_from_yaml("domain: {length: 0.2, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 1.0, output_interval: 0.001}\n"
                        "physics: {drag: false, buoyancy: false, added_mass: false}\n"
                        "gravity: {g: 1.0e-6}\n"
                        "collisions: {moving: binary}\n"
                        + particles(dict(x=0.1, y=0.025, z=0.02, diameter=D, vx=-0.2),
                                    dict(x=0.1 - 1.2 * D, y=0.025, z=0.02, diameter=D,
                                         vx=0.5)))
    p0 = sim.momentum().copy()
    sim.advance(5)
    budget = sim.momentum_budget()
    assert sim.stats_dict()["binary_impacts"] >= 1
    between = budget["sources"]["impacts_between_moving"]
    assert np.linalg.norm(between) < 1e-15 * np.linalg.norm(p0)
    assert np.linalg.norm(budget["unaccounted"]) < 1e-12 * np.linalg.norm(p0)
    # the one that was hit moves off with the momentum handed to it
    assert sim.vel[0, 0] > 0.0
