"""Flow forcing: kinds, frozen-turbulence advection, the time origin, series
files, the synthetic series' statistics (Ornstein-Uhlenbeck and von Karman,
``intensity: auto``) and the compiled sampler."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, signal, special

from bedsim.commands.run import load_forcing as make_forcing
from bedsim.core import rng
from bedsim.core.forcing import (
    NEZU_NAKAGAWA_BED,
    VON_KARMAN_A,
    Forcing,
    sample,
    sample_at,
    von_karman_spectrum,
)
from bedsim.edge.case import case_from_text
from bedsim.edge.errors import InputError

L = 0.2  # domain length used throughout, m


def make_case(tmp_path, forcing, *, dt=1e-3, duration=1.0, seed=0, length=L):
    text = (f"seed: {seed}\n"
            f"domain: {{length: {length}, width: 0.05}}\n"
            "grains: {distribution: uniform, diameter: 0.005}\n"
            f"forcing: {forcing}\n"
            f"time: {{dt: {dt}, duration: {duration}, output_interval: {dt}}}\n")
    return case_from_text(text, base_dir=str(tmp_path))


def write_csv(path, t, u, header="t,u"):
    with open(path, "w") as fh:
        fh.write(header + "\n")
        for a, b in zip(t, u):
            fh.write(f"{float(a)!r},{float(b)!r}\n")
    return path


def write_nc(path, t, u):
    import netCDF4
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("time", len(t))
        ds.createVariable("time", "f8", ("time",))[:] = t
        ds.variables["time"].units = "s"
        ds.createVariable("u", "f8", ("time",))[:] = u
    return path


# --------------------------------------------------------------------------
# constant, sinusoid, advection, still water
# --------------------------------------------------------------------------

def test_constant(tmp_path):
    f = make_forcing(make_case(tmp_path, "{kind: constant, mean: 0.5, ustar_ratio: 0.2}"))
    assert isinstance(f, Forcing) and f.kind == "constant"
    assert f.u_bar == 0.5 and f.ustar == pytest.approx(0.1, rel=1e-15)
    assert f.lag == pytest.approx(L / 0.5, rel=1e-15)
    assert f.t0 == 0.0 and f.dt == 1e-3
    # covers forcing times [0, duration + lag] plus one sample of margin
    need = 1.0 + f.lag
    assert need + f.dt - 1e-12 <= f.t_end <= need + 2 * f.dt
    assert (f.u == 0.5).all()
    x, t = np.meshgrid(np.linspace(0, L, 7, endpoint=False), np.linspace(0, 1.0, 5))
    assert np.array_equal(f.at(x, t), np.full(x.shape, 0.5))
    assert f.at_inlet(0.3) == 0.5 and isinstance(f.at_inlet(0.3), float)
    with pytest.raises(ValueError):
        f.u[0] = 1.0  # the samples are read-only


def test_sample_dt_sets_the_grid(tmp_path):
    case = make_case(tmp_path, "{kind: constant, mean: 0.5}")
    f = make_forcing(case, sample_dt=0.01)
    assert f.dt == 0.01
    assert 1.4 + 0.01 - 1e-12 <= f.t_end <= 1.4 + 0.02 + 1e-12


SIN = "{kind: sinusoid, mean: 0.8, amplitude: 0.5, period: 1.0}"  # lag = 0.25 s = period / 4


def u0_sin(tau, mean=0.8, amp=0.5, period=1.0):
    return mean * (1 + amp * np.sin(2 * np.pi * tau / period))


def test_sinusoid_values_and_mean(tmp_path):
    f = make_forcing(make_case(tmp_path, SIN))
    assert f.u_bar == 0.8 and f.lag == pytest.approx(0.25, rel=1e-14)
    k = np.arange(len(f.u))
    np.testing.assert_allclose(f.u, u0_sin(k * f.dt), rtol=0, atol=1e-14)
    # between samples: linear interpolation, error <= max|u0''| dt^2 / 8
    tau = np.array([0.0, 0.1234, 0.25, 0.5004, 0.7777, 1.1111])
    bound = 0.8 * 0.5 * (2 * np.pi) ** 2 * f.dt**2 / 8 + 1e-14
    assert np.max(np.abs(f.sample(tau) - u0_sin(tau))) <= bound
    assert f.sample(0.25) == pytest.approx(0.8 * 1.5, abs=1e-14)  # a crest
    # run-time view at the inlet: forcing time t + lag
    t = np.array([0.0, 0.2, 0.61])
    assert np.max(np.abs(f.at_inlet(t) - u0_sin(t + 0.25))) <= bound
    # its time mean over whole periods is the mean velocity
    tt = np.linspace(0.0, 1.0, 20001)
    assert integrate.trapezoid(f.sample(tt), tt) == pytest.approx(f.u_bar, abs=1e-6)


def test_advection_frozen_turbulence_and_time_origin(tmp_path):
    f = make_forcing(make_case(tmp_path, SIN))
    g = np.random.default_rng(1)
    x = g.uniform(0, L, 200)
    t = g.uniform(0, 1.0, 200)
    # u(x, t) = u(0, t - x / u_bar)
    np.testing.assert_allclose(f.at(x, t), f.at(0.0, t - x / f.u_bar), rtol=0, atol=1e-12)
    # a crest seen at the inlet at t reaches x at t + x / u_bar
    np.testing.assert_allclose(f.at(x, t + x / f.u_bar), f.at_inlet(t), rtol=0, atol=1e-12)
    # the forcing is not uniform in x (so the checks above have content)
    assert np.ptp(f.at(x, 0.0)) > 0.1
    # time origin: at run time 0 the point x = L sees forcing time 0 and x = 0 sees lag
    assert f.at(L, 0.0) == pytest.approx(u0_sin(0.0), abs=1e-12)
    assert f.at(0.0, 0.0) == pytest.approx(u0_sin(0.25), abs=1e-12)  # = 1.2 m/s, the crest
    assert f.at(0.0, 0.0) == pytest.approx(1.2, abs=1e-12)


@pytest.mark.parametrize("forcing", [
    "{kind: constant, mean: 0.0}",
    "{kind: sinusoid, mean: 0.0, amplitude: 0.5, period: 0.3}",
    "{kind: synthetic, mean: 0.0, intensity: 0.3, integral_time: 0.05}",
])
def test_still_water(tmp_path, forcing):
    f = make_forcing(make_case(tmp_path, forcing))
    assert f.u_bar == 0.0 and f.lag == 0.0 and f.ustar == 0.0
    assert (f.u == 0.0).all()
    assert f.t_end >= 1.0 + f.dt - 1e-12  # still covers the run
    x = np.array([0.0, 0.05, 0.19])
    v = f.at(x, 0.5)
    assert v.shape == (3,) and np.array_equal(v, np.zeros(3))  # no NaN from x / 0
    assert sample_at(f.u, f.t0, f.dt, f.lag, f.u_bar, 0.0, 0.5) == 0.0


# --------------------------------------------------------------------------
# synthetic: Ornstein-Uhlenbeck statistics
# --------------------------------------------------------------------------

T_INT, MEAN, INTENSITY = 0.1, 0.6, 0.29
SIGMA = INTENSITY * MEAN
N_INT = 5000                 # record length in integral times
DT_SYN = T_INT / 20          # 20 samples per integral time -> 1e5 samples


def synthetic(tmp_path, seed=3, duration=N_INT * T_INT, sample_dt=DT_SYN, extra=""):
    case = make_case(tmp_path, f"{{kind: synthetic, mean: {MEAN}, intensity: {INTENSITY}, "
                               f"integral_time: {T_INT}{extra}}}", duration=duration, seed=seed)
    return make_forcing(case, sample_dt=sample_dt)


@pytest.fixture(scope="module")
def long_series(tmp_path_factory):
    f = synthetic(tmp_path_factory.mktemp("syn"))
    return f, np.array(f.u)


def test_synthetic_mean_and_std(long_series):
    f, u = long_series
    assert f.u_bar == MEAN and f.lag == pytest.approx(L / MEAN)
    t_rec = f.t_end
    # Correlated record of length t_rec >> T: Var(mean) = sigma^2 int rho / t_rec
    # = 2 sigma^2 T / t_rec, and Var(s^2) = 2 sigma^4 int rho^2 / t_rec = 2 sigma^4 T / t_rec,
    # so SE(s) = SE(s^2) / (2 sigma) = sigma sqrt(T / (2 t_rec)). Tolerance 4 SE.
    se_mean = SIGMA * math.sqrt(2 * T_INT / t_rec)    # 0.020 sigma
    se_std = SIGMA * math.sqrt(T_INT / (2 * t_rec))   # 0.010 sigma
    assert abs(u.mean() - MEAN) < 4 * se_mean
    assert abs(u.std() - SIGMA) < 4 * se_std
    # the tolerance is tight enough to catch a wrong variance (e.g. no sqrt(1 - a^2))
    assert 4 * se_std < 0.05 * SIGMA


def test_synthetic_integral_time(long_series):
    f, u = long_series
    x = u - u.mean()
    n = len(x)
    k = np.arange(1, round(T_INT / f.dt) + 1)  # lags up to T, where rho >= 1/e
    rho = np.array([np.dot(x[:n - j], x[j:]) for j in k]) / np.dot(x, x)
    tau = k * f.dt
    # least-squares fit of log rho = -tau / T through the origin
    t_fit = -np.sum(tau**2) / np.sum(tau * np.log(rho))
    # The AR(1) estimate of T has relative SE sqrt(2 T / t_rec) = 2 % here; 10 % is 5 SE.
    assert t_fit == pytest.approx(T_INT, rel=0.10)
    # the lag-one correlation is the AR(1) coefficient exp(-dt / T)
    assert rho[0] == pytest.approx(math.exp(-f.dt / T_INT), abs=4 * math.sqrt(2 * f.dt / f.t_end))


def test_synthetic_spectrum_is_lorentzian(long_series):
    f, u = long_series
    fr, p = signal.welch(u, fs=1 / f.dt, nperseg=2048)  # ~97 Hann segments, 50 % overlap

    def lorentz(T):
        return 4 * SIGMA**2 * T / (1 + (2 * np.pi * fr * T) ** 2)

    # Bands in f T: 0.05-0.15 (10 bins), 0.15-0.4 (25), 0.4-1 (62), below Nyquist/10 so
    # the sampled (AR(1)) spectrum differs from the Lorentzian by < 1 %. One Welch bin
    # has relative SE ~ 1/sqrt(97) = 0.10; a band of nb bins ~0.10 sqrt(1.5 / nb), i.e.
    # 4 % for the lowest band: tolerance 15 % per band (>= 3.5 SE), 6 % over 0.05-1.
    edges = np.array([0.05, 0.15, 0.4, 1.0]) / T_INT

    def band_ratios(T):
        return np.array([np.mean(p[(fr >= a) & (fr < b)] / lorentz(T)[(fr >= a) & (fr < b)])
                         for a, b in zip(edges[:-1], edges[1:])])

    r = band_ratios(T_INT)
    assert np.all(np.abs(r - 1) < 0.15), r
    whole = (fr >= edges[0]) & (fr < edges[-1])
    assert np.mean(p[whole] / lorentz(T_INT)[whole]) == pytest.approx(1.0, abs=0.06)
    # ... and the test can tell a different integral time apart
    for wrong in (0.5 * T_INT, 2 * T_INT):
        assert np.any(np.abs(band_ratios(wrong) - 1) > 0.15)


def test_synthetic_determinism(tmp_path):
    a = synthetic(tmp_path, seed=5, duration=2.0)
    b = synthetic(tmp_path, seed=5, duration=2.0)
    c = synthetic(tmp_path, seed=6, duration=2.0)
    assert np.array_equal(a.u, b.u)
    assert not np.allclose(a.u, c.u)
    # a longer run extends the same realisation
    d = synthetic(tmp_path, seed=5, duration=4.0)
    assert len(d.u) > len(a.u) and np.array_equal(d.u[:len(a.u)], a.u)
    # scale multiplies the same realisation
    e = synthetic(tmp_path, seed=5, duration=2.0, extra=", scale: 2.0")
    n = min(len(e.u), len(a.u))  # the lag, hence the length, differs
    np.testing.assert_allclose(e.u[:n], 2 * a.u[:n], rtol=1e-15)
    assert e.u_bar == 2 * MEAN


def test_synthetic_is_stationary_from_the_first_sample(tmp_path):
    # x_0 ~ N(0, 1): across seeds the first sample already has the full variance
    # (the long-record statistics above cannot see the start). 200 seeds: the
    # sample std has relative SE 1/sqrt(2 x 200) = 5 %; tolerance 20 % (4 SE).
    first = np.array([synthetic(tmp_path, seed=s, duration=0.01).u[0] for s in range(200)])
    assert np.std(first) == pytest.approx(SIGMA, rel=0.20)
    assert abs(np.mean(first) - MEAN) < 4 * SIGMA / math.sqrt(200)


def test_synthetic_negative_velocities_not_clipped(tmp_path):
    case = make_case(tmp_path, "{kind: synthetic, mean: 0.5, intensity: 1.5, integral_time: 0.05}",
                     duration=5.0)
    f = make_forcing(case)
    assert f.u.min() < 0  # P(u < 0) = Phi(-1/1.5) = 25 %
    assert np.mean(f.u < 0) == pytest.approx(0.25, abs=0.1)


# --------------------------------------------------------------------------
# series files
# --------------------------------------------------------------------------

T_FILE = 10.0 + 0.5 * np.arange(7)                        # 10 ... 13 s: spans 3 s
U_FILE = np.array([1.0, 1.4, 0.6, 1.2, 0.8, 1.1, 0.9])


def series_case(tmp_path, name, extra="", duration=1.0):
    return make_case(tmp_path, f"{{kind: series, file: {name}{extra}}}", duration=duration)


def trapezoid_mean(t, u):
    return integrate.trapezoid(u, t) / (t[-1] - t[0])


def test_series_csv(tmp_path):
    write_csv(tmp_path / "s.csv", T_FILE, U_FILE)
    f = make_forcing(series_case(tmp_path, "s.csv", ", ustar_ratio: 0.1"))
    assert f.kind == "series"
    u_bar = trapezoid_mean(T_FILE, U_FILE)
    assert f.u_bar == pytest.approx(u_bar, rel=1e-14)
    assert f.ustar == pytest.approx(0.1 * u_bar, rel=1e-14)
    assert f.lag == pytest.approx(L / u_bar, rel=1e-14)
    # the first sample is forcing time 0; samples at the knots, linear in between
    tau = T_FILE - T_FILE[0]
    np.testing.assert_allclose(f.sample(tau[:3]), U_FILE[:3], rtol=0, atol=1e-12)
    assert f.sample(0.25) == pytest.approx(0.5 * (U_FILE[0] + U_FILE[1]), abs=1e-12)
    assert f.sample(0.6) == pytest.approx(1.4 + 0.2 * (0.6 - 1.4), abs=1e-12)
    # origin: at run time 0, x = L sees the first sample, x = 0 the series at lag
    assert f.at(L, 0.0) == pytest.approx(U_FILE[0], abs=1e-12)
    assert f.at_inlet(0.0) == pytest.approx(np.interp(f.lag, tau, U_FILE), abs=1e-12)


def test_series_csv_header_variants_and_netcdf(tmp_path):
    write_csv(tmp_path / "a.csv", T_FILE, U_FILE)
    with open(tmp_path / "b.csv", "w") as fh:  # 'time', spaces, an extra column, a blank line
        fh.write(" time , u , note\n")
        for a, b in zip(T_FILE, U_FILE):
            fh.write(f" {a} , {b} , probe\n")
        fh.write("\n")
    write_nc(tmp_path / "c.nc", T_FILE, U_FILE)
    fa, fb, fc = (make_forcing(series_case(tmp_path, n)) for n in ("a.csv", "b.csv", "c.nc"))
    assert np.array_equal(fa.u, fb.u) and np.array_equal(fa.u, fc.u)
    assert fa.u_bar == fb.u_bar == fc.u_bar


def test_series_resampling_onto_coarser_grid(tmp_path):
    t = np.linspace(0.0, 3.0, 301)                         # 0.01 s spacing
    u = 1.0 + 0.3 * np.sin(2 * np.pi * t / 0.7)
    write_csv(tmp_path / "fine.csv", t, u)
    case = series_case(tmp_path, "fine.csv")
    f = make_forcing(case, sample_dt=0.025)
    grid = np.arange(len(f.u)) * f.dt
    np.testing.assert_allclose(f.u, np.interp(grid, t, u), rtol=0, atol=1e-14)
    assert f.u_bar == pytest.approx(trapezoid_mean(t, u), rel=1e-13)


def test_series_wrap_and_coverage_error(tmp_path):
    t = np.array([0.0, 0.2, 0.4, 0.6])                     # covers 0.6 s, period 0.8 s
    u = np.array([1.0, 1.5, 0.5, 1.2])
    path = write_csv(tmp_path / "short.csv", t, u)
    # without wrap: the run needs duration + L / u_bar > 0.6 s
    with pytest.raises(InputError) as err:
        make_forcing(series_case(tmp_path, "short.csv"))
    e = err.value
    assert e.file == str(path) and e.key == "forcing.file"
    need = 1.0 + L / trapezoid_mean(t, u)
    msg = str(e)
    assert str(path) in msg and "forcing.file" in msg
    assert "covers 0.6 s" in msg and f"needs {need:.6g} s" in msg and "forcing.wrap" in msg
    # with wrap: periodic with period 0.8, closing the loop 1.2 -> 1.0 over (0.6, 0.8)
    f = make_forcing(series_case(tmp_path, "short.csv", ", wrap: true"))
    assert f.t_end >= need
    tau = np.linspace(0.8, need, 50)
    np.testing.assert_allclose(f.sample(tau), f.sample(tau - 0.8), rtol=0, atol=1e-12)
    assert f.sample(0.7) == pytest.approx(1.1, abs=1e-12)
    assert f.sample(0.8) == pytest.approx(1.0, abs=1e-12)
    assert f.sample(1.0) == pytest.approx(1.5, abs=1e-12)
    # a series that covers the run is accepted without wrap
    write_csv(tmp_path / "long.csv", np.linspace(0, need + 0.01, 30), np.ones(30))
    assert make_forcing(series_case(tmp_path, "long.csv")).u_bar == pytest.approx(1.0)


@pytest.mark.parametrize("t, u, reason", [
    ([0.0, 1.0, 1.0, 2.0], [1, 1, 1, 1], "strictly increasing"),
    ([0.0, 2.0, 1.0, 3.0], [1, 1, 1, 1], "strictly increasing"),
    ([0.0], [1.0], "at least 2 samples"),
    ([0.0, 1.0, 2.0], [1.0, float("nan"), 1.0], "not finite"),
    ([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], "must be > 0"),
    ([0.0, 1.0, 2.0], [-1.0, -0.5, 0.0], "must be > 0"),
])
@pytest.mark.parametrize("fmt", ["csv", "nc"])
def test_malformed_series(tmp_path, t, u, reason, fmt):
    path = tmp_path / f"bad.{fmt}"
    (write_csv if fmt == "csv" else write_nc)(path, np.array(t, float), np.array(u, float))
    with pytest.raises(InputError) as err:
        make_forcing(series_case(tmp_path, path.name, ", wrap: true"))
    assert err.value.file == str(path) and err.value.key == "forcing.file"
    assert reason in err.value.message


@pytest.mark.parametrize("content, reason", [
    ("x,u\n0,1\n1,1\n", "header row"),
    ("t,u\n0,1\n1,fast\n", "data row 2"),
    ("t,u\n", "at least 2 samples"),
    ("", "is empty"),
])
def test_malformed_csv(tmp_path, content, reason):
    (tmp_path / "bad.csv").write_text(content)
    with pytest.raises(InputError) as err:
        make_forcing(series_case(tmp_path, "bad.csv"))
    assert err.value.key == "forcing.file" and reason in err.value.message


def test_netcdf_without_u(tmp_path):
    import netCDF4
    with netCDF4.Dataset(tmp_path / "v.nc", "w") as ds:
        ds.createDimension("time", 3)
        ds.createVariable("time", "f8", ("time",))[:] = [0, 1, 2]
        ds.createVariable("speed", "f8", ("time",))[:] = [1, 1, 1]
    with pytest.raises(InputError, match="variables time and u"):
        make_forcing(series_case(tmp_path, "v.nc"))


# --------------------------------------------------------------------------
# scale, compiled sampler
# --------------------------------------------------------------------------

def test_scale_multiplies_velocities_and_ustar(tmp_path):
    base = make_forcing(make_case(tmp_path, SIN))
    big = make_forcing(make_case(tmp_path, SIN[:-1] + ", scale: 2.5}"))
    n = len(big.u)  # shorter: the lag is shorter
    assert n < len(base.u)
    np.testing.assert_allclose(big.u, 2.5 * base.u[:n], rtol=1e-14)
    assert big.u_bar == pytest.approx(2.5 * 0.8) and big.ustar == pytest.approx(2.5 * base.ustar)
    assert big.lag == pytest.approx(base.lag / 2.5)
    write_csv(tmp_path / "s.csv", T_FILE, U_FILE)
    s1 = make_forcing(series_case(tmp_path, "s.csv"))
    s2 = make_forcing(series_case(tmp_path, "s.csv", ", scale: 2.0"))
    assert s2.u_bar == pytest.approx(2 * s1.u_bar, rel=1e-14)
    assert s2.ustar == pytest.approx(2 * s1.ustar, rel=1e-14)
    np.testing.assert_allclose(s2.sample([0.0, 0.5, 1.0]), 2 * U_FILE[:3], atol=1e-12)


def test_compiled_sample_agrees_with_at(tmp_path):
    f = synthetic(tmp_path, duration=2.0, sample_dt=1e-3)
    g = np.random.default_rng(2)
    x = g.uniform(0, L, 300)
    t = g.uniform(0, 2.0, 300)
    ref = f.at(x, t)
    got = np.array([sample(f.u, f.t0, f.dt, ti + f.lag - xi / f.u_bar) for xi, ti in zip(x, t)])
    assert np.array_equal(got, ref)  # same arithmetic, bit for bit
    got2 = np.array([sample_at(f.u, f.t0, f.dt, f.lag, f.u_bar, xi, ti) for xi, ti in zip(x, t)])
    assert np.array_equal(got2, ref)
    # it interpolates (not nearest sample) and clamps at the ends
    mid = sample(f.u, f.t0, f.dt, 10.5 * f.dt)
    assert mid == pytest.approx(0.5 * (f.u[10] + f.u[11]), abs=1e-15)
    assert sample(f.u, f.t0, f.dt, -1.0) == f.u[0] == f.sample(-1.0)
    assert sample(f.u, f.t0, f.dt, f.t_end + 1.0) == f.u[-1] == f.sample(f.t_end + 1.0)
    assert math.isnan(sample(f.u, f.t0, f.dt, float("nan")))


# --------------------------------------------------------------------------
# One series for every time step (forcing.sample_interval)
# --------------------------------------------------------------------------

SYN = "{kind: synthetic, mean: 0.7, intensity: 0.29, integral_time: 0.1}"


def test_the_synthetic_series_does_not_depend_on_the_time_step(tmp_path):
    # the same seed at 2 ms, 1 ms, 0.5 ms and 0.1 ms: one realisation, sampled
    # on the forcing's own 1 ms grid, so u(x, t) agrees bit for bit anywhere
    fs = [make_forcing(make_case(tmp_path, SYN, dt=dt, seed=5)) for dt in (2e-3, 1e-3, 5e-4, 1e-4)]
    assert all(f.dt == 1e-3 for f in fs)
    rng = np.random.default_rng(0)
    x = rng.uniform(0.0, L, 500)
    t = rng.uniform(0.0, 1.0, 500)
    ref = fs[0].at(x, t)
    for f in fs[1:]:
        assert np.array_equal(f.u, fs[0].u)
        assert np.array_equal(f.at(x, t), ref)
    # and the compiled sampler the engine uses reads the same values
    f = fs[-1]
    got = np.array([sample_at(f.u, f.t0, f.dt, f.lag, f.u_bar, xi, ti) for xi, ti in zip(x, t)])
    assert np.array_equal(got, ref)
    # it is a real turbulent series, not a constant: the check above could fail
    assert np.std(ref) > 0.1 * 0.29 * 0.7


def test_the_sample_interval_key_sets_the_grid_and_the_realisation(tmp_path):
    a = make_forcing(make_case(tmp_path, SYN[:-1] + ", sample_interval: 0.0005}", seed=5))
    b = make_forcing(make_case(tmp_path, SYN, seed=5))
    assert a.dt == 5e-4 and b.dt == 1e-3
    # another grid draws another realisation with the same statistics
    tau = np.arange(0.0, 1.0, 1e-3)
    assert not np.allclose(a.sample(tau), b.sample(tau), atol=1e-3)
    for f in (a, b):
        assert abs(np.std(f.u) / (0.29 * 0.7) - 1) < 0.5  # about 12 integral times long


def test_a_series_file_is_resampled_onto_the_same_grid_at_every_step(tmp_path):
    t = np.linspace(0.0, 3.0, 61)                          # 0.05 s spacing
    u = 1.0 + 0.3 * np.sin(2 * np.pi * t / 0.7)
    write_csv(tmp_path / "s.csv", t, u)
    fs = [make_forcing(make_case(tmp_path, "{kind: series, file: s.csv}", dt=dt))
          for dt in (2e-3, 1e-4)]
    assert fs[0].dt == fs[1].dt == 1e-3
    assert np.array_equal(fs[0].u, fs[1].u)


@pytest.mark.parametrize("bad", ["0", "-1e-3", "fast"])
def test_a_bad_sample_interval_names_the_key(tmp_path, bad):
    with pytest.raises(InputError, match="forcing.sample_interval"):
        make_case(tmp_path, SYN[:-1] + f", sample_interval: {bad}}}")


# --------------------------------------------------------------------------
# forcing.intensity: auto (Nezu & Nakagawa 1993 at the bed)
# --------------------------------------------------------------------------

SYN_AUTO = "{kind: synthetic, mean: 0.7, intensity: auto, integral_time: 0.1"


@pytest.mark.parametrize("extra, ratio", [("", 0.17), (", ustar_ratio: 0.1", 0.1),
                                          (", ustar_ratio: 0.25, scale: 2.0", 0.25)])
def test_intensity_auto_is_2_30_times_the_ustar_ratio(tmp_path, extra, ratio):
    f = make_forcing(make_case(tmp_path, SYN_AUTO + extra + "}"))
    assert NEZU_NAKAGAWA_BED == 2.30
    assert f.intensity == 2.30 * ratio  # u'/u* = 2.30 at z/h -> 0, u* = ratio u_bar
    assert f.ustar == pytest.approx(ratio * f.u_bar, rel=1e-15)
    if not extra:
        assert f.intensity == pytest.approx(0.391, rel=1e-12)  # the default ratio 0.17
    # auto changes nothing but the intensity: the same series as the number it resolves to
    g = make_forcing(make_case(tmp_path, SYN_AUTO.replace("auto", repr(2.30 * ratio))
                               + extra + "}"))
    assert np.array_equal(f.u, g.u) and g.intensity == f.intensity


def test_the_intensity_used_is_recorded(tmp_path):
    # a number is used as given, the other kinds have none (NaN), still water keeps it
    assert make_forcing(make_case(tmp_path, SYN)).intensity == 0.29
    for kind in ("{kind: constant, mean: 0.5}", SIN):
        assert math.isnan(make_forcing(make_case(tmp_path, kind)).intensity)
    still = "{kind: synthetic, mean: 0.0, intensity: auto}"
    assert make_forcing(make_case(tmp_path, still)).intensity == 2.30 * 0.17


def test_the_run_file_states_the_intensity_used(tmp_path):
    import netCDF4

    from bedsim.commands.run import execute

    text = ("domain: {length: 0.06, width: 0.04}\n"
            "scene: {particles: [{x: 0.03, y: 0.02, z: 0.0025, diameter: 0.005, fixed: true}]}\n"
            "forcing: {kind: synthetic, mean: 0.5, intensity: auto, ustar_ratio: 0.2}\n"
            "time: {dt: 1.0e-3, duration: 0.002, output_interval: 1.0e-3}\n")
    execute(case_from_text(text, base_dir=str(tmp_path)), str(tmp_path / "r.nc"))
    with netCDF4.Dataset(tmp_path / "r.nc") as ds:
        assert float(ds.getncattr("forcing_intensity")) == 2.30 * 0.2
        assert float(ds.getncattr("u_star")) == pytest.approx(0.2 * 0.5, rel=1e-15)
        assert "intensity: auto" in ds.getncattr("config")  # the case keeps the word


def test_intensity_auto_sets_the_sample_std(tmp_path):
    # The Ornstein-Uhlenbeck record of test_synthetic_mean_and_std (5000 integral
    # times) with auto: std / mean = 0.391 within 4 SE, SE(s) = sigma sqrt(T / (2 t_rec))
    # = 1 % of sigma; the paper's 0.29 would be 26 % off.
    case = make_case(tmp_path, f"{{kind: synthetic, mean: {MEAN}, intensity: auto, "
                               f"integral_time: {T_INT}}}", duration=N_INT * T_INT, seed=3)
    f = make_forcing(case, sample_dt=DT_SYN)
    sigma = 2.30 * 0.17 * MEAN
    se_std = sigma * math.sqrt(T_INT / (2 * f.t_end))
    assert abs(np.std(f.u) - sigma) < 4 * se_std
    assert abs(np.std(f.u) - INTENSITY * MEAN) > 20 * se_std


@pytest.mark.parametrize("bad", ["fast", -1, "-0.1", "Auto", "true", "[0.3]"])
def test_a_bad_intensity_names_the_key(tmp_path, bad):
    with pytest.raises(InputError) as err:
        make_case(tmp_path, SYN[:-1].replace("intensity: 0.29", f"intensity: {bad}") + "}")
    assert err.value.key == "forcing.intensity"
    assert "forcing.intensity" in str(err.value) and "auto" in err.value.message
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("forcing, key", [
    ("{kind: constant, mean: 0.5, intensity: auto}", "forcing.intensity"),
    ("{kind: sinusoid, mean: 0.5, spectrum: vonkarman}", "forcing.spectrum"),
    ("{kind: series, file: s.csv, spectrum: exponential}", "forcing.spectrum"),
    ("{kind: series, file: s.csv, intensity: auto}", "forcing.intensity"),
    ("{kind: synthetic, mean: 0.5, spectrum: kolmogorov}", "forcing.spectrum"),
])
def test_intensity_and_spectrum_belong_to_the_synthetic_kind(tmp_path, forcing, key):
    write_csv(tmp_path / "s.csv", T_FILE, U_FILE)
    with pytest.raises(InputError) as err:
        make_case(tmp_path, forcing)
    assert err.value.key == key


def test_series_files_are_unchanged_by_the_synthetic_keys(tmp_path):
    write_csv(tmp_path / "s.csv", T_FILE, U_FILE)
    case = series_case(tmp_path, "s.csv")
    assert case.forcing.intensity is None and case.forcing.spectrum is None
    f = make_forcing(case)
    assert math.isnan(f.intensity)
    np.testing.assert_allclose(f.sample(T_FILE[:3] - T_FILE[0]), U_FILE[:3], atol=1e-12)


@pytest.mark.parametrize("forcing", [SYN_AUTO + "}", SYN_AUTO + ", spectrum: vonkarman}",
                                     SYN[:-1] + ", spectrum: exponential}"])
def test_the_case_round_trips_auto_and_the_spectrum(tmp_path, forcing):
    case = make_case(tmp_path, forcing)
    again = case_from_text(case.to_yaml())
    assert again == case and again.to_yaml() == case.to_yaml()
    assert (case.forcing.intensity == "auto") == ("auto" in forcing)
    assert case.forcing.spectrum == ("vonkarman" if "vonkarman" in forcing else "exponential")


# --------------------------------------------------------------------------
# forcing.spectrum: exponential (the default) is the series it always was
# --------------------------------------------------------------------------

def test_the_exponential_default_is_bit_identical(tmp_path):
    default = make_forcing(make_case(tmp_path, SYN, duration=2.0, seed=4))
    named = make_forcing(make_case(tmp_path, SYN[:-1] + ", spectrum: exponential}",
                                   duration=2.0, seed=4))
    assert np.array_equal(default.u, named.u)
    # the code path before forcing.spectrum existed, written out: x_0 = z_0,
    # x_k = sqrt(1 - a^2) z_k + a x_{k-1}, a = exp(-dt / T), u = s (m + i m x)
    n, a = len(default.u), math.exp(-1e-3 / 0.1)
    z = rng.stream(4, "forcing").standard_normal(n)
    c = math.sqrt(1 - a * a) * z
    x = np.empty(n)
    x[0] = z[0]
    for k in range(1, n):
        x[k] = c[k] + a * x[k - 1]
    assert np.array_equal(default.u, 1.0 * (0.7 + 0.29 * 0.7 * x))


def test_the_shipped_synthetic_case_keeps_its_series():
    # configs/paper_mixed.yaml (seed 1): samples of the series recorded before
    # forcing.spectrum and intensity: auto existed (tests/test_golden.py runs it)
    from pathlib import Path

    from bedsim.edge.case import load_case

    case = load_case(Path(__file__).resolve().parent.parent / "configs" / "paper_mixed.yaml")
    f = make_forcing(case)
    assert len(f.u) == 5288 and f.intensity == 0.29
    np.testing.assert_allclose(f.u[[0, 1, 1000, 5287]],
                               [0.9928042857729216, 0.9644641991345527, 0.7508979589658261,
                                0.45807973128359314], rtol=1e-12)


# --------------------------------------------------------------------------
# forcing.spectrum: vonkarman
# --------------------------------------------------------------------------

def test_the_von_karman_constant_makes_a_unit_variance_spectrum():
    T = 0.1
    assert VON_KARMAN_A == 70.8
    assert von_karman_spectrum(0.0, T) == pytest.approx(4 * T, rel=1e-15)  # integral time T
    area, err = integrate.quad(lambda f: von_karman_spectrum(f, T), 0, math.inf, limit=200)
    assert err < 1e-8
    assert area == pytest.approx(1.0, abs=2e-4)  # 0.99986
    # closed form: int_0^inf 4 T (1 + a (f T)^2)^(-5/6) df = 2 sqrt(pi) G(1/3) / (G(5/6) sqrt(a)),
    # so a = (2 sqrt(pi) G(1/3) / G(5/6))^2 = 70.780 gives exactly 1; 70.8 is it rounded
    exact = (2 * math.sqrt(math.pi) * special.gamma(1 / 3) / special.gamma(5 / 6)) ** 2
    assert exact == pytest.approx(70.78, abs=5e-3) and round(exact, 1) == VON_KARMAN_A
    # a constant 1 % off would miss the integral by 0.5 %, which the check above sees
    area_off, _ = integrate.quad(lambda f: 4 * T / (1 + 1.01 * exact * (f * T) ** 2) ** (5 / 6),
                                 0, math.inf, limit=200)
    assert abs(area_off - 1) > 2e-3
    # and the inertial range: d ln S / d ln f -> -5/3 above f ~ 1 / T
    f = np.array([10.0, 20.0]) / T
    slope = np.diff(np.log(von_karman_spectrum(f, T))) / np.diff(np.log(f))
    assert slope[0] == pytest.approx(-5 / 3, abs=1e-3)


def rho_von_karman(tau, T):
    """Autocorrelation of the von Karman spectrum (its cosine transform):
    ``2^(2/3) / Gamma(1/3) s^(1/3) K_(1/3)(s)``, ``s = 2 pi |tau| / (sqrt(70.8) T)``."""
    s = 2 * np.pi * np.abs(np.asarray(tau, dtype=float)) / (math.sqrt(VON_KARMAN_A) * T)
    out = np.ones_like(s)
    pos = s > 0
    out[pos] = 2 ** (2 / 3) / special.gamma(1 / 3) * s[pos] ** (1 / 3) * special.kv(1 / 3, s[pos])
    return out


VK_T = 0.1                  # integral time, s
VK_DT = VK_T / 200          # 0.5 ms: the inertial range 5/T..1/(10 dt) spans 50-200 Hz
VK_N_INT = 6000             # record length in integral times -> 1.2e6 samples


@pytest.fixture(scope="module")
def von_karman(tmp_path_factory):
    case = make_case(tmp_path_factory.mktemp("vk"),
                     f"{{kind: synthetic, mean: {MEAN}, intensity: {INTENSITY}, "
                     f"integral_time: {VK_T}, spectrum: vonkarman, sample_interval: {VK_DT}}}",
                     duration=VK_N_INT * VK_T, seed=3)
    f = make_forcing(case)
    x = (np.array(f.u) - f.u_bar) / (INTENSITY * f.u_bar)  # the unit-variance series
    return f, x


def test_von_karman_mean_and_unit_variance(von_karman):
    f, x = von_karman
    assert f.dt == VK_DT and f.u_bar == MEAN and f.intensity == INTENSITY
    t_rec = f.t_end
    # Var(mean) = S(0) / (2 t_rec) = 2 T / t_rec; Var(s^2) = 2 int rho^2 / t_rec with
    # int_-inf^inf rho^2 = (1/2) int_0^inf S^2 df = 0.866 T here (T for the OU process),
    # so SE(s) = sqrt(0.866 T / (2 t_rec)) = 0.85 %. Tolerance 4 SE.
    int_rho2 = 0.5 * integrate.quad(lambda fr: von_karman_spectrum(fr, VK_T) ** 2, 0,
                                    math.inf, limit=200)[0]
    assert int_rho2 == pytest.approx(0.866 * VK_T, rel=1e-3)
    se_mean = math.sqrt(2 * VK_T / t_rec)
    se_std = math.sqrt(int_rho2 / (2 * t_rec))
    assert abs(x.mean()) < 4 * se_mean
    assert abs(x.std() - 1) < 4 * se_std
    assert 4 * se_std < 0.05  # tight enough to see a variance 10 % off


def test_von_karman_integral_time_and_autocorrelation(von_karman):
    f, x = von_karman
    n = len(x)
    xc = x - x.mean()
    spec = np.fft.rfft(xc, 2 * n)  # zero-padded: the linear, not the circular, correlation
    r = np.fft.irfft(np.abs(spec) ** 2)[:round(20 * VK_T / f.dt)]
    rho = r / r[0]
    zero = int(np.argmax(rho <= 0))
    assert zero > 0
    t_int = integrate.trapezoid(rho[:zero + 1], dx=f.dt)
    # The integral to the first zero (here at 4-10 T) has a relative SE of about
    # sqrt(2 tau_zero / t_rec) ~ 5 % (seeds 0-7 gave 0.90-1.05 T), and the normalisation
    # of the variance above Nyquist raises it by 0.8 %: tolerance 15 %, 3 SE.
    assert t_int == pytest.approx(VK_T, rel=0.15)
    # Its shape is von Karman's, s^(1/3) K_1/3(s), not exp(-tau / T): the sample
    # autocorrelation has SE ~ sqrt(0.87 T / t_rec) = 1.2 % per lag.
    k = np.arange(1, round(2 * VK_T / f.dt) + 1)
    tau = k * f.dt
    assert np.max(np.abs(rho[k] - rho_von_karman(tau, VK_T))) < 0.04
    assert np.max(np.abs(rho[k] - np.exp(-tau / VK_T))) > 0.06


def test_von_karman_welch_spectrum_and_inertial_range(von_karman, tmp_path):
    f, x = von_karman
    fr, p = signal.welch(x, fs=1 / f.dt, nperseg=8192)  # ~290 Hann segments, 50 % overlap

    def ratios(T):
        return np.array([np.mean(p[sel] / von_karman_spectrum(fr[sel], T))
                         for sel in ((fr >= a / VK_T) & (fr < b / VK_T)
                                     for a, b in zip(edges[:-1], edges[1:]))])

    # Bands in f T up to 1 / (10 dt) = 20 / T, five times below Nyquist. One Welch bin
    # has relative SE ~ 1/sqrt(0.95 x 290) = 6 %; a band of nb bins ~6 % sqrt(1.5 / nb):
    # 4 bins in the lowest band (3.7 %: tolerance 15 %), 16 or more in the others
    # (<= 1.8 %: tolerance 8 %). The spectrum on the grid is S / (1 - eps), eps = 0.8 %
    # the variance above Nyquist (forcing.von_karman_series), well inside both.
    edges = np.array([0.02, 0.1, 0.5, 2.0, 5.0, 20.0])
    r = ratios(VK_T)
    assert abs(r[0] - 1) < 0.15, r
    assert np.all(np.abs(r[1:] - 1) < 0.08), r
    # ... and the test can tell another integral time apart
    for wrong in (0.5 * VK_T, 2 * VK_T):
        assert np.any(np.abs(ratios(wrong) - 1) > 0.15)
    # -5/3 inertial range: log-log fit between 5 / T and 1 / (10 dt) (615 bins; the slope's
    # SE is ~0.01 and the formula's own local slope there is -1.666 to -1.667)
    sel = (fr >= 5 / VK_T) & (fr <= 1 / (10 * f.dt))
    slope = np.polyfit(np.log(fr[sel]), np.log(p[sel]), 1)[0]
    assert slope == pytest.approx(-5 / 3, abs=0.15)
    # the Ornstein-Uhlenbeck series of the same T falls as f^-2 there
    ou = make_forcing(make_case(
        tmp_path, f"{{kind: synthetic, mean: {MEAN}, intensity: {INTENSITY}, "
                  f"integral_time: {VK_T}, sample_interval: {VK_DT}}}", duration=600 * VK_T))
    fo, po = signal.welch(ou.u, fs=1 / ou.dt, nperseg=8192)
    so = (fo >= 5 / VK_T) & (fo <= 1 / (10 * ou.dt))
    assert np.polyfit(np.log(fo[so]), np.log(po[so]), 1)[0] < -5 / 3 - 0.2


VK = "{kind: synthetic, mean: 0.7, intensity: 0.29, integral_time: 0.1, spectrum: vonkarman}"


def test_von_karman_determinism_and_seeds(tmp_path):
    a = make_forcing(make_case(tmp_path, VK, duration=2.0, seed=5))
    b = make_forcing(make_case(tmp_path, VK, duration=2.0, seed=5))
    c = make_forcing(make_case(tmp_path, VK, duration=2.0, seed=6))
    e = make_forcing(make_case(tmp_path, VK.replace("vonkarman", "exponential"), duration=2.0,
                               seed=5))
    assert np.array_equal(a.u, b.u)
    assert not np.allclose(a.u, c.u)
    assert not np.allclose(a.u, e.u)  # the same stream, another series
    # a much longer run is drawn on a longer grid: another realisation, not an extension
    d = make_forcing(make_case(tmp_path, VK, duration=40.0, seed=5))
    assert len(d.u) > len(a.u) and not np.allclose(d.u[:len(a.u)], a.u)
    # ... with the same mean and intensity
    assert d.u_bar == a.u_bar == 0.7 and abs(np.std(d.u) / (0.29 * 0.7) - 1) < 0.25


def test_the_von_karman_series_does_not_depend_on_the_time_step(tmp_path):
    fs = [make_forcing(make_case(tmp_path, VK, dt=dt, seed=5)) for dt in (2e-3, 1e-4)]
    assert fs[0].dt == fs[1].dt == 1e-3
    assert np.array_equal(fs[0].u, fs[1].u)
    g = np.random.default_rng(0)
    x = g.uniform(0.0, L, 300)
    t = g.uniform(0.0, 1.0, 300)
    ref = fs[0].at(x, t)
    assert np.array_equal(fs[1].at(x, t), ref)
    f = fs[1]
    got = np.array([sample_at(f.u, f.t0, f.dt, f.lag, f.u_bar, xi, ti) for xi, ti in zip(x, t)])
    assert np.array_equal(got, ref)
    assert np.std(ref) > 0.1 * 0.29 * 0.7  # a turbulent series, so the checks have content
