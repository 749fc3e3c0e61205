"""The simulation: the engine's state, the clock, the schedules and the
compiled loop.

``Simulation`` owns the records of every grain (:mod:`bedsim.core.records`),
the forcing, the parameters and the clock. It advances the compiled loop in
chunks that end exactly on output frames and flux-bin edges (steps are
integers, so schedules never drift), and hands control back to Python only
there. ``bedsim run``, the benchmarks and the dynamic bed builder all drive
the engine through it.

Run loop (:meth:`Simulation.run`)::

    classify states at t = 0
    while t < duration:
        steps = until the next output frame or flux-bin edge
        run_steps(steps)            # compiled: every grain, in index order, per step
        at a bin edge: flux = net volume through x = L / (W * bin)
        at an output frame: the caller takes the frame (hiding sampled)
        every flush_frames frames: the caller flushes
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bedsim.core.contacts import (
    OVERLAP_TOLERANCES,
    contact_capacity,
    count_contacts,
    recount_contacts,
)
from bedsim.core.drag import slice_areas
from bedsim.core.forcing import Forcing
from bedsim.core.neighbours import allocate, cell_size, fill
from bedsim.core.params import make_params
from bedsim.core.profile import bed_top as find_bed_top
from bedsim.core.profile import size_by_volume
from bedsim.core.records import Flow, GrainArrays, Grains, Grid, Ledger, Verdicts
from bedsim.core.state import NONE, RESTING, STALE
from bedsim.core.step import buffers, diagnostics, loop, momentum
from bedsim.driver import guards
from bedsim.edge.errors import InputError


class BufferOverflow(guards.GuardError):
    """A search overflowed one of the engine's buffers: the message names the
    grain, the step, its state, the buffer and its size. The buffers are sized
    so that this cannot happen while grains keep within the overlap the
    runtime guard allows (docs/engine.md, "Buffers"); it is an error, never
    a silent fallback."""


@dataclass(frozen=True)
class Schedule:
    """A run's schedule in whole steps: ``total`` steps, a frame every
    ``frame_every`` steps, a flux bin every ``bin_every`` steps, a flush
    every ``flush_frames`` frames."""

    total: int
    frame_every: int
    bin_every: int
    flush_frames: int

    @classmethod
    def of(cls, case) -> Schedule:
        """The schedule of a validated case (``time``, ``flux.bin``,
        ``output.flush_frames``)."""
        dt = case.time.dt
        return cls(total=int(round(case.time.duration / dt)),
                   frame_every=max(1, int(round(case.time.output_interval / dt))),
                   bin_every=max(1, int(round(case.flux.bin / dt))),
                   flush_frames=int(case.output.flush_frames))


class Simulation:
    """Grains, forcing and clock of one run.

    Parameters
    ----------
    case : validated case
    grains : :class:`bedsim.core.records.Grains`
    forcing : :class:`bedsim.core.forcing.Forcing`
    d50 : float, median diameter by volume [m] (sets the wake search and tau*)
    planted_sink : float, for the momentum ledger's test only: the fraction of
        its velocity a grain loses, unbooked, at each binary impact (0)
    impact_log : int, room for this many rows of the impact log between two
        :meth:`take_impacts` (0: no log; it changes nothing else)
    bed_top : float, the bed top of ``forcing.profile: log`` [m] (default:
        :func:`bedsim.core.profile.bed_top` of these grains; a resumed run
        passes the one of the grains it first started from)

    The arrays of :attr:`grains` and :attr:`verdicts` are also attributes
    (``pos``, ``vel``, ``state``, ...), the same objects.
    """

    def __init__(self, case, grains: Grains, forcing: Forcing, d50: float, *,
                 planted_sink: float = 0.0, impact_log: int = 0,
                 bed_top: float | None = None):
        n = len(grains.diameter)
        self.case = case
        self.forcing = forcing
        self.d50 = float(d50)
        pos = np.ascontiguousarray(grains.pos, dtype=np.float64).copy()
        pos[:, 0] %= case.domain.length
        pos[:, 1] %= case.domain.width
        radius = np.ascontiguousarray(grains.diameter, dtype=np.float64) / 2.0
        self.grains = GrainArrays(
            pos=pos,
            vel=np.ascontiguousarray(grains.vel, dtype=np.float64).copy(),
            radius=radius,
            vol=4.0 / 3.0 * np.pi * radius**3,
            state=np.full(n, RESTING, dtype=np.int8),
            fixed=np.ascontiguousarray(grains.fixed, dtype=np.bool_),
            sup=np.full((n, 2), NONE, dtype=np.int64),
            xu=pos[:, 0].copy(),
        )
        # the bed top of the log profile, fixed for the run from the grains it
        # starts from (a resumed run starts from them too)
        self.bed_top = (float(bed_top) if bed_top is not None else
                        find_bed_top(pos, radius, case.domain.length, case.domain.width,
                                     self.d50))
        self.prm = make_params(case, d50=self.d50, r_max=float(radius.max()), forcing=forcing,
                               z_top=self.bed_top, d84=size_by_volume(2.0 * radius, 0.84),
                               planted_sink=planted_sink)
        area, zeta = slice_areas(case.wake.slices)
        self.flow = Flow(useries=forcing.u, zeta=zeta, area=area)
        ns = len(zeta)
        # room for every contact a grain of this mixture can have
        # (contacts.contact_capacity; the step loop's buffers are the same size)
        self.contact_capacity = int(contact_capacity(radius, case.collisions.tolerance))
        self.verdicts = Verdicts(
            valid=np.full(n, STALE, dtype=np.int8),
            u_lo=np.zeros(n),
            u_hi=np.zeros(n),
            makers=np.full((n, ns), -1, dtype=np.int64),
            ratios=np.full((n, ns), np.inf),
            # when each resting grain was last looked at, and its contacts then
            looked=np.full((n, 2 + self.contact_capacity), -10, dtype=np.int64),
        )
        # event counters, then phase cycles; the impulse of each momentum source
        self.ledger = Ledger(crossing=np.zeros(1),
                             stats=np.zeros(diagnostics.N_COUNTERS, dtype=np.int64),
                             impulse=np.zeros((momentum.N_SOURCES, 3)),
                             impacts=np.zeros((int(impact_log), 9)),
                             n_impacts=np.zeros(2, dtype=np.int64))
        self._p0 = self.momentum()
        self.ur2_sum = np.zeros(n)
        self.u02_sum = np.zeros(n)
        self.hiding_samples = 0
        # positions and contact counts at the last contact count
        self._contacts_memory = None
        # positions, static flags and wholly buried grains at the last hiding sample
        self._hiding_memory = (np.zeros((n, 3)), np.zeros(n, dtype=np.bool_),
                               np.zeros(n, dtype=np.bool_))
        self.step = 0
        self._cell = cell_size(grains.diameter)
        self._grid(float(pos[:, 2].max()))

    # -- the arrays, by name ---------------------------------------------------
    pos = property(lambda self: self.grains.pos, doc="(N, 3) centres [m]")
    vel = property(lambda self: self.grains.vel, doc="(N, 3) velocities [m/s]")
    radius = property(lambda self: self.grains.radius, doc="(N,) radii [m]")
    vol = property(lambda self: self.grains.vol, doc="(N,) volumes [m3]")
    state = property(lambda self: self.grains.state, doc="(N,) int8 states 1..5")
    fixed = property(lambda self: self.grains.fixed, doc="(N,) bool: never moves")
    sup = property(lambda self: self.grains.sup, doc="(N, 2) supports of moving grains")
    xu = property(lambda self: self.grains.xu, doc="(N,) unwrapped x [m]")
    valid = property(lambda self: self.verdicts.valid, doc="(N,) int8 cache kinds")
    stats = property(lambda self: self.ledger.stats, doc="event and phase counters")
    zeta = property(lambda self: self.flow.zeta, doc="(ns,) slice heights / r")
    area = property(lambda self: self.flow.area, doc="(ns,) slice areas / r^2")

    # -- clock -------------------------------------------------------------
    @property
    def dt(self) -> float:
        return self.prm.dt

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.step * self.prm.dt

    # -- state ---------------------------------------------------------------
    def _grid(self, top):
        self._grid_top = float(top)  # the cell grid's height follows from it (checkpoints)
        self.cells = allocate(self.case.domain.length, self.case.domain.width, self._cell,
                              2.0 * top + 4.0 * self._cell, len(self.radius))
        c = self.cells
        self.grid = Grid(head=c.head, nxt=c.nxt, dims=c.dims, sizes=c.sizes)

    def filled_grid(self):
        """The cell list filled with the current positions (regrown if a
        grain lies above it), for searches outside the engine's loop."""
        n = len(self.radius)
        g = self.grid
        if fill(self.pos, n, g.head, g.nxt, g.dims, g.sizes) >= 0:
            self._grid(float(self.pos[:, 2].max()))
            g = self.grid
            fill(self.pos, n, g.head, g.nxt, g.dims, g.sizes)
        return g

    def classify(self):
        """States at the current time, nothing moved (frame 0)."""
        while True:
            code, fault = loop.classify_initial(self.time, self.grains, self.verdicts, self.grid,
                                                self.flow, self.prm, self.ledger, self.step)
            if code == loop.OK:
                return
            self._check_buffers(code, fault)
            self._grid(float(self.pos[:, 2].max()))

    def advance(self, nsteps: int):
        """Advance ``nsteps`` steps (regrowing the cell grid when grains rise)."""
        left = int(nsteps)
        while left > 0:
            done, code, fault = loop.run_steps(left, self.step, self.grains, self.verdicts,
                                               self.grid, self.flow, self.prm, self.ledger)
            self.step += done
            left -= done
            self._check_buffers(code, fault)
            if code == loop.GRID_OVERFLOW:
                self._grid(float(self.pos[:, 2].max()))

    def _check_buffers(self, code, fault):
        """Raise :class:`BufferOverflow` for the loop's ``BUFFER_OVERFLOW``."""
        if code != buffers.BUFFER_OVERFLOW:
            return
        which, i = int(fault[0]), int(fault[1])
        sizes = {buffers.OVERFLOW_CONTACTS: f"{self.contact_capacity} contacts per grain",
                 buffers.OVERFLOW_WAKE: f"{2 * len(self.radius) + 2} wake candidates",
                 buffers.OVERFLOW_CANDIDATES: f"{len(self.radius)} neighbour candidates"}
        raise BufferOverflow(
            f"grain {i} at step {self.step} ({guards.state_name(self.state, i)}): its search "
            f"overflowed the buffer of {buffers.OVERFLOW_NAMES[which]} (room for "
            f"{sizes.get(which, '?')}, enough unless grains overlap by more than "
            f"{OVERLAP_TOLERANCES:g} x collisions.tolerance)")

    def run(self, schedule: Schedule, *, on_frame=None, on_bin=None, on_flush=None,
            progress=None, frames_taken=1, should_stop=None) -> bool:
        """Advance to ``schedule.total`` steps from the current step, stopping
        at every output frame and flux-bin edge: ``on_bin(t_end, q)`` with the
        net volume flux ``q`` [m2/s] through x = L over the bin (a partial
        last bin over its own length), ``on_frame()`` at every frame (after
        the bin that ends there), ``on_flush()`` once ``schedule.flush_frames``
        frames are waiting and at the end, ``progress(step, total)`` after
        each chunk. The caller has taken ``frames_taken`` frames not yet
        flushed (frame 0, by default). ``should_stop()``, asked after each
        chunk, can end the run early (then ``on_flush()`` is called once more,
        for the frames waiting). Returns whether the run reached its end."""
        total, every, per_bin = schedule.total, schedule.frame_every, schedule.bin_every
        width = self.case.domain.width
        frames = frames_taken
        while self.step < total:
            nxt = min(total, (self.step // every + 1) * every,
                      (self.step // per_bin + 1) * per_bin)
            self.advance(nxt - self.step)
            if self.step % per_bin == 0 or self.step == total:
                steps_in_bin = self.step - ((self.step - 1) // per_bin) * per_bin
                q = self.take_crossing() / (width * steps_in_bin * self.dt)
                if on_bin is not None:
                    on_bin(self.time, q)
            if self.step % every == 0 or self.step == total:
                frames += 1
                if on_frame is not None:
                    on_frame()
            if progress is not None:
                progress(self.step, total)
            if on_flush is not None and frames >= schedule.flush_frames:
                on_flush()
                frames = 0
            if should_stop is not None and self.step < total and should_stop():
                break
        if on_flush is not None:
            on_flush()
        return self.step >= total

    # -- checkpoints ---------------------------------------------------------
    _SAVED = ("pos", "vel", "state", "sup", "xu")
    _SAVED_VERDICTS = ("valid", "u_lo", "u_hi", "makers", "ratios", "looked")
    _SAVED_LEDGER = ("crossing", "stats", "impulse")

    def checkpoint_arrays(self) -> dict:
        """Everything the engine needs to go on exactly as if it had never
        stopped, as named arrays (copies): the grains, the cached verdicts,
        the ledger, the hiding sums and frame memories, the clock and the
        cell grid's height. The forcing is not among them: it follows from
        the case (its samples' hash is stored to check that)."""
        out = {f"g_{k}": getattr(self.grains, k).copy() for k in self._SAVED}
        out.update({f"v_{k}": getattr(self.verdicts, k).copy() for k in self._SAVED_VERDICTS})
        out.update({f"l_{k}": getattr(self.ledger, k).copy() for k in self._SAVED_LEDGER})
        out.update(diameter=2.0 * self.radius, fixed=self.fixed.copy(), p0=self._p0.copy(),
                   ur2_sum=self.ur2_sum.copy(), u02_sum=self.u02_sum.copy(),
                   hiding_samples=np.int64(self.hiding_samples), step=np.int64(self.step),
                   grid_top=np.float64(self._grid_top))
        for k, a in enumerate(self._hiding_memory):
            out[f"hiding_memory_{k}"] = a.copy()
        if self._contacts_memory is not None:
            out["contacts_pos"], out["contacts_count"] = (a.copy() for a in self._contacts_memory)
        return out

    def restore(self, arrays, source: str = "checkpoint") -> None:
        """Take up the state of :meth:`checkpoint_arrays` (of a simulation of
        the same grains and case), in place of the current one. A checkpoint
        whose arrays are not the engine's (another version wrote it: the
        contact capacity, say) is an :class:`InputError` naming ``source``,
        before anything changes."""
        groups = (("g", self.grains, self._SAVED), ("v", self.verdicts, self._SAVED_VERDICTS),
                  ("l", self.ledger, self._SAVED_LEDGER))
        for prefix, record, names in groups:
            for k in names:
                mine, saved = getattr(record, k), arrays.get(f"{prefix}_{k}")
                if saved is None or np.shape(saved) != mine.shape:
                    got = "none" if saved is None else f"shape {np.shape(saved)}"
                    raise InputError(source, f"{prefix}_{k}", f"{got}, where this engine "
                                     f"needs {mine.shape}: another version of bedsim wrote it; "
                                     "start the run afresh (without --resume)")
        for prefix, record, names in groups:
            for k in names:
                getattr(record, k)[...] = arrays[f"{prefix}_{k}"]
        self._p0 = np.array(arrays["p0"], dtype=float)
        self.ur2_sum[:] = arrays["ur2_sum"]
        self.u02_sum[:] = arrays["u02_sum"]
        self.hiding_samples = int(arrays["hiding_samples"])
        self.step = int(arrays["step"])
        self._hiding_memory = tuple(np.array(arrays[f"hiding_memory_{k}"]) for k in range(3))
        self._contacts_memory = ((np.array(arrays["contacts_pos"]),
                                  np.array(arrays["contacts_count"]))
                                 if "contacts_pos" in arrays else None)
        self._grid(float(arrays["grid_top"]))

    def fault(self):
        """The first runtime guard the current state breaks, as a message
        naming the grain, the step, its state and its neighbour, or None
        (:func:`bedsim.driver.guards.first_fault`)."""
        return guards.first_fault(self.pos, self.vel, self.radius, self.state, self.sup,
                                  self.case.domain.length, self.case.domain.width,
                                  self.case.collisions.tolerance, self.step, self.time)

    def take_impacts(self) -> np.ndarray:
        """The impact log's rows since last taken (a copy, (n, 9); columns
        of :data:`bedsim.analysis.saltation.IMPACT_COLUMNS`), and the log
        emptied. Raises RuntimeError if rows were dropped (the log was
        full: take them more often or make it larger)."""
        n, dropped = int(self.ledger.n_impacts[0]), int(self.ledger.n_impacts[1])
        if dropped:
            raise RuntimeError(f"the impact log of {self.ledger.impacts.shape[0]} rows "
                               f"dropped {dropped}")
        rows = self.ledger.impacts[:n].copy()
        self.ledger.n_impacts[0] = 0
        return rows

    def take_crossing(self) -> float:
        """Net volume [m3] through x = L since the last call."""
        v = float(self.ledger.crossing[0])
        self.ledger.crossing[0] = 0.0
        return v

    def contacts_now(self):
        """Contacts of every grain now (int16, floor counted), recounted only
        around the grains that moved since the last call."""
        n = len(self.radius)
        g = self.filled_grid()
        args = (self.radius, n, g.head, g.nxt, g.dims, g.sizes, float(self.radius.max()),
                self.case.collisions.tolerance)
        if self._contacts_memory is None:
            out = np.zeros(n, dtype=np.int64)
            bad = count_contacts(self.pos, *args, out)
        else:
            old, out = self._contacts_memory
            bad = recount_contacts(self.pos, old, *args, out)
        if bad >= 0:
            self._check_buffers(buffers.BUFFER_OVERFLOW, (buffers.OVERFLOW_CONTACTS, bad))
        self._contacts_memory = (self.pos.copy(), out)
        return out.astype(np.int16)

    def sample_hiding(self):
        """Add ``U_r^2`` and ``U_0^2`` of every grain at the current time to
        the per-grain sums (the paper's hiding measure, Fig. 10)."""
        while True:
            code, fault = diagnostics.sample_hiding(self.time, self.grains, self.grid, self.flow,
                                                    self.prm, self.ur2_sum, self.u02_sum,
                                                    *self._hiding_memory)
            self._check_buffers(code, fault)
            if code == buffers.OK:
                break
            self._grid(float(self.pos[:, 2].max()))  # a grain rose above the grid: regrow
        self.hiding_samples += 1

    def hiding_ratio(self):
        """Time-mean ``(U_r / U_0)^2`` per grain (NaN where ``U_0`` was 0)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.u02_sum > 0, self.ur2_sum / self.u02_sum, np.nan)

    def stats_dict(self):
        """The engine's event counters by name (deterministic)."""
        return {name: int(self.stats[k]) for k, name in enumerate(diagnostics.STAT_NAMES)}

    def momentum(self):
        """The grains' momentum ``p = sum rho_s G v`` [N s] (3,): the solid's
        alone, over the unfixed grains."""
        m = self.prm.rho_s * self.vol * ~self.fixed
        return m @ self.vel

    def momentum_budget(self):
        """The momentum ledger since the simulation began: ``change`` (the
        change of :meth:`momentum`), ``sources`` (name -> impulse, each (3,)
        [N s], booked by the engine from its own force or impulse),
        ``unaccounted`` (change minus the sum of the sources) and
        ``unaccounted_relative`` (its magnitude over that of the drag's
        impulse; NaN while the drag gave none)."""
        change = self.momentum() - self._p0
        imp = self.ledger.impulse
        left = change - imp.sum(axis=0)
        drag = float(np.linalg.norm(imp[momentum.SRC_DRAG]))
        return {"change": change, "unaccounted": left,
                "sources": {name: imp[k].copy() for k, name in enumerate(momentum.SOURCE_NAMES)},
                "unaccounted_relative": float(np.linalg.norm(left)) / drag if drag > 0
                else float("nan")}

    def phase_cycles(self):
        """CPU cycles spent in each phase of the step, by name (machine-
        dependent: for benchmark reports, never for output files)."""
        return {name: int(self.stats[diagnostics.N_STATS + k])
                for k, name in enumerate(diagnostics.PHASE_NAMES)}
