"""Flow forcing: the near-bed downstream velocity u(x, t) at the top of the bed.

The velocity is uniform across the stream (y) and advected downstream at the
mean velocity ``u_bar`` as frozen turbulence (docs/engine.md, "Forcing")::

    u(x, t) = u0(t + lag - x / u_bar),      lag = L / u_bar            [m/s]

where ``u0(tau)`` is the forcing at x = 0 as a function of *forcing time*
``tau`` [s], ``t`` is run time [s] and ``L`` the domain length [m]. Run time
0 is forcing time ``lag`` at x = 0 (docs/engine.md, "Forcing"), so at run time 0
the point x = L sees forcing time 0 and every point
0 <= x <= L has a history from the first step on. ``u0`` is therefore sampled
on forcing times [0, duration + lag] (plus one sample of margin) on a uniform
grid ``tau_k = t0 + k dt``, ``dt = forcing.sample_interval`` (not the run's
time step), and evaluated by linear interpolation, clamped at the ends.

Still water (``forcing.mean == 0``): no advection, ``u == 0`` everywhere,
``u_bar = lag = ustar = 0``; forcing time is then simply run time.

Mean and shear velocity (docs/engine.md, "Decisions the paper leaves open"):
``u_bar = forcing.mean * scale``
(constant, sinusoid, synthetic) or the time mean of the scaled series
(series); ``ustar = ustar_ratio * u_bar``.

The synthetic kind is a unit-variance Gaussian series ``x`` times
``intensity x mean``: ``forcing.spectrum: exponential`` (an
Ornstein-Uhlenbeck process, :func:`synthetic_series`) or ``vonkarman``
(the von Karman spectrum, :func:`von_karman_series`); ``forcing.intensity:
auto`` ties the intensity to u* (:func:`synthetic_intensity`).

Public API::

    make_forcing(case, sample_dt=None) -> Forcing
    Forcing.at(x, t), Forcing.at_inlet(t)          (numpy, vectorised)
    synthetic_intensity(forcing_section) -> float  (std / mean, ``auto`` resolved)
    synthetic_series(n, dt, T, generator)          (exponential: Ornstein-Uhlenbeck)
    von_karman_series(n, dt, T, generator)         (vonkarman: spectral synthesis)
    von_karman_spectrum(f, T)                      (its one-sided spectrum S(f) [s])
    sample(u, t0, dt, tau)                         (numba: u0 at forcing time tau)
    forcing_time(x, t, lag, u_bar)                 (numba: tau for point x at run time t)
    sample_at(u, t0, dt, lag, u_bar, x, t)         (numba: u(x, t))

The compiled kernels of the engine call ``sample(forcing.u, forcing.t0,
forcing.dt, t + forcing.lag - x / forcing.u_bar)`` or, safe in still water
too, ``sample_at(forcing.u, forcing.t0, forcing.dt, forcing.lag,
forcing.u_bar, x, t)``. Both use exactly the arithmetic of :meth:`Forcing.at`,
so compiled and numpy evaluations agree bit for bit.

Memory: the samples are one float64 array, 8 bytes per sample, i.e.
``8 (duration + lag) / sample_dt`` bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bedsim.core import rng as _rng
from bedsim.core.jit import jit
from bedsim.edge.errors import InputError

__all__ = ["Forcing", "make_forcing", "sample", "forcing_time", "sample_at", "synthetic_series",
           "von_karman_series", "von_karman_spectrum", "synthetic_intensity",
           "NEZU_NAKAGAWA_BED", "VON_KARMAN_A"]

KEY = "forcing.file"

NEZU_NAKAGAWA_BED = 2.30
"""u'/u* at the bed [1]: Nezu & Nakagawa's (1993) open-channel relation
``u' / u* = 2.30 exp(-z / h)`` (u' the rms of the streamwise velocity,
u* the shear velocity, h the flow depth) at z / h -> 0. The forcing is the
velocity at the top of the bed and h is no parameter of the model, so
``forcing.intensity: auto`` takes the relation there:
``intensity = 2.30 u* / u_bar = 2.30 forcing.ustar_ratio``."""

VON_KARMAN_A = 70.8
"""The constant of the von Karman longitudinal spectrum
``S(f) = 4 T / (1 + 70.8 (f T)^2)^(5/6)`` [1]: the value for which S
integrates to 1 over f >= 0 with ``S(0) = 4 T``, i.e.
``a = (2 sqrt(pi) Gamma(1/3) / Gamma(5/6))^2 = 70.780``; the classical
rounded 70.8 leaves the integral at 0.99986 (tests/test_forcing.py)."""

VON_KARMAN_PERIOD_T = 256
"""Shortest period of the von Karman synthesis grid, in integral times: the
lowest frequency ``1 / (M dt)`` stays at most ``1 / (256 T)``, 30 times
below the knee of the spectrum (``f T ~ 0.12``), so the flat low-frequency
part, which holds most of the variance, is spread over many frequencies
even for a short run."""


# --------------------------------------------------------------------------
# Compiled evaluation
# --------------------------------------------------------------------------

@jit
def sample(u, t0, dt, tau):
    """Linear interpolation of the samples ``u`` (shape (n,), m/s) at forcing
    time ``tau`` [s]; sample k is at forcing time ``t0 + k dt``.

    Clamped at the ends: ``u[0]`` for ``tau <= t0``, ``u[n-1]`` for
    ``tau >= t0 + (n-1) dt``. NaN in, NaN out.
    """
    n = u.shape[0]
    s = (tau - t0) / dt
    if s != s:
        return np.nan
    if s <= 0.0 or n == 1:
        return u[0]
    if s >= n - 1:
        return u[n - 1]
    i = int(s)  # floor, since s > 0
    f = s - i
    return u[i] + f * (u[i + 1] - u[i])


@jit
def forcing_time(x, t, lag, u_bar):
    """Forcing time [s] seen at downstream position ``x`` [m] at run time ``t`` [s]:
    ``t + lag - x / u_bar``; ``t`` in still water (``u_bar == 0``, no advection)."""
    if u_bar == 0.0:
        return t
    return t + lag - x / u_bar


@jit
def sample_at(u, t0, dt, lag, u_bar, x, t):
    """u(x, t) [m/s]: :func:`sample` at :func:`forcing_time` ``(x, t, lag, u_bar)``."""
    return sample(u, t0, dt, forcing_time(x, t, lag, u_bar))


# --------------------------------------------------------------------------
# The forcing object
# --------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Forcing:
    """Sampled forcing u0 at x = 0 and its advection (immutable; ``u`` is read-only).

    Attributes
    ----------
    t0 : float
        Forcing time of the first sample, s (0 for every kind).
    dt : float
        Sample spacing, s.
    u : ndarray, shape (n,), float64
        u0 at forcing times ``t0 + k dt``, m/s, already multiplied by ``scale``.
    u_bar : float
        Mean velocity and advection speed, m/s (0: still water).
    ustar : float
        Shear velocity ``ustar_ratio * u_bar``, m/s.
    lag : float
        ``L / u_bar``, s: forcing time at x = 0 at run time 0 (0 in still water).
    kind : str
        ``constant``, ``sinusoid``, ``synthetic`` or ``series``.
    intensity : float
        synthetic: the turbulence intensity the series was drawn with, std /
        mean of ``u0`` [1] (``forcing.intensity``, or ``2.30 ustar_ratio``
        for ``auto``: :func:`synthetic_intensity`), which the run file states
        as ``forcing_intensity``; NaN for the other kinds, which have none.
    """

    t0: float
    dt: float
    u: np.ndarray
    u_bar: float
    ustar: float
    lag: float
    kind: str
    intensity: float = math.nan

    @property
    def t_end(self) -> float:
        """Forcing time of the last sample, s."""
        return self.t0 + (len(self.u) - 1) * self.dt

    def forcing_time(self, x, t):
        """Forcing time [s] seen at ``x`` [m] at run time ``t`` [s] (broadcast):
        ``t + lag - x / u_bar``, or ``t`` in still water."""
        x = np.asarray(x, dtype=np.float64)
        t = np.asarray(t, dtype=np.float64)
        if self.u_bar == 0.0:
            return np.broadcast_to(t, np.broadcast_shapes(x.shape, t.shape)).copy()
        return t + self.lag - x / self.u_bar

    def sample(self, tau):
        """u0 at forcing time(s) ``tau`` [s] (any shape), m/s: the numpy twin of
        :func:`sample` (same arithmetic, clamped at the ends)."""
        tau = np.asarray(tau, dtype=np.float64)
        u = self.u
        n = len(u)
        s = (tau - self.t0) / self.dt
        if n == 1:
            out = np.where(np.isnan(s), np.nan, u[0])
        else:
            with np.errstate(invalid="ignore"):
                i = np.clip(np.floor(np.nan_to_num(s)), 0, n - 2).astype(np.intp)
                f = s - i
                out = u[i] + f * (u[i + 1] - u[i])
                out = np.where(s <= 0.0, u[0], out)
                out = np.where(s >= n - 1, u[n - 1], out)
        return out if out.ndim else float(out)

    def at(self, x, t):
        """u(x, t) [m/s] at downstream position ``x`` [m] and run time ``t`` [s].

        Vectorised (``x`` and ``t`` broadcast together; a float when both are
        scalars). Linear interpolation in the samples at forcing time
        ``t + lag - x / u_bar``. Periodic ``x`` must already be wrapped into
        [0, L). Still water gives 0 everywhere.
        """
        return self.sample(self.forcing_time(x, t))

    def at_inlet(self, t):
        """u(0, t) [m/s] at run time(s) ``t`` [s] (what output files store as ``u_forcing``)."""
        return self.at(0.0, t)


# --------------------------------------------------------------------------
# Building it from a case
# --------------------------------------------------------------------------

def _grid_size(t_need: float, dt: float) -> int:
    """Samples on k dt, k = 0..n-1, covering [0, t_need] plus one sample of margin."""
    intervals = max(0, math.ceil(t_need / dt - 1e-9))
    return intervals + 2


def synthetic_series(n: int, dt: float, integral_time: float,
                     generator: np.random.Generator) -> np.ndarray:
    """A unit-variance stationary Ornstein-Uhlenbeck series, shape (n,).

    Sampled exactly at spacing ``dt`` [s] by the AR(1) recursion
    ``x_0 ~ N(0, 1)``, ``x_{k+1} = a x_k + sqrt(1 - a^2) xi_k``,
    ``a = exp(-dt / T)``, ``xi_k ~ N(0, 1)`` i.i.d., ``T = integral_time``.
    The normal draws are taken in order (``x_0`` first), so a longer series
    starts with the same values as a shorter one from the same generator.
    """
    a = math.exp(-dt / integral_time)
    z = generator.standard_normal(n)
    c = np.empty(n)
    c[0] = z[0]
    c[1:] = math.sqrt(max(0.0, 1.0 - a * a)) * z[1:]
    return _ar1(c, a)


def synthetic_intensity(f) -> float:
    """Turbulence intensity ``sigma / m`` [1] of the synthetic series of the
    forcing section ``f``: ``f.intensity``, or for ``auto`` the near-bed
    value of Nezu & Nakagawa (1993), ``2.30 u* / u_bar = 2.30 f.ustar_ratio``
    (:data:`NEZU_NAKAGAWA_BED`; 0.391 with the default ratio 0.17).
    ``scale`` multiplies the mean and the fluctuation alike, so it does not
    enter."""
    if f.intensity == "auto":
        return NEZU_NAKAGAWA_BED * float(f.ustar_ratio)
    return float(f.intensity)


def von_karman_spectrum(f, integral_time: float):
    """One-sided von Karman longitudinal spectrum of a unit-variance signal,
    ``S(f) = 4 T / (1 + 70.8 (f T)^2)^(5/6)`` [s] at frequency(ies) ``f``
    [Hz], ``T = integral_time`` [s] (von Karman 1948).

    ``S(0) = 4 T``, so the autocorrelation integrates to T; S integrates to 1
    over f >= 0 (to 1.4e-4: :data:`VON_KARMAN_A`) and falls as
    ``f^(-5/3)`` (the inertial range) above ``f ~ 1 / T``.
    """
    f = np.asarray(f, dtype=np.float64)
    return 4.0 * integral_time / (1.0 + VON_KARMAN_A * (f * integral_time) ** 2) ** (5.0 / 6.0)


def von_karman_series(n: int, dt: float, integral_time: float,
                      generator: np.random.Generator) -> np.ndarray:
    """A unit-variance stationary Gaussian series with the von Karman
    spectrum (:func:`von_karman_spectrum`), shape (n,), spacing ``dt`` [s].

    Spectral synthesis on a periodic grid of M samples, M the power of two
    at least ``2 n`` and at least ``256 T / dt``
    (:data:`VON_KARMAN_PERIOD_T`), frequencies ``f_k = k / (M dt)``::

        x_j = sum_{k=1}^{M/2} sqrt(v_k) (a_k cos(2 pi k j / M) - b_k sin(2 pi k j / M))
        v_k = S(f_k) / sum_{i=1}^{M/2} S(f_i)

    with ``a_k, b_k ~ N(0, 1)`` i.i.d. (the complex amplitude ``a_k + i b_k``
    of frequency k, by an inverse real FFT; the Nyquist term ``k = M/2`` has
    its cosine only), drawn in order of k from ``generator``, and the first n
    samples kept. The variances ``v_k`` are ``S(f_k) df`` normalised so that
    the expected variance is exactly 1: the series is *not* rescaled to its
    own sample variance, which fluctuates as a finite record's does. The
    normalisation puts the variance of the spectrum above the Nyquist
    frequency, ``eps = int_{1/(2 dt)}^inf S ~ 0.172 (T / (2 dt))^(-2/3)``
    (1.3 % for T = 0.1 s and dt = 1 ms), back on the resolved frequencies:
    on the grid the spectrum is ``S(f) / (1 - eps)`` up to Nyquist, with no
    aliasing. The mean (k = 0) is left out: the whole periodic series has
    mean 0, while the n samples used, at most half of it, have the sample
    mean of a finite record. Keeping to half the period keeps the wrap away:
    the series' autocorrelation at lag tau is that of the process plus its
    value at ``M dt - tau >= n dt``.

    Unlike :func:`synthetic_series`, a longer series (a longer run or box)
    is a different realisation, not an extension of a shorter one: it is
    drawn on a longer grid (runs whose ``n`` gives the same M share it).
    Memory: about 50 M bytes while it is drawn (M < 4 n, or < 512 T / dt).
    """
    need = max(2 * n, math.ceil(VON_KARMAN_PERIOD_T * integral_time / dt - 1e-9), 2)
    m = 1 << (need - 1).bit_length()  # next power of two >= need
    half = m // 2
    s = von_karman_spectrum(np.arange(1, half + 1) / (m * dt), integral_time)
    amp = np.sqrt(s / np.sum(s))
    z = generator.standard_normal(m)
    spec = np.empty(half + 1, dtype=np.complex128)
    spec[0] = 0.0
    # irfft(X)_j = (1/M) [X_0 + 2 sum_{0<k<M/2} Re(X_k e^{2 pi i k j / M}) + X_{M/2} (-1)^j],
    # so X_k = (M/2) sqrt(v_k) (a_k + i b_k) gives the sum above, and X_{M/2} = M sqrt(v) a.
    spec[1:] = (0.5 * m) * amp * (z[0::2] + 1j * z[1::2])
    spec[half] = m * amp[-1] * z[m - 2]
    return np.fft.irfft(spec, n=m)[:n].copy()


@jit
def _ar1(c, a):
    """``y_k = a y_{k-1} + c_k``, ``y_0 = c_0`` (a compiled loop: the filter
    of scipy.signal does the same, but importing it costs a second a run)."""
    y = np.empty_like(c)
    prev = 0.0
    for k in range(c.shape[0]):
        prev = c[k] + a * prev
        y[k] = prev
    return y


def make_forcing(case, sample_dt: float | None = None, series=None) -> Forcing:
    """Build the :class:`Forcing` of a validated case.

    ``sample_dt`` [s] (default ``forcing.sample_interval``, 1 ms) is the
    spacing of the samples, which start at forcing time 0 and cover
    [0, time.duration + lag] plus one sample of margin,
    ``lag = domain.length / u_bar``. It does not depend on ``time.dt``: runs
    at any step (and the engine's stages between steps) interpolate the same
    samples, so they see one and the same series. Kinds
    (``m = forcing.mean``, ``s = forcing.scale``):

    ``constant``
        ``u0(tau) = s m``.
    ``sinusoid``
        ``u0(tau) = s m (1 + amplitude sin(2 pi tau / period))``; ``u_bar = s m``.
    ``synthetic``
        ``u0 = s (m + sigma x(tau))``, ``sigma = intensity m`` (``intensity:
        auto`` is ``2.30 ustar_ratio``, Nezu & Nakagawa's near-bed
        ``u' / u*``: :func:`synthetic_intensity`), ``x`` a stationary
        unit-variance Gaussian process with integral time
        ``T = integral_time``, seeded by ``rng.stream(seed, "forcing")``.
        ``spectrum: vonkarman``: the von Karman spectrum
        ``S(f) = 4 sigma^2 T / (1 + 70.8 (f T)^2)^(5/6)`` [m2/s] of ``u0 / s``
        (a -5/3 inertial range above ``f ~ 1 / T``), drawn by spectral
        synthesis (:func:`von_karman_series`: a longer run is another
        realisation). ``spectrum: exponential`` (the default): a
        Gauss-Markov (Ornstein-Uhlenbeck) process sampled exactly by the
        AR(1) recursion of :func:`synthetic_series`, with autocorrelation
        ``rho(tau) = exp(-|tau| / T)`` (so ``integral_0^inf rho = T``);
        one-sided spectrum of ``u0 / s``
        ``S(f) = 4 sigma^2 T / (1 + (2 pi f T)^2)`` [m2/s] (integrates to
        ``sigma^2`` over f >= 0). The sampled series has the discrete AR(1)
        spectrum, which is this Lorentzian up to aliasing near the Nyquist
        frequency ``1 / (2 sample_dt)``. Velocities are not clipped: with a
        large intensity ``u0`` can be negative (flow reversal), as a Gaussian
        process allows. ``u_bar = s m`` (the nominal mean, not the sample mean).
        The realisation depends on the seed and on the sample grid only:
        changing ``time.dt`` leaves it as it is; changing
        ``forcing.sample_interval`` (or ``sample_dt``) gives a different
        realisation with the same statistics; changing ``time.duration`` or
        the domain length extends or shortens the same realisation (the
        exponential spectrum; the von Karman one draws another).
        ``Forcing.intensity`` is the intensity used.
    ``series``
        the samples ``series = (t, u)`` read from ``forcing.file`` by
        :func:`bedsim.io.forcing_files.read_series` (which
        :func:`bedsim.commands.run.load_forcing` calls): CSV (header row,
        comma separated, columns ``t`` or
        ``time`` [s] and ``u`` [m/s]) or NetCDF (variables ``time``, ``u``).
        Its first sample is forcing time 0. ``u_bar`` is the trapezoid time
        mean of the scaled series over all its samples, and must be > 0. The
        series is resampled linearly onto the grid; if the run needs forcing
        times beyond its end, ``wrap: true`` repeats it with period
        ``P = t_last - t_first + mean spacing`` (closing the loop linearly
        from the last sample to the first), otherwise it is an InputError.

    ``forcing.mean == 0`` (constant, sinusoid, synthetic) is still water:
    ``u == 0``, ``u_bar = lag = ustar = 0``.

    Raises
    ------
    InputError
        For an unreadable or malformed series, one too short for the run
        (without wrap), or one whose mean is not positive.
    """
    f = case.forcing
    kind = f.kind
    scale = float(f.scale)
    dt = float(f.sample_interval if sample_dt is None else sample_dt)
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"sample_dt must be a positive number, got {sample_dt!r}")
    length = float(case.domain.length)
    duration = float(case.time.duration)

    if kind == "series":
        file = str(f.file)
        if series is None:
            raise ValueError("a series forcing needs its samples: read the file with "
                             "bedsim.commands.run.load_forcing")
        ts, us = series
        us = us * scale
        span = ts[-1]
        u_bar = float(np.sum(0.5 * (us[1:] + us[:-1]) * np.diff(ts)) / span)  # trapezoid
        if not u_bar > 0:
            raise InputError(file, KEY, f"the time mean of u is {u_bar:.6g} m/s; it must be "
                             "> 0 (it is the advection speed)")
        lag = length / u_bar
        t_need = duration + lag
        n = _grid_size(t_need, dt)
        grid = np.arange(n) * dt
        if f.wrap:
            period = span * len(ts) / (len(ts) - 1)  # span + one mean spacing
            u = np.interp(np.mod(grid, period), np.append(ts, period), np.append(us, us[0]))
        else:
            if span < t_need * (1 - 1e-12):
                raise InputError(file, KEY, f"covers {span:.6g} s but the run needs "
                                 f"{t_need:.6g} s (duration + L/u_bar); set forcing.wrap: true "
                                 "or shorten time.duration")
            u = np.interp(grid, ts, us)
        return _finish(u, dt, u_bar, f, lag, kind)

    mean = float(f.mean)
    intensity = synthetic_intensity(f) if kind == "synthetic" else math.nan
    if mean == 0.0:  # still water
        n = _grid_size(duration, dt)
        return _finish(np.zeros(n), dt, 0.0, f, 0.0, kind, intensity)

    u_bar = scale * mean
    lag = length / u_bar
    n = _grid_size(duration + lag, dt)
    tau = np.arange(n) * dt
    if kind == "constant":
        u = np.full(n, u_bar)
    elif kind == "sinusoid":
        u = u_bar * (1.0 + f.amplitude * np.sin(2.0 * np.pi * tau / f.period))
    elif kind == "synthetic":
        draw = von_karman_series if f.spectrum == "vonkarman" else synthetic_series
        x = draw(n, dt, float(f.integral_time), _rng.stream(case.seed, "forcing"))
        u = scale * (mean + intensity * mean * x)
    else:  # the case schema forbids it
        raise ValueError(f"unknown forcing kind {kind!r}")
    return _finish(u, dt, u_bar, f, lag, kind, intensity)


def _finish(u, dt, u_bar, f, lag, kind, intensity=math.nan) -> Forcing:
    u = np.ascontiguousarray(u, dtype=np.float64)
    u.flags.writeable = False
    return Forcing(t0=0.0, dt=float(dt), u=u, u_bar=float(u_bar),
                   ustar=float(f.ustar_ratio) * float(u_bar), lag=float(lag), kind=kind,
                   intensity=float(intensity))
