"""The built wheel holds every subpackage and data file, and works installed.

The wheel is built from a copy of the project (so the build leaves no
``build/`` folder in the working tree) and installed with ``pip install
--no-deps --target`` into a temporary folder: numpy, numba and the other
dependencies come from the running environment, the ``bedsim`` package from
that folder (a ``--system-site-packages`` venv would not see this virtualenv's
packages). Everything installed runs from a folder outside the source tree.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import bedsim

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "bedsim"
LAYERS = ("edge", "commands", "io", "build", "driver", "core", "analysis")

pytestmark = pytest.mark.slow


def source_files(pattern: str) -> list[str]:
    """Files of the source package matching ``pattern``, as wheel names."""
    return sorted(p.relative_to(ROOT).as_posix() for p in PACKAGE.rglob(pattern)
                  if "__pycache__" not in p.parts)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """Path of the wheel built from a copy of the project."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    src.mkdir()
    for f in ROOT.iterdir():  # pyproject.toml, README.md and any other top-level file
        if f.is_file():
            shutil.copy2(f, src / f.name)
    shutil.copytree(PACKAGE, src / "bedsim",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
    out = base / "dist"
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                           str(src)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    wheels = list(out.glob("bedsim-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """(target folder, environment, cwd outside the source tree) of the wheel's install."""
    target = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                           "--target", str(target), str(wheel)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    env = dict(os.environ, PYTHONPATH=str(target))
    env.pop("PYTHONHOME", None)
    cwd = tmp_path_factory.mktemp("elsewhere")
    return target, env, cwd


def test_wheel_holds_every_subpackage_and_data_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = sorted(p.parent.relative_to(ROOT).as_posix()
                      for p in PACKAGE.rglob("__init__.py") if "__pycache__" not in p.parts)
    for layer in LAYERS:  # the discovery below found the layers
        assert f"bedsim/{layer}" in packages
    missing = [f"{p}/__init__.py" for p in packages if f"{p}/__init__.py" not in names]
    assert not missing, f"subpackages missing from {wheel.name}: {missing}"
    # every module, also one in a folder that lacks an __init__.py
    missing = [f for f in source_files("*.py") if f not in names]
    assert not missing, f"modules missing from {wheel.name}: {missing}"
    data = source_files("analysis/data/*.csv")
    assert data, "no data files in the source tree"
    missing = [f for f in data if f not in names]
    assert not missing, f"data files missing from {wheel.name}: {missing}"


def test_installed_package_runs_outside_the_source_tree(installed):
    target, env, cwd = installed
    code = ("import bedsim, bedsim.analysis.transport_laws as laws, os; "
            "print(os.path.realpath(bedsim.__file__)); print(len(laws.load_mpm_1948()[0]))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    where, rows = proc.stdout.split()
    where = Path(where)
    assert where.is_relative_to(target.resolve()), where
    assert not where.is_relative_to(ROOT), where
    assert int(rows) > 0  # the packaged data file is read through importlib.resources


def test_installed_console_script_prints_the_version(installed):
    target, env, cwd = installed
    script = target / "bin" / "bedsim"
    assert script.is_file(), sorted(p.name for p in target.iterdir())
    for cmd in ([str(script), "--version"], [sys.executable, "-m", "bedsim", "--version"]):
        proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert bedsim.__version__ in proc.stdout, proc.stdout
