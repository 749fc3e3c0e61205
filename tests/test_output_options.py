"""`output.compression` and `output.variables`: smaller run files, the same values."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from bedsim.edge.case import case_from_text
from bedsim.edge.errors import InputError
from tests.test_cli_run import CASE, bedsim

SHORT = CASE.replace("duration: 0.05", "duration: 0.02")


def with_output(text):
    return SHORT.replace("output: {flush_frames: 3}", f"output: {{flush_frames: 3, {text}}}")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("output")
    cases = {"plain": with_output("compression: 0"), "zlib": with_output("compression: 6"),
             "lean": with_output("variables: [x, y, z, state]")}
    for name, text in cases.items():
        (folder / f"{name}.yaml").write_text(text)
        res = bedsim("run", folder / f"{name}.yaml", "-o", folder / f"{name}.nc")
        assert res.returncode == 0, res.stderr
    return folder


@pytest.mark.slow
def test_compression_keeps_every_value_and_makes_the_file_smaller(runs):
    with xr.open_dataset(runs / "plain.nc") as a, xr.open_dataset(runs / "zlib.nc") as b:
        assert set(a.variables) == set(b.variables)
        for v in a.variables:
            np.testing.assert_array_equal(a[v].values, b[v].values)
        assert b["x"].encoding.get("zlib") and not a["x"].encoding.get("zlib")
    assert (runs / "zlib.nc").stat().st_size < 0.9 * (runs / "plain.nc").stat().st_size


@pytest.mark.slow
def test_variables_keeps_only_those_named_and_the_readers_still_work(runs, tmp_path):
    with xr.open_dataset(runs / "lean.nc") as lean, xr.open_dataset(runs / "plain.nc") as full:
        for v in ("vx", "vy", "vz", "n_contacts", "xu"):
            assert v in full.variables and v not in lean.variables
        for v in ("x", "y", "z", "state", "flux", "phi_s", "hiding"):
            np.testing.assert_array_equal(lean[v].values, full[v].values)
    res = bedsim("analyze", runs / "lean.nc", "-o", tmp_path / "an")
    assert res.returncode == 0, res.stderr
    res = bedsim("tilt-test", runs / "lean.nc", "-o", tmp_path / "tilt.nc")
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("text, words", [
    ("variables: [x, y, state]", "must keep z"),
    ("variables: [x, y, z, state, speed]", "unknown name 'speed'"),
    ("variables: [x, y, z, state, x]", "twice"),
    ("compression: 10", "<= 9"),
])
def test_bad_output_options_name_the_key(text, words):
    with pytest.raises(InputError) as err:
        case_from_text(with_output(text), source="c.yaml")
    assert err.value.key.startswith("output.") and words in err.value.message
