"""``bedsim export``: the frames of a run (or bed) file as files that
particle viewers open: a ParaView time series (``pvd``) or extended XYZ for
OVITO (``xyz``). Reads output files only, like analyze (docs/export.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bedsim.edge.errors import InputError
from bedsim.io.export import (
    FRAME_DIGITS,
    frame_selection,
    made_by,
    output_stem,
    pvd_text,
    staged,
    vtu_text,
    xyz_frame,
)
from bedsim.io.netcdf import check_complete, open_netcdf

FORMATS = ("pvd", "xyz")


def _read(name, frames_spec, source, allow_partial, warn):
    """The file's frames as arrays, and its box and attributes."""
    with open_netcdf(name) as ds:
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
        check_complete(name, attrs, allow_partial, warn)
        if "time" not in ds.dimensions or "x" not in ds.variables:
            raise InputError(name, "time", "has no frames of grains: give a bed or run file")
        nt = len(ds.dimensions["time"])
        if nt == 0:
            raise InputError(name, "time", "the file has no frames")
        picked = frame_selection(frames_spec, nt, source)
        get = lambda v: np.asarray(ds[v][picked, :])  # noqa: E731
        data = {"time": np.asarray(ds["time"][picked], dtype=float),
                "pos": np.stack([get(v).astype(float) for v in ("x", "y", "z")], axis=2),
                "state": get("state").astype(np.int8)}
        if all(v in ds.variables for v in ("vx", "vy", "vz")):
            data["vel"] = np.stack([get(v).astype(float) for v in ("vx", "vy", "vz")], axis=2)
        else:
            data["vel"] = np.zeros_like(data["pos"])
        if "n_contacts" in ds.variables:
            data["n_contacts"] = get("n_contacts").astype(np.int16)
        diameter = np.asarray(ds["diameter"][:], dtype=float)
        fixed = (np.asarray(ds["fixed"][:]).astype(np.int8) if "fixed" in ds.variables
                 else np.zeros(len(diameter), np.int8))
        box = (float(attrs.get("domain_length", np.nan)), float(attrs.get("domain_width", np.nan)))
    return picked, data, diameter, fixed, box, attrs


def export(input_path, out_dir: Path, fmt: str, frames: str = ":", *, source="command line",
           allow_partial=False, warn=None) -> dict:
    """Write the selected frames of the bed or run file ``input_path`` into
    ``out_dir`` as ``fmt`` (``pvd``: ``STEM.pvd`` and ``STEM_NNNNNN.vtu``,
    NNNNNN the frame index in the file; ``xyz``: ``STEM.xyz``, every frame).
    The files appear only once all are written (in a temporary folder
    first); earlier exports of the same file and format are replaced.
    Returns ``{"files": [...], "frames": n}``."""
    name = str(input_path)
    picked, data, diameter, fixed, box, attrs = _read(name, frames, source, allow_partial, warn)
    stem = output_stem(name)
    made = made_by(name, "export", f"frames {frames}")
    radius = diameter / 2.0
    top = float(np.max(data["pos"][:, :, 2] + radius)) if radius.size else 0.0
    # an earlier pvd export's frames go, also those that this one does not write
    stale = f"{stem}_{FRAME_DIGITS}.vtu" if fmt == "pvd" else None
    with staged(out_dir, stem, fmt, stale) as (tmp, written):
        if fmt == "pvd":
            entries = []
            for k, frame in enumerate(picked):
                fields = {"radius": radius, "diameter": diameter, "state": data["state"][k],
                          "velocity": data["vel"][k], "fixed": fixed}
                if "n_contacts" in data:
                    fields["n_contacts"] = data["n_contacts"][k]
                fname = f"{stem}_{frame:06d}.vtu"
                (tmp / fname).write_text(vtu_text(data["pos"][k], fields,
                                                  f"{made}; frame {frame}, t = "
                                                  f"{data['time'][k]:.10g} s"))
                entries.append((float(data["time"][k]), fname))
                written.append(fname)
            (tmp / f"{stem}.pvd").write_text(pvd_text(entries, made))
            written.append(f"{stem}.pvd")
        else:
            with open(tmp / f"{stem}.xyz", "w") as fh:
                for k, frame in enumerate(picked):
                    cols = {"radius": radius, "diameter": diameter, "velo": data["vel"][k],
                            "state": data["state"][k], "fixed": fixed}
                    if "n_contacts" in data:
                        cols["n_contacts"] = data["n_contacts"][k]
                    fh.write(xyz_frame(data["pos"][k], cols, (box[0], box[1], top),
                                       float(data["time"][k]),
                                       {"frame": str(frame), "source": made}))
            written.append(f"{stem}.xyz")
    return {"files": [out_dir / f for f in written], "frames": len(picked)}
