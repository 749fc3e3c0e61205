"""Integration of one leg of a moving grain: classical RK4 on fixed supports,
the projection onto the supports, exact path points and the dense output.

The integrator knows one force entry point, :func:`bedsim.core.step.forces.motion_accel`,
and the context record it passes on (:class:`bedsim.core.records.Motion`);
it knows nothing of wakes, forcing series or slices.
"""

from __future__ import annotations

import numpy as np

from bedsim.core.jit import jit
from bedsim.core.motion import project_onto_supports, remove_normal_velocity
from bedsim.core.step.forces import motion_accel
from bedsim.core.step.momentum import SRC_PROJECTION, clear, stage_impulse

RK4_WEIGHTS = (1.0, 2.0, 2.0, 1.0)


@jit
def rk4(x0, v0, t, h, ctx, x1, v1, lam, imp):
    """One classical RK4 step of size ``h`` [s] from (x0, v0) [m, m/s] at time
    ``t`` [s] on the fixed supports of ``ctx``; the end state (not yet
    projected) in (x1, v1), the impulse of each source over the step, with
    the stage weights, in ``imp`` (N_SOURCES, 3) [N s]. Returns False if a
    stage met a degenerate support pair. Work rows: ``ctx.scr.work`` rows
    0-3 accelerations, 4-7 velocities, 8-9 the stage state."""
    wk = ctx.scr.work
    ka = wk[0:4]
    kv = wk[4:8]
    xs = wk[8]
    vs = wk[9]
    ok = True
    clear(imp)
    for stage in range(4):
        if stage == 0:
            for q in range(3):
                xs[q] = x0[q]
                vs[q] = v0[q]
            ts = t
        else:
            f = 0.5 if stage < 3 else 1.0
            for q in range(3):
                xs[q] = x0[q] + f * h * kv[stage - 1, q]
                vs[q] = v0[q] + f * h * ka[stage - 1, q]
            ts = t + f * h
        for q in range(3):
            kv[stage, q] = vs[q]
        ok = ok and motion_accel(xs, vs, ts, ctx, ka[stage], lam)
        if ok:
            stage_impulse(ctx, ka[stage], lam, h / 6.0 * RK4_WEIGHTS[stage], imp)
    for q in range(3):
        x1[q] = x0[q] + h / 6.0 * (kv[0, q] + 2.0 * kv[1, q] + 2.0 * kv[2, q] + kv[3, q])
        v1[q] = v0[q] + h / 6.0 * (ka[0, q] + 2.0 * ka[1, q] + 2.0 * ka[2, q] + ka[3, q])
    return ok


@jit
def onto_supports(i, x, v, sups, k, g, prm, nrm, imp):
    """Project grain ``i`` at (x, v) onto its ``k`` supports together: the
    centre onto every contact, the velocity tangent to all (docs/engine.md,
    "Constrained motion"); the supports' impulse on the solid booked in
    ``imp`` (N_SOURCES, 3) [N s]."""
    if k == 0:
        return
    project_onto_supports(x, g.radius[i], sups, k, g.pos, g.radius, prm.length, prm.width, nrm)
    d0, d1, d2 = remove_normal_velocity(v, nrm, k)
    m_s = prm.rho_s * g.vol[i]
    imp[SRC_PROJECTION, 0] -= m_s * d0
    imp[SRC_PROJECTION, 1] -= m_s * d1
    imp[SRC_PROJECTION, 2] -= m_s * d2


@jit
def settle_on_supports(x, v, t, ctx, lam, imp):
    """Project (x, v) onto the supports of ``ctx`` (booked in ``imp``) and
    return the smallest normal force there [N] (``inf`` without supports,
    ``-inf`` for a degenerate pair)."""
    if ctx.k == 0:
        return np.inf
    onto_supports(ctx.i, x, v, ctx.sups, ctx.k, ctx.grains, ctx.prm, ctx.scr.nrm, imp)
    acc = ctx.scr.work[8]  # rk4's stage rows are free again here
    if not motion_accel(x, v, t, ctx, acc, lam):
        return -np.inf
    lmin = lam[0]
    for s in range(1, ctx.k):
        lmin = min(lmin, lam[s])
    return lmin


@jit
def path_point(x0, v0, t, s, ctx, xs, vs, lam, imp):
    """The grain's state (xs, vs) a time ``s`` [s] into the leg: one RK4 step
    of size ``s`` from (x0, v0), projected onto the supports, its impulses
    in ``imp``. Returns the smallest normal force there [N]."""
    rk4(x0, v0, t, s, ctx, xs, vs, lam, imp)
    return settle_on_supports(xs, vs, t + s, ctx, lam, imp)


@jit
def hermite(x0, v0, x1, v1, h, s, out):
    """Cubic Hermite dense output of a leg: the position [m] a time ``s`` into
    a leg of duration ``h`` that runs from (x0, v0) to (x1, v1). Its error is
    O(h^4), far below the contact tolerance at the steps bedsim uses, so
    events are located on it without new force evaluations; the state at the
    event is then computed exactly by an RK4 step of that length."""
    u = s / h
    h00 = (1.0 + 2.0 * u) * (1.0 - u) * (1.0 - u)
    h10 = u * (1.0 - u) * (1.0 - u)
    h01 = u * u * (3.0 - 2.0 * u)
    h11 = u * u * (u - 1.0)
    for q in range(3):
        out[q] = h00 * x0[q] + h10 * h * v0[q] + h01 * x1[q] + h11 * h * v1[q]


@jit
def hermite_velocity(x0, v0, x1, v1, h, s, out):
    """The velocity [m/s] of :func:`hermite`'s dense output a time ``s`` into
    the leg (its derivative in time)."""
    u = s / h
    d00 = 6.0 * u * (u - 1.0)
    d10 = (3.0 * u - 1.0) * (u - 1.0)
    d11 = u * (3.0 * u - 2.0)
    for q in range(3):
        out[q] = d00 * (x0[q] - x1[q]) / h + d10 * v0[q] + d11 * v1[q]
