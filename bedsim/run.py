"""``bedsim run``: where the grains come from, the run loop, the run file.

Grains come from ``scene.particles`` if the case has them, else from a bed
file (``--bed``), else from a bed built exactly as ``build-bed`` would with
the same case and seed.
"""

from __future__ import annotations

import math

import netCDF4
import numpy as np

from .bed import build_bed
from .contacts import count_contacts, recount_contacts
from .errors import InputError
from .forcing import make_forcing
from .grains import median_by_number, median_by_volume
from .output import RunWriter, provenance_attrs
from .simulation import Grains, Simulation


def grains_from_scene(case) -> Grains:
    ps = case.scene.particles
    return Grains(pos=np.array([[p.x, p.y, p.z] for p in ps], dtype=float),
                  vel=np.array([[p.vx, p.vy, p.vz] for p in ps], dtype=float),
                  diameter=np.array([p.diameter for p in ps], dtype=float),
                  fixed=np.array([bool(p.fixed) for p in ps]))


def open_netcdf(name):
    """``netCDF4.Dataset(name)`` for reading; a file that is not NetCDF is
    an :class:`InputError`."""
    try:
        return netCDF4.Dataset(name, "r")
    except OSError as err:
        raise InputError(name, None, f"cannot be read as NetCDF ({err.strerror or err})") from None


def grains_from_file(path, case, frame=-1) -> Grains:
    """Grains of a bed or run file (frame ``frame``, the last by default).
    The file's domain must be the case's."""
    name = str(path)
    with open_netcdf(name) as ds:
        for var in ("x", "y", "z", "diameter"):
            if var not in ds.variables:
                raise InputError(name, var, "missing: not a bedsim bed or run file")
        nt = len(ds.dimensions["time"])
        if nt == 0:
            raise InputError(name, "time", "the file has no frames")
        if not -nt <= frame < nt:
            raise InputError(name, "--frame", f"must be in [0, {nt - 1}], got {frame}")
        pos = np.stack([np.asarray(ds[v][frame, :], dtype=float) for v in ("x", "y", "z")], axis=1)
        vel = np.zeros_like(pos)
        if all(v in ds.variables for v in ("vx", "vy", "vz")):
            vel = np.stack([np.asarray(ds[v][frame, :], dtype=float) for v in ("vx", "vy", "vz")], axis=1)
        diameter = np.asarray(ds["diameter"][:], dtype=float)
        fixed = np.asarray(ds["fixed"][:], dtype=bool) if "fixed" in ds.variables else np.zeros(len(diameter), bool)
        for key, mine in (("domain_length", case.domain.length), ("domain_width", case.domain.width)):
            if key in ds.ncattrs() and not math.isclose(float(ds.getncattr(key)), mine, rel_tol=1e-12):
                raise InputError(name, "domain." + key.split("_")[1],
                                 f"the file's box is {float(ds.getncattr(key))} m, the case's {mine} m")
    if not np.all(np.isfinite(pos)) or not np.all(diameter > 0):
        raise InputError(name, "x", "positions must be finite and diameters positive")
    return Grains(pos=pos, vel=vel, diameter=diameter, fixed=fixed)


def fix_floor(grains, case):
    """Grains touching the floor of a built or loaded bed never move, when
    ``bed.fix_floor_grains`` (the immobile base)."""
    if case.bed.fix_floor_grains:
        on_floor = grains.pos[:, 2] - grains.diameter / 2.0 < case.collisions.tolerance
        grains.fixed = grains.fixed | on_floor


def initial_grains(case, bed_path=None, progress=None):
    """Grains the run starts from, and their D50 by volume and by number [m]."""
    if case.scene.particles is not None:
        grains = grains_from_scene(case)
    elif bed_path is not None:
        grains = grains_from_file(bed_path, case)
    else:
        bed = build_bed(case, progress=progress)
        grains = Grains(pos=bed.pos, vel=np.zeros_like(bed.pos), diameter=bed.diameter,
                        fixed=bed.fixed.astype(bool))
    if case.scene.particles is None:
        fix_floor(grains, case)
    return grains, median_by_volume(grains.diameter), median_by_number(grains.diameter)


def shields(case, forcing, d50):
    """tau* (Eq. 53) from u* = ustar_ratio * u_bar (scaled) and D50."""
    rho_f, rho_s, g = case.fluid.density, case.sediment.density, case.gravity.g
    return rho_f * forcing.ustar**2 / ((rho_s - rho_f) * g * d50)


def phi_scale(case, d50):
    """The denominator of Eq. 52, ``((s - 1) g D50^3)^(1/2)`` [m2/s]."""
    s = case.sediment.density / case.fluid.density
    return math.sqrt(max(s - 1.0, 0.0) * case.gravity.g * d50**3)


def frame_contacts(sim):
    """Contacts of every grain now (int8, floor counted), recounted only
    around the grains that moved since the last call (recount_contacts)."""
    n = len(sim.radius)
    g = sim.filled_grid()
    args = (sim.radius, n, g.head, g.nxt, g.dims, g.sizes, float(sim.radius.max()),
            sim.case.collisions.tolerance)
    if sim._contacts_memory is None:
        out = np.zeros(n, dtype=np.int64)
        count_contacts(sim.pos, *args, out)
    else:
        old, out = sim._contacts_memory
        recount_contacts(sim.pos, old, *args, out)
    sim._contacts_memory = (sim.pos.copy(), out)
    return out.astype(np.int8)


def execute(case, out_path, *, bed_path=None, progress=None, build_progress=None):
    """Run the case and write the run file; returns the :class:`Simulation`."""
    forcing = make_forcing(case)
    grains, d50, d50n = initial_grains(case, bed_path, build_progress)
    sim = Simulation(case, grains, forcing, d50)
    dt = case.time.dt
    n_total = int(round(case.time.duration / dt))
    every = max(1, int(round(case.time.output_interval / dt)))
    per_bin = max(1, int(round(case.flux.bin / dt)))
    tau = shields(case, forcing, d50)
    scale = phi_scale(case, d50)
    attrs = provenance_attrs(case, d50=d50, d50_number=d50n,
                             title=f"bedsim run '{case.name}'")
    attrs["tau_star"] = float(tau)
    attrs["phi_s_mean"] = float("nan")
    attrs["u_bar"] = float(forcing.u_bar)
    attrs["u_star"] = float(forcing.ustar)
    writer = RunWriter(out_path, diameter=grains.diameter, fixed=grains.fixed.astype(np.int8),
                       attrs=attrs, flush_frames=case.output.flush_frames)
    sim.classify()
    width = case.domain.width
    fluxes = []

    def frame():
        sim.sample_hiding()
        writer.add_frame(sim.time, sim.pos, sim.vel, sim.state, frame_contacts(sim),
                         forcing.at_inlet(sim.time), sim.xu)

    def run_attrs():
        mean = float(np.mean(fluxes)) / scale if fluxes and scale > 0 else float("nan")
        extra = {"phi_s_mean": mean, "steps_done": int(sim.step)}
        extra.update({f"stat_{k}": v for k, v in sim.stats_dict().items()})
        return extra

    frame()
    while sim.step < n_total:
        nxt = min(n_total, (sim.step // every + 1) * every, (sim.step // per_bin + 1) * per_bin)
        sim.advance(nxt - sim.step)
        if sim.step % per_bin == 0 or sim.step == n_total:
            steps_in_bin = sim.step - ((sim.step - 1) // per_bin) * per_bin
            q = sim.take_crossing() / (width * steps_in_bin * dt)
            fluxes.append(q)
            writer.add_flux(sim.time, q, q / scale if scale > 0 else float("nan"))
        if sim.step % every == 0 or sim.step == n_total:
            frame()
        if progress is not None:
            progress(sim.step, n_total)
        if writer.due:
            writer.flush(sim.hiding_ratio(), run_attrs())
    writer.flush(sim.hiding_ratio(), run_attrs())
    return sim
