"""The numerical tilting board: pocket friction angles of the grains at the
bed surface (the paper's section "Hiding and pocket friction angles").

For each grain at the surface, every other grain is held fixed and gravity
is tilted downstream (toward +x) by an angle ``b``::

    g_vec(b) = g (sin b, 0, -cos b)

In still water the only load on a resting grain is its submerged weight
along ``g_vec``, so drag, buoyancy and added mass do not change the answer.
The grain can rest while non-negative normal forces of its contacts balance
that load, i.e. while the unit vector ``d(b) = (-sin b, 0, cos b)`` lies in
the cone ``C`` spanned by its contact normals ``n_j`` (docs/engine.md, "States").
Its *pocket friction angle* is the tilt at which it begins to move,

    b* = sup { b in [0, 90 deg] : d(b') in C for every b' <= b }.

``C`` is convex and ``d(b)`` runs along a great circle, so the tilts at which
the grain can rest form one interval ``[0, b*]``. The arc leaves ``C``
through a face spanned by two normals ``n_i, n_j`` (the grain then rolls over
the saddle of those two) or through an edge ``n_i`` lying in the x-z plane
(it climbs straight over that one). Two methods:

- ``exact``: ``d(b)`` crosses the plane of ``n_i, n_j`` where
  ``d(b) . (n_i x n_j) = 0``, i.e. ``tan b = c_z / c_x`` with
  ``c = n_i x n_j``. Every pair gives one candidate tilt; the arc is tested
  between consecutive candidates, and ``b*`` is the candidate where it first
  leaves ``C``. Closed form, exact to round-off.
- ``stepping``: the paper's procedure. Gravity is tilted in increments of
  ``tilt.step_deg`` and, at each tilt, the engine's own initiation-of-motion
  test (:func:`bedsim.core.step.rest.rest_holds`, the verdict that starts a resting
  grain moving in a run) is applied. The first tilt at which the grain
  moves is reported: an upper bound, at most one step above ``b*``.

A grain *at the top of the bed* is one whose top is seen from straight
above (the vertical ray from its highest point ``(x, y, z + r)`` upward meets
no other grain) and that carries no other grain (no touching neighbour has
its centre higher than the grain's). The second condition matters: a grain
that another one leans on cannot be tilted out alone (with its neighbour
held fixed it is often locked), and on a tilting board the two would move
together. Fixed grains and grains that cannot rest untilted (in flight in
the frame) get NaN. A grain that still rests at 90 degrees (wedged against a
downstream neighbour at its own height) gets 90.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from bedsim.core.contacts import CONE_TOL, contact_buffers, contacts_of, in_cone, nnls
from bedsim.core.jit import jit
from bedsim.core.state import RESTING
from bedsim.core.step.buffers import scratch_for
from bedsim.core.step.rest import rest_holds
from bedsim.core.step.supports import resting_contacts

RIGHT = 0.5 * math.pi


def surface_mask(pos, radius, length, width):
    """Grains at the bed surface: the vertical ray up from the top of each
    meets no other grain (periodic in x and y).

    pos (N, 3) [m], radius (N,) [m]; returns (N,) bool.
    """
    n = len(radius)
    xy = np.column_stack([np.mod(pos[:, 0], length), np.mod(pos[:, 1], width)])
    tree = cKDTree(xy, boxsize=[length, width])
    r_max = float(radius.max())
    top = pos[:, 2] + radius
    out = np.ones(n, dtype=bool)
    for i, cand in enumerate(tree.query_ball_point(xy, r_max)):
        cand = np.asarray(cand, dtype=np.int64)
        cand = cand[cand != i]
        if cand.size == 0:
            continue
        dx = xy[cand, 0] - xy[i, 0]
        dy = xy[cand, 1] - xy[i, 1]
        dx -= length * np.round(dx / length)
        dy -= width * np.round(dy / width)
        h2 = dx * dx + dy * dy
        rj = radius[cand]
        over = h2 < rj * rj
        upper = pos[cand, 2] + np.sqrt(np.where(over, rj * rj - h2, 0.0))
        out[i] = not np.any(over & (upper > top[i]))
    return out


@jit
def carries_another(pos, radius, head, nxt, dims, sizes, r_max, tol, out):
    """``out[i]`` True when a touching neighbour of grain ``i`` has its
    centre higher than ``i``'s (it leans on ``i``). Returns -1, or the first
    grain whose contact buffers overflowed."""
    bufs = contact_buffers(radius, tol)
    normals = bufs[2]
    for i in range(len(radius)):
        k = contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs)
        if k < 0:
            return i
        out[i] = False
        for p in range(k):
            if normals[p, 2] < 0.0:
                out[i] = True
    return -1


@jit
def _tilted_up(b, d):
    """``d = (-sin b, 0, cos b)``: the direction the contacts must push."""
    d[0] = -math.sin(b)
    d[1] = 0.0
    d[2] = math.cos(b)


@jit
def critical_tilt(normals, k, lam):
    """Pocket angle ``b*`` [rad] of a grain with ``k`` contact normals (rows
    of ``normals``, unit vectors from each support to the grain), and the
    number of contacts that carry it at ``b*`` (1: it climbs over one grain,
    2: over the saddle of two, 0 when it rests at every tilt up to 90 deg).
    NaN when it cannot rest untilted. ``lam`` is scratch of length >= k."""
    d = np.empty(3)
    _tilted_up(0.0, d)
    if k == 0 or not in_cone(normals, k, d):
        return np.nan, 0
    cand = np.empty(k * (k - 1) // 2 + 2)
    m = 0
    cand[m] = 0.0
    m += 1
    for i in range(k):
        for j in range(i + 1, k):
            cx = normals[i, 1] * normals[j, 2] - normals[i, 2] * normals[j, 1]
            cz = normals[i, 0] * normals[j, 1] - normals[i, 1] * normals[j, 0]
            cy = normals[i, 2] * normals[j, 0] - normals[i, 0] * normals[j, 2]
            if cx * cx + cy * cy + cz * cz < 1e-24:
                continue  # parallel normals span no face
            b = math.atan2(cz, cx)
            if b < 0.0:
                b += math.pi
            if b >= math.pi:
                b -= math.pi
            if 0.0 < b < RIGHT:
                cand[m] = b
                m += 1
    cand[m] = RIGHT
    m += 1
    c = np.sort(cand[:m])
    for s in range(m - 1):
        if c[s + 1] - c[s] <= 0.0:
            continue
        _tilted_up(0.5 * (c[s] + c[s + 1]), d)
        if not in_cone(normals, k, d):
            _tilted_up(c[s], d)
            nnls(normals, k, d, lam)
            carriers = 0
            for j in range(k):
                if lam[j] > CONE_TOL:
                    carriers += 1
            return c[s], carriers
    return RIGHT, 0


@jit
def exact_angles(sel, pos, radius, head, nxt, dims, sizes, r_max, tol, angle, carriers):
    """:func:`critical_tilt` of the grains ``sel`` (every other grain fixed)
    into ``angle`` [rad] and ``carriers``. Returns -1, or the first grain
    whose contact buffers overflowed."""
    bufs = contact_buffers(radius, tol)
    normals = bufs[2]
    lam = np.empty(normals.shape[0])
    for p in range(len(sel)):
        i = sel[p]
        k = contacts_of(i, pos, radius, head, nxt, dims, sizes, r_max, tol, bufs)
        if k < 0:
            return i
        angle[p], carriers[p] = critical_tilt(normals, k, lam)
    return -1


@jit
def rests_at_tilt(sel, alive, g, grid, flow, prm, out):
    """The engine's resting verdict (still water, gravity as in ``prm``) for
    the grains ``sel[p]`` with ``alive[p]``: ``out[p]`` True if it stays.
    ``g.fixed`` should be all True, so that every neighbour counts as a
    support. Returns -1, or the first grain whose buffers overflowed."""
    scr = scratch_for(g, flow.zeta.shape[0], prm.tol)
    lam = np.empty(scr.idx.shape[0])
    scr.fac[:] = 1.0
    scr.mk[:] = -1
    for p in range(len(sel)):
        if not alive[p]:
            continue
        i = sel[p]
        k = resting_contacts(i, g.pos[i], g.radius[i], g, grid, prm, 0.0, scr)
        if k < 0:
            return i
        out[p] = k > 0 and rest_holds(i, 0.0, g, flow, prm, scr.fac, scr.mk, scr.nrm, k, lam)
    return -1


def stepping_angles(sel, sim, step_deg):
    """Pocket angles [rad] of grains ``sel`` by tilting in steps of
    ``step_deg`` [deg] with the engine's resting verdict; NaN where the grain
    moves untilted, 90 deg where it rests at every step below 90 deg.

    ``sim`` is a :class:`bedsim.simulation.Simulation` in still water with
    drag off; its gravity is replaced step by step."""
    g = math.hypot(sim.prm.gx, sim.prm.gz)
    grid = sim.grid
    every = np.ones(len(sim.radius), dtype=np.bool_)
    rest = np.full(len(sim.radius), RESTING, dtype=np.int8)
    still = sim.grains._replace(state=rest, fixed=every)
    alive = np.ones(len(sel), dtype=np.bool_)
    holds = np.zeros(len(sel), dtype=np.bool_)
    angle = np.full(len(sel), RIGHT)
    nsteps = int(math.ceil(90.0 / step_deg - 1e-9))
    for s in range(nsteps):
        b = math.radians(min(s * step_deg, 90.0))
        prm = sim.prm._replace(gx=g * math.sin(b), gz=-g * math.cos(b))
        holds[:] = True
        code = rests_at_tilt(sel, alive, still, grid, sim.flow, prm, holds)
        if code >= 0:
            raise RuntimeError(f"contact buffers overflowed at grain {code}")
        moved = alive & ~holds
        angle[moved] = np.nan if s == 0 else b
        alive &= holds
        if not alive.any():
            break
    return angle


def pocket_angles(sim, method="exact", step_deg=0.05):
    """Pocket angles [deg] of every grain of ``sim`` (a still-water
    :class:`bedsim.simulation.Simulation` with drag off), NaN where not at
    the top of the bed, fixed, or unable to rest untilted; the number of
    carrying contacts at onset (``exact`` only; -1 elsewhere); and the mask
    of grains at the top of the bed."""
    n = len(sim.radius)
    g = sim.filled_grid()
    r_max = float(sim.radius.max())
    loaded = np.zeros(n, dtype=np.bool_)
    if carries_another(sim.pos, sim.radius, g.head, g.nxt, g.dims, g.sizes, r_max, sim.prm.tol,
                       loaded) >= 0:
        raise RuntimeError("contact buffers overflowed")
    surface = surface_mask(sim.pos, sim.radius, sim.prm.length, sim.prm.width) & ~loaded
    sel = np.flatnonzero(surface & ~sim.fixed).astype(np.int64)
    angle = np.full(n, np.nan)
    carriers = np.full(n, -1, dtype=np.int8)
    if method == "exact":
        a = np.empty(len(sel))
        c = np.empty(len(sel), dtype=np.int64)
        code = exact_angles(sel, sim.pos, sim.radius, g.head, g.nxt, g.dims, g.sizes, r_max,
                            sim.prm.tol, a, c)
        if code >= 0:
            raise RuntimeError(f"contact buffers overflowed at grain {code}")
        carriers[sel] = np.where(np.isnan(a), -1, c)
    else:
        a = stepping_angles(sel, sim, step_deg)
    angle[sel] = np.degrees(a)
    return angle, carriers, surface


def tilt_test(in_path, out_path, opts, cases, allow_partial=False, warn=None):
    """``bedsim tilt-test``: pocket angles of the grains at the surface of
    frame ``opts.frame`` of a bed or run file, written as a tilt file.
    ``opts`` is the validated ``tilt`` section and ``cases`` what
    :func:`bedsim.edge.case.stored_cases` reads from the file; a partial run
    file only with ``allow_partial`` (``warn`` is told).
    Returns :func:`bedsim.output.angle_summary` of the angles written."""
    from bedsim.build.grains import median_by_number, median_by_volume
    from bedsim.commands.run import fix_floor, load_forcing
    from bedsim.driver.simulation import Simulation
    from bedsim.io.netcdf import (
        angle_summary,
        grains_from_file,
        input_files,
        provenance_attrs,
        write_tilt,
    )

    case, still, is_bed, times = cases
    grains = grains_from_file(in_path, case, opts.frame, allow_partial, warn)
    if is_bed:  # as `run` will treat the bed (bed.fix_floor_grains)
        fix_floor(grains, case)
    d50, d50n = median_by_volume(grains.diameter), median_by_number(grains.diameter)
    sim = Simulation(still, grains, load_forcing(still), d50)
    angle, carriers, surface = pocket_angles(sim, opts.method, opts.step_deg or 0.0)
    attrs = provenance_attrs(case, d50=d50, d50_number=d50n,
                             title=f"bedsim tilt test of '{case.name}'")
    attrs.update({
        "source": (f"bedsim tilt-test ({opts.method}) of frame {int(opts.frame % len(times))} "
                   f"of the {'bed' if is_bed else 'run'} file {Path(in_path).name}"),
        "input_files": input_files([in_path]),
        "source_kind": "bed" if is_bed else "run",
        "frame_index": int(opts.frame % len(times)),
        "frame_time": float(times[opts.frame]),
        "tilt_method": opts.method,
        "tilt_step_deg": float(opts.step_deg) if opts.step_deg else 0.0,
        "surface_count": int(surface.sum()),
        "comment": ("pocket angle: tilt of gravity toward +x at which a surface grain, every "
                    "other grain held fixed, can no longer rest (bedsim.tilt)"),
    })
    write_tilt(out_path, angle=angle, carriers=carriers, surface=surface,
               diameter=grains.diameter, fixed=sim.fixed.astype(np.int8), pos=sim.pos,
               attrs=attrs)
    return angle_summary(angle)
