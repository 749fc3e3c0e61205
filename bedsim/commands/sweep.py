"""``bedsim sweep``: run the members of a validated sweep (docs/sweeps.md).

Every member is one ``bedsim run`` in its own process, from a case file
written beside its run file (``STEM.yaml``, the member's resolved case, so
that it can be rerun by hand), with its messages in ``STEM.log``. The same
command runs a member whether it is one task of a job array, one of
``--jobs N`` local processes or a task on a Dask cluster, so every way
gives the same files.

Before a member runs, its file says what is left to do (:func:`member_state`):

- ``done``: the run file is complete and its stored case is the member's:
  skipped;
- ``stale``: complete, but of another case (an upgrade changed a default,
  the base changed): run again, and said so;
- ``partial``: a killed or stopped run with a checkpoint of this case:
  resumed (``run --resume``); a partial run without one, or of another
  case, starts afresh;
- ``new``: never run.

A shared bed (``bed: shared``) is built once per set of bed keys, under a
file lock (``flock``, released by the system if its holder dies), so that
array tasks started together wait for the one that builds it.

The manifest (``manifest.csv`` in the output folder: member, overrides,
seed, file, status, wall_s) is rewritten under its own lock whenever a
member ends, so concurrent array tasks each record their own row.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from bedsim.edge.errors import InputError
from bedsim.io import checkpoint
from bedsim.io.netcdf import is_partial, open_netcdf, partial_path

MANIFEST_COLUMNS = ("member", "overrides", "seed", "file", "status", "wall_s")
CONNECT_TIMEOUT_S = 10
BEDSIM = [sys.executable, "-m", "bedsim"]


@dataclass
class Result:
    """What became of one member in this invocation."""

    index: int
    overrides: str
    file: str
    status: str         # done, skipped, failed, stopped
    detail: str = ""    # what was done or went wrong, one line
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status in ("done", "skipped")


def paths(output: Path, stem: str) -> tuple[Path, Path, Path]:
    """(run file, case file, log file) of a member or bed named ``stem``."""
    return output / f"{stem}.nc", output / f"{stem}.yaml", output / f"{stem}.log"


def _stored(path: Path) -> tuple[str | None, bool]:
    """(the stored case, whether the file is complete) of a bed or run file."""
    try:
        with open_netcdf(str(path)) as ds:
            attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
    except Exception:  # an unreadable file is one to redo
        return None, False
    return (str(attrs["config"]) if "config" in attrs else None), not is_partial(path, attrs)


def member_state(run_file: Path, case_yaml: str) -> tuple[str, str]:
    """(``done`` | ``stale`` | ``partial`` | ``fresh`` | ``new``, a note):
    what is left to do for the run file of the case ``case_yaml``.
    ``fresh``: a partial run that cannot be resumed (no checkpoint, or one
    of another case) and starts afresh."""
    if run_file.exists():
        config, complete = _stored(run_file)
        if complete and config == case_yaml:
            return "done", "complete"
        if complete:
            return "stale", "its file holds another case: run again"
    if checkpoint.has_state(run_file):
        if checkpoint.stored_config(run_file) == case_yaml:
            return "partial", "resumed from its checkpoint"
        return "fresh", "its checkpoint is of another case: started afresh"
    if partial_path(run_file).exists():
        return "fresh", "partial, with no checkpoint: started afresh"
    return "new", ""


def _write_text(path: Path, text: str) -> None:
    """Write ``text`` under a temporary name and rename it into place, so a
    reader never sees half a file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8", newline="")
    os.replace(tmp, path)


@contextlib.contextmanager
def _locked(path: Path):
    """Hold an exclusive flock on ``path`` (waiting for it)."""
    with open(path, "a+") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def run_command(cmd: list[str], log: str) -> tuple[int, float]:
    """Run ``cmd`` with its stdout and stderr in the file ``log``; returns
    (exit status, wall time [s]). A SIGTERM or SIGINT to this process is
    passed on, so a stopped member checkpoints as ``bedsim run`` does.
    (Top level, so that a Dask worker can import and call it.)"""
    start = time.perf_counter()
    with open(log, "w", encoding="utf-8") as fh:
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT)
        old = {}

        def forward(signum, _frame):
            proc.send_signal(signum)

        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGINT):
                old[sig] = signal.signal(sig, forward)
        try:
            rc = proc.wait()
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)
    return rc, time.perf_counter() - start


def _last_line(log: Path) -> str:
    try:
        lines = [ln for ln in log.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except OSError:
        return ""
    errors = [ln for ln in lines if ln.startswith("bedsim:")]
    return (errors or lines or [""])[-1].strip()


def ensure_bed(output: Path, stem: str, bed_case, note) -> Path:
    """The shared bed ``stem`` in ``output``, built now unless a complete
    bed of the same case is there; one process builds it while others wait
    on its lock. Raises RuntimeError if the build fails."""
    bed, case_file, log = paths(output, stem)
    text = bed_case.to_yaml()
    with _locked(output / f"{stem}.lock"):
        config, complete = _stored(bed) if bed.exists() else (None, False)
        if complete and config == text:
            note(f"{bed.name}: the shared bed is there already")
            return bed
        if bed.exists():
            note(f"{bed.name}: holds another case: built again")
        _write_text(case_file, text)
        rc, wall = run_command(BEDSIM + ["build-bed", str(case_file), "-o", str(bed), "--quiet"],
                               str(log))
        if rc != 0:
            raise RuntimeError(f"building the shared bed {bed.name} failed (exit {rc}: "
                               f"{_last_line(log)}; see {log})")
        note(f"{bed.name}: shared bed built in {wall:.1f} s")
    return bed


def shared_beds(members) -> dict:
    """The shared beds the members need, each once: stem -> its case."""
    return {m.bed: m.bed_case for m in members if m.bed is not None}


def prepare(sweep, note) -> list[Path]:
    """Build every shared bed of the sweep (``bedsim sweep --prepare``)."""
    sweep.output.mkdir(parents=True, exist_ok=True)
    return [ensure_bed(sweep.output, stem, case, note)
            for stem, case in shared_beds(sweep.members).items()]


@dataclass(frozen=True)
class Job:
    """One member ready to run: the command, and what it is for."""

    index: int
    cmd: tuple[str, ...]
    log: str
    run_file: str
    why: str


def plan(sweep, member, note) -> Job | Result:
    """What to do for ``member``: a :class:`Job`, or a skipped :class:`Result`."""
    run_file, case_file, log = paths(sweep.output, member.stem)
    text = member.case.to_yaml()
    state, why = member_state(run_file, text)
    if state == "done":
        return Result(member.index, member.overrides_text(), run_file.name, "skipped", why)
    if state in ("stale", "fresh"):
        note(f"member {member.index} ({run_file.name}): {why}")
        if state == "fresh":
            checkpoint.remove(run_file)
            partial_path(run_file).unlink(missing_ok=True)
    _write_text(case_file, text)
    cmd = BEDSIM + ["run", str(case_file), "-o", str(run_file), "--quiet"]
    if member.bed is not None:
        cmd += ["--bed", str(paths(sweep.output, member.bed)[0])]
    if state == "partial":
        cmd.append("--resume")
    return Job(member.index, tuple(cmd), str(log), str(run_file), why or state)


def finish(job: Job, member, rc: int, wall: float) -> Result:
    """The :class:`Result` of a job that ended with exit status ``rc``."""
    name = Path(job.run_file).name
    if rc == 0 and Path(job.run_file).exists():
        return Result(member.index, member.overrides_text(), name, "done", job.why, wall)
    status = "stopped" if rc in (75, 130) else "failed"
    detail = f"exit {rc}: {_last_line(Path(job.log))} (log: {Path(job.log).name})"
    return Result(member.index, member.overrides_text(), name, status, detail, wall)


def _read_manifest(path: Path) -> dict[int, dict]:
    if not path.exists():
        return {}
    with path.open(newline="", encoding="utf-8") as fh:
        return {int(r["member"]): r for r in csv.DictReader(fh) if r.get("member", "").isdigit()}


def update_manifest(sweep, results=()) -> Path:
    """Rewrite ``manifest.csv`` (under its lock) with every member of the
    sweep: the status and wall time of ``results``, the earlier row's for
    the others (``pending`` for a member the file does not list yet)."""
    path = sweep.manifest
    sweep.output.mkdir(parents=True, exist_ok=True)
    new = {r.index: r for r in results}
    with _locked(sweep.output / "manifest.lock"):
        old = _read_manifest(path)
        rows = []
        for m in sweep.members:
            file = f"{m.stem}.nc"
            row = {"member": m.index, "overrides": m.overrides_text(), "seed": m.seed,
                   "file": file, "status": "pending", "wall_s": ""}
            before = old.get(m.index)
            if before is not None and before.get("file") == file:
                row["status"], row["wall_s"] = before.get("status", "pending"), before.get(
                    "wall_s", "")
            if m.index in new:
                r = new[m.index]
                row["status"] = r.status if r.status != "skipped" else "done"
                if r.status != "skipped" or not row["wall_s"]:
                    row["wall_s"] = f"{r.wall_s:.2f}" if r.wall_s else row["wall_s"]
            rows.append(row)
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, fieldnames=MANIFEST_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
        _write_text(path, text.getvalue())
    return path


def run_members(sweep, indices, *, jobs=1, scheduler=None, note=print) -> list[Result]:
    """Run the members ``indices`` of the sweep: shared beds first, then the
    members, ``jobs`` at a time as local processes, or as tasks of the Dask
    scheduler ``scheduler`` (an address, or ``local`` for a LocalCluster of
    ``jobs`` workers). Returns one :class:`Result` per member, in order; a
    failed member does not stop the others."""
    members = [sweep.members[i] for i in indices]
    sweep.output.mkdir(parents=True, exist_ok=True)
    results: dict[int, Result] = {}
    bed_errors: dict[str, str] = {}  # why a shared bed could not be built
    for stem, case in shared_beds(members).items():
        try:
            ensure_bed(sweep.output, stem, case, note)
        except RuntimeError as err:
            bed_errors[stem] = str(err)
    todo: list[tuple[Job, object]] = []
    for m in members:
        if m.bed in bed_errors:
            results[m.index] = Result(m.index, m.overrides_text(), f"{m.stem}.nc", "failed",
                                      bed_errors[m.bed])
            continue
        planned = plan(sweep, m, note)
        if isinstance(planned, Result):
            results[m.index] = planned
        else:
            todo.append((planned, m))
    update_manifest(sweep, results.values())

    def done(job, member, rc, wall):
        result = finish(job, member, rc, wall)
        results[member.index] = result
        update_manifest(sweep, [result])

    if scheduler is not None and todo:
        _run_dask(todo, scheduler, jobs, done)
    elif todo:
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = [(pool.submit(run_command, list(job.cmd), job.log), job, m)
                       for job, m in todo]
            for future, job, m in futures:
                done(job, m, *future.result())
    return [results[i] for i in indices]


def _client(scheduler, jobs):
    """(a Dask client, the LocalCluster it runs on or None); a scheduler
    that cannot be reached is an :class:`InputError` naming it."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("--scheduler", None, "needs dask.distributed: "
                         "pip install 'dask[distributed]'") from None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError("--scheduler", None, f"cannot reach the Dask scheduler "
                         f"{scheduler!r} within {CONNECT_TIMEOUT_S} s "
                         f"({type(exc).__name__})") from None


def _run_dask(todo, scheduler, jobs, done) -> None:
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, jobs)
    try:
        futures = {client.submit(run_command, list(job.cmd), job.log, pure=False,
                                 key=f"bedsim-member-{job.index}-{os.getpid()}"): (job, m)
                   for job, m in todo}
        for future in as_completed(futures):
            job, m = futures[future]
            try:
                rc, wall = future.result()
            except Exception as exc:  # the worker died or could not run it
                Path(job.log).write_text(f"bedsim: the Dask task failed: {exc}\n")
                rc, wall = 1, 0.0
            done(job, m, rc, wall)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
