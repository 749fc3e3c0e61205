"""The simulation: the engine's state, the clock, and the compiled loop.

``Simulation`` owns the arrays of every grain (a structure of arrays, see
``bedsim.engine``), the forcing, the parameters and the clock. It advances
the compiled loop in chunks that end exactly on output frames and flux-bin
edges (steps are integers, so schedules never drift), and hands control back
to Python only there.

Run loop::

    classify states at t = 0
    while t < duration:
        steps = until the next output frame or flux-bin edge
        run_steps(steps)            # compiled: every grain, in index order, per step
        at a bin edge: flux = net volume through x = L / (W * bin)
        at an output frame: sample hiding; the writer takes the frame
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import engine
from .deposition import cell_size
from .drag import slice_areas
from .forcing import Forcing
from .neighbours import allocate, fill
from .params import make_params


@dataclass
class Grains:
    """Initial grains: (N, 3) ``pos`` [m], (N, 3) ``vel`` [m/s], (N,)
    ``diameter`` [m], (N,) bool ``fixed``."""

    pos: np.ndarray
    vel: np.ndarray
    diameter: np.ndarray
    fixed: np.ndarray


class Simulation:
    """Grains, forcing and clock of one run.

    Parameters
    ----------
    case : validated case
    grains : :class:`Grains`
    forcing : :class:`bedsim.forcing.Forcing`
    d50 : float, median diameter by volume [m] (sets the wake search and tau*)
    """

    def __init__(self, case, grains: Grains, forcing: Forcing, d50: float):
        n = len(grains.diameter)
        self.case = case
        self.forcing = forcing
        self.d50 = float(d50)
        self.pos = np.ascontiguousarray(grains.pos, dtype=np.float64).copy()
        self.vel = np.ascontiguousarray(grains.vel, dtype=np.float64).copy()
        self.radius = np.ascontiguousarray(grains.diameter, dtype=np.float64) / 2.0
        self.vol = 4.0 / 3.0 * np.pi * self.radius**3
        self.fixed = np.ascontiguousarray(grains.fixed, dtype=np.bool_)
        self.state = np.full(n, 4, dtype=np.int8)
        self.sup = np.full((n, 2), engine.NONE, dtype=np.int64)
        self.pos[:, 0] %= case.domain.length
        self.pos[:, 1] %= case.domain.width
        self.xu = self.pos[:, 0].copy()
        self.prm = make_params(case, d50=self.d50, r_max=float(self.radius.max()), forcing=forcing)
        self.area, self.zeta = slice_areas(case.wake.slices)
        ns = len(self.zeta)
        self.valid = np.zeros(n, dtype=np.int8)  # engine.STALE
        self.u_lo = np.zeros(n)
        self.u_hi = np.zeros(n)
        self.makers = np.full((n, ns), -1, dtype=np.int64)
        self.ratios = np.full((n, ns), np.inf)
        self.stats = np.zeros(engine.N_COUNTERS, dtype=np.int64)  # event counters, then phase cycles
        # when each resting grain was last looked at, and its contacts then
        self.looked = np.full((n, 2 + engine.MAXC), -10, dtype=np.int64)
        self.crossing = np.zeros(1)
        self.ur2_sum = np.zeros(n)
        self.u02_sum = np.zeros(n)
        self.hiding_samples = 0
        # positions and contact counts at the last output frame (bedsim.run.frame_contacts)
        self._contacts_memory = None
        # positions, static flags and wholly buried grains at the last hiding sample
        self._hiding_memory = (np.zeros((n, 3)), np.zeros(n, dtype=np.bool_),
                               np.zeros(n, dtype=np.bool_))
        self.step = 0
        self._cell = cell_size(grains.diameter)
        self._grid(float(self.pos[:, 2].max()))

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
        self.grid = allocate(self.case.domain.length, self.case.domain.width, self._cell,
                             2.0 * top + 4.0 * self._cell, len(self.radius))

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
            g = self.grid
            code = engine.classify_initial(
                self.time, self.pos, self.vel, self.radius, self.vol, self.state, self.fixed,
                self.sup, self.valid, self.u_lo, self.u_hi, self.makers, self.ratios, g.head,
                g.nxt, g.dims, g.sizes, self.forcing.u, self.zeta, self.area, self.prm, self.stats,
                self.step, self.looked)
            if code == engine.OK:
                return
            self._grid(float(self.pos[:, 2].max()))

    def advance(self, nsteps: int):
        """Advance ``nsteps`` steps (regrowing the cell grid when grains rise)."""
        left = int(nsteps)
        while left > 0:
            g = self.grid
            done, code = engine.run_steps(
                left, self.step, self.pos, self.vel, self.radius, self.vol, self.state,
                self.fixed, self.sup, self.xu, self.valid, self.u_lo, self.u_hi, self.makers,
                self.ratios, g.head, g.nxt, g.dims, g.sizes, self.forcing.u, self.zeta, self.area,
                self.prm, self.crossing, self.stats, self.looked)
            self.step += done
            left -= done
            if code == engine.GRID_OVERFLOW:
                self._grid(float(self.pos[:, 2].max()))

    def take_crossing(self) -> float:
        """Net volume [m3] through x = L since the last call."""
        v = float(self.crossing[0])
        self.crossing[0] = 0.0
        return v

    def sample_hiding(self):
        """Add ``U_r^2`` and ``U_0^2`` of every grain at the current time to
        the per-grain sums (the paper's hiding measure, Fig. 10)."""
        g = self.grid
        engine.sample_hiding(self.time, self.pos, self.vel, self.radius, self.vol, self.state,
                             self.fixed, g.head, g.nxt, g.dims, g.sizes, self.forcing.u,
                             self.zeta, self.area, self.prm, self.ur2_sum, self.u02_sum,
                             *self._hiding_memory)
        self.hiding_samples += 1

    def hiding_ratio(self):
        """Time-mean ``(U_r / U_0)^2`` per grain (NaN where ``U_0`` was 0)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.u02_sum > 0, self.ur2_sum / self.u02_sum, np.nan)

    def stats_dict(self):
        """The engine's event counters by name (deterministic)."""
        return {name: int(self.stats[k]) for k, name in enumerate(engine.STAT_NAMES)}

    def phase_cycles(self):
        """CPU cycles spent in each phase of the step, by name (machine-
        dependent: for benchmark reports, never for output files)."""
        return {name: int(self.stats[engine.N_STATS + k])
                for k, name in enumerate(engine.PHASE_NAMES)}
