"""The response to an impact inside a moving grain's step (Eqs. 45-48;
docs/engine.md, "Collisions").

With a resting or fixed grain or the floor: rebound with restitution ``e``
above the critical Stokes number in free flight, else the normal velocity is
removed and the grain rolls on (a rolling grain always impacts damped).
Between moving grains: ``binary`` (momentum-conserving, the same law with the
reduced mass on the relative approach speed; a grain that would run on into
where the other stands waits for that grain's step, or ends its own, ``CUT``)
or ``refuse`` (the paper's rule: the step is reverted, so that the other
grain may move off; a moving grain that does not move off is met like a
resting one).
"""

from __future__ import annotations

import numpy as np

from bedsim.core.collisions import (
    binary_impact,
    friction_impulse,
    impact_on_rest,
    rebound_restitution,
    reduced,
    stokes_number,
)
from bedsim.core.geometry import surface_gap
from bedsim.core.jit import jit
from bedsim.core.motion import remove_normal_velocity, support_normal
from bedsim.core.state import FLOOR, RESTING
from bedsim.core.step.diagnostics import (
    STAT_BINARY,
    STAT_BINARY_START,
    STAT_DAMPED,
    STAT_REBOUNDS,
    STAT_REFUSED,
    STAT_REFUSED_STANDING,
)
from bedsim.core.step.events import deepens_overlap
from bedsim.core.step.forces import normal_mass
from bedsim.core.step.invalidate import invalidate_around
from bedsim.core.step.momentum import (
    SRC_BINARY,
    SRC_IMPACT_REST,
    SRC_PARTNER,
    book,
    book_contact_impulse,
)
from bedsim.core.step.rest import load_at, load_is_balanced
from bedsim.core.step.supports import holds_value, resting_contacts

MAX_PARTNERS = 4
"""Grains hit in one step that may carry the grain like supports."""

# What an impact leaves the event loop to do:
REBOUND = 0    # go on with the same supports
RESELECT = 1   # choose the supports afresh
RESTS = 2      # the grain comes to rest at its contact state (contacts in scr)
JAMMED = 3     # a jam: the grain stops where the step began
REFUSED = 4    # the paper's rule: the step is refused, the grain stays as it was
CUT = 5        # the step ends at the impact, the grain at its contact state


@jit
def push_out(x, r, overlap, n_c, sups, k, g, prm):
    """Move a grain at ``x`` that overlaps a new contact (normal ``n_c``) by
    ``overlap`` [m] out of it, along the part of ``n_c`` tangent to its ``k``
    supports, so it stays on them (to second order in the overlap). The
    overlap is that of the exact state at the located instant, which the
    located dense-output point misses by O(dt^4)."""
    ns = np.empty((2, 3))
    for s in range(k):
        support_normal(x, r, sups[s], g.pos, g.radius, prm.length, prm.width, ns, s)
    d = n_c.copy()
    remove_normal_velocity(d, ns, k)
    dn = d[0] * n_c[0] + d[1] * n_c[1] + d[2] * n_c[2]
    if dn < 0.1:
        # the new contact's normal lies (nearly) among the supports' normals
        for q in range(3):
            d[q] = n_c[q]
        dn = 1.0
    for q in range(3):
        x[q] += overlap / dn * d[q]


@jit
def just_in_contact(i, j, x0, sups, k, nrm, w):
    """Grain ``i`` at ``x0`` on its ``k`` supports ``sups`` has met grain ``j``
    (or the floor): the normal at the contact, from ``j`` toward ``i``
    (through ``nrm`` (K, 3), row 0), and ``i`` moved out of any overlap
    (:func:`push_out`). Returns ``(normal (3,), radius of j [m], inf for the
    floor)``."""
    g, prm = w.grains, w.prm
    r = g.radius[i]
    if j == FLOOR:
        nrm[0, 0], nrm[0, 1], nrm[0, 2] = 0.0, 0.0, 1.0
        rj = np.inf
    else:
        support_normal(x0, r, j, g.pos, g.radius, prm.length, prm.width, nrm, 0)
        rj = g.radius[j]
    n_c = nrm[0].copy()
    overlap = -surface_gap(x0, r, j, g.pos, g.radius, prm.length, prm.width)
    if overlap > 0.0:
        push_out(x0, r, overlap, n_c, sups, k, g, prm)
    return n_c, rj


@jit
def add_partner(j, partners, n_partners):
    """Remember grain ``j`` among the step's partners; returns their number."""
    if n_partners < MAX_PARTNERS and not holds_value(partners, n_partners, j):
        partners[n_partners] = j
        n_partners += 1
    return n_partners


@jit
def log_impact(led, tt, i, j, x0, vn, rebound, k):
    """One row of the impact log (``led.impacts``, columns of
    :data:`bedsim.analysis.saltation.IMPACT_COLUMNS`), when it has room:
    time [s], grain, what it hit, centre [m], approach speed [m/s], rebound,
    supports. A full log counts what it drops in ``led.n_impacts[1]``."""
    cap = led.impacts.shape[0]
    if cap == 0:
        return
    n = led.n_impacts[0]
    if n >= cap:
        led.n_impacts[1] += 1
        return
    row = led.impacts[n]
    row[0] = tt
    row[1] = i
    row[2] = j
    row[3] = x0[0]
    row[4] = x0[1]
    row[5] = x0[2]
    row[6] = vn
    row[7] = 1.0 if rebound else 0.0
    row[8] = k
    led.n_impacts[0] = n + 1


@jit
def tangential_impact(v0, n_c, jn, m_n, m_s, prm, scr):
    """Apply and book the friction impulse of an impact on the bed with
    normal impulse ``jn`` [N s] (:func:`bedsim.core.collisions.friction_impulse`)."""
    jt = scr.work[11]
    size = friction_impulse(v0, n_c, jn, m_n, m_s, prm.friction, jt)
    if size == 0.0:
        return
    for q in range(3):
        v0[q] += jt[q] / m_n
    book_contact_impulse(scr.pend, SRC_IMPACT_REST, m_s, m_n, size, jt / size)


@jit
def _on_rest(i, j, tt, x0, v0, n_c, rj, k, nwc, partners, n_partners, w):
    """Impact of moving grain ``i`` on resting or fixed grain ``j`` or the
    floor. Returns ``(outcome, n_partners, contacts)``."""
    g, prm, scr, stats = w.grains, w.prm, w.scr, w.ledger.stats
    r = g.radius[i]
    m_s = prm.rho_s * g.vol[i]
    m_n = normal_mass(i, g.vol, prm)
    vn = -(v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2])
    st = stokes_number(m_s, vn, prm.mu, reduced(r, rj))
    e = rebound_restitution(st, prm)
    log_impact(w.ledger, tt, i, j, x0, vn, k == 0 and e >= 0.0, k)
    if k == 0 and e >= 0.0:
        app = impact_on_rest(v0, n_c, e)
        book_contact_impulse(scr.pend, SRC_IMPACT_REST, m_s, m_n, m_n * (1.0 + e) * app, n_c)
        if prm.friction > 0.0:
            tangential_impact(v0, n_c, m_n * (1.0 + e) * app, m_n, m_s, prm, scr)
        stats[STAT_REBOUNDS] += 1
        return REBOUND, n_partners, 0
    app = impact_on_rest(v0, n_c, 0.0)
    book_contact_impulse(scr.pend, SRC_IMPACT_REST, m_s, m_n, m_n * app, n_c)
    if k == 0 and prm.friction > 0.0:
        tangential_impact(v0, n_c, m_n * app, m_n, m_s, prm, scr)
    stats[STAT_DAMPED] += 1
    if j != FLOOR:
        n_partners = add_partner(j, partners, n_partners)
    kt = resting_contacts(i, x0, r, g, w.grid, prm, w.slack, scr, True)
    if k == 2 and kt >= 3:
        # the load where the grain stopped, at its own wake list; scr.rest
        # and scr.lam are free here (only coming to rest uses them)
        load_at(i, x0, tt, nwc, g, w.flow, prm, scr, scr.rest[0])
        if load_is_balanced(scr.rest[0], scr.nrm, kt, scr.lam):
            if deepens_overlap(i, x0, g.pos[i], g, w.grid, prm, w.slack, scr.cand):
                return JAMMED, n_partners, kt
            return RESTS, n_partners, kt
    return RESELECT, n_partners, kt


@jit
def _binary(i, j, v0, n_c, rj, w):
    """Momentum-conserving impact of moving grains ``i`` (velocity ``v0``)
    and ``j``: the Stokes-number law on their relative approach speed, with
    the reduced mass; ``j`` keeps only its motion along its own supports.
    Returns whether ``i`` still moves toward where ``j`` is now (``j``
    stands still while ``i`` moves: the sequential update)."""
    g, prm, stats = w.grains, w.prm, w.ledger.stats
    pend, led = w.scr.pend, w.ledger.impulse
    vel = g.vel
    r = g.radius[i]
    ms_i, ms_j = prm.rho_s * g.vol[i], prm.rho_s * g.vol[j]
    mi = normal_mass(i, g.vol, prm)
    mj = normal_mass(j, g.vol, prm)
    vj = vel[j].copy()
    vn = -((v0[0] - vj[0]) * n_c[0] + (v0[1] - vj[1]) * n_c[1] + (v0[2] - vj[2]) * n_c[2])
    st = stokes_number(reduced(ms_i, ms_j), vn, prm.mu, reduced(r, rj))
    e_eff = max(0.0, rebound_restitution(st, prm))
    app = binary_impact(v0, vj, n_c, mi, mj, e_eff)
    # one contact impulse, on i along n_c and on j against it
    jn = (1.0 + e_eff) * app * mi * mj / (mi + mj)
    book_contact_impulse(pend, SRC_BINARY, ms_i, mi, jn, n_c)
    book_contact_impulse(led, SRC_BINARY, ms_j, mj, -jn, n_c)
    if prm.planted_sink > 0.0:
        # a test's deliberate, unbooked loss (the ledger must report it)
        for q in range(3):
            v0[q] *= 1.0 - prm.planted_sink
    kj = g.state[j] - 1
    if kj > 0:
        sj = np.empty(2, dtype=np.int64)
        sj[0], sj[1] = g.sup[j, 0], g.sup[j, 1]
        nj = np.empty((2, 3))
        for s in range(kj):
            support_normal(g.pos[j], rj, sj[s], g.pos, g.radius, prm.length, prm.width, nj, s)
        d0, d1, d2 = remove_normal_velocity(vj, nj, kj)
        led[SRC_PARTNER, 0] -= ms_j * d0
        led[SRC_PARTNER, 1] -= ms_j * d1
        led[SRC_PARTNER, 2] -= ms_j * d2
    slow_before = (vel[j, 0] ** 2 + vel[j, 1] ** 2 + vel[j, 2] ** 2
                   < prm.rest_speed * prm.rest_speed)
    for q in range(3):
        vel[j, q] = vj[q]
    if slow_before or (vj[0] ** 2 + vj[1] ** 2 + vj[2] ** 2 < prm.rest_speed * prm.rest_speed):
        # j may have stopped or started carrying the resting
        # grains it touches (resting_contacts takes slow grains)
        invalidate_around(g.pos[j], rj, g, w.grid, prm, w.slack, w.verdicts.valid, w.scr.cand)
    stats[STAT_BINARY] += 1
    return v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2] < 0.0


@jit
def remove_approach(i, v0, n_c, w):
    """Remove the velocity of grain ``i`` toward a moving grain (normal ``n_c``
    toward ``i``) that stands where it ended its step (booked as
    ``partner_normal_removed``)."""
    vn = v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2]
    if vn < 0.0:
        for q in range(3):
            v0[q] -= vn * n_c[q]
        book(w.scr.pend, SRC_PARTNER, -w.prm.rho_s * w.grains.vol[i] * vn, n_c)


@jit
def moves_off(j, n_c, vel, speed):
    """Whether moving grain ``j`` moves away from the grain it was met by
    (normal ``n_c`` from ``j`` toward that grain) faster than ``speed``
    [m/s]: only then can a step refused by the paper's rule succeed later
    without anything else changing."""
    return vel[j, 0] * n_c[0] + vel[j, 1] * n_c[1] + vel[j, 2] * n_c[2] < -speed


@jit
def impact(i, j, tt, x0, v0, sups, k, nwc, partners, n_partners, at_start, w):
    """Grain ``i``, at its contact state (x0, v0) [m, m/s] at time ``tt`` [s]
    on its ``k`` supports, has met grain ``j`` (or the floor): set it just
    in contact ("the position is adjusted so that the particles are just in
    contact") and apply the impact. Returns ``(outcome, n_partners, kt)``:
    one of ``REBOUND``, ``RESELECT``, ``RESTS`` (``kt`` contacts in
    ``w.scr``), ``JAMMED``, ``REFUSED``, ``CUT``. ``at_start``: the contact
    was met at the very start of a leg (counted for moving ``j``)."""
    g, prm = w.grains, w.prm
    n_c, rj = just_in_contact(i, j, x0, sups, k, w.scr.nrm, w)
    if j == FLOOR or g.state[j] >= RESTING or g.fixed[j]:
        return _on_rest(i, j, tt, x0, v0, n_c, rj, k, nwc, partners, n_partners, w)
    if not prm.binary:
        if not moves_off(j, n_c, g.vel, prm.rest_speed):
            # refused, i would try the same move into j at every step while j
            # stands (a jammed or refused grain) or comes on: a deadlock
            w.ledger.stats[STAT_REFUSED_STANDING] += 1
            return _on_rest(i, j, tt, x0, v0, n_c, rj, k, nwc, partners, n_partners, w)
        w.ledger.stats[STAT_REFUSED] += 1
        return REFUSED, n_partners, 0
    if at_start:
        w.ledger.stats[STAT_BINARY_START] += 1
    if _binary(i, j, v0, n_c, rj, w):
        # i would run into where j stands still for the rest of i's step: its
        # step waits here while j moves off (j not yet advanced in this step),
        # or, met during a leg, ends here with its velocity; with clusters
        # also at a leg's start (the two step together from the next step)
        if prm.cluster or not (at_start and w.done[j]):
            return CUT, n_partners, 0
        # pressed on j, which has taken its step already: i's motion toward
        # where j stands is removed, and j carries i like a support
        remove_approach(i, v0, n_c, w)
    if prm.cluster:
        return RESELECT, n_partners, 0  # moving grains are never supports
    return RESELECT, add_partner(j, partners, n_partners), 0
