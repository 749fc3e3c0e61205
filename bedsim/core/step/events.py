"""Events inside one leg of a moving grain's step (docs/engine.md, "Events
inside a step"): the first new contact along the swept path, the instant a
support lets go, the exact state at a contact, and the last guard against a
step that would end deeper in a neighbour.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.geometry import min_image, surface_gap
from bedsim.core.jit import jit
from bedsim.core.neighbours import gather
from bedsim.core.state import FLOOR, NONE
from bedsim.core.step.buffers import OVERFLOW_CANDIDATES, report_overflow
from bedsim.core.step.integrate import hermite, path_point, settle_on_supports
from bedsim.core.step.momentum import clear, copy_into
from bedsim.core.step.supports import holds_value, is_row

LEFT_SAMPLES = 10
"""Times at which a touching contact penetrated later in a leg is tested
for a gap still open (:func:`_left_contact`): ``s / 2``, ``s / 4``, ...,
``s / 1024`` of the time ``s`` at which it was found penetrated."""

TOUCHING_SLOTS = 8
"""Contacts a moving grain already touches that the collision search keeps
apart (tested for penetration after the search)."""


@jit
def deepens_overlap(i, x_new, x_old, g, grid, prm, slack, cand):
    """Would moving grain ``i`` from ``x_old`` to ``x_new`` leave it deeper
    than ``collisions.tolerance`` [m] in another grain or the floor, and
    deeper than it was at ``x_old``? The events of a step each keep their own
    contact, but a projection onto new supports or a push-out out of one
    contact moves the grain along a direction no other touching contact was
    asked about; in a grain wedged by four contacts that motion goes into a
    third one (nanometres per step, which repeated starts and stops add up)."""
    pos, radius = g.pos, g.radius
    r = radius[i]
    reach = r + prm.r_max + prm.tol + slack
    m = gather(x_new[0], x_new[1], reach, x_new[2] - reach, x_new[2] + reach, grid.head,
               grid.nxt, grid.dims, grid.sizes, cand)
    for p in range(max(m, 0)):
        j = cand[p]
        if j == i:
            continue
        g_new = surface_gap(x_new, r, j, pos, radius, prm.length, prm.width)
        if g_new < -prm.tol and g_new < surface_gap(x_old, r, j, pos, radius, prm.length,
                                                    prm.width):
            return True
    return x_new[2] - r < -prm.tol and x_new[2] < x_old[2]


@jit
def _locate_contact(r, j, x0, v0, x1, v1, hs, s_lo, s_hi, g, prm, xs):
    """Bisection on the leg's dense output for the first time in
    ``[s_lo, s_hi]`` (the gap is not negative at ``s_lo``: at least the
    tolerance for a new contact from the leg's start, or open again for a
    touching contact, :func:`_left_contact`; and negative at ``s_hi``) at
    which the gap of a grain of radius ``r`` to ``j`` falls below the
    contact tolerance. Returns ``s_lo`` itself only where the bracket
    closes first."""
    lo = s_lo
    hi = s_hi
    for _it in range(100):
        mid = 0.5 * (lo + hi)
        hermite(x0, v0, x1, v1, hs, mid, xs)
        gap = surface_gap(xs, r, j, g.pos, g.radius, prm.length, prm.width)
        if gap < 0.0:
            hi = mid
        elif gap < prm.tol:
            return mid
        else:
            lo = mid
        if hi - lo < 1e-13 * prm.dt:
            break
    return lo


@jit
def _left_contact(r, j, x0, v0, x1, v1, hs, s_neg, g, prm, xs):
    """A touching contact ``j`` that the leg's dense output penetrates beyond
    the tolerance at ``s_neg`` [s]: the latest of the times ``s_neg / 2^n``
    (n = 1..LEFT_SAMPLES) at which the gap was still open (not negative),
    or -1 if none. Then the grain meets ``j`` inside the leg, a new
    contact, not one that blocks it at the leg's start. Two causes: a
    grain rolling on two supports nearly tangent to a third contact leaves
    it at first order and meets it again at second order (the arc about
    the supports' axis curves back into it); and a grain starting from
    rest at its threshold, whose supports were consistent at the leg's
    start, is turned into the third contact as the flow speeds up within
    the leg."""
    s = s_neg
    for _n in range(LEFT_SAMPLES):
        s *= 0.5
        hermite(x0, v0, x1, v1, hs, s, xs)
        if surface_gap(xs, r, j, g.pos, g.radius, prm.length, prm.width) >= 0.0:
            return s
    return -1.0


@jit
def exact_contact(j, x0, v0, t, s_col, ctx, xs, vs, x1, v1, lam):
    """The state at the contact with ``j`` located at ``s_col`` [s] on the
    leg's dense output, computed exactly (an RK4 step of that length) into
    ``(x1, v1)``. Where the exact state overlaps ``j`` (the dense output
    misses it by O(dt^4): micrometres at dt = 2 ms for a grain starting
    from rest), the contact is located again on exact states, by bisection
    in ``(0, s_col)``, to a gap in ``[0, tol)``, so that no push-out along
    the new normal can drive the grain into a third one. Returns the
    contact time. The leg's impulses go with its state: those of (x1, v1)
    in ``ctx.scr.imp[0]``, of the trial state (xs, vs) in ``ctx.scr.imp[1]``."""
    g = ctx.grains
    prm = ctx.prm
    imp = ctx.scr.imp
    path_point(x0, v0, t, s_col, ctx, x1, v1, lam, imp[0])
    r = g.radius[ctx.i]
    if surface_gap(x1, r, j, g.pos, g.radius, prm.length, prm.width) >= 0.0:
        return s_col
    lo = 0.0
    hi = s_col
    for _it in range(60):
        s = 0.5 * (lo + hi)
        path_point(x0, v0, t, s, ctx, xs, vs, lam, imp[1])
        gap = surface_gap(xs, r, j, g.pos, g.radius, prm.length, prm.width)
        if gap < 0.0:
            hi = s
            continue
        lo = s
        for q in range(3):
            x1[q] = xs[q]
            v1[q] = vs[q]
        copy_into(imp[0], imp[1])
        if gap < prm.tol or hi - lo < 1e-13 * prm.dt:
            return s
    # not bracketed to the tolerance (it cannot happen while the leg starts
    # outside j): keep the state at lo, outside j
    if lo == 0.0:
        for q in range(3):
            x1[q] = x0[q]
            v1[q] = v0[q]
        clear(imp[0])
    return lo


@jit
def earliest_collision(x0, v0, hs, x_end, v_end, ctx, grid, slack, xs, skip, n_skip, row,
                       members, nm):
    """The first new contact along the leg of grain ``ctx.i`` from (x0, v0) of
    duration ``hs`` [s] ending at (x_end, v_end): a grain (resting or moving,
    but not its supports, nor the other ``nm`` members ``members`` of its
    cluster, found by their ``row``, nor the ``n_skip`` grains in ``skip``:
    resting grains a member presses on or meets where the cluster's step
    ends) or the floor (unless it is a support or in ``skip``).

    Candidates are found along the swept chord, widened by a bound on the
    path's deviation from it, so a grain fast enough to pass a neighbour
    within the step still meets it. Each candidate is tested only inside
    the window before the earliest contact found so far (so the result does
    not depend on the order the cells are searched in, even when the leg's
    end overlaps several grains). Returns ``(s, j)``; ``s = inf`` if none.
    """
    g = ctx.grains
    prm = ctx.prm
    pos, radius = g.pos, g.radius
    sups, k = ctx.sups, ctx.k
    i = ctx.i
    cand = ctx.scr.cand
    length, width = prm.length, prm.width
    r = radius[i]
    sag = 0.0
    for q in range(3):
        sag += (v_end[q] - v0[q]) ** 2
    sag = 0.125 * math.sqrt(sag) * hs + prm.tol
    seg = np.empty(3)
    mid = np.empty(3)
    seglen2 = 0.0
    for q in range(3):
        seg[q] = x_end[q] - x0[q]
        mid[q] = 0.5 * (x_end[q] + x0[q])
        seglen2 += seg[q] * seg[q]
    reach = 0.5 * math.sqrt(seglen2) + r + prm.r_max + sag + slack
    m = gather(mid[0], mid[1], reach, mid[2] - reach, mid[2] + reach, grid.head, grid.nxt,
               grid.dims, grid.sizes, cand)
    best_s = np.inf
    best_j = NONE
    if m < 0:  # cannot happen (scr.cand holds every grain); never "no collision"
        report_overflow(ctx.scr, OVERFLOW_CANDIDATES, ctx.i)
        return best_s, best_j
    touching = np.empty(TOUCHING_SLOTS, dtype=np.int64)
    touch_uu = np.empty(TOUCHING_SLOTS)
    n_touch = 0
    for p in range(m):
        j = cand[p]
        if j == i:
            continue
        if holds_value(sups, k, j) or is_row(row, members, nm, j) or holds_value(skip, n_skip, j):
            continue
        # nearest image of j to the start, and the chord's closest approach
        cx = x0[0] - min_image(x0[0] - pos[j, 0], length)
        cy = x0[1] - min_image(x0[1] - pos[j, 1], width)
        cz = pos[j, 2]
        rx, ry, rz = cx - x0[0], cy - x0[1], cz - x0[2]
        uu = 0.0
        if seglen2 > 0.0:
            uu = min(1.0, max(0.0, (rx * seg[0] + ry * seg[1] + rz * seg[2]) / seglen2))
        dx, dy, dz = x0[0] + uu * seg[0] - cx, x0[1] + uu * seg[1] - cy, x0[2] + uu * seg[2] - cz
        d = r + radius[j]
        if math.sqrt(dx * dx + dy * dy + dz * dz) > d + sag:
            continue
        if surface_gap(x0, r, j, pos, radius, length, width) < prm.tol:
            # Touching already: a contact, not a new collision. The choice of
            # supports keeps the grain from accelerating into it; only a
            # penetration beyond the tolerance (round-off, curvature) is an
            # impact, resolved at once, unless the gap stayed open for a
            # while (then it meets it inside the leg). Tested after the loop,
            # over the window that the earliest new contact leaves.
            if n_touch < touching.shape[0]:
                touching[n_touch] = j
                touch_uu[n_touch] = uu
                n_touch += 1
            elif surface_gap(x_end, r, j, pos, radius, length, width) < -prm.tol:
                best_s = 0.0
                best_j = j
            continue
        # a time before the earliest contact found so far at which the gap
        # is negative (the end of that window, or the chord's closest
        # approach inside it); none: j is not met first
        s_neg = -1.0
        s_hi = min(hs, best_s)
        if s_hi == hs:
            g_hi = surface_gap(x_end, r, j, pos, radius, length, width)
        else:
            hermite(x0, v0, x_end, v_end, hs, s_hi, xs)
            g_hi = surface_gap(xs, r, j, pos, radius, length, width)
        if g_hi < 0.0:
            s_neg = s_hi
        elif 0.0 < uu * hs < s_hi:
            hermite(x0, v0, x_end, v_end, hs, uu * hs, xs)
            if surface_gap(xs, r, j, pos, radius, length, width) < 0.0:
                s_neg = uu * hs
        if s_neg < 0.0:
            continue
        sj = _locate_contact(r, j, x0, v0, x_end, v_end, hs, 0.0, s_neg, g, prm, xs)
        if sj < best_s:
            best_s = sj
            best_j = j
    # a touching contact penetrated beyond the tolerance where the window
    # ends (where the next leg starts) or at the chord's closest approach
    s_hi = min(hs, best_s)
    x_hi = x_end
    if s_hi < hs and (n_touch > 0 or x_end[2] - r < 0.0):
        hermite(x0, v0, x_end, v_end, hs, s_hi, mid)  # mid is free after the gather
        x_hi = mid
    s_re = np.inf
    j_re = NONE
    # none if a contact was met at the leg's start already (a touching
    # contact beyond the slots, penetrated at the end): that one is the answer
    if best_s > 0.0:
        for p in range(n_touch):
            j = touching[p]
            s_neg = s_hi
            gap = surface_gap(x_hi, r, j, pos, radius, length, width)
            if gap >= -prm.tol and 0.0 < touch_uu[p] * hs < s_hi:
                s_neg = touch_uu[p] * hs
                hermite(x0, v0, x_end, v_end, hs, s_neg, xs)
                gap = surface_gap(xs, r, j, pos, radius, length, width)
            if gap >= -prm.tol:
                continue
            s_sep = _left_contact(r, j, x0, v0, x_end, v_end, hs, s_neg, g, prm, xs)
            if s_sep < 0.0:
                best_s = 0.0
                best_j = j
                break
            sj = _locate_contact(r, j, x0, v0, x_end, v_end, hs, s_sep, s_neg, g, prm, xs)
            if sj < s_re:
                s_re = sj
                j_re = j
    if s_re < best_s:
        best_s = s_re
        best_j = j_re
    skip_floor = holds_value(sups, k, FLOOR) or holds_value(skip, n_skip, FLOOR)
    if not skip_floor and x_end[2] - r < 0.0:
        if x0[2] - r < prm.tol:
            sf = 0.0 if x_hi[2] - r < -prm.tol else np.inf
        else:
            sf = _locate_contact(r, FLOOR, x0, v0, x_end, v_end, hs, 0.0, hs, g, prm, xs)
        if sf < best_s:
            best_s = sf
            best_j = FLOOR
    return best_s, best_j


@jit
def locate_loss(x0, v0, t, h, lmin_h, ctx, xs, vs, x1, v1, lam):
    """The instant in ``(0, h]`` where the smallest normal force ``lmin(s)``
    [N] turns negative on the leg's path (``lmin_h < 0`` at ``h``, where the
    leg's end state is in ``(x1, v1)``). Returns the first sampled time just
    past it (so the contact is lost there, not still marginally held),
    within ``1e-9 dt``, and leaves the state there in ``(x1, v1)``.

    Returns 0 (the state at the leg's start in ``(x1, v1)``) when the
    force does not push at the start either: the contact is not held at
    all (a tie of the support choice, decided by round-off).

    Illinois regula falsi on the bracket ``lmin(lo) >= 0 > lmin(hi)``:
    superlinear where ``lmin`` is smooth; a point within 1 % of the
    bracket's width from an end is moved to that distance, so the bracket
    shrinks at least to 99 % per sample. Every sample is an exact path
    point (:func:`bedsim.core.step.integrate.path_point`); the impulses go
    with the states, as in :func:`exact_contact`."""
    prm = ctx.prm
    imp = ctx.scr.imp
    for q in range(3):
        xs[q] = x0[q]
        vs[q] = v0[q]
    clear(imp[1])
    flo = settle_on_supports(xs, vs, t, ctx, lam, imp[1])
    if not flo > 0.0:
        for q in range(3):
            x1[q] = xs[q]
            v1[q] = vs[q]
        copy_into(imp[0], imp[1])
        return 0.0
    lo = 0.0
    hi = h
    fhi = lmin_h
    side = 0
    for _it in range(60):
        if hi - lo < 1e-9 * prm.dt:
            break
        w = hi - lo
        mid = hi - fhi * w / (fhi - flo)
        mid = min(max(mid, lo + 0.01 * w), hi - 0.01 * w)
        f = path_point(x0, v0, t, mid, ctx, xs, vs, lam, imp[1])
        if f < 0.0:
            hi = mid
            fhi = f
            for q in range(3):
                x1[q] = xs[q]
                v1[q] = vs[q]
            copy_into(imp[0], imp[1])
            if side == -1:
                flo *= 0.5
            side = -1
        else:
            lo = mid
            flo = f
            if side == 1:
                fhi *= 0.5
            side = 1
    return hi
