"""The ``bedsim`` command line: parses, validates at the edge, dispatches.

Exit status: 0 success; 2 bad usage, bad case file or bad input file (a
short message on stderr, no traceback, no output file); 75 a run stopped by
SIGTERM after a checkpoint (resubmit with ``--resume``); 130 the same after
SIGINT (Ctrl-C); 1 anything else.
"""

from __future__ import annotations

import os
import shlex
import signal
import sys
from pathlib import Path

import click

from bedsim.core.state import LOCKED
from bedsim.edge.errors import InputError

EXIT_INPUT = 2
EXIT_STOPPED = {signal.SIGTERM: 75, signal.SIGINT: 130}

_set_option = click.option(
    "--set", "sets", multiple=True, metavar="KEY=VALUE",
    help="Override a case-file key (YAML-typed value); may be repeated.")
_quiet_option = click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
_partial_option = click.option("--allow-partial", is_flag=True,
                               help="Accept run files of runs stopped before their end.")


def _fail(err: InputError):
    click.echo(f"bedsim: error: {err}", err=True)
    sys.exit(EXIT_INPUT)


def _note(message: str):
    click.echo(f"note: {message}", err=True)


def _writable(folder: Path, option: str) -> None:
    """Can a file be made in ``folder``? (Tried, not read off the mode bits,
    which do not bind root.)"""
    probe = folder / f".bedsim-probe-{os.getpid()}"
    try:
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise InputError(option, None, f"cannot write in folder '{folder}' "
                         f"({exc.strerror})") from None


def _same_file(a: Path, b) -> bool:
    b = Path(b)
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


def _output_path(path: str, option: str = "-o", inputs=()) -> Path:
    """The file to write: its folder exists and is writable, it is no
    folder, and neither it nor its partial file (``NAME.part``) is one of
    ``inputs`` (pairs of option and path, the path None where not given)."""
    out = Path(path)
    if not out.parent.is_dir():
        raise InputError(option, None, f"folder '{out.parent}' does not exist")
    if out.is_dir():
        raise InputError(option, None, f"'{out}' is a folder; give the name of a file to write")
    _writable(out.parent, option)
    for name, given in inputs:
        if given is not None and (_same_file(out, given) or _same_file(Path(f"{out}.part"),
                                                                      given)):
            raise InputError(option, None, f"'{out}' would overwrite the input {name} "
                             f"('{given}'); write to another name")
    return out


def _output_folder(path: str, option: str = "-o") -> Path:
    """The folder to write into: an existing folder, or one whose parent
    exists; writable either way."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(option, None, f"'{out}' exists and is not a folder")
    if not out.exists() and not out.parent.is_dir():
        raise InputError(option, None, f"folder '{out.parent}' does not exist")
    _writable(out if out.exists() else out.parent, option)
    return out


class _StopOnSignal:
    """While active, SIGTERM and SIGINT ask the run to stop instead of
    killing it: the run asks (a call) after each chunk of steps, writes a
    checkpoint and returns. ``signum`` is the signal that asked."""

    def __init__(self):
        self.signum = None
        self._old = {}

    def __call__(self) -> bool:
        return self.signum is not None

    def _ask(self, signum, _frame):
        self.signum = signum

    def __enter__(self):
        for sig in EXIT_STOPPED:
            self._old[sig] = signal.signal(sig, self._ask)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _progress(label: str, quiet: bool, unit: str = "grain", dt: float | None = None):
    """A tqdm progress callback on stderr, only when stderr is a terminal.
    With ``dt`` [s] the bar counts steps and shows the simulated time (tqdm
    adds the rate and the ETA)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=None, desc=label, unit=unit, file=sys.stderr, leave=False)

    def update(done, total):
        bar.total = total
        bar.n = done
        if dt is not None:
            bar.set_postfix_str(f"t={done * dt:.3f}/{total * dt:.3f} s", refresh=False)
        bar.refresh()

    return update, bar.close


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="bedsim")
def main():
    """bedsim: discrete-particle simulation of bedload transport
    (Schmeeckle & Nelson 2003)."""


@main.command("build-bed")
@click.argument("case_file", metavar="CASE.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="BED.nc", help="Bed file to write.")
@_set_option
@_quiet_option
def build_bed_cmd(case_file, output, sets, quiet):
    """Build a bed by sequential deposition and write it as BED.nc."""
    from bedsim.edge.case import load_case

    try:
        case = load_case(case_file, sets)
        if case.scene.particles is not None:
            raise InputError(case_file, "scene.particles",
                             "build-bed drops grains from 'grains' and 'bed'; remove 'scene'")
        out = _output_path(output, inputs=[("CASE.yaml", case_file)])
        from bedsim.edge.memory import check_memory

        check_memory(case, build=True)
    except InputError as err:
        _fail(err)
    from bedsim.build.bed import DepositionError, build_bed
    from bedsim.io.netcdf import write_bed

    update, close = _progress("build-bed", quiet)
    try:
        bed = build_bed(case, progress=update)
    except DepositionError as err:  # a limit of the builder, not bad input
        close()
        click.echo(f"bedsim: build-bed: {err}", err=True)
        sys.exit(1)
    finally:
        close()
    write_bed(out, bed, case)
    if not quiet:
        locked = int((bed.state == LOCKED).sum())
        click.echo(f"{out}: {bed.count} grains, D50 {bed.d50 * 1e3:.2f} mm by volume "
                   f"({bed.d50_number * 1e3:.2f} mm by number), "
                   f"top {float((bed.pos[:, 2] + bed.diameter / 2).max()) * 1e3:.1f} mm, "
                   f"{locked} locked", err=True)


@main.command("run")
@click.argument("case_file", metavar="CASE.yaml", type=click.Path(dir_okay=False))
@click.option("--bed", "bed_file", metavar="BED.nc", default=None,
              help="Start from this bed (or run) file instead of building one.")
@click.option("-o", "--output", required=True, metavar="RUN.nc", help="Run file to write.")
@_set_option
@_partial_option
@click.option("--resume", is_flag=True,
              help="Go on from the last checkpoint of RUN.nc.part (after a kill or a stop); "
                   "with none, start afresh.")
@_quiet_option
def run_cmd(case_file, bed_file, output, sets, allow_partial, resume, quiet):
    """Integrate every grain through time and write RUN.nc."""
    # HDF5 reads this once, when it starts: before netCDF4 is imported
    os.environ["HDF5_USE_FILE_LOCKING"] = "FALSE"
    from bedsim.commands.run import load_forcing, series_file
    from bedsim.edge.case import load_case
    from bedsim.io import checkpoint
    from bedsim.io.netcdf import is_partial, open_netcdf, partial_path

    try:
        case = load_case(case_file, sets)
        out = _output_path(output, inputs=[("--bed", bed_file), ("CASE.yaml", case_file),
                                           ("forcing.file", series_file(case))])
        from bedsim.edge.memory import check_memory

        check_memory(case, build=bed_file is None and case.scene.particles is None)
        load_forcing(case)  # a bad series file fails here, before anything is written
        if resume and not checkpoint.has_state(out):
            if out.exists() and not partial_path(out).exists():
                with open_netcdf(str(out)) as ds:
                    done = not is_partial(out, {k: ds.getncattr(k) for k in ds.ncattrs()})
                if done:
                    _note(f"{out} is complete: nothing to resume")
                    return
            _note(f"no checkpoint of {out} to resume from: the run starts afresh")
            resume = False
        if bed_file is not None and case.scene.particles is None and not resume:
            from bedsim.io.netcdf import grains_from_file

            grains_from_file(bed_file, case, allow_partial=allow_partial, warn=_note,
                             check_case=True)
    except InputError as err:
        _fail(err)
    from bedsim.commands.run import execute
    from bedsim.driver.guards import GuardError
    from bedsim.driver.simulation import Schedule

    update, close = _progress("run", quiet, unit="step", dt=case.time.dt)
    try:
        with _StopOnSignal() as stop:
            sim = execute(case, out, bed_path=bed_file, progress=update, allow_partial=True,
                          resume=resume, should_stop=stop)
    except InputError as err:  # found before anything is written: scene grains that
        _fail(err)            # overlap, a checkpoint of another case, the output's lock held
    except GuardError as err:
        close()
        click.echo(f"bedsim: run stopped: {err}; the frames before it are in "
                   f"{partial_path(out)}", err=True)
        sys.exit(1)
    finally:
        close()
    if stop.signum is not None and sim.step < Schedule.of(case).total:
        again = shlex.join(["bedsim", *sys.argv[1:]] + ([] if resume else ["--resume"]))
        click.echo(f"bedsim: {signal.Signals(stop.signum).name}: stopped at t = {sim.time:.6g} s "
                   f"after a checkpoint in {partial_path(out)}; go on with: {again}", err=True)
        sys.exit(EXIT_STOPPED[stop.signum])
    if not quiet:
        moving = int((sim.state <= 3).sum())
        click.echo(f"{out}: {len(sim.radius)} grains, {sim.time:.3f} s simulated, "
                   f"{moving} moving at the end", err=True)
    split = sim.stats_dict()["cluster_joins_refused"]
    if split:
        click.echo(f"bedsim: warning: touching moving grains were split between two clusters "
                   f"at {split} pair-steps (more touching grains than a cluster holds); where "
                   "such clusters press on each other transport can stall (docs/engine.md, "
                   "\"Size\")", err=True)


def _tool_options(section, inputs, listed_key, cli_sets, sets, raw=None):
    """The validated ``tilt`` / ``analyze`` options: from the case file when
    the one input is YAML (``raw``: its YAML, if parsed already), else from
    the output files named; command-line options (``cli_sets``) and
    ``--set`` apply on top."""
    from bedsim.edge.case import load_tool_file, tool_options
    from bedsim.io.netcdf import is_netcdf

    if len(inputs) == 1 and not is_netcdf(inputs[0]):
        opts = load_tool_file(inputs[0], section, list(sets) + cli_sets, raw)
        if getattr(opts, listed_key) is None:
            raise InputError(inputs[0], f"{section}.{listed_key}",
                             "required in a case file of this command (the file(s) to read)")
        return opts
    for path in inputs:
        if not is_netcdf(path):
            raise InputError(path, None, "not a NetCDF file (give one case file, or output files)")
    value = inputs[0] if listed_key == "input" else list(inputs)
    return tool_options(section, {section: {listed_key: value}}, source="command line",
                        sets=list(sets) + cli_sets)


def _option_sets(section, **given):
    """Command-line options as ``--set`` overrides of the section's keys."""
    return [f"{section}.{key}={value}" for key, value in given.items() if value is not None]


@main.command("tilt-test")
@click.argument("input_file", metavar="IN.nc|CASE.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="TILT.nc", help="Tilt file to write.")
@click.option("--frame", type=int, default=None,
              help="Frame of a run file (default: the last; negative counts from the end).")
@click.option("--method", type=click.Choice(["exact", "stepping"]), default=None,
              help="exact (closed form, default) or stepping (tilt in steps of --step-deg).")
@click.option("--step-deg", type=float, default=None, help="Tilt step of stepping [deg].")
@_set_option
@_partial_option
@_quiet_option
def tilt_cmd(input_file, output, frame, method, step_deg, sets, allow_partial, quiet):
    """Pocket friction angles of the surface grains of a bed or run file
    (the numerical tilting board)."""
    try:
        opts = _tool_options("tilt", [input_file], "input",
                             _option_sets("tilt", frame=frame, method=method, step_deg=step_deg),
                             sets)
        out = _output_path(output, inputs=[("IN.nc", opts.input), ("CASE.yaml", input_file)])
        from bedsim.commands.tilt import tilt_test
        from bedsim.edge.case import stored_cases

        summary = tilt_test(opts.input, out, opts, stored_cases(opts.input), allow_partial,
                            _note)
    except InputError as err:
        _fail(err)
    if not quiet:
        click.echo(f"{out}: {summary['pocket_angle_count']} grains at the top, pocket angle "
                   f"median {summary['pocket_angle_median']:.2f} deg, "
                   f"mean {summary['pocket_angle_mean']:.2f} deg ({opts.method})", err=True)


@main.command("analyze")
@click.argument("inputs", metavar="RUN.nc [RUN.nc ...] | CASE.yaml", nargs=-1, required=True,
                type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="OUTDIR",
              help="Folder for summary.csv and the figures (created if missing).")
@click.option("--tilt-before", default=None, metavar="TILT.nc",
              help="Tilt file of the bed before the flow.")
@click.option("--tilt-after", default=None, metavar="TILT.nc",
              help="Tilt file of the bed after the flow.")
@click.option("--tau-c", type=float, default=None,
              help="Critical Shields stress of the Fernandez-Luque & van Beek curve (0.06).")
@click.option("--bin-width", type=float, default=None, help="Width of the D/D50 bins (0.5).")
@click.option("--spin-up", type=float, default=None,
              help="Start of each run left out of its means [s] (default: the run's own).")
@click.option("--fig10-grains", type=click.Choice(["top", "free"]), default=None,
              help="Grains of fig10: top (at the top of the bed after the spin-up, default) "
                   "or free (every free grain).")
@_set_option
@_partial_option
@_quiet_option
def analyze_cmd(inputs, output, tilt_before, tilt_after, tau_c, bin_width, spin_up,
                fig10_grains, sets, allow_partial, quiet):
    """Summary table (printed and summary.csv) and the paper's figures
    from run and tilt files, or from the members of a sweep (SWEEP.yaml)."""
    try:
        given = _option_sets("analyze", tilt_before=tilt_before, tilt_after=tilt_after,
                             tau_c=tau_c, bin_width=bin_width, spin_up=spin_up,
                             fig10_grains=fig10_grains)
        raw = _yaml_input(inputs)
        sweep = _sweep_of(raw, inputs, sets)
        if sweep is not None:
            from bedsim.edge.case import tool_options

            opts = tool_options("analyze", {"analyze": {}}, source="command line", sets=given)
            runs, swept = [], (sweep.manifest, sweep.keys, sweep.name)
        else:
            opts = _tool_options("analyze", list(inputs), "runs", given, sets, raw)
            runs, swept = list(opts.runs), None
        out = _output_folder(output)
        from bedsim.analysis.summary import analyze, format_table

        summary = analyze(runs, out, tilt_before=opts.tilt_before,
                          tilt_after=opts.tilt_after, tau_c=opts.tau_c, bin_width=opts.bin_width,
                          allow_partial=allow_partial, spin_up=opts.spin_up, sweep=swept,
                          fig10_grains=opts.fig10_grains)
    except InputError as err:
        _fail(err)
    click.echo(format_table(summary))
    if not quiet:
        click.echo(f"{summary.csv}; figures: " + ", ".join(Path(f).name for f in summary.figures),
                   err=True)
        for note in summary.notes:
            click.echo(f"note: {note}", err=True)


def _yaml_input(inputs):
    """The parsed YAML of the one input when it is not NetCDF (a case or a
    sweep file, read once for both); else None."""
    from bedsim.edge.case import parse_yaml, read_case_text
    from bedsim.io.netcdf import is_netcdf

    if len(inputs) != 1 or is_netcdf(inputs[0]):
        return None
    return parse_yaml(read_case_text(inputs[0]), inputs[0])


def _sweep_of(raw, inputs, sets):
    """The sweep, when the one input (its YAML ``raw``) is a sweep file; else
    None."""
    from bedsim.edge.sweep import is_sweep_file, sweep_from_dict

    if raw is None or not is_sweep_file(raw):
        return None
    return sweep_from_dict(raw, inputs[0], sets)


@main.command("export")
@click.argument("input_file", metavar="IN.nc|CASE.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="OUTDIR",
              help="Folder for the files (created if missing).")
@click.option("--format", "fmt", type=click.Choice(["pvd", "xyz"]), default=None,
              help="pvd (ParaView time series, the default) or xyz (extended XYZ, for OVITO).")
@click.option("--frames", default=None, metavar="START:STOP:STEP",
              help="Frames to write (slice rules, or one frame; default: all).")
@_set_option
@_partial_option
@_quiet_option
def export_cmd(input_file, output, fmt, frames, sets, allow_partial, quiet):
    """Frames of a bed or run file as files for ParaView (pvd) or OVITO (xyz)."""
    try:
        opts = _tool_options("export", [input_file], "input",
                             _option_sets("export", format=fmt, frames=_yaml_text(frames)), sets)
        out = _output_folder(output)
        from bedsim.commands.export import export

        summary = export(opts.input, out, opts.format, opts.frames, allow_partial=allow_partial,
                         warn=_note)
    except InputError as err:
        _fail(err)
    if not quiet:
        files = summary["files"]
        click.echo(f"{out}: {_count(summary['frames'], 'frame')} in "
                   f"{_count(len(files), 'file')} "
                   f"({files[-1].name})", err=True)


@main.command("render")
@click.argument("input_file", metavar="IN.nc|CASE.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="OUTDIR",
              help="Folder for the pictures (created if missing).")
@click.option("--frames", default=None, metavar="START:STOP:STEP",
              help="Frames to draw (slice rules, or one frame; default: all).")
@click.option("--times", default=None, metavar="T1,T2,...", help="Times [s] to draw instead.")
@click.option("--event", is_flag=True,
              help="The frames around the largest flux peak (--window either side).")
@click.option("--window", type=float, default=None, help="Half-width of --event [s] (1).")
@click.option("--color", type=click.Choice(["state", "diameter", "speed", "hiding"]),
              default=None, help="Colour grains by (state).")
@click.option("--view", type=click.Choice(["oblique", "plan", "side"]), default=None,
              help="Point of view (oblique).")
@click.option("--size", default=None, metavar="WxH", help="Picture size in pixels (1280x720).")
@click.option("--movie", is_flag=True, help="Also an MP4 of the frames.")
@click.option("--gif", is_flag=True, help="Also an animated GIF.")
@click.option("--fps", type=float, default=None, help="Movie frames per second (25).")
@click.option("--renderer", type=click.Choice(["auto", "ovito", "spheres"]), default=None,
              help="OVITO's ray tracer, bedsim's sphere renderer, or auto (OVITO if it works).")
@_set_option
@_partial_option
@_quiet_option
def render_cmd(input_file, output, frames, times, event, window, color, view, size, movie, gif,
               fps, renderer, sets, allow_partial, quiet):
    """Pictures (and a movie) of the frames of a bed or run file."""
    try:
        # a flag not given leaves the case file's value (flags only switch on)
        given = dict(frames=_yaml_text(frames), times=_yaml_text(times), event=event or None,
                     window=window, color=color, view=view, size=_yaml_text(size),
                     movie=movie or None, gif=gif or None, fps=fps, renderer=renderer)
        opts = _tool_options("render", [input_file], "input",
                             _option_sets("render", **{k: _yaml_value(v) for k, v in
                                                       given.items()}), sets)
        out = _output_folder(output)
        from bedsim.analysis.render import render

        summary = render(opts.input, out, opts, allow_partial=allow_partial, warn=_note)
    except InputError as err:
        _fail(err)
    _note(f"{_count(summary['frames'], 'frame')} drawn by {summary['renderer']}")
    if not quiet:
        files = summary["files"]
        click.echo(f"{out}: {_count(len(files), 'file')} ({files[-1].name})", err=True)


TASK_INDEX_VARIABLES = ("SLURM_ARRAY_TASK_ID", "PBS_ARRAY_INDEX")


def _task_index(given, count, run_all):
    """The one member to run: ``--task-index``, else (unless ``--jobs`` or
    ``--scheduler`` asked for all) the job array's index variable; None for
    every member."""
    option = "--task-index"
    if given is None and not run_all:
        for var in TASK_INDEX_VARIABLES:
            text = os.environ.get(var, "").strip()
            if text:
                if not text.isdigit():
                    raise InputError(f"${var}", None, f"must be a whole number, got {text!r}")
                given, option = int(text), f"${var}"
                break
    if given is not None and not 0 <= given < count:
        raise InputError(option, None, f"must be in [0, {count - 1}] (the sweep has "
                         f"{_count(count, 'member')}), got {given}")
    return given


@main.command("sweep")
@click.argument("sweep_file", metavar="SWEEP.yaml", type=click.Path(dir_okay=False))
@click.option("--list", "list_only", is_flag=True,
              help="Print the members (index, overrides, seed, file, state) and stop.")
@click.option("--task-index", type=int, default=None, metavar="I",
              help="Run member I only (default: $SLURM_ARRAY_TASK_ID, then $PBS_ARRAY_INDEX).")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None, metavar="N",
              help="Run all members, N at a time as local processes.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run the members on this Dask scheduler ('local': a LocalCluster of "
                   "--jobs workers).")
@click.option("--prepare", is_flag=True,
              help="Build the shared bed(s) and the manifest only (before a job array).")
@_set_option
@_quiet_option
def sweep_cmd(sweep_file, list_only, task_index, jobs, scheduler, prepare, sets, quiet):
    """Run the members of a parameter sweep (docs/sweeps.md): all of them,
    or one job-array task's."""
    from bedsim.edge.sweep import load_sweep

    try:
        sweep = load_sweep(sweep_file, sets)
        run_all = jobs is not None or scheduler is not None
        if list_only or prepare:
            index = task_index
        else:
            index = _task_index(task_index, len(sweep.members), run_all)
        folder = sweep.output
        if folder.exists() and not folder.is_dir():
            raise InputError(sweep_file, "output", f"'{folder}' exists and is not a folder")
    except InputError as err:
        _fail(err)
    from bedsim.analysis.summary import format_table
    from bedsim.commands import sweep as runner

    note = (lambda _m: None) if quiet else _note
    if list_only:
        rows = []
        for m in sweep.members:
            state, _why = runner.member_state(runner.paths(folder, m.stem)[0], m.case.to_yaml())
            rows.append({"member": m.index, "overrides": m.overrides_text(), "seed": m.seed,
                         "file": f"{m.stem}.nc", "state": state})
        click.echo(format_table(rows, ("member", "overrides", "seed", "file", "state")))
        return
    if prepare:
        try:
            runner.prepare(sweep, note)
        except RuntimeError as err:
            click.echo(f"bedsim: sweep: {err}", err=True)
            sys.exit(1)
        runner.update_manifest(sweep)
        if not quiet:
            click.echo(f"{sweep.manifest}: {_count(len(sweep.members), 'member')}", err=True)
        return
    indices = [index] if index is not None else list(range(len(sweep.members)))
    try:
        results = runner.run_members(sweep, indices, jobs=jobs or 1, scheduler=scheduler,
                                     note=note)
    except InputError as err:  # a Dask scheduler that cannot be reached
        _fail(err)
    click.echo(format_table([{"member": r.index, "overrides": r.overrides, "status": r.status,
                        "wall_s": f"{r.wall_s:.1f}" if r.wall_s else "", "file": r.file,
                        "detail": r.detail} for r in results],
                            ("member", "overrides", "status", "wall_s", "file", "detail")))
    failed = [r for r in results if not r.ok]
    if failed:
        click.echo(f"bedsim: sweep: {_count(len(failed), 'member')} of {len(results)} did not "
                   f"finish: {', '.join(str(r.index) for r in failed)}", err=True)
        stopped = {r.status for r in failed} == {"stopped"} and len(results) == 1
        sys.exit(75 if stopped else 1)
    if not quiet:
        click.echo(f"{sweep.manifest}: {_count(len(results), 'member')} complete", err=True)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _yaml_text(value):
    """A command-line string as a quoted YAML string (None stays None)."""
    return None if value is None else "'" + str(value).replace("'", "''") + "'"


def _yaml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


if __name__ == "__main__":  # pragma: no cover
    main()
