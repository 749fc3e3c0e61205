"""Analysis of bedsim run and tilt-test files: a summary table and figures.

This module consumes files; it never imports the compiled core (no
``bedsim.engine``, ``bedsim.simulation``, ``bedsim.run``, no numba), so it
starts quickly and runs where numba is not installed. Every file is read
with ``xarray.open_dataset`` and loaded into memory at once.

Per run (:func:`run_row`, one row of ``summary.csv``):

- ``phi_s_mean``: the mean of the ``phi_s`` variable over the flux bins,
  phi_s = q_s / ((rho_s/rho - 1) g D50^3)^(1/2) (Schmeeckle & Nelson 2003,
  Eq. 52), recomputed from the bins rather than copied from the attribute;
- ``tau_star``: the run's Shields stress (Eq. 53), from its attribute;
- forcing statistics over the frames, the fraction of free grains moving
  (states 1-3: saltating or rolling), the median hiding ratio
  (U_r/U_0)^2 of the free grains and of the free grains at the top of the
  bed (:func:`top_grains`), and the lag of the flux behind the forcing
  (:func:`peak_lag`).

Figures (PNG, written by :mod:`bedsim.figures`) compare the runs with the
transport laws of :mod:`bedsim.transport_laws` and the flume data of
Meyer-Peter & Mueller (1948); :func:`analyze` says which it wrote and when.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from bedsim.analysis import sweep as sweeps
from bedsim.analysis.surface import topmost_grains
from bedsim.edge.errors import InputError
from bedsim.io.netcdf import after_spin_up, check_complete

SUMMARY_FILE = "summary.csv"
PROVENANCE_FILE = "analysis.yaml"

#: Columns of ``summary.csv``, in order; the suffix is the unit (``_s`` s,
#: ``_m`` m, ``_m_s`` m/s, ``_m2_s`` m2/s); no suffix: dimensionless or text.
COLUMNS = (
    "name",                  # case name (the file's ``name`` attribute)
    "file",                  # path of the run file (relative to the working folder when below it)
    "forcing_kind",          # forcing.kind of the stored case
    "amplitude",             # forcing.amplitude (fraction of the mean) for sinusoids, else NaN
    "u_mean_m_s",            # mean of u_forcing over the frames [m/s]
    "u_std_m_s",             # population std of u_forcing over the frames [m/s]
    "tau_star",              # Shields stress tau* (Eq. 53) [1]
    "d50_m",                 # D50 by volume [m]
    "n_grains",              # particles in the file
    "n_fixed",               # of which fixed
    "duration_s",            # last frame time minus first [s]
    "n_flux_bins",           # flux bins on file
    "spin_up_s",             # start left out of q_mean_m2_s and phi_s_mean [s]
    "q_mean_m2_s",           # mean net flux per unit width over the bins after spin_up_s [m2/s]
    "phi_s_mean",            # mean of phi_s over the bins after spin_up_s (Eq. 52) [1]
    "n_moving_mean",         # free grains in states 1-3, mean over frames
    "fraction_moving_mean",  # the same over the number of free grains [1]
    "hiding_median",         # median hiding ratio (U_r/U_0)^2 of free grains [1]
    "hiding_median_top",     # the same of the free grains at the top (top_grains) [1]
    "lag_s",                 # lag of the flux behind u_forcing (peak_lag) [s]
)

#: Columns that :func:`format_table` prints by default.
TABLE_COLUMNS = ("name", "forcing_kind", "amplitude", "tau_star", "phi_s_mean", "q_mean_m2_s",
                 "u_mean_m_s", "u_std_m_s", "lag_s", "fraction_moving_mean", "hiding_median",
                 "hiding_median_top", "n_grains", "duration_s")

_RUN_VARIABLES = ("time", "diameter", "state", "u_forcing", "flux_time", "flux", "phi_s", "hiding")
_RUN_ATTRIBUTES = ("d50", "tau_star", "config")
_TILT_VARIABLES = ("pocket_angle", "diameter")
_MOVING_MAX_STATE = 3   # states 1 (saltating), 2, 3 (rolling) move; 4 rests, 5 locked
_EDGE_TOLERANCE = 1e-9  # in bin widths: see binned_quartiles
_MIN_OVERLAP = 3        # samples a correlation needs to mean anything
_FRAME_SLACK = 1e-9     # s: frame times are whole steps, as the bin edges of after_spin_up
#: ``analyze.fig10_grains``: the grains fig10 draws, as its legend names them.
FIG10_GRAINS = {"top": "topmost grains", "free": "free grains"}
_READ = dict(engine="netcdf4", decode_times=False, decode_timedelta=False)


# --------------------------------------------------------------------------
# Results


class Summary(list):
    """What :func:`analyze` returns: the table rows (a ``list`` of dicts,
    one per run, keys :data:`COLUMNS`), plus

    Attributes
    ----------
    csv : pathlib.Path
        The ``summary.csv`` written.
    figures : list of pathlib.Path
        Every PNG written, in the order written.
    notes : list of str
        One line for each optional figure that was not written, and why,
        and for each other thing to know: a partial run file taken, a sweep
        member without its file, a run without grains at the top
        (:func:`top_grains`).
    """

    def __init__(self, rows=(), *, csv=None, figures=(), notes=()):
        super().__init__(rows)
        self.csv = csv
        self.figures = list(figures)
        self.notes = list(notes)


@dataclass(frozen=True)
class RunData:
    """The arrays of one run file that the analysis uses (SI units).

    ``time``, ``u_forcing``: (n_frames,) [s], [m/s]; ``state``:
    (n_frames, n_particles) flags 1..5; ``diameter``, ``hiding``, ``fixed``:
    (n_particles,) [m], [1], bool; ``flux_time``, ``flux``, ``phi_s``:
    (n_bins,) [s] (end of each bin), [m2/s], [1]; ``forcing``: the
    ``forcing`` mapping of the stored case; ``spin_up`` [s]: the start the
    means leave out (the ``spin_up`` attribute; 0 for files written before
    it existed); ``length``, ``width`` [m]: the periodic box (the
    ``domain_length``, ``domain_width`` attributes; NaN where missing). The
    positions stay in the file: :func:`frame_positions` reads one frame.
    """

    file: str
    name: str
    time: np.ndarray
    u_forcing: np.ndarray
    state: np.ndarray
    diameter: np.ndarray
    fixed: np.ndarray
    hiding: np.ndarray
    flux_time: np.ndarray
    flux: np.ndarray
    phi_s: np.ndarray
    d50: float
    tau_star: float
    forcing: dict
    spin_up: float = 0.0
    config: dict | None = None  # the stored case (parsed YAML)
    length: float = math.nan
    width: float = math.nan
    origin: dict = field(default_factory=dict)  # name, seed, version it records (_origin)


@dataclass(frozen=True)
class TiltData:
    """A tilt-test file: ``pocket_angle`` [degree] (NaN off the surface or
    for fixed grains) and ``diameter`` [m] per particle, ``d50`` [m]."""

    file: str
    name: str
    pocket_angle: np.ndarray
    diameter: np.ndarray
    d50: float
    origin: dict = field(default_factory=dict)  # name, seed, version it records (_origin)


# --------------------------------------------------------------------------
# Reading


def _open(path) -> xr.Dataset:
    """The whole file, in memory and closed; InputError if unreadable."""
    name = str(path)
    if not Path(name).is_file():
        raise InputError(name, None, "no such file")
    try:
        # time has units "s" without a reference date: keep it a float.
        with xr.open_dataset(name, **_READ) as ds:
            return ds.load()
    except (OSError, ValueError, RuntimeError):
        raise InputError(name, None, "cannot be read as NetCDF") from None


def _require(ds, name, variables, attributes, what):
    for var in variables:
        if var not in ds.variables:
            raise InputError(name, var, f"missing: not a bedsim {what} file")
    for key in attributes:
        if key not in ds.attrs:
            raise InputError(name, key, f"attribute missing: not a bedsim {what} file")


def _float_attr(ds, name, key):
    try:
        return float(ds.attrs[key])
    except (TypeError, ValueError):
        raise InputError(name, key, f"must be a number, got {ds.attrs[key]!r}") from None


def _optional_float_attr(ds, name, key):
    return _float_attr(ds, name, key) if key in ds.attrs else math.nan


def _array(ds, var, dtype=float):
    return np.asarray(ds[var].values, dtype=dtype)


def _origin(ds) -> dict:
    """What a file records of how it was made, for ``analysis.yaml``: the
    case name, the seed and the bedsim version (empty or None where it
    records none)."""
    attrs = ds.attrs
    return {"name": str(attrs.get("name", "")),
            "seed": int(attrs["seed"]) if "seed" in attrs else None,
            "bedsim_version": str(attrs.get("bedsim_version", ""))}


def _stored_case(ds, name) -> dict:
    try:
        case = yaml.safe_load(str(ds.attrs["config"]))
    except yaml.YAMLError:
        case = None
    if not isinstance(case, dict):
        raise InputError(name, "config", "attribute is not a YAML mapping (the stored case)")
    return case


def load_run(path, allow_partial=False, notes=None) -> RunData:
    """Read a run file written by ``bedsim run``.

    Parameters
    ----------
    path : str or os.PathLike
        The run file (NetCDF-4).

    Returns
    -------
    RunData

    Raises
    ------
    bedsim.errors.InputError
        The file is missing, not NetCDF, or lacks a run variable or
        attribute (a bed file has no ``hiding`` nor ``tau_star``).
    """
    name = str(path)
    ds = _open(path)
    check_complete(name, ds.attrs, allow_partial, None if notes is None else notes.append)
    _require(ds, name, _RUN_VARIABLES, _RUN_ATTRIBUTES, "run")
    if ds.sizes.get("time", 0) == 0:
        raise InputError(name, "time", "the file has no frames")
    case = _stored_case(ds, name)
    diameter = _array(ds, "diameter")
    fixed = ((_array(ds, "fixed", np.int64) != 0) if "fixed" in ds.variables
             else np.zeros(len(diameter), bool))
    return RunData(
        file=name,
        name=str(ds.attrs.get("name") or case.get("name") or Path(name).stem),
        time=_array(ds, "time"), u_forcing=_array(ds, "u_forcing"),
        state=_array(ds, "state"), diameter=diameter, fixed=fixed,
        hiding=_array(ds, "hiding"), flux_time=_array(ds, "flux_time"),
        flux=_array(ds, "flux"), phi_s=_array(ds, "phi_s"),
        d50=_float_attr(ds, name, "d50"), tau_star=_float_attr(ds, name, "tau_star"),
        forcing=dict(case.get("forcing") or {}),
        spin_up=_float_attr(ds, name, "spin_up") if "spin_up" in ds.attrs else 0.0,
        config=case, length=_optional_float_attr(ds, name, "domain_length"),
        width=_optional_float_attr(ds, name, "domain_width"), origin=_origin(ds))


def frame_positions(run: RunData, index: int) -> np.ndarray | None:
    """The centres (N, 3) [m] of frame ``index`` of a run file, x y z, or
    None when the file has no ``x``, ``y`` or ``z`` (a hand-made file).

    Only that frame is read: :class:`RunData` keeps no positions, since a
    sweep holds every member's in memory at once.
    """
    try:
        with xr.open_dataset(run.file, **_READ) as ds:
            if any(v not in ds.variables for v in ("x", "y", "z")):
                return None
            frame = ds[["x", "y", "z"]].isel(time=index).load()
    except (OSError, ValueError, RuntimeError):
        raise InputError(run.file, None, "cannot be read as NetCDF") from None
    return np.column_stack([np.asarray(frame[v].values, dtype=float) for v in ("x", "y", "z")])


def load_tilt(path) -> TiltData:
    """Read a tilt-test file written by ``bedsim tilt-test``.

    Parameters
    ----------
    path : str or os.PathLike
        The tilt file (NetCDF-4).

    Returns
    -------
    TiltData

    Raises
    ------
    bedsim.errors.InputError
        The file is missing, not NetCDF, or lacks ``pocket_angle``,
        ``diameter`` or the ``d50`` attribute.
    """
    name = str(path)
    ds = _open(path)
    _require(ds, name, _TILT_VARIABLES, ("d50",), "tilt-test")
    return TiltData(file=name, name=str(ds.attrs.get("name") or Path(name).stem),
                    pocket_angle=_array(ds, "pocket_angle"), diameter=_array(ds, "diameter"),
                    d50=_float_attr(ds, name, "d50"), origin=_origin(ds))


# --------------------------------------------------------------------------
# Pure statistics


def _finite(a):
    a = np.asarray(a, dtype=float)
    return a[np.isfinite(a)]


def finite_mean(a) -> float:
    """Mean of the finite values of ``a``; NaN when there are none."""
    f = _finite(a)
    return float(f.mean()) if f.size else math.nan


def finite_median(a) -> float:
    """Median of the finite values of ``a``; NaN when there are none."""
    f = _finite(a)
    return float(np.median(f)) if f.size else math.nan


def drift_of_thirds(series):
    """Has a stationary-looking series drifted? ``(first, last, noise, rho)``:
    the means of the first and last thirds of ``series`` (for example
    phi_s per flux bin after the spin-up) and two standard errors of their
    difference. Each third's standard error is its variance over an
    effective number of values ``n (1 - rho) / (1 + rho)``, ``rho`` the lag-1
    autocorrelation of the whole series (clipped at 0): a burst of
    transport outlasts a bin, so the bins are not independent."""
    x = np.asarray(series, dtype=float)
    n = len(x) // 3
    if n < 2:
        raise ValueError(f"drift_of_thirds needs at least 6 values, got {len(x)}")
    first, last = x[:n], x[-n:]
    d = x - x.mean()
    den = float(np.dot(d, d))
    rho = max(0.0, float(np.dot(d[:-1], d[1:])) / den) if den > 0.0 else 0.0
    n_eff = n * (1.0 - rho) / (1.0 + rho)
    se = math.sqrt((first.var(ddof=1) + last.var(ddof=1)) / n_eff)
    return float(first.mean()), float(last.mean()), 2.0 * se, rho


def binned_quartiles(x, y, width=0.5):
    """Quartiles of ``y`` in bins of ``x`` of the given width.

    Bins are ``[0, w), [w, 2w), ...`` (and on below 0 the same way), so a
    value on an edge belongs to the bin above it; values within 1e-9 bin
    widths below an edge count as on it, so that rounding in ``x / width``
    (0.6 / 0.2 = 2.9999999999999996) does not move them down. Pairs with a
    non-finite ``x`` or ``y`` are ignored; bins left empty are omitted.
    Quartiles use linear interpolation between order statistics (numpy's
    default ``percentile`` method).

    Parameters
    ----------
    x, y : array_like, same shape
        Abscissa (e.g. D/D50 [1]) and values (any unit).
    width : float
        Bin width, in the unit of ``x``; positive.

    Returns
    -------
    centres, q25, median, q75 : numpy.ndarray
        Bin centres (unit of ``x``) and quartiles (unit of ``y``), one per
        non-empty bin, in increasing ``x``.
    counts : numpy.ndarray of int
        Finite values in each bin.
    """
    if not (np.isfinite(width) and width > 0):
        raise ValueError(f"bin width must be positive, got {width}")
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y differ in size: {x.size} and {y.size}")
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    q = x / width
    index = np.floor(q)
    index[q >= index + 1.0 - _EDGE_TOLERANCE] += 1.0
    bins = np.unique(index)
    stats = [np.percentile(y[index == b], [25.0, 50.0, 75.0]) for b in bins]
    quart = np.array(stats).reshape(-1, 3)
    counts = np.array([int(np.count_nonzero(index == b)) for b in bins], dtype=int)
    return (bins + 0.5) * width, quart[:, 0], quart[:, 1], quart[:, 2], counts


def flux_bin_edges(flux_time, start=0.0):
    """Edges of the flux bins [s]: ``start`` (the run's first frame time),
    then the end of each bin (the ``flux_time`` variable). Bins are
    contiguous; the last may be shorter than the others."""
    return np.concatenate([[float(start)], np.asarray(flux_time, dtype=float)])


def _pearson(a, b) -> float:
    """Correlation coefficient; NaN when either series is constant (its
    spread under 1e-12 of its size, so rounding in the mean does not count)."""
    da = a - a.mean()
    db = b - b.mean()
    na, nb = math.sqrt(float(np.dot(da, da))), math.sqrt(float(np.dot(db, db)))
    if na <= 1e-12 * math.sqrt(float(np.dot(a, a))) or nb <= 1e-12 * math.sqrt(float(np.dot(b, b))):
        return math.nan
    return float(np.dot(da, db)) / (na * nb)


def peak_lag(t, flux, t_u, u, *, max_lag=None) -> float:
    """Lag [s] of the flux behind the forcing velocity.

    Method: for trial lags L = k dt (k integer, dt the median spacing of
    ``t``, |L| <= ``max_lag``), the forcing is interpolated linearly onto
    the shifted flux times, u(t - L), and the Pearson correlation of
    ``flux`` with it is computed over the samples where t - L lies inside
    the forcing record (at least 3). The lag is the L of the largest
    correlation; on a tie (within 1e-9) the smallest |L| wins, then the
    positive one. Positive: the flux follows the forcing. The resolution is
    dt (the flux bin width), no finer.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times of the flux samples [s]: the flux bin centres.
    flux : array_like, shape (n,)
        Flux per bin [m2/s] (any unit; only its correlation counts).
        Non-finite samples are dropped.
    t_u, u : array_like, shape (m,)
        Times [s] (increasing) and forcing velocity [m/s].
    max_lag : float, optional
        Largest |L| tried [s]; default half the duration of ``t``. For a
        periodic forcing pass at most half the period, since lags a period
        apart correlate equally well.

    Returns
    -------
    float
        The lag [s]; NaN when undefined (fewer than 3 samples, or the flux
        or the forcing constant over every trial overlap).
    """
    t = np.asarray(t, dtype=float)
    flux = np.asarray(flux, dtype=float)
    keep = np.isfinite(t) & np.isfinite(flux)
    t, flux = t[keep], flux[keep]
    t_u = np.asarray(t_u, dtype=float)
    u = np.asarray(u, dtype=float)
    if t.size < _MIN_OVERLAP or t_u.size < 2:
        return math.nan
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return math.nan
    if max_lag is None:
        max_lag = 0.5 * float(t[-1] - t[0])
    k_max = int(math.floor(max_lag / dt + 1e-9))
    slack = 1e-9 * dt  # a sample exactly on the record's end is inside it
    best = (-math.inf, 0)
    for k in sorted(range(-k_max, k_max + 1), key=lambda k: (abs(k), -k)):
        s = t - k * dt
        inside = (s >= t_u[0] - slack) & (s <= t_u[-1] + slack)
        if np.count_nonzero(inside) < _MIN_OVERLAP:
            continue
        r = _pearson(flux[inside], np.interp(s[inside], t_u, u))
        # Strictly larger by more than the tie tolerance: the search order
        # (small |k| first, positive first) breaks ties.
        if np.isfinite(r) and r > best[0] + 1e-9:
            best = (r, k)
    return best[1] * dt if np.isfinite(best[0]) else math.nan


# --------------------------------------------------------------------------
# The table


def _number(mapping, key) -> float:
    try:
        return float(mapping[key])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _forcing_numbers(forcing):
    """(kind, amplitude fraction or NaN, period [s] or NaN) of the stored
    case's ``forcing``; amplitude and period only mean something for a
    sinusoid."""
    kind = str(forcing.get("kind", "unknown"))
    if kind != "sinusoid":
        return kind, math.nan, math.nan
    return kind, _number(forcing, "amplitude"), _number(forcing, "period")


def run_lag(run: RunData) -> float:
    """:func:`peak_lag` of a run's flux behind its forcing [s]; trial lags
    up to half the period for a sinusoid, half the record otherwise."""
    _kind, _amplitude, period = _forcing_numbers(run.forcing)
    edges = flux_bin_edges(run.flux_time, run.time[0])
    centres = 0.5 * (edges[:-1] + edges[1:])
    max_lag = 0.5 * period if np.isfinite(period) and period > 0 else None
    return peak_lag(centres, run.flux, run.time, run.u_forcing, max_lag=max_lag)


def _spin_up(run: RunData, spin_up: float | None) -> float:
    """The start [s] the analysis leaves out: ``spin_up`` when given, else the run's own."""
    return run.spin_up if spin_up is None else float(spin_up)


def analysis_frame(run: RunData, spin_up: float | None = None) -> int | None:
    """Index of the first frame of the analysis window: the first frame at
    or after ``time[0] + spin_up`` [s] (the run's own ``spin_up`` unless
    given; within 1 ns counts as on it). None when the spin-up outlasts the
    frames."""
    later = np.flatnonzero(run.time >= run.time[0] + _spin_up(run, spin_up) - _FRAME_SLACK)
    return int(later[0]) if later.size else None


def top_grains(run: RunData, spin_up: float | None = None):
    """The free grains at the top of the bed, over which Schmeeckle & Nelson
    (2003) give the hiding of their Fig. 10: the topmost grains
    (:func:`bedsim.analysis.surface.topmost_grains`: no higher grain over
    the centre) of the first frame of the analysis window
    (:func:`analysis_frame`, after the spin-up the means leave out), less
    the fixed grains. Only the choice of grains comes from that frame: the
    ``hiding`` of each is the file's time mean over every frame.

    Returns
    -------
    mask : numpy.ndarray of bool, shape (n_particles,)
        The grains; all False when ``why`` is not None.
    why : str or None
        None, or why no grain could be chosen: no frame after the spin-up,
        or a file without positions or box size.
    """
    none = np.zeros(run.diameter.size, dtype=bool)
    index = analysis_frame(run, spin_up)
    if index is None:
        return none, f"no frame after the spin-up of {_spin_up(run, spin_up):g} s"
    pos = frame_positions(run, index) if np.isfinite(run.length * run.width) else None
    if pos is None:
        return none, "the file has no x, y, z or no domain_length, domain_width"
    return topmost_grains(pos, run.diameter, run.length, run.width) & ~run.fixed, None


def run_row(run: RunData, spin_up: float | None = None, top=None) -> dict:
    """One row of the summary table (keys :data:`COLUMNS`, plain Python
    numbers; NaN where undefined). The means leave out the run's own
    ``spin_up`` unless ``spin_up`` [s] is given; ``top`` is the mask of
    :func:`top_grains` for that spin-up, computed here when not given."""
    kind, amplitude, _period = _forcing_numbers(run.forcing)
    spin_up = _spin_up(run, spin_up)
    if top is None:
        top, _why = top_grains(run, spin_up)
    free = ~run.fixed
    n_free = int(np.count_nonzero(free))
    moving = (run.state <= _MOVING_MAX_STATE) & free[None, :]
    n_moving = finite_mean(moving.sum(axis=1))
    u = _finite(run.u_forcing)
    window = after_spin_up(run.flux_time, run.time[0], spin_up)
    return {
        "name": run.name,
        "file": shown_path(run.file),
        "forcing_kind": kind,
        "amplitude": amplitude,
        "u_mean_m_s": finite_mean(u),
        "u_std_m_s": float(u.std()) if u.size else math.nan,  # population (ddof 0)
        "tau_star": run.tau_star,
        "d50_m": run.d50,
        "n_grains": int(run.diameter.size),
        "n_fixed": int(run.diameter.size - n_free),
        "duration_s": float(run.time[-1] - run.time[0]),
        "n_flux_bins": int(run.flux.size),
        "spin_up_s": spin_up,
        "q_mean_m2_s": finite_mean(run.flux[window]),
        "phi_s_mean": finite_mean(run.phi_s[window]),
        "n_moving_mean": n_moving,
        "fraction_moving_mean": n_moving / n_free if n_free else math.nan,
        "hiding_median": finite_median(run.hiding[free]),
        "hiding_median_top": finite_median(run.hiding[top]),
        "lag_s": run_lag(run),
    }


def write_summary(rows, path, columns=COLUMNS) -> Path:
    """Write the rows as CSV (``columns``, :data:`COLUMNS` by default;
    floats at full precision, NaN as ``nan``)."""
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, "") for k in columns})
    return path


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.4g}"
    return "" if value is None else str(value)


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))


def format_table(rows, columns=TABLE_COLUMNS) -> str:
    """A fixed-width text table of the rows, for a terminal.

    Parameters
    ----------
    rows : list of dict
        Rows as returned by :func:`analyze` or :func:`run_row`.
    columns : sequence of str
        Keys to show, in order; a key a row lacks shows as blank.

    Returns
    -------
    str
        A header line, a rule, one line per row; numbers to 4 significant
        digits and right-aligned, text left-aligned; no trailing newline.
    """
    cells = [[_cell(row.get(c)) for c in columns] for row in rows]
    numeric = [bool(rows) and all(_is_number(row.get(c)) for row in rows) for c in columns]
    widths = [max([len(c)] + [len(r[j]) for r in cells]) for j, c in enumerate(columns)]

    def line(values):
        return "  ".join(v.rjust(w) if num else v.ljust(w)
                         for v, w, num in zip(values, widths, numeric)).rstrip()

    out = [line(list(columns)), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in cells]
    return "\n".join(out)


# --------------------------------------------------------------------------
# Figures and the entry point


def _slug(text) -> str:
    """A file-name-safe form of a case name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(text)).strip("._") or "run"


def _labels(runs):
    """Legend labels and file slugs, unique even when runs share a name
    (the file name is added, then a counter)."""
    names = [r.name for r in runs]
    labels = [f"{r.name} [{Path(r.file).name}]" if names.count(r.name) > 1 else r.name
              for r in runs]
    slugs = [_slug(f"{r.name}_{Path(r.file).stem}" if names.count(r.name) > 1 else r.name)
             for r in runs]
    for i in range(len(runs)):
        for j in range(i):
            if labels[j] == labels[i]:
                labels[i] = f"{labels[i]} #{i + 1}"
            if slugs[j] == slugs[i]:
                slugs[i] = f"{slugs[i]}_{i + 1}"
    return labels, slugs


def _option(value, key, *, positive):
    """A finite number >= 0 (> 0 when ``positive``), or InputError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and (x > 0 if positive else x >= 0)):
        rule = "positive" if positive else "non-negative"
        raise InputError(None, key, f"must be a {rule} number, got {value!r}")
    return x


def _output_dir(outdir) -> Path:
    out = Path(outdir)
    if out.exists() and not out.is_dir():
        raise InputError(str(out), None, "exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _run_figures(figs, out, runs, rows, labels, slugs, tau_c, bin_width, written, notes,
                 fig10, points=None, title=None, shown=None):
    """fig07 per run, fig08, fig10 and fig13; ``fig10`` is (the key of
    :data:`FIG10_GRAINS`, one grain mask per run) for fig10; ``points`` are
    fig08's and fig13's (label, row) pairs, by default one per run, and
    ``title`` their title; ``shown`` the indices of the runs fig07 and fig10
    draw (all by default)."""
    from bedsim.analysis.transport_laws import load_mpm_1948

    grains, masks = fig10
    if shown is not None:
        runs, rows, labels, slugs, masks = ([seq[i] for i in shown]
                                            for seq in (runs, rows, labels, slugs, masks))
    for run, row, label, slug in zip(runs, rows, labels, slugs):
        written.append(figs.flux_figure(
            out / f"fig07_flux_{slug}.png", label, flux_bin_edges(run.flux_time, run.time[0]),
            run.flux, run.time, run.u_forcing, row["lag_s"]))
    if points is None:
        points = list(zip(labels, rows))
    fig08 = [(label, row["tau_star"], row["phi_s_mean"], row.get("phi_s_mean_se", math.nan))
             for label, row in points]
    for label, _tau, phi, _se in fig08:
        if not np.isfinite(phi):
            notes.append(f"fig08: {label} has no flux bins, not plotted")
    written.append(figs.phi_tau_figure(out / "fig08_phi_tau.png", fig08, tau_c, load_mpm_1948(),
                                       title))
    series = []
    for run, label, mask in zip(runs, labels, masks):
        d_ratio = run.diameter[mask] / run.d50
        series.append((label, d_ratio, run.hiding[mask],
                       binned_quartiles(d_ratio, run.hiding[mask], bin_width)))
    written.append(figs.hiding_figure(out / "fig10_hiding.png", series, bin_width,
                                      FIG10_GRAINS[grains]))
    _amplitude_figure(figs, out, points, written, notes, title)


def _amplitude_figure(figs, out, pairs, written, notes, title=None):
    points = [(label, row["amplitude"], row["phi_s_mean"], row.get("phi_s_mean_se", math.nan))
              for label, row in pairs
              if row["forcing_kind"] == "sinusoid" and np.isfinite(row["amplitude"])]
    if len({p[1] for p in points}) < 2:
        notes.append("fig13 not written: it needs two sinusoid runs of different forcing.amplitude")
        return
    written.append(figs.amplitude_figure(out / "fig13_amplitude.png", points, title))


def _tilt_figures(figs, out, runs, labels, tilts, bin_width, written, notes):
    series = []
    for which, tilt in tilts:
        d_ratio = tilt.diameter / tilt.d50
        series.append((f"{which} ({tilt.name})", d_ratio, tilt.pocket_angle,
                       finite_median(tilt.pocket_angle),
                       binned_quartiles(d_ratio, tilt.pocket_angle, bin_width)))
    written.append(figs.pocket_figure(out / "fig11_pocket_angle.png", series, bin_width))
    which, tilt = tilts[-1]  # "after" when given, else "before"
    for run, label in zip(runs, labels):
        # The same grains in the same order, not merely as many.
        if run.diameter.size == tilt.diameter.size and np.allclose(run.diameter, tilt.diameter,
                                                                   rtol=1e-9, atol=0.0):
            written.append(figs.hiding_pocket_figure(
                out / "fig12_hiding_pocket.png", label, f"{which} ({tilt.name})",
                tilt.pocket_angle, run.hiding, tilt.diameter / tilt.d50))
            return
    notes.append(f"fig12 not written: no run has the {tilt.diameter.size} grains "
                 f"(same diameters) of {tilt.file}")


def analyze(runs, outdir, *, tilt_before=None, tilt_after=None, tau_c=0.06, bin_width=0.5,
            allow_partial=False, spin_up=None, sweep=None, fig10_grains="top"):
    """Summarise run files in a table and figures.

    Parameters
    ----------
    runs : sequence of str or os.PathLike (or one path)
        Run files written by ``bedsim run``.
    outdir : str or os.PathLike
        Folder for ``summary.csv`` and the PNGs; made if missing.
    tilt_before, tilt_after : str or os.PathLike, optional
        Tilt-test files (pocket angles) of the bed before and after a run.
    tau_c : float
        Critical Shields stress [1] of the Fernandez-Luque & van Beek curve
        in fig08.
    bin_width : float
        Width of the D/D50 bins [1] for the medians and quartiles of fig10
        and fig11.
    allow_partial : bool
        Take run files of runs stopped before their end (a note says so);
        by default they are an error.
    spin_up : float, optional
        Start of each run [s] left out of its means, instead of the run's
        own ``flux.spin_up``.
    fig10_grains : {"top", "free"}
        The grains fig10 draws: ``top``, the free grains at the top of the
        bed at the first frame after the spin-up (:func:`top_grains`), as in
        the paper; ``free``, every free grain.
    sweep : (manifest path, swept keys, sweep name), optional
        Analyse the members of a sweep (:mod:`bedsim.analysis.sweep`)
        instead of ``runs``: ``summary.csv`` gains the member, the swept
        keys, the seed and the time step; ensembles over seeds are reduced
        in ``ensemble.csv`` and drawn in fig08 and fig13 with error bars of
        one standard error; fig07 and fig10 draw the first member of each
        point; ``summary.nc`` holds the table along a ``member`` dimension.

    Returns
    -------
    Summary
        The rows (a list of dicts, one per run, keys :data:`COLUMNS`), with
        ``.csv`` (the path of ``summary.csv``), ``.figures`` (the PNG
        paths written) and ``.notes`` (why an optional figure was not).

    Figures written in ``outdir``:

    - ``fig07_flux_<name>.png``, one per run: flux and forcing against time;
    - ``fig08_phi_tau.png``, when runs are given: phi_s against tau* with
      the three laws and the Meyer-Peter & Mueller flume runs;
    - ``fig10_hiding.png``, when runs are given: hiding against D/D50 of
      the grains ``fig10_grains`` names;
    - ``fig11_pocket_angle.png``, when a tilt file is given;
    - ``fig12_hiding_pocket.png``, when a tilt file is given (``tilt_after``
      if both) and a run has the same grains (count and diameters): that
      run's hiding against the pocket angle;
    - ``fig13_amplitude.png``, when two or more sinusoid runs differ in
      ``forcing.amplitude``: phi_s_mean against the amplitude.

    The files a previous analyze wrote in ``outdir`` (listed in its
    ``analysis.yaml``) are removed first, so that no stale figure remains;
    nothing else there is touched.

    Raises
    ------
    bedsim.errors.InputError
        A file is missing, unreadable or not of its kind; nothing to
        analyse; a bad option.
    """
    if isinstance(runs, (str, Path)):
        runs = [runs]
    runs = list(runs)
    tau_c = _option(tau_c, "tau_c", positive=False)
    bin_width = _option(bin_width, "bin_width", positive=True)
    if spin_up is not None:
        spin_up = _option(spin_up, "spin_up", positive=False)
    if fig10_grains not in FIG10_GRAINS:
        raise InputError(None, "fig10_grains",
                         f"must be one of {', '.join(FIG10_GRAINS)}, got {fig10_grains!r}")
    partial_notes = []
    members = None
    if sweep is not None:
        manifest, keys, name = sweep
        found = sweeps.member_files(manifest, partial_notes)
        members = [m for m, _p in found]
        runs = [str(p) for _m, p in found]
    tilts = [(which, path) for which, path in (("before", tilt_before), ("after", tilt_after))
             if path is not None]
    if not runs and not tilts:
        raise InputError(None, "runs", "no run or tilt file to analyse")
    run_data = [load_run(p, allow_partial, partial_notes) for p in runs]
    tilt_data = [(which, load_tilt(p)) for which, p in tilts]
    labels, slugs = _labels(run_data)
    written, notes = [], partial_notes
    tops = []
    for run, label in zip(run_data, labels):
        top, why = top_grains(run, spin_up)
        tops.append(top)
        if why is not None:
            notes.append(f"{label}: no grains at the top ({why}): hiding_median_top is NaN"
                         + (", fig10 draws none" if fig10_grains == "top" else ""))
    out = _output_dir(outdir)
    remove_earlier_outputs(out)

    from bedsim.analysis import figures as figs  # matplotlib only when figures are drawn

    rows = [run_row(r, spin_up, top) for r, top in zip(run_data, tops)]
    table_columns, points, title, shown = COLUMNS, None, None, None
    if members is not None:
        table_columns, points, title, shown = _sweep_tables(out, rows, members, run_data, keys,
                                                            name, written, notes)
    if run_data:
        masks = tops if fig10_grains == "top" else [~r.fixed for r in run_data]
        _run_figures(figs, out, run_data, rows, labels, slugs, tau_c, bin_width, written, notes,
                     (fig10_grains, masks), points, title, shown)
    if tilt_data:
        _tilt_figures(figs, out, run_data, labels, tilt_data, bin_width, written, notes)
    else:
        notes.append("fig11, fig12 not written: no tilt file given")
    csv_path = write_summary(rows, out / SUMMARY_FILE, table_columns)
    options = {"tau_c": tau_c, "bin_width": bin_width, "fig10_grains": fig10_grains}
    if spin_up is not None:
        options["spin_up"] = spin_up
    write_provenance(out / PROVENANCE_FILE, run_data, tilt_data, options, [csv_path, *written])
    figures = [p for p in written if Path(p).suffix == ".png"]
    return Summary(rows, csv=csv_path, figures=figures, notes=notes)


def _sweep_tables(out, rows, members, run_data, keys, name, written, notes):
    """The sweep's part of :func:`analyze`: the member columns added to
    ``rows``, ``ensemble.csv`` and ``summary.nc`` written; returns the
    table's columns, fig08/fig13's points and title, and the runs fig07 and
    fig10 draw (the first member of each point)."""
    for row, member, run in zip(rows, members, run_data):
        row.update(sweeps.member_columns(member, run.config, keys))
    table_columns = (*sweeps.columns(keys), *COLUMNS)
    ensembles = sweeps.reduce_ensembles(rows, keys)
    points = [(sweeps.ensemble_label(e, keys), e) for e in ensembles]
    shown = [indices[0] for indices in sweeps.groups(rows, keys)]
    if len(shown) < len(rows):
        notes.append(f"fig07, fig10: the first member of each of the {len(shown)} points "
                     f"only (of {len(rows)} members)")
    written.append(write_summary(ensembles, out / sweeps.ENSEMBLE_FILE,
                                 sweeps.ensemble_columns(keys)))
    sweeps.sweep_dataset(rows, keys, table_columns).to_netcdf(out / sweeps.DATASET_FILE)
    written.append(out / sweeps.DATASET_FILE)
    return table_columns, points, sweeps.ensemble_title(name, ensembles), shown


def remove_earlier_outputs(out: Path) -> list[Path]:
    """Remove the files an earlier ``bedsim analyze`` wrote in ``out``, as
    its ``analysis.yaml`` lists them (plain names in ``out`` only); returns
    those removed. Files it did not write stay."""
    record = out / PROVENANCE_FILE
    if not record.exists():
        return []
    try:
        earlier = yaml.safe_load(record.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return []
    if not isinstance(earlier, dict) or not str(earlier.get("made_by", "")).startswith("bedsim"):
        return []
    removed = []
    for name in earlier.get("outputs") or []:
        name = str(name)
        if name != Path(name).name or name in ("", ".", ".."):
            continue
        path = out / name
        if path.is_file():
            path.unlink()
            removed.append(path)
    return removed


def shown_path(path) -> str:
    """``path`` relative to the working folder when it lies below it (so a
    committed table does not carry one machine's folders), else as given."""
    p = os.path.abspath(path)
    rel = os.path.relpath(p)
    return rel if not rel.startswith(os.pardir) else str(path)


def write_provenance(path, runs, tilts, options, outputs) -> Path:
    """``analysis.yaml``: how the folder was made: the bedsim version, the
    options, every input file with the name, seed and bedsim version it
    records (``runs``, :class:`RunData`; ``tilts``, (which, :class:`TiltData`)
    pairs, as read), and the files written (no wall-clock time, so that the
    same inputs give the same record). Options are numbers, or text for a
    choice."""
    from bedsim import __version__

    def source(data, role):
        return {"role": role, "file": shown_path(data.file), **data.origin}

    record = {
        "made_by": f"bedsim {__version__} (bedsim analyze)",
        "options": {k: v if isinstance(v, str) else float(v) for k, v in options.items()},
        "inputs": [source(r, "run") for r in runs] + [source(t, f"tilt_{w}") for w, t in tilts],
        "outputs": [Path(p).name for p in outputs],
    }
    path = Path(path)
    path.write_text(yaml.safe_dump(record, sort_keys=False))
    return path
