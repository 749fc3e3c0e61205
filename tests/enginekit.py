"""Building small simulations from case text, for the engine tests."""

from __future__ import annotations

import textwrap

from bedsim.build.grains import median_by_volume
from bedsim.commands.run import grains_from_scene
from bedsim.core.forcing import make_forcing
from bedsim.driver.simulation import Simulation
from bedsim.edge.case import case_from_text

MIXED_BED = """\
seed: 5
domain: {length: 0.06, width: 0.04}
grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
bed: {count: 700}
forcing: {kind: constant, mean: 0.7}
time: {dt: 1.0e-4, duration: 1.0, output_interval: 0.01}
"""
"""A small mixed bed (700 grains) under a steady flow that moves its surface."""


def sim_from_yaml(text):
    case = case_from_text(textwrap.dedent(text))
    grains = grains_from_scene(case)
    sim = Simulation(case, grains, make_forcing(case), median_by_volume(grains.diameter))
    sim.classify()
    return sim


def particles(*rows):
    """YAML for scene.particles from dicts."""
    lines = ["scene:", "  particles:"]
    for row in rows:
        body = ", ".join(f"{k}: {v}" for k, v in row.items())
        lines.append(f"    - {{{body}}}")
    return "\n".join(lines) + "\n"


def sim_from_case_text(text, sets=()):
    """A simulation of the bed the case builds (floor grains fixed as in `run`)."""
    from bedsim.commands.run import initial_grains

    case = case_from_text(textwrap.dedent(text), sets=sets)
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case), d50)
    sim.classify()
    return sim
