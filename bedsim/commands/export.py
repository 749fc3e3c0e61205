"""``bedsim export``: the frames of a run (or bed) file as files that
particle viewers open: a ParaView time series (``pvd``) or extended XYZ for
OVITO (``xyz``). Reads output files only, like analyze (docs/export.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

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
from bedsim.io.netcdf import read_frames


def export(input_path, out_dir: Path, fmt: str, frames: str = ":", *, source="command line",
           allow_partial=False, warn=None) -> dict:
    """Write the selected frames of the bed or run file ``input_path`` into
    ``out_dir`` as ``fmt`` (``pvd``: ``STEM.pvd`` and ``STEM_NNNNNN.vtu``,
    NNNNNN the frame index in the file; ``xyz``: ``STEM.xyz``, every frame).
    The files appear only once all are written (in a temporary folder
    first); earlier exports of the same file and format are replaced.
    Returns ``{"files": [...], "frames": n}``."""
    name = str(input_path)
    f = read_frames(name, lambda times, ds: frame_selection(frames, len(times), source),
                    allow_partial, warn)
    stem = output_stem(name)
    made = made_by(name, "export", f"frames {frames}")
    radius = f.diameter / 2.0
    top = float(np.max(f.pos[:, :, 2] + radius)) if radius.size else 0.0
    # an earlier pvd export's frames go, also those that this one does not write
    stale = f"{stem}_{FRAME_DIGITS}.vtu" if fmt == "pvd" else None
    with staged(out_dir, stem, fmt, stale) as (tmp, written):
        if fmt == "pvd":
            entries = []
            for k, frame in enumerate(f.index):
                fields = {"radius": radius, "diameter": f.diameter, "state": f.state[k],
                          "velocity": f.vel[k], "fixed": f.fixed}
                if f.n_contacts is not None:
                    fields["n_contacts"] = f.n_contacts[k]
                fname = f"{stem}_{frame:06d}.vtu"
                (tmp / fname).write_text(vtu_text(f.pos[k], fields, f"{made}; frame {frame}, "
                                                  f"t = {f.time[k]:.10g} s"))
                entries.append((float(f.time[k]), fname))
                written.append(fname)
            (tmp / f"{stem}.pvd").write_text(pvd_text(entries, made))
            written.append(f"{stem}.pvd")
        else:
            with open(tmp / f"{stem}.xyz", "w") as fh:
                for k, frame in enumerate(f.index):
                    cols = {"radius": radius, "diameter": f.diameter, "velo": f.vel[k],
                            "state": f.state[k], "fixed": f.fixed}
                    if f.n_contacts is not None:
                        cols["n_contacts"] = f.n_contacts[k]
                    fh.write(xyz_frame(f.pos[k], cols, (f.length, f.width, top), float(f.time[k]),
                                       {"frame": str(frame), "source": made}))
            written.append(f"{stem}.xyz")
    return {"files": [out_dir / fname for fname in written], "frames": len(f.index)}
