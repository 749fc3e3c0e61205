"""Runtime guards: a NaN, or an overlap beyond ten contact tolerances,
stops a run with exit 1 and a message naming the grain, the step, its state
and its neighbour; the frames before it stay in the partial file."""

from __future__ import annotations

import os
import subprocess
import sys

import netCDF4
import numpy as np
import pytest

from bedsim.commands.run import CORRUPT_AT_FRAME
from bedsim.driver.guards import OVERLAP_TOLERANCES, first_fault
from tests.test_cli_run import CASE

L, W, TOL = 0.06, 0.04, 1e-9


def grains():
    """Three 5 mm grains: 0 and 1 touching across the edge x = 0 = L, 2 apart."""
    pos = np.array([[0.0001, 0.02, 0.0025], [L - 0.0049, 0.02, 0.0025], [0.03, 0.02, 0.0025]])
    return dict(pos=pos, vel=np.zeros((3, 3)), radius=np.full(3, 0.0025),
                state=np.array([4, 2, 1], dtype=np.int8),
                sup=np.array([[-1, -1], [2, -1], [-1, -1]]))


def fault(g, step=7, time=0.0007):
    return first_fault(g["pos"], g["vel"], g["radius"], g["state"], g["sup"], L, W, TOL, step,
                       time)


def test_a_sound_state_passes():
    assert fault(grains()) is None


def test_a_nan_names_the_grain_the_step_its_state_and_its_supports():
    g = grains()
    g["vel"][1, 0] = np.nan
    msg = fault(g)
    assert "grain 1 " in msg and "step 7" in msg and "moving_on_one_support" in msg
    assert "[2]" in msg  # its support


def test_an_overlap_across_the_periodic_edge_names_both_grains():
    g = grains()
    deep = 2 * OVERLAP_TOLERANCES * TOL
    g["pos"][1, 0] += deep
    msg = fault(g)
    assert "grain 0 (at_rest_able_to_move) overlaps grain 1 (moving_on_one_support)" in msg
    assert "step 7" in msg
    # within ten tolerances: the engine's own slack, not a fault
    g = grains()
    g["pos"][1, 0] += 0.5 * OVERLAP_TOLERANCES * TOL
    assert fault(g) is None


@pytest.mark.slow
@pytest.mark.parametrize("kind, words", [("nan", ["grain 5 ", "not a number"]),
                                         ("overlap", ["grain 5", "overlaps"])])
def test_a_broken_run_stops_with_exit_1_and_keeps_the_good_frames(kind, words, tmp_path):
    (tmp_path / "c.yaml").write_text(CASE)
    out = tmp_path / "r.nc"
    res = subprocess.run([sys.executable, "-m", "bedsim", "run", str(tmp_path / "c.yaml"),
                          "-o", str(out)], capture_output=True, text=True,
                         env=dict(os.environ, **{CORRUPT_AT_FRAME: f"4:5:{kind}"}))
    err = res.stderr.strip()
    assert res.returncode == 1, err
    assert "Traceback" not in err and len(err.splitlines()) <= 3
    for word in words + ["step 200 ", "r.nc.part"]:  # frame 4 of 0.005 s at 0.1 ms
        assert word in err, err
    assert not out.exists()
    with netCDF4.Dataset(f"{out}.part") as ds:
        assert len(ds.dimensions["time"]) == 4  # frames 0-3, all good
        assert ds.getncattr("completed") == "false"
        assert np.isfinite(ds["z"][:]).all()
