"""Hard cases, each with its expected outcome."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from .enginekit import particles, sim_from_yaml
from .oracles import pair_gap

DATA = Path(__file__).resolve().parent / "data"
D = 0.005
BOX = ("domain: {length: 0.2, width: 0.05}\n"
       "time: {dt: 1.0e-4, duration: 1.0, output_interval: 0.01}\n")


def apex(forcing=""):
    return sim_from_yaml(BOX + forcing + "physics: {wake: false}\n"
                         + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                     dict(x=0.1, y=0.025, z=1.5 * D, diameter=D)))


def test_grain_exactly_on_an_apex_stays_without_flow():
    sim = apex()
    assert sim.state[1] == 4  # an unstable equilibrium, but an equilibrium
    p0 = sim.pos[1].copy()
    sim.advance(2000)
    assert np.abs(sim.pos[1] - p0).max() < 1e-12
    assert sim.state[1] == 4


def test_grain_on_an_apex_rolls_downstream_in_a_small_flow():
    sim = apex("forcing: {kind: constant, mean: 0.05}\n")
    sim.advance(3000)
    assert np.isfinite(sim.pos).all()
    assert sim.pos[1, 0] > 0.1 + D / 2  # it went downstream, off the apex
    assert abs(sim.pos[1, 1] - 0.025) < 1e-9  # and straight


def test_grain_between_two_collinear_supports_leaves_them():
    # supports left and right of the grain at its own height: n_1 = -n_2
    sim = sim_from_yaml(BOX + "physics: {drag: false}\n"
                        + particles(dict(x=0.1 - D, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1 + D, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1, y=0.025, z=D / 2 + 0.004, diameter=D)))
    sim.advance(3000)
    assert np.isfinite(sim.pos).all() and np.isfinite(sim.vel).all()
    assert sim.pos[2, 2] < D / 2 + 0.004  # it fell out of the degenerate pair


def test_contacts_across_a_periodic_corner():
    # a pocket of three fixed grains around the box corner; a grain let down
    # into it in still water (slow enough that the impacts are damped) comes
    # to rest on all three, through their periodic images
    L, W = 0.2, 0.05
    s = D / math.sqrt(3)
    rows = []
    for a in (0.3, 0.3 + 2 * math.pi / 3, 0.3 + 4 * math.pi / 3):
        rows.append(dict(x=(s * math.cos(a)) % L, y=(s * math.sin(a)) % W, z=D / 2, diameter=D,
                         fixed="true"))
    rows.append(dict(x=0.0002, y=W - 0.0001, z=D / 2 + D * math.sqrt(2 / 3) + 1e-5, diameter=D))
    sim = sim_from_yaml(BOX + particles(*rows))
    sim.advance(5000)
    assert sim.state[3] in (4, 5)
    assert sim.pos[3, 2] == pytest.approx(D / 2 + D * math.sqrt(2 / 3), abs=1e-8)


def test_grazing_impact_deflects_without_overlap():
    # a fast grain passing a fixed one with a miss distance just under D
    sim = sim_from_yaml(BOX + "physics: {drag: false, buoyancy: false, added_mass: false}\n"
                        "gravity: {g: 1.0e-6}\n"
                        + particles(dict(x=0.1, y=0.025, z=0.02, diameter=D, fixed="true"),
                                    dict(x=0.09, y=0.025 + D * (1 - 1e-6), z=0.02, diameter=D,
                                         vx=0.5)))
    for _ in range(400):
        sim.advance(1)
        gap = np.linalg.norm(sim.pos[1] - sim.pos[0]) - D
        assert gap > -1e-9
    assert sim.vel[1, 1] > 0  # pushed sideways, away
    assert sim.pos[1, 0] > 0.1


def test_two_impacts_within_one_step():
    # a grain falling into the gap between two fixed grains hits both within a
    # step of 1 ms: both impacts are handled in order, no overlap
    sim = sim_from_yaml("domain: {length: 0.2, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 1.0, output_interval: 0.001}\n"
                        "physics: {drag: false}\n"
                        + particles(
                            dict(x=0.1 - 0.6 * D, y=0.025, z=D / 2, diameter=D, fixed="true"),
                            dict(x=0.1 + 0.6 * D, y=0.025, z=D / 2, diameter=D, fixed="true"),
                            dict(x=0.1, y=0.025, z=D / 2 + 0.8 * D + 1e-4, diameter=D, vz=-0.3)))
    st0 = sim.stats.copy()
    sim.advance(1)
    impacts = (sim.stats - st0)
    from bedsim.core.step.diagnostics import STAT_DAMPED, STAT_REBOUNDS
    assert impacts[STAT_DAMPED] + impacts[STAT_REBOUNDS] >= 2
    for j in (0, 1):
        assert np.linalg.norm(sim.pos[2] - sim.pos[j]) - D > -1e-9
    sim.advance(200)
    for j in (0, 1):
        assert np.linalg.norm(sim.pos[2] - sim.pos[j]) - D > -1e-9


def test_fast_grain_does_not_tunnel_through_a_neighbour():
    # 5 m/s for 1 ms covers 5 mm: the chord passes right through the fixed grain
    sim = sim_from_yaml("domain: {length: 0.2, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 1.0, output_interval: 0.001}\n"
                        "physics: {drag: false, buoyancy: false, added_mass: false}\n"
                        "gravity: {g: 1.0e-6}\n"
                        + particles(dict(x=0.1, y=0.025, z=0.02, diameter=D, fixed="true"),
                                    dict(x=0.1 - 1.2 * D, y=0.025, z=0.02, diameter=D, vx=5.0)))
    sim.advance(1)
    assert sim.vel[1, 0] < 0  # it collided and rebounded
    assert sim.pos[1, 0] < 0.1 - D + 1e-9


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_nearer_of_two_grains_hit_within_one_step_is_hit_first(sign):
    # 3 m/s for 1 ms covers 3 mm. Straight ahead, 0.5 mm away, lies grain N;
    # beside the path lies grain F, which the path would touch after 1.5 mm.
    # The end of the step overlaps both. The grain must hit N, once, head on,
    # and rebound, whichever of the two the collision search meets first (the
    # search goes through the cells in order of x: the mirrored scene, moving
    # toward -x, meets them in the other order).
    z = 0.02
    near = dict(x=0.1 + sign * (D + 0.5e-3), y=0.025, z=z, diameter=D, fixed="true")
    far = dict(x=0.1 + sign * (math.sqrt(D**2 - (0.95 * D) ** 2) + 1.5e-3), y=0.025 + 0.95 * D,
               z=z, diameter=D, fixed="true")
    sim = sim_from_yaml("domain: {length: 0.2, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 1.0, output_interval: 0.001}\n"
                        "physics: {drag: false, buoyancy: false, added_mass: false}\n"
                        "gravity: {g: 1.0e-6}\n"
                        + particles(near, far,
                                    dict(x=0.1, y=0.025, z=z, diameter=D, vx=3.0 * sign)))
    sim.advance(1)
    assert sim.stats_dict()["rebounds"] == 1
    assert sim.vel[2, 0] * sign < 0 and abs(sim.vel[2, 1]) < 1e-9  # straight back off N
    assert (sim.pos[2, 0] - 0.1) * sign < 0.5e-3  # it never went past where it touched N
    for j in (0, 1):
        assert np.linalg.norm(sim.pos[2] - sim.pos[j]) - D > -1e-9


def test_a_move_that_would_end_deeper_in_a_neighbour_is_found():
    # The last guard of a step (bedsim.core.step.events.deepens_overlap): a move that leaves
    # the grain deeper than the tolerance in another grain or the floor, and
    # deeper than where it began, is refused; overlaps within the tolerance,
    # or shallower than at the start, are not.
    from bedsim.core.step.events import deepens_overlap

    sim = sim_from_yaml(BOX + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                        dict(x=0.1 + D, y=0.025, z=D / 2, diameter=D)))
    g = sim.filled_grid()
    tol = sim.case.collisions.tolerance
    cand = np.empty(64, dtype=np.int64)
    start = sim.pos[1].copy()

    def deeper(x_new, x_old=start):
        return deepens_overlap(1, np.array(x_new, float), np.array(x_old, float), sim.grains, g,
                               sim.prm, 0.0, cand)

    towards = start - np.array([1.0, 0.0, 0.0])
    assert deeper(start + 2 * tol * (towards - start))  # 2 tol into grain 0
    assert not deeper(start + 0.5 * tol * (towards - start))  # within the tolerance
    into = start + 3 * tol * (towards - start)
    assert not deeper(start + 2 * tol * (towards - start), x_old=into)  # out of a deeper overlap
    assert deeper(start - np.array([0.0, 0.0, 2 * tol]))  # into the floor
    assert not deeper(start + np.array([0.0, 0.0, 1e-4]))  # away from both


@pytest.mark.parametrize("step, grain, third", [(77, 999, 780), (978, 959, 1003)])
def test_a_touching_contact_met_again_inside_the_leg_is_a_contact_not_a_jam(step, grain, third):
    # docs/engine.md, "Collision search". The paper bed at tau* about 0.08
    # (the series scaled by 0.8032), seed 1, where step `step` + 1 begins
    # (checkpoints in tests/data). `grain` stands still on two supports,
    # touching `third`, and its only consistent supports are the two: at
    # step 78 it leaves `third` at first order and the arc about the
    # supports' axis brings it back at 1.75 ms; at step 979 the flow, rising
    # within the step, turns it into `third` within 0.05 ms. Met as an
    # impact at the leg's start, the contact blocked it again at once on
    # the same supports, and it jammed, as it had in the steps before;
    # located inside the leg, it is met there and the grain comes to rest
    from .test_momentum import paper_bed
    sim = paper_bed(sets=("forcing.scale=0.8032", "seed=1", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / f"paper_bed_tau008_seed1_step{step}.npz")))
    assert sim.state[grain] == 3 and not sim.vel[grain].any()
    before = sim.stats_dict()
    sim.advance(1)
    assert sim.fault() is None
    assert sim.stats_dict()["jams"] == before["jams"]
    assert sim.state[grain] >= 4
    assert abs(pair_gap(sim, grain, third)) < sim.case.collisions.tolerance
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9
