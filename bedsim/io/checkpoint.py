"""Checkpoints of a run, and the frames written before them
(docs/output.md, "Checkpoints and resume").

While a run writes ``RUN.nc.part`` it also keeps a folder ``RUN.nc.ckpt``
beside it:

- ``frames_000000.npz``, ``frames_000001.npz``, ...: the frames and flux bins
  of each flush, one file per flush, written before they are appended to the
  ``.part`` file;
- ``state.npz``: the whole state of the engine at the last checkpoint (a
  flush), the number of frame files it follows, and what the run file's
  attributes and hiding were then.

Every file here is written under a temporary name, synced to disk and
renamed, so a kill at any moment leaves the old file or the new one whole,
never half of one. The ``.part`` file itself can be left unreadable by a
kill inside its HDF5 write; ``--resume`` therefore rebuilds it from the
frame files the checkpoint follows, and goes on from the checkpoint. The
folder goes when the run is complete.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np

STATE = "state.npz"


def folder(target) -> Path:
    """The checkpoint folder of the run file ``target``."""
    return Path(f"{target}.ckpt")


def chunk_name(index: int) -> str:
    return f"frames_{index:06d}.npz"


def _write_atomic(path: Path, arrays: dict) -> None:
    """``np.savez`` of ``arrays`` into ``path``: a temporary file beside it,
    synced, then renamed over it (and the folder synced)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def start(target) -> None:
    """An empty checkpoint folder for a run starting afresh."""
    remove(target)
    folder(target).mkdir()


def remove(target) -> None:
    """The checkpoint folder of ``target`` removed (a complete run)."""
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(folder(target))


def write_chunk(target, index: int, frames: list, flux: list) -> None:
    """The frames (``RunWriter`` tuples: time, pos, vel, state, n_contacts,
    u_forcing, xu) and flux bins (t_end, flux, phi_s) of one flush."""
    arrays = {"flux": np.array(flux, dtype=float).reshape(-1, 3),
              "time": np.array([f[0] for f in frames], dtype=float),
              "u_forcing": np.array([f[5] for f in frames], dtype=float)}
    for k, name in ((1, "pos"), (2, "vel"), (3, "state"), (4, "n_contacts"), (6, "xu")):
        arrays[name] = np.stack([f[k] for f in frames]) if frames else np.zeros(0)
    _write_atomic(folder(target) / chunk_name(index), arrays)


def read_chunk(target, index: int):
    """The frames and flux bins of flush ``index``, as :func:`write_chunk`
    took them."""
    with np.load(folder(target) / chunk_name(index)) as z:
        frames = [(float(z["time"][k]), z["pos"][k], z["vel"][k], z["state"][k],
                   z["n_contacts"][k], float(z["u_forcing"][k]), z["xu"][k])
                  for k in range(len(z["time"]))]
        flux = [tuple(float(v) for v in row) for row in z["flux"]]
    return frames, flux


def _plain(value):
    """An attribute value as JSON can hold it (arrays and numpy scalars as
    lists and Python numbers); :func:`_typed` undoes it."""
    if isinstance(value, np.ndarray):
        return {"array": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, np.generic):
        return value.item()
    return value


def _typed(value):
    if isinstance(value, dict) and "array" in value:
        return np.array(value["array"], dtype=value["dtype"])
    return value


def write_state(target, arrays: dict, *, chunks: int, meta: dict, attrs: dict,
                hiding) -> None:
    """The checkpoint: the engine's ``arrays``
    (:meth:`bedsim.driver.simulation.Simulation.checkpoint_arrays`), the
    number of frame files written before it, the run's own ``meta`` (JSON
    values), the run file's attributes ``attrs`` and ``hiding`` then."""
    head = {"chunks": int(chunks), "meta": meta,
            "attrs": {k: _plain(v) for k, v in attrs.items()}}
    _write_atomic(folder(target) / STATE,
                  dict(arrays, hiding=np.asarray([] if hiding is None else hiding, dtype=float),
                       head=np.array(json.dumps(head))))


def has_state(target) -> bool:
    """Is there a checkpoint of ``target`` to resume from?"""
    return (folder(target) / STATE).exists()


def read_state(target):
    """The last checkpoint of ``target``: ``(arrays, chunks, meta, attrs,
    hiding)``, or None if there is none."""
    if not has_state(target):
        return None
    with np.load(folder(target) / STATE) as z:
        arrays = {k: z[k] for k in z.files if k not in ("head", "hiding")}
        head = json.loads(str(z["head"]))
        hiding = z["hiding"]
    attrs = {k: _typed(v) for k, v in head["attrs"].items()}
    return arrays, int(head["chunks"]), head["meta"], attrs, (hiding if hiding.size else None)


def stored_config(target) -> str | None:
    """The case (YAML) the checkpoint of ``target`` was written for, or
    None if there is no checkpoint (only the small header is read)."""
    if not has_state(target):
        return None
    with np.load(folder(target) / STATE) as z:
        return json.loads(str(z["head"]))["meta"].get("config")


def drop_chunks_from(target, index: int) -> None:
    """Frame files of flushes after the checkpoint (their frames come again)."""
    for path in folder(target).glob("frames_*.npz"):
        if int(path.stem.split("_")[1]) >= index:
            path.unlink()


def digest(array) -> str:
    """A short content hash of an array (the forcing samples, to check that
    a resumed run sees the series the checkpointed one saw)."""
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]
