"""The step: every grain through one time step, in index order.

The loop follows the paper's algorithm (Fig. 6): grains are visited in
index order and each is advanced over ``dt`` with the others where they are
(those visited earlier already at ``t + dt``). For grain ``i``:

- at rest (state 4, 5): is its load still balanced by non-negative normal
  forces from its resting contacts (:func:`evaluate_rest`)? If not, motion
  starts on the support set chosen by :func:`select_supports` and the grain
  is advanced as a moving one this very step;
- moving (states 1-3): :func:`advance` integrates its constrained motion by
  RK4 over the step and handles, in order, every event inside the step
  (contact loss, collision), coming to rest when its contacts can hold it.

Shortcuts (``engine.direct: false``, PHYSICS.md section 5): a resting
grain's verdict depends only on its contacts, its wake makers and the local
velocity ``u(x, t)``. While none of those grains moves, the verdict is an
interval ``u_lo <= u <= u_hi`` computed once (:func:`rest_thresholds`);
locked grains need nothing. Grains that move or stop invalidate the cached
verdicts of the grains they touch, before or after the move, and of those
whose wake they enter (:func:`invalidate_around`, :func:`invalidate_wake`),
and a grain that starts or stops, those below it whose slices it buries or
buried (:func:`invalidate_below`); a grain that only comes near cannot
change a verdict. ``engine.direct: true``
re-evaluates every resting grain at every step instead.

Arrays (N grains; all caller-owned):

- ``pos`` (N, 3) [m], ``vel`` (N, 3) [m/s], ``radius`` (N,) [m], ``vol`` (N,) [m3]
- ``state`` (N,) int8 1..5, ``fixed`` (N,) bool, ``sup`` (N, 2) int64 supports
  (grain index, ``FLOOR``, or ``NONE``), ``xu`` (N,) unwrapped x [m]
- ``valid`` (N,) int8 (``STALE``, ``CACHED``, ``UNCACHED``, ``WAKE``),
  ``u_lo``, ``u_hi`` (N,) [m/s], ``makers`` (N, ns) int64 and ``ratios``
  (N, ns): the cached verdicts of resting grains; ``looked`` (N, 2 + MAXC)
  int64: the step a resting grain was last looked at, its contact count
  and its contacts then (``WAKE`` reuses them)
- ``acc`` (N,) float64: per-grain sums for analysis, ``acc_ur2`` and
  ``acc_u02`` of ``U_r^2`` and ``U_0^2 = u^2`` at every output sample
- ``stats`` int64 counters (see ``STAT_*``)
"""

from __future__ import annotations

import math

import numpy as np

from .collisions import binary_impact, impact_on_rest, reduced, stokes_number
from .contacts import CONE_TOL, FLOOR, is_locked, nnls
from .forcing import sample_at
from .geometry import min_image, moved
from .jit import cycles, jit
from .motion import (constrained_accel, project_onto_supports, remove_normal_velocity,
                     support_normal, tangential_mass)
from .neighbours import fill, gather, gather_box
from .wake import (buried_code, drag_force, fully_buried, is_buried, lies_above, section_ratio,
                   slice_wake, wake_candidates)

NONE = -2
"""Empty support slot."""

# The cached verdict of a resting grain (``valid``, int8):
STALE = 0     # a neighbour or wake maker changed since it was last looked at
CACHED = 1    # its thresholds u_lo <= u <= u_hi hold until a neighbour changes
UNCACHED = 2  # looked at, verdict not cached (it must be looked at every step),
              # and nothing has changed around it since
WAKE = 3      # only its shading changed since it was last looked at: its contacts
              # (kept in ``looked``) and its locked test still hold

MAXC = 24
"""Contacts a grain can hold in the step's buffers."""

MAX_EVENTS = 12
"""Events (contact changes, collisions) one grain may have in one step; a
grain that reaches it (a jam) stays where the step began, its velocity
zeroed (``STAT_EVENT_CAP`` counts these)."""

(STAT_STEPS, STAT_STARTS, STAT_STOPS, STAT_REBOUNDS, STAT_DAMPED, STAT_BINARY,
 STAT_REFUSED, STAT_LOSSES, STAT_AMBIGUOUS, STAT_EVENT_CAP, STAT_REST_EVALS,
 STAT_THRESHOLDS, STAT_MOVING_STEPS, STAT_DEGENERATE, STAT_JAMS, N_STATS) = range(16)

# Cycle counters of the engine's phases, in the same array after the event
# counters. They are for the benchmark report only (bedsim.jit.cycles) and
# never reach an output file, which must not depend on the machine.
(PHASE_GRID, PHASE_REST, PHASE_MOVING, PHASE_WAKE, PHASE_SUPPORTS, PHASE_INTEGRATE,
 PHASE_COLLIDE, PHASE_IMPACT, PHASE_SETTLE, N_COUNTERS) = range(N_STATS, N_STATS + 10)
PHASE_NAMES = ("cell list and slack", "resting grains (verdicts, thresholds, starts)",
               "moving grains (all of advance)", "  wake search", "  support selection",
               "  integration (RK4, projection, contact loss)", "  collision search",
               "  impacts (exact contact state, response, new contacts)",
               "  coming to rest and cache invalidation at the step's ends")

STAT_NAMES = ("steps", "starts", "stops", "rebounds", "damped_impacts", "binary_impacts",
              "refused_steps", "contact_losses", "ambiguous_contact_sets", "event_cap_hits",
              "rest_evaluations", "threshold_computations", "moving_grain_steps",
              "degenerate_support_sets", "jams")


# ---------------------------------------------------------------------------
# Scratch space
# ---------------------------------------------------------------------------

@jit
def make_scratch(ns):
    """Buffers one grain's work needs (reused across grains)."""
    cand = np.empty(8192, dtype=np.int64)
    wc = np.empty(4096, dtype=np.int64)
    idx = np.empty(MAXC, dtype=np.int64)
    nrm = np.empty((MAXC, 3))
    dinv = np.empty(MAXC)
    fac = np.empty(ns)
    mk = np.empty(ns, dtype=np.int64)
    rt = np.empty(ns)
    wk = np.empty((11, 3))  # RK4 stages: 4 accelerations, 4 velocities, state, velocity, force
    return cand, wc, idx, nrm, dinv, fac, mk, rt, wk


# ---------------------------------------------------------------------------
# Forces
# ---------------------------------------------------------------------------

@jit
def local_velocity(x, t, useries, prm):
    """Forcing velocity u(x, t) [m/s] (frozen turbulence, PHYSICS.md 1)."""
    return sample_at(useries, prm.f_t0, prm.f_dt, prm.lag, prm.u_bar, x[0], t)


@jit
def grain_force(i, x, v, t, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
                fac, mk, rt, force):
    """Total force on grain ``i`` at ``x``, ``v`` and time ``t`` [N]: drag on
    the slices (wake from the ``nwc`` candidates in ``wc``) plus the weight,
    buoyancy included when switched on. Returns ``(u, U_r^2)``."""
    u = local_velocity(x, t, useries, prm)
    if prm.drag_on:
        wake_factors(x, radius[i], wc, nwc, pos, radius, zeta, prm, fac, mk, rt)
    return u, drag_and_weight(i, u, v, fac, mk, vel, radius, vol, area, prm, force)


@jit
def wake_factors(x, r, wc, nwc, pos, radius, zeta, prm, fac, mk, rt):
    """Slice factors of a grain at ``x`` (all 1, no makers, without wake)."""
    if prm.wake_on:
        slice_wake(x, r, wc, nwc, pos, radius, zeta, prm.length, prm.width, prm.wake_search,
                   prm.wake_offset, fac, mk, rt)
    else:
        for k in range(zeta.shape[0]):
            mk[k] = -1
            fac[k] = 1.0
            rt[k] = np.inf


@jit
def drag_and_weight(i, u, v, fac, mk, vel, radius, vol, area, prm, force):
    """Drag on the slices (when switched on) plus the weight [N] of grain
    ``i`` moving at ``v`` in local velocity ``u``; returns ``U_r^2``."""
    ur2 = u * u
    if prm.drag_on:
        ur2 = drag_force(u, v, radius[i], fac, mk, vel, area, prm.rho_f, prm.mu, prm.u_bar,
                         prm.wake_on, prm.curve, prm.cd_const, force)
    else:
        force[0] = 0.0
        force[1] = 0.0
        force[2] = 0.0
    w = vol[i] * prm.rho_weight
    force[0] += w * prm.gx
    force[2] += w * prm.gz
    return ur2


@jit
def normal_mass(i, vol, prm):
    """``M_n = G (rho_s + C_m rho_f)`` [kg]."""
    return vol[i] * (prm.rho_s + prm.cm_rho_f)


@jit
def accel(i, x, v, t, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
          scr_fac, scr_mk, scr_rt, nrm, dinv, force, acc, lam):
    """Acceleration of grain ``i`` on its ``k`` supports ``sups`` at (x, v, t);
    normal forces in ``lam``. Returns False for a degenerate support pair."""
    for s in range(k):
        _gap, dinv[s] = support_normal(x, radius[i], sups[s], pos, radius, prm.length,
                                       prm.width, nrm, s)
    grain_force(i, x, v, t, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
                scr_fac, scr_mk, scr_rt, force)
    mn = normal_mass(i, vol, prm)
    mt = tangential_mass(vol[i], k, nrm, prm.rho_s, prm.cm_rho_f, prm.noslip)
    return constrained_accel(force, v, nrm, dinv, k, mn, mt, acc, lam)


@jit
def rk4(i, x0, v0, t, h, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
        scr, x1, v1, lam):
    """One classical RK4 step of size ``h`` [s] from (x0, v0) on fixed
    supports; the end state (not yet projected) in (x1, v1)."""
    _c, _w, _i, nrm, dinv, fac, mk, rt, wk = scr
    ka = wk[0:4]
    kv = wk[4:8]
    xs = wk[8]
    vs = wk[9]
    force = wk[10]
    ok = True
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
        ok = ok and accel(i, xs, vs, ts, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta,
                          area, prm, fac, mk, rt, nrm, dinv, force, ka[stage], lam)
    for q in range(3):
        x1[q] = x0[q] + h / 6.0 * (kv[0, q] + 2.0 * kv[1, q] + 2.0 * kv[2, q] + kv[3, q])
        v1[q] = v0[q] + h / 6.0 * (ka[0, q] + 2.0 * ka[1, q] + 2.0 * ka[2, q] + ka[3, q])
    return ok


@jit
def onto_supports(i, x, v, sups, k, pos, radius, prm, nrm):
    """Project grain ``i`` at (x, v) onto its ``k`` supports together: the
    centre onto every contact, the velocity tangent to all (PHYSICS.md 2)."""
    if k == 0:
        return
    project_onto_supports(x, radius[i], sups, k, pos, radius, prm.length, prm.width, nrm)
    remove_normal_velocity(v, nrm, k)


@jit
def settle_on_supports(i, x, v, t, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta,
                       area, prm, scr, lam):
    """Project (x, v) onto the supports and return the smallest normal force
    there [N] (``inf`` without supports)."""
    _c, _w, _i, nrm, dinv, fac, mk, rt, wk = scr
    if k == 0:
        return np.inf
    onto_supports(i, x, v, sups, k, pos, radius, prm, nrm)
    force = wk[10]  # rk4's work rows are free again here
    acc = wk[8]
    if not accel(i, x, v, t, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
                 fac, mk, rt, nrm, dinv, force, acc, lam):
        return -np.inf
    lmin = lam[0]
    for s in range(1, k):
        lmin = min(lmin, lam[s])
    return lmin


# ---------------------------------------------------------------------------
# Contacts of resting grains and the choice of supports
# ---------------------------------------------------------------------------

@jit
def resting_contacts(i, x, r, pos, vel, radius, state, fixed, head, nxt, dims, sizes, prm, slack,
                     cand, idx, nrm, dinv, slow_ok=False, tol_scale=1.0):
    """Contacts of grain ``i`` at ``x`` that can carry it: grains at rest or
    fixed and the floor; with ``slow_ok`` also grains moving slower than
    ``engine.rest_speed`` (used when a moving grain comes to rest, so that a
    cluster of nearly still grains can stop together). Gap below
    ``tol_scale`` times ``collisions.tolerance``. Returns their number, or -1
    on overflow."""
    tol = prm.tol * tol_scale
    reach = r + prm.r_max + tol + slack
    m = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, head, nxt, dims, sizes, cand)
    if m < 0:
        return -1
    k = 0
    slow2 = prm.rest_speed * prm.rest_speed
    for p in range(m):
        j = cand[p]
        if j == i:
            continue
        if state[j] < 4 and not fixed[j]:
            if not slow_ok or vel[j, 0] ** 2 + vel[j, 1] ** 2 + vel[j, 2] ** 2 >= slow2:
                continue
        dx = min_image(x[0] - pos[j, 0], prm.length)
        dy = min_image(x[1] - pos[j, 1], prm.width)
        dz = x[2] - pos[j, 2]
        d = r + radius[j]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        if dist - d < tol:
            if k >= idx.shape[0]:
                return -1
            idx[k] = j
            nrm[k, 0] = dx / dist
            nrm[k, 1] = dy / dist
            nrm[k, 2] = dz / dist
            dinv[k] = 1.0 / d
            k += 1
    if x[2] - r < tol:
        if k >= idx.shape[0]:
            return -1
        idx[k] = FLOOR
        nrm[k, 0] = 0.0
        nrm[k, 1] = 0.0
        nrm[k, 2] = 1.0
        dinv[k] = 0.0
        k += 1
    return k


@jit
def _holds(arr, n, value):
    """Is ``value`` among ``arr[:n]``?"""
    for p in range(n):
        if arr[p] == value:
            return True
    return False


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
        if _holds(members, nm, j):
            continue
        vn = v[0] * nrm[j, 0] + v[1] * nrm[j, 1] + v[2] * nrm[j, 2]
        if vn > 1e-9:
            continue  # separating already
        an = acc[0] * nrm[j, 0] + acc[1] * nrm[j, 1] + acc[2] * nrm[j, 2] + v2 * dinv[j]
        if an < 0.0:
            bad = max(bad, -an * mn / scale)
    return bad


@jit
def select_supports(i, force, v, nrm, dinv, kt, vol, prm, best, must=-1):
    """Choose the supports among ``kt`` touching contacts (PHYSICS.md 2): a
    set S of at most two with ``lam_S >= 0`` whose motion accelerates into no
    other contact. Candidates are tried by size, largest first, then in
    contact order; the first consistent one wins (tie-break). If none is
    consistent (possible near a climbing threshold, because M_t != M_n) the
    least inconsistent wins and the return value is True ("ambiguous").

    ``must`` (a row, or -1) restricts the candidates to sets holding that
    contact (used when the motion without it ran straight into it).

    Writes the chosen rows (indices into the contact arrays) to ``best`` and
    returns ``(size, ambiguous)``.
    """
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


# ---------------------------------------------------------------------------
# Resting grains
# ---------------------------------------------------------------------------

@jit
def _load_is_balanced(force, nrm, k, lam):
    """Can non-negative normal forces from the ``k`` contacts balance ``force``?"""
    f = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    if f == 0.0:
        return True
    b = np.empty(3)
    for q in range(3):
        b[q] = -force[q] / f
    return nnls(nrm, k, b, lam) < CONE_TOL


@jit
def _rest_force(i, u, pos, vel, radius, vol, area, prm, fac, mk, force):
    """Force on resting grain ``i`` [N] at local velocity ``u`` [m/s], given
    its slice factors: the drag of the shaded slices plus the weight."""
    drag_and_weight(i, u, np.zeros(3), fac, mk, vel, radius, vol, area, prm, force)


@jit
def rest_holds(i, u, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam):
    """The resting verdict at local velocity ``u``: True if the contacts hold."""
    force = np.empty(3)
    _rest_force(i, u, pos, vel, radius, vol, area, prm, fac, mk, force)
    return _load_is_balanced(force, nrm, k, lam)


@jit
def _edge(i, u0, direction, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam):
    """Last velocity [m/s] from ``u0`` (where the contacts hold) in
    ``direction`` (+1 or -1) at which they still hold; +-inf if always."""
    step = max(0.05, 0.1 * abs(u0))
    good = u0
    bad = np.inf
    while step < 1e4:
        trial = good + direction * step
        if rest_holds(i, trial, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam):
            good = trial
            step *= 2.0
        else:
            bad = trial
            break
    if bad == np.inf:
        return direction * np.inf
    for _it in range(200):
        mid = 0.5 * (good + bad)
        if mid == good or mid == bad:
            break
        if abs(bad - good) <= 1e-12 * max(1.0, abs(good)):
            break
        if rest_holds(i, mid, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam):
            good = mid
        else:
            bad = mid
    return good


@jit
def recall_contacts(i, x, r, pos, radius, prm, looked, idx, nrm, dinv):
    """The contacts resting grain ``i`` (centre ``x``, radius ``r``) had when
    last looked at (``looked[i]``), with their normals and ``1/(r + r_j)``
    computed as :func:`resting_contacts` does; returns their number."""
    k = looked[i, 1]
    for p in range(k):
        j = looked[i, 2 + p]
        idx[p] = j
        if j == FLOOR:
            nrm[p, 0] = 0.0
            nrm[p, 1] = 0.0
            nrm[p, 2] = 1.0
            dinv[p] = 0.0
            continue
        dx = min_image(x[0] - pos[j, 0], prm.length)
        dy = min_image(x[1] - pos[j, 1], prm.width)
        dz = x[2] - pos[j, 2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        nrm[p, 0] = dx / dist
        nrm[p, 1] = dy / dist
        nrm[p, 2] = dz / dist
        dinv[p] = 1.0 / (r + radius[j])
    return k


@jit
def evaluate_rest(i, t, pos, vel, radius, vol, state, fixed, head, nxt, dims, sizes, useries,
                  zeta, area, prm, slack, scr, valid, u_lo, u_hi, makers, ratios, stats,
                  step, looked):
    """Classify resting grain ``i`` afresh at time ``t``: 5 if locked, else
    4; refresh its cached verdict (thresholds when every wake maker rests).
    Returns ``(holds, k)``: whether its contacts hold it now and how many
    contacts it has (-1 on overflow); the contacts stay in the scratch.
    ``step`` is the current step number; ``looked`` records when each grain
    was last evaluated and the contacts it had; a grain whose shading alone
    changed since (``WAKE``) keeps those contacts and its locked test."""
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    stats[STAT_REST_EVALS] += 1
    x = pos[i]
    r = radius[i]
    recalled = valid[i] == WAKE and not prm.direct
    if recalled:
        k = recall_contacts(i, x, r, pos, radius, prm, looked, idx, nrm, dinv)
        if state[i] == 5:
            valid[i] = CACHED
            return True, k
    else:
        k = resting_contacts(i, x, r, pos, vel, radius, state, fixed, head, nxt, dims, sizes, prm,
                             slack, cand, idx, nrm, dinv, True)
        if k < 0:
            return True, -1
        looked[i, 1] = k
        for p in range(k):
            looked[i, 2 + p] = idx[p]
    # a slowly moving neighbour carries it: the verdict holds for this step only
    carried = False
    for p in range(k):
        j = idx[p]
        if j != FLOOR and state[j] < 4 and not fixed[j]:
            carried = True
    lam = np.empty(MAXC)
    if not recalled and is_locked(nrm, k):  # (a recalled grain kept its state 4)
        state[i] = 5
        valid[i] = UNCACHED if carried else CACHED
        return True, k
    state[i] = 4
    moving_maker = False
    if prm.drag_on and prm.wake_on:
        nwc = wake_candidates(i, x, r, slack, pos, radius, state, fixed, head, nxt, dims, sizes,
                              prm.wake_search,
                              prm.r_max, prm.bury, cand, wc)
        if nwc < 0:
            return True, -1
        slice_wake(x, r, wc, nwc, pos, radius, zeta, prm.length, prm.width, prm.wake_search,
                   prm.wake_offset, fac, mk, rt)
        for s in range(zeta.shape[0]):
            makers[i, s] = mk[s]
            ratios[i, s] = rt[s]
            if mk[s] >= 0 and state[mk[s]] < 4 and not fixed[mk[s]]:
                moving_maker = True
    else:
        for s in range(zeta.shape[0]):
            mk[s] = -1
            fac[s] = 1.0
            makers[i, s] = -1
            ratios[i, s] = np.inf
    u = local_velocity(x, t, useries, prm)
    holds = rest_holds(i, u, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam)
    # Thresholds cost some hundred verdicts; a grain looked at in the
    # previous step and disturbed again since (a neighbour keeps moving) is
    # cheaper looked at again than cached.
    recent = step - looked[i, 0] <= 1 and (valid[i] == STALE or valid[i] == WAKE)
    looked[i, 0] = step
    if prm.direct or moving_maker or carried or not holds or recent:
        valid[i] = UNCACHED
    else:
        stats[STAT_THRESHOLDS] += 1
        u_hi[i] = _edge(i, u, 1.0, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam)
        u_lo[i] = _edge(i, u, -1.0, pos, vel, radius, vol, area, prm, fac, mk, nrm, k, lam)
        valid[i] = CACHED
    return holds, k


TOUCH_TOL_SCALE = 10.0
"""A grain within this many ``collisions.tolerance`` of a resting grain may
be among its contacts (``_try_rest`` accepts contacts that far)."""


@jit
def invalidate_around(x, r, pos, radius, state, head, nxt, dims, sizes, prm, slack, valid, cand):
    """Drop the cached verdicts of resting grains that a grain of radius
    ``r`` at ``x`` touches (gap below ``TOUCH_TOL_SCALE`` tolerances).

    A resting grain's verdict depends on its contact set only. A grain that
    moves changes that set just where it touched the resting grain before
    the move or touches it after, so the callers pass both places (the
    start of the step, and where the grain ends up). A superset of contacts
    only widens the cone of contact normals, so a grain that comes closer
    without touching changes nothing."""
    reach = r + prm.r_max + prm.tol + slack
    m = gather(x[0], x[1], reach, x[2] - reach, x[2] + reach, head, nxt, dims, sizes, cand)
    if m < 0:
        m = 0
        for j in range(valid.shape[0]):
            valid[j] = STALE
    touch = TOUCH_TOL_SCALE * prm.tol
    for p in range(m):
        j = cand[p]
        if valid[j] != STALE and _gap(x, r, j, pos, radius, prm) < touch:
            valid[j] = STALE


@jit
def _covers(i, j, zeta_s, pos, radius, prm):
    """Does grain ``i`` lie above the face point of slice ``zeta_s`` of grain
    ``j`` (the point of :func:`bedsim.wake.slice_wake`)?"""
    rj = radius[j]
    xface = pos[j, 0] - rj * math.sqrt(max(0.0, 1.0 - zeta_s * zeta_s))
    return lies_above(i, xface, pos[j, 1], pos[j, 2] + rj * zeta_s, pos, radius, prm.length,
                      prm.width)


@jit
def invalidate_below(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                     makers, cand):
    """Grain ``i`` started or stopped moving, so it stopped or started
    burying slices below it (``wake.buried: sheltered``): drop the cached
    verdicts of the resting grains with a slice it buried or now buries."""
    if not (prm.drag_on and prm.wake_on and prm.bury):
        return
    x = pos[i]
    r = radius[i]
    # a buried slice's face point lies within r of x (in x and y), and the
    # face of grain j lies between x_j - r_j and x_j
    m = gather_box(x[0] - r - slack, x[0] + r + prm.r_max + slack, x[1] - r - slack,
                   x[1] + r + slack, 0.0, x[2] + r + prm.r_max + slack,
                   head, nxt, dims, sizes, cand)
    if m < 0:
        for j in range(valid.shape[0]):
            valid[j] = STALE
        return
    code = buried_code(i)
    for p in range(m):
        j = cand[p]
        if j == i or valid[j] == STALE or valid[j] == WAKE or state[j] < 4:
            continue
        for s in range(zeta.shape[0]):
            if makers[j, s] == code or (not is_buried(makers[j, s])
                                        and _covers(i, j, zeta[s], pos, radius, prm)):
                valid[j] = WAKE
                break


@jit
def invalidate_wake(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                    makers, ratios, cand):
    """Drop the cached verdicts of resting grains downstream whose wake grain
    ``i`` (where it is now) makes or now beats (a smaller ``l_d / h_p`` on some
    slice): only their drag can have changed."""
    if not (prm.drag_on and prm.wake_on):
        return
    x = pos[i]
    r = radius[i]
    # a grain j it shades has its face 0 < l_d <= search downstream of it
    # and a slice within r of its height, so |z_j - z| < r + r_j; the slack
    # covers where it made j's wake one step ago
    m = gather_box(x[0] - slack, x[0] + prm.wake_search + prm.r_max + slack,
                   x[1] - r - slack, x[1] + r + slack,
                   x[2] - r - prm.r_max - slack, x[2] + r + prm.r_max + slack,
                   head, nxt, dims, sizes, cand)
    if m < 0:
        for j in range(valid.shape[0]):
            valid[j] = STALE
        return
    for p in range(m):
        j = cand[p]
        if j == i or valid[j] == STALE or valid[j] == WAKE or state[j] != 4:
            continue
        dy = min_image(pos[i, 1] - pos[j, 1], prm.width)
        if abs(dy) >= r + slack:
            # i misses j's line of slices, and missed it where it was when j
            # was looked at (had i made j's wake since, j would be stale)
            continue
        if _holds(makers[j], zeta.shape[0], i):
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


# ---------------------------------------------------------------------------
# Moving grains
# ---------------------------------------------------------------------------

@jit
def _path_point(i, x0, v0, t, s, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area,
                prm, scr, xs, vs, lam):
    """The grain's state a time ``s`` [s] into the leg: one RK4 step of size
    ``s`` from (x0, v0), projected onto the supports."""
    rk4(i, x0, v0, t, s, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
        scr, xs, vs, lam)
    return settle_on_supports(i, xs, vs, t + s, sups, k, wc, nwc, pos, vel, radius, vol,
                              useries, zeta, area, prm, scr, lam)


@jit
def _gap(x, r, j, pos, radius, prm):
    """Surface gap [m] between a grain of radius ``r`` at ``x`` and grain
    ``j`` (or the floor), through the nearest periodic image."""
    if j == FLOOR:
        return x[2] - r
    dx = min_image(x[0] - pos[j, 0], prm.length)
    dy = min_image(x[1] - pos[j, 1], prm.width)
    dz = x[2] - pos[j, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - (r + radius[j])


@jit
def deepens_overlap(i, x_new, x_old, pos, radius, head, nxt, dims, sizes, prm, slack, cand):
    """Would moving grain ``i`` from ``x_old`` to ``x_new`` leave it deeper
    than ``collisions.tolerance`` [m] in another grain or the floor, and
    deeper than it was at ``x_old``? The events of a step each keep their own
    contact, but a projection onto new supports or a push-out out of one
    contact moves the grain along a direction no other touching contact was
    asked about; in a grain wedged by four contacts that motion goes into a
    third one (nanometres per step, which repeated starts and stops add up)."""
    r = radius[i]
    reach = r + prm.r_max + prm.tol + slack
    m = gather(x_new[0], x_new[1], reach, x_new[2] - reach, x_new[2] + reach, head, nxt, dims,
               sizes, cand)
    for p in range(max(m, 0)):
        j = cand[p]
        if j == i:
            continue
        g_new = _gap(x_new, r, j, pos, radius, prm)
        if g_new < -prm.tol and g_new < _gap(x_old, r, j, pos, radius, prm):
            return True
    return x_new[2] - r < -prm.tol and x_new[2] < x_old[2]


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
def _locate_contact(i, j, x0, v0, x1, v1, hs, s_hi, pos, radius, prm, xs):
    """Bisection on the leg's dense output for the first time in
    ``[0, s_hi]`` (the gap is negative at ``s_hi``) at which the gap to ``j``
    falls below the contact tolerance."""
    lo = 0.0
    hi = s_hi
    r = radius[i]
    for _it in range(100):
        mid = 0.5 * (lo + hi)
        hermite(x0, v0, x1, v1, hs, mid, xs)
        g = _gap(xs, r, j, pos, radius, prm)
        if g < 0.0:
            hi = mid
        elif g < prm.tol:
            return mid
        else:
            lo = mid
        if hi - lo < 1e-13 * prm.dt:
            break
    return lo


@jit
def _push_out(x, r, overlap, n_c, sups, k, pos, radius, prm):
    """Move a grain at ``x`` that overlaps a new contact (normal ``n_c``) by
    ``overlap`` [m] out of it, along the part of ``n_c`` tangent to its ``k``
    supports, so it stays on them (to second order in the overlap). The
    overlap is that of the exact state at the located instant, which the
    located dense-output point misses by O(dt^4)."""
    ns = np.empty((2, 3))
    for s in range(k):
        support_normal(x, r, sups[s], pos, radius, prm.length, prm.width, ns, s)
    d = n_c.copy()
    remove_normal_velocity(d, ns, k)
    dn = d[0] * n_c[0] + d[1] * n_c[1] + d[2] * n_c[2]
    if dn < 0.1:
        # the new contact's normal lies (nearly) among the supports' normals
        for q in range(3):
            d[q] = n_c[q]
        dn = 1.0
    for q in range(3):
        x[q] += overlap / dn * d[q]


@jit
def _exact_contact(i, j, x0, v0, t, s_col, sups, k, wc, nwc, pos, vel, radius, vol, useries,
                   zeta, area, prm, scr, xs, vs, x1, v1, lam):
    """The state at the contact with ``j`` located at ``s_col`` [s] on the
    leg's dense output, computed exactly (an RK4 step of that length) into
    ``(x1, v1)``. Where the exact state overlaps ``j`` (the dense output
    misses it by O(dt^4): micrometres at dt = 2 ms for a grain starting
    from rest), the contact is located again on exact states, by bisection
    in ``(0, s_col)``, to a gap in ``[0, tol)``, so that no push-out along
    the new normal can drive the grain into a third one. Returns the
    contact time."""
    _path_point(i, x0, v0, t, s_col, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta,
                area, prm, scr, x1, v1, lam)
    r = radius[i]
    if _gap(x1, r, j, pos, radius, prm) >= 0.0:
        return s_col
    lo = 0.0
    hi = s_col
    for _it in range(60):
        s = 0.5 * (lo + hi)
        _path_point(i, x0, v0, t, s, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta,
                    area, prm, scr, xs, vs, lam)
        g = _gap(xs, r, j, pos, radius, prm)
        if g < 0.0:
            hi = s
            continue
        lo = s
        for q in range(3):
            x1[q] = xs[q]
            v1[q] = vs[q]
        if g < prm.tol or hi - lo < 1e-13 * prm.dt:
            return s
    # not bracketed to the tolerance (it cannot happen while the leg starts
    # outside j): keep the state at lo, outside j
    if lo == 0.0:
        for q in range(3):
            x1[q] = x0[q]
            v1[q] = v0[q]
    return lo


@jit
def earliest_collision(i, x0, v0, t, hs, x_end, v_end, sups, k, wc, nwc, pos, vel, radius,
                       vol, state, fixed, head, nxt, dims, sizes, useries, zeta, area, prm, slack,
                       scr, xs, vs, lam):
    """The first new contact along the leg from (x0, v0) of duration ``hs``
    [s] ending at ``x_end``: a grain (resting or moving) or the floor.

    Candidates are found along the swept chord, widened by a bound on the
    path's deviation from it, so a grain fast enough to pass a neighbour
    within the step still meets it. Each candidate is tested only inside
    the window before the earliest contact found so far (so the result does
    not depend on the order the cells are searched in, even when the leg's
    end overlaps several grains). Returns ``(s, j)``; ``s = inf`` if none.
    """
    cand = scr[0]
    r = radius[i]
    sag = 0.0
    for q in range(3):
        sag += (v_end[q] - v0[q]) ** 2
    sag = 0.125 * math.sqrt(sag) * hs + prm.tol
    seg = np.empty(3)
    mid = np.empty(3)
    seglen2 = 0.0
    for q in range(3):
        seg[q] = x_end[q] - x0[q]
        mid[q] = 0.5 * (x_end[q] + x0[q])
        seglen2 += seg[q] * seg[q]
    reach = 0.5 * math.sqrt(seglen2) + r + prm.r_max + sag + slack
    m = gather(mid[0], mid[1], reach, mid[2] - reach, mid[2] + reach, head, nxt, dims, sizes, cand)
    best_s = np.inf
    best_j = NONE
    if m < 0:
        return best_s, best_j
    touching = np.empty(8, dtype=np.int64)
    touch_uu = np.empty(8)
    n_touch = 0
    for p in range(m):
        j = cand[p]
        if j == i:
            continue
        if _holds(sups, k, j):
            continue
        # nearest image of j to the start, and the chord's closest approach
        cx = x0[0] - min_image(x0[0] - pos[j, 0], prm.length)
        cy = x0[1] - min_image(x0[1] - pos[j, 1], prm.width)
        cz = pos[j, 2]
        rx, ry, rz = cx - x0[0], cy - x0[1], cz - x0[2]
        uu = 0.0
        if seglen2 > 0.0:
            uu = min(1.0, max(0.0, (rx * seg[0] + ry * seg[1] + rz * seg[2]) / seglen2))
        dx, dy, dz = x0[0] + uu * seg[0] - cx, x0[1] + uu * seg[1] - cy, x0[2] + uu * seg[2] - cz
        d = r + radius[j]
        if math.sqrt(dx * dx + dy * dy + dz * dz) > d + sag:
            continue
        if _gap(x0, r, j, pos, radius, prm) < prm.tol:
            # Touching already: a contact, not a new collision. The choice of
            # supports keeps the grain from accelerating into it; only a
            # penetration beyond the tolerance (round-off, curvature) is an
            # impact, resolved at once. Tested after the loop, over the
            # window that the earliest new contact leaves.
            if n_touch < touching.shape[0]:
                touching[n_touch] = j
                touch_uu[n_touch] = uu
                n_touch += 1
            elif _gap(x_end, r, j, pos, radius, prm) < -prm.tol:
                best_s = 0.0
                best_j = j
            continue
        # a time before the earliest contact found so far at which the gap
        # is negative (the end of that window, or the chord's closest
        # approach inside it); none: j is not met first
        s_neg = -1.0
        s_hi = min(hs, best_s)
        if s_hi == hs:
            g_hi = _gap(x_end, r, j, pos, radius, prm)
        else:
            hermite(x0, v0, x_end, v_end, hs, s_hi, xs)
            g_hi = _gap(xs, r, j, pos, radius, prm)
        if g_hi < 0.0:
            s_neg = s_hi
        elif 0.0 < uu * hs < s_hi:
            hermite(x0, v0, x_end, v_end, hs, uu * hs, xs)
            if _gap(xs, r, j, pos, radius, prm) < 0.0:
                s_neg = uu * hs
        if s_neg < 0.0:
            continue
        sj = _locate_contact(i, j, x0, v0, x_end, v_end, hs, s_neg, pos, radius, prm, xs)
        if sj < best_s:
            best_s = sj
            best_j = j
    # a touching contact penetrated beyond the tolerance where the window
    # ends (where the next leg starts) or at the chord's closest approach
    s_hi = min(hs, best_s)
    x_hi = x_end
    if s_hi < hs and (n_touch > 0 or x_end[2] - r < 0.0):
        hermite(x0, v0, x_end, v_end, hs, s_hi, mid)  # mid is free after the gather
        x_hi = mid
    for p in range(n_touch):
        if best_s == 0.0:
            break
        j = touching[p]
        g = _gap(x_hi, r, j, pos, radius, prm)
        if g >= -prm.tol and 0.0 < touch_uu[p] * hs < s_hi:
            hermite(x0, v0, x_end, v_end, hs, touch_uu[p] * hs, xs)
            g = _gap(xs, r, j, pos, radius, prm)
        if g < -prm.tol:
            best_s = 0.0
            best_j = j
    if not _holds(sups, k, FLOOR) and x_end[2] - r < 0.0:
        if x0[2] - r < prm.tol:
            sf = 0.0 if x_hi[2] - r < -prm.tol else np.inf
        else:
            sf = _locate_contact(i, FLOOR, x0, v0, x_end, v_end, hs, hs, pos, radius, prm, xs)
        if sf < best_s:
            best_s = sf
            best_j = FLOOR
    return best_s, best_j


@jit
def _locate_loss(i, x0, v0, t, h, lmin_h, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta,
                 area, prm, scr, xs, vs, x1, v1, lam):
    """The instant in ``(0, h]`` where the smallest normal force ``lmin(s)``
    [N] turns negative on the leg's path (``lmin_h < 0`` at ``h``, where the
    leg's end state is in ``(x1, v1)``). Returns the first sampled time just
    past it (so the contact is lost there, not still marginally held),
    within ``1e-9 dt``, and leaves the state there in ``(x1, v1)``.

    Returns 0 (the state at the leg's start in ``(x1, v1)``) when the
    force does not push at the start either: the contact is not held at
    all (a tie of the support choice, decided by round-off).

    Illinois regula falsi on the bracket ``lmin(lo) >= 0 > lmin(hi)``:
    superlinear where ``lmin`` is smooth; a point within 1 % of the
    bracket's width from an end is moved to that distance, so the bracket
    shrinks at least to 99 % per sample. Every sample is an exact path
    point (:func:`_path_point`)."""
    for q in range(3):
        xs[q] = x0[q]
        vs[q] = v0[q]
    flo = settle_on_supports(i, xs, vs, t, sups, k, wc, nwc, pos, vel, radius, vol, useries,
                             zeta, area, prm, scr, lam)
    if not flo > 0.0:
        for q in range(3):
            x1[q] = xs[q]
            v1[q] = vs[q]
        return 0.0
    lo = 0.0
    hi = h
    fhi = lmin_h
    side = 0
    for _it in range(60):
        if hi - lo < 1e-9 * prm.dt:
            break
        w = hi - lo
        mid = hi - fhi * w / (fhi - flo)
        mid = min(max(mid, lo + 0.01 * w), hi - 0.01 * w)
        f = _path_point(i, x0, v0, t, mid, sups, k, wc, nwc, pos, vel, radius, vol, useries,
                        zeta, area, prm, scr, xs, vs, lam)
        if f < 0.0:
            hi = mid
            fhi = f
            for q in range(3):
                x1[q] = xs[q]
                v1[q] = vs[q]
            if side == -1:
                flo *= 0.5
            side = -1
        else:
            lo = mid
            flo = f
            if side == 1:
                fhi *= 0.5
            side = 1
    return hi


@jit
def _wrap_and_count(i, x_start, pos, xu, vol, prm, crossing):
    """Keep x in [0, L): count the grain's volume through x = L (+) or back
    (-) in ``crossing[0]`` [m3]; track the unwrapped x in ``xu``."""
    xu[i] += pos[i, 0] - x_start
    if pos[i, 0] >= prm.length:
        pos[i, 0] -= prm.length
        crossing[0] += vol[i]
    elif pos[i, 0] < 0.0:
        pos[i, 0] += prm.length
        crossing[0] -= vol[i]
    if pos[i, 1] >= prm.width:
        pos[i, 1] -= prm.width
    elif pos[i, 1] < 0.0:
        pos[i, 1] += prm.width


@jit
def _set_supports(i, sup, state, idx, best, n):
    for s in range(2):
        sup[i, s] = NONE
    for s in range(n):
        sup[i, s] = idx[best[s]]
    state[i] = 1 + n


@jit
def _neighbours_changed(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                        makers, ratios, cand):
    """Grain ``i`` started or stopped moving: drop the cached verdicts of the
    grains it touches, of those whose wake it makes and of those it buries."""
    invalidate_around(pos[i], radius[i], pos, radius, state, head, nxt, dims, sizes, prm, slack,
                      valid, cand)
    invalidate_below(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                     makers, cand)
    invalidate_wake(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                    makers, ratios, cand)


@jit
def come_to_rest(i, nrm, k, pos, radius, vel, state, sup, head, nxt, dims, sizes, zeta, prm, slack,
                 valid, makers, ratios, cand, stats):
    """Grain ``i`` stops: velocity zero, state 4 or 5 from its contacts."""
    for q in range(3):
        vel[i, q] = 0.0
    sup[i, 0] = NONE
    sup[i, 1] = NONE
    state[i] = 5 if is_locked(nrm, k) else 4
    valid[i] = STALE
    stats[STAT_STOPS] += 1
    _neighbours_changed(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                        makers, ratios, cand)


@jit
def _try_rest(i, t, pos, vel, radius, vol, state, fixed, sup, valid, makers, ratios, head, nxt,
              dims, sizes, useries, zeta, area, prm, slack, scr, stats):
    """A slow grain comes to rest where it is if its contacts (slow
    neighbours included) can balance its load at zero velocity."""
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    r = radius[i]
    # contacts within ten tolerances: a located impact can leave a gap just
    # over one (a slow approach), and a jammed grain must still find it
    kt = resting_contacts(i, pos[i], r, pos, vel, radius, state, fixed, head, nxt, dims, sizes, prm,
                          slack, cand, idx, nrm, dinv, True, 10.0)
    if kt <= 0:
        return False
    nwc = 0
    if prm.drag_on and prm.wake_on:
        nwc = max(0, wake_candidates(i, pos[i], r, slack, pos, radius, state, fixed, head, nxt,
                                     dims, sizes,
                                     prm.wake_search, prm.r_max, prm.bury, cand, wc))
    force = np.empty(3)
    lam = np.empty(MAXC)
    grain_force(i, pos[i], np.zeros(3), t, wc, nwc, pos, vel, radius, vol, useries, zeta, area,
                prm, fac, mk, rt, force)
    if not _load_is_balanced(force, nrm, kt, lam):
        return False
    come_to_rest(i, nrm, kt, pos, radius, vel, state, sup, head, nxt, dims, sizes, zeta, prm,
                 slack, valid, makers, ratios, cand, stats)
    return True


@jit
def _stop_in_place(i, cause, t, pos, vel, radius, vol, state, fixed, sup, valid, makers, ratios,
                   head, nxt, dims, sizes, useries, zeta, area, prm, slack, scr, stats):
    """A jammed grain stays where the step began, stopped: at rest there if
    its contacts hold it, else moving at zero speed (a contact of its
    resting neighbours from now on, so their verdicts are dropped). Counts
    the jam in ``stats[cause]`` (``STAT_JAMS`` or ``STAT_EVENT_CAP``)."""
    stats[cause] += 1
    for q in range(3):
        vel[i, q] = 0.0
    if not _try_rest(i, t, pos, vel, radius, vol, state, fixed, sup, valid, makers, ratios, head,
                     nxt, dims, sizes, useries, zeta, area, prm, slack, scr, stats):
        invalidate_around(pos[i], radius[i], pos, radius, state, head, nxt, dims, sizes, prm,
                          slack, valid, scr[0])


@jit
def advance(i, t, pos, vel, radius, vol, state, fixed, sup, xu, valid, makers, ratios, head, nxt,
            dims, sizes, useries, zeta, area, prm, slack, scr, crossing, stats):
    """Advance moving grain ``i`` from ``t`` over one step, handling every
    event inside it in time order."""
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    r = radius[i]
    x0 = pos[i].copy()
    v0 = vel[i].copy()
    x_start = x0[0]
    vstart = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
    x1 = np.empty(3)
    v1 = np.empty(3)
    xs = np.empty(3)
    vs = np.empty(3)
    lam = np.empty(MAXC)
    force = np.empty(3)
    best = np.empty(2, dtype=np.int64)
    sups = np.empty(2, dtype=np.int64)
    k = state[i] - 1
    need_select = False
    for s in range(k):
        sups[s] = sup[i, s]
        if sups[s] != FLOOR and state[sups[s]] < 4 and not fixed[sups[s]]:
            need_select = True  # a support started moving
    h = prm.dt
    tt = t
    partners = np.empty(4, dtype=np.int64)
    n_partners = 0
    last_zero = NONE
    forced = NONE
    zero_loss = False  # the last leg lost a support at its start
    stats[STAT_MOVING_STEPS] += 1
    c0 = cycles()
    if vstart < prm.rest_speed:
        # a slow grain is a contact of its resting neighbours where it starts
        invalidate_around(x0, r, pos, radius, state, head, nxt, dims, sizes, prm, slack, valid,
                          cand)
    stats[PHASE_SETTLE] += cycles() - c0
    g = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    capped = True
    nwc = 0
    wc_x = np.empty(3)
    wc_margin = -1.0  # no candidate list yet
    for _ev in range(MAX_EVENTS):
        vmag = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
        margin = vmag * h + 10.0 * g * h * h + slack
        c0 = cycles()
        if prm.drag_on and prm.wake_on:
            # the list of an earlier leg of this step serves while its box,
            # around where it was made, holds this leg's (other grains keep
            # their places and states while this one moves)
            moved = math.sqrt((x0[0] - wc_x[0]) ** 2 + (x0[1] - wc_x[1]) ** 2
                              + (x0[2] - wc_x[2]) ** 2) if wc_margin >= 0.0 else 0.0
            if wc_margin < 0.0 or moved + margin > wc_margin:
                nwc = wake_candidates(i, x0, r, margin, pos, radius, state, fixed, head, nxt,
                                      dims, sizes, prm.wake_search, prm.r_max, prm.bury, cand, wc)
                wc_margin = margin
                for q in range(3):
                    wc_x[q] = x0[q]
                if nwc < 0:
                    nwc = 0
                    wc_margin = -1.0
        c1 = cycles()
        stats[PHASE_WAKE] += c1 - c0
        if need_select:
            kt = resting_contacts(i, x0, r, pos, vel, radius, state, fixed, head, nxt, dims, sizes, prm,
                                  slack, cand, idx, nrm, dinv)
            if kt < 0:
                kt = 0
            # moving grains hit in this step may carry the grain like supports
            # for the rest of it (they stand still while this grain moves), so
            # the grains slide along each other instead of interpenetrating
            for p in range(n_partners):
                j = partners[p]
                # a grain just hit is touching even if the located contact
                # left a gap a little over the tolerance (slow approach)
                if not _holds(idx, kt, j) and kt < MAXC and _gap(x0, r, j, pos, radius, prm) < 10.0 * prm.tol:
                    support_normal(x0, r, j, pos, radius, prm.length, prm.width, nrm, kt)
                    idx[kt] = j
                    dinv[kt] = 1.0 / (r + radius[j])
                    kt += 1
            grain_force(i, x0, v0, tt, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
                        fac, mk, rt, force)
            must = -1
            for q in range(kt):
                if forced != NONE and idx[q] == forced:
                    must = q
            n, amb = select_supports(i, force, v0, nrm, dinv, kt, vol, prm, best, must)
            if amb:
                stats[STAT_AMBIGUOUS] += 1
                if must >= 0:
                    # the blocking contact cannot carry it either: a jam
                    _stop_in_place(i, STAT_JAMS, t, pos, vel, radius, vol, state, fixed, sup,
                                   valid, makers, ratios, head, nxt, dims, sizes, useries, zeta,
                                   area, prm, slack, scr, stats)
                    return
            for s in range(n):
                sups[s] = idx[best[s]]
            k = n
            onto_supports(i, x0, v0, sups, k, pos, radius, prm, nrm)
            need_select = False
        c0 = cycles()
        stats[PHASE_SUPPORTS] += c0 - c1
        ok = rk4(i, x0, v0, tt, h, sups, k, wc, nwc, pos, vel, radius, vol, useries, zeta, area,
                 prm, scr, x1, v1, lam)
        if not ok:
            # collinear supports: keep the one that pushes more and go on
            stats[STAT_DEGENERATE] += 1
            need_select = True
            continue
        lmin = settle_on_supports(i, x1, v1, tt + h, sups, k, wc, nwc, pos, vel, radius, vol,
                                  useries, zeta, area, prm, scr, lam)
        s_loss = h
        if k > 0 and lmin < 0.0:
            s_loss = _locate_loss(i, x0, v0, tt, h, lmin, sups, k, wc, nwc, pos, vel, radius,
                                  vol, useries, zeta, area, prm, scr, xs, vs, x1, v1, lam)
        c1 = cycles()
        stats[PHASE_INTEGRATE] += c1 - c0
        s_col, j_col = earliest_collision(i, x0, v0, tt, s_loss, x1, v1, sups, k, wc, nwc,
                                          pos, vel, radius, vol, state, fixed, head, nxt, dims,
                                          sizes, useries, zeta, area, prm, slack, scr, xs, vs, lam)
        c2 = cycles()
        stats[PHASE_COLLIDE] += c2 - c1
        if s_col <= s_loss and j_col != NONE:
            zero_loss = False
            if s_col == 0.0 and j_col == last_zero and (forced == j_col
                                                        or vstart >= prm.rest_speed):
                # the same contact blocks the motion again at once (for a slow
                # grain: even as a support): no motion is left (a jam). As at
                # the event cap, the grain stays where the step began, stopped.
                _stop_in_place(i, STAT_JAMS, t, pos, vel, radius, vol, state, fixed, sup, valid,
                               makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm,
                               slack, scr, stats)
                return
            if s_col == 0.0 and j_col == last_zero and vstart < prm.rest_speed:
                forced = j_col  # a slow grain: the next supports must hold it
            last_zero = j_col if s_col == 0.0 else NONE
            if s_col > 0.0:
                s_col = _exact_contact(i, j_col, x0, v0, tt, s_col, sups, k, wc, nwc, pos, vel,
                                       radius, vol, useries, zeta, area, prm, scr, xs, vs, x1, v1,
                                       lam)
            else:
                for q in range(3):
                    x1[q] = x0[q]
                    v1[q] = v0[q]
            h -= s_col
            tt += s_col
            for q in range(3):
                x0[q] = x1[q]
                v0[q] = v1[q]
            # the normal at contact, from j toward i
            if j_col == FLOOR:
                nrm[0, 0], nrm[0, 1], nrm[0, 2] = 0.0, 0.0, 1.0
                rj = np.inf
            else:
                support_normal(x0, r, j_col, pos, radius, prm.length, prm.width, nrm, 0)
                rj = radius[j_col]
            n_c = nrm[0].copy()
            # "the position is adjusted so that the particles are just in contact"
            overlap = -_gap(x0, r, j_col, pos, radius, prm)
            if overlap > 0.0:
                _push_out(x0, r, overlap, n_c, sups, k, pos, radius, prm)
            if j_col == FLOOR or state[j_col] >= 4 or fixed[j_col]:
                vn = -(v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2])
                st = stokes_number(prm.rho_s * vol[i], vn, prm.mu, reduced(r, rj))
                if k == 0 and st > prm.st_crit:
                    impact_on_rest(v0, n_c, prm.restitution)
                    stats[STAT_REBOUNDS] += 1
                else:
                    impact_on_rest(v0, n_c, 0.0)
                    stats[STAT_DAMPED] += 1
                    if j_col != FLOOR and n_partners < 4 and not _holds(partners, n_partners, j_col):
                        partners[n_partners] = j_col
                        n_partners += 1
                    kt = resting_contacts(i, x0, r, pos, vel, radius, state, fixed, head, nxt, dims,
                                          sizes, prm, slack, cand, idx, nrm, dinv, True)
                    if k == 2 and kt >= 3:
                        grain_force(i, x0, np.zeros(3), tt, wc, nwc, pos, vel, radius, vol,
                                    useries, zeta, area, prm, fac, mk, rt, force)
                        if _load_is_balanced(force, nrm, kt, lam):
                            if deepens_overlap(i, x0, pos[i], pos, radius, head, nxt, dims,
                                               sizes, prm, slack, cand):
                                _stop_in_place(i, STAT_JAMS, t, pos, vel, radius, vol, state,
                                               fixed, sup, valid, makers, ratios, head, nxt, dims,
                                               sizes, useries, zeta, area, prm, slack, scr, stats)
                                return
                            for q in range(3):
                                pos[i, q] = x0[q]
                            _wrap_and_count(i, x_start, pos, xu, vol, prm, crossing)
                            come_to_rest(i, nrm, kt, pos, radius, vel, state, sup, head, nxt,
                                         dims, sizes, zeta, prm, slack, valid, makers, ratios,
                                         cand, stats)
                            return
                    need_select = True
            elif prm.binary:
                mi = normal_mass(i, vol, prm)
                mj = normal_mass(j_col, vol, prm)
                vj = vel[j_col].copy()
                vn = -((v0[0] - vj[0]) * n_c[0] + (v0[1] - vj[1]) * n_c[1]
                       + (v0[2] - vj[2]) * n_c[2])
                st = stokes_number(reduced(prm.rho_s * vol[i], prm.rho_s * vol[j_col]), vn,
                                   prm.mu, reduced(r, rj))
                e_eff = prm.restitution if st > prm.st_crit else 0.0
                binary_impact(v0, vj, n_c, mi, mj, e_eff)
                # j stands still while this grain moves (sequential update):
                # no approach toward where it is now
                vn_i = v0[0] * n_c[0] + v0[1] * n_c[1] + v0[2] * n_c[2]
                if vn_i < 0.0:
                    for q in range(3):
                        v0[q] -= vn_i * n_c[q]
                kj = state[j_col] - 1
                if kj > 0:
                    sj = np.empty(2, dtype=np.int64)
                    sj[0], sj[1] = sup[j_col, 0], sup[j_col, 1]
                    nj = np.empty((2, 3))
                    for s in range(kj):
                        support_normal(pos[j_col], rj, sj[s], pos, radius, prm.length,
                                       prm.width, nj, s)
                    remove_normal_velocity(vj, nj, kj)
                slow_before = (vel[j_col, 0] ** 2 + vel[j_col, 1] ** 2 + vel[j_col, 2] ** 2
                               < prm.rest_speed * prm.rest_speed)
                for q in range(3):
                    vel[j_col, q] = vj[q]
                if slow_before or (vj[0] ** 2 + vj[1] ** 2 + vj[2] ** 2
                                   < prm.rest_speed * prm.rest_speed):
                    # j may have stopped or started carrying the resting
                    # grains it touches (resting_contacts takes slow grains)
                    invalidate_around(pos[j_col], rj, pos, radius, state, head, nxt, dims, sizes,
                                      prm, slack, valid, cand)
                if not _holds(partners, n_partners, j_col) and n_partners < 4:
                    partners[n_partners] = j_col
                    n_partners += 1
                need_select = True
                stats[STAT_BINARY] += 1
            else:
                # the paper's rule: the step is refused; nothing was written
                # back yet, so the grain stays as it was at the start
                stats[STAT_REFUSED] += 1
                return
            stats[PHASE_IMPACT] += cycles() - c2
            if h <= 0.0:
                capped = False
                break
            continue
        if s_loss == 0.0:
            if zero_loss:
                # the supports chosen afresh let go at once again: no set
                # carries it (an ambiguous choice), a jam as below
                _stop_in_place(i, STAT_JAMS, t, pos, vel, radius, vol, state, fixed, sup, valid,
                               makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm,
                               slack, scr, stats)
                return
            zero_loss = True
        else:
            zero_loss = False
        if s_loss < h:
            stats[STAT_LOSSES] += 1
            h -= s_loss
            tt += s_loss
            for q in range(3):
                x0[q] = x1[q]
                v0[q] = v1[q]
            need_select = True
            continue
        for q in range(3):
            x0[q] = x1[q]
            v0[q] = v1[q]
        capped = False
        break
    if capped:
        # A jam (a cluster of grains pressing on each other in one step):
        # the grain stays where the step began, at rest relative to it, and
        # its supports are chosen afresh next step. Where it began it
        # overlapped nothing, and every grain that moved since checked it.
        _stop_in_place(i, STAT_EVENT_CAP, t, pos, vel, radius, vol, state, fixed, sup, valid,
                       makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm, slack,
                       scr, stats)
        return
    c0 = cycles()
    if deepens_overlap(i, x0, pos[i], pos, radius, head, nxt, dims, sizes, prm, slack, cand):
        # a jam as above: where the step began it overlapped nothing new
        _stop_in_place(i, STAT_JAMS, t, pos, vel, radius, vol, state, fixed, sup, valid, makers,
                       ratios, head, nxt, dims, sizes, useries, zeta, area, prm, slack, scr, stats)
        stats[PHASE_SETTLE] += cycles() - c0
        return
    _finish_step(i, t, x_start, x0, v0, sups, k, pos, vel, radius, vol, state, fixed, sup,
                 xu, valid, makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm,
                 slack, scr, crossing, stats)
    stats[PHASE_SETTLE] += cycles() - c0


@jit
def _finish_step(i, t, x_start, x0, v0, sups, k, pos, vel, radius, vol, state, fixed, sup,
                 xu, valid, makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm,
                 slack, scr, crossing, stats):
    """Moving grain ``i`` ends its step at (x0, v0) on supports ``sups``:
    written back, wrapped into the box, at rest if slow and held, and the
    cached verdicts around it dropped."""
    cand = scr[0]
    r = radius[i]
    for q in range(3):
        pos[i, q] = x0[q]
        vel[i, q] = v0[q]
    for s in range(2):
        sup[i, s] = sups[s] if s < k else NONE
    state[i] = 1 + k
    _wrap_and_count(i, x_start, pos, xu, vol, prm, crossing)
    vmag = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
    if vmag < prm.rest_speed and _try_rest(i, t + prm.dt, pos, vel, radius, vol, state, fixed, sup,
                                           valid, makers, ratios, head, nxt, dims, sizes, useries,
                                           zeta, area, prm, slack, scr, stats):
        return
    if vmag < prm.rest_speed:
        # slow grains can carry resting neighbours (resting_contacts)
        invalidate_around(pos[i], r, pos, radius, state, head, nxt, dims, sizes, prm, slack,
                          valid, cand)
    invalidate_wake(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                    makers, ratios, cand)


@jit
def begin_motion(i, u, kt, pos, vel, radius, vol, state, sup, valid, makers, ratios, head, nxt,
                 dims, sizes, zeta, area, prm, slack, scr, stats):
    """Resting grain ``i`` whose contacts no longer hold it (at local velocity
    ``u``) begins to move from rest on the supports :func:`select_supports`
    picks; the contacts and slice factors are those :func:`evaluate_rest`
    left in the scratch."""
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    force = np.empty(3)
    _rest_force(i, u, pos, vel, radius, vol, area, prm, fac, mk, force)
    best = np.empty(2, dtype=np.int64)
    zero = np.zeros(3)
    n, amb = select_supports(i, force, zero, nrm, dinv, kt, vol, prm, best)
    if amb:
        stats[STAT_AMBIGUOUS] += 1
    _set_supports(i, sup, state, idx, best, n)
    for q in range(3):
        vel[i, q] = 0.0
    valid[i] = STALE
    stats[STAT_STARTS] += 1
    _neighbours_changed(i, pos, radius, state, head, nxt, dims, sizes, zeta, prm, slack, valid,
                        makers, ratios, cand)


# ---------------------------------------------------------------------------
# The loop
# ---------------------------------------------------------------------------

OK, GRID_OVERFLOW = 0, 1


@jit
def _slack(vel, state, fixed, prm):
    """How far [m] any grain can move in one step (for stale cell lists)."""
    vmax = 0.0
    for i in range(state.shape[0]):
        if state[i] < 4 and not fixed[i]:
            v = vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2
            if v > vmax:
                vmax = v
    g = math.sqrt(prm.gx * prm.gx + prm.gz * prm.gz)
    return 3.0 * math.sqrt(vmax) * prm.dt + 20.0 * g * prm.dt * prm.dt + prm.tol


@jit
def rest_step(i, t, pos, vel, radius, vol, state, fixed, sup, valid, u_lo, u_hi, makers, ratios,
              head, nxt, dims, sizes, useries, zeta, area, prm, slack, scr, stats, step,
              looked):
    """Resting grain ``i`` at the step that begins at ``t``: True if it
    begins to move (then it is already on its supports, to be advanced)."""
    if valid[i] == CACHED and not prm.direct:
        if state[i] == 5:
            return False
        u = local_velocity(pos[i], t, useries, prm)
        if u_lo[i] <= u <= u_hi[i]:
            return False
    holds, kt = evaluate_rest(i, t, pos, vel, radius, vol, state, fixed, head, nxt, dims,
                              sizes, useries, zeta, area, prm, slack, scr, valid, u_lo, u_hi,
                              makers, ratios, stats, step, looked)
    if holds or kt < 0:
        return False
    u = local_velocity(pos[i], t, useries, prm)
    begin_motion(i, u, kt, pos, vel, radius, vol, state, sup, valid, makers, ratios, head,
                 nxt, dims, sizes, zeta, area, prm, slack, scr, stats)
    return True


@jit
def step_grain(i, t, pos, vel, radius, vol, state, fixed, sup, xu, valid, u_lo, u_hi, makers,
               ratios, head, nxt, dims, sizes, useries, zeta, area, prm, slack, scr, crossing,
               stats, step, looked):
    """Grain ``i`` through the step that begins at ``t``."""
    if state[i] >= 4:
        c0 = cycles()
        starts = rest_step(i, t, pos, vel, radius, vol, state, fixed, sup, valid, u_lo, u_hi,
                           makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm,
                           slack, scr, stats, step, looked)
        stats[PHASE_REST] += cycles() - c0
        if not starts:
            return
    c0 = cycles()
    advance(i, t, pos, vel, radius, vol, state, fixed, sup, xu, valid, makers, ratios, head, nxt,
            dims, sizes, useries, zeta, area, prm, slack, scr, crossing, stats)
    stats[PHASE_MOVING] += cycles() - c0


@jit
def run_steps(nsteps, step0, pos, vel, radius, vol, state, fixed, sup, xu, valid, u_lo, u_hi,
              makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm, crossing, stats,
              looked):
    """Advance ``nsteps`` steps from step number ``step0`` (t = step0 dt).
    Returns ``(steps_done, code)``; code ``GRID_OVERFLOW`` asks Python for a
    taller cell grid before going on."""
    scr = make_scratch(zeta.shape[0])
    n = pos.shape[0]
    for s in range(nsteps):
        t = (step0 + s) * prm.dt
        c0 = cycles()
        if fill(pos, n, head, nxt, dims, sizes) >= 0:
            return s, GRID_OVERFLOW
        slack = _slack(vel, state, fixed, prm)
        stats[PHASE_GRID] += cycles() - c0
        for i in range(n):
            if fixed[i]:
                continue
            step_grain(i, t, pos, vel, radius, vol, state, fixed, sup, xu, valid, u_lo, u_hi,
                       makers, ratios, head, nxt, dims, sizes, useries, zeta, area, prm, slack,
                       scr, crossing, stats, step0 + s, looked)
        stats[STAT_STEPS] += 1
    return nsteps, OK


@jit
def classify_initial(t, pos, vel, radius, vol, state, fixed, sup, valid, u_lo, u_hi, makers,
                     ratios, head, nxt, dims, sizes, useries, zeta, area, prm, stats, step,
                     looked):
    """States at t = 0 without moving anything: grains with a velocity are
    moving (on the supports they touch), the rest are tested as resting
    grains (and start moving if their contacts cannot hold them)."""
    scr = make_scratch(zeta.shape[0])
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    n = pos.shape[0]
    for i in range(n):
        sup[i, 0] = NONE
        sup[i, 1] = NONE
        moving = vel[i, 0] != 0.0 or vel[i, 1] != 0.0 or vel[i, 2] != 0.0
        state[i] = 1 if (moving and not fixed[i]) else 4
        valid[i] = STALE
    if fill(pos, n, head, nxt, dims, sizes) >= 0:
        return GRID_OVERFLOW
    slack = prm.tol
    force = np.empty(3)
    best = np.empty(2, dtype=np.int64)
    for i in range(n):
        if fixed[i]:
            kt = resting_contacts(i, pos[i], radius[i], pos, vel, radius, state, fixed, head, nxt,
                                  dims, sizes, prm, slack, cand, idx, nrm, dinv)
            state[i] = 5 if is_locked(nrm, max(kt, 0)) else 4
            continue
        if state[i] >= 4:
            holds, kt = evaluate_rest(i, t, pos, vel, radius, vol, state, fixed, head, nxt, dims,
                                      sizes, useries, zeta, area, prm, slack, scr, valid, u_lo,
                                      u_hi, makers, ratios, stats, step, looked)
            if not holds and kt >= 0:
                u = local_velocity(pos[i], t, useries, prm)
                begin_motion(i, u, kt, pos, vel, radius, vol, state, sup, valid, makers, ratios,
                             head, nxt, dims, sizes, zeta, area, prm, slack, scr, stats)
            continue
        kt = resting_contacts(i, pos[i], radius[i], pos, vel, radius, state, fixed, head, nxt, dims,
                              sizes, prm, slack, cand, idx, nrm, dinv)
        kt = max(kt, 0)
        nwc = 0
        if prm.drag_on and prm.wake_on:
            nwc = max(0, wake_candidates(i, pos[i], radius[i], slack, pos, radius, state, fixed,
                                         head, nxt, dims, sizes,
                                         prm.wake_search, prm.r_max, prm.bury, cand, wc))
        grain_force(i, pos[i], vel[i], t, wc, nwc, pos, vel, radius, vol, useries, zeta, area, prm,
                    fac, mk, rt, force)
        nsel, _amb = select_supports(i, force, vel[i], nrm, dinv, kt, vol, prm, best)
        _set_supports(i, sup, state, idx, best, nsel)
    return OK


@jit
def _unburied_around(pos, old, state, was_static, fixed, radius, head, nxt, dims, sizes, prm,
                     cand, dirty):
    """Flag in ``dirty`` the grains whose burial may have changed since the
    grains were at ``old`` with ``was_static`` (resting or fixed) flags: those
    that moved, and those below a grain that started or stopped, or moved
    while resting (their centres within ``r_i + r_j`` of where it was or is,
    horizontally: a face point lies within ``r_i`` of its grain's centre;
    moving grains bury nothing). Returns False if a search overflowed (then
    all are dirty)."""
    n = pos.shape[0]
    for j in range(n):
        static = state[j] >= 4 or fixed[j]
        if not moved(pos, old, j) and static == was_static[j]:
            continue
        dirty[j] = True
        if not static and not was_static[j]:
            continue  # moving then and now: it buried nothing either time
        reach = radius[j] + prm.r_max
        for where in (pos[j], old[j]):
            m = gather(where[0], where[1], reach, 0.0, where[2] + reach, head, nxt, dims, sizes,
                       cand)
            if m < 0:
                return False
            for p in range(m):
                i = cand[p]
                dx = min_image(pos[i, 0] - where[0], prm.length)
                dy = min_image(pos[i, 1] - where[1], prm.width)
                if dx * dx + dy * dy < (radius[i] + radius[j]) ** 2:
                    dirty[i] = True  # a face point of i can lie below j's disc
    return True


@jit
def sample_hiding(t, pos, vel, radius, vol, state, fixed, head, nxt, dims, sizes, useries, zeta,
                  area, prm, ur2_sum, u02_sum, old, was_static, buried):
    """Add each grain's ``U_r^2`` (Eq. 4 over its slices, wake included) and
    ``U_0^2 = u(x, t)^2`` to the running sums.

    ``buried`` (n,) bool: whether each grain was wholly buried (``U_r^2 =
    0``) at the last sample, when the grains were at ``old`` (n, 3) [m] with
    ``was_static`` (n,) bool flags (caller-owned, updated here; all
    ``buried`` False for a first sample). A grain stays wholly buried while
    neither it nor any grain that can lie above it moved, started or
    stopped, so only those are tested afresh."""
    n = pos.shape[0]
    scr = make_scratch(zeta.shape[0])
    cand, wc, idx, nrm, dinv, fac, mk, rt, _wk = scr
    force = np.empty(3)
    if fill(pos, n, head, nxt, dims, sizes) >= 0:
        return
    dirty = np.zeros(n, dtype=np.bool_)
    # (no grain was wholly buried, e.g. at a first sample: nothing to keep)
    if buried.any() and not _unburied_around(pos, old, state, was_static, fixed, radius, head,
                                             nxt, dims, sizes, prm, cand, dirty):
        dirty[:] = True
    for i in range(n):
        u = local_velocity(pos[i], t, useries, prm)
        u02_sum[i] += u * u
        if buried[i] and not dirty[i]:
            continue  # still wholly buried: U_r^2 = 0
        whole = False
        if prm.wake_on and prm.bury:
            whole = fully_buried(i, pos[i], radius[i], pos, radius, state, fixed, head, nxt, dims,
                                 sizes, zeta, prm.r_max)
        buried[i] = whole
        if whole:
            continue  # every slice sees U_xr = 0: U_r^2 = 0
        nwc = 0
        if prm.wake_on:
            nwc = max(0, wake_candidates(i, pos[i], radius[i], 0.0, pos, radius, state, fixed,
                                         head, nxt, dims, sizes,
                                         prm.wake_search, prm.r_max, prm.bury, cand, wc))
        wake_factors(pos[i], radius[i], wc, nwc, pos, radius, zeta, prm, fac, mk, rt)
        ur2 = drag_force(u, vel[i], radius[i], fac, mk, vel, area, prm.rho_f, prm.mu, prm.u_bar,
                         prm.wake_on, prm.curve, prm.cd_const, force)
        ur2_sum[i] += ur2
    for i in range(n):
        for q in range(3):
            old[i, q] = pos[i, q]
        was_static[i] = state[i] >= 4 or fixed[i]
