"""One moving grain through one step: the event loop (docs/engine.md,
"Events inside a step").

The step of a moving grain is a sequence of legs. Each leg integrates the
grain on fixed supports by RK4 (:mod:`~bedsim.core.step.integrate`), finds
where a support lets go and the first new contact on the way
(:mod:`~bedsim.core.step.events`), and handles whichever comes first
(:mod:`~bedsim.core.step.impacts`); the next leg starts there. A grain that
cannot be advanced consistently (a jam) stays where the step began, stopped.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.geometry import surface_gap
from bedsim.core.jit import cycles, jit
from bedsim.core.motion import support_normal
from bedsim.core.records import Motion
from bedsim.core.state import FLOOR, NONE, RESTING
from bedsim.core.step.buffers import OVERFLOW_CONTACTS, report_overflow
from bedsim.core.step.diagnostics import (
    PHASE_COLLIDE,
    PHASE_IMPACT,
    PHASE_INTEGRATE,
    PHASE_SETTLE,
    PHASE_SUPPORTS,
    PHASE_WAKE,
    STAT_AMBIGUOUS,
    STAT_CUT,
    STAT_DEGENERATE,
    STAT_EVENT_CAP,
    STAT_JAMS,
    STAT_LOSSES,
    STAT_REST_ON_HELD,
    STAT_WAITS,
)
from bedsim.core.step.events import deepens_overlap, earliest_collision, exact_contact, locate_loss
from bedsim.core.step.forces import grain_force, wake_list
from bedsim.core.step.impacts import CUT, JAMMED, MAX_PARTNERS, REBOUND, REFUSED, RESTS, impact
from bedsim.core.step.integrate import onto_supports, rk4, settle_on_supports
from bedsim.core.step.invalidate import TOUCH_TOL_SCALE, invalidate_around, invalidate_wake
from bedsim.core.step.momentum import SRC_FALLBACK, SRC_REST, add_into, book, clear
from bedsim.core.step.rest import (
    balanced_contacts,
    close_gaps,
    come_to_rest,
    rest_load,
    rests_under,
    try_rest,
)
from bedsim.core.step.supports import holds_value, resting_contacts, select_supports

MAX_EVENTS = 12
"""Events (contact changes, collisions) one grain may have in one step; a
grain that reaches it (a jam) stays where the step began, its velocity
zeroed (``STAT_EVENT_CAP`` counts these)."""


@jit
def wrap_and_count(i, x_start, g, prm, crossing):
    """Keep x in [0, L): count the grain's volume through x = L (+) or back
    (-) in ``crossing[0]`` [m3]; track the unwrapped x in ``g.xu``."""
    pos = g.pos
    g.xu[i] += pos[i, 0] - x_start
    if pos[i, 0] >= prm.length:
        pos[i, 0] -= prm.length
        crossing[0] += g.vol[i]
    elif pos[i, 0] < 0.0:
        pos[i, 0] += prm.length
        crossing[0] -= g.vol[i]
    if pos[i, 1] >= prm.width:
        pos[i, 1] -= prm.width
    elif pos[i, 1] < 0.0:
        pos[i, 1] += prm.width


@jit
def stop_in_place(i, cause, t, w):
    """A jammed grain stays where the step began, stopped: at rest there if
    its contacts hold it, else moving at zero speed (a contact of its
    resting neighbours from now on, so their verdicts are dropped). Counts
    the jam in ``stats[cause]`` (``STAT_JAMS`` or ``STAT_EVENT_CAP``)."""
    g = w.grains
    w.ledger.stats[cause] += 1
    # the step's own impulses (w.scr.pend) are dropped with its motion
    book(w.ledger.impulse, SRC_FALLBACK, -w.prm.rho_s * g.vol[i], g.vel[i])
    for q in range(3):
        g.vel[i, q] = 0.0
    if not try_rest(i, t, g, w.verdicts, w.grid, w.flow, w.prm, w.slack, w.scr, w.ledger.stats):
        invalidate_around(g.pos[i], g.radius[i], g, w.grid, w.prm, w.slack, w.verdicts.valid,
                          w.scr.cand)


@jit
def refresh_wake_list(i, x0, margin, nwc, wc_x, wc_margin, w):
    """The wake candidates of moving grain ``i`` at ``x0`` for a leg whose
    motion stays within ``margin`` [m]. The list of an earlier leg of this
    step (made at ``wc_x`` with margin ``wc_margin``; negative: none) serves
    while its box holds this leg's (other grains keep their places and
    states while this one moves). Returns ``(nwc, wc_margin)``."""
    prm = w.prm
    if not (prm.drag_on and prm.wake_on):
        return nwc, wc_margin
    moved = math.sqrt((x0[0] - wc_x[0]) ** 2 + (x0[1] - wc_x[1]) ** 2
                      + (x0[2] - wc_x[2]) ** 2) if wc_margin >= 0.0 else 0.0
    if wc_margin < 0.0 or moved + margin > wc_margin:
        nwc = wake_list(i, x0, w.grains.radius[i], margin, w.grains, w.grid, prm, w.scr)
        wc_margin = margin
        for q in range(3):
            wc_x[q] = x0[q]
    return nwc, wc_margin


@jit
def reselect(i, x0, v0, tt, nwc, partners, n_partners, forced, sups, force, best, w):
    """Choose the supports of moving grain ``i`` at (x0, v0) afresh among
    its resting contacts and the moving grains it hit in this step
    (``partners``), and project it onto them. ``forced`` (a grain or
    ``NONE``) must be among them. ``force`` (3,) and ``best`` (2,) are the
    event loop's work arrays. Returns their number, or -1 for a jam
    (the forced contact cannot carry it either)."""
    g, prm, scr = w.grains, w.prm, w.scr
    r = g.radius[i]
    kt = resting_contacts(i, x0, r, g, w.grid, prm, w.slack, scr)
    if kt < 0:
        kt = 0
    # resting grains just hit touch even if the located contact left a gap
    # a little over the tolerance (a slow approach)
    for p in range(n_partners):
        j = partners[p]
        if (not holds_value(scr.idx, kt, j)
                and surface_gap(x0, r, j, g.pos, g.radius, prm.length, prm.width)
                < TOUCH_TOL_SCALE * prm.tol):
            if kt >= scr.idx.shape[0]:
                report_overflow(scr, OVERFLOW_CONTACTS, i)
                break
            support_normal(x0, r, j, g.pos, g.radius, prm.length, prm.width, scr.nrm, kt)
            scr.idx[kt] = j
            scr.dinv[kt] = 1.0 / (r + g.radius[j])
            kt += 1
    grain_force(i, x0, v0, tt, nwc, g, w.flow, prm, scr, force)
    must = -1
    for q in range(kt):
        if forced != NONE and scr.idx[q] == forced:
            must = q
    n, amb = select_supports(i, force, v0, kt, g.vol, prm, scr, best, must)
    if amb:
        w.ledger.stats[STAT_AMBIGUOUS] += 1
        if must >= 0:
            return -1
    for s in range(n):
        sups[s] = scr.idx[best[s]]
    onto_supports(i, x0, v0, sups, n, g, prm, scr.nrm, scr.pend)
    return n


@jit
def current_supports(i, g, sups):
    """The supports of moving grain ``i`` into ``sups``: returns their number
    and whether they must be chosen afresh (a support started moving)."""
    k = g.state[i] - 1
    need_select = False
    for s in range(k):
        sups[s] = g.sup[i, s]
        if sups[s] != FLOOR and g.state[sups[s]] < RESTING and not g.fixed[sups[s]]:
            need_select = True
    return k, need_select


@jit
def write_back(i, x_start, x0, v0, sups, k, w):
    """Moving grain ``i`` at (x0, v0) on its ``k`` supports ``sups``: written
    back, its step's impulses booked, wrapped into the box."""
    g = w.grains
    for q in range(3):
        g.pos[i, q] = x0[q]
        g.vel[i, q] = v0[q]
    for s in range(2):
        g.sup[i, s] = sups[s] if s < k else NONE
    g.state[i] = 1 + k
    add_into(w.ledger.impulse, w.scr.pend)
    wrap_and_count(i, x_start, g, w.prm, w.ledger.crossing)


@jit
def finish_step(i, t, x_start, x0, v0, sups, k, w):
    """Moving grain ``i`` ends its step at (x0, v0) on supports ``sups``:
    written back, wrapped into the box, at rest if slow and held, and the
    cached verdicts around it dropped; or, if that end would leave it deeper
    in a neighbour than where it began, stopped where it began (a jam)."""
    g, prm = w.grains, w.prm
    if deepens_overlap(i, x0, g.pos[i], g, w.grid, prm, w.slack, w.scr.cand):
        # where the step began it overlapped nothing new
        stop_in_place(i, STAT_JAMS, t, w)
        return
    write_back(i, x_start, x0, v0, sups, k, w)
    settle_end(i, t, v0, w)


@jit
def settle_end(i, t, v0, w, held=0.0):
    """Moving grain ``i``, written back at the end of the step that began at
    ``t`` [s] with velocity ``v0``: at rest if slow and held, and the cached
    verdicts around it dropped. A cluster member passes the gap ``held``
    [m] at which its pairs are held (:func:`rest_on_held`)."""
    g, prm = w.grains, w.prm
    vmag = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
    if vmag < prm.rest_speed and rest_slow(i, t + prm.dt, held, w):
        book(w.ledger.impulse, SRC_REST, -prm.rho_s * g.vol[i], v0)
        return
    if vmag < prm.rest_speed:
        # slow grains can carry resting neighbours (resting_contacts)
        invalidate_around(g.pos[i], g.radius[i], g, w.grid, prm, w.slack, w.verdicts.valid,
                          w.scr.cand)
    invalidate_wake(i, g, w.grid, w.flow.zeta, prm, w.slack, w.verdicts, w.scr.cand)


@jit
def rest_slow(i, t, held, w):
    """Slow moving grain ``i`` comes to rest at time ``t`` [s] where it is if
    its contacts hold it (:func:`bedsim.core.step.rest.rests_under`), else,
    a cluster member (``held`` > 0), on the grains it is held on
    (:func:`rest_on_held`). Its load is computed once for both. Returns
    whether it rests."""
    g, scr = w.grains, w.scr
    rest_load(i, t, g, w.grid, w.flow, w.prm, w.slack, scr, scr.rest[0])
    if rests_under(i, scr.rest[0], g, w.verdicts, w.grid, w.flow, w.prm, w.slack, scr,
                   w.ledger.stats):
        return True
    return held > 0.0 and rest_on_held(i, t, held, scr.rest[0], w)


@jit
def rest_on_held(i, t, held, force, w):
    """Slow cluster member ``i``, under load ``force`` [N] where it is, comes
    to rest on the grains it is held on. A cluster holds a pair that presses
    at a surface gap below ``held`` [m] (the cluster gap) at that gap, so a
    member can be carried by contacts that :func:`rests_under`, within a few
    tolerances, does not see, and stand still in the moving state for good.
    If its contacts within ``held`` (slow grains included) balance its load
    at zero velocity, it is moved onto those that bear it
    (:func:`close_gaps`), and rests there at time ``t`` [s] if the move
    deepens no overlap, stays in the box, and its contacts there hold it
    (else it stays where it was). Returns whether it rests."""
    g, prm, scr = w.grains, w.prm, w.scr
    kt = balanced_contacts(i, held / prm.tol, force, g, w.grid, prm, w.slack, scr)
    if kt == 0:
        return False
    x = scr.rest[1]
    for q in range(3):
        x[q] = g.pos[i, q]
    if not close_gaps(x, g.radius[i], scr.idx, scr.lam, kt, held, g, prm, scr.rest[2:]):
        return False
    if not (0.0 <= x[0] < prm.length and 0.0 <= x[1] < prm.width):
        return False  # (never wrapped here: a move across the box's edge is left alone)
    if deepens_overlap(i, x, g.pos[i], g, w.grid, prm, w.slack, scr.cand):
        return False
    for q in range(3):  # the grain to the trial position, x to where it was
        x[q], g.pos[i, q] = g.pos[i, q], x[q]
    if try_rest(i, t, g, w.verdicts, w.grid, w.flow, prm, w.slack, scr, w.ledger.stats):
        g.xu[i] += g.pos[i, 0] - x[0]
        w.ledger.stats[STAT_REST_ON_HELD] += 1
        return True
    for q in range(3):
        g.pos[i, q] = x[q]
    return False


@jit
def integrate_leg(x0, v0, tt, h, ctx, x1, v1, xs, vs, lam):
    """One leg of at most ``h`` [s] from (x0, v0) at ``tt`` on the supports of
    ``ctx``: RK4, projected onto the supports, into (x1, v1), cut short where
    a support lets go. Returns the leg's length [s], or -1 for a degenerate
    support pair (nothing integrated)."""
    if not rk4(x0, v0, tt, h, ctx, x1, v1, lam, ctx.scr.imp[0]):
        return -1.0
    lmin = settle_on_supports(x1, v1, tt + h, ctx, lam, ctx.scr.imp[0])
    if ctx.k > 0 and lmin < 0.0:
        return locate_loss(x0, v0, tt, h, lmin, ctx, xs, vs, x1, v1, lam)
    return h


@jit
def blocked_again(s_col, j_col, last_zero, forced, vstart, prm):
    """The zero-time rules of a collision met at the very start of a leg
    (``s_col == 0``): the same contact blocking the motion again at once is
    a jam (for a grain slower than ``rest_speed`` only once it was already
    forced among the supports: then no support set carries it). Returns
    ``(jam, forced, last_zero)``: the contact the next supports must hold,
    and the contact met at zero time (``NONE`` if none)."""
    again = s_col == 0.0 and j_col == last_zero
    if again and (forced == j_col or vstart >= prm.rest_speed):
        return True, forced, last_zero
    if again:
        forced = j_col  # a slow grain: the next supports must hold it
    return False, forced, (j_col if s_col == 0.0 else NONE)


@jit
def ends_step(outcome, i, t, x_start, x0, v0, sups, k, kt, w):
    """Carry out an impact's outcome that ends grain ``i``'s step: refused
    (nothing written back), jammed (stopped where the step began), cut
    (written back at the impact, on its ``k`` supports ``sups``) or come
    to rest at ``x0`` (from ``v0``) on its ``kt`` contacts. Returns whether
    it ended."""
    if outcome == REFUSED:
        return True  # nothing was written back: the grain stays as it was
    if outcome == CUT:
        finish_step(i, t, x_start, x0, v0, sups, k, w)
        return True
    if outcome == JAMMED:
        stop_in_place(i, STAT_JAMS, t, w)
        return True
    if outcome == RESTS:
        g = w.grains
        g.pos[i, :] = x0
        add_into(w.ledger.impulse, w.scr.pend)
        book(w.ledger.impulse, SRC_REST, -w.prm.rho_s * g.vol[i], v0)
        wrap_and_count(i, x_start, g, w.prm, w.ledger.crossing)
        come_to_rest(i, kt, g, w.verdicts, w.grid, w.flow, w.prm, w.slack, w.scr,
                     w.ledger.stats)
        return True
    return False


@jit
def suspend(i, tt, h, x_start, x0, v0, sups, k, w):
    """Moving grain ``i`` has hit moving grain ``j`` that the sweep has not
    reached yet and would run on into where ``j`` stands: it waits at its
    contact state (x0, v0) at ``tt`` [s] on its ``k`` supports ``sups``
    (written back) while ``j`` takes its step, and then goes on for the
    ``h`` [s] it has left (``w.resume``)."""
    g = w.grains
    write_back(i, x_start, x0, v0, sups, k, w)
    invalidate_wake(i, g, w.grid, w.flow.zeta, w.prm, w.slack, w.verdicts, w.scr.cand)
    w.resume[i, 0] = tt
    w.resume[i, 1] = h


@jit
def advance(i, t, t_from, h_left, w):
    """Advance moving grain ``i`` from ``t_from`` [s] for ``h_left`` [s], to
    the end of the step that began at ``t``, handling every event inside it
    in time order. Returns the moving grain the sweep must advance before
    ``i`` goes on (``i`` suspended, :func:`suspend`), or ``NONE``."""
    g, prm, scr, stats = w.grains, w.prm, w.scr, w.ledger.stats
    r = g.radius[i]
    x0 = g.pos[i].copy()
    v0 = g.vel[i].copy()
    x_start = x0[0]
    vstart = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
    x1, v1, xs, vs = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    lam = np.empty(scr.idx.shape[0])
    sups = np.empty(2, dtype=np.int64)
    force = np.empty(3)
    best = np.empty(2, dtype=np.int64)
    k, need_select = current_supports(i, g, sups)
    h = h_left
    tt = t_from
    partners = np.empty(MAX_PARTNERS, dtype=np.int64)
    n_partners = 0
    last_zero = NONE
    forced = NONE
    zero_loss = False  # the last leg lost a support at its start
    clear(scr.pend)
    c0 = cycles()
    if vstart < prm.rest_speed:
        # a slow grain is a contact of its resting neighbours where it starts
        invalidate_around(x0, r, g, w.grid, prm, w.slack, w.verdicts.valid, scr.cand)
    stats[PHASE_SETTLE] += cycles() - c0
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    nwc = 0
    wc_x = np.empty(3)
    wc_margin = -1.0  # no candidate list yet
    for _ev in range(MAX_EVENTS):
        vmag = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
        c0 = cycles()
        nwc, wc_margin = refresh_wake_list(i, x0, vmag * h + 10.0 * gmag * h * h + w.slack,
                                           nwc, wc_x, wc_margin, w)
        c1 = cycles()
        stats[PHASE_WAKE] += c1 - c0
        if need_select:
            k = reselect(i, x0, v0, tt, nwc, partners, n_partners, forced, sups, force, best,
                         w)
            if k < 0:
                stop_in_place(i, STAT_JAMS, t, w)
                return NONE
            need_select = False
        c0 = cycles()
        stats[PHASE_SUPPORTS] += c0 - c1
        ctx = Motion(i, sups, k, nwc, g, w.flow, prm, scr)
        s_loss = integrate_leg(x0, v0, tt, h, ctx, x1, v1, xs, vs, lam)
        if s_loss < 0.0:
            # collinear supports: keep the one that pushes more and go on
            stats[STAT_DEGENERATE] += 1
            need_select = True
            continue
        c1 = cycles()
        stats[PHASE_INTEGRATE] += c1 - c0
        s_col, j_col = earliest_collision(x0, v0, s_loss, x1, v1, ctx, w.grid, w.slack, xs,
                                          partners, 0, partners, partners, 0)
        c2 = cycles()
        stats[PHASE_COLLIDE] += c2 - c1
        if s_col <= s_loss and j_col != NONE:
            zero_loss = False
            jam, forced, last_zero = blocked_again(s_col, j_col, last_zero, forced, vstart, prm)
            if jam:
                stop_in_place(i, STAT_JAMS, t, w)
                return NONE
            if s_col > 0.0:
                s_col = exact_contact(j_col, x0, v0, tt, s_col, ctx, xs, vs, x1, v1, lam)
            else:
                x1[:] = x0
                v1[:] = v0
                clear(scr.imp[0])
            h -= s_col
            tt += s_col
            x0[:] = x1
            v0[:] = v1
            add_into(scr.pend, scr.imp[0])
            outcome, n_partners, kt = impact(i, j_col, tt, x0, v0, sups, k, nwc, partners,
                                             n_partners, s_col == 0.0, w)
            if outcome == CUT and h > 0.0 and not w.done[j_col]:
                if deepens_overlap(i, x0, g.pos[i], g, w.grid, prm, w.slack, scr.cand):
                    stop_in_place(i, STAT_JAMS, t, w)  # the push-out went into a third grain
                    return NONE
                stats[STAT_WAITS] += 1
                suspend(i, tt, h, x_start, x0, v0, sups, k, w)
                return j_col
            if outcome == CUT:
                stats[STAT_CUT] += 1
            if ends_step(outcome, i, t, x_start, x0, v0, sups, k, kt, w):
                return NONE
            need_select = need_select or outcome != REBOUND
            stats[PHASE_IMPACT] += cycles() - c2
            if h <= 0.0:
                break
            continue
        if s_loss == 0.0 and zero_loss:
            # the supports chosen afresh let go at once again: no set carries
            # it (an ambiguous choice), a jam
            stop_in_place(i, STAT_JAMS, t, w)
            return NONE
        zero_loss = s_loss == 0.0
        x0[:] = x1
        v0[:] = v1
        add_into(scr.pend, scr.imp[0])
        if s_loss < h:
            stats[STAT_LOSSES] += 1
            h -= s_loss
            tt += s_loss
            need_select = True
            continue
        h = 0.0
        break
    if h > 0.0:
        # out of events (a cluster of grains pressing on each other): a jam
        stop_in_place(i, STAT_EVENT_CAP, t, w)
        return NONE
    c0 = cycles()
    finish_step(i, t, x_start, x0, v0, sups, k, w)
    stats[PHASE_SETTLE] += cycles() - c0
    return NONE
