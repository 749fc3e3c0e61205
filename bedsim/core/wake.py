"""Wake shading and drag on horizontal slices (Eqs. 1-4 and 51).

A grain of radius ``r`` is cut into ``n`` horizontal slices (``wake.slices``,
10 in the paper); slice ``k`` has frontal area ``A_k r^2`` and centre height
``z + zeta_k r`` (``bedsim.drag.slice_areas``). From the point of slice ``k``
on the grain's upstream face, ``(x - r sqrt(1 - zeta_k^2), y, z_k)``, a line
parallel to x is followed upstream for ``wake.search_d50 * D50``. Every
sphere ``j`` it meets gives the downstream distance ``l_d`` (from ``j``'s
centre to the face point) and the protrusion ``h_p`` of ``j``'s top in the
plane ``y = y_i`` above the line; the smallest ``l_d / h_p`` wins and sets

    f_k = clamp(erf((l_d - offset h_p) / (5 h_p)), 0, 1)          (Eq. 2; offset 1.5: Eq. 1)
    U_xr,k = (u_bar f_k + u') * clamp(1 - V_xw / u, 0, 1)        (Eq. 3, with Eq. 2's argument)

with ``u = u(x, t)`` the local forcing velocity, ``u' = u - u_bar`` and
``V_xw`` the downstream velocity of the wake maker. An unshaded slice sees
``U_xr,k = u``. The drag (Eq. 51 extended to the grain's own motion) is

    w_k = (U_xr,k - V_x, -V_y, -V_z)
    F_D = rho_f / 2 C_D(Re) sum_k |w_k| w_k A_k r^2,   Re = rho_f D |w| / mu

with ``|w| = (sum_k |w_k|^2 A_k / pi)^(1/2)`` the area-weighted relative
speed (Eq. 4 applied to the slice speeds): one C_D per grain.

Buried slices (``wake.buried: sheltered``, the default): the wake law
describes the flow over the bed, downstream of protruding grains; followed
into the bed it finds lines through the pores that meet only the tops of
grains, and brings flow down to the floor. A slice whose face point lies
below a resting or fixed grain (the vertical line up from it meets one) is
inside the bed and sees ``U_xr,k = 0``: only its own motion makes drag.
``exposed`` applies the wake law at every depth, as the printed model does.

Per slice, the maker code is the wake maker's index, ``UNSHADED`` (-1), or
``buried_code(j)`` (``<= -3``) for a slice buried below grain ``j``.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.drag import drag_coefficient
from bedsim.core.geometry import min_image
from bedsim.core.jit import jit
from bedsim.core.neighbours import axis_range, gather_box
from bedsim.core.profile import increment
from bedsim.core.state import RESTING

UNSHADED = -1
"""Maker code of a slice that no grain shades: it sees the forcing velocity."""

_BURIED0 = -3


@jit
def buried_code(j):
    """Maker code of a slice buried below grain ``j``."""
    return _BURIED0 - j


@jit
def is_buried(code):
    return code <= _BURIED0


@jit
def lies_above(j, px, py, pz, pos, radius, length, width):
    """Does the vertical line up from the point ``(px, py, pz)`` [m] meet
    grain ``j`` (through the nearest periodic image)?"""
    dx = min_image(px - pos[j, 0], length)
    dy = min_image(py - pos[j, 1], width)
    h2 = dx * dx + dy * dy
    rj2 = radius[j] * radius[j]
    return h2 < rj2 and pos[j, 2] + math.sqrt(rj2 - h2) > pz


@jit
def wake_candidates(i, x, r, margin, g, grid, prm, cand, out):
    """Grains that can shade grain ``i`` (centre ``x``), plus ``margin`` [m]
    for the motion of either during the step:

    - wake makers: upstream within ``search + r`` [m], whose cross-section
      can reach the grain's line of slices (``|dy| < r_j``,
      ``|dz| < r + r_j``); written to ``out[:n]``, ``n`` returned;
    - with ``bury``, resting or fixed grains that can lie above a slice's
      face point; their number in ``out[-1]``, the grains in
      ``out[-2], out[-3], ...`` (read by :func:`slice_wake`).

    ``g``, ``grid``: :class:`bedsim.core.records.GrainArrays` and ``Grid``;
    ``search``, ``r_max`` and ``bury`` come from ``prm``. Returns -1 on
    overflow of ``cand``/``out`` (then no burying grains)."""
    pos, radius, state, fixed = g.pos, g.radius, g.state, g.fixed
    head, nxt, dims, sizes = grid.head, grid.nxt, grid.dims, grid.sizes
    search, r_max, bury = prm.wake_search, prm.r_max, prm.bury
    last = out.shape[0] - 1
    out[last] = 0
    m = gather_box(x[0] - r - search - margin, x[0] + margin,
                   x[1] - r_max - margin, x[1] + r_max + margin,
                   x[2] - r - r_max - margin, x[2] + r + r_max + margin,
                   head, nxt, dims, sizes, cand)
    if m < 0:
        return -1
    n = 0
    width = sizes[4]
    for p in range(m):
        j = cand[p]
        if j == i:
            continue
        dy = min_image(pos[j, 1] - x[1], width)
        if abs(dy) >= radius[j] + margin or abs(pos[j, 2] - x[2]) >= r + radius[j] + margin:
            continue
        if n >= last:
            return -1
        out[n] = j
        n += 1
    if not bury:
        return n
    # a burying grain's disc reaches a face point (x - r <= x_face <= x) and
    # its top rises above the lowest slice
    m = gather_box(x[0] - r - r_max - margin, x[0] + r_max + margin,
                   x[1] - r_max - margin, x[1] + r_max + margin,
                   x[2] - r - r_max - margin, dims[2] * sizes[2],
                   head, nxt, dims, sizes, cand)
    if m < 0:
        return -1
    length = sizes[3]
    nb = 0
    for p in range(m):
        j = cand[p]
        if j == i or (state[j] < RESTING and not fixed[j]):
            continue
        rj = radius[j] + margin
        dy = min_image(pos[j, 1] - x[1], width)
        dx = min_image(pos[j, 0] - x[0], length)
        if abs(dy) >= rj or dx <= -r - rj or dx >= rj or pos[j, 2] + rj <= x[2] - r:
            continue
        if n + nb + 1 >= last:
            out[last] = 0
            return -1
        out[last - 1 - nb] = j
        nb += 1
    out[last] = nb
    return n


@jit
def _may_cover(j, x, r, pos, radius, length, width):
    """Can grain ``j`` lie above a face point of a grain of radius ``r`` at
    ``x`` (the points lie within ``x - r <= x' <= x``, at ``y``, below the
    grain's top)? A cheap test before :func:`lies_above` for each slice."""
    rj = radius[j]
    if abs(min_image(pos[j, 1] - x[1], width)) >= rj:
        return False
    if abs(min_image(pos[j, 0] - (x[0] - 0.5 * r), length)) >= rj + 0.5 * r:
        return False
    return pos[j, 2] + rj > x[2] - r


@jit
def fully_buried(i, x, r, g, grid, zeta, r_max):
    """Is every slice of grain ``i`` (centre ``x``, radius ``r``) buried, a
    resting or fixed grain above each face point? Scans the cells above
    layer by layer, from the bottom, and stops as soon as it is (deep in a
    bed, at the grains just above). The same test as :func:`slice_wake`."""
    pos, radius, state, fixed = g.pos, g.radius, g.state, g.fixed
    head, nxt, dims, sizes = grid.head, grid.nxt, grid.dims, grid.sizes
    ns = zeta.shape[0]
    done = np.zeros(ns, dtype=np.bool_)
    face = np.empty(ns)
    for k in range(ns):
        face[k] = x[0] - r * math.sqrt(max(0.0, 1.0 - zeta[k] * zeta[k]))
    left = ns
    nx, ny, nz = dims[0], dims[1], dims[2]
    x0, cx = axis_range(x[0] - r - r_max, x[0] + r_max, sizes[0], nx)
    y0, cy = axis_range(x[1] - r_max, x[1] + r_max, sizes[1], ny)
    z0 = max(0, int(np.floor((x[2] - r - r_max) / sizes[2])))
    for iz in range(z0, nz):
        for jy in range(cy):
            iy = (y0 + jy) % ny
            for jx in range(cx):
                j = head[(iz * ny + iy) * nx + (x0 + jx) % nx]
                while j >= 0:
                    if j != i and (state[j] >= RESTING or fixed[j]) and _may_cover(
                            j, x, r, pos, radius, sizes[3], sizes[4]):
                        for k in range(ns):
                            if not done[k] and lies_above(j, face[k], x[1], x[2] + r * zeta[k],
                                                          pos, radius, sizes[3], sizes[4]):
                                done[k] = True
                                left -= 1
                        if left == 0:
                            return True
                    j = nxt[j]
    return False


@jit
def section_ratio(xface, zk, j, hw, pos, length, search):
    """``(l_d / h_p, l_d, h_p)`` of grain ``j`` for a slice with face point
    ``(xface, y, zk)`` [m], where ``hw`` [m] is the radius of ``j``'s circle
    in the plane of the slice's line (``sqrt(r_j^2 - dy^2)``); ratio ``inf``
    if ``j`` does not shade it."""
    dz = pos[j, 2] - zk
    if dz >= hw or dz <= -hw:
        return np.inf, 0.0, 0.0
    hp = dz + hw
    ld = xface - pos[j, 0]
    # wrapped into [0, L) without a division: the face point lies within
    # r of the box and j inside it, so at most two periods away
    if ld < 0.0:
        ld += length
        if ld < 0.0:
            ld += length
    elif ld >= length:
        ld -= length
    if ld <= 0.0 or ld > search:
        return np.inf, 0.0, 0.0
    return ld / hp, ld, hp


@jit
def slice_wake(x, r, cand, nc, pos, radius, zeta, prm, fac, maker, ratio):
    """Wake factor ``fac[k]`` (``f_k``), maker code ``maker[k]`` (see the module
    docstring) and best ratio ``ratio[k]`` (``l_d / h_p``, inf if unshaded,
    -inf if buried) per slice, from the candidates of :func:`wake_candidates`
    (``cand[:nc]`` and the burying grains at the tail of ``cand``).

    Every slice and candidate (ties go to the smaller grain index, and a
    slice below several grains is buried by the smallest index, so the
    result does not depend on the order of the candidates), with the
    candidate's cross-section in the plane ``y = y_i`` computed once for all
    slices (:func:`section_ratio`): this loop is the engine's most
    frequent. Box, search distance and offset come from ``prm``."""
    length, width, search, offset = prm.length, prm.width, prm.wake_search, prm.wake_offset
    ns = zeta.shape[0]
    bl = np.zeros(ns)
    bh = np.zeros(ns)
    xface = np.empty(ns)
    for k in range(ns):
        ratio[k] = np.inf
        maker[k] = -1
        xface[k] = x[0] - r * math.sqrt(max(0.0, 1.0 - zeta[k] * zeta[k]))
    for p in range(nc):
        j = cand[p]
        dy = min_image(pos[j, 1] - x[1], width)
        rj = radius[j]
        if dy * dy >= rj * rj:
            continue
        hw = math.sqrt(rj * rj - dy * dy)
        if pos[j, 2] + hw <= x[2] - r or pos[j, 2] - hw >= x[2] + r:
            continue  # j's section lies wholly above or below the grain's slices
        for k in range(ns):
            q, ld, hp = section_ratio(xface[k], x[2] + r * zeta[k], j, hw, pos, length, search)
            if q < ratio[k] or (q == ratio[k] and j < maker[k]):
                ratio[k] = q
                maker[k] = j
                bl[k] = ld
                bh[k] = hp
    for k in range(ns):
        if maker[k] < 0:
            fac[k] = 1.0
        else:
            f = math.erf((bl[k] - offset * bh[k]) / (5.0 * bh[k]))
            fac[k] = min(1.0, max(0.0, f))
    last = cand.shape[0] - 1
    for b in range(cand[last]):
        j = cand[last - 1 - b]
        for k in range(ns):
            if ((not is_buried(maker[k]) or buried_code(j) > maker[k])
                    and lies_above(j, xface[k], x[1], x[2] + r * zeta[k], pos, radius, length,
                                   width)):
                maker[k] = buried_code(j)
                fac[k] = 0.0
                ratio[k] = -np.inf  # no wake maker can change it


@jit
def _slice_velocity(u, u_bar, du, fac_k, maker_k, vel, wake_on):
    """U_xr of one slice [m/s] (Eq. 3; 0 when buried), with the mean
    velocity raised by ``du`` [m/s] (the log profile above the bed top,
    :func:`bedsim.core.profile.increment`; 0 below it)."""
    if not wake_on or maker_k == UNSHADED:
        return u + du
    if is_buried(maker_k):
        return 0.0
    m = 1.0
    if u + du > 0.0:
        m = min(1.0, max(0.0, 1.0 - vel[maker_k, 0] / (u + du)))
    return ((u_bar + du) * fac_k + (u - u_bar)) * m


@jit
def drag_force(u, v, r, z, fac, maker, vel, area, zeta, prm, force):
    """Fluid force ``force`` (3,) [N] on a grain of radius ``r`` with centre
    height ``z`` [m] moving at ``v`` (3,) in the local forcing velocity ``u``
    [m/s], with the fluid, drag curve, profile, lift and wake switch of
    ``prm``: the drag, plus with ``physics.lift`` the lift
    ``F_L = rho_f / 2 C_L pi r^2 (w_top^2 - w_bot^2)`` along z from the
    downstream slip velocities ``w`` of the top and bottom slices (Wiberg &
    Smith 1985 take them at the top and bottom of the grain; the slices'
    centres lie within ``r / n`` of those). Returns ``U_r^2`` (Eq. 4, the
    area-weighted mean square of the slice velocities) [m2/s2]."""
    rho_f, mu, u_bar, wake_on = prm.rho_f, prm.mu, prm.u_bar, prm.wake_on
    ns = area.shape[0]
    total = 0.0
    w2sum = 0.0
    ur2 = 0.0
    for k in range(ns):
        uk = _slice_velocity(u, u_bar, increment(z + r * zeta[k], prm), fac[k], maker[k], vel,
                             wake_on)
        wx = uk - v[0]
        w2sum += (wx * wx + v[1] * v[1] + v[2] * v[2]) * area[k]
        ur2 += uk * uk * area[k]
        total += area[k]
    re = rho_f * 2.0 * r * math.sqrt(w2sum / total) / mu
    cd = drag_coefficient(re, prm.curve, prm.cd_const)
    coef = 0.5 * rho_f * cd * r * r
    force[0] = 0.0
    force[1] = 0.0
    force[2] = 0.0
    w_bot = 0.0
    for k in range(ns):
        uk = _slice_velocity(u, u_bar, increment(z + r * zeta[k], prm), fac[k], maker[k], vel,
                             wake_on)
        wx = uk - v[0]
        w = math.sqrt(wx * wx + v[1] * v[1] + v[2] * v[2])
        force[0] += coef * w * wx * area[k]
        force[1] -= coef * w * v[1] * area[k]
        force[2] -= coef * w * v[2] * area[k]
        if k == 0:
            w_bot = wx
        if prm.lift_on and k == ns - 1 and ns > 1:
            force[2] += 0.5 * rho_f * prm.c_lift * math.pi * r * r * (wx * wx - w_bot * w_bot)
    return ur2 / total
