"""`bedsim run` end to end: the run file, flushing, provenance, bad input."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr

CASE = textwrap.dedent("""\
    name: small-run
    seed: 2
    domain: {length: 0.06, width: 0.04}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
    bed: {count: 150}
    forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}
    time: {dt: 1.0e-4, duration: 0.05, output_interval: 0.005}
    flux: {bin: 0.01}
    output: {flush_frames: 3}
    """)


def bedsim(*args):
    return subprocess.run([sys.executable, "-m", "bedsim", *map(str, args)], capture_output=True,
                          text=True)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    (folder / "c.yaml").write_text(CASE)
    res = bedsim("run", folder / "c.yaml", "-o", folder / "r.nc")
    assert res.returncode == 0, res.stderr
    return folder


@pytest.mark.slow
def test_run_file_has_every_frame_and_flux_bin(run_file):
    with xr.open_dataset(run_file / "r.nc") as ds:
        np.testing.assert_allclose(ds["time"].values, np.arange(11) * 0.005, atol=1e-12)
        assert ds.sizes["particle"] == 150 and ds.sizes["flux_time"] == 5
        np.testing.assert_allclose(ds["flux_time"].values, np.arange(1, 6) * 0.01, atol=1e-12)
        assert np.isfinite(ds["x"].values).all()
        assert set(np.unique(ds["state"].values)) <= {1, 2, 3, 4, 5}
        # u_forcing at x = 0 is the scaled sinusoid, at forcing time t + L / u_bar
        t = ds["time"].values
        expected = 0.6 * (1 + 0.5 * np.sin(2 * np.pi * (t + 0.06 / 0.6) / 0.1))
        np.testing.assert_allclose(ds["u_forcing"].values, expected, rtol=1e-3)
        assert ds["fixed"].values.sum() > 0  # the floor grains of the built bed
        for key in ("tau_star", "phi_s_mean", "d50", "d50_number", "config", "seed",
                    "bedsim_version", "date_created", "Conventions"):
            assert key in ds.attrs
        q = ds["flux"].values
        phi = ds["phi_s"].values
        scale = np.sqrt(1.65 * 9.81 * ds.attrs["d50"] ** 3)
        np.testing.assert_allclose(phi, q / scale, rtol=1e-12)
        assert ds.attrs["phi_s_mean"] == pytest.approx(q.mean() / scale, rel=1e-12)
        tau = 1000 * (0.17 * 0.6) ** 2 / (1650 * 9.81 * ds.attrs["d50"])
        assert ds.attrs["tau_star"] == pytest.approx(tau, rel=1e-12)
        assert "hiding" in ds.variables


@pytest.mark.slow
def test_same_case_same_run(run_file, tmp_path):
    res = bedsim("run", run_file / "c.yaml", "-o", tmp_path / "again.nc")
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(run_file / "r.nc") as a, xr.open_dataset(tmp_path / "again.nc") as b:
        for var in ("x", "y", "z", "vx", "state", "flux"):
            np.testing.assert_array_equal(a[var].values, b[var].values)


@pytest.mark.slow
def test_run_from_a_bed_file_matches_the_built_bed(run_file, tmp_path):
    bed = tmp_path / "bed.nc"
    assert bedsim("build-bed", run_file / "c.yaml", "-o", bed).returncode == 0
    res = bedsim("run", run_file / "c.yaml", "--bed", bed, "-o", tmp_path / "r.nc")
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(run_file / "r.nc") as a, xr.open_dataset(tmp_path / "r.nc") as b:
        np.testing.assert_array_equal(a["x"].values, b["x"].values)


@pytest.mark.slow
def test_killed_run_keeps_its_flushed_frames(tmp_path):
    case = tmp_path / "long.yaml"
    case.write_text(CASE.replace("duration: 0.05", "duration: 50.0"))
    out = tmp_path / "long.nc"
    part = tmp_path / "long.nc.part"
    log = open(tmp_path / "stderr.txt", "w")
    proc = subprocess.Popen([sys.executable, "-m", "bedsim", "run", str(case), "-o", str(out)],
                            stdout=subprocess.DEVNULL, stderr=log)
    env_frames = 0
    deadline = time.time() + 240
    try:
        while time.time() < deadline:
            time.sleep(1.0)
            assert proc.poll() is None, (tmp_path / "stderr.txt").read_text()
            if part.exists():
                try:  # netCDF4 directly: no file cache between attempts
                    with netCDF4.Dataset(part) as ds:
                        env_frames = len(ds.dimensions["time"])
                except Exception:  # caught mid-flush: try again
                    continue
                if env_frames >= 7:
                    break
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        log.close()
    assert env_frames >= 7, f"{env_frames} frames readable after 240 s"
    assert not out.exists()  # a killed run never takes the final name
    with xr.open_dataset(part) as ds:
        n = ds.sizes["time"]
        assert n >= env_frames and n % 3 == 0  # whole flushes of 3 frames (frame 0 in the first)
        assert np.isfinite(ds["x"].values).all()
        assert ds.attrs["completed"] == "false"
    # the partial file is refused as input unless asked for, and then said to be partial
    res = bedsim("analyze", part, "-o", tmp_path / "an")
    assert res.returncode == 2 and "partial run" in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) <= 3
    assert not (tmp_path / "an" / "summary.csv").exists()
    res = bedsim("analyze", part, "-o", tmp_path / "an", "--allow-partial")
    assert res.returncode == 0, res.stderr
    assert "partial run" in res.stderr
    res = bedsim("tilt-test", part, "-o", tmp_path / "t.nc")
    assert res.returncode == 2 and "--allow-partial" in res.stderr


def test_bad_bed_file_exits_2(tmp_path):
    (tmp_path / "c.yaml").write_text(CASE)
    (tmp_path / "bad.nc").write_text("not netcdf")
    res = bedsim("run", tmp_path / "c.yaml", "--bed", tmp_path / "bad.nc", "-o", tmp_path / "r.nc")
    assert res.returncode == 2 and "bad.nc" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "r.nc").exists()


def test_series_too_short_exits_2_before_writing(tmp_path):
    (tmp_path / "u.csv").write_text("t,u\n0.0,0.5\n0.01,0.6\n")
    case = CASE.replace("forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}",
                        "forcing: {kind: series, file: u.csv}")
    (tmp_path / "c.yaml").write_text(case)
    res = bedsim("run", tmp_path / "c.yaml", "-o", tmp_path / "r.nc")
    assert res.returncode == 2
    assert "forcing.file" in res.stderr and "u.csv" in res.stderr
    assert len(res.stderr.strip().splitlines()) <= 3 and "Traceback" not in res.stderr
    assert not (tmp_path / "r.nc").exists()


@pytest.mark.slow
def test_spin_up_and_momentum_ledger_are_in_the_run_file(tmp_path):
    from bedsim.analysis.summary import load_run, run_row

    (tmp_path / "c.yaml").write_text(CASE)
    res = bedsim("run", tmp_path / "c.yaml", "-o", tmp_path / "r.nc", "--set",
                 "flux.spin_up=0.02")
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(tmp_path / "r.nc") as ds:
        assert ds.attrs["spin_up"] == 0.02
        phi = ds["phi_s"].values
        # bins [0, 0.01) and [0.01, 0.02) are the spin-up; the three after it count
        assert ds.attrs["phi_s_mean"] == pytest.approx(phi[2:].mean(), rel=1e-12)
        assert ds.attrs["phi_s_mean"] != pytest.approx(phi.mean(), rel=1e-6)
        assert 0.0 <= ds.attrs["momentum_unaccounted"] < 1e-9
        assert len(ds.attrs["momentum_change"]) == 3
        drag = ds.attrs["momentum_source_drag"]
        assert len(drag) == 3 and drag[0] > 0.0  # the flow pushes downstream
    row = run_row(load_run(tmp_path / "r.nc"))
    assert row["spin_up_s"] == 0.02
    assert row["phi_s_mean"] == pytest.approx(phi[2:].mean(), rel=1e-12)


def test_a_complete_run_takes_its_name_and_a_second_writer_is_kept_off(run_file, tmp_path):
    from bedsim.io.netcdf import _take_lock

    with xr.open_dataset(run_file / "r.nc") as ds:
        assert ds.attrs["completed"] == "true"
        assert ds.attrs["steps_done"] == 500
    assert not (run_file / "r.nc.part").exists() and not (run_file / "r.nc.lock").exists()
    (tmp_path / "c.yaml").write_text(CASE)
    out = tmp_path / "r.nc"
    lock = _take_lock(out)  # as a run writing out would hold it
    try:
        res = bedsim("run", tmp_path / "c.yaml", "-o", out)
    finally:
        lock.close()
    assert res.returncode == 2 and "another bedsim run" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) <= 3
    assert not out.exists() and not (tmp_path / "r.nc.part").exists()


def test_a_run_warns_when_touching_moving_grains_are_split_between_clusters(tmp_path):
    from .test_clusters import line_in_flight_case

    # 50 touching grains in flight, with clusters of 48 at most (`located`):
    # one touching pair lies across two clusters at the first step
    (tmp_path / "c.yaml").write_text(line_in_flight_case(np.zeros(49), duration=1.0e-3))
    res = bedsim("run", tmp_path / "c.yaml", "-o", tmp_path / "r.nc", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "split between two clusters at 1 pair-steps" in res.stderr
    with netCDF4.Dataset(tmp_path / "r.nc") as ds:
        assert ds.getncattr("stat_cluster_joins_refused") == 1
