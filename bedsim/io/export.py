"""Writers of particle files for visualisation programs: VTK XML (a ``.vtu``
unstructured grid of points per frame and a ``.pvd`` collection, for
ParaView) and extended XYZ (for OVITO). Plain text, no dependency; each file
carries a comment saying how it was made.

VTK XML: https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html
(``UnstructuredGrid``: ``Points``, ``Cells`` of type 1, ``VTK_VERTEX``, and
``PointData``; ``Collection`` of ``DataSet`` entries with a ``timestep``).
Extended XYZ: the atom count, then a comment line of ``key=value`` pairs
whose ``Properties`` names the columns (``name:type:count``, types ``S``,
``R``, ``I``), then one line per particle.
"""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from bedsim.edge.errors import InputError

_VTK_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int8): "Int8",
              np.dtype(np.int16): "Int16", np.dtype(np.int32): "Int32",
              np.dtype(np.int64): "Int64"}


def _comment(text: str) -> str:
    """An XML comment holding ``text`` (which may not contain ``--``: a
    command line's options are written ``- -format``)."""
    text = escape(text)
    while "--" in text:
        text = text.replace("--", "- -")
    return f"<!-- {text} -->"


def _ascii(values: np.ndarray) -> str:
    if values.dtype.kind == "f":
        return " ".join(f"{v:.10g}" for v in values.ravel())
    return " ".join(str(int(v)) for v in values.ravel())


def _data_array(name: str | None, values: np.ndarray) -> str:
    values = np.asarray(values)
    comps = 1 if values.ndim == 1 else values.shape[1]
    name_attr = f" Name={quoteattr(name)}" if name else ""
    return (f'<DataArray type="{_VTK_TYPES[values.dtype]}"{name_attr} '
            f'NumberOfComponents="{comps}" format="ascii">{_ascii(values)}</DataArray>')


def vtu_text(pos: np.ndarray, point_data: dict[str, np.ndarray], comment: str) -> str:
    """A VTK XML unstructured grid of the points ``pos`` (N, 3) [m], each a
    vertex cell, with the named point arrays ``point_data`` ((N,) or (N, k))."""
    n = len(pos)
    arrays = "\n".join(_data_array(k, v) for k, v in point_data.items())
    return f"""<?xml version="1.0"?>
{_comment(comment)}
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">
<UnstructuredGrid>
<Piece NumberOfPoints="{n}" NumberOfCells="{n}">
<Points>
{_data_array(None, np.asarray(pos, dtype=np.float64))}
</Points>
<Cells>
{_data_array("connectivity", np.arange(n, dtype=np.int64))}
{_data_array("offsets", np.arange(1, n + 1, dtype=np.int64))}
{_data_array("types", np.ones(n, dtype=np.int8))}
</Cells>
<PointData Scalars="radius">
{arrays}
</PointData>
</Piece>
</UnstructuredGrid>
</VTKFile>
"""


def pvd_text(entries: list[tuple[float, str]], comment: str) -> str:
    """A ParaView collection of ``(time [s], file name)`` entries."""
    rows = "\n".join(f'<DataSet timestep="{t:.10g}" group="" part="0" file={quoteattr(f)}/>'
                     for t, f in entries)
    return f"""<?xml version="1.0"?>
{_comment(comment)}
<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">
<Collection>
{rows}
</Collection>
</VTKFile>
"""


def _unquoted(value) -> str:
    """A value for a double-quoted comment-line field (no double quotes)."""
    return str(value).replace('"', "'").replace("\n", " ")


def xyz_frame(pos: np.ndarray, columns: dict[str, np.ndarray], box: tuple[float, float, float],
              time: float, info: dict[str, str]) -> str:
    """One frame of extended XYZ: species ``G`` (grain) and positions [m],
    then ``columns`` ((N,) or (N, k), float or integer), the box as the
    ``Lattice`` (periodic in x and y), the time [s] and ``info`` pairs."""
    n = len(pos)
    props = ["species:S:1", "pos:R:3"]
    blocks = [np.asarray(pos, dtype=float)]
    for name, values in columns.items():
        values = np.asarray(values)
        values2 = values.reshape(n, -1)
        props.append(f"{name}:{'R' if values.dtype.kind == 'f' else 'I'}:{values2.shape[1]}")
        blocks.append(values2)
    length, width, height = box
    head = (f'Lattice="{length:.10g} 0 0 0 {width:.10g} 0 0 0 {height:.10g}" '
            f'Properties={":".join(props)} Time={time:.10g} pbc="T T F"')
    head += "".join(f' {k}="{_unquoted(v)}"' for k, v in info.items())
    lines = [str(n), head]
    for i in range(n):
        cells = ["G"]
        for b in blocks:
            row = b[i]
            cells.extend(f"{v:.10g}" if b.dtype.kind == "f" else str(int(v)) for v in row)
        lines.append(" ".join(cells))
    return "\n".join(lines) + "\n"


def frame_selection(spec: str, nt: int, source: str, key: str = "export.frames") -> list[int]:
    """Frame indices of ``START:STOP:STEP`` (Python slice rules, each part
    optional; one integer is one frame) among ``nt`` frames; errors name
    ``source`` and ``key``."""
    parts = str(spec).split(":")
    try:
        if len(parts) == 1:
            k = int(parts[0])
            if not -nt <= k < nt:
                raise InputError(source, key, f"frame {k} is not in [0, {nt - 1}]")
            return [k % nt]
        if len(parts) > 3:
            raise ValueError
        start, stop, step = (int(p) if p.strip() else None for p in parts + [""] * (3 - len(parts)))
    except ValueError:
        raise InputError(source, key, f"must be START:STOP:STEP or one frame "
                         f"(integers, each optional), got {spec!r}") from None
    if step == 0:
        raise InputError(source, key, "STEP must not be 0")
    picked = list(range(nt))[slice(start, stop, step)]
    if not picked:
        raise InputError(source, key, f"selects no frame of the {nt}")
    return picked


FRAME_DIGITS = "[0-9]" * 6
"""Glob of the six-digit frame index in the names of per-frame files."""


def made_by(name, what: str, detail: str) -> str:
    """How a file made from output file ``name`` was made: the bedsim
    version, ``what`` (the command), the input's name and SHA-256 (first 16
    hex digits), ``detail`` and the command line."""
    from bedsim import __version__
    from bedsim.io.netcdf import command_line, file_digest

    return (f"bedsim {__version__} {what} of {Path(str(name)).name} (sha256 "
            f"{file_digest(name)}), {detail}; command: {command_line()}")


def output_stem(name) -> str:
    """The stem of the files made from output file ``name``: its name
    without ``.nc`` (and a partial file's ``.part``)."""
    return Path(str(name)).name.removesuffix(".part").removesuffix(".nc")


@contextmanager
def staged(out_dir: Path, stem: str, tag: str, stale: str | None = None):
    """A temporary folder inside ``out_dir`` for the files of one command,
    and the list of their names to fill in: ``with staged(...) as (tmp,
    written)``. On success the files matching the glob ``stale`` (an earlier
    run's) are removed and the written ones moved into ``out_dir``,
    replacing their namesakes; on an error ``out_dir`` is left as it was."""
    out_dir.mkdir(exist_ok=True)
    tmp = out_dir / f".{stem}.{tag}.{os.getpid()}.tmp"
    tmp.mkdir()
    written: list[str] = []
    try:
        yield tmp, written
        if stale is not None:
            for old in out_dir.glob(stale):
                old.unlink()
        for fname in written:
            os.replace(tmp / fname, out_dir / fname)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
