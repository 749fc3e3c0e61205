"""Wake shading and buried slices (bedsim.wake) against brute-force oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedsim.commands.tilt import surface_mask
from bedsim.core.wake import (
    buried_code,
    drag_force,
    fully_buried,
    is_buried,
    slice_wake,
    wake_candidates,
)

from .enginekit import MIXED_BED, particles, sim_from_case_text, sim_from_yaml

BED = MIXED_BED


def still_scene(length, *rows):
    """A scene of explicit grains under a steady 0.5 m/s in a box of this
    length [m] (width 0.05 m)."""
    return sim_from_yaml(
        f"domain: {{length: {length}, width: 0.05}}\n"
        "forcing: {kind: constant, mean: 0.5}\n"
        "time: {dt: 1.0e-4, duration: 0.01}\n"
        + particles(*rows))


def shading(sim, i):
    """Wake factors and maker codes of grain ``i`` from the engine's kernels."""
    g = sim.filled_grid()
    cand = np.empty(8192, dtype=np.int64)
    wc = np.empty(4096, dtype=np.int64)
    ns = len(sim.zeta)
    fac, mk, rt = np.empty(ns), np.empty(ns, dtype=np.int64), np.empty(ns)
    p = sim.prm
    n = wake_candidates(i, sim.pos[i], sim.radius[i], 0.0, sim.grains, g, p, cand, wc)
    assert n >= 0
    slice_wake(sim.pos[i], sim.radius[i], wc, n, sim.pos, sim.radius, sim.zeta, p, fac, mk, rt)
    return fac, mk


def oracle(sim, i):
    """Brute force over every grain: (buried, factor) per slice. A slice is
    buried when the vertical line up from its face point meets a resting or
    fixed grain; otherwise the smallest l_d / h_p over all grains wins."""
    p = sim.prm
    x, r = sim.pos[i], sim.radius[i]
    others = np.arange(len(sim.radius)) != i
    static = others & ((sim.state >= 4) | sim.fixed)
    buried, factor = [], []
    for zeta in sim.zeta:
        face = np.array([x[0] - r * math.sqrt(1 - zeta * zeta), x[1], x[2] + r * zeta])
        dx = face[0] - sim.pos[:, 0]
        dx -= p.length * np.round(dx / p.length)
        dy = face[1] - sim.pos[:, 1]
        dy -= p.width * np.round(dy / p.width)
        h2 = dx * dx + dy * dy
        rj2 = sim.radius**2
        above = static & (h2 < rj2) & (sim.pos[:, 2] + np.sqrt(np.maximum(rj2 - h2, 0)) > face[2])
        buried.append(bool(p.bury and above.any()))
        hw = np.sqrt(np.maximum(rj2 - dy * dy, 0.0))
        dz = sim.pos[:, 2] - face[2]
        ld = np.mod(face[0] - sim.pos[:, 0], p.length)
        meets = others & (dy * dy < rj2) & (np.abs(dz) < hw) & (ld > 0) & (ld <= p.wake_search)
        if not meets.any():
            factor.append(1.0)
            continue
        hp = dz + hw
        ratio = np.where(meets, ld / np.where(meets, hp, 1.0), np.inf)
        j = int(np.argmin(ratio))
        f = math.erf((ld[j] - p.wake_offset * hp[j]) / (5 * hp[j]))
        factor.append(min(1.0, max(0.0, f)))
    return np.array(buried), np.array(factor)


@pytest.mark.parametrize("mode", ["sheltered", "exposed"])
def test_wake_factors_and_buried_slices_match_brute_force(mode):
    sim = sim_from_case_text(BED, sets=[f"wake.buried={mode}"])
    # some grains set moving: moving grains shade but never bury
    sim.state[::7] = np.where(sim.fixed[::7], sim.state[::7], 1)
    rng = np.random.default_rng(3)
    n_buried = n_whole = 0
    for i in rng.choice(len(sim.radius), 120, replace=False):
        fac, mk = shading(sim, i)
        buried, factor = oracle(sim, i)
        got = np.array([is_buried(m) for m in mk])
        np.testing.assert_array_equal(got, buried)
        if mode == "sheltered":  # the hiding sample's shortcut for grains deep in the bed
            g = sim.filled_grid()
            whole = fully_buried(i, sim.pos[i], sim.radius[i], sim.grains, g, sim.zeta,
                                 sim.prm.r_max)
            assert whole == buried.all()
            n_whole += whole
        np.testing.assert_allclose(fac[~got], factor[~got], rtol=0, atol=1e-12)
        assert (fac[got] == 0.0).all()
        n_buried += got.sum()
    assert (n_buried > 100) == (mode == "sheltered")
    assert n_whole > 10 or mode == "exposed"


def test_a_grain_below_a_resting_grain_feels_no_flow():
    sim = still_scene(
        0.05,
        {"x": 0.02, "y": 0.02, "z": 0.0025, "diameter": 0.005, "fixed": "true"},
        {"x": 0.02, "y": 0.02, "z": 0.0075, "diameter": 0.005, "fixed": "true"})

    def drag_x():
        fac, mk = shading(sim, 0)
        force = np.empty(3)
        drag_force(0.5, np.zeros(3), sim.radius[0], sim.pos[0, 2], fac, mk, sim.vel, sim.area,
                   sim.zeta, sim.prm, force)
        return force[0]

    # the grain on top covers every face point of the one below it
    assert drag_x() == 0.0
    # a saltating grain above shelters nothing
    sim.fixed[1] = False
    sim.state[1] = 1
    assert drag_x() > 1e-4  # N: 0.5 m/s on a 5 mm sphere


@pytest.mark.slow
def test_the_flow_does_not_reach_inside_a_deep_bed():
    # Grains whose top lies below the lowest top of the surface grains: with
    # the wake law followed into the pores (`exposed`) a steady flow moves
    # some of them at once; sheltered, none moves in 0.05 s.
    moved_deep = {}
    for mode in ("exposed", "sheltered"):
        sim = sim_from_case_text(BED, sets=[f"wake.buried={mode}"])
        tops = sim.pos[:, 2] + sim.radius
        surface = surface_mask(sim.pos, sim.radius, sim.prm.length, sim.prm.width)
        deep = (tops < tops[surface].min()) & ~sim.fixed
        assert deep.sum() > 200
        moved = np.zeros(len(tops), dtype=bool)
        for _ in range(10):
            sim.advance(50)
            moved |= sim.state < 4
        assert moved.any()  # the surface moves in both
        moved_deep[mode] = int((moved & deep).sum())
    assert moved_deep["exposed"] >= 10
    assert moved_deep["sheltered"] == 0


def test_tied_wake_makers_go_to_the_smaller_index_whatever_their_order():
    # Grains 1 and 2 sit mirrored about the shaded grain's line (dy = +-1 mm),
    # so every slice has the same l_d / h_p from either; grains 3 and 4, as
    # mirrored, lie above the face points of the eight middle slices, which
    # either buries. The smaller index must win each tie, so the answer does
    # not depend on the order of the candidates.
    sim = still_scene(
        0.2,
        {"x": 0.10, "y": 0.025, "z": 0.0025, "diameter": 0.005, "fixed": "true"},
        {"x": 0.09, "y": 0.026, "z": 0.0025, "diameter": 0.005, "fixed": "true"},
        {"x": 0.09, "y": 0.024, "z": 0.0025, "diameter": 0.005, "fixed": "true"},
        {"x": 0.0975, "y": 0.0255, "z": 0.0065, "diameter": 0.002, "fixed": "true"},
        {"x": 0.0975, "y": 0.0245, "z": 0.0065, "diameter": 0.002, "fixed": "true"})
    p = sim.prm
    ns = len(sim.zeta)
    answers = []
    for order in ([1, 2], [2, 1]):
        for bury in ([3, 4], [4, 3]):
            wc = np.zeros(4096, dtype=np.int64)
            wc[:2] = order
            wc[-1] = 2
            wc[-2], wc[-3] = bury
            fac, mk, rt = np.empty(ns), np.empty(ns, dtype=np.int64), np.empty(ns)
            slice_wake(sim.pos[0], sim.radius[0], wc, 2, sim.pos, sim.radius, sim.zeta, p, fac,
                       mk, rt)
            answers.append(mk.copy())
    for mk in answers:
        np.testing.assert_array_equal(mk, answers[0])
    mk = answers[0]
    np.testing.assert_array_equal(mk, [1] + [buried_code(3)] * 8 + [1])


def test_hiding_sample_skipping_still_buried_grains_equals_a_full_sample():
    # The hiding sample tests a grain wholly buried at the last sample afresh
    # only if it, or a grain that can lie above it, moved, started or
    # stopped; the sums must equal those of samples that test every grain.
    text = BED.replace("mean: 0.7}", "mean: 0.9}")
    skip, full = sim_from_case_text(text), sim_from_case_text(text)
    for _ in range(8):
        for sim in (skip, full):
            sim.advance(40)
        full._hiding_memory[2][:] = False  # forget who was buried: test all
        skip.sample_hiding()
        full.sample_hiding()
    np.testing.assert_array_equal(skip.ur2_sum, full.ur2_sum)
    np.testing.assert_array_equal(skip.u02_sum, full.u02_sum)
    assert skip._hiding_memory[2].sum() > 200  # many grains were skipped as buried
    assert (skip.state < 4).sum() > 5 and skip.stats_dict()["stops"] > 0
