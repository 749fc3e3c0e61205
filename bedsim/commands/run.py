"""``bedsim run``: where the grains come from, the run loop, the run file.

Grains come from ``scene.particles`` if the case has them, else from a bed
file (``--bed``), else from a bed built exactly as ``build-bed`` would with
the same case and seed.
"""

from __future__ import annotations

import math
import os

import numpy as np

from bedsim.build.bed import build_bed
from bedsim.build.grains import median_by_number, median_by_volume
from bedsim.core.forcing import Forcing, make_forcing
from bedsim.core.records import Grains
from bedsim.driver.guards import GuardError, pair_gaps
from bedsim.driver.simulation import BufferOverflow, Schedule, Simulation
from bedsim.edge.errors import InputError
from bedsim.io import checkpoint
from bedsim.io.forcing_files import read_series
from bedsim.io.netcdf import (
    RunWriter,
    after_spin_up,
    grains_from_file,
    input_files,
    provenance_attrs,
)


def check_scene(case) -> None:
    """Before a run: the scene grains lie in the box (0 <= x < L, 0 <= y < W)
    and overlap no other grain by more than ``collisions.tolerance``
    (periodic in x and y), else an :class:`InputError` naming the grain.
    (Not part of loading a case: geometric tests may build any scene.)"""
    ps = case.scene.particles
    if ps is None:
        return
    where = str(case.source)
    length, width = case.domain.length, case.domain.width
    for i, p in enumerate(ps):
        for axis, size, side in (("x", length, "length"), ("y", width, "width")):
            value = getattr(p, axis)
            if not 0.0 <= value < size:
                raise InputError(where, f"scene.particles[{i}].{axis}",
                                 f"must be in [0, domain.{side}) = [0, {size:g}) m, "
                                 f"got {value:g}")
    pos = np.array([[p.x, p.y, p.z] for p in ps])
    r = np.array([p.diameter for p in ps]) / 2.0
    tol = case.collisions.tolerance
    i, j, gap = pair_gaps(pos, r, length, width)
    over = gap < -tol
    if over.any():
        # the first grain (by index) that overlaps a later one, and its deepest overlap
        first = int(i[over].min())
        mine = np.flatnonzero(over & (i == first))
        k = mine[int(np.argmin(gap[mine]))]
        raise InputError(where, f"scene.particles[{int(j[k])}]",
                         f"overlaps scene.particles[{first}] by {-gap[k]:.3g} m (more than "
                         f"collisions.tolerance = {tol:g} m); grains may touch, not overlap")


def grains_from_scene(case) -> Grains:
    """The grains of ``scene.particles``, as they are (a run checks them
    first: :func:`check_scene`)."""
    ps = case.scene.particles
    return Grains(pos=np.array([[p.x, p.y, p.z] for p in ps], dtype=float),
                  vel=np.array([[p.vx, p.vy, p.vz] for p in ps], dtype=float),
                  diameter=np.array([p.diameter for p in ps], dtype=float),
                  fixed=np.array([bool(p.fixed) for p in ps]))


def series_file(case):
    """The forcing series file of the case (``forcing.file``), or None."""
    return case.forcing.file if case.forcing.kind == "series" else None


def load_forcing(case, sample_dt: float | None = None) -> Forcing:
    """The :class:`Forcing` of a validated case, reading ``forcing.file``
    when the kind is ``series`` (see :func:`bedsim.core.forcing.make_forcing`)."""
    series = read_series(str(series_file(case))) if series_file(case) is not None else None
    return make_forcing(case, sample_dt, series=series)


def fix_floor(grains, case):
    """Grains touching the floor of a built or loaded bed never move, when
    ``bed.fix_floor_grains`` (the immobile base)."""
    if case.bed.fix_floor_grains:
        on_floor = grains.pos[:, 2] - grains.diameter / 2.0 < case.collisions.tolerance
        grains.fixed = grains.fixed | on_floor


def initial_grains(case, bed_path=None, progress=None, allow_partial=False, warn=None):
    """Grains the run starts from, and their D50 by volume and by number [m]
    (a partial run file as the bed only with ``allow_partial``)."""
    if case.scene.particles is not None:
        check_scene(case)
        grains = grains_from_scene(case)
    elif bed_path is not None:
        grains = grains_from_file(bed_path, case, allow_partial=allow_partial, warn=warn)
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


def momentum_attrs(budget):
    """The run file's attributes of the momentum ledger
    (:meth:`Simulation.momentum_budget`): the relative remainder, the change
    and each source's impulse as (x, y, z) [N s]."""
    attrs = {"momentum_unaccounted": budget["unaccounted_relative"],
             "momentum_change": budget["change"]}
    attrs.update({f"momentum_source_{name}": v for name, v in budget["sources"].items()})
    return attrs


CORRUPT_AT_FRAME = "BEDSIM_TEST_CORRUPT_AT_FRAME"
"""Test-only: ``N:I:nan`` or ``N:I:overlap`` breaks grain ``I`` before
frame ``N`` (counted from 0 in this process) is taken: its height becomes
NaN, or it is moved onto the next grain (the runtime guards' tests)."""


def _test_corrupt(sim, frame):
    spec = os.environ.get(CORRUPT_AT_FRAME)
    if not spec:
        return
    at, grain, kind = spec.split(":")
    if int(at) != frame:
        return
    i = int(grain)
    if kind == "nan":
        sim.pos[i, 2] = float("nan")
    else:
        j = (i + 1) % len(sim.radius)
        sim.pos[i] = sim.pos[j] + np.array([0.1 * sim.radius[j], 0.0, 0.0])


def resume_point(case, out_path, forcing):
    """The last checkpoint of a run of ``case`` into ``out_path``
    (:func:`bedsim.io.checkpoint.read_state`), or None if there is none; a
    checkpoint of another case or forcing series is an :class:`InputError`."""
    saved = checkpoint.read_state(out_path)
    if saved is None:
        return None
    meta = saved[2]
    where = str(checkpoint.folder(out_path))
    if meta["config"] != case.to_yaml():
        raise InputError(where, None, "the checkpoint is of another case; resume with the case "
                         "file and --set options the run began with")
    if meta["forcing"] != checkpoint.digest(forcing.u):
        raise InputError(where, "forcing", "the forcing series differs from the one the "
                         "checkpointed run saw (was forcing.file changed?)")
    return saved


def execute(case, out_path, *, bed_path=None, progress=None, build_progress=None,
            allow_partial=False, warn=None, resume=False, should_stop=None):
    """Run the case and write the run file; returns the :class:`Simulation`
    (its ``step`` short of the schedule's total if ``should_stop()`` ended
    the run early, after a checkpoint). The file is ``OUT.part`` until the
    run is complete, then ``OUT`` (:class:`bedsim.io.netcdf.RunWriter`); a
    partial ``bed_path`` is refused unless ``allow_partial``. With
    ``resume`` the run goes on from the last checkpoint of ``OUT.part``
    (starting afresh if there is none); the grains then come from it."""
    forcing = load_forcing(case)
    saved = resume_point(case, out_path, forcing) if resume else None
    if saved is None:
        grains, d50, d50n = initial_grains(case, bed_path, build_progress, allow_partial, warn)
        meta = {"d50": d50, "d50_number": d50n, "t_start": None, "flux_ends": [],
                "flux": [], "config": case.to_yaml(), "forcing": checkpoint.digest(forcing.u)}
    else:
        arrays, chunks, meta, attrs, hiding = saved
        d50 = meta["d50"]
        grains = Grains(pos=arrays["g_pos"], vel=arrays["g_vel"], diameter=arrays["diameter"],
                        fixed=arrays["fixed"])
    # a resumed run keeps the bed top of the grains it first started from
    sim = Simulation(case, grains, forcing, d50,
                     bed_top=None if saved is None else attrs.get("bed_top"))
    tau = shields(case, forcing, d50)
    scale = phi_scale(case, d50)
    if saved is None:
        attrs = provenance_attrs(case, d50=d50, d50_number=d50n,
                                 title=f"bedsim run '{case.name}'")
        attrs["tau_star"] = float(tau)
        attrs["phi_s_mean"] = float("nan")
        attrs["spin_up"] = float(case.flux.spin_up)
        attrs["momentum_unaccounted"] = float("nan")
        attrs["u_bar"] = float(forcing.u_bar)
        attrs["u_star"] = float(forcing.ustar)
        attrs["forcing_intensity"] = float(forcing.intensity)  # resolved (auto), NaN if none
        attrs["bed_top"] = float(sim.bed_top)
        from_bed = bed_path if case.scene.particles is None else None
        attrs["input_files"] = input_files([from_bed, series_file(case)])
        attrs["grains_from"] = ("scene.particles" if case.scene.particles is not None
                                else "bed file" if bed_path is not None else "built from the case")
    else:
        sim.restore(arrays, str(checkpoint.folder(out_path)))
    writer = RunWriter(out_path, diameter=grains.diameter, fixed=grains.fixed.astype(np.int8),
                       attrs=attrs, flush_frames=case.output.flush_frames,
                       variables=case.output.variables, complevel=case.output.compression,
                       resume=None if saved is None else (chunks, hiding))
    ends, fluxes = meta["flux_ends"], meta["flux"]  # every flux bin so far
    every = case.output.checkpoint_interval
    last_checkpoint = sim.time if saved is not None else -math.inf

    def frame():
        _test_corrupt(sim, writer.frames_seen)
        fault = sim.fault()
        if fault is not None:
            writer.flush(sim.hiding_ratio(), run_attrs())  # the good frames, no checkpoint
            raise GuardError(fault)
        sim.sample_hiding()
        writer.add_frame(sim.time, sim.pos, sim.vel, sim.state, sim.contacts_now(),
                         forcing.at_inlet(sim.time), sim.xu)

    def flux_bin(t_end, q):
        ends.append(t_end)
        fluxes.append(q)
        writer.add_flux(t_end, q, q / scale if scale > 0 else float("nan"))

    def run_attrs():
        window = np.asarray(fluxes)[after_spin_up(ends, meta["t_start"], case.flux.spin_up)]
        mean = float(np.mean(window)) / scale if window.size and scale > 0 else float("nan")
        extra = {"phi_s_mean": mean, "steps_done": int(sim.step)}
        extra.update({f"stat_{k}": v for k, v in sim.stats_dict().items()})
        extra.update(momentum_attrs(sim.momentum_budget()))
        return extra

    def flush():
        nonlocal last_checkpoint
        stopping = should_stop is not None and should_stop()
        state = None
        if stopping or sim.time >= last_checkpoint + every - 1e-9 * case.time.dt:
            state = (sim.checkpoint_arrays(), meta)
            last_checkpoint = sim.time
        writer.flush(sim.hiding_ratio(), run_attrs(), state)

    try:
        if saved is None:
            sim.classify()
            meta["t_start"] = sim.time
            frame()
        done = sim.run(Schedule.of(case), on_frame=frame, on_bin=flux_bin, on_flush=flush,
                       progress=progress, frames_taken=1 if saved is None else 0,
                       should_stop=should_stop)
        if done:
            writer.finish()  # Simulation.run flushed once more at its end
    except BufferOverflow:
        writer.flush(sim.hiding_ratio(), run_attrs())  # the good frames, no checkpoint
        raise
    finally:
        writer.release()  # a run stopped early leaves OUT.part and its checkpoint
    return sim
