"""The Python API: the functions the commands themselves call, for notebooks
and scripts (see docs/api.md).

Each takes and returns plain objects; errors in the input raise
:class:`bedsim.edge.errors.InputError` (the command line turns it into a
short message and exit status 2).
"""

from __future__ import annotations


def load_case(path, sets=()):
    """The validated case of a case file, with ``--set``-style overrides
    (``["time.duration=0.5", ...]``)."""
    from bedsim.edge.case import load_case as _load

    return _load(path, list(sets))


def build_bed(case, progress=None):
    """Build the bed a case describes (``bed.method``); a
    :class:`bedsim.build.bed.Bed`."""
    from bedsim.build.bed import build_bed as _build

    return _build(case, progress=progress)


def write_bed(path, bed, case):
    """Write a bed file (NetCDF) at ``path``."""
    from bedsim.io.netcdf import write_bed as _write

    _write(path, bed, case)


def run(case, output, bed=None, progress=None):
    """``bedsim run``: run the case from the bed file ``bed`` (else its
    ``scene.particles``, else a freshly built bed) and write the run file
    ``output``. Returns the finished :class:`bedsim.driver.simulation.Simulation`."""
    from bedsim.commands.run import execute

    return execute(case, output, bed_path=None if bed is None else str(bed), progress=progress)


def tilt_test(source, output, frame=-1, method="exact", step_deg=0.05):
    """``bedsim tilt-test``: pocket angles of the surface grains of frame
    ``frame`` of a bed or run file, written to the tilt file ``output``.
    Returns the summary (count, median, mean of the angles [deg])."""
    from bedsim.commands.tilt import tilt_test as _tilt
    from bedsim.edge.case import stored_cases, tool_options

    opts = {"input": str(source), "frame": frame, "method": method}
    if method == "stepping":
        opts["step_deg"] = step_deg
    return _tilt(str(source), output, tool_options("tilt", {"tilt": opts}, source="bedsim.api"),
                 stored_cases(source))


def analyze(runs, output, tilt_before=None, tilt_after=None, tau_c=0.06, bin_width=0.5,
            spin_up=None, fig10_grains="top"):
    """``bedsim analyze``: the summary table (summary.csv) and the paper's
    figures from run (and tilt) files into the folder ``output``.
    ``spin_up`` [s] overrides the runs' own ``flux.spin_up``;
    ``fig10_grains`` is ``top`` (the topmost grains, as in the paper) or
    ``free``."""
    from pathlib import Path

    from bedsim.analysis.summary import analyze as _analyze

    return _analyze([str(r) for r in runs], Path(output), tilt_before=tilt_before,
                    tilt_after=tilt_after, tau_c=tau_c, bin_width=bin_width, spin_up=spin_up,
                    fig10_grains=fig10_grains)


def export(source, output, format="pvd", frames=":"):
    """``bedsim export``: the frames ``frames`` (``START:STOP:STEP``) of a
    bed or run file as a ParaView time series (``pvd``) or extended XYZ
    (``xyz``) in the folder ``output``. Returns ``{"files": [...], "frames": n}``."""
    from pathlib import Path

    from bedsim.commands.export import export as _export
    from bedsim.edge.case import tool_options

    opts = tool_options("export", {"export": {"input": str(source), "format": format,
                                              "frames": str(frames)}}, source="bedsim.api")
    return _export(opts.input, Path(output), opts.format, opts.frames, source="bedsim.api")


def render(source, output, **options):
    """``bedsim render``: pictures (and with ``movie=True`` an MP4) of the
    frames of a bed or run file in the folder ``output``. ``options`` are the
    keys of the ``render`` section (``frames``, ``times``, ``event``,
    ``window``, ``color``, ``view``, ``size``, ``movie``, ``gif``, ``fps``,
    ``renderer``). Returns ``{"files": [...], "frames": n, "renderer": name}``."""
    from pathlib import Path

    from bedsim.analysis.render import render as _render
    from bedsim.edge.case import tool_options

    opts = tool_options("render", {"render": {"input": str(source), **options}},
                        source="bedsim.api")
    return _render(opts.input, Path(output), opts, source="bedsim.api")

