"""`bedsim build-bed` end to end: files, provenance, determinism, bad input."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from bedsim.edge.case import case_from_text, load_case

SMALL = textwrap.dedent("""\
    name: small
    seed: 3
    domain: {length: 0.06, width: 0.05}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.02}
    bed: {count: 250}
    """)


def bedsim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bedsim", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("build")
    case = folder / "small.yaml"
    case.write_text(SMALL)
    outs = []
    for name, extra in (("a.nc", []), ("b.nc", []), ("c.nc", ["--set", "seed=4"])):
        res = bedsim("build-bed", case, "-o", folder / name, *extra)
        assert res.returncode == 0, res.stderr
        outs.append(folder / name)
    return case, outs


@pytest.mark.slow
def test_bed_file_layout_and_provenance(built):
    case_path, (a, _b, _c) = built
    with xr.open_dataset(a) as ds:
        assert ds.sizes["time"] == 1 and ds.sizes["particle"] == 250
        for var in ("x", "y", "z", "vx", "vy", "vz", "state", "diameter", "fixed",
                    "u_forcing", "flux", "phi_s"):
            assert var in ds.variables
        assert ds["x"].dtype == np.float64 and ds["state"].dtype == np.int8
        assert ds["x"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
        assert set(np.unique(ds["state"].values)) <= {4, 5}
        assert list(ds["state"].attrs["flag_values"]) == [1, 2, 3, 4, 5]
        assert float(ds["time"][0]) == 0.0 and (ds["vx"].values == 0).all()
        for key in ("d50", "d50_number", "bedsim_version", "seed", "config", "Conventions",
                    "date_created"):
            assert key in ds.attrs
        assert ds.attrs["seed"] == 3
        d = ds["diameter"].values
        assert ds.attrs["d50_number"] == pytest.approx(np.median(d))
        assert ds.attrs["d50"] > ds.attrs["d50_number"]
        stored = case_from_text(ds.attrs["config"])
    assert stored == load_case(case_path)


def _content(path):
    with xr.open_dataset(path) as ds:
        attrs = {k: v for k, v in ds.attrs.items() if k != "date_created"}
        return {k: ds[k].values.copy() for k in ds.variables}, attrs


@pytest.mark.slow
def test_same_seed_same_file_other_seed_other_bed(built):
    _case, (a, b, c) = built
    va, aa = _content(a)
    vb, ab = _content(b)
    vc, _ac = _content(c)
    assert aa == ab
    for k in va:
        np.testing.assert_array_equal(va[k], vb[k], err_msg=k)
    assert not np.array_equal(va["x"], vc["x"])
    assert not np.array_equal(va["diameter"], vc["diameter"])
    # bit for bit, apart from the date_created string itself
    ra, rb = a.read_bytes(), b.read_bytes()
    assert len(ra) == len(rb)
    assert sum(x != y for x, y in zip(ra, rb)) <= len("2026-01-01T00:00:00+00:00")


BAD = [
    ("grains: {distribution: lognormal, mean: 0.005, std: -0.002}", "grains.std"),
    ("grains: {distribution: lognormal, mean: 0.005, std: 0.002, min: 0.01, max: 0.002}",
     "grains."),
    ("grains: {distribution: lognormal, mean: 0.005, std: 0.002, diameter: 0.005}",
     "grains.diameter"),
    ("grains: {distribution: uniform, diamter: 0.005}", "grains.diamter"),
    ("grains: {distribution: uniform, diameter: 0.0}", "grains.diameter"),
    ("grains: {distribution: uniform, diameter: 0.005}\nbed: {count: 0}", "bed.count"),
    ("grains: {distribution: uniform, diameter: 0.005}\nbed: {cuont: 10}", "bed.cuont"),
    ("grains: {distribution: uniform, diameter: 0.04}", "domain."),
    ("grains: {distribution: uniform, diameter: 0.005\n", "line"),
]


@pytest.mark.parametrize("body, key", BAD)
def test_bad_case_exits_2_with_short_message(tmp_path, body, key):
    case = tmp_path / "bad.yaml"
    case.write_text("domain: {length: 0.06, width: 0.05}\n" + body + "\n")
    out = tmp_path / "bed.nc"
    res = bedsim("build-bed", case, "-o", out)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert 1 <= len(lines) <= 3
    assert "bad.yaml" in res.stderr and key in res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [case]


def test_bad_override_and_bad_output_folder(tmp_path):
    case = tmp_path / "ok.yaml"
    case.write_text(SMALL)
    res = bedsim("build-bed", case, "-o", tmp_path / "x.nc", "--set", "bed.count=-5")
    assert res.returncode == 2 and "--set" in res.stderr and "bed.count" in res.stderr
    res = bedsim("build-bed", case, "-o", tmp_path / "missing" / "x.nc")
    assert res.returncode == 2 and "missing" in res.stderr
    res = bedsim("build-bed", tmp_path / "nope.yaml", "-o", tmp_path / "x.nc")
    assert res.returncode == 2 and "nope.yaml" in res.stderr and "Traceback" not in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.yaml"]


@pytest.mark.slow
def test_the_paper_mixture_whose_grain_touched_more_than_32_builds(tmp_path):
    # the paper mixture with seed 3 and 3300 grains puts one grain in touch
    # with more than 32 others, the engine's old fixed contact capacity (then
    # a DepositionError); the capacity now follows from the size range
    import netCDF4

    configs = Path(__file__).resolve().parent.parent / "configs"
    out = tmp_path / "bed.nc"
    res = subprocess.run([sys.executable, "-m", "bedsim", "build-bed",
                          str(configs / "paper_mixed.yaml"), "--set", "seed=3", "--set",
                          "bed.count=3300", "-o", str(out), "--quiet"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    with netCDF4.Dataset(out) as ds:
        n_contacts = ds["n_contacts"][0, :]
        assert len(n_contacts) == 3300
        assert n_contacts.max() > 32
