"""The members of a sweep as one data set (``bedsim analyze SWEEP.yaml``).

Reads the sweep's ``manifest.csv`` (written by ``bedsim sweep``: member,
overrides, seed, file, status, wall_s) and the member files it lists. The
swept values, the seed and the time step of each member are read from the
case stored in its run file, not from the manifest, so that the table says
what each run actually was.

- :func:`member_columns`: the columns a member adds to ``summary.csv``:
  ``member``, one per swept key (named by the key, e.g. ``forcing.scale``),
  ``seed`` and ``time_dt`` [s];
- :func:`reduce_ensembles`: members that share every swept value (an
  ensemble over seeds) reduced to a count, a mean and a standard error
  (sample standard deviation over sqrt(n); NaN for one member) of each of
  :data:`ENSEMBLE_QUANTITIES` (``ensemble.csv``);
- :func:`sweep_dataset`: the summary along a ``member`` dimension, with
  the swept keys, the seed and the time step as coordinates
  (``summary.nc``).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from bedsim.edge.errors import InputError

MANIFEST = "manifest.csv"
ENSEMBLE_FILE = "ensemble.csv"
DATASET_FILE = "summary.nc"

#: Per-member quantities an ensemble reduces (mean and standard error).
ENSEMBLE_QUANTITIES = ("tau_star", "phi_s_mean", "q_mean_m2_s", "u_mean_m_s", "u_std_m_s",
                       "fraction_moving_mean", "hiding_median", "hiding_median_top", "lag_s")


def read_manifest(path) -> list[dict]:
    """The rows of a sweep's ``manifest.csv``; a missing or malformed one
    is an :class:`InputError`."""
    path = Path(path)
    if not path.exists():
        raise InputError(str(path), None, "no manifest: run the sweep (bedsim sweep) first, "
                         "or its --prepare")
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for column in ("member", "file", "status"):
        if rows and column not in rows[0]:
            raise InputError(str(path), column, "column missing: not a bedsim sweep manifest")
    return rows


def member_files(manifest, notes) -> list[tuple[int, Path]]:
    """(member index, run file) of each member of the manifest whose run
    file exists; ``notes`` is told of the others."""
    folder = Path(manifest).parent
    found = []
    for row in read_manifest(manifest):
        path = folder / row["file"]
        if path.exists():
            found.append((int(row["member"]), path))
        else:
            notes.append(f"member {row['member']} ({row['file']}): no run file "
                         f"(status {row['status']}), left out")
    if not found:
        raise InputError(str(manifest), None, "no member has a run file yet")
    return found


def lookup(config: dict | None, key: str):
    """The value of the dotted case key ``key`` in a stored case (NaN if
    absent)."""
    node = config or {}
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return math.nan
        node = node[part]
    return node


def member_columns(member: int, config: dict | None, keys) -> dict:
    """The sweep's columns of one member's row (see the module docstring)."""
    row = {"member": int(member)}
    row.update({k: lookup(config, k) for k in keys})
    row["seed"] = lookup(config, "seed")
    row["time_dt"] = lookup(config, "time.dt")
    return row


def columns(keys) -> tuple[str, ...]:
    """The leading columns of a sweep's ``summary.csv``."""
    return ("member", *keys, "seed", "time_dt")


def ensemble_columns(keys) -> tuple[str, ...]:
    return (*keys, "n_members", "seeds",
            *[c for q in ENSEMBLE_QUANTITIES for c in (q, f"{q}_se")])


def _mean_se(values) -> tuple[float, float]:
    x = np.asarray([v for v in values if isinstance(v, (int, float)) and math.isfinite(v)],
                   dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    se = float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan
    return float(x.mean()), se


#: Per-member columns an ensemble takes from its first member: they describe
#: the forcing, the same for every seed of a point (fig13 reads them).
FIRST_MEMBER_COLUMNS = ("forcing_kind", "amplitude")


def groups(rows, keys) -> list[list[int]]:
    """The indices of ``rows`` that share every swept value (an ensemble),
    one list per distinct combination in order of first appearance."""
    found: dict[str, list[int]] = {}
    for i, row in enumerate(rows):
        found.setdefault(json.dumps([row.get(k) for k in keys], default=str), []).append(i)
    return list(found.values())


def reduce_ensembles(rows, keys) -> list[dict]:
    """One row per ensemble of :func:`groups`: the swept values,
    ``n_members``, ``seeds`` (space-separated), the first member's
    :data:`FIRST_MEMBER_COLUMNS`, and for each quantity ``Q`` of
    :data:`ENSEMBLE_QUANTITIES` its mean ``Q`` and standard error ``Q_se``
    over the members (finite values only)."""
    out = []
    for indices in groups(rows, keys):
        members = [rows[i] for i in indices]
        reduced = {k: members[0].get(k) for k in (*keys, *FIRST_MEMBER_COLUMNS)}
        reduced["n_members"] = len(members)
        reduced["seeds"] = " ".join(str(m.get("seed")) for m in members)
        for q in ENSEMBLE_QUANTITIES:
            reduced[q], reduced[f"{q}_se"] = _mean_se([m.get(q) for m in members])
        out.append(reduced)
    return out


def ensemble_label(row, keys) -> str:
    """A legend label of an ensemble: its swept values."""
    return ", ".join(f"{k}={row.get(k)}" for k in keys) or "all members"


def ensemble_title(name, ensembles) -> str:
    """The title of a sweep's figures: its name and the members per point."""
    counts = sorted({int(e["n_members"]) for e in ensembles})
    each = (f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}-{counts[-1]}")
    return f"sweep {name}: mean of {each} member(s) per point, ± 1 standard error"


def sweep_dataset(rows, keys, cols) -> xr.Dataset:
    """The summary rows along a ``member`` dimension: the swept keys, the
    seed and the time step as coordinates, the other numeric columns of
    ``cols`` as variables."""
    index = np.array([r["member"] for r in rows], dtype=np.int64)
    coords = {"member": index}
    for k in (*keys, "seed", "time_dt"):
        values = [r.get(k) for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            coords[k] = ("member", np.asarray(values))
        else:
            coords[k] = ("member", np.asarray([str(v) for v in values]))
    data = {}
    for c in cols:
        if c in coords or c == "member":
            continue
        values = [r.get(c) for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            data[c] = ("member", np.asarray(values, dtype=float))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["title"] = "bedsim analyze: the members of a sweep"
    return ds
