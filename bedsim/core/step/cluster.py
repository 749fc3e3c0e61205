"""Clusters of touching moving grains, stepped together
(``collisions.moving: cluster``; docs/engine.md, "Clusters of touching moving
grains").

At the start of each step, moving grains that touch (surface gap below
:func:`cluster_gap`) are joined into clusters. A cluster is advanced as one
system over the step: each member rolls on its own resting or fixed supports
(the vector form of docs/engine.md, "Constrained motion") and the members
press on each other with normal forces ``lam_c >= 0`` found, at every RK4
stage, from one small complementarity problem (:mod:`bedsim.core.lcp`):

    g''_c = n_c . (a_a - a_b) + (|v_ab|^2 - (v_ab . n_c)^2) / |x_a - x_b|
    g''_c >= 0,  lam_c >= 0,  lam_c g''_c = 0

with ``a_p = A_p (F_p + sum_c s_pc lam_c n_c) + b_p`` affine in the forces
(``A_p = P_T / M_t`` on supports, ``I / M_n`` in free flight), so that
``g'' = W lam + q`` with the symmetric Delassus matrix ``W``. Each force acts
on both grains of a pair with opposite signs: the momentum it carries from
one to the other is booked on both (``contacts_between_moving``) and sums
to zero.

Events inside the cluster's step are handled in time order, as for one
grain: a support that lets go (located on the members' paths), a new contact
with a grain outside the cluster or the floor (located on each member's
dense output). An impact on the bed is the law of a single grain; an impact
on a moving grain outside the cluster is the binary impact, after which the
cluster's step ends there if the member would run on into that grain (it
joins the cluster at the next step). Velocities toward each other at touching
pairs are removed by equal and opposite impulses from the same problem at
the velocity level (inelastic: touching grains press, they do not collide).
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.collisions import impact_on_rest, rebound_restitution, reduced, stokes_number
from bedsim.core.geometry import dot3, min_image, surface_gap
from bedsim.core.jit import cycles, jit
from bedsim.core.lcp import solve_pgs
from bedsim.core.motion import (
    constrained_accel,
    remove_normal_velocity,
    support_normal,
    tangential_mass,
)
from bedsim.core.neighbours import gather, gather_box
from bedsim.core.records import Cluster, Motion, Scratch
from bedsim.core.state import FLOOR, NONE, RESTING
from bedsim.core.step.buffers import OVERFLOW_CANDIDATES, report_overflow
from bedsim.core.step.diagnostics import (
    PHASE_COLLIDE,
    PHASE_IMPACT,
    PHASE_INTEGRATE,
    PHASE_SETTLE,
    PHASE_STEP_END,
    PHASE_SUPPORTS,
    PHASE_WAKE,
    STAT_AMBIGUOUS,
    STAT_CLUSTER_CAP,
    STAT_CLUSTER_CUTS,
    STAT_CLUSTER_JOINS_REFUSED,
    STAT_CLUSTER_LEGS,
    STAT_CLUSTER_LOCKED,
    STAT_CLUSTER_MEMBERS,
    STAT_CLUSTER_PAIRS_DROPPED,
    STAT_CLUSTER_STEPS,
    STAT_DAMPED,
    STAT_DEGENERATE,
    STAT_JAMS,
    STAT_LOSSES,
    STAT_MOVING_STEPS,
    STAT_REBOUNDS,
)
from bedsim.core.step.events import earliest_collision
from bedsim.core.step.forces import grain_force, normal_mass, wake_list
from bedsim.core.step.grain import settle_end, wrap_and_count
from bedsim.core.step.impacts import _binary, just_in_contact, log_impact, tangential_impact
from bedsim.core.step.integrate import hermite, hermite_velocity, onto_supports
from bedsim.core.step.invalidate import TOUCH_TOL_SCALE, invalidate_around
from bedsim.core.step.momentum import (
    N_SOURCES,
    SRC_ADDED_MASS,
    SRC_CLUSTER,
    SRC_FALLBACK,
    SRC_IMPACT_REST,
    SRC_PROJECTION,
    SRC_ROLLING,
    SRC_SUPPORT,
    add_into,
    book,
    book_contact_impulse,
    book_stage,
    clear,
)
from bedsim.core.step.supports import resting_contacts, select_supports

MAX_MEMBERS = 48
"""Grains in one cluster at most; touching grains beyond it stay apart
(their contacts are binary impacts)."""

MAX_MEMBER_PAIRS = 384
"""Pairs of members that can meet within a step, in one cluster at most
(beyond it a pair is counted in ``cluster_pairs_dropped``)."""

MAX_PAIRS = 960
"""Pairs in one cluster at most: those of members, then each member with the
resting grains it touches besides its supports."""

CLUSTER_EVENTS = 12
"""Events per member in one cluster's step at most (as for one grain); a
cluster that reaches it ends its step where it is, with its velocities
(``cluster_event_cap_hits``)."""

ROOT, SIZE, FIRST, NEXT, TAIL = 0, 1, 2, 3, 4

assert Cluster._fields.index("wc") == 4  # the slices in :func:`_wake_lists`

CONTINUE, CUT = 0, 1

LOSS, CONTACT = 0, 1

LOCKED = 1e-6
"""A pair whose own response ``W_cc`` is below this fraction of its free
value ``1/M_a + 1/M_b`` is locked by its members' supports (the cosine
between its normal and every free direction below 1e-3): it takes no force
or impulse in the problems of the cluster (its supports carry them), and an
overlap of it is released (:func:`_release_locked`)."""

LOCKED_POSITION = 1e-2
"""The same for the positional projection (:func:`_separate`): a pair that
only a move of its members more than about ten times its overlap could
open (the cosine between its normal and every free direction below 0.1) is
locked there, and released along its normal. The linear problem would move
a member by ``overlap / cos``: at ``LOCKED``'s cosine of 1e-3, a millimetre
for a micrometre's overlap, a jump with no velocity behind it, into grains
the cluster's pairs do not hold."""

SEPARATE_ROUNDS = 8
"""Rounds of the positional projection (:func:`_separate`) at most; two or
three suffice unless the supports lock a pair."""

REACH_PASSES = 3
"""Passes of the positional projection where a cluster's step ends, with
the pairs with the bed found afresh between them, at most
(:func:`_apart_in_reach`)."""

PUT_BACK_ROUNDS = 4
"""Rounds of caged members put back, each followed by the projection, at
most where a cluster's step ends (:func:`_put_back_caged`)."""

STEP_END_MEMBER_PAIRS = 8
"""Pairs of members per member in one cluster at most with ``step_end``
(and 8192 at least), where a cluster has no cap on its members: the
crowds of the paper's 1.00 x 0.10 m bed at t = 3.2 s (clusters of 1,567
and 1,872) have 1.4-1.5 per member. Beyond it a pair is counted in
``cluster_pairs_dropped``."""

STEP_END_PAIRS = 2 * STEP_END_MEMBER_PAIRS
"""Pairs in one cluster per member at most with ``step_end``: those of
members, then each member with the resting grains it can meet within the
step."""

WAKE_PER_MEMBER = 256
"""Wake candidates per member the pool of a cluster's wake lists holds
before it grows (:func:`_wake_lists`): the members of those crowds have
170-250 on average (makers and burying grains), at most 275."""

GRID_PAIRS = 64
"""Members above which a cluster's pairs of members are found in the cell
grid instead of by testing every pair of members: the same pairs in the
same order, at a cost linear in the members (:func:`_member_pairs`)."""

NEAR_BED = 64
"""Resting and fixed grains near one member kept for the searches of its
pairs with the bed within a step (:func:`_near_bed`); a member with more is
searched for in the cell grid each time."""

STEP_END = 2
"""``prm.cluster`` when events are met where a cluster's step ends
(``collisions.cluster_events: step_end``; 1: located in time order)."""

SEPARATING = 1e-9
"""Normal relative speed [m/s] above which a touching pair separates (it
does not press)."""


@jit
def step_end(prm):
    """Are a cluster's events met where its step ends
    (``collisions.cluster_events: step_end``)?"""
    return prm.cluster == STEP_END


@jit
def member_cap(prm, n):
    """Grains in one cluster at most in a bed of ``n``: all of them with
    ``step_end`` (a cap would split touching grains, whose clusters then
    press on each other and stand still), ``MAX_MEMBERS`` when located."""
    return max(n, 1) if step_end(prm) else min(MAX_MEMBERS, max(n, 1))


@jit
def member_pair_cap(c, prm):
    """Pairs of members in one cluster at most, for its work arrays ``c``."""
    return c.pa.shape[0] // 2 if step_end(prm) else MAX_MEMBER_PAIRS


@jit
def cluster_gap(prm):
    """Largest surface gap [m] at which two moving grains join a cluster:
    what gravity closes in a step, ``g dt^2 / 2``, and at least the contact
    searches' ``TOUCH_TOL_SCALE`` tolerances."""
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    return max(TOUCH_TOL_SCALE * prm.tol, 0.5 * gmag * prm.dt * prm.dt)


@jit
def make_cluster(n, prm):
    """The work arrays of a cluster's step for a bed of ``n`` grains (tiny
    ones when clusters are off), for ``M`` members at most
    (:func:`member_cap`). Memory: about ``6 M`` kB with ``step_end``
    (``M = n``: 64 MB for the paper's 11,000 grains), most of it the pairs'
    and the wake lists'; the pages a step does not touch are never
    backed."""
    on = prm.cluster != 0
    m = member_cap(prm, n) if on else 1
    p = 1
    if on:
        p = max(16384, STEP_END_PAIRS * m) if step_end(prm) else MAX_PAIRS
    lw = max(2 * n + 2, WAKE_PER_MEMBER * m) if on else 1
    return Cluster(np.empty(m, dtype=np.int64), np.empty((m, 2), dtype=np.int64),
                   np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.int64),
                   np.zeros(lw, dtype=np.int64), np.zeros(m + 1, dtype=np.int64),
                   np.full(max(n, 1), -1, dtype=np.int64), np.empty(p, dtype=np.int64),
                   np.empty(p, dtype=np.int64), np.zeros(p, dtype=np.bool_),
                   np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3)),
                   np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((4, m, 3)),
                   np.zeros((4, m, 3)), np.zeros((m, 3)), np.zeros((m, 3)),
                   np.zeros((m, 3)), np.zeros((m, 2, 3)), np.zeros((m, 2)),
                   np.zeros((m, 2)), np.zeros(m), np.zeros(m), np.zeros((p, 3)),
                   np.zeros((p, 3)), np.zeros((p, 3)), np.zeros(p), np.zeros(p),
                   np.zeros(p), np.zeros((2, N_SOURCES, 3)), np.zeros((4, 3)),
                   np.zeros((m, 3)), np.zeros((m, 3)), np.zeros(p, dtype=np.bool_),
                   np.zeros(p, dtype=np.int64), np.zeros(p), np.zeros(p),
                   np.zeros(p, dtype=np.int64), np.zeros((m, 3)),
                   np.zeros(m + p + 2, dtype=np.int64),
                   np.zeros((m, 3)), np.zeros((m, 3)), np.zeros(2, dtype=np.int64),
                   np.zeros((m, 3)), np.zeros((m, NEAR_BED), dtype=np.int64),
                   np.full(m, -1, dtype=np.int64), np.zeros((m, 3)), np.zeros(m),
                   np.zeros(m, dtype=np.bool_))


@jit
def _moving(g, i):
    return g.state[i] < RESTING and not g.fixed[i]


@jit
def _static(g, j):
    return j == FLOOR or g.state[j] >= RESTING or g.fixed[j]


@jit
def _root(cl, i):
    while cl[ROOT, i] != i:
        cl[ROOT, i] = cl[ROOT, cl[ROOT, i]]
        i = cl[ROOT, i]
    return i


@jit
def meet_reach(va, vb, prm):
    """The largest surface gap [m] at which two moving grains at speeds
    ``va``, ``vb`` [m/s] can meet within a step: the cluster gap plus their
    displacements, with a bound on the paths' bend: ``2 g dt^2``, a relative
    acceleration of up to four times gravity's. Grains that meet from
    farther meet as grains outside each other's cluster (a binary impact)."""
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    return cluster_gap(prm) + (va + vb) * prm.dt + 2.0 * gmag * prm.dt * prm.dt


@jit
def _speed(v, i):
    return math.sqrt(v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)


@jit
def _join(cl, i, j, cap):
    """Union of the clusters of ``i`` and ``j`` (the smaller root the root),
    unless together they would hold more than ``cap`` grains. Returns
    whether they are one cluster now."""
    a = _root(cl, i)
    b = _root(cl, j)
    if a == b:
        return True
    if cl[SIZE, a] + cl[SIZE, b] > cap:
        return False
    if b < a:
        a, b = b, a
    cl[ROOT, b] = a
    cl[SIZE, a] += cl[SIZE, b]
    return True


@jit
def find_clusters(g, grid, prm, slack, cand, cl, stats):
    """Join the moving grains that touch, or can meet within the step
    (:func:`meet_reach`), into clusters of at most :func:`member_cap`
    grains (union-find over such pairs in index order; ``slack`` [m] bounds any
    grain's motion in the step). Touching pairs (surface gap below
    :func:`cluster_gap`) are joined first, in a pass of their own, so that
    the cap splits a crowd of moving grains only where they do not touch:
    a touching pair in two clusters presses across them, and each
    cluster's step would end at its very start against the other (a
    deadlock that grows once the crowd passes the cap). A touching pair
    the cap still keeps apart is counted in ``stats``
    (``STAT_CLUSTER_JOINS_REFUSED``). Leaves in ``cl`` (5, N): each grain's
    cluster root, the root's size, and the members of each cluster of two
    or more as a list in index order (``FIRST`` at the root, ``NEXT`` per
    member; ``NONE`` ends it)."""
    n = g.pos.shape[0]
    gap_max = cluster_gap(prm)
    cap = member_cap(prm, n)
    for i in range(n):
        cl[ROOT, i] = i
        cl[SIZE, i] = 1
        cl[FIRST, i] = NONE
        cl[NEXT, i] = NONE
    for touching in (True, False):
        for i in range(n):
            if not _moving(g, i):
                continue
            r = g.radius[i]
            reach = r + prm.r_max + gap_max + 2.0 * slack
            x = g.pos[i]
            m = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, grid.head, grid.nxt,
                       grid.dims, grid.sizes, cand)
            for p in range(max(m, 0)):
                j = cand[p]
                if j <= i or not _moving(g, j):
                    continue
                gap = surface_gap(x, r, j, g.pos, g.radius, prm.length, prm.width)
                if touching:
                    if gap < gap_max and not _join(cl, i, j, cap):
                        stats[STAT_CLUSTER_JOINS_REFUSED] += 1
                elif gap >= gap_max and gap < meet_reach(_speed(g.vel, i), _speed(g.vel, j),
                                                         prm):
                    _join(cl, i, j, cap)
    for i in range(n):
        if not _moving(g, i):
            continue
        a = _root(cl, i)
        cl[ROOT, i] = a
        if cl[SIZE, a] < 2:
            continue
        if cl[FIRST, a] == NONE:
            cl[FIRST, a] = i
        else:
            cl[NEXT, cl[TAIL, a]] = i
        cl[TAIL, a] = i


@jit
def in_cluster(i, w):
    """Is moving grain ``i`` a member of a cluster of two or more?"""
    return w.prm.cluster != 0 and w.cl[SIZE, w.cl[ROOT, i]] >= 2


@jit
def _member_scratch(c, m, scr):
    return Scratch(scr.cand, c.wc[c.woff[m]:c.woff[m + 1]], scr.idx, scr.nrm, scr.dinv,
                   scr.fac, scr.mk, scr.rt, scr.work, scr.imp, scr.pend, scr.fault, scr.rest,
                   scr.lam)


@jit
def _member_ctx(c, m, w):
    return Motion(c.m[m], c.sups[m], c.k[m], c.nwc[m], w.grains, w.flow, w.prm,
                  _member_scratch(c, m, w.scr))


@jit
def _inverse_mass(vec, nrm, k, mn, mt, out):
    """``out = A vec``: the acceleration [m/s2] a force ``vec`` [N] gives a
    grain on ``k`` supports (normals ``nrm``): ``P_T vec / M_t``, or
    ``vec / M_n`` in free flight."""
    for q in range(3):
        out[q] = vec[q]
    if k == 0:
        for q in range(3):
            out[q] /= mn
        return
    remove_normal_velocity(out, nrm, k)
    for q in range(3):
        out[q] /= mt


@jit
def _pair_response(c, p):
    """``c.ana[p]``, ``c.anb[p]``: the acceleration of each grain of pair
    ``p`` under a unit force along its normal ``c.pn[p]`` (``A n`` of each
    side, from the frames of :func:`_frames`; none for a resting grain)."""
    a, b = c.pa[p], c.pb[p]
    _inverse_mass(c.pn[p], c.nrm[a], c.k[a], c.mn[a], c.mt[a], c.ana[p])
    if b >= 0:
        _inverse_mass(c.pn[p], c.nrm[b], c.k[b], c.mn[b], c.mt[b], c.anb[p])


@jit
def _frames(c, nm, x, w):
    """Each member's support normals, ``1 / d`` and masses at states ``x``
    (infinite for a member held where it is)."""
    g, prm = w.grains, w.prm
    for m in range(nm):
        i = c.m[m]
        for s in range(c.k[m]):
            _gap, c.dinv[m, s] = support_normal(x[m], g.radius[i], c.sups[m, s], g.pos,
                                                g.radius, prm.length, prm.width, c.nrm[m], s)
        c.mn[m] = normal_mass(i, g.vol, prm)
        c.mt[m] = (tangential_mass(g.vol[i], c.k[m], c.nrm[m], prm.rho_s, prm.cm_rho_f,
                                   prm.noslip) if c.k[m] > 0 else c.mn[m])
        if c.held[m]:
            # put back and held (:func:`_put_back_caged`): it moves no more
            c.mn[m] = np.inf
            c.mt[m] = np.inf


@jit
def _member_offset(a, b, x, prm):
    """``x[a] - x[b]`` [m] (nearest periodic image) and its length."""
    dx = min_image(x[a, 0] - x[b, 0], prm.length)
    dy = min_image(x[a, 1] - x[b, 1], prm.width)
    dz = x[a, 2] - x[b, 2]
    return dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz)


@jit
def _pair_normal(c, p, x, v, w):
    """Normal of pair ``p`` (from ``pb``, or the resting grain ``pj``,
    toward ``pa``) into ``c.pn[p]``; returns ``(gap [m], normal relative
    speed [m/s], centre distance [m] (inf: the floor), |v_ab|^2 [m2/s2])``."""
    g, prm = w.grains, w.prm
    a, b = c.pa[p], c.pb[p]
    if b < 0:
        gap, dinv = support_normal(x[a], g.radius[c.m[a]], c.pj[p], g.pos, g.radius,
                                   prm.length, prm.width, c.pn, p)
        vn = v[a, 0] * c.pn[p, 0] + v[a, 1] * c.pn[p, 1] + v[a, 2] * c.pn[p, 2]
        v2 = v[a, 0] ** 2 + v[a, 1] ** 2 + v[a, 2] ** 2
        return gap, vn, (1.0 / dinv if dinv > 0.0 else np.inf), v2
    dx, dy, dz, dist = _member_offset(a, b, x, prm)
    c.pn[p, 0], c.pn[p, 1], c.pn[p, 2] = dx / dist, dy / dist, dz / dist
    vn = 0.0
    v2 = 0.0
    for q in range(3):
        dv = v[a, q] - v[b, q]
        vn += dv * c.pn[p, q]
        v2 += dv * dv
    return dist - g.radius[c.m[a]] - g.radius[c.m[b]], vn, dist, v2


@jit
def _solve_pairs(c, npairs, use, locked):
    """Solve the complementarity problem of the pairs in ``use`` (free term
    ``c.q``, warm start and result ``c.lc``; 0 for the others, and for those
    whose ``W_cc`` is below ``locked`` times its free value), without its
    matrix (:func:`bedsim.core.lcp.solve_pgs`): each pair's normal response
    to the others' forces comes from ``c.ana``/``c.anb`` (``A n`` of each
    side) and the net pair force on each member."""
    nu = 0
    for p in range(npairs):
        if use[p]:
            c.ix[nu] = p
            nu += 1
        else:
            c.lc[p] = 0.0
    if nu == 0:
        return
    for u in range(nu):
        p = c.ix[u]
        c.qc[u] = c.q[p]
        c.lcc[u] = c.lc[p]
        a, b = c.pa[p], c.pb[p]
        d = dot3(c.ana[p], c.pn[p])
        free = 1.0 / c.mn[a]
        if b >= 0:
            d += dot3(c.anb[p], c.pn[p])
            free += 1.0 / c.mn[b]
        # a pair the supports lock: it barely moves under its own force
        # (W_cc = (t . n)^2 / M for a direction t of motion), and removing
        # its free term would take a force, and give a velocity, of order
        # 1 / (t . n); its supports carry it instead
        c.dg[u] = d if d >= locked * free else 0.0
    solve_pgs(c.pa, c.pb, c.ana, c.anb, c.pn, c.dg, c.qc, c.ix, nu, c.lcc, c.fp, 1e-10)
    for u in range(nu):
        c.lc[c.ix[u]] = c.lcc[u]


@jit
def _pair_forces(c, nm, npairs, out):
    """``out[m]`` (M, 3): the sum of the pairs' ``c.lc`` along their normals
    on each member (``+`` on ``pa``, ``-`` on ``pb``); the part from resting
    grains in ``c.fs``."""
    for m in range(nm):
        for q in range(3):
            out[m, q] = 0.0
            c.fs[m, q] = 0.0
    for p in range(npairs):
        a, b = c.pa[p], c.pb[p]
        for q in range(3):
            out[a, q] += c.lc[p] * c.pn[p, q]
            if b >= 0:
                out[b, q] -= c.lc[p] * c.pn[p, q]
            else:
                c.fs[a, q] += c.lc[p] * c.pn[p, q]


@jit
def cluster_accel(c, nm, npairs, x, v, t, w, acc):
    """Accelerations ``acc`` (M, 3) [m/s2] of the members at states (x, v) at
    ``t`` [s]: the forces ``c.f``, the pairs' forces ``c.fi`` (from the
    complementarity problem of the module docstring, ``c.lc``), the
    supports' normal forces ``c.lam``. Returns False for a degenerate
    support pair (member's index + 1 in ``c.k``'s sign: see the caller)."""
    g, prm = w.grains, w.prm
    _frames(c, nm, x, w)
    for m in range(nm):
        i = c.m[m]
        grain_force(i, x[m], v[m], t, c.nwc[m], g, w.flow, prm, _member_scratch(c, m, w.scr),
                    c.f[m])
        if not constrained_accel(c.f[m], v[m], c.nrm[m], c.dinv[m], c.k[m], c.mn[m], c.mt[m],
                                 acc[m], c.lam[m]):
            c.tmp[0, 0] = m
            return False
    for p in range(npairs):
        c.use[p] = c.act[p]
        if not c.use[p]:
            c.q[p] = 0.0
            c.lc[p] = 0.0
            continue
        a, b = c.pa[p], c.pb[p]
        _gap, vn, dist, v2 = _pair_normal(c, p, x, v, w)
        c.q[p] = (acc[a, 0] * c.pn[p, 0] + acc[a, 1] * c.pn[p, 1] + acc[a, 2] * c.pn[p, 2]
                  + (v2 - vn * vn) / dist)
        if b >= 0:
            c.q[p] -= acc[b, 0] * c.pn[p, 0] + acc[b, 1] * c.pn[p, 1] + acc[b, 2] * c.pn[p, 2]
        _pair_response(c, p)
    _solve_pairs(c, npairs, c.use, LOCKED)
    _pair_forces(c, nm, npairs, c.fi)
    tot = c.tmp[1]
    for m in range(nm):
        for q in range(3):
            tot[q] = c.f[m, q] + c.fi[m, q]
        constrained_accel(tot, v[m], c.nrm[m], c.dinv[m], c.k[m], c.mn[m], c.mt[m], acc[m],
                          c.lam[m])
    return True


@jit
def cluster_rk4(c, nm, npairs, x0, v0, t, h, x1, v1, w, imp):
    """One classical RK4 step of size ``h`` [s] of the whole cluster from
    (x0, v0) at ``t``, into (x1, v1) (not yet projected), every member's
    impulses by source with the stage weights into ``imp`` (cleared first).
    Returns False for a degenerate support pair."""
    g, prm = w.grains, w.prm
    clear(imp)
    a_t = c.tmp[2]
    for stage in range(4):
        f = 0.0 if stage == 0 else (0.5 if stage < 3 else 1.0)
        for m in range(nm):
            for q in range(3):
                if stage == 0:
                    c.xs[m, q] = x0[m, q]
                    c.vs[m, q] = v0[m, q]
                else:
                    c.xs[m, q] = x0[m, q] + f * h * c.kv[stage - 1, m, q]
                    c.vs[m, q] = v0[m, q] + f * h * c.ka[stage - 1, m, q]
                c.kv[stage, m, q] = c.vs[m, q]
        if not cluster_accel(c, nm, npairs, c.xs, c.vs, t + f * h, w, c.ka[stage]):
            return False
        wgt = h / 6.0 * (1.0 if stage == 0 or stage == 3 else 2.0)
        for m in range(nm):
            book_stage(g.vol[c.m[m]], c.f[m], c.nrm[m], c.k[m], c.lam[m], c.ka[stage, m], wgt,
                       prm, a_t, imp)
            for q in range(3):
                imp[SRC_CLUSTER, q] += wgt * (c.fi[m, q] - c.fs[m, q])
                imp[SRC_SUPPORT, q] += wgt * c.fs[m, q]
    for m in range(nm):
        for q in range(3):
            x1[m, q] = x0[m, q] + h / 6.0 * (c.kv[0, m, q] + 2.0 * c.kv[1, m, q]
                                             + 2.0 * c.kv[2, m, q] + c.kv[3, m, q])
            v1[m, q] = v0[m, q] + h / 6.0 * (c.ka[0, m, q] + 2.0 * c.ka[1, m, q]
                                             + 2.0 * c.ka[2, m, q] + c.ka[3, m, q])
    return True


@jit
def _onto_own_supports(c, nm, x, v, w, imp):
    """Every member onto its supports (centre and velocity), the supports'
    impulse booked in ``imp``."""
    for m in range(nm):
        onto_supports(c.m[m], x[m], v[m], c.sups[m], c.k[m], w.grains, w.prm, c.nrm[m], imp)


@jit
def _separate(c, nm, npairs, x, v, w, imp):
    """Positions: the members moved apart by the least displacement, in the
    norm weighted by each member's mass and within its supports' tangent
    space, that closes no pair below zero gap: the complementarity problem

        g + W d >= 0,  d >= 0,  d . (g + W d) = 0

    with the gaps ``g`` [m] of the pairs and the Delassus matrix ``W`` of
    the forces (:func:`cluster_accel`), ``d`` [kg m] a displacement impulse
    per pair; member ``p`` moves by ``A_p sum_c s_pc d_c n_c``. The problem
    is linear in the displacements at ``x``; it is solved again from where
    the members land once put back on their supports (the supports' sphere
    curves away from the tangent plane), until no pair overlaps by more than
    a tenth of the tolerance (a few rounds: the remaining overlap falls with
    the square of the last displacement).

    A pair that the supports lock (neither member can open it without
    leaving a support, or only by a move of more than about ten times its
    overlap: ``LOCKED_POSITION``) is pushed apart along its normal, and its
    members leave their supports: they fall back onto them in the next leg
    (``cluster_locked_overlaps``). The push can close another pair of them,
    so the projection is done once more with them free. The velocities are
    not changed (but for the projection onto the supports, booked)."""
    for _attempt in range(2):
        if _project_apart(c, nm, npairs, x, v, w, imp):
            return
        _release_locked(c, nm, npairs, x, v, w)


@jit
def _project_apart(c, nm, npairs, x, v, w, imp):
    """The rounds of :func:`_separate`'s projection; returns whether no pair
    overlaps by more than a tenth of the tolerance (False too once a round
    moves no member: what overlaps then is locked)."""
    prm = w.prm
    gap_max = cluster_gap(prm)
    dx = c.tmp[2]
    for _round in range(SEPARATE_ROUNDS):
        _frames(c, nm, x, w)
        worst = 0.0
        for p in range(npairs):
            gap, _vn, _d, _v2 = _pair_normal(c, p, x, v, w)
            c.use[p] = gap < gap_max and _settled_pair(c, p, prm)
            if c.use[p]:
                worst = max(worst, -gap)
            c.q[p] = gap
            c.lc[p] = 0.0
            if c.use[p]:
                _pair_response(c, p)
        if worst < 0.1 * prm.tol:
            return True
        _solve_pairs(c, npairs, c.use, LOCKED_POSITION)
        _pair_forces(c, nm, npairs, c.fi)
        moved = False
        for m in range(nm):
            _inverse_mass(c.fi[m], c.nrm[m], c.k[m], c.mn[m], c.mt[m], dx)
            for q in range(3):
                x[m, q] += dx[q]
                moved = moved or dx[q] != 0.0
        if not moved:
            return False
        _onto_own_supports(c, nm, x, v, w, imp)
    return False


@jit
def _release_locked(c, nm, npairs, x, v, w):
    """The fallback of :func:`_separate`: every pair still overlapping by
    more than a tenth of the tolerance pushed apart along its normal (in
    inverse proportion to the masses), its members off their supports."""
    g, prm = w.grains, w.prm
    for p in range(npairs):
        gap, _vn, _d, _v2 = _pair_normal(c, p, x, v, w)
        if gap >= -0.1 * prm.tol or not _settled_pair(c, p, prm):
            continue
        w.ledger.stats[STAT_CLUSTER_LOCKED] += 1
        a, b = c.pa[p], c.pb[p]
        wa = 0.0 if c.held[a] else 1.0 / g.vol[c.m[a]]
        wb = 0.0 if b < 0 or c.held[b] else 1.0 / g.vol[c.m[b]]
        if wa + wb == 0.0:
            continue
        for q in range(3):
            x[a, q] -= gap * wa / (wa + wb) * c.pn[p, q]
            if b >= 0:
                x[b, q] += gap * wb / (wa + wb) * c.pn[p, q]
        c.k[a] = 0
        if b >= 0:
            c.k[b] = 0


@jit
def _restitution(c, p, vn, w):
    """The restitution of pair ``p`` approaching at ``vn`` [m/s] (< 0): the
    law of docs/engine.md, "Collisions", with the reduced mass and radius of
    two members, or that of a member on a resting grain (no rebound for a
    member rolling on supports)."""
    g, prm = w.grains, w.prm
    a, b = c.pa[p], c.pb[p]
    i = c.m[a]
    m_a = prm.rho_s * g.vol[i]
    if b >= 0:
        j = c.m[b]
        st = stokes_number(reduced(m_a, prm.rho_s * g.vol[j]), vn, prm.mu,
                           reduced(g.radius[i], g.radius[j]))
    else:
        if c.k[a] > 0:
            return 0.0
        rj = np.inf if c.pj[p] == FLOOR else g.radius[c.pj[p]]
        st = stokes_number(m_a, vn, prm.mu, reduced(g.radius[i], rj))
    return max(0.0, rebound_restitution(st, prm))


@jit
def cluster_impulses(c, nm, npairs, x, v, w, imp):
    """Remove the velocities toward each other of touching pairs by equal
    and opposite impulses ``J_c >= 0`` [N s]: the complementarity problem
    ``(1 + e_c) v_n + W J >= 0`` at the velocity level, ``e_c`` from the
    restitution law on the pair's approach speed (0 for a press). Each member's
    velocity changes by ``A_p sum_c s_pc J_c n_c``; the impulses are booked
    by source as a stage of :func:`cluster_rk4` is."""
    g, prm = w.grains, w.prm
    gap_max = cluster_gap(prm)
    _frames(c, nm, x, w)
    use = c.use
    need = False
    for p in range(npairs):
        gap, vn, _d, _v2 = _pair_normal(c, p, x, v, w)
        c.q[p] = vn
        c.lc[p] = 0.0
        use[p] = gap < gap_max and _settled_pair(c, p, prm)
        if use[p] and vn < 0.0:
            # an approach, not a press: the restitution law on it
            c.q[p] = (1.0 + _restitution(c, p, vn, w)) * vn
        if use[p]:
            need = need or vn < 0.0
            _pair_response(c, p)
        else:
            c.q[p] = 0.0
    if not need:
        return
    _solve_pairs(c, npairs, use, LOCKED)
    _pair_forces(c, nm, npairs, c.fi)
    dv = c.tmp[2]
    for m in range(nm):
        i = c.m[m]
        _inverse_mass(c.fi[m], c.nrm[m], c.k[m], c.mn[m], c.mt[m], dv)
        vol = g.vol[i]
        # the pairs' impulses (those of resting grains with the supports');
        # the supports take the normal part of the total; the fluid's added
        # mass and the rolling inertia their shares of the change
        # (docs/engine.md)
        for q in range(3):
            imp[SRC_CLUSTER, q] += c.fi[m, q] - c.fs[m, q]
            imp[SRC_PROJECTION, q] += c.fs[m, q]
            if c.held[m]:
                imp[SRC_FALLBACK, q] -= c.fi[m, q]  # it takes them without moving
            if c.k[m] > 0:
                imp[SRC_PROJECTION, q] -= c.fi[m, q] - c.mt[m] * dv[q]
        book(imp, SRC_ADDED_MASS, -vol * prm.cm_rho_f, dv)
        if c.k[m] > 0:
            book(imp, SRC_ROLLING, -(c.mt[m] - c.mn[m]), dv)
        for q in range(3):
            v[m, q] += dv[q]


@jit
def _activate(c, nm, x, v, w):
    """At the start of a leg at (x, v): the resting and fixed grains (and the
    floor) each member touches besides its supports become pairs of it
    (after the pairs of members, ``c.cnt``), and the pairs that press are
    marked: touching and not separating. The others are watched for a
    contact inside the leg (:func:`_open_gap`). Returns the number of pairs."""
    g, prm, scr = w.grains, w.prm, w.scr
    gap_max = cluster_gap(prm)
    npairs = c.cnt[0]
    if step_end(prm):
        npairs = _static_pairs_in_reach(c, nm, x, v, w, npairs)
    for m in range(0 if step_end(prm) else nm):
        i = c.m[m]
        kt = resting_contacts(i, x[m], g.radius[i], g, w.grid, prm, w.slack, scr, False,
                              TOUCH_TOL_SCALE)
        for s in range(max(kt, 0)):
            j = scr.idx[s]
            if _own_support(c, m, j):
                continue
            npairs = _bed_pair(c, m, j, npairs, w)
            if npairs < 0:
                npairs = c.pa.shape[0]
                break
    c.cnt[1] = npairs
    for p in range(npairs):
        gap, vn, _d, _v2 = _pair_normal(c, p, x, v, w)
        c.act[p] = gap < gap_max and vn <= SEPARATING
        c.lc[p] = 0.0
    return npairs


@jit
def _bed_pair(c, m, j, npairs, w):
    """Pair ``npairs`` of member ``m`` with resting or fixed grain ``j`` (or
    the floor). Returns the number of pairs, or -1 when the cluster is full
    (counted in ``cluster_pairs_dropped``)."""
    if npairs >= c.pa.shape[0]:
        w.ledger.stats[STAT_CLUSTER_PAIRS_DROPPED] += 1
        return -1
    c.pa[npairs] = m
    c.pb[npairs] = -1
    c.pj[npairs] = j
    return npairs + 1


@jit
def _static_pairs_in_reach(c, nm, x, v, w, npairs):
    """Step-end mode: the resting and fixed grains (and the floor) each
    member can meet within the step (:func:`meet_reach`), besides its
    supports, become pairs of it after the first ``npairs``. Returns the
    number of pairs."""
    g, prm = w.grains, w.prm
    for m in range(nm):
        i = c.m[m]
        r = g.radius[i]
        reach = meet_reach(_speed(v, m), 0.0, prm)
        near, cnt = _near_bed(c, m, x, reach, w)
        for e in range(cnt + 1):
            j = near[e] if e < cnt else FLOOR
            if j == i or _own_support(c, m, j) or (j != FLOOR and not _static(g, j)):
                continue
            if surface_gap(x[m], r, j, g.pos, g.radius, prm.length, prm.width) >= reach:
                continue
            npairs = _bed_pair(c, m, j, npairs, w)
            if npairs < 0:
                return c.pa.shape[0]
    return npairs


@jit
def _near_bed(c, m, x, reach, w):
    """Grains among which are all the resting or fixed grains within
    ``reach`` [m] (surface gap) of member ``m`` at ``x[m]``, and how many:
    ``c.nb[m]``, those within a wider gap of where they were gathered, while
    that still covers the reach (the gap to a grain changes by at most the
    member's displacement); else gathered afresh there, within three times
    the reach; else (more than ``NEAR_BED``) the cell grid's candidates
    (``w.scr.cand``). Gathering once per member and step rather than at
    every leg and pass keeps the searches' cost off large clusters."""
    g, prm, grid, scr = w.grains, w.prm, w.grid, w.scr
    moved = math.sqrt((x[m, 0] - c.xnb[m, 0]) ** 2 + (x[m, 1] - c.xnb[m, 1]) ** 2
                      + (x[m, 2] - c.xnb[m, 2]) ** 2)
    if c.nnb[m] >= 0 and moved + reach <= c.rnb[m]:
        return c.nb[m], c.nnb[m]
    i = c.m[m]
    r = g.radius[i]
    wide = 3.0 * reach
    rr = r + prm.r_max + wide
    cnt = max(gather(x[m, 0], x[m, 1], rr, x[m, 2] - rr, x[m, 2] + rr, grid.head, grid.nxt,
                     grid.dims, grid.sizes, scr.cand), 0)
    n = 0
    for e in range(cnt):
        j = scr.cand[e]
        # moving grains too: the caller asks which are resting or fixed now
        if j == i:
            continue
        if surface_gap(x[m], r, j, g.pos, g.radius, prm.length, prm.width) >= wide:
            continue
        if n >= NEAR_BED:
            c.nnb[m] = -1
            return scr.cand, cnt
        c.nb[m, n] = j
        n += 1
    c.nnb[m] = n
    c.rnb[m] = wide
    for q in range(3):
        c.xnb[m, q] = x[m, q]
    return c.nb[m], n


@jit
def _settled_pair(c, p, prm):
    """Does pair ``p`` take part in the positional and velocity problems?
    With ``step_end``, a member's contact with the bed that it did not press
    on when the leg began waits for :func:`_bed_impacts`; a held member's
    contacts with the bed are left as they were where its step began
    (:func:`_put_back_caged`)."""
    if not step_end(prm) or p < c.cnt[0]:
        return True
    return c.act[p] and not c.held[c.pa[p]] and not _own_support(c, c.pa[p], c.pj[p])


@jit
def _own_support(c, m, j):
    """Is grain ``j`` one of member ``m``'s supports? (Not one it has left:
    ``c.sups`` keeps those past ``c.k``.)"""
    return (c.k[m] >= 1 and j == c.sups[m, 0]) or (c.k[m] == 2 and j == c.sups[m, 1])


@jit
def _bed_pairs_of(c, npairs, m):
    """The pairs of member ``m`` with the bed, ``range(lo, hi)``: those after
    the members' pairs (``c.cnt[0]``) are in the order of their members
    (:func:`_activate`), so two bisections find them without a pass over
    the cluster's pairs."""
    lo, hi = c.cnt[0], npairs
    while lo < hi:
        mid = (lo + hi) // 2
        if c.pa[mid] < m:
            lo = mid + 1
        else:
            hi = mid
    end = lo
    hi = npairs
    while end < hi:
        mid = (end + hi) // 2
        if c.pa[mid] <= m:
            end = mid + 1
        else:
            hi = mid
    return lo, end


@jit
def _bed_impacts(c, nm, npairs, t, w):
    """Step-end mode: each member that has run into a resting or fixed grain
    (or the floor) besides its supports during the step, touching or
    overlapping it and approaching, meets it now: the impact of one grain on
    the bed (:func:`_impact`: out of the overlap, the restitution law,
    new supports after a damped impact), the deepest first, at most twice
    per member. Returns the number of pairs, those with the bed found afresh
    around the members' new supports."""
    gap_max = cluster_gap(w.prm)
    for m in range(nm):
        lo, hi = _bed_pairs_of(c, npairs, m)
        for _k in range(2):
            worst = gap_max
            jw = NONE
            for p in range(lo, hi):
                if c.act[p] or _own_support(c, m, c.pj[p]):
                    continue
                gap, vn, _d, _v2 = _pair_normal(c, p, c.x0, c.v0, w)
                if gap < worst and vn < 0.0:
                    worst = gap
                    jw = c.pj[p]
            if jw == NONE:
                break
            _impact(c, nm, npairs, m, jw, t, False, w)
    # a damped impact chose new supports, and a support it left can touch
    return _bed_pairs_afresh(c, nm, w)


@jit
def _bed_pairs_afresh(c, nm, w):
    """Step-end mode, where the step ends: the pairs of the members with the
    resting grains (and the floor) within reach of their state (``c.x0``,
    ``c.v0``) found again (:func:`_static_pairs_in_reach`), all of them in
    the problems that close the step: each takes part once it is within
    the cluster gap, touching or closed by the positional projection.
    Returns the number of pairs."""
    npairs = _static_pairs_in_reach(c, nm, c.x0, c.v0, w, c.cnt[0])
    for p in range(c.cnt[0], npairs):
        c.act[p] = True
    c.cnt[1] = npairs
    return npairs


@jit
def _member_gap(c, a, b, x, w):
    """Surface gap [m] of members ``a`` and ``b`` at states ``x``."""
    _dx, _dy, _dz, dist = _member_offset(a, b, x, w.prm)
    return dist - w.grains.radius[c.m[a]] - w.grains.radius[c.m[b]]


@jit
def _has_member_pair(c, a, b):
    """Is (a, b), ``a < b``, one of the cluster's pairs of members?"""
    for p in range(c.cnt[0]):
        if c.pa[p] == a and c.pb[p] == b:
            return True
    return False


@jit
def _member_pairs_met(c, nm, x_start, s_start, w):
    """Step-end mode, where the step ends: the pairs of members that were
    beyond each other's reach where the pairs were found (:func:`_gather`)
    but may have met since. A pair's gap shrinks by at most the sum of its
    members' displacements, and :func:`meet_reach` allowed each member
    ``s dt + g dt^2`` at its speed ``s`` at the step's start
    (``x_start`` (M, 3) [m], ``s_start`` (M,) [m/s]); only a member that
    moved farther (an impulse or an impact sped it up within the step) can
    close a pair that is not one. Each such member is paired with every
    other member now within the reach of their present speeds. Returns
    whether a pair was added (after the others of members, ``c.cnt[0]``;
    the pairs with the bed are then to be found afresh)."""
    prm = w.prm
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    added = False
    for a in range(nm):
        d2 = 0.0
        for q in range(3):
            d2 += (c.x0[a, q] - x_start[a, q]) ** 2
        if d2 <= (s_start[a] * prm.dt + gmag * prm.dt * prm.dt) ** 2:
            continue
        for b in range(nm):
            if b == a:
                continue
            lo, hi = min(a, b), max(a, b)
            if (_member_gap(c, a, b, c.x0, w) >= meet_reach(_speed(c.v0, a), _speed(c.v0, b), prm)
                    or _has_member_pair(c, lo, hi)):
                continue
            p = c.cnt[0]
            if p >= member_pair_cap(c, prm):
                w.ledger.stats[STAT_CLUSTER_PAIRS_DROPPED] += 1
                return added
            c.pa[p] = lo
            c.pb[p] = hi
            c.act[p] = True
            c.cnt[0] = p + 1
            added = True
    return added


@jit
def _apart_in_reach(c, nm, npairs, x_start, s_start, w):
    """Step-end mode, where the step ends: every member onto its supports and
    the pairs apart (:func:`_separate`). A grain the projection can close on
    is a pair only if it was within the member's reach (:func:`meet_reach`)
    where the pairs were found: a member moved by more than half its reach
    has its pairs with the bed found afresh and the projection done again,
    ``REACH_PASSES`` times at most; so has a member that a locked pair
    pushed off its supports (:func:`_release_locked`), whose supports are
    now grains it can be pushed into. Before each pass, the members that
    moved beyond their reach take the other members they can now meet as
    pairs (:func:`_member_pairs_met`). Returns the number of pairs."""
    prm, stats = w.prm, w.ledger.stats
    for _pass in range(REACH_PASSES):
        if _member_pairs_met(c, nm, x_start, s_start, w):
            npairs = _bed_pairs_afresh(c, nm, w)
        for m in range(nm):
            for q in range(3):
                c.xt[m, q] = c.x0[m, q]
        locked = stats[STAT_CLUSTER_LOCKED]
        _onto_own_supports(c, nm, c.x0, c.v0, w, w.scr.pend)
        _separate(c, nm, npairs, c.x0, c.v0, w, w.scr.pend)
        far = stats[STAT_CLUSTER_LOCKED] > locked
        for m in range(nm):
            d2 = 0.0
            for q in range(3):
                d2 += (c.x0[m, q] - c.xt[m, q]) ** 2
            if far or d2 > (0.5 * meet_reach(_speed(c.v0, m), 0.0, prm)) ** 2:
                far = True
                break
        if not far:
            break
        npairs = _bed_pairs_afresh(c, nm, w)
    return npairs


@jit
def _put_back_caged(c, nm, npairs, x_start, w):
    """Step-end mode, the fallback after :func:`_apart_in_reach`: a member
    still overlapping a resting or fixed grain by more than the tolerance
    is caged. No position near where it ended opens its contacts with the
    bed: it was pushed into a ring of resting grains a hair too tight for
    it (three contacts whose normals nearly share a plane and span it, so
    that every small move opens them only at second order), and the
    projection's pushes hand its overlap from one to the next. It goes back
    where its step began (``x_start`` (M, 3) [m]: its place when every
    grain visited before it in this step moved, so it overlaps nothing
    it did not overlap then) and stops there, its momentum booked as a
    fallback's and counted among the ``jams``; it is held there (infinite
    mass) while the other members are moved off it (the caller separates
    them again). A member that the projection cannot move off a held one
    (it is pressed between it and others) is caged the same way, at the
    next call. So is a member left more than the tolerance into a moving
    grain outside the cluster (:func:`_into_outside_mover`). At the step's
    end each comes to rest if its contacts hold it, else it moves on from
    rest. Returns whether any member was put back."""
    prm = w.prm
    put = False
    for p in range(npairs):
        a, b = c.pa[p], c.pb[p]
        if b >= 0:
            if c.held[a] and c.held[b]:
                continue
        elif not _settled_pair(c, p, prm):
            # a held member's bed pairs are not settled pairs either
            continue
        gap, _vn, _d, _v2 = _pair_normal(c, p, c.x0, c.v0, w)
        if gap >= -prm.tol:
            continue
        if b < 0 or c.held[b]:
            _hold_at_start(c, a, x_start, w)
        elif c.held[a]:
            _hold_at_start(c, b, x_start, w)
        else:
            # two free members the sequential pushes left overlapping:
            # both go back, where together they overlapped by no more than
            # at the step's start
            _hold_at_start(c, a, x_start, w)
            _hold_at_start(c, b, x_start, w)
        put = True
    nout = _outside_movers(c, nm, w)
    for m in range(nm):
        if nout > 0 and not c.held[m] and _into_outside_mover(c, m, nout, w):
            _hold_at_start(c, m, x_start, w)
            put = True
    return put


@jit
def _outside_movers(c, nm, w):
    """The moving grains of other clusters that a free member of this one
    might overlap, for :func:`_into_outside_mover`: those in the cells
    around the box of the free members' centres (``c.x0``, each by its
    minimum image from the first member's), widened by the largest free
    member's radius plus the largest grain's, the tolerance and the cell
    list's slack. One search for the cluster, where one per member cost
    some 7 % of the run time (docs/performance.md); it finds every grain
    that a member's own search would. Written to the front of ``scr.cand``;
    returns their number."""
    g, prm, grid, scr = w.grains, w.prm, w.grid, w.scr
    x0, y0 = c.x0[0, 0], c.x0[0, 1]
    lo_x, hi_x, lo_y, hi_y = x0, x0, y0, y0
    lo_z, hi_z = c.x0[0, 2], c.x0[0, 2]
    r = 0.0
    for m in range(nm):
        if c.held[m]:
            continue
        x = x0 + min_image(c.x0[m, 0] - x0, prm.length)
        y = y0 + min_image(c.x0[m, 1] - y0, prm.width)
        lo_x, hi_x = min(lo_x, x), max(hi_x, x)
        lo_y, hi_y = min(lo_y, y), max(hi_y, y)
        lo_z, hi_z = min(lo_z, c.x0[m, 2]), max(hi_z, c.x0[m, 2])
        r = max(r, g.radius[c.m[m]])
    reach = r + prm.r_max + prm.tol + w.slack
    cnt = gather_box(lo_x - reach, hi_x + reach, lo_y - reach, hi_y + reach, lo_z - reach,
                     hi_z + reach, grid.head, grid.nxt, grid.dims, grid.sizes, scr.cand)
    root = w.cl[ROOT, c.m[0]]
    k = 0
    for e in range(max(cnt, 0)):
        j = scr.cand[e]
        if _moving(g, j) and w.cl[ROOT, j] != root:
            scr.cand[k] = j
            k += 1
    return k


@jit
def _into_outside_mover(c, m, nout, w):
    """Does member ``m`` at ``c.x0[m]`` overlap one of the ``nout`` moving
    grains outside its cluster (``scr.cand``, :func:`_outside_movers`) by
    more than the tolerance? The projections move members apart from each
    other and from the bed only: a member squeezed between them and such a
    grain (one its step ended against, say) can be pushed into it. It is
    then caged like a member the bed cages (:func:`_put_back_caged`)."""
    g, prm, scr = w.grains, w.prm, w.scr
    x = c.x0[m]
    r = g.radius[c.m[m]]
    for e in range(nout):
        if surface_gap(x, r, scr.cand[e], g.pos, g.radius, prm.length, prm.width) < -prm.tol:
            return True
    return False


@jit
def _hold_at_start(c, m, x_start, w):
    """Member ``m`` back at ``x_start[m]`` [m], at rest and held
    (:func:`_put_back_caged`): a jam, its momentum booked as a fallback's."""
    g, prm = w.grains, w.prm
    w.ledger.stats[STAT_JAMS] += 1
    book(w.scr.pend, SRC_FALLBACK, -prm.rho_s * g.vol[c.m[m]], c.v0[m])
    for q in range(3):
        c.x0[m, q] = x_start[m, q]
        c.v0[m, q] = 0.0
    c.k[m] = 0
    c.held[m] = True


@jit
def _open_gap(c, npairs, x, v, w):
    """The smallest gap [m] at (x, v) among the pairs of members that did not
    press when the leg began, plus half a tolerance (``inf`` if none):
    negative once such a pair overlaps by half a tolerance, so that a pair
    the positional projection left within a tenth of one (:func:`_separate`)
    is not met again at once. A member meets a resting grain that it did not
    press on as one grain does: an impact, found by its collision search
    (:func:`_first_collision`)."""
    gmin = np.inf
    for p in range(c.cnt[0]):
        if not c.act[p]:
            gap, _vn, _d, _v2 = _pair_normal(c, p, x, v, w)
            gmin = min(gmin, gap)
    return gmin + 0.5 * w.prm.tol


@jit
def _settle(c, nm, npairs, x, v, t, w, imp, start):
    """The end of a cluster's leg at (x, v) at ``t``: onto the supports, pairs
    apart, no approach at touching pairs; then (``start``: for the leg that
    begins there, the pairs that press) the forces there. Returns
    ``(smallest support force [N], its member)`` (``inf, -1`` without
    supports; ``-inf`` for a degenerate pair)."""
    _onto_own_supports(c, nm, x, v, w, imp)
    _separate(c, nm, npairs, x, v, w, imp)
    cluster_impulses(c, nm, npairs, x, v, w, imp)
    if start:
        npairs = _activate(c, nm, x, v, w)
    if not cluster_accel(c, nm, npairs, x, v, t, w, c.acc):
        return -np.inf, int(c.tmp[0, 0])
    return _smallest_support_force(c, nm)


@jit
def _path(c, nm, npairs, x0, v0, t, s, x1, v1, w, imp):
    """The cluster's state a time ``s`` [s] into the leg from (x0, v0) at
    ``t``, settled, into (x1, v1) with its impulses in ``imp`` (the RK4 end
    before settling in ``c.xr``, ``c.vr``, for dense output); returns
    :func:`_settle`'s result."""
    if s == 0.0:
        for m in range(nm):
            for q in range(3):
                x1[m, q] = x0[m, q]
                v1[m, q] = v0[m, q]
        clear(imp)
    elif not cluster_rk4(c, nm, npairs, x0, v0, t, s, x1, v1, w, imp):
        return -np.inf, int(c.tmp[0, 0])
    for m in range(nm):
        for q in range(3):
            c.xr[m, q] = x1[m, q]
            c.vr[m, q] = v1[m, q]
    return _settle(c, nm, npairs, x1, v1, t + s, w, imp, False)


@jit
def _reselect(c, m, x, v, t, w):
    """Member ``m``'s supports afresh among its resting and fixed contacts
    at (x, v), for the force on it with its pairs' forces (``c.fi``), and
    onto them (booked in ``w.scr.pend``). Returns whether the choice was
    ambiguous (counted in ``ambiguous_contact_sets``)."""
    g, prm, scr = w.grains, w.prm, w.scr
    i = c.m[m]
    r = g.radius[i]
    kt = resting_contacts(i, x, r, g, w.grid, prm, w.slack, scr)
    if kt < 0:
        kt = 0
    force = c.tmp[3]
    grain_force(i, x, v, t, c.nwc[m], g, w.flow, prm, _member_scratch(c, m, scr), force)
    for q in range(3):
        force[q] += c.fi[m, q]
    best = np.empty(2, dtype=np.int64)
    n, amb = select_supports(i, force, v, kt, g.vol, prm, scr, best)
    if amb:
        w.ledger.stats[STAT_AMBIGUOUS] += 1
    for s in range(2):
        c.sups[m, s] = scr.idx[best[s]] if s < n else NONE
    c.k[m] = n
    onto_supports(i, x, v, c.sups[m], n, g, prm, c.nrm[m], scr.pend)
    return amb


@jit
def _impact(c, nm, npairs, m, j, tt, at_start, w):
    """Member ``m`` of the cluster at its state (``c.x0``, ``c.v0``) has met
    grain ``j`` outside the cluster, or the floor: set it just in contact and
    apply the impact (docs/engine.md, "Collisions"), then remove any
    approach the change gives its pairs. Returns ``CONTINUE`` or ``CUT``:
    the member would run on into a moving grain that stands where it is, or
    it met one at the very start of a leg (``at_start``: it presses on it,
    and would meet it again at once)."""
    g, prm, scr, stats = w.grains, w.prm, w.scr, w.ledger.stats
    i = c.m[m]
    r = g.radius[i]
    x0 = c.x0[m]
    v0 = c.v0[m]
    n_c, rj = just_in_contact(i, j, x0, c.sups[m], c.k[m], c.tmp[0:1], w)
    outcome = CONTINUE
    if _static(g, j):
        m_s = prm.rho_s * g.vol[i]
        m_n = normal_mass(i, g.vol, prm)
        vn = -(v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2])
        e = rebound_restitution(stokes_number(m_s, vn, prm.mu, reduced(r, rj)), prm)
        rebound = c.k[m] == 0 and e >= 0.0
        log_impact(w.ledger, tt, i, j, x0, vn, rebound, c.k[m])
        e_eff = e if rebound else 0.0
        app = impact_on_rest(v0, n_c, e_eff)
        book_contact_impulse(scr.pend, SRC_IMPACT_REST, m_s, m_n, m_n * (1.0 + e_eff) * app,
                             n_c)
        if c.k[m] == 0 and prm.friction > 0.0:
            tangential_impact(v0, n_c, m_n * (1.0 + e_eff) * app, m_n, m_s, prm, scr)
        if rebound:
            stats[STAT_REBOUNDS] += 1
        else:
            stats[STAT_DAMPED] += 1
            _reselect(c, m, x0, v0, tt, w)
    else:
        if _binary(i, j, v0, n_c, rj, w) or at_start:
            outcome = CUT
    cluster_impulses(c, nm, npairs, c.x0, c.v0, w, scr.pend)
    return outcome


@jit
def _gather(root, t, w):
    """The members of the cluster of ``root`` into ``w.clu`` with their
    states and supports (resting or fixed ones only: the others are members
    or will be met), their wake candidates and their pairs that can meet
    within the step. Returns ``(c, members, pairs)``: the work arrays (those
    of ``w.clu``, with a larger pool of wake candidates if it was full)."""
    g, prm, c = w.grains, w.prm, w.clu
    nm = 0
    i = w.cl[FIRST, root]
    while i != NONE:
        c.m[nm] = i
        c.row[i] = nm
        w.done[i] = True
        for q in range(3):
            c.x0[nm, q] = g.pos[i, q]
            c.v0[nm, q] = g.vel[i, q]
        if _speed(c.v0, nm) < prm.rest_speed:
            # a slow grain is a contact of its resting neighbours where it
            # starts (as for one grain's step)
            invalidate_around(c.x0[nm], g.radius[i], g, w.grid, prm, w.slack, w.verdicts.valid,
                              w.scr.cand)
        k = 0
        for s in range(g.state[i] - 1):
            sp = g.sup[i, s]
            if _static(g, sp):
                c.sups[nm, k] = sp
                k += 1
        for s in range(k, 2):
            c.sups[nm, s] = NONE
        c.k[nm] = k
        c.nnb[nm] = -1
        c.held[nm] = False
        nm += 1
        i = w.cl[NEXT, i]
    c = _wake_lists(c, nm, w)
    npairs = _member_pairs(c, nm, w, nm > GRID_PAIRS)
    c.cnt[0] = npairs
    c.cnt[1] = npairs
    return c, nm, npairs


@jit
def _wake_lists(c, nm, w):
    """Each member's wake candidates where its step begins (with a margin
    for the step's motion), one after another in the pool ``c.wc``: found
    in ``w.scr.wc`` and copied, burying grains at the end of the member's
    own slice as :func:`bedsim.core.wake.slice_wake` reads them. A pool
    that fills is doubled for this step (the work arrays returned with
    it)."""
    g, prm = w.grains, w.prm
    gmag = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    pool = c.wc
    src = w.scr.wc
    last = src.shape[0] - 1
    off = 0
    for m in range(nm):
        c.woff[m] = off
        c.nwc[m] = 0
        if not (prm.drag_on and prm.wake_on):
            continue
        vmag = math.sqrt(c.v0[m, 0] ** 2 + c.v0[m, 1] ** 2 + c.v0[m, 2] ** 2)
        margin = vmag * prm.dt + 10.0 * gmag * prm.dt * prm.dt + w.slack
        nwc = wake_list(c.m[m], c.x0[m], g.radius[c.m[m]], margin, g, w.grid, prm, w.scr)
        nb = src[last] if w.scr.fault[0] == 0 else 0
        size = nwc + nb + 1
        if off + size > pool.shape[0]:
            grown = np.empty(max(2 * pool.shape[0], off + size), dtype=np.int64)
            grown[:off] = pool[:off]
            pool = grown
        for q in range(nwc):
            pool[off + q] = src[q]
        end = off + size - 1
        pool[end] = nb
        for b in range(nb):
            pool[end - 1 - b] = src[last - 1 - b]
        c.nwc[m] = nwc
        off += size
    c.woff[nm] = off
    if pool is c.wc:
        return c
    return Cluster(*(c[:4] + (pool,) + c[5:]))


@jit
def member_row(c, nm, j):
    """Grain ``j``'s row among the ``nm`` members of the cluster in ``c``
    (-1: not a member)."""
    r = c.row[j]
    if r >= 0 and r < nm and c.m[r] == j:
        return r
    return -1


@jit
def _try_member_pair(c, a, b, npairs, cap, w):
    """Members ``a < b`` as pair ``npairs`` if they can meet within the step
    (:func:`meet_reach`). Returns the number of pairs."""
    c.pa[npairs] = a
    c.pb[npairs] = b
    gap, _vn, _d, _v2 = _pair_normal(c, npairs, c.x0, c.v0, w)
    if gap >= meet_reach(_speed(c.v0, a), _speed(c.v0, b), w.prm):
        return npairs
    if npairs >= cap:
        w.ledger.stats[STAT_CLUSTER_PAIRS_DROPPED] += 1
        return npairs
    return npairs + 1


@jit
def _member_pairs(c, nm, w, by_grid):
    """Every pair of members that can meet within the step (a member's
    collision search passes over the other members), ordered by the first
    member and then the second. ``by_grid``: each member's partners among
    the grains the cell grid holds within reach of the fastest member
    (the members stand where the step began, where the grid put them;
    ``w.slack`` covers the rest), sorted, instead of every other member.
    Returns the number of pairs."""
    cap = member_pair_cap(c, w.prm)
    npairs = 0
    if not by_grid:
        for a in range(nm):
            for b in range(a + 1, nm):
                npairs = _try_member_pair(c, a, b, npairs, cap, w)
        return npairs
    g, prm, grid, cand = w.grains, w.prm, w.grid, w.scr.cand
    s_max = 0.0
    for m in range(nm):
        s_max = max(s_max, _speed(c.v0, m))
    part = c.skip  # free until the collision searches
    for a in range(nm):
        x = c.x0[a]
        reach = (g.radius[c.m[a]] + prm.r_max + meet_reach(_speed(c.v0, a), s_max, prm)
                 + w.slack)
        k = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, grid.head, grid.nxt,
                   grid.dims, grid.sizes, cand)
        if k < 0:  # cannot happen (scr.cand holds every grain); never "no pairs"
            report_overflow(w.scr, OVERFLOW_CANDIDATES, c.m[a])
            return npairs
        nb = 0
        for p in range(k):
            b = member_row(c, nm, cand[p])
            if b > a:
                part[nb] = b
                nb += 1
        part[:nb].sort()
        prev = -1
        for q in range(nb):
            b = part[q]
            if b != prev:
                npairs = _try_member_pair(c, a, b, npairs, cap, w)
            prev = b
    return npairs


@jit
def _event_value(kind, c, nm, npairs, t, s, xe, ve, he, w):
    """The function whose sign change marks an event a time ``s`` [s] into
    the leg from (``c.x0``, ``c.v0``) at ``t``, on the cubic Hermite dense
    output toward the leg's unsettled RK4 end (``xe``, ``ve``) at ``he``
    (no new integration: the event's state is then integrated exactly):
    for ``LOSS`` the smallest support force [N] there (and its member), for
    ``CONTACT`` :func:`_open_gap` [m] (and -1). The state is left in
    (``c.xs``, ``c.vs``)."""
    for m in range(nm):
        hermite(c.x0[m], c.v0[m], xe[m], ve[m], he, s, c.xs[m])
        hermite_velocity(c.x0[m], c.v0[m], xe[m], ve[m], he, s, c.vs[m])
    if kind == CONTACT:
        return _open_gap(c, npairs, c.xs, c.vs, w), -1
    if not cluster_accel(c, nm, npairs, c.xs, c.vs, t + s, w, c.acc):
        return -np.inf, int(c.tmp[0, 0])
    return _smallest_support_force(c, nm)


@jit
def _smallest_support_force(c, nm):
    """The smallest of the members' support forces ``c.lam`` [N] and its
    member (``inf, -1`` without supports)."""
    lmin = np.inf
    mmin = -1
    for m in range(nm):
        for s in range(c.k[m]):
            if c.lam[m, s] < lmin:
                lmin = c.lam[m, s]
                mmin = m
    return lmin, mmin


@jit
def _locate(kind, c, nm, npairs, t, h, xe, ve, f_lo, f_hi, w):
    """The first time in ``(0, h]`` at which :func:`_event_value` of ``kind``
    turns negative on the leg toward the unsettled end (``xe``, ``ve``) at
    ``h``, from its values ``f_lo >= 0`` at 0 and ``f_hi < 0`` at ``h``:
    Illinois regula falsi to ``1e-9 dt``, a point within 1 % of the
    bracket's width from an end moved to that distance (as for one grain,
    :func:`bedsim.core.step.events.locate_loss`), bisection where a value
    is not finite. Returns the time just past it and the member there."""
    lo = 0.0
    hi = h
    m_hi = -1
    side = 0
    for _it in range(60):
        width = hi - lo
        if width < 1e-9 * w.prm.dt:
            break
        if math.isfinite(f_lo) and math.isfinite(f_hi) and f_lo > f_hi:
            mid = hi - f_hi * width / (f_hi - f_lo)
        else:
            mid = lo + 0.5 * width
        mid = min(max(mid, lo + 0.01 * width), hi - 0.01 * width)
        f, mm = _event_value(kind, c, nm, npairs, t, mid, xe, ve, h, w)
        if f < 0.0:
            hi = mid
            f_hi = f
            m_hi = mm
            if side == -1:
                f_lo *= 0.5
            side = -1
        else:
            lo = mid
            f_lo = f
            if side == 1:
                f_hi *= 0.5
            side = 1
    return hi, m_hi


@jit
def _locate_loss(c, nm, npairs, t, h, lmin0, lmin, w):
    """The first time in ``(0, h]`` at which a support force turns negative
    on the cluster's leg from (``c.x0``, ``c.v0``) at ``t`` (``lmin0 >= 0``
    at the start, ``lmin < 0`` at ``h``, where the leg's unsettled end is in
    ``c.xr``, ``c.vr``); the state just past it in (``c.x1``, ``c.v1``) with
    its impulses in ``c.imp[0]``. Returns ``(time, member)``."""
    hi, m_hi = _locate(LOSS, c, nm, npairs, t, h, c.xr, c.vr, lmin0, lmin, w)
    lmin, mm = _path(c, nm, npairs, c.x0, c.v0, t, hi, c.x1, c.v1, w, c.imp[0])
    return hi, (mm if lmin < 0.0 else m_hi)


@jit
def _skip_list(c, nm, npairs, m, prm):
    """The grains besides the other members (their contacts are the
    cluster's pairs; :func:`member_row`) that member ``m``'s collision
    search passes over, into ``c.skip``: the resting grains it pressed on
    when the leg began (held by the pairs' forces, not met afresh); with
    ``step_end``, all its pairs with the bed and the supports it has left.
    Returns how many."""
    n = 0
    lo, hi = _bed_pairs_of(c, npairs, m)
    for p in range(lo, hi):
        if c.act[p] or step_end(prm):
            c.skip[n] = c.pj[p]
            n += 1
    if step_end(prm):
        # supports a member has let go inside the step (a locked pair's
        # push, :func:`_release_locked`): touching, not among its pairs
        # until they are found afresh, and met where the step ends
        for s in range(c.k[m], 2):
            if c.sups[m, s] != NONE:
                c.skip[n] = c.sups[m, s]
                n += 1
    return n


@jit
def _first_collision(c, nm, npairs, s_end, w):
    """The first new contact of any member with a grain outside the cluster
    or the floor along its leg of ``s_end`` [s] from ``c.x0`` to ``c.x1``
    (not the resting grains it presses on: :func:`_skip_list`).
    Returns ``(s, member, grain)``; ``s = inf`` if none."""
    s_col = np.inf
    m_col = -1
    j_col = NONE
    xs = c.tmp[3]
    for m in range(nm):
        n_skip = _skip_list(c, nm, npairs, m, w.prm)
        ctx = _member_ctx(c, m, w)
        s, j = earliest_collision(c.x0[m], c.v0[m], s_end, c.x1[m], c.v1[m], ctx, w.grid,
                                  w.slack, xs, c.skip, n_skip, c.row, c.m, nm)
        if j != NONE and s < s_col:
            s_col, m_col, j_col = s, m, j
    return s_col, m_col, j_col


@jit
def advance_cluster(root, t, w):
    """The cluster of ``root`` through the step that begins at ``t`` [s]: its
    members advanced together (module docstring), every event in time
    order, written back at the step's end (or where it was cut)."""
    prm, stats, c = w.prm, w.ledger.stats, w.clu
    # the phases' cycles: the members with their wakes and pairs; the legs'
    # starts (supports, forces); the paths; the collision searches; the
    # impacts; the step's end
    c0 = cycles()
    c, nm, npairs = _gather(root, t, w)
    stats[STAT_CLUSTER_STEPS] += 1
    stats[STAT_CLUSTER_MEMBERS] += nm
    stats[STAT_MOVING_STEPS] += nm
    # where each member began, and its speed there: what the pairs of
    # members were found from (:func:`_member_pairs_met`)
    x_start = np.empty((nm, 3))
    s_start = np.empty(nm)
    for m in range(nm):
        for q in range(3):
            x_start[m, q] = c.x0[m, q]
        s_start[m] = _speed(c.v0, m)
    clear(w.scr.pend)
    cluster_impulses(c, nm, npairs, c.x0, c.v0, w, w.scr.pend)
    h = prm.dt
    tt = t
    reselected = np.zeros(nm, dtype=np.bool_)
    ended = False
    c1 = cycles()
    stats[PHASE_WAKE] += c1 - c0
    for _ev in range(CLUSTER_EVENTS * nm):
        stats[STAT_CLUSTER_LEGS] += 1
        # supports that do not push where the leg starts are chosen afresh
        lmin0, m0 = _settle(c, nm, npairs, c.x0, c.v0, tt, w, w.scr.pend, True)
        npairs = c.cnt[1]
        c0 = cycles()
        stats[PHASE_SUPPORTS] += c0 - c1
        c1 = c0
        if lmin0 == -np.inf:
            stats[STAT_DEGENERATE] += 1
            c.k[m0] = 1
            continue
        if lmin0 < 0.0 and not reselected[m0]:
            reselected[m0] = True
            stats[STAT_LOSSES] += 1
            _reselect(c, m0, c.x0[m0], c.v0[m0], tt, w)
            c1 = cycles()
            stats[PHASE_SUPPORTS] += c1 - c0
            continue
        lmin, mloss = _path(c, nm, npairs, c.x0, c.v0, tt, h, c.x1, c.v1, w, c.imp[0])
        if lmin == -np.inf:
            stats[STAT_DEGENERATE] += 1
            c.k[mloss] = 1
            continue
        s_end = h
        if lmin < 0.0 and lmin0 >= 0.0 and not step_end(prm):
            s_end, mloss = _locate_loss(c, nm, npairs, tt, h, lmin0, lmin, w)
        # a pair that did not press meets inside the leg: the leg ends there
        # (the next one starts with their approach removed, pressing)
        xe, ve = c.xr, c.vr  # the full leg's own RK4 end
        if s_end < h:
            cluster_rk4(c, nm, npairs, c.x0, c.v0, tt, s_end, c.xt, c.vt, w, c.imp[1])
            xe, ve = c.xt, c.vt
        g_end = np.inf if step_end(prm) else _open_gap(c, npairs, xe, ve, w)
        if g_end < 0.0:
            s_pair, _m = _locate(CONTACT, c, nm, npairs, tt, s_end, xe, ve,
                                 _open_gap(c, npairs, c.x0, c.v0, w), g_end, w)
            _path(c, nm, npairs, c.x0, c.v0, tt, s_pair, c.x1, c.v1, w, c.imp[0])
            s_end = s_pair
            lmin = 0.0  # (no support lost)
        c1 = cycles()
        stats[PHASE_INTEGRATE] += c1 - c0
        s_col, m_col, j_col = _first_collision(c, nm, npairs, s_end, w)
        c0 = cycles()
        stats[PHASE_COLLIDE] += c0 - c1
        if j_col != NONE and s_col <= s_end:
            _path(c, nm, npairs, c.x0, c.v0, tt, s_col, c.x1, c.v1, w, c.imp[0])
            s_end = s_col
        c1 = cycles()
        stats[PHASE_INTEGRATE] += c1 - c0
        add_into(w.scr.pend, c.imp[0])
        for m in range(nm):
            for q in range(3):
                c.x0[m, q] = c.x1[m, q]
                c.v0[m, q] = c.v1[m, q]
        h -= s_end
        tt += s_end
        if j_col != NONE and s_col <= s_end:
            reselected[:] = False
            cut = _impact(c, nm, npairs, m_col, j_col, tt, s_col == 0.0, w) == CUT
            c0 = cycles()
            stats[PHASE_IMPACT] += c0 - c1
            c1 = c0
            if cut:
                stats[STAT_CLUSTER_CUTS] += 1
                ended = True
                break
        elif lmin < 0.0 and mloss >= 0 and h > 0.0:
            stats[STAT_LOSSES] += 1
            reselected[:] = False
            reselected[mloss] = True
            _reselect(c, mloss, c.x0[mloss], c.v0[mloss], tt, w)
            c0 = cycles()
            stats[PHASE_SUPPORTS] += c0 - c1
            c1 = c0
        if h <= 0.0:
            ended = True
            break
    if not ended:
        stats[STAT_CLUSTER_CAP] += 1
    c0 = cycles()
    stats[PHASE_INTEGRATE] += c0 - c1  # (the last leg's bookkeeping)
    # an impact or a new choice of supports at the end moved a member: its
    # pairs apart again, and no approach among them
    if step_end(prm):
        npairs = _bed_impacts(c, nm, npairs, tt, w)
        npairs = _apart_in_reach(c, nm, npairs, x_start, s_start, w)
        for _round in range(PUT_BACK_ROUNDS):
            if not _put_back_caged(c, nm, npairs, x_start, w):
                break
            _separate(c, nm, npairs, c.x0, c.v0, w, w.scr.pend)
    else:
        _onto_own_supports(c, nm, c.x0, c.v0, w, w.scr.pend)
        _separate(c, nm, npairs, c.x0, c.v0, w, w.scr.pend)
    cluster_impulses(c, nm, npairs, c.x0, c.v0, w, w.scr.pend)
    c1 = cycles()
    stats[PHASE_STEP_END] += c1 - c0
    _write_back(c, nm, x_start, w)
    held = cluster_gap(prm)
    for m in range(nm):
        settle_end(c.m[m], t, c.v0[m], w, held)
    stats[PHASE_SETTLE] += cycles() - c1


@jit
def _write_back(c, nm, x_start, w):
    """Every member at its state, on its supports, wrapped into the box; the
    cluster's impulses into the ledger."""
    g = w.grains
    for m in range(nm):
        i = c.m[m]
        for q in range(3):
            g.pos[i, q] = c.x0[m, q]
            g.vel[i, q] = c.v0[m, q]
        for s in range(2):
            g.sup[i, s] = c.sups[m, s] if s < c.k[m] else NONE
        g.state[i] = 1 + c.k[m]
        wrap_and_count(i, x_start[m, 0], g, w.prm, w.ledger.crossing)
    add_into(w.ledger.impulse, w.scr.pend)
    clear(w.scr.pend)
