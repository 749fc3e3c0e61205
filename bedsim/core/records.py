"""Records of arrays: what the driver hands the compiled kernels, and the
initial grains a run starts from.

Numba-free. The records are named tuples (numba passes them to a kernel as
one argument and caches kernels that take them on disk, which a jitclass
does not allow). Every array in a record is C-contiguous and of one fixed
dtype, so that each kernel compiles once; scalars that change during a run
live in 1-element arrays, since a named tuple is immutable.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np


@dataclass
class Grains:
    """Initial grains: (N, 3) ``pos`` [m], (N, 3) ``vel`` [m/s], (N,)
    ``diameter`` [m], (N,) bool ``fixed``."""

    pos: np.ndarray
    vel: np.ndarray
    diameter: np.ndarray
    fixed: np.ndarray


# ---------------------------------------------------------------------------
# Records the compiled step takes (N grains, ns wake slices per grain)
# ---------------------------------------------------------------------------

GrainArrays = namedtuple("GrainArrays", [
    "pos",     # (N, 3) float64 [m] centres, x in [0, L), y in [0, W)
    "vel",     # (N, 3) float64 [m/s] centre velocities
    "radius",  # (N,) float64 [m]
    "vol",     # (N,) float64 [m3] volumes G
    "state",   # (N,) int8 1..5 (bedsim.core.state)
    "fixed",   # (N,) bool: never moves
    "sup",     # (N, 2) int64 supports of a moving grain: grain index, FLOOR or NONE
    "xu",      # (N,) float64 [m] unwrapped x (displacement through the periodic box)
])
"""Every grain's state: what a step reads and writes."""

Verdicts = namedtuple("Verdicts", [
    "valid",   # (N,) int8 cache kind (STALE, CACHED, UNCACHED, WAKE in bedsim.core.state)
    "u_lo",    # (N,) float64 [m/s] lowest local velocity at which the contacts still hold
    "u_hi",    # (N,) float64 [m/s] highest one
    "makers",  # (N, ns) int64 wake maker of each slice (-1 none; buried_code(j) buried by j)
    "ratios",  # (N, ns) float64 l_d / h_p of each slice's wake maker (inf none)
    "looked",  # (N, 2 + K) int64: step last looked at, contact count, contacts
])
"""The cached verdicts of resting grains (the shortcuts; unused with
``engine.direct``)."""

Grid = namedtuple("Grid", [
    "head",    # (ncells,) int64 first grain of each cell, -1 empty
    "nxt",     # (N,) int64 next grain in the same cell, -1 last
    "dims",    # (3,) int64 cells along x, y, z
    "sizes",   # (3,) float64 [m] cell edge lengths
])
"""The cell list of :mod:`bedsim.core.neighbours`."""

ContactFilter = namedtuple("ContactFilter", [
    "limit",   # only grains j < limit are contacts
    "state",   # (N,) int8 states, or empty: no test of the state
    "fixed",   # (N,) bool (with state)
    "vel",     # (N, 3) float64 [m/s] (with state)
    "slow2",   # [m2/s2] a moving, unfixed grain counts if |v|^2 < slow2 (-1: never)
])
"""Which grains :func:`bedsim.core.contacts.contacts_near` takes as contacts."""

Flow = namedtuple("Flow", [
    "useries",  # (n,) float64 [m/s] forcing samples u0 at forcing times f_t0 + k f_dt
    "zeta",     # (ns,) float64 slice heights over the radius, in (-1, 1)
    "area",     # (ns,) float64 slice areas over r^2
])
"""What the fluid force needs besides the grains and the parameters."""

Ledger = namedtuple("Ledger", [
    "crossing",  # (1,) float64 [m3] net grain volume through x = L since last taken
    "stats",     # (N_COUNTERS,) int64 event counters, then phase cycle counters
    "impulse",   # (N_SOURCES, 3) float64 [N s] impulse of each source on the grains'
                 # momentum since the start (bedsim.core.step.momentum)
    "impacts",   # (cap, 9) float64 the impact log (bedsim.core.step.impacts.log_impact);
                 # cap 0: none kept
    "n_impacts",  # (2,) int64 rows written since last taken, rows dropped (log full)
])
"""What a step accumulates for the driver."""

Scratch = namedtuple("Scratch", [
    "cand",  # (N,) int64 neighbour candidates of a search (one never visits a grain twice)
    "wc",    # (2N + 2,) int64 wake candidates of a grain: makers, burying grains, count
    "idx",   # (K,) int64 contacts: grain index or FLOOR (K: contacts.contact_capacity)
    "nrm",   # (K, 3) float64 contact normals, from the contact toward the grain
    "dinv",  # (K,) float64 1 / (r + r_j) [1/m], 0 for the floor
    "fac",   # (ns,) float64 wake factor of each slice
    "mk",    # (ns,) int64 wake maker of each slice
    "rt",    # (ns,) float64 l_d / h_p of each slice's maker
    "work",  # (12, 3) float64 RK4 stages: 4 accelerations, 4 velocities, state, velocity,
             # force, tangential acceleration
    "imp",   # (2, N_SOURCES, 3) float64 [N s] impulses of the leg that ends in the event
             # loop's state (x1, v1) [0] and in its trial state (xs, vs) [1]
    "pend",  # (N_SOURCES, 3) float64 [N s] impulses of the moving grain's step so far,
             # booked into the ledger when the step is written back
    "fault",  # (2,) int64 a buffer that overflowed (OVERFLOW_* of step.buffers, 0 none)
              # and the grain whose search it was
    "rest",  # (3, 3) float64 coming to rest: the load at zero velocity [N], a trial
             # position [m], a contact normal
    "lam",   # (K,) float64 [N] the contacts' normal forces of the resting verdict
])
"""Buffers one grain's work needs, reused from grain to grain."""

Motion = namedtuple("Motion", [
    "i",       # the moving grain
    "sups",    # (2,) int64 its supports
    "k",       # how many of them hold (0, 1, 2)
    "nwc",     # how many wake candidates scr.wc holds
    "grains",  # GrainArrays
    "flow",    # Flow
    "prm",     # Params
    "scr",     # Scratch
])
"""Everything the force on a moving grain depends on during one leg of its
step: the context the integrator passes to the one force entry point."""

Cluster = namedtuple("Cluster", [
    # M members at most, P pairs at most (bedsim.core.step.cluster)
    "m",     # (M,) int64 the members (grain indices, in index order)
    "sups",  # (M, 2) int64 each member's resting or fixed supports (or FLOOR)
    "k",     # (M,) int64 how many hold
    "nwc",   # (M,) int64 wake candidates of each member
    "wc",    # (W,) int64 the members' wake candidates, each member's in Scratch.wc's
             # layout (makers first, burying grains last) at wc[woff[m]:woff[m + 1]]
    "woff",  # (M + 1,) int64 where each member's wake candidates begin in wc
    "row",   # (N,) int64 each grain's row in m if it is a member (stale elsewhere:
             # grain j is a member iff row[j] < members and m[row[j]] == j)
    "pa", "pb",  # (P,) int64 the members (rows of m) of each pair (pb -1: a resting grain)
    "act",   # (P,) bool: the pair presses (not separating at the step's start)
    "x0", "v0", "x1", "v1", "xs", "vs",  # (M, 3) float64 states [m, m/s]
    "ka", "kv",  # (4, M, 3) float64 RK4 stage accelerations and velocities
    "f",     # (M, 3) float64 [N] drag plus weight at the last evaluation
    "fi",    # (M, 3) float64 [N] the contact forces among members on each
    "acc",   # (M, 3) float64 [m/s2]
    "nrm",   # (M, 2, 3) float64 support normals
    "dinv",  # (M, 2) float64 1 / (r + r_j) of each support [1/m]
    "lam",   # (M, 2) float64 [N] the supports' normal forces
    "mn", "mt",  # (M,) float64 normal and tangential masses [kg]
    "pn",    # (P, 3) float64 each pair's normal, from pb toward pa
    "ana", "anb",  # (P, 3) float64 the inverse mass of pa and of pb applied to pn
    "lc",    # (P,) float64 [N] or [N s] the pairs' normal forces or impulses
    "dg",    # (P,) float64 the Delassus matrix's diagonal on the pairs in use (0: held)
    "q",     # (P,) float64 each pair's free term
    "imp",   # (2, N_SOURCES, 3) float64 [N s] impulses of the accepted and trial legs
    "tmp",   # (4, 3) float64 work vectors
    "xt", "vt",  # (M, 3) float64 trial states [m, m/s]
    "use",   # (P,) bool: the pair is in the problem being solved
    "ix",    # (P,) int64 the pairs in use, in order
    "qc", "lcc",  # (P,) float64 free term and unknowns of the problem on them
    "pj",    # (P,) int64 the resting or fixed grain (or FLOOR) of a pair with pb = -1
    "fs",    # (M, 3) float64 [N] or [N s] the part of fi from resting grains
    "skip",  # (M + P + 2,) int64 the grains a member's collision search passes over
    "xr", "vr",  # (M, 3) float64 the last full leg's RK4 end, before settling [m, m/s]
    "cnt",   # (2,) int64 pairs of members, all pairs
    "fp",    # (M, 3) float64 [N] or [N s] the pairs' net force on each member while solving
    "nb",    # (M, K) int64 the resting and fixed grains near each member (step_end)
    "nnb",   # (M,) int64 how many (-1: none gathered in this step, or more than K)
    "xnb",   # (M, 3) float64 where each member's nb were gathered [m]
    "rnb",   # (M,) float64 the surface gap [m] within which nb holds every such grain
    "held",  # (M,) bool: put back where its step began, held there (step_end)
])
"""The work arrays of the step of one cluster of touching moving grains."""

World = namedtuple("World", [
    "grains",    # GrainArrays
    "verdicts",  # Verdicts
    "grid",      # Grid
    "flow",      # Flow
    "prm",       # Params
    "scr",       # Scratch
    "ledger",    # Ledger
    "slack",     # float [m]: how far any grain can move in this step (stale cell lists)
    "step",      # int: the step's number (t = step dt)
    "done",      # (N,) bool: visited in this step's sweep
    "resume",    # (N, 2) float64 [s]: a suspended grain's time and the step time it
                 # has left (negative: not suspended)
    "cl",        # (5, N) int64 clusters of touching moving grains found at the step's
                 # start (bedsim.core.step.cluster; rows ROOT, SIZE, FIRST, NEXT, TAIL)
    "clu",       # Cluster: the work arrays of one cluster's step
])
"""Everything one step works on, built once per step by the step loop."""
