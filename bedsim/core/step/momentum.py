"""The momentum ledger: the impulse of every source on the grains' momentum
(docs/engine.md, "The momentum ledger").

The momentum is that of the solid, ``p = sum_i rho_s G_i v_i`` [N s] over
the unfixed grains (the fluid's share, the added mass, is a source, not a
part of ``p``). Every change the step makes to a grain's velocity is
booked here as an impulse [N s] computed from its own force or impulse,
never from the change of the velocity; the driver compares the change of
``p`` over a run with the sum of the sources, and what remains is what the
engine changed without booking it.

A leg of a moving grain integrates, at each RK4 stage, the solid's
``m_s a = W + D + N lambda - C_m rho_f G a - (M_t - M_n) a_t``: the weight
with buoyancy ``W``, the drag ``D``, the supports' normal forces ``lambda``,
the added mass's reaction and the rolling grain's tangential contact force
(``M_t - M_n = (2/5) rho_s G`` on one support: the ``-2/5 m a_t`` of
Eq. 22's mass), with the stage weights of RK4. The discrete changes are
booked at the instant they are made: an impact's contact impulse
(``M_n dV``, with the added mass's reaction ``-C_m rho_f G dV`` apart),
the projections onto supports, a partner's normal velocity removed, a
grain brought to rest, and a jammed grain stopped.
"""

from __future__ import annotations

from bedsim.core.jit import jit
from bedsim.core.motion import remove_normal_velocity, tangential_mass

(SRC_WEIGHT, SRC_DRAG, SRC_ADDED_MASS, SRC_ROLLING, SRC_SUPPORT, SRC_PROJECTION,
 SRC_IMPACT_REST, SRC_BINARY, SRC_PARTNER, SRC_REST, SRC_FALLBACK, SRC_CLUSTER,
 N_SOURCES) = range(13)

SOURCE_NAMES = ("weight", "drag", "added_mass", "rolling_inertia", "support_reactions",
                "support_projections", "impacts_on_rest", "impacts_between_moving",
                "partner_normal_removed", "brought_to_rest", "fallbacks",
                "contacts_between_moving")
"""Names of the sources, in the order of the ledger's rows. The test-only
sink (``Params.planted_sink``) is deliberately booked nowhere, so that the
ledger's remainder must show it."""


@jit
def book(imp, src, scale, vec):
    """``imp[src] += scale * vec``: ``vec`` (3,) [m/s or N], ``scale`` [kg or kg s]."""
    for q in range(3):
        imp[src, q] += scale * vec[q]


@jit
def book_contact_impulse(imp, src, m_s, m_n, jn, n):
    """A contact impulse ``jn n`` [N s] on a grain (``n`` (3,) a unit
    vector): into ``src``, and the reaction of the added mass it also
    accelerates, ``-(1 - m_s / m_n) jn n``, apart (solid mass ``m_s``, normal
    mass ``m_n`` [kg]); the solid's momentum changes by ``(m_s / m_n) jn n``."""
    book(imp, src, jn, n)
    book(imp, SRC_ADDED_MASS, m_s / m_n * jn - jn, n)


@jit
def stage_impulse(ctx, acc, lam, wgt, imp):
    """Book one RK4 stage of grain ``ctx.i`` with weight ``wgt`` [s]: its
    force (``ctx.scr.work[10]``), normals (``ctx.scr.nrm``), normal forces
    ``lam`` [N] and acceleration ``acc`` (3,) [m/s2], as left by
    :func:`bedsim.core.step.forces.motion_accel`, split into the sources
    (module docstring) into ``imp`` (N_SOURCES, 3) [N s]."""
    book_stage(ctx.grains.vol[ctx.i], ctx.scr.work[10], ctx.scr.nrm, ctx.k, lam, acc, wgt,
               ctx.prm, ctx.scr.work[11], imp)


@jit
def book_stage(vol, force, nrm, k, lam, acc, wgt, prm, a_t, imp):
    """Book one RK4 stage (weight ``wgt`` [s]) of a grain of volume ``vol``
    [m3]: ``force`` (3,) [N] drag plus weight, its ``k`` support normals
    ``nrm`` and normal forces ``lam`` [N], its acceleration ``acc`` (3,)
    [m/s2]; ``a_t`` (3,) is work space. Into ``imp`` (N_SOURCES, 3) [N s]."""
    w = vol * prm.rho_weight
    imp[SRC_WEIGHT, 0] += wgt * w * prm.gx
    imp[SRC_WEIGHT, 2] += wgt * w * prm.gz
    imp[SRC_DRAG, 0] += wgt * (force[0] - w * prm.gx)
    imp[SRC_DRAG, 1] += wgt * force[1]
    imp[SRC_DRAG, 2] += wgt * (force[2] - w * prm.gz)
    book(imp, SRC_ADDED_MASS, -wgt * vol * prm.cm_rho_f, acc)
    if k == 0:
        return
    for s in range(k):
        for q in range(3):
            imp[SRC_SUPPORT, q] += wgt * lam[s] * nrm[s, q]
    for q in range(3):
        a_t[q] = acc[q]
    remove_normal_velocity(a_t, nrm, k)
    mt = tangential_mass(vol, k, nrm, prm.rho_s, prm.cm_rho_f, prm.noslip)
    mn = vol * (prm.rho_s + prm.cm_rho_f)
    book(imp, SRC_ROLLING, -wgt * (mt - mn), a_t)


@jit
def clear(imp):
    """Zero a (N_SOURCES, 3) buffer."""
    for s in range(imp.shape[0]):
        for q in range(3):
            imp[s, q] = 0.0


@jit
def add_into(dst, src):
    """``dst += src`` for two (N_SOURCES, 3) buffers."""
    for s in range(dst.shape[0]):
        for q in range(3):
            dst[s, q] += src[s, q]


@jit
def copy_into(dst, src):
    """``dst[:] = src`` for two (N_SOURCES, 3) buffers."""
    for s in range(dst.shape[0]):
        for q in range(3):
            dst[s, q] = src[s, q]
