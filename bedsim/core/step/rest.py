"""Resting grains: the verdict, its cached thresholds, the start of motion
and coming to rest (docs/engine.md, "Rest and the start of motion" and
"Shortcuts").

A resting grain stays while non-negative normal forces from its contacts can
balance drag plus weight. While none of its contacts or wake makers moves,
that verdict is an interval ``u_lo <= u <= u_hi`` of the local velocity,
computed once; locked grains need nothing.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.contacts import CONE_TOL, is_locked, nnls
from bedsim.core.geometry import separation
from bedsim.core.jit import jit
from bedsim.core.motion import support_normal
from bedsim.core.state import CACHED, FLOOR, LOCKED, NONE, RESTING, STALE, UNCACHED, WAKE
from bedsim.core.step.diagnostics import (
    STAT_AMBIGUOUS,
    STAT_REST_EVALS,
    STAT_STARTS,
    STAT_STOPS,
    STAT_THRESHOLDS,
)
from bedsim.core.step.forces import drag_and_weight, grain_force, local_velocity, wake_list
from bedsim.core.step.invalidate import TOUCH_TOL_SCALE, neighbours_changed
from bedsim.core.step.supports import resting_contacts, select_supports, set_supports
from bedsim.core.wake import slice_wake


@jit
def load_is_balanced(force, nrm, k, lam):
    """Can non-negative normal forces from the ``k`` contacts (normals
    ``nrm``) balance ``force`` [N]?"""
    f = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    if f == 0.0:
        return True
    b = np.empty(3)
    for q in range(3):
        b[q] = -force[q] / f
    return nnls(nrm, k, b, lam) < CONE_TOL


CLOSE_SWEEPS = 40
"""Sweeps of :func:`close_gaps` at most."""


@jit
def close_gaps(x, r, idx, lam, k, most, g, prm, nrm):
    """Move a grain of radius ``r`` [m] at ``x`` (3,) [m], in place, onto
    those of its ``k`` contacts ``idx`` whose normal force ``lam`` is
    positive, closing their surface gaps to the contact tolerance, and out
    of any of the others it would enter: sweeps of projections onto each
    bearing contact's surface in turn (each the shortest move that closes
    that gap), and onto the surface of each other contact it overlaps,
    which converge to a position that touches the first and enters none of
    the others. ``nrm`` (at least 1, 3) is work space. Returns False if they
    did not converge, or the move would exceed ``most`` [m]."""
    x0, x1, x2 = x[0], x[1], x[2]
    for _sweep in range(CLOSE_SWEEPS):
        worst = 0.0
        for s in range(k):
            gap, _dinv = support_normal(x, r, idx[s], g.pos, g.radius, prm.length, prm.width,
                                        nrm, 0)
            if lam[s] <= 0.0:
                gap = min(gap, 0.0)
            worst = max(worst, abs(gap))
            for q in range(3):
                x[q] -= gap * nrm[0, q]
        if worst < prm.tol:
            moved = math.sqrt((x[0] - x0) ** 2 + (x[1] - x1) ** 2 + (x[2] - x2) ** 2)
            return moved <= most
    return False


@jit
def rest_force(i, u, g, flow, prm, fac, mk, force):
    """Force on resting grain ``i`` [N] at local velocity ``u`` [m/s], given
    its slice factors: the drag of the shaded slices plus the weight."""
    drag_and_weight(i, u, np.zeros(3), g.pos[i, 2], fac, mk, g, flow, prm, force)


@jit
def rest_holds(i, u, g, flow, prm, fac, mk, nrm, k, lam):
    """The resting verdict at local velocity ``u`` [m/s]: True if the ``k``
    contacts hold grain ``i``."""
    force = np.empty(3)
    rest_force(i, u, g, flow, prm, fac, mk, force)
    return load_is_balanced(force, nrm, k, lam)


@jit
def _edge(i, u0, direction, g, flow, prm, fac, mk, nrm, k, lam):
    """Last velocity [m/s] from ``u0`` (where the contacts hold) in
    ``direction`` (+1 or -1) at which they still hold; +-inf if always."""
    step = max(0.05, 0.1 * abs(u0))
    good = u0
    bad = np.inf
    while step < 1e4:
        trial = good + direction * step
        if rest_holds(i, trial, g, flow, prm, fac, mk, nrm, k, lam):
            good = trial
            step *= 2.0
        else:
            bad = trial
            break
    if bad == np.inf:
        return direction * np.inf
    for _it in range(200):
        mid = 0.5 * (good + bad)
        if mid == good or mid == bad:
            break
        if abs(bad - good) <= 1e-12 * max(1.0, abs(good)):
            break
        if rest_holds(i, mid, g, flow, prm, fac, mk, nrm, k, lam):
            good = mid
        else:
            bad = mid
    return good


@jit
def recall_contacts(i, x, r, g, prm, looked, scr):
    """The contacts resting grain ``i`` (centre ``x``, radius ``r``) had when
    last looked at (``looked[i]``), into ``scr`` with their normals and
    ``1/(r + r_j)`` computed as :func:`resting_contacts` does; returns their
    number."""
    idx, nrm, dinv = scr.idx, scr.nrm, scr.dinv
    k = looked[i, 1]
    for p in range(k):
        j = looked[i, 2 + p]
        idx[p] = j
        if j == FLOOR:
            nrm[p, 0] = 0.0
            nrm[p, 1] = 0.0
            nrm[p, 2] = 1.0
            dinv[p] = 0.0
            continue
        dx, dy, dz = separation(x, g.pos, j, prm.length, prm.width)
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        nrm[p, 0] = dx / dist
        nrm[p, 1] = dy / dist
        nrm[p, 2] = dz / dist
        dinv[p] = 1.0 / (r + g.radius[j])
    return k


@jit
def _shading(i, x, r, g, ver, grid, flow, prm, slack, scr):
    """Slice factors of resting grain ``i`` into ``scr`` and its cached
    makers and ratios into ``ver``. Returns 1 if a wake maker moves, 0 if
    none does, -1 on a candidate overflow (reported in ``scr.fault``)."""
    ns = flow.zeta.shape[0]
    moving_maker = 0
    if prm.drag_on and prm.wake_on:
        nwc = wake_list(i, x, r, slack, g, grid, prm, scr)
        if scr.fault[0] != 0:
            return -1
        slice_wake(x, r, scr.wc, nwc, g.pos, g.radius, flow.zeta, prm, scr.fac, scr.mk, scr.rt)
        for s in range(ns):
            ver.makers[i, s] = scr.mk[s]
            ver.ratios[i, s] = scr.rt[s]
            if scr.mk[s] >= 0 and g.state[scr.mk[s]] < RESTING and not g.fixed[scr.mk[s]]:
                moving_maker = 1
    else:
        for s in range(ns):
            scr.mk[s] = -1
            scr.fac[s] = 1.0
            ver.makers[i, s] = -1
            ver.ratios[i, s] = np.inf
    return moving_maker


@jit
def evaluate_rest(i, t, g, ver, grid, flow, prm, slack, scr, stats, step):
    """Classify resting grain ``i`` afresh at time ``t`` [s]: LOCKED or
    RESTING; refresh its cached verdict (thresholds when every wake maker
    rests). Returns ``(holds, k)``: whether its contacts hold it now and how
    many contacts it has (-1 on overflow); the contacts stay in ``scr``.
    ``step`` is the current step number; ``ver.looked`` records when each
    grain was last evaluated and the contacts it had; a grain whose shading
    alone changed since (``WAKE``) keeps those contacts and its locked test."""
    stats[STAT_REST_EVALS] += 1
    valid, looked = ver.valid, ver.looked
    x = g.pos[i]
    r = g.radius[i]
    recalled = valid[i] == WAKE and not prm.direct
    if recalled:
        k = recall_contacts(i, x, r, g, prm, looked, scr)
        if g.state[i] == LOCKED:
            valid[i] = CACHED
            return True, k
    else:
        k = resting_contacts(i, x, r, g, grid, prm, slack, scr, True)
        if k < 0:
            return True, -1
        looked[i, 1] = k
        for p in range(k):
            looked[i, 2 + p] = scr.idx[p]
    # a slowly moving neighbour carries it: the verdict holds for this step only
    carried = False
    for p in range(k):
        j = scr.idx[p]
        if j != FLOOR and g.state[j] < RESTING and not g.fixed[j]:
            carried = True
    lam = np.empty(scr.idx.shape[0])
    if not recalled and is_locked(scr.nrm, k):  # (a recalled grain kept its state 4)
        g.state[i] = LOCKED
        valid[i] = UNCACHED if carried else CACHED
        return True, k
    g.state[i] = RESTING
    moving_maker = _shading(i, x, r, g, ver, grid, flow, prm, slack, scr)
    if moving_maker < 0:
        return True, -1
    u = local_velocity(x, t, flow.useries, prm)
    holds = rest_holds(i, u, g, flow, prm, scr.fac, scr.mk, scr.nrm, k, lam)
    # Thresholds cost some hundred verdicts; a grain looked at in the
    # previous step and disturbed again since (a neighbour keeps moving) is
    # cheaper looked at again than cached.
    recent = step - looked[i, 0] <= 1 and (valid[i] == STALE or valid[i] == WAKE)
    looked[i, 0] = step
    if prm.direct or moving_maker == 1 or carried or not holds or recent:
        valid[i] = UNCACHED
    else:
        stats[STAT_THRESHOLDS] += 1
        ver.u_hi[i] = _edge(i, u, 1.0, g, flow, prm, scr.fac, scr.mk, scr.nrm, k, lam)
        ver.u_lo[i] = _edge(i, u, -1.0, g, flow, prm, scr.fac, scr.mk, scr.nrm, k, lam)
        valid[i] = CACHED
    return holds, k


@jit
def begin_motion(i, u, kt, g, ver, grid, flow, prm, slack, scr, stats):
    """Resting grain ``i`` whose contacts no longer hold it (at local velocity
    ``u`` [m/s]) begins to move from rest on the supports
    :func:`select_supports` picks; the ``kt`` contacts and slice factors are
    those :func:`evaluate_rest` left in ``scr``."""
    force = np.empty(3)
    rest_force(i, u, g, flow, prm, scr.fac, scr.mk, force)
    best = np.empty(2, dtype=np.int64)
    zero = np.zeros(3)
    n, amb = select_supports(i, force, zero, kt, g.vol, prm, scr, best)
    if amb:
        stats[STAT_AMBIGUOUS] += 1
    set_supports(i, g, scr.idx, best, n)
    for q in range(3):
        g.vel[i, q] = 0.0
    ver.valid[i] = STALE
    stats[STAT_STARTS] += 1
    neighbours_changed(i, g, grid, flow.zeta, prm, slack, ver, scr.cand)


@jit
def come_to_rest(i, k, g, ver, grid, flow, prm, slack, scr, stats):
    """Grain ``i`` stops: velocity zero, LOCKED or RESTING from its ``k``
    contacts (normals in ``scr.nrm``)."""
    for q in range(3):
        g.vel[i, q] = 0.0
    g.sup[i, 0] = NONE
    g.sup[i, 1] = NONE
    g.state[i] = LOCKED if is_locked(scr.nrm, k) else RESTING
    ver.valid[i] = STALE
    stats[STAT_STOPS] += 1
    neighbours_changed(i, g, grid, flow.zeta, prm, slack, ver, scr.cand)


@jit
def rest_load(i, t, g, grid, flow, prm, slack, scr, force):
    """The load on slow grain ``i`` where it is, at zero velocity at ``t``
    [s]: the drag of its shaded slices plus its weight, into ``force`` (3,)
    [N]."""
    nwc = 0
    if prm.drag_on and prm.wake_on:
        nwc = wake_list(i, g.pos[i], g.radius[i], slack, g, grid, prm, scr)
    load_at(i, g.pos[i], t, nwc, g, flow, prm, scr, force)


@jit
def load_at(i, x, t, nwc, g, flow, prm, scr, force):
    """The load on slow grain ``i`` at ``x`` (3,) [m] at zero velocity at
    ``t`` [s], its wake from the ``nwc`` candidates in ``scr.wc``: the drag
    of its shaded slices plus its weight, into ``force`` (3,) [N]."""
    grain_force(i, x, np.zeros(3), t, nwc, g, flow, prm, scr, force)


@jit
def balanced_contacts(i, scale, force, g, grid, prm, slack, scr):
    """The contacts of slow grain ``i`` where it is, at gaps below ``scale``
    contact tolerances (slow neighbours included), if non-negative normal
    forces from them can balance its load ``force`` [N] (the resting
    verdict's cone test): their number, with the contacts in ``scr.idx``,
    their normals in ``scr.nrm`` and normal forces in ``scr.lam``; else 0."""
    kt = resting_contacts(i, g.pos[i], g.radius[i], g, grid, prm, slack, scr, True, scale)
    if kt <= 0 or not load_is_balanced(force, scr.nrm, kt, scr.lam):
        return 0
    return kt


@jit
def rests_under(i, force, g, ver, grid, flow, prm, slack, scr, stats):
    """Slow grain ``i`` under load ``force`` [N] comes to rest where it is if
    its contacts hold it. Contacts within TOUCH_TOL_SCALE tolerances count:
    a located impact can leave a gap just over one (a slow approach), and a
    jammed grain must still find it."""
    kt = balanced_contacts(i, TOUCH_TOL_SCALE, force, g, grid, prm, slack, scr)
    if kt == 0:
        return False
    come_to_rest(i, kt, g, ver, grid, flow, prm, slack, scr, stats)
    return True


@jit
def try_rest(i, t, g, ver, grid, flow, prm, slack, scr, stats):
    """A slow grain comes to rest where it is if its contacts (slow
    neighbours included) can balance its load at zero velocity at ``t``
    [s] (:func:`rests_under`)."""
    rest_load(i, t, g, grid, flow, prm, slack, scr, scr.rest[0])
    return rests_under(i, scr.rest[0], g, ver, grid, flow, prm, slack, scr, stats)


@jit
def rest_step(i, t, g, ver, grid, flow, prm, slack, scr, stats, step):
    """Resting grain ``i`` at the step that begins at ``t`` [s]: True if it
    begins to move (then it is already on its supports, to be advanced)."""
    if ver.valid[i] == CACHED and not prm.direct:
        if g.state[i] == LOCKED:
            return False
        u = local_velocity(g.pos[i], t, flow.useries, prm)
        if ver.u_lo[i] <= u <= ver.u_hi[i]:
            return False
    holds, kt = evaluate_rest(i, t, g, ver, grid, flow, prm, slack, scr, stats, step)
    if holds or kt < 0:
        return False
    u = local_velocity(g.pos[i], t, flow.useries, prm)
    begin_motion(i, u, kt, g, ver, grid, flow, prm, slack, scr, stats)
    return True
