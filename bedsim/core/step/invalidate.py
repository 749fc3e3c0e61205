"""Dropping the cached verdicts of resting grains that a move can change.

A resting grain's verdict depends only on its contacts, its wake makers and
the local velocity (docs/engine.md, "Shortcuts"). Grains that move or stop
invalidate the cached verdicts of the grains they touch, before or after the
move, and of those whose wake they enter; a grain that starts or stops,
those below it whose slices it buries or buried. A grain that only comes
near cannot change a verdict.
"""

from __future__ import annotations

import math

from bedsim.core.contacts import GAP_TOLERANCES
from bedsim.core.geometry import min_image, surface_gap
from bedsim.core.jit import jit
from bedsim.core.neighbours import gather, gather_box
from bedsim.core.state import RESTING, STALE, WAKE
from bedsim.core.step.supports import holds_value
from bedsim.core.wake import buried_code, is_buried, lies_above, section_ratio

TOUCH_TOL_SCALE = GAP_TOLERANCES
"""A grain within this many ``collisions.tolerance`` of a resting grain may
be among its contacts (a located impact can leave a gap just over one
tolerance, on a slow approach)."""


@jit
def _all_stale(valid):
    for j in range(valid.shape[0]):
        valid[j] = STALE


@jit
def invalidate_around(x, r, g, grid, prm, slack, valid, cand):
    """Drop the cached verdicts ``valid`` (N,) of resting grains that a grain
    of radius ``r`` [m] at ``x`` touches (gap below ``TOUCH_TOL_SCALE``
    tolerances).

    A resting grain's verdict depends on its contact set only. A grain that
    moves changes that set just where it touched the resting grain before
    the move or touches it after, so the callers pass both places (the
    start of the step, and where the grain ends up). A superset of contacts
    only widens the cone of contact normals, so a grain that comes closer
    without touching changes nothing."""
    reach = r + prm.r_max + prm.tol + slack
    m = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, grid.head, grid.nxt, grid.dims,
               grid.sizes, cand)
    if m < 0:
        m = 0
        _all_stale(valid)
    touch = TOUCH_TOL_SCALE * prm.tol
    for p in range(m):
        j = cand[p]
        if valid[j] != STALE and surface_gap(x, r, j, g.pos, g.radius, prm.length,
                                             prm.width) < touch:
            valid[j] = STALE


@jit
def _covers(i, j, zeta_s, pos, radius, prm):
    """Does grain ``i`` lie above the face point of slice ``zeta_s`` of grain
    ``j`` (the point of :func:`bedsim.core.wake.slice_wake`)?"""
    rj = radius[j]
    xface = pos[j, 0] - rj * math.sqrt(max(0.0, 1.0 - zeta_s * zeta_s))
    return lies_above(i, xface, pos[j, 1], pos[j, 2] + rj * zeta_s, pos, radius, prm.length,
                      prm.width)


@jit
def invalidate_below(i, g, grid, zeta, prm, slack, ver, cand):
    """Grain ``i`` started or stopped moving, so it stopped or started
    burying slices below it (``wake.buried: sheltered``): mark ``WAKE`` the
    cached verdicts (``ver``, :class:`bedsim.core.records.Verdicts`) of the
    resting grains with a slice it buried or now buries."""
    if not (prm.drag_on and prm.wake_on and prm.bury):
        return
    pos, radius = g.pos, g.radius
    valid, makers = ver.valid, ver.makers
    x = pos[i]
    r = radius[i]
    # a buried slice's face point lies within r of x (in x and y), and the
    # face of grain j lies between x_j - r_j and x_j
    m = gather_box(x[0] - r - slack, x[0] + r + prm.r_max + slack, x[1] - r - slack,
                   x[1] + r + slack, 0.0, x[2] + r + prm.r_max + slack,
                   grid.head, grid.nxt, grid.dims, grid.sizes, cand)
    if m < 0:
        _all_stale(valid)
        return
    code = buried_code(i)
    for p in range(m):
        j = cand[p]
        if j == i or valid[j] == STALE or valid[j] == WAKE or g.state[j] < RESTING:
            continue
        for s in range(zeta.shape[0]):
            if makers[j, s] == code or (not is_buried(makers[j, s])
                                        and _covers(i, j, zeta[s], pos, radius, prm)):
                valid[j] = WAKE
                break


@jit
def invalidate_wake(i, g, grid, zeta, prm, slack, ver, cand):
    """Mark ``WAKE`` the cached verdicts of resting grains downstream whose
    wake grain ``i`` (where it is now) makes or now beats (a smaller
    ``l_d / h_p`` on some slice): only their drag can have changed."""
    if not (prm.drag_on and prm.wake_on):
        return
    pos, radius = g.pos, g.radius
    valid, makers, ratios = ver.valid, ver.makers, ver.ratios
    x = pos[i]
    r = radius[i]
    # a grain j it shades has its face 0 < l_d <= search downstream of it
    # and a slice within r of its height, so |z_j - z| < r + r_j; the slack
    # covers where it made j's wake one step ago
    m = gather_box(x[0] - slack, x[0] + prm.wake_search + prm.r_max + slack,
                   x[1] - r - slack, x[1] + r + slack,
                   x[2] - r - prm.r_max - slack, x[2] + r + prm.r_max + slack,
                   grid.head, grid.nxt, grid.dims, grid.sizes, cand)
    if m < 0:
        _all_stale(valid)
        return
    for p in range(m):
        j = cand[p]
        if j == i or valid[j] == STALE or valid[j] == WAKE or g.state[j] != RESTING:
            continue
        dy = min_image(pos[i, 1] - pos[j, 1], prm.width)
        if abs(dy) >= r + slack:
            # i misses j's line of slices, and missed it where it was when j
            # was looked at (had i made j's wake since, j would be stale)
            continue
        if holds_value(makers[j], zeta.shape[0], i):
            valid[j] = WAKE
            continue
        if dy * dy >= r * r:
            continue  # i shades none of j's slices
        hw = math.sqrt(r * r - dy * dy)
        rj = radius[j]
        for s in range(zeta.shape[0]):
            xface = pos[j, 0] - rj * math.sqrt(max(0.0, 1.0 - zeta[s] * zeta[s]))
            q, _l, _h = section_ratio(xface, pos[j, 2] + rj * zeta[s], i, hw, pos, prm.length,
                                      prm.wake_search)
            if q < ratios[j, s]:
                valid[j] = WAKE
                break


@jit
def neighbours_changed(i, g, grid, zeta, prm, slack, ver, cand):
    """Grain ``i`` started or stopped moving: drop the cached verdicts of the
    grains it touches, of those whose wake it makes and of those it buries."""
    invalidate_around(g.pos[i], g.radius[i], g, grid, prm, slack, ver.valid, cand)
    invalidate_below(i, g, grid, zeta, prm, slack, ver, cand)
    invalidate_wake(i, g, grid, zeta, prm, slack, ver, cand)
