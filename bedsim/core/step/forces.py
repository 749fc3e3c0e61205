"""Forces on a grain: the one force entry point of the step.

:func:`motion_accel` is what the integrator calls: the fluid force (drag on
the wake-shaded slices, Eqs. 1-4 and 51), the weight with buoyancy, and the
acceleration on the grain's supports in vector form (docs/engine.md,
"Constrained motion"). Add a force in :func:`grain_force` (with a
``physics`` switch in :class:`bedsim.core.params.Params`) and every caller,
the integrator included, sees it.
"""

from __future__ import annotations

from bedsim.core.forcing import sample_at
from bedsim.core.jit import jit
from bedsim.core.motion import constrained_accel, support_normal, tangential_mass
from bedsim.core.step.buffers import OVERFLOW_WAKE, report_overflow
from bedsim.core.wake import drag_force, slice_wake, wake_candidates


@jit
def local_velocity(x, t, useries, prm):
    """Forcing velocity u(x, t) [m/s] (frozen turbulence, docs/engine.md "Forcing")."""
    return sample_at(useries, prm.f_t0, prm.f_dt, prm.lag, prm.u_bar, x[0], t)


@jit
def wake_list(i, x, r, margin, g, grid, prm, scr):
    """Wake candidates of grain ``i`` (radius ``r`` [m]) at ``x`` into
    ``scr.wc`` (:func:`bedsim.core.wake.wake_candidates`, ``margin`` [m]);
    returns their number. An overflow is reported in ``scr.fault`` (and 0
    returned, for the step loop to stop at the end of this grain), never
    taken as "unshaded"."""
    nwc = wake_candidates(i, x, r, margin, g, grid, prm, scr.cand, scr.wc)
    if nwc < 0:
        report_overflow(scr, OVERFLOW_WAKE, i)
        return 0
    return nwc


@jit
def wake_factors(x, r, wc, nwc, g, flow, prm, fac, mk, rt):
    """Slice factors ``fac``, makers ``mk`` and ratios ``rt`` (ns,) of a grain
    of radius ``r`` [m] at ``x`` from the ``nwc`` candidates in ``wc`` (all 1,
    no makers, without wake)."""
    if prm.wake_on:
        slice_wake(x, r, wc, nwc, g.pos, g.radius, flow.zeta, prm, fac, mk, rt)
    else:
        for k in range(flow.zeta.shape[0]):
            mk[k] = -1
            fac[k] = 1.0
            rt[k] = float("inf")


@jit
def drag_and_weight(i, u, v, z, fac, mk, g, flow, prm, force):
    """Drag on the slices (with lift, when switched on) plus the weight [N]
    of grain ``i`` at height ``z`` [m] moving at ``v`` [m/s] in local
    velocity ``u`` [m/s], into ``force`` (3,); returns ``U_r^2`` [m2/s2]
    (Eq. 4)."""
    ur2 = u * u
    if prm.drag_on:
        ur2 = drag_force(u, v, g.radius[i], z, fac, mk, g.vel, flow.area, flow.zeta, prm,
                         force)
    else:
        force[0] = 0.0
        force[1] = 0.0
        force[2] = 0.0
    w = g.vol[i] * prm.rho_weight
    force[0] += w * prm.gx
    force[2] += w * prm.gz
    return ur2


@jit
def grain_force(i, x, v, t, nwc, g, flow, prm, scr, force):
    """Total force [N] on grain ``i`` at ``x`` [m], ``v`` [m/s] and time ``t``
    [s] into ``force`` (3,): drag on the slices (wake from the ``nwc``
    candidates in ``scr.wc``) plus the weight, buoyancy included when
    switched on. Returns ``(u, U_r^2)``."""
    u = local_velocity(x, t, flow.useries, prm)
    if prm.drag_on:
        wake_factors(x, g.radius[i], scr.wc, nwc, g, flow, prm, scr.fac, scr.mk, scr.rt)
    return u, drag_and_weight(i, u, v, x[2], scr.fac, scr.mk, g, flow, prm, force)


@jit
def normal_mass(i, vol, prm):
    """``M_n = G (rho_s + C_m rho_f)`` [kg]."""
    return vol[i] * (prm.rho_s + prm.cm_rho_f)


@jit
def motion_accel(x, v, t, ctx, acc, lam):
    """The force entry point: acceleration ``acc`` (3,) [m/s2] of the grain
    ``ctx.i`` at (x, v, t) on its ``ctx.k`` supports ``ctx.sups`` (a
    :class:`bedsim.core.records.Motion`), normal forces [N] in ``lam``.
    Returns False for a degenerate support pair. The force lands in
    ``ctx.scr.work[10]``, the support normals in ``ctx.scr.nrm``."""
    # (fields are read where they are used: a record bound to a local
    # variable costs a reference count on each of its arrays per call)
    for s in range(ctx.k):
        _gap, ctx.scr.dinv[s] = support_normal(x, ctx.grains.radius[ctx.i], ctx.sups[s],
                                               ctx.grains.pos, ctx.grains.radius,
                                               ctx.prm.length, ctx.prm.width, ctx.scr.nrm, s)
    grain_force(ctx.i, x, v, t, ctx.nwc, ctx.grains, ctx.flow, ctx.prm, ctx.scr,
                ctx.scr.work[10])
    mt = tangential_mass(ctx.grains.vol[ctx.i], ctx.k, ctx.scr.nrm, ctx.prm.rho_s,
                         ctx.prm.cm_rho_f, ctx.prm.noslip)
    return constrained_accel(ctx.scr.work[10], v, ctx.scr.nrm, ctx.scr.dinv, ctx.k,
                             normal_mass(ctx.i, ctx.grains.vol, ctx.prm), mt, acc, lam)
