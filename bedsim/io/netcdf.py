"""NetCDF-4 output files (CF conventions), shared by bed and run files.

Layout (docs/output.md): dimensions ``time`` (unlimited),
``particle`` and ``flux_time`` (unlimited); per-frame ``x, y, z`` [m],
``vx, vy, vz`` [m/s] (float64), ``state`` (int8, flags 1..5),
``u_forcing`` [m/s]; per-particle ``diameter`` [m] and ``fixed`` (int8);
``flux`` [m2/s] and ``phi_s`` [1] per flux bin. bedsim adds ``n_contacts``
(time, particle; int8) for analysis.

Provenance: global attributes ``bedsim_version``, ``seed``, ``config`` (the
resolved case as YAML), ``d50``, ``d50_number``, ``Conventions`` and one
``date_created``, the only wall-clock time in the file.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
import os
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import netCDF4
import numpy as np

from bedsim import __version__
from bedsim.core.records import Grains
from bedsim.core.state import STATE_MEANINGS
from bedsim.edge.errors import InputError
from bedsim.io import checkpoint
from bedsim.io.variables import FRAME_VARIABLES

CONVENTIONS = "CF-1.10"

_FRAME_VARS = (
    # name, dtype, long name, units
    ("x", "f8", "downstream centre position", "m"),
    ("y", "f8", "cross-stream centre position", "m"),
    ("z", "f8", "height of the centre above the floor", "m"),
    ("vx", "f8", "downstream centre velocity", "m s-1"),
    ("vy", "f8", "cross-stream centre velocity", "m s-1"),
    ("vz", "f8", "vertical centre velocity", "m s-1"),
)


QUIET_FLAGS = ("--resume", "--quiet", "-q")
"""Command-line flags that do not change what a command writes: left out of
``history``, so a resumed run's file equals the one never stopped."""


def command_line() -> str:
    """The command that is writing, for ``history``: ``bedsim`` and its
    arguments as given, less the output (``-o NAME``) and
    :data:`QUIET_FLAGS` (so the same command into another file writes the
    same file), or the program that called bedsim's Python API."""
    prog = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"
    if prog not in ("bedsim", "__main__.py"):
        return f"{prog}, through the bedsim Python API"
    args, skip = [], False
    for a in sys.argv[1:]:
        if skip or a in QUIET_FLAGS:
            skip = False
            continue
        if a in ("-o", "--output"):
            skip = True
            continue
        if not a.startswith(("-o=", "--output=")):
            args.append(a)
    return shlex.join(["bedsim", *args])


def provenance_attrs(case, *, d50, d50_number, title):
    """Global attributes every bedsim file carries (no wall-clock time
    except ``date_created``)."""
    return {
        "title": title,
        "Conventions": CONVENTIONS,
        "source": (f"bedsim {__version__}: discrete-particle simulation of bedload "
                   "(the model of Schmeeckle and Nelson 2003)"),
        "history": command_line(),
        "bedsim_version": __version__,
        "seed": int(case.seed),
        "name": case.name,
        "d50": float(d50),
        "d50_number": float(d50_number),
        "d50_units": "m",
        "domain_length": float(case.domain.length),
        "domain_width": float(case.domain.width),
        "config": case.to_yaml(),
        "date_created": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
    }


def file_digest(path) -> str:
    """The first 16 hex digits of the SHA-256 of the file ``path``."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:16]


def input_files(paths) -> str:
    """The ``input_files`` attribute: each input file (None skipped) by name
    and the first 16 hex digits of its SHA-256, joined by ``"; "``."""
    return "; ".join(f"{Path(path).name} sha256:{file_digest(path)}" for path in paths
                     if path is not None)


def _grain_vars(ds, diameter, fixed):
    """The per-particle ``diameter`` [m] and ``fixed`` (int8) variables."""
    d = ds.createVariable("diameter", "f8", ("particle",))
    d.long_name = "grain diameter"
    d.units = "m"
    d[:] = diameter
    f = ds.createVariable("fixed", "i1", ("particle",))
    f.long_name = "1 for grains that never move"
    f.flag_values = np.array([0, 1], dtype=np.int8)
    f.flag_meanings = "free fixed"
    f[:] = fixed


FRAMES_PER_CHUNK = 16
"""Frames per compressed chunk: a resting grain repeats its values from
frame to frame, which zlib finds only within a chunk."""


def _frame_var(ds, name, dtype, complevel):
    """A (time, particle) variable, zlib-compressed (with byte shuffling)
    at ``complevel`` 1-9, uncompressed at 0; a chunk is
    :data:`FRAMES_PER_CHUNK` frames of every grain."""
    if complevel <= 0:
        return ds.createVariable(name, dtype, ("time", "particle"))
    n = max(1, len(ds.dimensions["particle"]))
    return ds.createVariable(name, dtype, ("time", "particle"), zlib=True,
                             complevel=int(complevel), shuffle=True,
                             chunksizes=(FRAMES_PER_CHUNK, n))


def _define(ds, diameter, fixed, attrs, variables=FRAME_VARIABLES, complevel=0):
    """Dimensions, variables and attributes of an empty bed/run file: of the
    per-grain frame variables only ``variables``, compressed at
    ``complevel`` (see :func:`_frame_var`)."""
    n = len(diameter)
    ds.createDimension("time", None)
    ds.createDimension("particle", n)
    ds.createDimension("flux_time", None)
    for key, value in attrs.items():
        ds.setncattr(key, value)
    t = ds.createVariable("time", "f8", ("time",))
    t.units = "s"
    t.standard_name = "time"
    t.long_name = "time since the start of the run"
    p = ds.createVariable("particle", "i4", ("particle",))
    p.long_name = "particle index, in the order of the scene or bed it came from"
    p[:] = np.arange(n, dtype=np.int32)
    for name, dtype, long_name, units in _FRAME_VARS:
        if name in variables:
            v = _frame_var(ds, name, dtype, complevel)
            v.long_name = long_name
            v.units = units
    s = _frame_var(ds, "state", "i1", complevel)
    s.long_name = "particle state"
    s.flag_values = np.arange(1, 6, dtype=np.int8)
    s.flag_meanings = STATE_MEANINGS
    if "n_contacts" in variables:
        c = _frame_var(ds, "n_contacts", "i2", complevel)
        c.long_name = "number of touching neighbours, the floor counted as one"
        c.units = "1"
    _grain_vars(ds, diameter, fixed)
    u = ds.createVariable("u_forcing", "f8", ("time",))
    u.long_name = "forcing velocity at x = 0 (scaled)"
    u.units = "m s-1"
    ft = ds.createVariable("flux_time", "f8", ("flux_time",))
    ft.long_name = "end of the flux bin"
    ft.units = "s"
    q = ds.createVariable("flux", "f8", ("flux_time",))
    q.long_name = "net volumetric transport across x = L per unit width"
    q.units = "m2 s-1"
    ph = ds.createVariable("phi_s", "f8", ("flux_time",))
    ph.long_name = "dimensionless transport rate (Eq. 52)"
    ph.units = "1"


def _append_frame(ds, time, pos, vel, state, n_contacts, u_forcing):
    k = len(ds.dimensions["time"])
    ds["time"][k] = time
    for a, name in enumerate(("x", "y", "z")):
        ds[name][k, :] = pos[:, a]
    for a, name in enumerate(("vx", "vy", "vz")):
        if name in ds.variables:  # the run's output.variables
            ds[name][k, :] = vel[:, a]
    ds["state"][k, :] = state
    if "n_contacts" in ds.variables:
        ds["n_contacts"][k, :] = n_contacts
    ds["u_forcing"][k] = u_forcing


@contextlib.contextmanager
def _atomic(path):
    """An open NetCDF-4 dataset on a temporary file beside ``path``, renamed
    into place when the block succeeds: a failure leaves nothing behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
            yield ds
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bed(path, bed, case):
    """Write a bed file (one frame at t = 0, at rest, no flow).

    Written to a temporary file beside ``path`` and renamed into place, so
    a failure never leaves a half-written bed behind.
    """
    path = Path(path)
    attrs = provenance_attrs(case, d50=bed.d50, d50_number=bed.d50_number,
                             title=f"bedsim bed '{case.name}' ({case.bed.method} deposition)")
    attrs["bed_method"] = case.bed.method
    with _atomic(path) as ds:
        _define(ds, bed.diameter, bed.fixed, attrs)
        _append_frame(ds, 0.0, bed.pos, np.zeros_like(bed.pos), bed.state, bed.n_contacts, 0.0)
    return path


class RunWriter:
    """A run file written while the run goes on.

    The run is written to ``RUN.nc.part`` beside the target ``RUN.nc``
    (attribute ``completed = "false"``) and renamed to ``RUN.nc`` by
    :meth:`finish` only when it is complete (``completed = "true"``), so a
    killed run never looks finished. A lock (``RUN.nc.lock``, held with
    ``flock`` while the writer lives) keeps a second run off the same target.
    Frames are buffered; the caller appends them with :meth:`flush` when
    :attr:`due` (every ``flush_frames`` frames). The file is closed between
    flushes, so it can be read during the run and a killed
    run keeps every flushed frame. Per-grain analysis quantities and the run
    attributes are rewritten at every flush, so they always describe the
    frames on disk.

    Each flush's frames also go to a frame file of the checkpoint folder
    (:mod:`bedsim.io.checkpoint`) before the ``.part`` file is touched, and a
    flush given the engine's state writes a checkpoint. With ``resume =
    (chunks, hiding)`` (from :func:`bedsim.io.checkpoint.read_state`) the
    ``.part`` file is rebuilt from the first ``chunks`` frame files instead
    of starting empty. ``bedsim run`` turns HDF5's own file locking off for
    its process, so that a reader holding the file open never makes a flush
    fail (the lock file keeps writers apart); HDF5 reads the setting when it
    starts, so a program that writes runs through the API sets
    ``HDF5_USE_FILE_LOCKING=FALSE`` itself before importing netCDF4.
    """

    def __init__(self, path, *, diameter, fixed, attrs, flush_frames, resume=None,
                 variables=FRAME_VARIABLES, complevel=0):
        self.final = Path(path)
        self.path = partial_path(self.final)
        self.flush_frames = int(flush_frames)
        self._frames = []
        self._flux = []
        self._flushes = 0
        self.frames_seen = 0  # frames added by this process
        self._lock = _take_lock(self.final)
        self._attrs = dict(attrs, completed="false")
        self._hiding = None
        with netCDF4.Dataset(self.path, "w", format="NETCDF4") as ds:
            _define(ds, diameter, fixed, self._attrs, variables, complevel)
            h = ds.createVariable("hiding", "f8", ("particle",))
            h.long_name = "time-mean squared ratio of reduced to unreduced velocity, (U_r/U_0)^2"
            h.units = "1"
            h.comment = ("sum of U_r^2 (Eq. 4, wake included) over sum of u(x,t)^2, "
                         "sampled at every frame; NaN where u was always 0")
            if "xu" in variables:
                un = _frame_var(ds, "xu", "f8", complevel)
                un.long_name = "unwrapped downstream position (x plus whole box lengths crossed)"
                un.units = "m"
        if resume is None:
            checkpoint.start(self.final)
            self.chunks = 0
            return
        self.chunks, self._hiding = resume
        checkpoint.drop_chunks_from(self.final, self.chunks)
        with netCDF4.Dataset(self.path, "a") as ds:
            for k in range(self.chunks):
                _append_run(ds, *checkpoint.read_chunk(self.final, k))
            if self._hiding is not None:
                ds["hiding"][:] = self._hiding

    def add_frame(self, time, pos, vel, state, n_contacts, u_forcing, xu):
        self.frames_seen += 1
        self._frames.append((float(time), pos.copy(), vel.copy(), state.copy(), n_contacts.copy(),
                             float(u_forcing), xu.copy()))

    @property
    def due(self) -> bool:
        """``flush_frames`` frames are waiting: time to :meth:`flush`."""
        return len(self._frames) >= self.flush_frames

    def add_flux(self, t_end, flux, phi_s):
        self._flux.append((float(t_end), float(flux), float(phi_s)))

    def flush(self, hiding=None, attrs=None, state=None):
        """Append the buffered frames and flux bins; update the per-grain
        ``hiding`` and the run attributes when given. With ``state`` =
        ``(arrays, meta)`` a checkpoint is written too
        (:func:`bedsim.io.checkpoint.write_state`), after the frames' own
        file and before the ``.part`` file is touched."""
        self._attrs.update(attrs or {})
        if hiding is not None:
            self._hiding = np.asarray(hiding, dtype=float).copy()
        if self._frames or self._flux:
            checkpoint.write_chunk(self.final, self.chunks, self._frames, self._flux)
            self.chunks += 1
        if state is not None:
            checkpoint.write_state(self.final, state[0], chunks=self.chunks, meta=state[1],
                                   attrs=self._attrs, hiding=self._hiding)
        self._flushes += 1
        with netCDF4.Dataset(self.path, "a") as ds:
            _append_run(ds, self._frames, self._flux, kill_at=_test_kill_at(self._flushes))
            if hiding is not None:
                ds["hiding"][:] = hiding
            for key, value in (attrs or {}).items():
                ds.setncattr(key, value)
        self._frames.clear()
        self._flux.clear()

    def finish(self):
        """Mark the file complete (after the run's last :meth:`flush`, which
        wrote its frames and attributes) and rename it to the target; the
        checkpoint folder goes and the lock is released."""
        self.flush(attrs={"completed": "true"})
        os.replace(self.path, self.final)
        checkpoint.remove(self.final)
        self.release()

    def release(self):
        """Let go of the lock (the partial file, if any, stays)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None
            with contextlib.suppress(OSError):
                lock_path(self.final).unlink()


KILL_IN_FLUSH = "BEDSIM_TEST_KILL_IN_FLUSH"
"""Test-only: the number of the flush (1, 2, ... in this process) inside
whose write to the ``.part`` file the process kills itself with SIGKILL,
after its first frame (the resume tests' kill inside a flush)."""


def _test_kill_at(flush: int) -> bool:
    return os.environ.get(KILL_IN_FLUSH) == str(flush)


def _append_run(ds, frames, flux, kill_at=False):
    """Append frames (``RunWriter`` tuples) and flux bins to an open run file."""
    for time, pos, vel, state, nc, u, xu in frames:
        _append_frame(ds, time, pos, vel, state, nc, u)
        if "xu" in ds.variables:
            ds["xu"][len(ds.dimensions["time"]) - 1, :] = xu
        if kill_at:
            import signal

            ds.sync()
            os.kill(os.getpid(), signal.SIGKILL)
    k = len(ds.dimensions["flux_time"])
    for j, (t_end, q, phi) in enumerate(flux):
        ds["flux_time"][k + j] = t_end
        ds["flux"][k + j] = q
        ds["phi_s"][k + j] = phi


def partial_path(path) -> Path:
    """Where the run file ``path`` is written until it is complete."""
    return Path(f"{path}.part")


def lock_path(path) -> Path:
    """The lock file that keeps a second run off the target ``path``."""
    return Path(f"{path}.lock")


def _take_lock(path):
    """Hold the lock of target ``path`` (an open file, locked with flock:
    released by the system if the process dies); another run holding it is
    an :class:`InputError`."""
    import fcntl

    fh = open(lock_path(path), "a+")
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise InputError(str(path), "-o", "another bedsim run is writing this file "
                         f"(its lock {lock_path(path).name} is held)") from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    return fh


def is_partial(name, attrs) -> bool:
    """Is the file ``name`` with global attributes ``attrs`` (a mapping) a
    run that was stopped before its end? (Files written before the
    ``completed`` attribute existed count as complete.)"""
    return str(attrs.get("completed", "true")) != "true" or str(name).endswith(".part")


def check_complete(name, attrs, allow_partial=False, warn=None):
    """An :class:`InputError` for a partial run file unless ``allow_partial``;
    then ``warn(message)`` is told, if given."""
    if not is_partial(name, attrs):
        return
    steps = attrs.get("steps_done", "?")
    if not allow_partial:
        raise InputError(str(name), "completed", f"a partial run (stopped after {steps} "
                         "steps, before its end); --allow-partial uses it as it is")
    if warn is not None:
        warn(f"{name}: a partial run (stopped after {steps} steps), used as it is")


def after_spin_up(flux_time, start, spin_up):
    """Which flux bins the run's means take: (n_bins,) bool, True for the bins
    that begin ``spin_up`` [s] or more after ``start`` (the first frame's
    time [s]); ``flux_time`` (n_bins,) holds the bins' ends [s]. Bin edges
    are whole steps, so an edge within 1 ns of the end of the spin-up is on it."""
    ends = np.asarray(flux_time, dtype=float)
    begins = np.concatenate([[float(start)], ends[:-1]]) if ends.size else ends
    return begins >= float(start) + float(spin_up) - 1e-9


def angle_summary(angle):
    """``pocket_angle_median``, ``pocket_angle_mean`` [degree] and
    ``pocket_angle_count`` over the finite angles (NaN where none)."""
    ok = np.isfinite(angle)
    return {"pocket_angle_median": float(np.median(angle[ok])) if ok.any() else float("nan"),
            "pocket_angle_mean": float(np.mean(angle[ok])) if ok.any() else float("nan"),
            "pocket_angle_count": int(ok.sum())}


def write_tilt(path, *, angle, carriers, surface, diameter, fixed, pos, attrs):
    """Write a tilt file (docs/output.md): ``pocket_angle`` [degree] per
    particle (NaN off the surface, for fixed grains and for grains that
    cannot rest untilted), ``carriers``, ``surface``, ``diameter``,
    ``fixed`` and the tilted frame's positions; the attributes of ``attrs``
    plus those of :func:`angle_summary`.
    Written to a temporary file and renamed into place."""
    attrs = dict(attrs)
    attrs.update(angle_summary(angle))
    with _atomic(path) as ds:
        ds.createDimension("particle", len(angle))
        for key, value in attrs.items():
            ds.setncattr(key, value)
        p = ds.createVariable("particle", "i4", ("particle",))
        p.long_name = "particle index, in the order of the input file"
        p[:] = np.arange(len(angle), dtype=np.int32)
        a = ds.createVariable("pocket_angle", "f8", ("particle",))
        a.long_name = "pocket friction angle: downstream tilt of gravity at which the grain moves"
        a.units = "degree"
        a.comment = "NaN where the grain is not at the surface, is fixed, or cannot rest untilted"
        a[:] = angle
        c = ds.createVariable("carriers", "i1", ("particle",))
        c.long_name = ("contacts carrying the grain at onset: 1 it climbs over one grain, "
                       "2 over the saddle of two, 0 it rests at every tilt; -1 not computed")
        c.units = "1"
        c[:] = carriers
        s = ds.createVariable("surface", "i1", ("particle",))
        s.long_name = ("1 for grains at the top of the bed (top seen from straight above, "
                       "carrying no other grain)")
        s.flag_values = np.array([0, 1], dtype=np.int8)
        s.flag_meanings = "buried surface"
        s[:] = surface.astype(np.int8)
        _grain_vars(ds, diameter, fixed)
        for a_, (name, _dtype, long_name, units) in enumerate(_FRAME_VARS[:3]):
            v = ds.createVariable(name, "f8", ("particle",))
            v.long_name = long_name + " in the tilted frame"
            v.units = units
            v[:] = pos[:, a_]
    return path


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------

def is_netcdf(path) -> bool:
    """The one rule for "is this a NetCDF file": its first bytes are the
    NetCDF-3 (``CDF``) or NetCDF-4/HDF5 signature. A missing or unreadable
    file is an :class:`InputError`."""
    path = str(path)
    try:
        with open(path, "rb") as fh:
            magic = fh.read(8)
    except FileNotFoundError:
        raise InputError(path, None, "no such file") from None
    except OSError as exc:
        raise InputError(path, None, f"cannot read it ({exc.strerror})") from None
    return magic.startswith(b"CDF") or magic == b"\x89HDF\r\n\x1a\n"


def open_netcdf(name):
    """``netCDF4.Dataset(name)`` for reading; a file that is not NetCDF is
    an :class:`InputError`."""
    try:
        return netCDF4.Dataset(name, "r")
    except OSError as err:
        raise InputError(name, None, f"cannot be read as NetCDF ({err.strerror or err})") from None


BED_KEYS_FREE = ("bed.fix_floor_grains",)
"""Keys of ``grains`` and ``bed`` a run may set apart from its bed file's
(applied when the grains are loaded)."""


def check_bed_case(name, stored_config, case):
    """The grain keys (``grains.*``, ``bed.*``) of ``case`` must be those the
    bed file ``name`` was made with (its ``config`` YAML), so that the run
    file's stored case describes its grains: an :class:`InputError` naming
    the first that differs."""
    import yaml

    try:
        stored = yaml.safe_load(stored_config)
    except yaml.YAMLError:
        return
    mine = yaml.safe_load(case.to_yaml())
    if not isinstance(stored, dict):
        return
    for section in ("grains", "bed"):
        theirs, ours = stored.get(section) or {}, mine.get(section) or {}
        for key in sorted(set(theirs) | set(ours)):
            full = f"{section}.{key}"
            if full not in BED_KEYS_FREE and theirs.get(key) != ours.get(key):
                raise InputError(name, full, f"the bed was made with {full} = "
                                 f"{theirs.get(key)!r}, the case says {ours.get(key)!r}; "
                                 "give the case the bed's values (or drop --bed)")


def grains_from_file(path, case, frame=-1, allow_partial=False, warn=None,
                     check_case=False) -> Grains:
    """Grains of a bed or run file (frame ``frame``, the last by default).
    The file's domain must be the case's, and with ``check_case`` its grain
    keys too (:func:`check_bed_case`); a partial run file is refused
    unless ``allow_partial`` (:func:`check_complete`)."""
    name = str(path)
    with open_netcdf(name) as ds:
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
        check_complete(name, attrs, allow_partial, warn)
        if "time" not in ds.dimensions and "pocket_angle" in ds.variables:
            raise InputError(name, "time", "a tilt file has no frames of grains to start "
                             "from: give a bed or run file")
        for var in ("x", "y", "z", "diameter"):
            if var not in ds.variables or "time" not in ds.dimensions:
                raise InputError(name, var, "missing: not a bedsim bed or run file")
        if check_case and "config" in attrs:
            check_bed_case(name, str(attrs["config"]), case)
        nt = len(ds.dimensions["time"])
        if nt == 0:
            raise InputError(name, "time", "the file has no frames")
        if not -nt <= frame < nt:
            raise InputError(name, "--frame", f"must be in [0, {nt - 1}], got {frame}")
        pos = np.stack([np.asarray(ds[v][frame, :], dtype=float) for v in ("x", "y", "z")], axis=1)
        vel = np.zeros_like(pos)
        if all(v in ds.variables for v in ("vx", "vy", "vz")):
            vel = np.stack([np.asarray(ds[v][frame, :], dtype=float)
                            for v in ("vx", "vy", "vz")], axis=1)
        diameter = np.asarray(ds["diameter"][:], dtype=float)
        fixed = (np.asarray(ds["fixed"][:], dtype=bool) if "fixed" in ds.variables
                 else np.zeros(len(diameter), bool))
        for key, mine in (("domain_length", case.domain.length),
                          ("domain_width", case.domain.width)):
            if key in ds.ncattrs() and not math.isclose(float(ds.getncattr(key)), mine,
                                                        rel_tol=1e-12):
                raise InputError(name, "domain." + key.split("_")[1],
                                 f"the file's box is {float(ds.getncattr(key))} m, "
                                 f"the case's {mine} m")
    if not np.all(np.isfinite(pos)) or not np.all(diameter > 0):
        raise InputError(name, "x", "positions must be finite and diameters positive")
    return Grains(pos=pos, vel=vel, diameter=diameter, fixed=fixed)


@dataclass(frozen=True)
class Frames:
    """Frames of a bed or run file, for the readers of output files
    (``bedsim render``, ``bedsim export``)."""

    index: np.ndarray       # (F,) frame indices in the file
    time: np.ndarray        # (F,) [s]
    pos: np.ndarray         # (F, N, 3) [m]
    vel: np.ndarray         # (F, N, 3) [m/s] (zero in a file without velocities)
    state: np.ndarray       # (F, N) int8
    n_contacts: np.ndarray | None  # (F, N) int16, None in a file without them
    u_forcing: np.ndarray   # (F,) [m/s], NaN where unknown
    diameter: np.ndarray    # (N,) [m]
    fixed: np.ndarray       # (N,) int8
    hiding: np.ndarray      # (N,) [1], NaN where unknown
    length: float           # the periodic box [m]
    width: float


def read_frames(name, picked_by, allow_partial=False, warn=None) -> Frames:
    """The frames of the bed or run file ``name`` that ``picked_by(times,
    ds)`` chooses (a function of the file's frame times [s] and the open
    dataset, returning indices; it raises :class:`InputError` for a bad
    choice). A partial run is refused unless ``allow_partial``
    (:func:`check_complete`); a file without frames is an :class:`InputError`."""
    name = str(name)
    with open_netcdf(name) as ds:
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
        check_complete(name, attrs, allow_partial, warn)
        if "time" not in ds.dimensions or "x" not in ds.variables:
            raise InputError(name, "time", "has no frames of grains: give a bed or run file")
        for key in ("domain_length", "domain_width"):
            if key not in attrs:
                raise InputError(name, key, "missing: not a bedsim bed or run file")
        times = np.asarray(ds["time"][:], dtype=float)
        if times.size == 0:
            raise InputError(name, "time", "the file has no frames")
        picked = np.asarray(picked_by(times, ds), dtype=int)

        def get(v, dtype=float):
            return np.asarray(ds[v][picked, :]).astype(dtype)

        pos = np.stack([get(v) for v in ("x", "y", "z")], axis=2)
        vel = (np.stack([get(v) for v in ("vx", "vy", "vz")], axis=2)
               if all(v in ds.variables for v in ("vx", "vy", "vz")) else np.zeros_like(pos))
        n = pos.shape[1]
        diameter = np.asarray(ds["diameter"][:], dtype=float)
        return Frames(
            index=picked, time=times[picked], pos=pos, vel=vel, state=get("state", np.int8),
            n_contacts=get("n_contacts", np.int16) if "n_contacts" in ds.variables else None,
            u_forcing=(np.asarray(ds["u_forcing"][picked], dtype=float)
                       if "u_forcing" in ds.variables else np.full(len(picked), np.nan)),
            diameter=diameter,
            fixed=(np.asarray(ds["fixed"][:]).astype(np.int8) if "fixed" in ds.variables
                   else np.zeros(n, np.int8)),
            hiding=(np.asarray(ds["hiding"][:], dtype=float) if "hiding" in ds.variables
                    else np.full(n, np.nan)),
            length=float(attrs["domain_length"]), width=float(attrs["domain_width"]))

