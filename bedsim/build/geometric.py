"""Sequential deposition of a bed: the geometric, quasi-static builder.

Grains are dropped one at a time, in the order drawn, from random horizontal
positions into the periodic box with the flow off. Each grain then follows
the steepest admissible descent until it rests stably (Visscher & Bolsterli
1972, Nature 239, 504; the paper's "Simulations" section describes the same
sequence integrated dynamically with every impact damped):

1. It falls vertically until it touches a grain or the floor.
2. With contacts ``n_j`` it moves along ``d = g + sum_j lam_j n_j``, the
   projection of gravity onto the directions that push into no contact
   (``bedsim.contacts.descent_direction``); the supports with ``lam_j > 0``
   are the ones it rolls on. On one sphere it follows the meridian (a great
   circle), on two spheres the circle on which it touches both.
3. Each leg ends at the first event, found in closed form: a new contact
   (sphere or floor), the normal force of a support falling to zero (the
   equator of a single support; one of two supports letting go), or the
   lowest point of a two-support circle.
4. It rests when ``d = 0``: on the floor, or with the upward vertical inside
   the cone of its contact normals (three or more supports in practice).

No inertia: a grain never climbs and never leaves a support early (the
dynamic builder of ``bedsim run`` differs there). Settled grains never move.
Every path and event is an exact circle or line, so grains end up touching
to round-off (about 1e-16 m), far inside ``collisions.tolerance``.

Status codes of a drop: ``REST`` (0), ``TOO_MANY_EVENTS`` (1),
``BUFFER_OVERFLOW`` (2), ``BAD_ACTIVE_SET`` (3). A grain that comes to rest
above the cell grid is not an error: Python regrows the grid and goes on.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.contacts import (
    CONE_TOL,
    contact_capacity,
    contacts_near,
    descent_direction,
    settled_filter,
)
from bedsim.core.geometry import min_image, wrap
from bedsim.core.jit import jit
from bedsim.core.neighbours import allocate, cell_size, fill, gather, insert
from bedsim.core.records import Grid
from bedsim.core.state import FLOOR

REST, TOO_MANY_EVENTS, BUFFER_OVERFLOW, BAD_ACTIVE_SET = 0, 1, 2, 3

MAX_EVENTS = 2000
"""Legs a single drop may take before it is reported as unsettled."""

_THETA_EPS = 1e-12  # rad: an event this close to the start of a leg is the start itself
_LAM_EPS = 1e-12  # normal force per unit weight below which a support is not pushing
_D_EPS = CONE_TOL  # |d| below which the grain is at rest (the stability test's tolerance)


@jit
def first_crossing(a, b, c, theta_max):
    """First ``theta`` in ``(0, theta_max]`` where ``f = a cos(theta) + b sin(theta) - c``
    crosses zero downward (``f' < 0``); ``inf`` if none.

    With ``f = R cos(theta - phi) - c`` the downward root is always
    ``phi + arccos(c / R)``, so no branch has to be chosen.
    """
    rr = math.hypot(a, b)
    if rr < 1e-300:
        return np.inf
    x = c / rr
    if x >= 1.0 or x <= -1.0:
        return np.inf  # never reached, or only touched
    t = math.atan2(b, a) + math.acos(x)
    t = t - 2.0 * math.pi * math.floor(t / (2.0 * math.pi))
    if t <= _THETA_EPS:
        t += 2.0 * math.pi
    return t if t <= theta_max else np.inf


@jit
def _land(px, py, z_from, r, pos, radius, n_settled, head, nxt, dims, sizes, r_max,
          top_level, cand):
    """Height [m] at which a sphere of radius ``r`` falling vertically from
    ``(px, py, z_from)`` first touches a settled grain or the floor.

    Scans layers of cells from the top down and stops once no lower layer can
    hold a higher contact. Returns ``-1.0`` if the candidate buffer overflowed.
    """
    length, width, hz = sizes[3], sizes[4], sizes[2]
    best = r  # the floor
    reach = r + r_max
    level = top_level
    if z_from < np.inf:
        level = min(top_level, int(math.floor((z_from + reach) / hz)))
    while level >= 0:
        if (level + 1) * hz + reach < best:
            break
        zl = (level + 0.5) * hz
        m = gather(px, py, reach, zl, zl, head, nxt, dims, sizes, cand)
        if m < 0:
            return -1.0
        for p in range(m):
            k = cand[p]
            if k >= n_settled:
                continue
            dx = min_image(px - pos[k, 0], length)
            dy = min_image(py - pos[k, 1], width)
            h2 = dx * dx + dy * dy
            dk = r + radius[k]
            if h2 >= dk * dk:
                continue
            zc = pos[k, 2] + math.sqrt(dk * dk - h2)
            if zc > best and zc < z_from - 1e-13:
                best = zc
        level -= 1
    return best


@jit
def _arc_leg(c, r, o, rho, w0, t, end_a, end_b, end_c, n_end, skip0, skip1,
             pos, radius, n_settled, head, nxt, dims, sizes, r_max, cand):
    """Move ``c`` along the circle ``o + rho (cos(th) w0 + sin(th) t)`` to its
    first event; returns False if the candidate buffer overflowed.

    ``end_*[:n_end]`` hold the leg's own end conditions in
    :func:`first_crossing` form; grains ``skip0``, ``skip1`` are the supports
    that define the circle (they stay in contact along it).
    """
    length, width = sizes[3], sizes[4]
    th = math.pi
    for e in range(n_end):
        th = min(th, first_crossing(end_a[e], end_b[e], end_c[e], math.pi))
    # the floor: z(th) - r crosses zero downward
    th = min(th, first_crossing(rho * w0[2], rho * t[2], r - o[2], th))
    reach = rho + r + r_max
    m = gather(o[0], o[1], reach, o[2] - reach, o[2] + reach, head, nxt, dims, sizes, cand)
    if m < 0:
        return False
    # In a box less than two reaches wide the arc can meet a grain through
    # more than one periodic image (the case loader only guarantees
    # L, W > 2 D_max, which makes contacts, not arcs, unique).
    ix = 1 if length < 2.0 * reach else 0
    iy = 1 if width < 2.0 * reach else 0
    for p in range(m):
        k = cand[p]
        if k >= n_settled or k == skip0 or k == skip1:
            continue
        vx0 = min_image(o[0] - pos[k, 0], length)
        vy0 = min_image(o[1] - pos[k, 1], width)
        vz = o[2] - pos[k, 2]
        dk = r + radius[k]
        for sx in range(-ix, ix + 1):
            vx = vx0 + sx * length
            for sy in range(-iy, iy + 1):
                vy = vy0 + sy * width
                v2 = vx * vx + vy * vy + vz * vz
                if v2 > (rho + dk) * (rho + dk):
                    continue
                # |c(th) - c_k|^2 - dk^2 = A cos + B sin - C
                a = 2.0 * rho * (w0[0] * vx + w0[1] * vy + w0[2] * vz)
                b = 2.0 * rho * (t[0] * vx + t[1] * vy + t[2] * vz)
                th = min(th, first_crossing(a, b, dk * dk - v2 - rho * rho, th))
    ct, st = math.cos(th), math.sin(th)
    for q in range(3):
        c[q] = o[q] + rho * (ct * w0[q] + st * t[q])
    c[0] = wrap(c[0], length)
    c[1] = wrap(c[1], width)
    return True


@jit
def _support_image(c, j, pos, sizes, out):
    """Centre of support ``j`` [m], shifted to the periodic image nearest ``c``."""
    out[0] = c[0] - min_image(c[0] - pos[j, 0], sizes[3])
    out[1] = c[1] - min_image(c[1] - pos[j, 1], sizes[4])
    out[2] = pos[j, 2]


@jit
def _tangent(d, basis0, basis1, nb, t):
    """Unit tangent ``t``: ``d`` with its components along the unit vectors
    ``basis0`` (and ``basis1`` when ``nb == 2``) removed. Returns its norm."""
    for q in range(3):
        t[q] = d[q]
    for bvec_i in range(nb):
        bv = basis0 if bvec_i == 0 else basis1
        dot = t[0] * bv[0] + t[1] * bv[1] + t[2] * bv[2]
        for q in range(3):
            t[q] -= dot * bv[q]
    nt = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    if nt > 0.0:
        for q in range(3):
            t[q] /= nt
    return nt


@jit
def settle(i, pos, radius, head, nxt, dims, sizes, r_max, tol, top_level, rows):
    """Drop grain ``i`` from above ``pos[i, :2]`` and follow it until it rests.

    Grains ``0 .. i-1`` are settled and in the cell list. On return
    ``pos[i]`` is the rest position [m]. ``rows`` = ``(cand, idx, normals,
    dinv)`` are the work arrays of :func:`bedsim.core.contacts.contacts_near`.
    Returns ``(status, legs)``.
    """
    cand, idx, normals = rows[0], rows[1], rows[2]
    grid = Grid(head, nxt, dims, sizes)
    settled = settled_filter(i)
    r = radius[i]
    c = np.empty(3)
    o = np.empty(3)
    o2 = np.empty(3)
    w0 = np.empty(3)
    ax = np.empty(3)
    t = np.empty(3)
    d = np.empty(3)
    lam = np.empty(idx.shape[0])
    g = np.array([0.0, 0.0, -1.0])
    end_a = np.empty(3)
    end_b = np.empty(3)
    end_c = np.empty(3)
    c[0], c[1] = pos[i, 0], pos[i, 1]
    z = _land(c[0], c[1], np.inf, r, pos, radius, i, head, nxt, dims, sizes, r_max,
              top_level, cand)
    if z < 0.0:
        return BUFFER_OVERFLOW, 0
    c[2] = z
    for q in range(3):
        pos[i, q] = c[q]
    for leg in range(MAX_EVENTS):
        for q in range(3):
            pos[i, q] = c[q]
        k = contacts_near(i, c, r, r + r_max + tol, tol, pos, radius, grid, settled, rows)
        if k < 0:
            return BUFFER_OVERFLOW, leg
        dn = descent_direction(normals, k, g, lam, d)
        if dn < _D_EPS:
            return REST, leg
        na = 0
        s0 = -2
        s1 = -2
        for p in range(k):
            if lam[p] > _LAM_EPS:
                if idx[p] == FLOOR:
                    return BAD_ACTIVE_SET, leg  # rolling on the floor needs tilted gravity
                if na == 0:
                    s0 = idx[p]
                elif na == 1:
                    s1 = idx[p]
                na += 1
        if na == 0:
            # free fall (d == g): straight down to the next contact
            z = _land(c[0], c[1], c[2], r, pos, radius, i, head, nxt, dims, sizes, r_max,
                      top_level, cand)
            if z < 0.0:
                return BUFFER_OVERFLOW, leg
            c[2] = z
        elif na == 1:
            # roll over one sphere along its meridian until the equator
            _support_image(c, s0, pos, sizes, o)
            rho = r + radius[s0]
            for q in range(3):
                w0[q] = (c[q] - o[q]) / rho
            if _tangent(d, w0, w0, 1, t) == 0.0:
                return BAD_ACTIVE_SET, leg
            end_a[0], end_b[0], end_c[0] = w0[2], t[2], 0.0  # lam = w . up
            if not _arc_leg(c, r, o, rho, w0, t, end_a, end_b, end_c, 1, s0, s0,
                            pos, radius, i, head, nxt, dims, sizes, r_max, cand):
                return BUFFER_OVERFLOW, leg
        elif na == 2:
            # roll on the circle that touches both supports
            _support_image(c, s0, pos, sizes, o)
            _support_image(c, s1, pos, sizes, o2)
            sep = 0.0
            for q in range(3):
                ax[q] = o2[q] - o[q]
                sep += ax[q] * ax[q]
            sep = math.sqrt(sep)
            alpha1 = 0.0
            for q in range(3):
                ax[q] /= sep
                alpha1 += (c[q] - o[q]) * ax[q]
            alpha2 = sep - alpha1
            for q in range(3):
                o[q] = o[q] + alpha1 * ax[q]
            rho = 0.0
            for q in range(3):
                w0[q] = c[q] - o[q]
                rho += w0[q] * w0[q]
            rho = math.sqrt(rho)
            if rho < 1e-12 * r:
                return BAD_ACTIVE_SET, leg  # collinear supports: cannot happen when falling
            for q in range(3):
                w0[q] /= rho
            if _tangent(d, ax, w0, 2, t) == 0.0:
                return BAD_ACTIVE_SET, leg
            qz = ax[2]
            # lam_1 = 0, lam_2 = 0 (see module docstring), lowest point of the circle
            end_a[0], end_b[0], end_c[0] = alpha2 * w0[2], alpha2 * t[2], -qz * rho
            end_a[1], end_b[1], end_c[1] = alpha1 * w0[2], alpha1 * t[2], qz * rho
            end_a[2], end_b[2], end_c[2] = -t[2], w0[2], 0.0
            if not _arc_leg(c, r, o, rho, w0, t, end_a, end_b, end_c, 3, s0, s1,
                            pos, radius, i, head, nxt, dims, sizes, r_max, cand):
                return BUFFER_OVERFLOW, leg
        else:
            # three independent pushing supports leave d = 0 up to round-off
            return REST, leg
    for q in range(3):
        pos[i, q] = c[q]
    return TOO_MANY_EVENTS, MAX_EVENTS


@jit
def deposit(pos, radius, start, n, head, nxt, dims, sizes, r_max, tol, status, legs):
    """Settle grains ``start .. n-1`` in order (``pos[:, :2]`` holds their drop
    positions on entry). Returns the number of grains settled and in the cell
    list; less than ``n`` means the grid overflowed (regrow, then resume)."""
    cap = contact_capacity(radius, tol)
    # a search gathers each grain at most once; contacts up to the mixture's capacity
    rows = (np.empty(max(n, 1), dtype=np.int64), np.empty(cap, dtype=np.int64),
            np.empty((cap, 3)), np.empty(cap))
    top_level = -1
    hz = sizes[2]
    for j in range(start):
        top_level = max(top_level, int(pos[j, 2] / hz))
    for i in range(start, n):
        st, nl = settle(i, pos, radius, head, nxt, dims, sizes, r_max, tol, top_level,
                        rows)
        status[i] = st
        legs[i] = nl
        if not insert(i, pos, head, nxt, dims, sizes):
            return i
        top_level = max(top_level, int(pos[i, 2] / hz))
    return n


def deposit_bed(diameters, drop_xy, length, width, tol, progress=None):
    """Build a bed by geometric sequential deposition.

    Parameters
    ----------
    diameters : (N,) float64 [m], in drop order.
    drop_xy : (N, 2) float64 drop positions in ``[0, L) x [0, W)`` [m].
    length, width : float, box [m].
    tol : float, touching tolerance [m].
    progress : callable(done, total) or None, called between chunks of drops.

    Returns
    -------
    pos : (N, 3) float64 rest positions [m]
    status : (N,) int8 drop status codes (all ``REST`` when successful)
    legs : (N,) int32 number of legs (fall or roll segments) of each drop
    """
    n = len(diameters)
    radius = np.ascontiguousarray(diameters, dtype=np.float64) / 2.0
    pos = np.zeros((n, 3))
    pos[:, :2] = drop_xy
    status = np.zeros(n, dtype=np.int8)
    legs = np.zeros(n, dtype=np.int32)
    cell = cell_size(diameters)
    solid = float(np.sum(np.pi / 6.0 * diameters**3))
    height = 1.5 * solid / (0.55 * length * width) + 4 * cell
    grid = allocate(length, width, cell, height, n)
    chunk = max(1000, n // 50)  # control returns to Python only for progress reports
    done = 0
    while done < n:
        end = min(n, done + chunk)
        stopped = deposit(pos, radius, done, end, grid.head, grid.nxt, grid.dims, grid.sizes,
                          float(radius.max()), tol, status, legs)
        if stopped < end:
            # grain `stopped` rests above the grid: regrow and go on after it
            height = max(2.0 * grid.height, float(pos[stopped, 2]) + 4 * cell)
            grid = allocate(length, width, cell, height, n)
            fill(pos, stopped + 1, grid.head, grid.nxt, grid.dims, grid.sizes)
            done = stopped + 1
        else:
            done = end
        if progress is not None:
            progress(done, n)
    return pos, status, legs, grid
