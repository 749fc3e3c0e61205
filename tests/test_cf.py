"""CF-1.10: compliance-checker, run offline, finds no error in bed, run and
tilt files but the two kept on purpose (docs/output.md, "CF conventions")."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

# elapsed simulated time in plain seconds, not a date (docs/output.md says why)
KEPT = {"time must be in a valid units format <unit> since <epoch> not s",
        "time does not have correct time units"}


def cf_errors(path: Path) -> list[str]:
    """The messages of compliance-checker's CF-1.10 high-priority results."""
    exe = Path(sys.executable).with_name("compliance-checker")
    res = subprocess.run([str(exe), "--test", "cf:1.10", "-f", "json", "-o", "-", str(path)],
                         capture_output=True, text=True)
    report = json.loads(res.stdout)["cf:1.10"]

    def walk(items):
        for item in items:
            yield from item["msgs"]
            yield from walk(item.get("children", []))

    return list(walk(report["high_priorities"]))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from tests.test_cli_run import CASE, bedsim

    folder = tmp_path_factory.mktemp("cf")
    (folder / "c.yaml").write_text(CASE.replace("duration: 0.05", "duration: 0.01"))
    for args in (["build-bed", "c.yaml", "-o", "bed.nc"],
                 ["run", "c.yaml", "--bed", "bed.nc", "-o", "run.nc"],
                 ["tilt-test", "bed.nc", "-o", "tilt.nc"]):
        res = bedsim(*[folder / a if a.endswith((".yaml", ".nc")) else a for a in args])
        assert res.returncode == 0, res.stderr
    return folder


@pytest.mark.slow
@pytest.mark.parametrize("name, kept", [("bed.nc", KEPT), ("run.nc", KEPT), ("tilt.nc", set())])
def test_cf_1_10_finds_no_error_but_those_kept_on_purpose(files, name, kept):
    assert set(cf_errors(files / name)) == kept


@pytest.mark.slow
def test_every_file_says_how_it_was_made(files):
    import netCDF4

    for name in ("bed.nc", "run.nc", "tilt.nc"):
        with netCDF4.Dataset(files / name) as ds:
            assert ds.getncattr("history").startswith("bedsim ")
            assert "bedsim" in ds.getncattr("source")
    with netCDF4.Dataset(files / "run.nc") as ds:
        assert ds.getncattr("input_files").startswith("bed.nc sha256:")
        assert ds.getncattr("grains_from") == "bed file"
        history = ds.getncattr("history").split()
        assert "--bed" in history and "-o" not in history  # its own name is not in it
    with netCDF4.Dataset(files / "tilt.nc") as ds:
        assert not Path(ds.getncattr("source").split()[-1]).is_absolute()
        assert ds.getncattr("input_files").startswith("bed.nc sha256:")
