"""Diagnostics of the step: event counters, phase cycle counters, and the
hiding sample of output frames (Eq. 4 and Fig. 10 of the paper).

Counters live in ``Ledger.stats`` (int64): the event counters ``STAT_*``
(deterministic, written to run files), then the phase cycle counters
``PHASE_*`` (machine-dependent: for benchmark reports only).
"""

from __future__ import annotations

import numpy as np

from bedsim.core.geometry import min_image, moved
from bedsim.core.jit import jit
from bedsim.core.neighbours import fill, gather
from bedsim.core.state import RESTING
from bedsim.core.step.buffers import BUFFER_OVERFLOW, GRID_OVERFLOW, OK, scratch_for
from bedsim.core.step.forces import local_velocity, wake_factors, wake_list
from bedsim.core.wake import drag_force, fully_buried

(STAT_STEPS, STAT_STARTS, STAT_STOPS, STAT_REBOUNDS, STAT_DAMPED, STAT_BINARY,
 STAT_REFUSED, STAT_LOSSES, STAT_AMBIGUOUS, STAT_EVENT_CAP, STAT_REST_EVALS,
 STAT_THRESHOLDS, STAT_MOVING_STEPS, STAT_DEGENERATE, STAT_JAMS, STAT_WAITS,
 STAT_CUT, STAT_BINARY_START, STAT_CLUSTER_STEPS, STAT_CLUSTER_MEMBERS, STAT_CLUSTER_CUTS,
 STAT_CLUSTER_CAP, STAT_CLUSTER_PAIRS_DROPPED, STAT_CLUSTER_LEGS, STAT_CLUSTER_LOCKED,
 STAT_REFUSED_STANDING, STAT_REST_ON_HELD, STAT_CLUSTER_JOINS_REFUSED,
 N_STATS) = range(29)

STAT_NAMES = ("steps", "starts", "stops", "rebounds", "damped_impacts", "binary_impacts",
              "refused_steps", "contact_losses", "ambiguous_contact_sets", "event_cap_hits",
              "rest_evaluations", "threshold_computations", "moving_grain_steps",
              "degenerate_support_sets", "jams", "waits_for_partner", "steps_cut_at_impacts",
              "binary_at_leg_start", "cluster_steps", "cluster_member_steps",
              "cluster_steps_cut", "cluster_event_cap_hits", "cluster_pairs_dropped",
              "cluster_legs", "cluster_locked_overlaps", "refusals_met_standing",
              "cluster_rests_on_held", "cluster_joins_refused")

# Cycle counters of the engine's phases, in the same array after the event
# counters. They are for the benchmark report only (bedsim.core.jit.cycles)
# and never reach an output file, which must not depend on the machine.
(PHASE_GRID, PHASE_REST, PHASE_MOVING, PHASE_WAKE, PHASE_SUPPORTS, PHASE_INTEGRATE,
 PHASE_COLLIDE, PHASE_IMPACT, PHASE_STEP_END, PHASE_SETTLE,
 N_COUNTERS) = range(N_STATS, N_STATS + 11)
PHASE_NAMES = ("cell list and slack", "resting grains (verdicts, thresholds, starts)",
               "moving grains (all of advance)", "  wake search", "  support selection",
               "  integration (RK4, projection, contact loss)", "  collision search",
               "  impacts (exact contact state, response, new contacts)",
               "  a cluster's step end (bed impacts, pairs apart, their impulses)",
               "  coming to rest and cache invalidation at the step's ends")


@jit
def _unburied_around(g, old, was_static, grid, prm, cand, dirty):
    """Flag in ``dirty`` the grains whose burial may have changed since the
    grains were at ``old`` with ``was_static`` (resting or fixed) flags: those
    that moved, and those below a grain that started or stopped, or moved
    while resting (their centres within ``r_i + r_j`` of where it was or is,
    horizontally: a face point lies within ``r_i`` of its grain's centre;
    moving grains bury nothing). Returns False if a search overflowed (then
    all are dirty)."""
    pos, radius = g.pos, g.radius
    n = pos.shape[0]
    for j in range(n):
        static = g.state[j] >= RESTING or g.fixed[j]
        if not moved(pos, old, j) and static == was_static[j]:
            continue
        dirty[j] = True
        if not static and not was_static[j]:
            continue  # moving then and now: it buried nothing either time
        reach = radius[j] + prm.r_max
        for where in (pos[j], old[j]):
            m = gather(where[0], where[1], reach, 0.0, where[2] + reach, grid.head, grid.nxt,
                       grid.dims, grid.sizes, cand)
            if m < 0:
                return False
            for p in range(m):
                i = cand[p]
                dx = min_image(pos[i, 0] - where[0], prm.length)
                dy = min_image(pos[i, 1] - where[1], prm.width)
                if dx * dx + dy * dy < (radius[i] + radius[j]) ** 2:
                    dirty[i] = True  # a face point of i can lie below j's disc
    return True


@jit
def sample_hiding(t, g, grid, flow, prm, ur2_sum, u02_sum, old, was_static, buried):
    """Add each grain's ``U_r^2`` (Eq. 4 over its slices, wake included) and
    ``U_0^2 = u(x, t)^2`` to the running sums ``ur2_sum``, ``u02_sum`` (N,)
    [m2/s2] at time ``t`` [s].

    ``buried`` (N,) bool: whether each grain was wholly buried (``U_r^2 =
    0``) at the last sample, when the grains were at ``old`` (N, 3) [m] with
    ``was_static`` (N,) bool flags (caller-owned, updated here; all
    ``buried`` False for a first sample). A grain stays wholly buried while
    neither it nor any grain that can lie above it moved, started or
    stopped, so only those are tested afresh. Returns ``(code, fault)`` as
    :func:`bedsim.core.step.loop.run_steps` does: ``GRID_OVERFLOW`` before
    anything is added (regrow the grid and sample again), ``BUFFER_OVERFLOW``
    part-way (an error)."""
    pos, radius = g.pos, g.radius
    n = pos.shape[0]
    scr = scratch_for(g, flow.zeta.shape[0], prm.tol)
    cand, wc = scr.cand, scr.wc
    force = np.empty(3)
    if fill(pos, n, grid.head, grid.nxt, grid.dims, grid.sizes) >= 0:
        return GRID_OVERFLOW, scr.fault
    dirty = np.zeros(n, dtype=np.bool_)
    # (no grain was wholly buried, e.g. at a first sample: nothing to keep)
    if buried.any() and not _unburied_around(g, old, was_static, grid, prm, cand, dirty):
        dirty[:] = True
    for i in range(n):
        u = local_velocity(pos[i], t, flow.useries, prm)
        u02_sum[i] += u * u
        if buried[i] and not dirty[i]:
            continue  # still wholly buried: U_r^2 = 0
        whole = False
        if prm.wake_on and prm.bury:
            whole = fully_buried(i, pos[i], radius[i], g, grid, flow.zeta, prm.r_max)
        buried[i] = whole
        if whole:
            continue  # every slice sees U_xr = 0: U_r^2 = 0
        nwc = 0
        if prm.wake_on:
            nwc = wake_list(i, pos[i], radius[i], 0.0, g, grid, prm, scr)
            if scr.fault[0] != 0:
                return BUFFER_OVERFLOW, scr.fault
        wake_factors(pos[i], radius[i], wc, nwc, g, flow, prm, scr.fac, scr.mk, scr.rt)
        ur2 = drag_force(u, g.vel[i], radius[i], g.pos[i, 2], scr.fac, scr.mk, g.vel,
                         flow.area, flow.zeta, prm, force)
        ur2_sum[i] += ur2
    for i in range(n):
        for q in range(3):
            old[i, q] = pos[i, q]
        was_static[i] = g.state[i] >= RESTING or g.fixed[i]
    return OK, scr.fault
