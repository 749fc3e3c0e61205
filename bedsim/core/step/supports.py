"""Contacts that can carry a grain, and the choice of its supports.

A moving grain rolls on at most two supports; among the touching contacts
the set is chosen whose normal forces are non-negative and whose motion
accelerates into no other contact (docs/engine.md, "Constrained motion").
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.contacts import contacts_near
from bedsim.core.jit import jit
from bedsim.core.motion import constrained_accel, tangential_mass
from bedsim.core.records import ContactFilter
from bedsim.core.state import FREE, NONE
from bedsim.core.step.buffers import OVERFLOW_CONTACTS, report_overflow
from bedsim.core.step.forces import normal_mass


@jit
def holds_value(arr, n, value):
    """Is ``value`` among ``arr[:n]``?"""
    for p in range(n):
        if arr[p] == value:
            return True
    return False


@jit
def is_row(row, members, n, j):
    """Is grain ``j`` one of the ``n`` grains ``members[:n]``, given each
    member's index in ``row`` (``row[members[r]] == r``; any value for the
    others)? Constant time, where :func:`holds_value` scans."""
    if n == 0:
        return False
    r = row[j]
    return r >= 0 and r < n and members[r] == j


@jit
def resting_contacts(i, x, r, g, grid, prm, slack, scr, slow_ok=False, tol_scale=1.0):
    """Contacts of grain ``i`` (radius ``r`` [m]) at ``x`` that can carry it:
    grains at rest or fixed and the floor; with ``slow_ok`` also grains
    moving slower than ``engine.rest_speed`` (used when a moving grain comes
    to rest, so that a cluster of nearly still grains can stop together).
    Gap below ``tol_scale`` times ``collisions.tolerance``. Written to
    ``scr.idx``, ``scr.nrm`` (normals toward the grain) and ``scr.dinv``
    (``1 / (r + r_j)``, 0 for the floor); returns their number, or -1 on
    an overflow, which is reported in ``scr.fault``."""
    tol = prm.tol * tol_scale
    slow2 = prm.rest_speed * prm.rest_speed if slow_ok else -1.0
    flt = ContactFilter(g.pos.shape[0], g.state, g.fixed, g.vel, slow2)
    k = contacts_near(i, x, r, r + prm.r_max + tol + slack, tol, g.pos, g.radius, grid, flt,
                      (scr.cand, scr.idx, scr.nrm, scr.dinv))
    if k < 0:
        report_overflow(scr, OVERFLOW_CONTACTS, i)
    return k


@jit
def _violation(force, v, nrm, dinv, kt, members, nm, mn, mt, acc, lam, sn, sd):
    """How far the support set ``members`` (indices into the contact rows)
    is from consistent: negative normal forces (per unit weight scale) and
    accelerations into other touching contacts. 0 when consistent."""
    for s in range(nm):
        for q in range(3):
            sn[s, q] = nrm[members[s], q]
        sd[s] = dinv[members[s]]
    if not constrained_accel(force, v, sn, sd, nm, mn, mt, acc, lam):
        return np.inf
    scale = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2) + 1e-300
    bad = 0.0
    for s in range(nm):
        if lam[s] < 0.0:
            bad = max(bad, -lam[s] / scale)
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    for j in range(kt):
        if holds_value(members, nm, j):
            continue
        vn = v[0] * nrm[j, 0] + v[1] * nrm[j, 1] + v[2] * nrm[j, 2]
        if vn > 1e-9:
            continue  # separating already
        an = acc[0] * nrm[j, 0] + acc[1] * nrm[j, 1] + acc[2] * nrm[j, 2] + v2 * dinv[j]
        if an < 0.0:
            bad = max(bad, -an * mn / scale)
    return bad


@jit
def select_supports(i, force, v, kt, vol, prm, scr, best, must=-1):
    """Choose the supports among the ``kt`` touching contacts in ``scr``
    (docs/engine.md, "Constrained motion"): a set S of at most two with
    ``lam_S >= 0`` whose motion accelerates into no other contact. Candidates
    are tried by size, largest first, then in contact order; the first
    consistent one wins (tie-break). If none is consistent (possible near a
    climbing threshold, because M_t != M_n) the least inconsistent wins and
    the return value is True ("ambiguous").

    ``must`` (a row, or -1) restricts the candidates to sets holding that
    contact (used when the motion without it ran straight into it).

    Writes the chosen rows (indices into the contact arrays) to ``best`` and
    returns ``(size, ambiguous)``.
    """
    nrm, dinv = scr.nrm, scr.dinv
    mn = normal_mass(i, vol, prm)
    acc = np.empty(3)
    lam = np.empty(2)
    sn = np.empty((2, 3))
    sd = np.empty(2)
    members = np.empty(2, dtype=np.int64)
    best_bad = np.inf
    best_n = 0
    for size in range(min(2, kt), -1, -1):
        if size == 2:
            for a in range(kt):
                for b in range(a + 1, kt):
                    if must >= 0 and a != must and b != must:
                        continue
                    members[0] = a
                    members[1] = b
                    for q in range(3):
                        sn[0, q] = nrm[a, q]
                        sn[1, q] = nrm[b, q]
                    mt = tangential_mass(vol[i], 2, sn, prm.rho_s, prm.cm_rho_f, prm.noslip)
                    bad = _violation(force, v, nrm, dinv, kt, members, 2, mn, mt, acc, lam, sn, sd)
                    if bad < best_bad:
                        best_bad, best_n = bad, 2
                        best[0], best[1] = a, b
                    if bad == 0.0:
                        return 2, False
        elif size == 1:
            mt = tangential_mass(vol[i], 1, sn, prm.rho_s, prm.cm_rho_f, prm.noslip)
            for a in range(kt):
                if must >= 0 and a != must:
                    continue
                members[0] = a
                bad = _violation(force, v, nrm, dinv, kt, members, 1, mn, mt, acc, lam, sn, sd)
                if bad < best_bad:
                    best_bad, best_n = bad, 1
                    best[0] = a
                if bad == 0.0:
                    return 1, False
        elif must < 0:
            bad = _violation(force, v, nrm, dinv, kt, members, 0, mn, mn, acc, lam, sn, sd)
            if bad < best_bad:
                best_bad, best_n = bad, 0
            if bad == 0.0:
                return 0, False
    return best_n, True


@jit
def set_supports(i, g, idx, best, n):
    """Grain ``i`` moves on the ``n`` contacts ``idx[best[:n]]``: its
    supports and its state ``FREE + n``."""
    for s in range(2):
        g.sup[i, s] = NONE
    for s in range(n):
        g.sup[i, s] = idx[best[s]]
    g.state[i] = FREE + n
