"""Constrained motion of a sphere on zero, one or two supports (vector form).

docs/engine.md, "Constrained motion". A moving sphere (volume ``G``, radius ``r``) touches
``k`` supports, each a resting sphere or the floor. Support ``j`` has unit
normal ``n_j`` (from the support toward the centre), centre distance
``d_j = r + r_j`` (the floor: a plane, ``1/d_j = 0``) and
``c_j = -|V|^2 / d_j``. With ``N = [n_1 .. n_k]``:

    P_N = N (N^T N)^-1 N^T,  P_T = I - P_N
    a   = P_T F / M_t + N (N^T N)^-1 c                      (acceleration)
    lam = (N^T N)^-1 (M_n c - N^T F)                         (normal forces)

``M_n = G (rho_s + C_m rho_f)`` in free flight and along normals;
``M_t = G (7/5 rho_s + C_m rho_f)`` when rolling without slip (the paper's
7/5 replaces Eqs. 15-16, whose printed velocity terms are wrong); on two
supports ``rolling.two_supports: no-slip`` uses exact rolling on both,
``M_t2 = G ((1 + 2 / (5 cos^2(alpha / 2))) rho_s + C_m rho_f)``, alpha the
angle between ``n_1`` and ``n_2``. ``lam_j < 0`` means support ``j`` would
have to pull: the contact is lost.

Supports are addressed by index: a grain index, or ``FLOOR``. Normals are
rows of a (k, 3) array; ``dinv`` holds ``1/d_j`` (0 for the floor).
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.geometry import separation
from bedsim.core.jit import jit
from bedsim.core.state import FLOOR


@jit
def support_normal(x, r, j, pos, radius, length, width, normals, row):
    """Unit normal of support ``j`` at centre ``x`` into ``normals[row]``.

    Returns ``(gap, dinv)``: the surface gap [m] and ``1 / d_j`` [1/m]
    (0 for the floor).
    """
    if j == FLOOR:
        normals[row, 0] = 0.0
        normals[row, 1] = 0.0
        normals[row, 2] = 1.0
        return x[2] - r, 0.0
    dx, dy, dz = separation(x, pos, j, length, width)
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    normals[row, 0] = dx / dist
    normals[row, 1] = dy / dist
    normals[row, 2] = dz / dist
    d = r + radius[j]
    return dist - d, 1.0 / d


@jit
def tangential_mass(vol, k, normals, rho_s, cm_rho_f, noslip):
    """Mass for tangential acceleration [kg] on ``k`` supports."""
    if k == 2 and noslip:
        cos_alpha = (normals[0, 0] * normals[1, 0] + normals[0, 1] * normals[1, 1]
                     + normals[0, 2] * normals[1, 2])
        half = 0.5 * (1.0 + cos_alpha)  # cos^2(alpha / 2)
        if half < 1e-12:
            half = 1e-12
        return vol * ((1.0 + 2.0 / (5.0 * half)) * rho_s + cm_rho_f)
    return vol * (1.4 * rho_s + cm_rho_f)


@jit
def constrained_accel(force, vel, normals, dinv, k, mn, mt, acc, lam):
    """Acceleration ``acc`` (3,) [m/s2] and normal forces ``lam`` (k,) [N].

    force : (3,) total force [N]; vel : (3,) velocity [m/s], tangent to the
    supports; mn, mt : normal and tangential masses [kg]. Returns False when
    two supports are collinear with the centre (``n_1 = -n_2``: no motion
    keeps both, the caller must drop one).
    """
    v2 = vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]
    if k == 0:
        for q in range(3):
            acc[q] = force[q] / mn
        return True
    if k == 1:
        c = -v2 * dinv[0]
        fn = force[0] * normals[0, 0] + force[1] * normals[0, 1] + force[2] * normals[0, 2]
        for q in range(3):
            acc[q] = (force[q] - fn * normals[0, q]) / mt + c * normals[0, q]
        lam[0] = mn * c - fn
        return True
    g12 = (normals[0, 0] * normals[1, 0] + normals[0, 1] * normals[1, 1]
           + normals[0, 2] * normals[1, 2])
    det = 1.0 - g12 * g12
    if det < 1e-10:
        return False
    c1 = -v2 * dinv[0]
    c2 = -v2 * dinv[1]
    f1 = force[0] * normals[0, 0] + force[1] * normals[0, 1] + force[2] * normals[0, 2]
    f2 = force[0] * normals[1, 0] + force[1] * normals[1, 1] + force[2] * normals[1, 2]
    # (N^T N)^-1 = [[1, -g12], [-g12, 1]] / det
    p1 = (f1 - g12 * f2) / det
    p2 = (f2 - g12 * f1) / det
    q1 = (c1 - g12 * c2) / det
    q2 = (c2 - g12 * c1) / det
    for q in range(3):
        acc[q] = ((force[q] - p1 * normals[0, q] - p2 * normals[1, q]) / mt
                  + q1 * normals[0, q] + q2 * normals[1, q])
    lam[0] = mn * q1 - p1
    lam[1] = mn * q2 - p2
    return True


@jit
def remove_normal_velocity(vel, normals, k):
    """``V <- V - N (N^T N)^-1 N^T V``: the velocity tangent to every support.
    Returns the part removed, ``(dx, dy, dz)`` [units of ``vel``]."""
    if k == 0:
        return 0.0, 0.0, 0.0
    v1 = vel[0] * normals[0, 0] + vel[1] * normals[0, 1] + vel[2] * normals[0, 2]
    a1 = v1
    a2 = 0.0
    both = False  # one support, or a collinear pair: the first one's normal alone
    if k == 2:
        g12 = (normals[0, 0] * normals[1, 0] + normals[0, 1] * normals[1, 1]
               + normals[0, 2] * normals[1, 2])
        det = 1.0 - g12 * g12
        v2 = vel[0] * normals[1, 0] + vel[1] * normals[1, 1] + vel[2] * normals[1, 2]
        if det >= 1e-10:
            both = True
            a1 = (v1 - g12 * v2) / det
            a2 = (v2 - g12 * v1) / det
    if not both:
        d0, d1, d2 = a1 * normals[0, 0], a1 * normals[0, 1], a1 * normals[0, 2]
    else:
        d0 = a1 * normals[0, 0] + a2 * normals[1, 0]
        d1 = a1 * normals[0, 1] + a2 * normals[1, 1]
        d2 = a1 * normals[0, 2] + a2 * normals[1, 2]
    vel[0] -= d0
    vel[1] -= d1
    vel[2] -= d2
    return d0, d1, d2


@jit
def project_onto_supports(x, r, sup, k, pos, radius, length, width, normals):
    """Move ``x`` onto all ``k`` supports together (Gauss-Newton on the
    constraints ``|x - x_j| = d_j`` and ``z = r``); projecting onto one after
    the other would land on neither. Leaves the normals at the result in
    ``normals``. Returns the largest remaining constraint error [m]."""
    gaps = np.empty(2)
    dinv = np.empty(2)
    err = 0.0
    for _it in range(6):
        err = 0.0
        for s in range(k):
            gaps[s], dinv[s] = support_normal(x, r, sup[s], pos, radius, length, width, normals, s)
            err = max(err, abs(gaps[s]))
        if err < 1e-15 or _it == 5:
            break
        if k == 1:
            for q in range(3):
                x[q] -= gaps[0] * normals[0, q]
        else:
            g12 = (normals[0, 0] * normals[1, 0] + normals[0, 1] * normals[1, 1]
                   + normals[0, 2] * normals[1, 2])
            det = 1.0 - g12 * g12
            if det < 1e-10:
                for q in range(3):
                    x[q] -= gaps[0] * normals[0, q]
            else:
                a1 = (gaps[0] - g12 * gaps[1]) / det
                a2 = (gaps[1] - g12 * gaps[0]) / det
                for q in range(3):
                    x[q] -= a1 * normals[0, q] + a2 * normals[1, q]
    return err
