"""Collisions: the Stokes-number law of the paper and binary impacts.

Collision Stokes number (Eq. 45), ``St = m V_n / (6 pi mu r*^2)`` with
``m = rho_s G`` (no added mass) and ``1 / r* = 1 / r_i + 1 / r_j`` (the
floor: ``r* = r_i``). With a grain at rest (or the floor):

- ``St > St_c`` and the moving grain in free flight: rebound, the normal
  velocity reversed and scaled by ``e`` (Eqs. 46-48);
- otherwise the normal velocity is removed (a damped impact) and the grain
  rolls on, or comes to rest; a grain already rolling always impacts damped
  (the paper's rule).

Between two moving grains (``collisions.moving: binary``) the impact is
momentum-conserving for smooth spheres: the same law, with ``m`` the reduced
mass ``m_i m_j / (m_i + m_j)`` and ``V_n`` the normal relative speed, and
impulses shared with the masses ``M_n`` (added mass included).

The restitution law (``collisions.law``, :func:`rebound_restitution`):

- ``step`` (the paper): ``e`` above ``St_c``, no rebound below;
- ``measured``: the fit of Legendre, Daniel & Guiraud (2005) to immersed
  collisions, ``e = e_dry exp(-35 / St_L)`` with their Stokes number
  ``St_L = (rho_s + rho_f / 2) V_n D / (9 mu)``, which is Eq. 45's with the
  added mass in the grain's mass: ``St_L = St (rho_s + rho_f / 2) / rho_s``.
  No rebound below ``St_L = 10``, where Joseph et al. (2001) saw none;
  ``e_dry = collisions.restitution``.

A tangential impulse at an impact on the bed (``collisions.friction``,
:func:`friction_impulse`) is off by default.

References: Legendre, D., Daniel, C. & Guiraud, P. (2005) Experimental
study of a drop bouncing on a wall in a liquid. Phys. Fluids 17, 097105.
Joseph, G.G., Zenit, R., Hunt, M.L. & Rosenwinkel, A.M. (2001) Particle-wall
collisions in a viscous fluid. J. Fluid Mech. 433, 329-346.
"""

from __future__ import annotations

import math

import numpy as np

from bedsim.core.jit import jit

LAW_STEP = 0
"""Restitution law code: the paper's step at the critical Stokes number."""

LAW_MEASURED = 1
"""Restitution law code: Legendre et al.'s (2005) exponential fit."""

ST_NO_REBOUND = 10.0
"""``St_L`` below which the measured law gives no rebound (Joseph et al. 2001)."""


@jit
def rebound_restitution(st, prm):
    """The restitution of an impact at collision Stokes number ``st``
    (Eq. 45, solid mass) under ``prm.law``; -1 when the grain does not
    rebound (the impact is damped)."""
    if prm.law == LAW_MEASURED:
        st_l = st * (prm.rho_s + 0.5 * prm.rho_f) / prm.rho_s
        if st_l < ST_NO_REBOUND:
            return -1.0
        return prm.restitution * math.exp(-35.0 / st_l)
    if st > prm.st_crit:
        return prm.restitution
    return -1.0


@jit
def friction_impulse(vel, n, jn, m_n, m_s, mu_c, out):
    """The tangential impulse [N s] of an impact with normal impulse ``jn``
    [N s] on a grain of translational mass ``m_n`` and solid mass ``m_s``
    [kg] moving at ``vel`` (3,) [m/s] (after the normal impulse) against an
    obstacle at rest with normal ``n`` (3,), Coulomb coefficient ``mu_c``;
    into ``out`` (3,), opposed to the tangential velocity.

    Its size is ``min(mu_c jn, J_stick)``. ``J_stick`` stops the contact
    point slipping: with the grain not spinning before the impact (the
    model has no spin) the point's tangential speed ``|v_t|`` falls by
    ``J (1/m_n + r^2 / I)`` with ``I = (2/5) m_s r^2``, so
    ``J_stick = |v_t| / (1/m_n + 5 / (2 m_s))``: a grain that sticks keeps
    ``1 - (1/m_n) / (1/m_n + 5/(2 m_s))`` of its tangential velocity (5/7
    without added mass). The spin the impulse gives is not kept."""
    vn = vel[0] * n[0] + vel[1] * n[1] + vel[2] * n[2]
    vt = np.empty(3)
    for q in range(3):
        vt[q] = vel[q] - vn * n[q]
    st = math.sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2])
    for q in range(3):
        out[q] = 0.0
    if st == 0.0:
        return 0.0
    j = min(mu_c * jn, st / (1.0 / m_n + 2.5 / m_s))
    for q in range(3):
        out[q] = -j * vt[q] / st
    return j


@jit
def stokes_number(mass, vn, mu, r_star):
    """Eq. 45: ``mass`` [kg], normal approach speed ``vn`` [m/s], viscosity
    ``mu`` [Pa s], reduced radius ``r_star`` [m]."""
    return mass * abs(vn) / (6.0 * math.pi * mu * r_star * r_star)


@jit
def reduced(a, b):
    """``a b / (a + b)``, the reduced radius or mass; ``a`` when ``b`` is inf."""
    if b == math.inf:
        return a
    return a * b / (a + b)


@jit
def impact_on_rest(vel, n, e_eff):
    """Reflect the normal part of ``vel`` (3,) on a fixed obstacle of normal
    ``n`` (3,) (toward the moving grain): ``V_n <- -e_eff V_n``. Returns the
    approach speed."""
    vn = vel[0] * n[0] + vel[1] * n[1] + vel[2] * n[2]
    if vn >= 0.0:
        return 0.0
    for q in range(3):
        vel[q] -= (1.0 + e_eff) * vn * n[q]
    return -vn


@jit
def binary_impact(vi, vj, n, mi, mj, e_eff):
    """Momentum-conserving impact of smooth spheres; ``n`` (3,) points from
    ``j`` to ``i``. Changes ``vi`` and ``vj`` in place; returns the normal
    approach speed (0 if they separate)."""
    vn = (vi[0] - vj[0]) * n[0] + (vi[1] - vj[1]) * n[1] + (vi[2] - vj[2]) * n[2]
    if vn >= 0.0:
        return 0.0
    impulse = (1.0 + e_eff) * vn * mi * mj / (mi + mj)
    for q in range(3):
        vi[q] -= impulse / mi * n[q]
        vj[q] += impulse / mj * n[q]
    return -vn
