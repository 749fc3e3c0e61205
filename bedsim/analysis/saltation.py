"""Single-grain saltation: hops from the engine's impact log, and the
published fits they are compared with (docs/validation.md, "Single-grain
saltation").

A **hop** runs from one impact of the grain with the bed to its next
impact, both met in free flight, where the first impact was a rebound (the
grain left the bed at once). A hop that starts with a damped impact (the
grain then rolled before it flew again) is not a saltation hop and is
counted apart. Impacts come from the engine (``Simulation(...,
impact_log=N)``, one row per impact with a resting or fixed grain or the
floor, at the located instant of contact); the grain's track sampled
between them gives only the unwrapping of x across the periodic box and
the hop's greatest height.

Per hop, in SI units:

- length ``L_s`` [m]: the downstream distance between the two impacts;
- height ``H_s`` [m]: the greatest height of the grain's *bottom* above the
  bed top ``z_top`` during the hop (the height of its centre would be
  ``H_s + D/2``);
- speed ``u_s`` [m/s]: ``L_s`` over the hop's duration, the mean
  downstream speed.

Sklar & Dietrich (2004) fitted, with the transport stage
``T = tau* / tau*_c - 1`` and ``R = rho_s / rho_f - 1``,

    H_s / D = 1.44 T^0.50,   L_s / D = 8.0 T^0.88,   u_s / sqrt(R g D) = 1.56 T^0.56,

using ``tau*_c = 0.03`` (:data:`SD_TAU_C`). Their hop length is also
divided by ``sqrt(1 - (u*/w_f)^2)`` near suspension, which is left out here
(for gravel in water ``u* / w_f`` stays small at T <= 5).

Reference: Sklar, L.S. & Dietrich, W.E. (2004) A mechanistic model for
river incision into bedrock by saltating bed load. Water Resour. Res. 40,
W06301.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SD_TAU_C = 0.03
"""The critical Shields stress Sklar & Dietrich (2004) used for their fits."""

# columns of the engine's impact log (Simulation.impacts)
(IMP_T, IMP_GRAIN, IMP_OTHER, IMP_X, IMP_Y, IMP_Z, IMP_VN, IMP_REBOUND, IMP_SUPPORTS,
 N_IMPACT_COLUMNS) = range(10)
IMPACT_COLUMNS = ("t", "grain", "other", "x", "y", "z", "vn", "rebound", "supports")
"""Names of the impact log's columns: time [s], the moving grain, what it
hit (a grain index or -2 for the floor), its centre at contact [m] (x
wrapped into the box), the normal approach speed [m/s], 1 for a rebound
and 0 for a damped impact, and how many supports the grain had (0: in free
flight)."""


def transport_stage(tau_star, tau_c=SD_TAU_C):
    """``T = tau* / tau*_c - 1`` [-]."""
    return np.asarray(tau_star, dtype=float) / tau_c - 1.0


def shields_of_stage(stage, tau_c=SD_TAU_C):
    """``tau* = tau*_c (T + 1)`` [-]."""
    return tau_c * (np.asarray(stage, dtype=float) + 1.0)


def sklar_dietrich(stage):
    """Sklar & Dietrich's (2004) fits at transport stage ``stage``:
    ``(H_s / D, L_s / D, u_s / sqrt(R g D))``."""
    t = np.asarray(stage, dtype=float)
    return 1.44 * t**0.50, 8.0 * t**0.88, 1.56 * t**0.56


@dataclass(frozen=True)
class Hops:
    """The hops of one grain (arrays of one entry per hop, SI units) and the
    impacts that did not start one."""

    t_start: np.ndarray    # [s]
    duration: np.ndarray   # [s]
    length: np.ndarray     # [m]
    height: np.ndarray     # [m] of the bottom above the bed top
    speed: np.ndarray      # [m/s]
    impacts: int           # impacts from free flight
    rebounds: int          # of which rebounds

    def __len__(self):
        return len(self.length)


def unwrap_x(t_event, x_event, t_track, xu_track, length):
    """Unwrapped downstream positions of events at times ``t_event`` [s]
    with wrapped ``x_event`` [m], from a track of the grain's unwrapped x
    ``xu_track`` [m] at times ``t_track`` [s] sampled finely enough that the
    grain moves less than half the box ``length`` [m] between samples."""
    t_track = np.asarray(t_track, dtype=float)
    k = np.clip(np.searchsorted(t_track, t_event, side="right") - 1, 0, len(t_track) - 1)
    ref = np.asarray(xu_track, dtype=float)[k]
    x_event = np.asarray(x_event, dtype=float)
    return x_event + length * np.round((ref - x_event) / length)


def hops_from_impacts(impacts, t_track, xu_track, z_track, radius, z_top, length):
    """The hops of one grain.

    ``impacts``: (n, N_IMPACT_COLUMNS) rows of the engine's impact log for
    that grain, in time order. ``t_track``, ``xu_track``, ``z_track``: its
    track sampled between them (times [s], unwrapped x [m], centre height
    [m]), the first sample no later than the first impact. ``radius`` [m],
    bed top ``z_top`` [m], box ``length`` [m]."""
    imp = np.asarray(impacts, dtype=float).reshape(-1, N_IMPACT_COLUMNS)
    free = imp[imp[:, IMP_SUPPORTS] == 0]
    t = free[:, IMP_T]
    x = unwrap_x(t, free[:, IMP_X], t_track, xu_track, length)
    rebound = free[:, IMP_REBOUND] == 1
    t_track = np.asarray(t_track, dtype=float)
    z_track = np.asarray(z_track, dtype=float)
    rows = []
    for a in range(len(free) - 1):
        if not rebound[a]:
            continue
        t0, t1 = t[a], t[a + 1]
        if t1 <= t0:
            continue
        inside = (t_track > t0) & (t_track < t1)
        top = max([free[a, IMP_Z], free[a + 1, IMP_Z], *z_track[inside]])
        rows.append((t0, t1 - t0, x[a + 1] - x[a], top - radius - z_top))
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    dur = arr[:, 1]
    return Hops(t_start=arr[:, 0], duration=dur, length=arr[:, 2], height=arr[:, 3],
                speed=arr[:, 2] / np.where(dur > 0, dur, np.nan),
                impacts=int(len(free)), rebounds=int(rebound.sum()))


def hop_summary(hops: Hops, diameter, submerged_g):
    """Means and standard errors of a set of hops, made dimensionless with
    the grain's ``diameter`` [m] and ``sqrt(R g D)`` (``submerged_g`` = R g
    [m/s2]): a dict of ``n``, ``height_d``, ``length_d``, ``speed_rgd``, each
    with ``_se``, and the rebound fraction of free-flight impacts."""
    scale_u = math.sqrt(submerged_g * diameter)
    out = {"n": len(hops),
           "rebound_fraction": hops.rebounds / hops.impacts if hops.impacts else math.nan}
    for name, values in (("height_d", hops.height / diameter),
                         ("length_d", hops.length / diameter),
                         ("speed_rgd", hops.speed / scale_u)):
        n = len(values)
        out[name] = float(np.mean(values)) if n else math.nan
        out[name + "_se"] = float(np.std(values, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    return out
