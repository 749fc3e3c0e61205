"""bedsim.analysis: statistics on hand-made arrays, the summary table and
figures of hand-made files with known numbers, bad inputs, and two real
runs made by the CLI.

Expected numbers are recomputed here in plain Python (loops, math.fsum,
statistics) from the values written, not with the analysis code's numpy
calls.
"""

from __future__ import annotations

import csv
import math
import os
import statistics
import subprocess
import sys
import textwrap
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import yaml

from bedsim.analysis.summary import (
    COLUMNS,
    analysis_frame,
    analyze,
    binned_quartiles,
    format_table,
    load_run,
    load_tilt,
    peak_lag,
    run_row,
    top_grains,
)
from bedsim.edge.errors import InputError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

# --------------------------------------------------------------------------
# Hand-made files: 20 grains, frames every 0.01 s for 0.4 s, flux bins 0.02 s.
# The grains stand in ten columns of two, 1 cm apart (more than a diameter):
# grains 10-19 on top of grains 0-9 until 0.2 s, below them from then on.

N = 20
N_FIXED = 4
D50 = 0.006
DIAMETER = [0.004 + 0.0002 * i for i in range(N)]          # D/D50 from 0.667 to 1.3
FRAME_TIMES = [0.01 * k for k in range(41)]
BIN_ENDS = [0.02 * (j + 1) for j in range(20)]
BIN_CENTRES = [0.02 * j + 0.01 for j in range(20)]
PHI_SCALE = 2.0e-5                                          # ((s-1) g D50^3)^(1/2), m2/s
PERIOD = 0.2
LENGTH, WIDTH = 0.1, 0.05                                   # the periodic box [m]
SWAP_TIME = 0.2                                             # the columns turn over [s]


def _position(k, p):
    """Centre (x, y, z) [m] of grain p at frame k."""
    upper = (p >= 10) == (FRAME_TIMES[k] < SWAP_TIME - 1e-9)
    return 0.01 * (p % 10) + 0.005, 0.025, 0.015 if upper else 0.005


def _top_at(t):
    """The grains on top at time t [s]: by construction, one per column."""
    return [p for p in range(N) if (p >= 10) == (t < SWAP_TIME - 1e-9)]


def _state(k, p):
    """A known mix of moving (1-3) and resting (4, 5) states."""
    return 5 if p < N_FIXED else 1 + (k + p) % 5


def _hiding(p):
    return math.nan if p == 7 else 0.1 + 0.04 * p


def write_run(path, *, name, kind, amplitude, lag, tau_star, zero_flux=False, drop=()):
    """A run file in bedsim's layout; returns the values written."""
    mean = 0.8
    if kind == "sinusoid":
        u = [mean * (1 + amplitude * math.sin(2 * math.pi * t / PERIOD)) for t in FRAME_TIMES]
        forcing = {"kind": "sinusoid", "mean": mean, "amplitude": amplitude, "period": PERIOD}
    else:
        u = [mean] * len(FRAME_TIMES)
        forcing = {"kind": "constant", "mean": mean}
    if zero_flux:
        flux = [0.0] * len(BIN_CENTRES)
    else:
        flux = [3e-6 * (1 + 0.5 * math.sin(2 * math.pi * (t - lag) / PERIOD)) for t in BIN_CENTRES]
    phi = [q / PHI_SCALE for q in flux]
    state = [[_state(k, p) for p in range(N)] for k in range(len(FRAME_TIMES))]
    fixed = [1 if p < N_FIXED else 0 for p in range(N)]
    hiding = [_hiding(p) for p in range(N)]
    values = dict(u=u, flux=flux, phi=phi, state=state, fixed=fixed, hiding=hiding,
                  tau_star=tau_star, phi_attr=math.fsum(flux) / len(flux) / PHI_SCALE)
    with netCDF4.Dataset(path, "w", format="NETCDF4") as ds:
        ds.createDimension("time", None)
        ds.createDimension("particle", N)
        ds.createDimension("flux_time", None)
        attrs = {"name": name, "d50": D50, "d50_number": D50, "tau_star": tau_star,
                 "phi_s_mean": values["phi_attr"], "u_bar": mean, "u_star": 0.17 * mean,
                 "seed": 1, "bedsim_version": "test", "title": f"bedsim run '{name}'",
                 "Conventions": "CF-1.10", "domain_length": LENGTH, "domain_width": WIDTH,
                 "config": yaml.safe_dump({"name": name, "forcing": forcing})}
        for key, value in attrs.items():
            if key not in drop:
                ds.setncattr(key, value)
        frame_vars = {
            "time": (("time",), "f8", FRAME_TIMES),
            "u_forcing": (("time",), "f8", u),
            "state": (("time", "particle"), "i1", state),
            **{v: (("time", "particle"), "f8",
                   [[_position(k, p)[a] for p in range(N)] for k in range(len(FRAME_TIMES))])
               for a, v in enumerate("xyz")},
            "diameter": (("particle",), "f8", DIAMETER),
            "fixed": (("particle",), "i1", fixed),
            "hiding": (("particle",), "f8", hiding),
            "flux_time": (("flux_time",), "f8", BIN_ENDS),
            "flux": (("flux_time",), "f8", flux),
            "phi_s": (("flux_time",), "f8", phi),
        }
        for var, (dims, dtype, data) in frame_vars.items():
            if var not in drop:
                ds.createVariable(var, dtype, dims)[:] = np.array(data)
    return values


def pocket(p, which):
    """Pocket angle [degree] of grain p; NaN for fixed and buried grains."""
    if p < N_FIXED or p in (10, 15):
        return math.nan
    return 20.0 + 2.0 * p if which == "before" else 25.0 + 1.5 * p


def write_tilt(path, which, *, n=N, drop=()):
    angle = [pocket(p, which) for p in range(n)]
    finite = [a for a in angle if not math.isnan(a)]
    with netCDF4.Dataset(path, "w", format="NETCDF4") as ds:
        ds.createDimension("particle", n)
        for var, dtype, data in (("pocket_angle", "f8", angle), ("diameter", "f8", DIAMETER[:n]),
                                 ("surface", "i1", [0 if math.isnan(a) else 1 for a in angle]),
                                 ("fixed", "i1", [1 if p < N_FIXED else 0 for p in range(n)])):
            if var not in drop:
                ds.createVariable(var, dtype, ("particle",))[:] = np.array(data)
        for key, value in {"pocket_angle_median": statistics.median(finite),
                           "pocket_angle_mean": statistics.fmean(finite), "d50": D50,
                           "name": f"tilt-{which}", "source": "bed.nc", "frame_time": 0.4,
                           "config": "{}", "bedsim_version": "test"}.items():
            ds.setncattr(key, value)
    return angle


@pytest.fixture()
def hand_runs(tmp_path):
    """Two sinusoid runs (amplitudes 0.3, 0.6; flux lagging 0.04 s, 0.06 s)
    and a constant run with no transport, plus two tilt files."""
    specs = {
        "A": dict(kind="sinusoid", amplitude=0.3, lag=0.04, tau_star=0.08),
        "B": dict(kind="sinusoid", amplitude=0.6, lag=0.06, tau_star=0.12),
        "C": dict(kind="constant", amplitude=None, lag=0.0, tau_star=0.05, zero_flux=True),
    }
    files, values = {}, {}
    for name, spec in specs.items():
        files[name] = tmp_path / f"run_{name}.nc"
        values[name] = write_run(files[name], name=name, **spec)
    tilts = {w: tmp_path / f"tilt_{w}.nc" for w in ("before", "after")}
    angles = {w: write_tilt(p, w) for w, p in tilts.items()}
    return files, values, tilts, angles


# --------------------------------------------------------------------------
# (a) pure functions on hand-made arrays


def test_binned_quartiles_hand_computed():
    x = [0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 1.2, 1.4, 1.45, math.nan, 0.9, 3.2]
    y = [1, 2, 3, 4, 10, 20, 5, math.nan, 7, 100, 30, 9]
    centres, q25, med, q75, counts = binned_quartiles(x, y, width=0.5)
    # [0, .5): 1 2 3 4 -> quartiles at positions 0.75, 1.5, 2.25 of the sorted values
    # [.5, 1): 10 20 30 -> 15, 20, 25; [1, 1.5): 5 7 (1.4 has NaN y) -> 5.5, 6, 6.5
    # [1.5, 3) empty (omitted); [3, 3.5): 9 alone; the NaN x is ignored.
    assert centres == pytest.approx([0.25, 0.75, 1.25, 3.25])
    assert q25 == pytest.approx([1.75, 15.0, 5.5, 9.0])
    assert med == pytest.approx([2.5, 20.0, 6.0, 9.0])
    assert q75 == pytest.approx([3.25, 25.0, 6.5, 9.0])
    assert list(counts) == [4, 3, 2, 1]


def test_binned_quartiles_edges_belong_to_the_bin_above():
    # 0.6 / 0.2 rounds to 2.9999999999999996: still the bin [0.6, 0.8)
    centres, _q25, med, _q75, counts = binned_quartiles([0.59, 0.6, 0.5], [1.0, 2.0, 3.0],
                                                        width=0.2)
    assert centres == pytest.approx([0.5, 0.7])
    assert med == pytest.approx([2.0, 2.0])   # bin [0.4, 0.6): 1 and 3
    assert list(counts) == [2, 1]
    with pytest.raises(ValueError):
        binned_quartiles([1.0], [1.0], width=0.0)


def _series(lag, t_c):
    t_u = [0.01 * k for k in range(41)]
    u = [0.8 * (1 + 0.3 * math.sin(2 * math.pi * t / PERIOD)) for t in t_u]
    flux = [1 + 0.5 * math.sin(2 * math.pi * (t - lag) / PERIOD) for t in t_c]
    return t_u, u, flux


def test_peak_lag_recovers_a_known_shift_of_either_sign():
    for lag in (0.04, 0.06, -0.02):
        t_u, u, flux = _series(lag, BIN_CENTRES)
        assert peak_lag(BIN_CENTRES, flux, t_u, u, max_lag=PERIOD / 2) == pytest.approx(lag)


def test_peak_lag_periodic_tie_goes_to_the_smallest_lag():
    # With the default window (half the record, 0.19 s) both +0.04 s and
    # 0.04 - 0.2 = -0.16 s correlate perfectly; the smaller |lag| is reported.
    t_u, u, flux = _series(0.04, BIN_CENTRES)
    assert peak_lag(BIN_CENTRES, flux, t_u, u) == pytest.approx(0.04)


def test_peak_lag_undefined_for_constant_series():
    t_u, u, _flux = _series(0.0, BIN_CENTRES)
    assert math.isnan(peak_lag(BIN_CENTRES, [2.0] * len(BIN_CENTRES), t_u, u))
    assert math.isnan(peak_lag(BIN_CENTRES, _flux, t_u, [0.8] * len(t_u)))
    assert math.isnan(peak_lag([0.01, 0.03], [1.0, 2.0], t_u, u))


def test_format_table_is_fixed_width():
    rows = [{"name": "a", "tau_star": 0.123456, "n_grains": 20},
            {"name": "longer-name", "tau_star": math.nan, "n_grains": 5}]
    text = format_table(rows, columns=("name", "tau_star", "n_grains"))
    lines = text.splitlines()
    assert len(lines) == 4
    assert lines[0].split() == ["name", "tau_star", "n_grains"]
    assert lines[2].split() == ["a", "0.1235", "20"]
    assert lines[3].split() == ["longer-name", "nan", "5"]
    # numbers right-aligned: the columns end at the same place
    assert lines[2].index("0.1235") + 6 == lines[3].index("nan") + 3


# --------------------------------------------------------------------------
# (b) hand-made files with known numbers


def _expected_row(name, values, spec_amplitude, kind):
    free = [p for p in range(N) if not values["fixed"][p]]
    n_moving = [sum(1 for p in free if row[p] <= 3) for row in values["state"]]
    u = values["u"]
    u_mean = math.fsum(u) / len(u)
    return {
        "name": name, "forcing_kind": kind,
        "amplitude": spec_amplitude if kind == "sinusoid" else math.nan,
        "u_mean_m_s": u_mean,
        "u_std_m_s": math.sqrt(math.fsum((v - u_mean) ** 2 for v in u) / len(u)),
        "tau_star": values["tau_star"], "d50_m": D50, "n_grains": N, "n_fixed": N_FIXED,
        "duration_s": 0.4, "n_flux_bins": 20,
        "q_mean_m2_s": math.fsum(values["flux"]) / 20,
        "phi_s_mean": math.fsum(values["phi"]) / 20,
        "n_moving_mean": math.fsum(n_moving) / len(n_moving),
        "fraction_moving_mean": math.fsum(n_moving) / len(n_moving) / len(free),
        "hiding_median": statistics.median(values["hiding"][p] for p in free
                                           if not math.isnan(values["hiding"][p])),
        # no spin_up attribute: the grains on top at frame 0
        "hiding_median_top": statistics.median(values["hiding"][p] for p in _top_at(0.0)
                                               if p in free),
    }


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _assert_close(got, want, key):
    if isinstance(want, str):
        assert got == want, key
    elif isinstance(want, float) and math.isnan(want):
        assert math.isnan(float(got)), key
    else:
        assert float(got) == pytest.approx(want, rel=1e-12, abs=1e-15), key


@pytest.mark.slow
def test_analyze_hand_made_files_writes_every_figure_and_known_numbers(hand_runs, tmp_path):
    files, values, tilts, angles = hand_runs
    out = tmp_path / "out"
    result = analyze([files["A"], files["B"], files["C"]], out,
                     tilt_before=tilts["before"], tilt_after=tilts["after"])

    expected_figs = {"fig07_flux_A.png", "fig07_flux_B.png", "fig07_flux_C.png",
                     "fig08_phi_tau.png", "fig10_hiding.png", "fig11_pocket_angle.png",
                     "fig12_hiding_pocket.png", "fig13_amplitude.png"}
    assert {p.name for p in result.figures} == expected_figs
    assert {p.name for p in out.glob("*.png")} == expected_figs
    for fig in result.figures:
        data = fig.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, fig.name
    assert result.notes == []

    csv_rows = _read_csv(out / "summary.csv")
    assert result.csv == out / "summary.csv"
    assert list(csv_rows[0].keys()) == list(COLUMNS)
    assert [r["name"] for r in csv_rows] == ["A", "B", "C"]
    amplitudes = {"A": 0.3, "B": 0.6, "C": None}
    kinds = {"A": "sinusoid", "B": "sinusoid", "C": "constant"}
    for row, csv_row in zip(result, csv_rows):
        name = row["name"]
        want = _expected_row(name, values[name], amplitudes[name], kinds[name])
        for key, value in want.items():
            _assert_close(row[key], value, key)
            _assert_close(csv_row[key], value, key)
        assert os.path.abspath(csv_row["file"]) == str(files[name])
        # the recomputed mean agrees with the attribute the run wrote
        assert row["phi_s_mean"] == pytest.approx(values[name]["phi_attr"], rel=1e-12)
    # the flux was written lagging the forcing by 0.04 s and 0.06 s; C is constant
    assert result[0]["lag_s"] == pytest.approx(0.04)
    assert result[1]["lag_s"] == pytest.approx(0.06)
    assert math.isnan(result[2]["lag_s"])
    assert float(csv_rows[1]["lag_s"]) == pytest.approx(0.06)

    table = format_table(result)
    assert len(table.splitlines()) == 5
    assert table.splitlines()[2].split()[:2] == ["A", "sinusoid"]


@pytest.mark.slow
def test_analyze_optional_figures_only_when_their_inputs_exist(hand_runs, tmp_path):
    files, _values, tilts, _angles = hand_runs
    # one constant run: no fig13, no tilt figures
    plain = analyze([files["C"]], tmp_path / "plain")
    assert {p.name for p in plain.figures} == {"fig07_flux_C.png", "fig08_phi_tau.png",
                                              "fig10_hiding.png"}
    assert any(n.startswith("fig13") for n in plain.notes)
    # only a "before" tilt file: fig11 and fig12 from it
    before = analyze([files["C"], files["A"]], tmp_path / "before", tilt_before=tilts["before"])
    names = {p.name for p in before.figures}
    assert {"fig11_pocket_angle.png", "fig12_hiding_pocket.png"} <= names
    assert "fig13_amplitude.png" not in names       # one sinusoid run only
    # a tilt file of other grains: fig11 but no fig12
    other = tmp_path / "tilt_other.nc"
    write_tilt(other, "after", n=N - 1)
    mismatch = analyze([files["A"]], tmp_path / "other", tilt_after=other)
    names = {p.name for p in mismatch.figures}
    assert "fig11_pocket_angle.png" in names and "fig12_hiding_pocket.png" not in names
    assert any(n.startswith("fig12") and str(other) in n for n in mismatch.notes)


def test_loaders_read_what_was_written(hand_runs):
    files, values, tilts, angles = hand_runs
    run = load_run(files["B"])
    assert run.name == "B" and run.forcing["amplitude"] == 0.6
    assert (run.length, run.width) == (LENGTH, WIDTH)
    assert list(run.fixed) == [bool(f) for f in values["B"]["fixed"]]
    tilt = load_tilt(tilts["after"])
    assert tilt.d50 == D50 and tilt.name == "tilt-after"
    np.testing.assert_array_equal(np.isnan(tilt.pocket_angle),
                                  [math.isnan(a) for a in angles["after"]])


@pytest.mark.slow
def test_analysis_never_imports_the_compiled_core(hand_runs, tmp_path):
    files, _values, tilts, _angles = hand_runs
    code = textwrap.dedent(f"""
        import sys
        import bedsim.analysis
        bedsim.analysis.analyze([{str(files["A"])!r}], {str(tmp_path / "sub")!r},
                                tilt_after={str(tilts["after"])!r})
        bad = sorted(m for m in sys.modules if m.split(".")[0] == "numba"
                     or m.startswith(("bedsim.core.step", "bedsim.driver", "bedsim.commands"))
                     or m == "bedsim.core.jit")
        assert not bad, bad
        print("clean")
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "clean"


# --------------------------------------------------------------------------
# (c) bad inputs


def test_missing_file_names_the_file(tmp_path):
    missing = tmp_path / "nope.nc"
    with pytest.raises(InputError) as err:
        analyze([missing], tmp_path / "out")
    assert err.value.file == str(missing)
    assert str(missing) in str(err.value)
    assert not (tmp_path / "out").exists()     # nothing written on bad input


def test_not_netcdf_names_the_file(tmp_path):
    text = tmp_path / "run.nc"
    text.write_text("time,flux\n0,1\n")
    with pytest.raises(InputError) as err:
        analyze([text], tmp_path / "out")
    assert err.value.file == str(text) and "NetCDF" in err.value.message


@pytest.mark.parametrize("missing", ["flux", "hiding", "phi_s", "u_forcing", "tau_star", "config"])
def test_missing_variable_or_attribute_is_named(tmp_path, missing):
    path = tmp_path / "run.nc"
    write_run(path, name="X", kind="constant", amplitude=None, lag=0.0, tau_star=0.1,
              drop=(missing,))
    with pytest.raises(InputError) as err:
        analyze([path], tmp_path / "out")
    assert (err.value.file, err.value.key) == (str(path), missing)
    assert len(str(err.value).splitlines()) == 1


def test_bad_tilt_file_and_options(hand_runs, tmp_path):
    files, _values, _tilts, _angles = hand_runs
    tilt = tmp_path / "tilt.nc"
    write_tilt(tilt, "before", drop=("pocket_angle",))
    with pytest.raises(InputError) as err:
        analyze([files["A"]], tmp_path / "out", tilt_before=tilt)
    assert (err.value.file, err.value.key) == (str(tilt), "pocket_angle")
    with pytest.raises(InputError) as err:
        analyze([files["A"]], tmp_path / "out", tilt_after=files["A"])   # a run, not a tilt file
    assert err.value.key == "pocket_angle"
    with pytest.raises(InputError) as err:
        analyze([files["A"]], tmp_path / "out", bin_width=0.0)
    assert err.value.key == "bin_width"
    with pytest.raises(InputError):
        analyze([], tmp_path / "out")


# --------------------------------------------------------------------------
# (d) two small real runs made by the CLI

CASE = """\
domain: {length: 0.03, width: 0.03}
grains: {distribution: uniform, diameter: 0.005}
bed: {count: 40}
forcing: {kind: sinusoid, mean: 0.8, amplitude: 0.3, period: 0.1}
time: {duration: 0.1, output_interval: 0.01}
flux: {bin: 0.02}
"""


# The first `bedsim run` of a fresh kernel cache compiles every kernel: about
# 280 s on an idle 2-core CI machine, more when it is shared. A limit, not a
# tolerance: it only stops a hung process.
COMPILE_TIMEOUT = 900


@pytest.fixture(scope="module")
def real_runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("real")
    (folder / "case.yaml").write_text(CASE)
    runs = []
    for i, extra in enumerate(([], ["--set", "forcing.amplitude=0.6"]), start=1):
        out = folder / f"run{i}.nc"
        proc = subprocess.run([sys.executable, "-m", "bedsim", "run", "case.yaml", "-o", out.name,
                               "-q", *extra], cwd=folder, capture_output=True, text=True,
                              timeout=COMPILE_TIMEOUT)
        assert proc.returncode == 0, proc.stderr
        runs.append(out)
    return folder, runs


@pytest.mark.slow
def test_analyze_real_runs(real_runs):
    folder, runs = real_runs
    result = analyze(runs, folder / "analysis")
    assert len(result) == 2
    csv_rows = _read_csv(folder / "analysis" / "summary.csv")
    for row, csv_row, path, amplitude in zip(result, csv_rows, runs, (0.3, 0.6)):
        with netCDF4.Dataset(path) as ds:
            phi = [float(v) for v in ds["phi_s"][:]]
            n = len(ds.dimensions["particle"])
            tau = float(ds.getncattr("tau_star"))
            phi_attr = float(ds.getncattr("phi_s_mean"))
            u = [float(v) for v in ds["u_forcing"][:]]
        assert phi, "the run wrote no flux bins"
        assert row["phi_s_mean"] == pytest.approx(math.fsum(phi) / len(phi), rel=1e-12, abs=1e-300)
        assert row["phi_s_mean"] == pytest.approx(phi_attr, rel=1e-9, abs=1e-300)
        assert float(csv_row["phi_s_mean"]) == pytest.approx(row["phi_s_mean"], rel=1e-15,
                                                             abs=1e-300)
        assert row["tau_star"] == tau and float(csv_row["tau_star"]) == tau
        assert row["n_grains"] == n == 40 and int(csv_row["n_grains"]) == 40
        assert row["u_mean_m_s"] == pytest.approx(math.fsum(u) / len(u), rel=1e-12)
        assert (row["forcing_kind"], row["amplitude"]) == ("sinusoid", amplitude)
        assert row["duration_s"] == pytest.approx(0.1)
        assert row["n_flux_bins"] == 5
        assert math.isfinite(row["hiding_median_top"])
    # both runs are named "case": the per-run figures stay apart
    names = {p.name for p in result.figures}
    assert {"fig07_flux_case_run1.png", "fig07_flux_case_run2.png", "fig08_phi_tau.png",
            "fig10_hiding.png", "fig13_amplitude.png"} == names


# --------------------------------------------------------------------------
# (e) the command line: output files given directly, or a case file


def _bedsim(*args, cwd):
    return subprocess.run([sys.executable, "-m", "bedsim", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=COMPILE_TIMEOUT)


@pytest.mark.slow
def test_cli_tilt_then_analyze_writes_every_figure(real_runs):
    folder, runs = real_runs
    proc = _bedsim("tilt-test", runs[0].name, "--frame", "0", "-o", "t0.nc", "-q", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    with netCDF4.Dataset(folder / "t0.nc") as ds:
        assert np.isfinite(np.asarray(ds["pocket_angle"][:])).sum() > 0
    proc = _bedsim("analyze", runs[0].name, runs[1].name, "--tilt-before", "t0.nc",
                   "--tilt-after", "t0.nc", "-o", "cli_out", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in (folder / "cli_out").iterdir()}
    assert {"summary.csv", "fig07_flux_case_run1.png", "fig07_flux_case_run2.png",
            "fig08_phi_tau.png", "fig10_hiding.png", "fig11_pocket_angle.png",
            "fig12_hiding_pocket.png", "fig13_amplitude.png"} <= names
    # how the folder was made: the inputs with their seeds, the options, the outputs
    record = yaml.safe_load((folder / "cli_out" / "analysis.yaml").read_text())
    assert [i["role"] for i in record["inputs"]] == ["run", "run", "tilt_before", "tilt_after"]
    assert all(i["seed"] == 0 for i in record["inputs"])
    assert record["options"] == {"tau_c": 0.06, "bin_width": 0.5, "fig10_grains": "top"}
    assert set(record["outputs"]) == names - {"analysis.yaml"}
    # the printed table holds the CSV's numbers
    rows = _read_csv(folder / "cli_out" / "summary.csv")
    assert len(rows) == 2 and "phi_s_mean" in proc.stdout
    assert f"{float(rows[1]['tau_star']):.4g}"[:4] in proc.stdout


@pytest.mark.slow
def test_cli_analyze_case_file_form(real_runs):
    folder, runs = real_runs
    (folder / "an.yaml").write_text(f"analyze: {{runs: [{runs[0].name}, {runs[1].name}], "
                                    "tau_c: 0.05}\n")
    proc = _bedsim("analyze", "an.yaml", "-o", "case_out", "-q", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    assert len(_read_csv(folder / "case_out" / "summary.csv")) == 2


@pytest.mark.slow
@pytest.mark.parametrize("args, words", [
    (["nothing.nc"], "nothing.nc"),
    (["case.yaml"], "only 'name' and 'analyze'"),     # a run's case file
    (["run1.nc", "--tau-c", "-1"], "analyze.tau_c"),
    (["run1.nc", "--tilt-after", "run1.nc"], "pocket_angle"),
])
def test_cli_analyze_bad_input_is_a_short_error(real_runs, args, words):
    folder, _ = real_runs
    proc = _bedsim("analyze", *args, "-o", "bad_out", cwd=folder)
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) <= 3
    assert not (folder / "bad_out").exists()


# --------------------------------------------------------------------------
# (d) the output folder, patterns in case files, the spin-up


def test_analyze_again_replaces_its_own_outputs_only(hand_runs, tmp_path):
    files, _values, _tilts, _angles = hand_runs
    out = tmp_path / "again"
    first = analyze([files["A"], files["B"]], out)
    assert (out / "fig07_flux_B.png") in first.figures
    (out / "my_notes.txt").write_text("the user's own file")
    second = analyze([files["A"]], out)
    assert (out / "fig07_flux_A.png").exists()
    assert not (out / "fig07_flux_B.png").exists()  # stale: B is no longer analysed
    assert (out / "my_notes.txt").read_text() == "the user's own file"
    assert set(p.name for p in out.glob("*.png")) == set(p.name for p in second.figures)


def test_analyze_case_file_expands_patterns(hand_runs, tmp_path):
    files, _values, _tilts, _angles = hand_runs
    case = tmp_path / "an.yaml"
    case.write_text("analyze:\n  runs: [run_*.nc]\n")
    res = _bedsim("analyze", case, "-o", tmp_path / "globbed", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    rows = _read_csv(tmp_path / "globbed" / "summary.csv")
    assert [r["name"] for r in rows] == ["A", "B", "C"]  # sorted file names
    case.write_text("analyze:\n  runs: [nothing_*.nc]\n")
    res = _bedsim("analyze", case, "-o", tmp_path / "none", cwd=tmp_path)
    assert res.returncode == 2
    assert "analyze.runs[0]" in res.stderr and "nothing_*.nc" in res.stderr


def test_spin_up_override_leaves_out_the_start(hand_runs, tmp_path):
    files, _values, _tilts, _angles = hand_runs
    run = load_run(files["A"])
    cut = float(run.flux_time[len(run.flux_time) // 2])
    row = run_row(run, spin_up=cut)
    assert row["spin_up_s"] == cut
    begins = np.r_[run.time[0], run.flux_time[:-1]]  # each bin's start [s]
    keep = begins >= run.time[0] + cut - 1e-9
    np.testing.assert_allclose(row["phi_s_mean"], run.phi_s[keep].mean(), rtol=1e-12)
    assert not np.isclose(row["phi_s_mean"], run_row(run)["phi_s_mean"], rtol=1e-6)
    res = _bedsim("analyze", files["A"], "-o", tmp_path / "sp", "--spin-up", str(cut),
                  cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert float(_read_csv(tmp_path / "sp" / "summary.csv")[0]["spin_up_s"]) == cut


# --------------------------------------------------------------------------
# (f) fig10 on the grains at the top of the bed (analyze.fig10_grains)


def _spy_on_fig10(monkeypatch):
    """Record what each fig10 is given (its legend's word for the grains,
    and per run the label, D/D50 and hiding), then draw it as usual."""
    from bedsim.analysis import figures

    calls, real = [], figures.hiding_figure

    def spy(path, series, bin_width, grains):
        calls.append((grains, [(label, np.asarray(d), np.asarray(h))
                               for label, d, h, _bins in series]))
        return real(path, series, bin_width, grains)

    monkeypatch.setattr(figures, "hiding_figure", spy)
    return calls


def _hidings(values, grains):
    return [values["hiding"][p] for p in grains if not math.isnan(values["hiding"][p])]


def test_fig10_draws_the_topmost_grains_or_every_free_grain(hand_runs, tmp_path, monkeypatch):
    files, values, _tilts, _angles = hand_runs
    calls = _spy_on_fig10(monkeypatch)
    drawn, rows = {}, {}
    for grains in ("top", "free"):
        out = tmp_path / grains
        result = analyze([files["A"]], out, fig10_grains=grains)
        assert (out / "fig10_hiding.png") in result.figures
        assert (out / "fig10_hiding.png").read_bytes().startswith(PNG_MAGIC)
        record = yaml.safe_load((out / "analysis.yaml").read_text())
        assert record["options"]["fig10_grains"] == grains
        drawn[grains], rows[grains] = calls[-1], result[0]
    top = _top_at(0.0)                      # no spin_up attribute: frame 0; grains 10-19
    free = list(range(N_FIXED, N))
    assert drawn["top"][0] == "topmost grains" and drawn["free"][0] == "free grains"
    for grains, chosen in (("top", top), ("free", free)):
        [(label, d_ratio, hiding)] = drawn[grains][1]
        assert label == "A"
        np.testing.assert_allclose(d_ratio, [DIAMETER[p] / D50 for p in chosen], rtol=1e-12)
        np.testing.assert_array_equal(hiding, [values["A"]["hiding"][p] for p in chosen])
    assert len(drawn["top"][1][0][1]) == 10 and len(drawn["free"][1][0][1]) == 16
    assert ((tmp_path / "top" / "fig10_hiding.png").read_bytes()
            != (tmp_path / "free" / "fig10_hiding.png").read_bytes())
    # the table gives both medians whatever fig10 draws
    for row in rows.values():
        assert row["hiding_median_top"] == pytest.approx(
            statistics.median(_hidings(values["A"], top)), rel=1e-12)
        assert row["hiding_median"] == pytest.approx(
            statistics.median(_hidings(values["A"], free)), rel=1e-12)
    assert rows["top"]["hiding_median_top"] != rows["top"]["hiding_median"]
    with pytest.raises(InputError) as err:
        analyze([files["A"]], tmp_path / "bad", fig10_grains="all")
    assert err.value.key == "fig10_grains"


def test_the_top_grains_are_those_of_the_first_frame_after_the_spin_up(hand_runs, tmp_path,
                                                                       monkeypatch):
    files, values, _tilts, _angles = hand_runs
    run = load_run(files["A"])
    # the first frame at or after the spin-up (within 1 ns counts as at it)
    assert analysis_frame(run) == 0
    assert analysis_frame(run, 0.195) == analysis_frame(run, SWAP_TIME - 1e-12) == 20
    assert analysis_frame(run, 0.5) is None
    mask, why = top_grains(run, 0.19)       # frame 19: grains 10-19 still on top
    assert why is None and list(np.flatnonzero(mask)) == list(range(10, 20))
    mask, why = top_grains(run, SWAP_TIME)  # frame 20: grains 0-9 on top, 0-3 fixed
    assert why is None and list(np.flatnonzero(mask)) == list(range(N_FIXED, 10))

    calls = _spy_on_fig10(monkeypatch)
    result = analyze([files["A"]], tmp_path / "sp", spin_up=SWAP_TIME)
    top = [p for p in _top_at(SWAP_TIME) if p >= N_FIXED]
    [(_label, d_ratio, _hiding)] = calls[-1][1]
    np.testing.assert_allclose(d_ratio, [DIAMETER[p] / D50 for p in top], rtol=1e-12)
    assert result[0]["hiding_median_top"] == pytest.approx(
        statistics.median(_hidings(values["A"], top)), rel=1e-12)
    assert not any("no grains at the top" in n for n in result.notes)

    # a spin-up past the last frame: no grain to take, and a note says so
    late = analyze([files["A"]], tmp_path / "late", spin_up=1.0)
    assert math.isnan(late[0]["hiding_median_top"])
    assert len(calls[-1][1][0][1]) == 0 and (tmp_path / "late" / "fig10_hiding.png").exists()
    assert any("no grains at the top" in n and "1 s" in n for n in late.notes)


def test_cli_fig10_grains_option_and_case_key(hand_runs, tmp_path):
    files, _values, _tilts, _angles = hand_runs
    res = _bedsim("analyze", files["A"], "-o", tmp_path / "cli", "--fig10-grains", "free",
                  cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "hiding_median_top" in res.stdout
    record = yaml.safe_load((tmp_path / "cli" / "analysis.yaml").read_text())
    assert record["options"]["fig10_grains"] == "free"
    case = tmp_path / "an.yaml"
    case.write_text(f"analyze: {{runs: [{files['A'].name}], fig10_grains: all}}\n")
    res = _bedsim("analyze", case, "-o", tmp_path / "bad", cwd=tmp_path)
    assert res.returncode == 2
    assert "analyze.fig10_grains" in res.stderr and "Traceback" not in res.stderr


def test_the_python_api_passes_the_spin_up_and_the_fig10_grains(hand_runs, tmp_path,
                                                                  monkeypatch):
    import bedsim

    files, _values, _tilts, _angles = hand_runs
    calls = _spy_on_fig10(monkeypatch)
    bedsim.analyze([files["A"]], tmp_path / "api", spin_up=0.2, fig10_grains="free")
    record = yaml.safe_load((tmp_path / "api" / "analysis.yaml").read_text())
    assert record["options"]["fig10_grains"] == "free"
    assert record["options"]["spin_up"] == 0.2
    assert calls[-1][0] == "free grains"


def test_analysis_yaml_records_each_input_as_read_opening_it_once(hand_runs, tmp_path,
                                                                   monkeypatch):
    from bedsim.analysis import summary as summary_module

    files, _values, tilts, _angles = hand_runs
    opened, frames = [], []
    real_open, real_frame = summary_module.xr.open_dataset, summary_module.frame_positions

    def counting_open(path, *args, **kwargs):
        opened.append(Path(path).name)
        return real_open(path, *args, **kwargs)

    def counting_frame(run, index):
        frames.append(Path(run.file).name)
        return real_frame(run, index)

    monkeypatch.setattr(summary_module.xr, "open_dataset", counting_open)
    monkeypatch.setattr(summary_module, "frame_positions", counting_frame)
    monkeypatch.chdir(tmp_path)
    analyze([files["A"], files["B"]], tmp_path / "prov", tilt_before=tilts["before"],
            tilt_after=tilts["after"])
    record = yaml.safe_load((tmp_path / "prov" / "analysis.yaml").read_text())
    assert record["inputs"] == [
        {"role": "run", "file": files["A"].name, "name": "A", "seed": 1,
         "bedsim_version": "test"},
        {"role": "run", "file": files["B"].name, "name": "B", "seed": 1,
         "bedsim_version": "test"},
        {"role": "tilt_before", "file": tilts["before"].name, "name": "tilt-before",
         "seed": None, "bedsim_version": "test"},
        {"role": "tilt_after", "file": tilts["after"].name, "name": "tilt-after",
         "seed": None, "bedsim_version": "test"},
    ]
    # the record comes from the files as read, not from opening them again:
    # each is opened once, and once more for each frame of positions read
    for f in (files["A"], files["B"], tilts["before"], tilts["after"]):
        assert opened.count(f.name) == 1 + frames.count(f.name), (f.name, opened, frames)


def test_an_analyze_case_file_is_read_and_parsed_once(hand_runs, tmp_path, monkeypatch):
    from click.testing import CliRunner

    from bedsim.edge import case as case_module
    from bedsim.edge.cli import main

    files, _values, _tilts, _angles = hand_runs
    parsed = []
    real_parse = case_module.parse_yaml

    def counting_parse(text, source):
        parsed.append(source)
        return real_parse(text, source)

    monkeypatch.setattr(case_module, "parse_yaml", counting_parse)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "an.yaml").write_text(f"analyze: {{runs: [{files['A'].name}], tau_c: 0.05}}\n")
    res = CliRunner().invoke(main, ["analyze", "an.yaml", "-o", "out", "-q"])
    assert res.exit_code == 0, res.output
    assert parsed == ["an.yaml"]
    record = yaml.safe_load((tmp_path / "out" / "analysis.yaml").read_text())
    assert record["options"]["tau_c"] == 0.05


def test_drift_of_thirds_sees_a_step_and_not_noise():
    from bedsim.analysis.summary import drift_of_thirds

    rng = np.random.default_rng(3)
    # an AR(1) series with lag-1 correlation 0.5 about a steady mean
    x = np.empty(3000)
    x[0] = 0.0
    for k in range(1, len(x)):
        x[k] = 0.5 * x[k - 1] + rng.normal()
    first, last, noise, rho = drift_of_thirds(1.0 + 0.1 * x)
    assert abs(rho - 0.5) < 0.05
    assert abs(last - first) < noise
    # the same series falling by 5 % of its mean in the last third
    y = 1.0 + 0.1 * x
    y[2000:] -= 0.05
    first, last, noise, _rho = drift_of_thirds(y)
    assert last - first < -noise
    with pytest.raises(ValueError, match="at least 6"):
        drift_of_thirds([1.0, 2.0, 3.0])
