"""Case -> the numbers the compiled engine uses, in one place.

:func:`make_params` is the only code that reads the validated case on behalf
of the kernels; they receive a :class:`Params` named tuple (numba passes it
by value) and never see YAML, files or the case object.
"""

from __future__ import annotations

import math
from collections import namedtuple

from bedsim.core.collisions import LAW_MEASURED, LAW_STEP
from bedsim.core.drag import CURVE_CONSTANT, CURVE_STANDARD
from bedsim.core.profile import KAPPA, reference_height

C_M = 0.5
"""Added-mass coefficient of a sphere (Auton 1987)."""

Params = namedtuple("Params", [
    "rho_s",        # grain density [kg/m3]
    "rho_f",        # fluid density [kg/m3]
    "mu",           # dynamic viscosity [Pa s]
    "gx", "gz",     # gravity vector [m/s2], tilted toward +x by gravity.tilt_deg
    "rho_weight",   # density multiplying G g in the weight: rho_s - rho_f,
                    # or rho_s without buoyancy
    "cm_rho_f",     # added mass per volume, C_m rho_f (0 without added mass) [kg/m3]
    "drag_on",      # 1: fluid drag
    "wake_on",      # 1: wake shading
    "curve",        # drag curve code (bedsim.drag)
    "cd_const",     # C_D of the constant curve
    "wake_offset",  # offset in erf((l_d - offset h_p) / (5 h_p)) (Eqs. 1-3)
    "wake_search",  # upstream search distance [m] = wake.search_d50 * D50
    "bury",         # 1: slices below a resting or fixed grain feel no flow (wake.buried)
    "noslip",       # 1: exact rolling on two supports, 0: the paper's 7/5
    "restitution",  # e (dry, with the measured law)
    "st_crit",      # critical collision Stokes number (the step law)
    "law",          # restitution law: LAW_STEP or LAW_MEASURED (bedsim.core.collisions)
    "friction",     # Coulomb coefficient of the tangential impulse at impacts on the bed
    "z_top",        # bed top [m] (bedsim.core.profile)
    "z_ref",        # height of the bed top above the log profile's zero plane [m]
    "ustar_kappa",  # u* / kappa [m/s] of the log profile; 0: uniform
    "lift_on",      # 1: lift from the top and bottom slices (Wiberg & Smith 1985)
    "c_lift",       # lift coefficient C_L
    "binary",       # 1: binary collisions between moving grains, 0: refuse (revert)
    "cluster",      # touching moving grains stepped together (with binary impacts): 0 off,
                    # 1 events located, 2 events at the step's end (bedsim.core.step.cluster)
    "tol",          # contact tolerance [m]
    "length", "width",  # periodic box [m]
    "u_bar",        # mean (advection) velocity [m/s]; 0 is still water
    "lag",          # L / u_bar [s]: forcing time at x = 0 minus run time
    "f_t0", "f_dt",  # forcing samples: first time and spacing [s]
    "dt",           # time step [s]
    "direct",       # 1: every shortcut off
    "rest_speed",   # [m/s]
    "r_max",        # largest grain radius [m]
    "planted_sink",  # tests only: fraction of the velocity each binary impact drops
                     # without booking it in the momentum ledger (0 in every run)
])


def make_params(case, *, d50, r_max, forcing, z_top=0.0, d84=None, planted_sink=0.0):
    """Engine parameters from a validated case, the bed's D50 [m], its largest
    radius [m], the sampled :class:`bedsim.forcing.Forcing`, and for
    ``forcing.profile: log`` the bed top ``z_top`` [m] and D84 [m]
    (:mod:`bedsim.core.profile`). ``planted_sink`` is for the test of the
    momentum ledger only."""
    log_profile = case.forcing.profile == "log"
    tilt = math.radians(case.gravity.tilt_deg)
    g = case.gravity.g
    phys = case.physics
    rho_s, rho_f = case.sediment.density, case.fluid.density
    return Params(
        rho_s=rho_s,
        rho_f=rho_f,
        mu=case.fluid.viscosity,
        gx=g * math.sin(tilt),
        gz=-g * math.cos(tilt),
        rho_weight=(rho_s - rho_f) if phys.buoyancy else rho_s,
        cm_rho_f=C_M * rho_f if phys.added_mass else 0.0,
        drag_on=int(phys.drag),
        wake_on=int(phys.wake and forcing.u_bar > 0.0),
        curve=CURVE_CONSTANT if case.drag.curve == "constant" else CURVE_STANDARD,
        cd_const=float(case.drag.cd or 0.45),
        wake_offset=case.wake.offset,
        wake_search=case.wake.search_d50 * d50,
        bury=int(case.wake.buried == "sheltered"),
        noslip=int(case.rolling.two_supports == "no-slip"),
        restitution=case.collisions.restitution,
        st_crit=float(case.collisions.critical_stokes or 0.0),
        law=LAW_MEASURED if case.collisions.law == "measured" else LAW_STEP,
        friction=float(case.collisions.friction),
        z_top=float(z_top),
        z_ref=reference_height(case.forcing.z0_d84 * (d84 if d84 is not None else d50),
                               case.forcing.ustar_ratio) if log_profile else 1.0,
        ustar_kappa=forcing.ustar / KAPPA if log_profile else 0.0,
        lift_on=int(phys.lift and phys.drag),
        c_lift=float(case.lift.coefficient),
        binary=int(case.collisions.moving in ("binary", "cluster")),
        cluster=(0 if case.collisions.moving != "cluster"
                 else 1 if case.collisions.cluster_events == "located" else 2),
        tol=case.collisions.tolerance,
        length=case.domain.length,
        width=case.domain.width,
        u_bar=forcing.u_bar,
        lag=forcing.lag,
        f_t0=forcing.t0,
        f_dt=forcing.dt,
        dt=case.time.dt,
        direct=int(case.engine.direct),
        rest_speed=case.engine.rest_speed,
        r_max=float(r_max),
        planted_sink=float(planted_sink),
    )
