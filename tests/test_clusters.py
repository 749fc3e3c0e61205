"""Clusters of touching moving grains stepped together
(``collisions.moving: cluster``; docs/engine.md, "Clusters of touching moving
grains").

Touching moving grains are advanced as one system, their normal contact
forces from a small complementarity problem at every RK4 stage. These tests
check it against solutions that do not come from the engine: a line of
grains in free flight (Newton's cradle), a faster grain catching up with a
line of slower ones on a tilted floor (the group's balance speed, the root
of one equation), and the momentum ledger on the paper bed, where every
contact force between two moving grains is booked on both with opposite
signs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bedsim.build.grains import median_by_volume
from bedsim.core.forcing import make_forcing
from bedsim.core.records import Grains, World
from bedsim.core.step.buffers import scratch_for
from bedsim.core.step.cluster import (
    GRID_PAIRS,
    ROOT,
    SIZE,
    _gather,
    _member_pairs,
    find_clusters,
    make_cluster,
)
from bedsim.core.step.diagnostics import STAT_CLUSTER_JOINS_REFUSED
from bedsim.core.step.forces import wake_list
from bedsim.core.step.loop import step_slack
from bedsim.driver.simulation import Simulation
from bedsim.edge.case import load_case

from .enginekit import particles, sim_from_yaml
from .oracles import pair_gap
from .test_momentum import CONFIGS, paper_bed
from .test_moving_contacts import (
    RHO_S,
    D,
    balance_speed,
    cradle,
    cradle_oracle,
    rolling_group,
)

FALLBACKS = ("jams", "event_cap_hits", "cluster_event_cap_hits", "cluster_pairs_dropped")

# ``collisions.cluster_events: step_end``: one leg over each cluster's step,
# the contacts it made met where it ends (docs/engine.md, "Events met where
# a cluster's step ends"). The flow mapping of the helpers' ``moving`` key
# takes the second key too.
STEP_END = "cluster, cluster_events: step_end"
LOCATED = "cluster, cluster_events: located"


@pytest.mark.parametrize("e", [1.0, 0.65])
@pytest.mark.parametrize("moving, exact_to", [(LOCATED, 1e-12), (STEP_END, 1e-9)],
                         ids=["located", "step_end"])
def test_newtons_cradle_with_clusters_conserves_momentum(e, moving, exact_to):
    # gaps of 0.3 D, the first at 0.5 m/s, every collision with its restitution
    # (with step_end, each impact is met at the end of the step it falls in;
    # the gaps are many steps wide, so they still come one pair at a time)
    sim, x, p0 = cradle(e, 1e-9, moving=moving)
    v_exact, _n = cradle_oracle(x, [0.5, 0, 0, 0], D, lambda u: e)
    m = RHO_S * math.pi / 6.0 * D**3
    assert sim.momentum()[0] == pytest.approx(p0[0], rel=1e-12)
    budget = sim.momentum_budget()
    assert abs(budget["sources"]["impacts_between_moving"][0]) < 1e-14 * p0[0]
    assert np.linalg.norm(budget["sources"]["partner_normal_removed"]) < 1e-14 * p0[0]
    # (no drag here to measure the remainder against: against the momentum)
    assert np.linalg.norm(budget["unaccounted"]) < 1e-12 * np.linalg.norm(p0)
    energy = 0.5 * m * np.sum(sim.vel[:, 0] ** 2)
    if e == 1.0:
        # elastic collisions in flight are binary impacts as without
        # clusters: the exact sequence, energy kept
        assert np.allclose(sim.vel[:, 0], v_exact, rtol=0, atol=exact_to)
        assert energy == pytest.approx(0.5 * m * 0.5**2, rel=exact_to)
    else:
        # grains that stay touching after an impact press, they no longer
        # collide: the energy lies between the exact sequence's and that of
        # the line moving as one body
        exact = 0.5 * m * np.sum(v_exact**2)
        one_body = 0.5 * 4 * m * (0.5 / 4) ** 2
        assert one_body * (1 - 1e-9) <= energy <= exact * (1 + 1e-9)
    for name in FALLBACKS:
        assert sim.stats_dict()[name] == 0, name


@pytest.mark.parametrize("n_small", [1, 3])
@pytest.mark.parametrize("moving", [LOCATED, STEP_END], ids=["located", "step_end"])
def test_a_group_of_touching_grains_moves_as_one_body(n_small, moving):
    sim = rolling_group(n_small, 6000, moving=moving)
    group = balance_speed([0.008] + [0.005] * n_small)
    assert np.allclose(sim.vel[:, 0], group, rtol=1e-3, atol=0)
    stats = sim.stats_dict()
    # once touching they step together: every grain in one cluster
    assert stats["cluster_member_steps"] > (n_small + 1) * 1000
    if moving == STEP_END:
        # no event cuts a step into legs once the group presses
        assert stats["cluster_legs"] < 1.1 * stats["cluster_steps"]
    else:
        assert stats["cluster_steps"] > 1000
    for name in FALLBACKS:
        assert stats[name] == 0, name
    budget = sim.momentum_budget()
    drag = np.linalg.norm(budget["sources"]["drag"])
    # the grains push each other forward (the big one is pushed back), with
    # equal and opposite forces
    assert abs(budget["sources"]["contacts_between_moving"][0]) < 1e-12 * drag
    assert budget["unaccounted_relative"] < 1e-9
    # located: the line stays in touch within the cluster gap, g dt^2 / 2
    for k in range(n_small if moving == LOCATED else 0):
        gap = (np.linalg.norm(sim.pos[k + 1] - sim.pos[k]) - 0.5 * (sim.radius[k] * 2
               + sim.radius[k + 1] * 2))
        assert -1e-8 < gap < 0.5 * 9.81 * 1e-6 + 1e-8


def test_the_ledger_closes_with_clusters_on_the_paper_bed():
    located = ("collisions.moving=cluster", "collisions.cluster_events=located")
    clean = paper_bed(sets=located)
    sunk = paper_bed(sets=located, planted_sink=1e-3)
    clean.advance(100)  # 0.2 s at 2 ms
    sunk.advance(100)
    ok, bad = clean.momentum_budget(), sunk.momentum_budget()
    stats = clean.stats_dict()
    assert stats["cluster_steps"] > 100
    between = ok["sources"]["contacts_between_moving"]
    drag = np.linalg.norm(ok["sources"]["drag"])
    assert np.linalg.norm(between) < 1e-9 * drag  # equal and opposite
    assert ok["unaccounted_relative"] < 1e-9
    # the planted sink (at binary impacts with grains outside a cluster) shows
    assert bad["unaccounted_relative"] > 1e3 * ok["unaccounted_relative"]


def heap(moving=LOCATED):
    """A heap of 13 grains of 5 mm dropped in still water onto a fixed square
    layer of 5 mm grains (periodic, 6 x 5 of them): nine in the pockets of
    the layer, 1 mm above them, and four in the pockets of those nine, 3 mm
    above them, so the upper grains land on moving ones."""
    d = 0.005
    rows = [dict(x=(i + 0.5) * d, y=(j + 0.5) * d, z=d / 2, diameter=d, fixed="true")
            for i in range(6) for j in range(5)]
    z1 = d / 2 + d / math.sqrt(2.0) + 0.001
    rows += [dict(x=(i + 1.0) * d, y=(j + 1.0) * d, z=z1, diameter=d, vx=1e-3)
             for i in range(1, 4) for j in range(3)]
    z2 = z1 + d / math.sqrt(2.0) + 0.003
    rows += [dict(x=(i + 1.5) * d, y=(j + 1.5) * d, z=z2, diameter=d, vx=-1e-3)
             for i in range(1, 3) for j in range(2)]
    return sim_from_yaml("domain: {length: 0.03, width: 0.025}\n"
                         "time: {dt: 1.0e-3, duration: 2.0, output_interval: 0.01}\n"
                         f"collisions: {{moving: {moving}}}\n"
                         "forcing: {kind: constant, mean: 0.0}\n" + particles(*rows))


@pytest.mark.parametrize("moving", [LOCATED, STEP_END], ids=["located", "step_end"])
def test_a_heap_of_moving_grains_comes_to_rest_without_fallbacks(moving):
    sim = heap(moving)
    sim.advance(1000)  # 1 s
    stats = sim.stats_dict()
    free = ~sim.fixed
    # every grain at rest, and the upper ones landed on moving ones
    assert np.all(sim.state[free] >= 4), sim.state[free]
    assert stats["cluster_member_steps"] > 0
    for name in FALLBACKS + ("degenerate_support_sets",):
        assert stats[name] == 0, name
    if moving == STEP_END:
        # a pair locked by its members' supports and left overlapping at a
        # step's end is pushed apart, its members off their supports (a
        # counted fallback that keeps the velocities): step_end meets such
        # pairs only there, so it may need it. The bound set for a remaining
        # fallback, 1e-3 per moving grain-step, is measured on the paper beds
        # (benchmarks/moving_held.md): this heap's 1205 member-steps would
        # admit one. Here it was one until members held at a gap came to rest
        # (2026-12-24), and is six since: pushes of 0.36-0.64 tolerances (as
        # traced), all in the fixed square layer's pockets, where a grain
        # touches four grains and takes two as supports. So the bound here
        # is fewer than one per grain, and no overlap deeper than the
        # tolerance is left anywhere
        assert stats["cluster_locked_overlaps"] < free.sum()
        tol = sim.case.collisions.tolerance
        n = len(sim.radius)
        worst = min(pair_gap(sim, i, j) for i in range(n) for j in range(i + 1, n)
                    if not (sim.fixed[i] and sim.fixed[j]))
        assert worst > -tol, worst
    else:
        assert stats["cluster_locked_overlaps"] == 0
    assert sim.fault() is None
    # at rest where the heap's grains stand: on the layer or on each other,
    # none below the first layer's pockets
    assert np.all(sim.pos[free, 2] > 0.005 / 2 + 0.005 / math.sqrt(2.0) - 1e-6)
    budget = sim.momentum_budget()
    weight = np.linalg.norm(budget["sources"]["weight"])
    assert np.linalg.norm(budget["unaccounted"]) < 1e-9 * weight



def test_step_end_clusters_on_the_paper_bed_keep_momentum_and_physical_speeds():
    sim = paper_bed(sets=("collisions.moving=cluster", "collisions.cluster_events=step_end"))
    u_bar = sim.prm.u_bar
    vmax = 0.0
    for _chunk in range(5):
        sim.advance(40)  # 5 x 0.08 s at 2 ms
        assert sim.fault() is None
        vmax = max(vmax, float(np.linalg.norm(sim.vel, axis=1).max()))
    # no grain driven past the flow: a kick from the contact forces would be
    # a wedge's force (the faults of earlier attempts ran to 2-26 m/s)
    assert vmax < 1.5 * u_bar
    stats = sim.stats_dict()
    assert stats["cluster_steps"] > 1000
    # one leg per cluster step, bar the choices of supports at a leg's start
    assert stats["cluster_legs"] < 1.5 * stats["cluster_steps"]
    # touching moving grains press inside clusters instead of colliding
    assert stats["binary_impacts"] < 0.1 * stats["moving_grain_steps"]
    assert stats["cluster_steps_cut"] < 0.01 * stats["cluster_steps"]
    budget = sim.momentum_budget()
    drag = np.linalg.norm(budget["sources"]["drag"])
    assert np.linalg.norm(budget["sources"]["contacts_between_moving"]) < 1e-9 * drag
    assert budget["unaccounted_relative"] < 1e-9
    # the benchmark's profile counts the cluster step's end as its own phase,
    # a part of the moving grains' time
    cyc = sim.phase_cycles()
    end = cyc["  a cluster's step end (bed impacts, pairs apart, their impulses)"]
    assert 0 < end < cyc["moving grains (all of advance)"]


DATA = Path(__file__).parent / "data"


def test_step_end_cluster_on_the_floor_takes_one_step_in_a_few_legs():
    # The paper bed at tau* about 0.18, seed 1, where step 329 begins, as an
    # earlier version left it (its checkpoint, 150 kB). A member of a cluster
    # of 451 touched the floor, a pair with the bed that step_end meets where
    # the step ends; the collision search met the floor at s = 0 at every leg
    # all the same: 5426 legs, the cap, 11 minutes for one step
    sim = paper_bed(sets=("forcing.scale=1.2047", "seed=1", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / "paper_bed_tau018_seed1_step328.npz")))
    before = sim.stats_dict()
    for _step in range(3):
        sim.advance(1)
        assert sim.fault() is None, sim.step
    stats = sim.stats_dict()
    steps = stats["cluster_steps"] - before["cluster_steps"]
    assert stats["cluster_member_steps"] - before["cluster_member_steps"] > 1000
    assert stats["cluster_legs"] - before["cluster_legs"] < 2.5 * steps
    assert stats["cluster_event_cap_hits"] == before["cluster_event_cap_hits"]


def test_step_end_member_caged_by_a_tight_ring_of_resting_grains_goes_back_and_rests():
    # The paper bed as shipped (tau* about 0.12), seed 2, where step 1130
    # begins (its checkpoint, 140 kB). Grain 557 rests locked in a ring of
    # three resting grains (828, 911 and 794, whose normals nearly share a
    # plane) with overlaps of up to 3.4e-9 m; it starts to move, a moving
    # neighbour pushes it along the ring's axis, and without the fallback it
    # ended the step overlapping grain 911 by 1.6e-8 m, past the guard
    sim = paper_bed(sets=("seed=2", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / "paper_bed_seed2_step1129.npz")))
    before = sim.stats_dict()
    start = sim.pos[557].copy()
    sim.advance(1)
    assert sim.fault() is None
    stats = sim.stats_dict()
    # it went back where the step began and came to rest there
    assert stats["jams"] > before["jams"]
    assert sim.state[557] >= 4
    assert np.array_equal(sim.pos[557], start)
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def test_step_end_member_pressed_on_a_member_put_back_goes_back_too():
    # The paper bed at tau* about 0.18, seed 7, where step 1475 begins (its
    # checkpoint). Member 403 is put back where its step began (caged by the
    # bed), where member 852, in free flight, now stood: the projection
    # could not move 852 off it (1.15e-7 m left, past the guard), so 852 is
    # put back too, where it touched 403 when the step began
    sim = paper_bed(sets=("forcing.scale=1.2047", "seed=7", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / "paper_bed_tau018_seed7_step1474.npz")))
    before = sim.stats_dict()
    start = sim.pos[[403, 852]].copy()
    sim.advance(1)
    assert sim.fault() is None
    assert sim.stats_dict()["jams"] >= before["jams"] + 2
    assert np.array_equal(sim.pos[[403, 852]], start)
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def test_step_end_two_free_members_left_overlapping_both_go_back_and_rest():
    # The paper bed as shipped (tau* about 0.12), seed 4, where step 579
    # begins (its checkpoint). Members 499 and 1048, both slow (1.6 and 0.13
    # mm/s) and neither put back, ended the step 1.66e-9 m into each other:
    # the sequential pushes of the last locked release left them so, more
    # than the tolerance (1e-9 m) though below the guard. Both go back where
    # the step began, where they overlapped by no more than the tolerance,
    # and come to rest there
    sim = paper_bed(sets=("seed=4", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / "paper_bed_seed4_step578.npz")))
    before = sim.stats_dict()
    pair = [499, 1048]
    start = sim.pos[pair].copy()
    sim.advance(1)
    assert sim.fault() is None
    assert sim.stats_dict()["jams"] >= before["jams"] + 2
    assert np.array_equal(sim.pos[pair], start)
    assert np.all(sim.state[pair] >= 4)
    assert pair_gap(sim, 499, 1048) >= -sim.case.collisions.tolerance
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def test_a_member_held_at_a_gap_comes_to_rest_on_the_grains_it_is_held_on():
    # The paper bed at tau* about 0.08 (the series scaled by 0.8032), seed 1,
    # where step 751 begins, checkpointed by the engine before members could
    # rest on held contacts. Member 360 (its cluster mate 1040 leans on it)
    # stands on its two supports 245 and 337, 1.2 um above resting grain 163:
    # a pair the cluster holds at that gap, below the cluster gap (20 um at
    # 2 ms). Its two supports cannot balance its load, and 163 lies beyond
    # the few tolerances within which a grain finds its contacts to rest, so
    # it stood in the moving state at zero speed at every step (as did 5
    # more of the 48 moving grains there). Within the cluster gap its three
    # contacts hold it: it is moved onto them and rests
    sim = paper_bed(sets=("forcing.scale=0.8032", "seed=1", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    sim.restore(dict(np.load(DATA / "paper_bed_tau008_seed1_step750.npz")))
    tol = sim.case.collisions.tolerance
    assert sim.state[360] == 3 and np.linalg.norm(sim.vel[360]) < 1e-40
    assert 1e-6 < pair_gap(sim, 360, 163) < 2e-6
    before = sim.stats_dict()
    start = sim.pos[360].copy()
    sim.advance(1)
    assert sim.fault() is None
    assert sim.stats_dict()["cluster_rests_on_held"] > before["cluster_rests_on_held"]
    assert sim.state[360] >= 4
    for j in (163, 245, 337):
        assert abs(pair_gap(sim, 360, j)) < tol, j
    # moved by no more than the gap it closed, nearly along 163's normal
    assert np.linalg.norm(sim.pos[360] - start) < 2e-6
    assert sim.pos[360, 2] < start[2]
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def test_step_end_clusters_on_the_paper_bed_at_a_higher_stage_break_no_guard_at_any_step():
    # tau* about 0.18 (the series scaled by 1.2047), seed 1: clusters of some
    # 500 grains. Earlier versions stopped here at the overlap guard at step
    # 46 (a locked pair's projection moved three members by 0.6-1.2 mm, into
    # a resting grain outside their pairs), at step 48 (the push of a locked
    # pair closed another pair and nothing opened it again) and, once those
    # were mended, spent minutes in step 111 (a member pushed off its support
    # met that support afresh at the start of every leg), and then broke it
    # at step 288 (a member sped up within the step, from 9 mm/s to 0.25 m/s,
    # closed on a member that had been beyond its reach, not one of its
    # pairs). Later versions move differently from the first step, so these
    # steps are where such faults were seen, not a replay of them
    sim = paper_bed(sets=("forcing.scale=1.2047", "seed=1", "collisions.moving=cluster",
                          "collisions.cluster_events=step_end"))
    for _step in range(300):
        sim.advance(1)
        assert sim.fault() is None, sim.step
    stats = sim.stats_dict()
    assert stats["cluster_member_steps"] > 50000
    # no storm of legs: each cluster step is one leg, bar the supports
    # chosen afresh where a leg starts
    assert stats["cluster_legs"] < 2.5 * stats["cluster_steps"]
    assert stats["cluster_event_cap_hits"] == 0
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def clusters_now(sim):
    """The clusters the engine would form at the current state: each grain's
    cluster root (N,) and the touching pairs the cap kept apart."""
    g, prm = sim.grains, sim.prm
    n = len(sim.radius)
    cl = np.zeros((5, n), dtype=np.int64)
    stats = np.zeros_like(sim.stats)
    find_clusters(g, sim.filled_grid(), prm, step_slack(g, prm), np.empty(n, dtype=np.int64),
                  cl, stats)
    return cl[ROOT].copy(), int(stats[STAT_CLUSTER_JOINS_REFUSED])


def line_in_flight_case(gaps, duration=1.0, moving=LOCATED):
    """Case text: grains of diameter D in free flight on a line along x,
    0.1 m/s each, with the surface gaps ``gaps`` [m] between neighbours
    (by default clusters of 48 at most: ``located``), for ``duration`` [s]
    at 1 ms, in a domain 0.1 m longer than the line."""
    x = 0.01 + np.concatenate([[0.0], np.cumsum(D + np.asarray(gaps))])
    rows = [dict(x=xk, y=0.025, z=0.02, diameter=D, vx=0.1) for xk in x]
    return (f"domain: {{length: {x[-1] + 0.1:.6f}, width: 0.05}}\n"
            f"time: {{dt: 1.0e-3, duration: {duration}, output_interval: 1.0e-3}}\n"
            "physics: {drag: false, buoyancy: false, added_mass: false}\n"
            f"collisions: {{moving: {moving}}}\n"
            "gravity: {g: 1.0e-6}\n" + particles(*rows))


def line_in_flight(gaps, moving=LOCATED):
    """:func:`line_in_flight_case` as a simulation."""
    return sim_from_yaml(line_in_flight_case(gaps, moving=moving))


def test_touching_moving_grains_share_a_cluster_when_the_cap_splits_a_crowd():
    # 60 grains at gaps of 100 um, within the reach of a step at 0.1 m/s
    # (200 um), so that all 60 could meet: more than a cluster's 48. Grains
    # 47 and 48 touch. Joined in index order alone, the cap would close the
    # first cluster at grains 0-47 and leave the touching pair in two
    # clusters, each pressing on the other (both steps would end where they
    # begin). Touching pairs are joined first
    gaps = np.full(59, 1.0e-4)
    gaps[47] = 0.0
    sim = line_in_flight(gaps)
    assert np.all(sim.state < 4)
    root, refused = clusters_now(sim)
    assert root[47] == root[48]
    assert refused == 0
    # grains 0-46 (the next join would pass 48), then 47-59
    sizes = np.bincount(root)
    assert sorted(sizes[sizes > 0]) == [13, 47]


def test_a_touching_group_larger_than_the_cap_is_counted():
    sim = line_in_flight(np.zeros(49))
    root, refused = clusters_now(sim)
    assert np.bincount(root).max() == 48
    assert refused == 1  # the one touching pair across the two clusters
    assert root[47] != root[48]


def test_a_touching_line_of_1100_moving_grains_is_one_cluster_and_moves_as_one():
    # more grains than the 1,024 a cluster held at most before (step_end):
    # split there, each part would press on the other at every step and
    # both would stand still. Now the line is one cluster, found through
    # the cell grid (more than GRID_PAIRS members), and flies at 0.1 m/s
    n = 1100
    sim = line_in_flight(np.zeros(n - 1), moving=STEP_END)
    root, refused = clusters_now(sim)
    assert refused == 0
    assert np.bincount(root).max() == n
    x0 = sim.pos[:, 0].copy()
    p0 = sim.momentum()
    sim.advance(5)
    assert sim.fault() is None
    assert np.all(sim.state < 4)
    assert np.allclose(sim.pos[:, 0] - x0, 0.1 * 5 * 1.0e-3, rtol=0, atol=1e-9)
    assert np.allclose(sim.vel[:, 0], 0.1, rtol=0, atol=1e-9)
    assert sim.momentum()[0] == pytest.approx(p0[0], rel=1e-12)
    stats = sim.stats_dict()
    assert stats["cluster_steps"] == 5
    assert stats["cluster_member_steps"] == 5 * n
    assert stats["cluster_steps_cut"] == 0
    assert stats["cluster_pairs_dropped"] == 0


def test_the_paper_large_bed_crowd_of_moving_grains_keeps_moving():
    # The paper's 1.00 x 0.10 m bed at t = 3.2 s of a run of the shipped
    # configs/paper_mixed_large.yaml on an engine that joined moving grains
    # in index order only: 3,368 grains in the moving states, groups within
    # a step's reach of up to 1,900 of them, two clusters filled to the cap
    # and 99 touching pairs across clusters. There 47 % of the moving grains
    # stood still from frame to frame (100 % by 5 s) while keeping their
    # speeds, and the flux fell to zero. From this frame every moving grain
    # must move within a few steps, and no touching pair is split
    sim = large_bed_at_t32()
    root, refused = clusters_now(sim)
    assert refused == 0
    # one cluster holds the crowd that the old cap of 1,024 split
    assert np.bincount(root).max() > 1024
    sim.advance(2)
    before = sim.pos.copy()
    moving_before = sim.state < 4
    sim.advance(8)
    assert sim.fault() is None
    moving = moving_before & (sim.state < 4)
    unmoved = np.all(sim.pos == before, axis=1) & moving
    assert moving.sum() > 3000
    assert unmoved.sum() < 0.01 * moving.sum()
    stats = sim.stats_dict()
    assert stats["cluster_joins_refused"] == 0
    assert stats["cluster_steps_cut"] < 0.05 * stats["cluster_steps"]
    assert sim.momentum_budget()["unaccounted_relative"] < 1e-9


def large_bed_at_t32():
    """The paper's 1.00 x 0.10 m bed at the crowded frame of
    tests/data/paper_mixed_large_t3.2.npz, classified."""
    case = load_case(CONFIGS / "paper_mixed_large.yaml")
    a = np.load(DATA / "paper_mixed_large_t3.2.npz")
    grains = Grains(pos=a["pos"], vel=a["vel"], diameter=a["diameter"], fixed=a["fixed"])
    sim = Simulation(case, grains, make_forcing(case), median_by_volume(a["diameter"]))
    sim.classify()
    return sim


def test_a_large_clusters_wake_lists_and_pairs_are_those_of_the_direct_searches():
    # The largest cluster of the large bed's crowd gathered into work arrays
    # whose pool of wake candidates holds 64 entries, far fewer than its
    # members need: the pool must grow, and every member's slice of it must
    # hold what the search of that one grain finds (makers first, burying
    # grains at the end). Its pairs of members, found through the cell grid,
    # must be those of the test of every pair, in the same order
    sim = large_bed_at_t32()
    g, prm = sim.grains, sim.prm
    n = len(sim.radius)
    grid = sim.filled_grid()
    slack = step_slack(g, prm)
    cl = np.zeros((5, n), dtype=np.int64)
    find_clusters(g, grid, prm, slack, np.empty(n, dtype=np.int64), cl, np.zeros_like(sim.stats))
    roots = np.flatnonzero(cl[ROOT] == np.arange(n))
    root = int(roots[np.argmax(cl[SIZE, roots])])
    scr = scratch_for(g, sim.flow.zeta.shape[0], prm.tol)
    pool = 64
    clu = make_cluster(n, prm)._replace(wc=np.zeros(pool, dtype=np.int64))
    w = World(g, sim.verdicts, grid, sim.flow, prm, scr, sim.ledger, slack, sim.step,
              np.zeros(n, dtype=np.bool_), np.full((n, 2), -1.0), cl, clu)
    c, nm, npairs = _gather(root, sim.time, w)
    assert nm == cl[SIZE, root] > max(1024, GRID_PAIRS)
    assert c.woff[nm] > pool and c.wc.shape[0] >= c.woff[nm]
    gmag = math.hypot(prm.gx, prm.gz)
    for m in range(nm):
        i = c.m[m]
        margin = np.linalg.norm(c.v0[m]) * prm.dt + 10.0 * gmag * prm.dt**2 + slack
        nwc = wake_list(i, c.x0[m], sim.radius[i], margin, g, grid, prm, scr)
        nb = scr.wc[-1]
        own = c.wc[c.woff[m]:c.woff[m + 1]]
        assert c.nwc[m] == nwc
        assert len(own) == nwc + nb + 1 and own[-1] == nb
        assert np.array_equal(own[:nwc], scr.wc[:nwc])
        assert np.array_equal(own[nwc:-1], scr.wc[len(scr.wc) - 1 - nb:-1])
    assert np.sum(c.nwc[:nm]) > 10 * nm  # members shaded by many grains
    by_grid = (c.pa[:npairs].copy(), c.pb[:npairs].copy())
    assert npairs > nm
    assert _member_pairs(c, nm, w, False) == npairs
    assert np.array_equal(c.pa[:npairs], by_grid[0])
    assert np.array_equal(c.pb[:npairs], by_grid[1])
