"""The step loop: every grain through each step, in index order (the paper's
algorithm, Fig. 6), and the classification of the grains at t = 0.

Grains are visited in index order and each is advanced over ``dt`` with the
others where they are (those visited earlier already at ``t + dt``); a
grain that hits a moving grain not yet visited, and would run on into where
it stands, waits while that grain takes its step (:func:`sweep_from`). A
resting grain is looked at (:func:`bedsim.core.step.rest.rest_step`); one
that starts to move, and every moving grain, is advanced by the event loop
of :func:`bedsim.core.step.grain.advance`. ``engine.direct: true``
re-evaluates every resting grain at every step instead of trusting cached
verdicts.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.contacts import is_locked
from bedsim.core.jit import cycles, jit
from bedsim.core.neighbours import fill
from bedsim.core.records import World
from bedsim.core.state import FREE, LOCKED, NONE, RESTING, STALE
from bedsim.core.step.buffers import BUFFER_OVERFLOW, GRID_OVERFLOW, OK, scratch_for
from bedsim.core.step.cluster import ROOT, advance_cluster, find_clusters, in_cluster, make_cluster
from bedsim.core.step.diagnostics import (
    PHASE_GRID,
    PHASE_MOVING,
    PHASE_REST,
    STAT_MOVING_STEPS,
    STAT_STEPS,
)
from bedsim.core.step.forces import grain_force, local_velocity, wake_list
from bedsim.core.step.grain import advance
from bedsim.core.step.rest import begin_motion, evaluate_rest, rest_step
from bedsim.core.step.supports import resting_contacts, select_supports, set_supports


@jit
def step_slack(g, prm):
    """How far [m] any grain can move in one step (for stale cell lists)."""
    vmax = 0.0
    vel = g.vel
    for i in range(g.state.shape[0]):
        if g.state[i] < RESTING and not g.fixed[i]:
            v = vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2
            if v > vmax:
                vmax = v
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    return 3.0 * math.sqrt(vmax) * prm.dt + 20.0 * gmag * prm.dt * prm.dt + prm.tol


@jit
def step_grain(i, t, w):
    """Grain ``i`` through the step that begins at ``t`` [s], or, if it was
    suspended, through the rest of it. Returns the moving grain to advance
    before ``i`` goes on (:func:`bedsim.core.step.grain.advance`) or ``NONE``."""
    stats = w.ledger.stats
    t_from, h = w.resume[i, 0], w.resume[i, 1]
    if h < 0.0:  # not suspended: the whole step
        t_from, h = t, w.prm.dt
        if w.grains.state[i] < RESTING and in_cluster(i, w):
            c0 = cycles()
            advance_cluster(w.cl[ROOT, i], t, w)
            stats[PHASE_MOVING] += cycles() - c0
            return NONE
        if w.grains.state[i] >= RESTING:
            c0 = cycles()
            starts = rest_step(i, t, w.grains, w.verdicts, w.grid, w.flow, w.prm, w.slack,
                               w.scr, stats, w.step)
            stats[PHASE_REST] += cycles() - c0
            if not starts:
                return NONE
        # counted here, once per fresh step: a suspended grain that resumes
        # (even at the step's start, after a wait at zero time) is the same step
        stats[STAT_MOVING_STEPS] += 1
    c0 = cycles()
    j = advance(i, t, t_from, h, w)
    stats[PHASE_MOVING] += cycles() - c0
    return j


@jit
def rest_pass(t, w):
    """With clusters: every resting grain looked at where the step begins,
    before any grain moves, so that a grain that starts to move joins the
    cluster of the moving grains it touches instead of meeting them from
    outside (docs/engine.md, "Clusters of touching moving grains"). Those
    that stay at rest are done for the step."""
    g, stats = w.grains, w.ledger.stats
    for i in range(g.state.shape[0]):
        if g.fixed[i] or g.state[i] < RESTING:
            continue
        c0 = cycles()
        starts = rest_step(i, t, g, w.verdicts, w.grid, w.flow, w.prm, w.slack, w.scr, stats,
                           w.step)
        stats[PHASE_REST] += cycles() - c0
        if w.scr.fault[0] != 0:
            return
        if not starts:
            w.done[i] = True


@jit
def sweep_from(i, t, w, stack):
    """Grain ``i`` through the step that begins at ``t`` [s], and, first, every
    moving grain it hits that would otherwise stand where it is for the rest
    of ``i``'s motion (they are advanced while ``i`` waits at the contact;
    ``stack`` (N,) int64 holds the waiting grains)."""
    stack[0] = i
    top = 1
    w.done[i] = True
    while top > 0:
        a = stack[top - 1]
        j = step_grain(a, t, w)
        if w.scr.fault[0] != 0:
            return
        if j == NONE:
            w.resume[a, 1] = -1.0
            top -= 1
            continue
        w.done[j] = True
        stack[top] = j
        top += 1


@jit
def run_steps(nsteps, step0, g, ver, grid, flow, prm, led):
    """Advance ``nsteps`` steps from step number ``step0`` (t = step0 dt).
    Returns ``(steps_done, code, fault)``; code ``GRID_OVERFLOW`` asks the
    driver for a taller cell grid before going on; ``BUFFER_OVERFLOW`` ends
    the step where it was, with ``fault`` (2,) the buffer and grain."""
    scr = scratch_for(g, flow.zeta.shape[0], prm.tol)
    n = g.pos.shape[0]
    stack = np.empty(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    resume = np.full((n, 2), -1.0)
    cl = np.zeros((5, n), dtype=np.int64)
    clu = make_cluster(n, prm)
    for s in range(nsteps):
        t = (step0 + s) * prm.dt
        c0 = cycles()
        if fill(g.pos, n, grid.head, grid.nxt, grid.dims, grid.sizes) >= 0:
            return s, GRID_OVERFLOW, scr.fault
        done[:] = False
        slack = step_slack(g, prm)
        w = World(g, ver, grid, flow, prm, scr, led, slack, step0 + s, done, resume, cl, clu)
        if prm.cluster:
            rest_pass(t, w)
            if scr.fault[0] != 0:
                return s, BUFFER_OVERFLOW, scr.fault
            slack = step_slack(g, prm)  # the grains that started move too
            find_clusters(g, grid, prm, slack, scr.cand, cl, led.stats)
            w = World(g, ver, grid, flow, prm, scr, led, slack, step0 + s, done, resume, cl, clu)
        led.stats[PHASE_GRID] += cycles() - c0
        for i in range(n):
            if g.fixed[i] or done[i]:
                continue
            sweep_from(i, t, w, stack)
            if scr.fault[0] != 0:
                return s, BUFFER_OVERFLOW, scr.fault
        led.stats[STAT_STEPS] += 1
    return nsteps, OK, scr.fault


@jit
def classify_initial(t, g, ver, grid, flow, prm, led, step):
    """States at t = 0 without moving anything: grains with a velocity are
    moving (on the supports they touch), the rest are tested as resting
    grains (and start moving if their contacts cannot hold them). Returns
    ``(code, fault)`` as :func:`run_steps` does."""
    scr = scratch_for(g, flow.zeta.shape[0], prm.tol)
    stats = led.stats
    n = g.pos.shape[0]
    vel = g.vel
    for i in range(n):
        g.sup[i, 0] = NONE
        g.sup[i, 1] = NONE
        moving = vel[i, 0] != 0.0 or vel[i, 1] != 0.0 or vel[i, 2] != 0.0
        g.state[i] = FREE if (moving and not g.fixed[i]) else RESTING
        ver.valid[i] = STALE
    if fill(g.pos, n, grid.head, grid.nxt, grid.dims, grid.sizes) >= 0:
        return GRID_OVERFLOW, scr.fault
    slack = prm.tol
    force = np.empty(3)
    best = np.empty(2, dtype=np.int64)
    for i in range(n):
        if g.fixed[i]:
            kt = resting_contacts(i, g.pos[i], g.radius[i], g, grid, prm, slack, scr)
            if kt < 0:
                return BUFFER_OVERFLOW, scr.fault
            g.state[i] = LOCKED if is_locked(scr.nrm, kt) else RESTING
            continue
        if g.state[i] >= RESTING:
            holds, kt = evaluate_rest(i, t, g, ver, grid, flow, prm, slack, scr, stats, step)
            if not holds and kt >= 0:
                u = local_velocity(g.pos[i], t, flow.useries, prm)
                begin_motion(i, u, kt, g, ver, grid, flow, prm, slack, scr, stats)
            if scr.fault[0] != 0:
                return BUFFER_OVERFLOW, scr.fault
            continue
        kt = resting_contacts(i, g.pos[i], g.radius[i], g, grid, prm, slack, scr)
        if kt < 0:
            return BUFFER_OVERFLOW, scr.fault
        nwc = 0
        if prm.drag_on and prm.wake_on:
            nwc = wake_list(i, g.pos[i], g.radius[i], slack, g, grid, prm, scr)
            if scr.fault[0] != 0:
                return BUFFER_OVERFLOW, scr.fault
        grain_force(i, g.pos[i], vel[i], t, nwc, g, flow, prm, scr, force)
        nsel, _amb = select_supports(i, force, vel[i], kt, g.vol, prm, scr, best)
        set_supports(i, g, scr.idx, best, nsel)
    return OK, scr.fault
