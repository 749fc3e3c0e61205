"""Velocity series files for ``forcing.kind: series``: CSV or NetCDF.

:func:`read_series` reads and validates one file; the commands hand its
samples to :func:`bedsim.core.forcing.make_forcing`
(:func:`bedsim.commands.run.load_forcing`).
"""

from __future__ import annotations

import csv
import os

import numpy as np

from bedsim.edge.errors import InputError
from bedsim.io.netcdf import is_netcdf

KEY = "forcing.file"
"""The case key every error about a series file names."""


# --------------------------------------------------------------------------
# Reading a series
# --------------------------------------------------------------------------

def read_series(file: str) -> tuple[np.ndarray, np.ndarray]:
    """Read and validate a velocity series.

    Returns ``(t, u)``, float64 arrays of shape (n,), n >= 2: ``t`` [s] shifted
    so that ``t[0] == 0`` (the series' first sample is forcing time 0),
    strictly increasing, and ``u`` [m/s] unscaled; all finite. Every problem
    is an ``InputError(file, "forcing.file", reason)``.
    """
    file = str(file)
    if not os.path.isfile(file):
        raise InputError(file, KEY, "no such file")
    t, u = _read_netcdf(file) if is_netcdf(file) else _read_csv(file)
    if t.shape != u.shape or t.ndim != 1:
        raise InputError(file, KEY, f"time and u must be 1-D of equal length, got shapes "
                         f"{t.shape} and {u.shape}")
    if len(t) < 2:
        raise InputError(file, KEY, f"needs at least 2 samples, got {len(t)}")
    bad = ~(np.isfinite(t) & np.isfinite(u))
    if bad.any():
        raise InputError(file, KEY, f"sample {int(np.argmax(bad)) + 1} is not finite "
                         "(t and u must be numbers)")
    steps = np.diff(t)
    if not (steps > 0).all():
        k = int(np.argmax(~(steps > 0)))
        raise InputError(file, KEY, f"t must be strictly increasing; sample {k + 2} "
                         f"(t = {t[k + 1]:.6g} s) does not follow t = {t[k]:.6g} s")
    return t - t[0], u


def _read_csv(file: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        with open(file, newline="", encoding="utf-8-sig") as fh:
            rows = [r for r in csv.reader(fh)
                    if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    except UnicodeDecodeError:
        raise InputError(file, KEY, "is not a text CSV file (and not NetCDF)") from None
    except (OSError, csv.Error) as exc:
        raise InputError(file, KEY, f"cannot read it as CSV ({exc})") from None
    if not rows:
        raise InputError(file, KEY, "is empty; expected a header row t,u and samples")
    header = [c.strip().lower() for c in rows[0]]
    it = next((header.index(n) for n in ("t", "time") if n in header), None)
    iu = header.index("u") if "u" in header else None
    if it is None or iu is None:
        raise InputError(file, KEY, f"the header row must name columns t (or time) and u, got "
                         f"{','.join(c.strip() for c in rows[0])!r}")
    t = np.empty(len(rows) - 1)
    u = np.empty(len(rows) - 1)
    for k, row in enumerate(rows[1:]):
        try:
            t[k] = float(row[it])
            u[k] = float(row[iu])
        except (ValueError, IndexError):
            raise InputError(file, KEY, f"data row {k + 1} ({','.join(row)!r}) does not have "
                             "numbers in columns t and u") from None
    return t, u


def _read_netcdf(file: str) -> tuple[np.ndarray, np.ndarray]:
    import netCDF4

    try:
        ds = netCDF4.Dataset(file, "r")
    except OSError as exc:
        raise InputError(file, KEY, f"cannot open it as NetCDF ({exc})") from None
    try:
        names = ds.variables
        tname = next((n for n in ("time", "t") if n in names), None)
        if tname is None or "u" not in names:
            raise InputError(file, KEY, "a NetCDF series needs variables time and u, found "
                             + (", ".join(names) or "none"))
        t = np.ma.filled(np.ma.asarray(ds.variables[tname][:], dtype=np.float64), np.nan)
        u = np.ma.filled(np.ma.asarray(ds.variables["u"][:], dtype=np.float64), np.nan)
    finally:
        ds.close()
    return np.ravel(t) if t.ndim == 0 else t, np.ravel(u) if u.ndim == 0 else u
