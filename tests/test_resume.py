"""Checkpoints and exact resume, clean stops on SIGTERM / SIGINT, and readers
that hold a run file open while it is written (docs/output.md,
"Checkpoints and resume")."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest

from bedsim.io import checkpoint
from bedsim.io.netcdf import KILL_IN_FLUSH
from tests.test_cli_run import CASE, bedsim

# 0.5 s of the small case: 100 frames in 34 flushes, some 10 s of stepping; with
# the log profile, whose bed top a resumed run must take from the run's start
# (the checkpoint's grains have moved), not from the grains it resumes with
LONG = (CASE.replace("duration: 0.05", "duration: 0.5")
        .replace("period: 0.1}", "period: 0.1, profile: log}"))
assert "profile: log" in LONG


def start(case, out, *extra, env=None):
    """``bedsim run`` in the case's folder, with the file names as a user in
    that folder would give them (they go into ``history``)."""
    log = open(f"{out}.stderr", "a")
    proc = subprocess.Popen([sys.executable, "-m", "bedsim", "run", case.name, "-o", out.name,
                             *extra], stdout=subprocess.DEVNULL, stderr=log, cwd=case.parent,
                            env=dict(os.environ, **(env or {})))
    proc.log = log
    return proc


def stderr_of(out):
    return open(f"{out}.stderr").read()


def state_mtime(out):
    path = checkpoint.folder(out) / checkpoint.STATE
    return path.stat().st_mtime_ns if path.exists() else None


def wait_for_new_checkpoint(proc, out, before, limit=300.0):
    """Wait until the run writes a checkpoint other than ``before``."""
    deadline = time.time() + limit
    while time.time() < deadline:
        assert proc.poll() is None, stderr_of(out)
        now = state_mtime(out)
        if now is not None and now != before:
            return now
        time.sleep(0.05)
    raise AssertionError(f"no new checkpoint in {limit} s")


def stop(proc, sig):
    proc.send_signal(sig)
    rc = proc.wait(timeout=300)
    proc.log.close()
    return rc


def assert_same_run(a_path, b_path):
    """Every variable and attribute equal, ``date_created`` apart."""
    with netCDF4.Dataset(a_path) as a, netCDF4.Dataset(b_path) as b:
        assert list(a.variables) == list(b.variables)
        for name in a.variables:
            x = np.ma.filled(a[name][:], np.nan)
            y = np.ma.filled(b[name][:], np.nan)
            np.testing.assert_array_equal(x, y, err_msg=name)
        attrs_a = {k: a.getncattr(k) for k in a.ncattrs() if k != "date_created"}
        attrs_b = {k: b.getncattr(k) for k in b.ncattrs() if k != "date_created"}
        assert list(attrs_a) == list(attrs_b)
        for key, value in attrs_a.items():
            np.testing.assert_array_equal(np.asarray(value), np.asarray(attrs_b[key]),
                                          err_msg=key)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("whole")
    (folder / "c.yaml").write_text(LONG)
    proc = start(folder / "c.yaml", folder / "r.nc")
    assert proc.wait(timeout=900) == 0, stderr_of(folder / "r.nc")
    proc.log.close()
    return folder / "r.nc"


@pytest.mark.slow
def test_killed_and_stopped_runs_resume_bit_identical(uninterrupted, tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text(LONG)
    out = tmp_path / "r.nc"
    rng = np.random.default_rng(20261217)
    # five kills at seeded random moments, each after the run has written a
    # checkpoint of its own (so that each resumed run made progress)
    for _ in range(5):
        before = state_mtime(out)
        proc = start(case, out, "--resume")
        wait_for_new_checkpoint(proc, out, before)
        time.sleep(float(rng.uniform(0.0, 1.0)))
        assert proc.poll() is None, "the run ended before its kill"
        assert stop(proc, signal.SIGKILL) == -signal.SIGKILL
        assert not out.exists() and checkpoint.folder(out).is_dir()
    # a kill inside the HDF5 write of a flush (the test-only hook)
    proc = start(case, out, "--resume", env={KILL_IN_FLUSH: "2"})
    assert proc.wait(timeout=300) == -signal.SIGKILL
    proc.log.close()
    # a checkpoint of another case is not taken up
    res = bedsim("run", case, "-o", out, "--resume", "--set", "forcing.mean=0.7")
    assert res.returncode == 2 and "another case" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) <= 3
    # clean stops: SIGTERM (75) and SIGINT (130), each after a checkpoint
    for sig, code in ((signal.SIGTERM, 75), (signal.SIGINT, 130)):
        proc = start(case, out, "--resume")
        before = wait_for_new_checkpoint(proc, out, state_mtime(out))
        assert stop(proc, sig) == code
        last = stderr_of(out).strip().splitlines()[-1]
        assert signal.Signals(sig).name in last and "--resume" in last and "r.nc.part" in last
        assert state_mtime(out) != before  # the stop wrote one more checkpoint
        with netCDF4.Dataset(f"{out}.part") as ds:
            assert ds.getncattr("completed") == "false"
    proc = start(case, out, "--resume")
    assert proc.wait(timeout=300) == 0, stderr_of(out)
    proc.log.close()
    assert not checkpoint.folder(out).exists() and not (tmp_path / "r.nc.part").exists()
    assert not (tmp_path / "r.nc.lock").exists()
    assert_same_run(uninterrupted, out)  # history included: "bedsim run c.yaml"
    res = bedsim("run", case, "-o", out, "--resume")
    assert res.returncode == 0 and "nothing to resume" in res.stderr


@pytest.mark.slow
def test_a_reader_holding_the_file_open_does_not_hurt_the_writer(uninterrupted, tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text(LONG.replace("flush_frames: 3", "flush_frames: 1"))
    out = tmp_path / "r.nc"
    # HDF5's locking asked for in the writer's environment too: it turns it off itself
    proc = start(case, out, env={"HDF5_USE_FILE_LOCKING": "TRUE"})
    wait_for_new_checkpoint(proc, out, None)
    held_from = state_mtime(out)
    # the reader keeps HDF5's own locking on and holds the file across flushes
    reader = subprocess.run(
        [sys.executable, "-c",
         "import sys, time, netCDF4\n"
         "for attempt in range(100):\n"
         "    try:\n"
         "        ds = netCDF4.Dataset(sys.argv[1])\n"
         "        break\n"
         "    except OSError:\n"  # opened mid-flush: try again
         "        time.sleep(0.02)\n"
         "n = len(ds.dimensions['time'])\n"
         "time.sleep(4.0)\n"
         "print(n)\n"
         "ds.close()\n", f"{out}.part"],
        capture_output=True, text=True, env=dict(os.environ, HDF5_USE_FILE_LOCKING="TRUE"))
    assert reader.returncode == 0, reader.stderr
    assert int(reader.stdout) > 0
    assert proc.poll() is None, "the run ended while the reader held the file"
    assert state_mtime(out) != held_from  # the writer flushed while the file was held
    assert proc.wait(timeout=300) == 0, stderr_of(out)
    proc.log.close()
    with netCDF4.Dataset(out) as ds:
        assert ds.getncattr("completed") == "true" and len(ds.dimensions["time"]) == 101


def test_checkpoint_state_round_trips_arrays_and_attributes(tmp_path):
    target = tmp_path / "r.nc"
    checkpoint.start(target)
    arrays = {"g_pos": np.arange(6.0).reshape(2, 3), "step": np.int64(7)}
    attrs = {"seed": 3, "phi_s_mean": float("nan"), "name": "x",
             "momentum_change": np.array([1.0, -2.0, 3.0e-17]), "stat_jams": np.int64(4)}
    checkpoint.write_state(target, arrays, chunks=2, meta={"t_start": 0.0}, attrs=attrs,
                           hiding=np.array([0.5, np.nan]))
    got, chunks, meta, got_attrs, hiding = checkpoint.read_state(target)
    np.testing.assert_array_equal(got["g_pos"], arrays["g_pos"])
    assert int(got["step"]) == 7 and chunks == 2 and meta == {"t_start": 0.0}
    assert list(got_attrs) == list(attrs)
    np.testing.assert_array_equal(got_attrs["momentum_change"], attrs["momentum_change"])
    assert got_attrs["seed"] == 3 and np.isnan(got_attrs["phi_s_mean"])
    np.testing.assert_array_equal(hiding, [0.5, np.nan])
    assert not list(checkpoint.folder(target).glob(".*tmp"))  # no temporary file left
    checkpoint.remove(target)
    assert checkpoint.read_state(target) is None


def test_a_checkpoint_of_other_engine_arrays_is_refused_before_anything_changes():
    # (a checkpoint written before the contact capacity followed from the
    # mixture had 2 + 32 columns of cached contacts)
    from bedsim.edge.errors import InputError

    from .enginekit import MIXED_BED, sim_from_case_text

    sim = sim_from_case_text(MIXED_BED)
    arrays = sim.checkpoint_arrays()
    arrays["v_looked"] = arrays["v_looked"][:, :34]
    before = sim.pos.copy()
    arrays["g_pos"] = arrays["g_pos"] + 1.0
    with pytest.raises(InputError, match="v_looked.*another version of bedsim"):
        sim.restore(arrays)
    np.testing.assert_array_equal(sim.pos, before)

