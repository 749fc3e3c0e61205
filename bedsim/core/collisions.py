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
"""

from __future__ import annotations

import math

from bedsim.core.jit import jit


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
