"""`bedsim sweep` and `bedsim analyze SWEEP.yaml`: expansion, hashing, job
arrays, skipping and resuming, failures, Dask, the shared bed's lock, and the
reduction of ensembles (docs/sweeps.md)."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import textwrap

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml
from click.testing import CliRunner

from bedsim.edge.cli import main
from bedsim.edge.errors import InputError
from bedsim.edge.sweep import member_hash, sweep_from_dict
from bedsim.io.netcdf import KILL_IN_FLUSH

# 150 grains, 0.02 s at 1 ms: about 2 s a member on a warm kernel cache
BASE = textwrap.dedent("""\
    name: small
    seed: 2
    domain: {length: 0.06, width: 0.04}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
    bed: {count: 150}
    forcing: {kind: synthetic, mean: 0.6}
    time: {dt: 1.0e-3, duration: 0.02, output_interval: 0.005}
    flux: {bin: 0.01}
    output: {flush_frames: 1}
    """)


def write(folder, name, text):
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def bedsim(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "bedsim", *map(str, args)], capture_output=True,
                          text=True, env=env, cwd=cwd)


def clean_env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("SLURM_ARRAY_TASK_ID", "PBS_ARRAY_INDEX", KILL_IN_FLUSH)}
    env.update(extra)
    return env


def sweep_of(folder, text, name="s.yaml"):
    (folder / "base.yaml").write_text(BASE)
    path = write(folder, name, text)
    return sweep_from_dict(yaml.safe_load(path.read_text()), str(path))


def manifest(folder):
    with (folder / "manifest.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------
# Expansion and names


def test_product_expands_in_order_with_seeds_innermost(tmp_path):
    sweep = sweep_of(tmp_path, """\
        base: base.yaml
        axes:
          forcing.scale: [1.0, 1.2]
          forcing.mean: {start: 0.5, stop: 0.7, num: 3}
        seeds: 2
        """)
    assert len(sweep.members) == 2 * 3 * 2
    got = [(m.overrides["forcing.scale"], m.overrides["forcing.mean"], m.seed)
           for m in sweep.members]
    want = [(s, u, seed) for s in (1.0, 1.2) for u in (0.5, 0.6, 0.7) for seed in (2, 3)]
    assert got == want
    assert [m.index for m in sweep.members] == list(range(12))
    for m in sweep.members:  # each member's case carries its values
        assert m.case.forcing.scale == m.overrides["forcing.scale"]
        assert m.case.forcing.mean == m.overrides["forcing.mean"]
        assert m.case.seed == m.seed and m.case.name == m.stem
    assert sweep.output == tmp_path / "s"


def test_zip_pairs_the_axes_and_ranges_keep_whole_numbers(tmp_path):
    sweep = sweep_of(tmp_path, """\
        base: base.yaml
        combine: zip
        axes:
          forcing.scale: [1.0, 1.1, 1.2]
          bed.count: {start: 100, stop: 200, num: 3}
        """)
    assert [(m.overrides["forcing.scale"], m.overrides["bed.count"]) for m in sweep.members] == \
        [(1.0, 100), (1.1, 150), (1.2, 200)]
    assert all(isinstance(m.overrides["bed.count"], int) for m in sweep.members)
    assert all(m.seed == 2 for m in sweep.members)


def test_names_hash_the_overrides_and_seed(tmp_path):
    sweep = sweep_of(tmp_path, """\
        base: base.yaml
        axes: {forcing.scale: [1.0, 1.2]}
        seeds: 2
        """)
    stems = [m.stem for m in sweep.members]
    assert len(set(stems)) == 4
    for m in sweep.members:
        assert m.stem == f"s_{m.index:03d}_{member_hash(m.overrides, m.seed)}"
    # the hash depends on the values and the seed, not on the order of the keys
    assert member_hash({"a": 1, "b": 2.5}, 3) == member_hash({"b": 2.5, "a": 1}, 3)
    assert member_hash({"a": 1}, 3) != member_hash({"a": 1}, 4)
    assert member_hash({"a": 1.0}, 3) != member_hash({"a": 1.1}, 3)
    # the same sweep read again names its members the same
    again = sweep_of(tmp_path, (tmp_path / "s.yaml").read_text())
    assert [m.stem for m in again.members] == stems


def test_shared_beds_follow_the_bed_keys_only(tmp_path):
    sweep = sweep_of(tmp_path, """\
        base: base.yaml
        axes:
          forcing.scale: [1.0, 1.2]
          bed.count: [100, 120]
        seeds: 2
        """)
    beds = {m.bed for m in sweep.members}
    assert len(beds) == 2  # one per bed.count, whatever the scale and seed
    for m in sweep.members:
        assert m.bed_case.bed.count == m.overrides["bed.count"]
        assert m.bed_case.seed == 2  # the base seed
    per = sweep_of(tmp_path, """\
        base: base.yaml
        axes: {forcing.scale: [1.0]}
        bed: per-member
        """, "p.yaml")
    assert per.members[0].bed is None


@pytest.mark.parametrize("text, key", [
    ("base: base.yaml\naxes: {forcing.scale: [1.0]}\nseeds: 2\ncombin: zip\n", "combin"),
    ("base: base.yaml\naxes: {forcing.scal: [1.0]}\n", "axes.forcing.scal"),
    ("base: base.yaml\naxes: {forcing.scale: []}\n", "axes.forcing.scale"),
    ("base: base.yaml\naxes: {forcing.scale: [1, 2], forcing.mean: [0.5]}\ncombine: zip\n",
     "axes.forcing.mean"),
    ("base: base.yaml\naxes: {forcing.scale: [1.0, -1.0]}\n", "axes.forcing.scale"),
    ("base: base.yaml\naxes: {forcing.scale: {start: 1, stop: 2}}\n", "axes.forcing.scale"),
    ("base: base.yaml\naxes: {forcing.scale: [1.0]}\nseeds: 0\n", "seeds"),
    ("base: missing.yaml\naxes: {forcing.scale: [1.0]}\n", "base"),
    ("axes: {forcing.scale: [1.0]}\n", "base"),
    ("base: base.yaml\naxes: {seed: [1, 2]}\n", "axes.seed"),
])
def test_bad_sweep_files_exit_2_naming_the_key(tmp_path, text, key):
    (tmp_path / "base.yaml").write_text(BASE)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        sweep_from_dict(yaml.safe_load(text), str(path))
    assert err.value.key == key
    res = CliRunner().invoke(main, ["sweep", str(path), "--list"])
    assert res.exit_code == 2
    message = res.output.strip()
    assert "bad.yaml" in message and key in message
    assert len(message.splitlines()) <= 3 and "Traceback" not in message
    assert not (tmp_path / "bad").exists()  # nothing written


def test_task_index_outside_the_sweep_is_exit_2(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    path = write(tmp_path, "s.yaml", "base: base.yaml\naxes: {forcing.scale: [1.0, 1.2]}\n")
    res = CliRunner().invoke(main, ["sweep", str(path), "--task-index", "2"])
    assert res.exit_code == 2 and "--task-index" in res.output and "[0, 1]" in res.output
    res = CliRunner(env={"SLURM_ARRAY_TASK_ID": "7"}).invoke(main, ["sweep", str(path)])
    assert res.exit_code == 2 and "SLURM_ARRAY_TASK_ID" in res.output


# --------------------------------------------------------------------------
# Running


SWEEP = """\
    base: base.yaml
    axes: {forcing.scale: [1.0, 1.3]}
    seeds: 2
    """


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A sweep of 4 members run with --jobs 2, and copies of its files."""
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "base.yaml").write_text(BASE)
    write(folder, "s.yaml", SWEEP)
    res = bedsim("sweep", folder / "s.yaml", "--jobs", "2", env=clean_env())
    assert res.returncode == 0, res.stderr + res.stdout
    shutil.copytree(folder / "s", folder / "jobs2")
    return folder, res


def run_files(folder):
    return sorted(p.name for p in folder.glob("s_*.nc"))


@pytest.mark.slow
def test_jobs_run_every_member_and_write_the_manifest(finished):
    folder, res = finished
    rows = manifest(folder / "s")
    assert [r["member"] for r in rows] == ["0", "1", "2", "3"]
    assert all(r["status"] == "done" for r in rows)
    assert [r["seed"] for r in rows] == ["2", "3", "2", "3"]
    assert rows[2]["overrides"] == "forcing.scale=1.3"
    assert run_files(folder / "s") == sorted(r["file"] for r in rows)
    for r in rows:
        with xr.open_dataset(folder / "s" / r["file"]) as ds:
            assert ds.attrs["completed"] == "true"
            stored = yaml.safe_load(ds.attrs["config"])
            assert stored["seed"] == int(r["seed"])
            assert stored["forcing"]["scale"] == float(r["overrides"].split("=")[1])
    # the members share the one bed
    assert len(list((folder / "s").glob("bed_*.nc"))) == 1
    for line in ("member", "status", "done"):
        assert line in res.stdout
    # the members open as one data set (dask)
    files = [folder / "s" / r["file"] for r in rows]
    with xr.open_mfdataset(files, combine="nested", concat_dim="member", data_vars="all",
                           coords="different", compat="equals", join="outer") as ds:
        assert ds.sizes["member"] == 4 and ds["x"].dims == ("member", "time", "particle")


@pytest.mark.slow
def test_a_rerun_skips_the_complete_members_and_resumes_a_killed_one(finished, tmp_path):
    folder, _ = finished
    work = tmp_path / "w"
    shutil.copytree(folder, work, ignore=shutil.ignore_patterns("jobs2"))
    out = work / "s"
    rows = manifest(out)
    killed = out / rows[1]["file"]
    killed.unlink()
    # member 1 dies inside its second flush, leaving a partial file and a checkpoint
    res = bedsim("sweep", work / "s.yaml", "--task-index", "1",
                 env=clean_env(**{KILL_IN_FLUSH: "2"}))
    assert res.returncode != 0
    assert not killed.exists() and (out / (killed.name + ".part")).exists()
    assert manifest(out)[1]["status"] == "failed"
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("s_*.nc")}
    res = bedsim("sweep", work / "s.yaml", env=clean_env())
    assert res.returncode == 0, res.stderr + res.stdout
    assert killed.exists()
    lines = {int(ln.split()[0]): ln for ln in res.stdout.splitlines()[2:]}
    assert "resumed" in lines[1] and " done " in lines[1]
    for i in (0, 2, 3):
        assert "skipped" in lines[i]
    after = {p.name: p.stat().st_mtime_ns for p in out.glob("s_*.nc")}
    assert all(after[name] == t for name, t in before.items())  # untouched
    assert all(r["status"] == "done" for r in manifest(out))
    # the resumed member is the member the uninterrupted sweep wrote
    with xr.open_dataset(killed) as a, xr.open_dataset(folder / "jobs2" / killed.name) as b:
        xr.testing.assert_identical(a.drop_attrs(), b.drop_attrs())


@pytest.mark.slow
def test_a_member_of_another_case_is_run_again(finished, tmp_path):
    folder, _ = finished
    work = tmp_path / "w"
    shutil.copytree(folder, work, ignore=shutil.ignore_patterns("jobs2"))
    rows = manifest(work / "s")
    # member 0's file now holds member 2's run
    shutil.copy(work / "s" / rows[2]["file"], work / "s" / rows[0]["file"])
    res = bedsim("sweep", work / "s.yaml", "--task-index", "0", env=clean_env())
    assert res.returncode == 0, res.stderr
    assert "another case" in res.stderr
    with xr.open_dataset(work / "s" / rows[0]["file"]) as ds:
        assert yaml.safe_load(ds.attrs["config"])["forcing"]["scale"] == 1.0


@pytest.mark.slow
@pytest.mark.parametrize("how", ["--task-index", "SLURM_ARRAY_TASK_ID", "PBS_ARRAY_INDEX"])
def test_one_array_task_runs_exactly_one_member(tmp_path, how):
    (tmp_path / "base.yaml").write_text(BASE)
    write(tmp_path, "s.yaml", SWEEP)
    if how == "--task-index":
        res = bedsim("sweep", tmp_path / "s.yaml", "--task-index", "2", env=clean_env())
    else:
        res = bedsim("sweep", tmp_path / "s.yaml", env=clean_env(**{how: "2"}))
    assert res.returncode == 0, res.stderr
    rows = manifest(tmp_path / "s")
    assert run_files(tmp_path / "s") == [rows[2]["file"]]
    assert [r["status"] for r in rows] == ["pending", "pending", "done", "pending"]


@pytest.mark.slow
def test_a_failing_member_is_reported_and_the_others_finish(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE.replace(
        "forcing: {kind: synthetic, mean: 0.6}", "forcing: {kind: series, file: good.csv}"))
    t = np.arange(0.0, 0.2, 0.001)
    (tmp_path / "good.csv").write_text("t,u\n" + "".join(f"{x:.3f},0.6\n" for x in t))
    (tmp_path / "bad.csv").write_text("t,u\n0.0,zero\n")
    write(tmp_path, "s.yaml", """\
        base: base.yaml
        axes: {forcing.file: [good.csv, bad.csv, good.csv]}
        combine: zip
        """)
    res = bedsim("sweep", tmp_path / "s.yaml", "--jobs", "2", env=clean_env())
    assert res.returncode == 1
    lines = {int(ln.split()[0]): ln for ln in res.stdout.splitlines()[2:]}
    assert "failed" in lines[1] and "exit 2" in lines[1] and "bad.csv" in lines[1]
    assert "done" in lines[0] and "done" in lines[2]
    assert "1 member of 3 did not finish: 1" in res.stderr
    assert [r["status"] for r in manifest(tmp_path / "s")] == ["done", "failed", "done"]


@pytest.mark.slow
def test_dask_local_cluster_writes_the_files_jobs_writes(finished, tmp_path):
    folder, _ = finished
    work = tmp_path / "w"
    work.mkdir()
    shutil.copy(folder / "base.yaml", work)
    shutil.copy(folder / "s.yaml", work)
    res = bedsim("sweep", work / "s.yaml", "--jobs", "2", env=clean_env())
    assert res.returncode == 0, res.stderr
    (work / "jobs").mkdir()
    for path in (work / "s").glob("s_*.nc"):  # the bed stays: both runs read the one bed
        shutil.move(path, work / "jobs" / path.name)
    res = bedsim("sweep", work / "s.yaml", "--scheduler", "local", "--jobs", "2",
                 env=clean_env())
    assert res.returncode == 0, res.stderr + res.stdout
    names = run_files(work / "s")
    assert names == run_files(work / "jobs") and len(names) == 4
    for name in names:
        a, b = netCDF4.Dataset(work / "s" / name), netCDF4.Dataset(work / "jobs" / name)
        try:
            attrs_a = {k: a.getncattr(k) for k in a.ncattrs() if k != "date_created"}
            attrs_b = {k: b.getncattr(k) for k in b.ncattrs() if k != "date_created"}
            assert set(attrs_a) == set(attrs_b)
            differ = [k for k in attrs_a if not np.array_equal(attrs_a[k], attrs_b[k])]
            assert differ == []
            assert set(a.variables) == set(b.variables)
            for v in a.variables:
                np.testing.assert_array_equal(a[v][:], b[v][:])
        finally:
            a.close()
            b.close()


@pytest.mark.slow
def test_two_array_tasks_started_together_build_the_shared_bed_once(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    write(tmp_path, "s.yaml", SWEEP)
    procs = [subprocess.Popen([sys.executable, "-m", "bedsim", "sweep", str(tmp_path / "s.yaml"),
                               "--prepare"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=clean_env()) for _ in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    built = [err.count("shared bed built") for _out, err in outs]
    there = [err.count("is there already") for _out, err in outs]
    assert sorted(built) == [0, 1] and sorted(there) == [0, 1]
    assert len(list((tmp_path / "s").glob("bed_*.nc"))) == 1
    assert [r["status"] for r in manifest(tmp_path / "s")] == ["pending"] * 4


# --------------------------------------------------------------------------
# Analysis of a sweep, on hand-made files


def hand_made_run(path, *, scale, seed, phi, dt=1e-3):
    """A minimal run file: 2 grains, 3 frames, 4 flux bins of constant phi_s."""
    config = {"name": path.stem, "seed": seed, "forcing": {"kind": "constant", "mean": 0.6,
                                                           "scale": scale},
              "time": {"dt": dt}}
    t = np.array([0.0, 0.5, 1.0])
    ds = xr.Dataset(
        {"diameter": ("particle", [0.005, 0.006]), "state": (("time", "particle"),
                                                             np.full((3, 2), 4)),
         "u_forcing": ("time", [0.6, 0.6, 0.6]), "hiding": ("particle", [0.5, 0.7]),
         "flux": ("flux_time", np.full(4, phi * 1e-4)), "phi_s": ("flux_time", np.full(4, phi))},
        coords={"time": t, "flux_time": [0.25, 0.5, 0.75, 1.0]},
        attrs={"d50": 0.0055, "tau_star": 0.1 * scale, "config": yaml.safe_dump(config),
               "spin_up": 0.0, "completed": "true", "name": path.stem, "seed": seed})
    ds.to_netcdf(path)


def test_analyze_on_a_sweep_reduces_the_seeds(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    write(tmp_path, "s.yaml", """\
        base: base.yaml
        axes: {forcing.scale: [1.0, 1.5]}
        seeds: 3
        bed: per-member
        """)
    res = CliRunner().invoke(main, ["sweep", str(tmp_path / "s.yaml"), "--prepare"])
    assert res.exit_code == 0, res.output
    rows = manifest(tmp_path / "s")
    phis = {0: 0.01, 1: 0.02, 2: 0.06, 3: 0.1, 4: 0.3, 5: 0.2}
    for r in rows:
        i = int(r["member"])
        hand_made_run(tmp_path / "s" / r["file"], scale=[1.0, 1.5][i // 3], seed=int(r["seed"]),
                      phi=phis[i])
    res = CliRunner().invoke(main, ["analyze", str(tmp_path / "s.yaml"), "-o",
                                    str(tmp_path / "an")])
    assert res.exit_code == 0, res.output
    with (tmp_path / "an" / "ensemble.csv").open(newline="") as fh:
        ens = list(csv.DictReader(fh))
    assert [e["forcing.scale"] for e in ens] == ["1.0", "1.5"]
    for e, members in zip(ens, ([0, 1, 2], [3, 4, 5])):
        x = np.array([phis[i] for i in members])
        assert int(e["n_members"]) == 3 and e["seeds"] == "2 3 4"
        np.testing.assert_allclose(float(e["phi_s_mean"]), x.mean(), rtol=1e-12)
        np.testing.assert_allclose(float(e["phi_s_mean_se"]), x.std(ddof=1) / np.sqrt(3),
                                   rtol=1e-12)
    with (tmp_path / "an" / "summary.csv").open(newline="") as fh:
        summary = list(csv.DictReader(fh))
    assert list(summary[0])[:4] == ["member", "forcing.scale", "seed", "time_dt"]
    assert [s["seed"] for s in summary] == ["2", "3", "4"] * 2
    assert all(float(s["time_dt"]) == 1e-3 for s in summary)
    with xr.open_dataset(tmp_path / "an" / "summary.nc") as ds:
        assert ds.sizes["member"] == 6
        np.testing.assert_array_equal(ds["forcing.scale"].values, [1.0] * 3 + [1.5] * 3)
        np.testing.assert_allclose(ds["phi_s_mean"].values, [phis[i] for i in range(6)])
    assert (tmp_path / "an" / "fig08_phi_tau.png").exists()
    # a member without its file is left out and said so
    (tmp_path / "s" / rows[5]["file"]).unlink()
    res = CliRunner().invoke(main, ["analyze", str(tmp_path / "s.yaml"), "-o",
                                    str(tmp_path / "an")])
    assert res.exit_code == 0 and "member 5" in res.output
    with (tmp_path / "an" / "ensemble.csv").open(newline="") as fh:
        assert [e["n_members"] for e in csv.DictReader(fh)] == ["3", "2"]


def test_set_applies_to_every_member_and_replaces_whole_sections(tmp_path):
    sweep = sweep_of(tmp_path, """\
        base: base.yaml
        set:
          forcing: {kind: sinusoid, mean: 1.0, period: 0.5}
          time.duration: 0.04
        axes: {forcing.amplitude: [0.0, 0.3]}
        """)
    for m, amplitude in zip(sweep.members, (0.0, 0.3)):
        assert m.case.forcing.kind == "sinusoid" and m.case.forcing.amplitude == amplitude
        assert m.case.forcing.intensity is None  # the base's synthetic keys went with it
        assert m.case.time.duration == 0.04
    for text, key in (("set: {forcing.scal: 1.0}", "set.forcing.scal"),
                      ("set: {time.dt: -1.0}", "set.time.dt"),
                      ("set: {seed: 3}", "set.seed")):
        with pytest.raises(InputError) as err:
            sweep_of(tmp_path, f"base: base.yaml\n{text}\naxes: {{forcing.scale: [1.0]}}\n",
                     "bad.yaml")
        assert err.value.key == key


def test_shipped_sweep_files_are_valid():
    from pathlib import Path

    from bedsim.edge.sweep import load_sweep

    folder = Path(__file__).resolve().parents[1] / "configs" / "sweeps"
    files = sorted(folder.glob("*.yaml"))
    assert len(files) >= 3
    for path in files:
        sweep = load_sweep(path)
        assert len(sweep.members) >= 20, path
        assert len({m.stem for m in sweep.members}) == len(sweep.members)


@pytest.mark.slow
def test_an_unreachable_scheduler_is_a_short_error(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    write(tmp_path, "s.yaml", "base: base.yaml\naxes: {forcing.scale: [1.0]}\nbed: per-member\n")
    res = bedsim("sweep", tmp_path / "s.yaml", "--scheduler", "tcp://127.0.0.1:9",
                 env=clean_env())
    assert res.returncode == 2, res.stderr
    assert "--scheduler" in res.stderr and "cannot reach" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) <= 3
    assert not list((tmp_path / "s").glob("*.nc"))


def test_the_shipped_series_case_reads_its_series():
    from pathlib import Path

    from bedsim.commands.run import load_forcing
    from bedsim.edge.case import load_case

    case = load_case(Path(__file__).resolve().parents[1] / "configs" /
                     "paper_uniform_series.yaml")
    forcing = load_forcing(case)
    # it covers the run and the advection across the box, on the forcing's
    # own 1 ms grid (the run's step is 2 ms)
    assert case.time.dt == pytest.approx(2e-3)
    assert forcing.kind == "series" and forcing.dt == pytest.approx(1e-3)
    assert (len(forcing.u) - 1) * forcing.dt >= case.time.duration + forcing.lag
    assert 1.1 < forcing.u_bar < 1.3 and np.isfinite(forcing.u).all()


def test_a_path_axis_names_the_member_as_the_sweep_file_gives_it(tmp_path):
    stems, files = [], []
    for where in ("a", "b"):
        folder = tmp_path / where
        folder.mkdir()
        (folder / "base.yaml").write_text(BASE.replace(
            "forcing: {kind: synthetic, mean: 0.6}", "forcing: {kind: series, file: u.csv}"))
        (folder / "u.csv").write_text("t,u\n0,0.5\n1,0.5\n")
        path = write(folder, "s.yaml", "base: base.yaml\naxes: {forcing.file: [u.csv]}\n")
        sweep = sweep_from_dict(yaml.safe_load(path.read_text()), str(path))
        stems.append(sweep.members[0].stem)
        files.append(sweep.members[0].case.forcing.file)
    assert stems[0] == stems[1]  # the same name in either folder
    assert files == [str(tmp_path / "a" / "u.csv"), str(tmp_path / "b" / "u.csv")]
