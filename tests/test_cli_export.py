"""`bedsim export`: a run's frames as a ParaView time series and as extended
XYZ, read back and compared with the run file; bad input is refused."""

from __future__ import annotations

import textwrap
import xml.etree.ElementTree as ET

import netCDF4
import numpy as np
import pytest

from .test_cli_run import bedsim

CASE = textwrap.dedent("""\
    name: export-run
    seed: 4
    domain: {length: 0.04, width: 0.03}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.012}
    bed: {count: 60}
    forcing: {kind: constant, mean: 0.9}
    time: {dt: 1.0e-4, duration: 0.02, output_interval: 0.005}
    """)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export")
    (folder / "c.yaml").write_text(CASE)
    res = bedsim("run", folder / "c.yaml", "-o", folder / "r.nc", "--quiet")
    assert res.returncode == 0, res.stderr
    return folder / "r.nc"


def _frames(path):
    with netCDF4.Dataset(path) as ds:
        pos = np.stack([ds[v][:] for v in ("x", "y", "z")], axis=2)
        vel = np.stack([ds[v][:] for v in ("vx", "vy", "vz")], axis=2)
        return (np.asarray(ds["time"][:]), np.asarray(pos), np.asarray(vel),
                np.asarray(ds["state"][:]), np.asarray(ds["diameter"][:]),
                np.asarray(ds["fixed"][:]), float(ds.domain_length), float(ds.domain_width))


def _vtu_arrays(path):
    root = ET.parse(path).getroot()
    piece = root.find("UnstructuredGrid/Piece")
    n = int(piece.get("NumberOfPoints"))
    points = np.array(piece.find("Points/DataArray").text.split(), float).reshape(n, 3)
    data = {}
    for arr in piece.find("PointData"):
        comps = int(arr.get("NumberOfComponents"))
        kind = float if arr.get("type").startswith("Float") else int
        values = np.array([kind(v) for v in arr.text.split()])
        data[arr.get("Name")] = values.reshape(n, comps) if comps > 1 else values
    cells = {a.get("Name"): np.array(a.text.split(), int) for a in piece.find("Cells")}
    return points, data, cells


def test_pvd_series_holds_every_frame_of_the_run(run_file, tmp_path):
    t, pos, vel, state, diameter, fixed, _, _ = _frames(run_file)
    res = bedsim("export", run_file, "--format", "pvd", "-o", tmp_path / "vis")
    assert res.returncode == 0, res.stderr
    collection = ET.parse(tmp_path / "vis" / "r.pvd").getroot()
    entries = collection.findall("Collection/DataSet")
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(t, abs=1e-12)
    assert len(entries) == len(t) == 5
    assert "bedsim" in (tmp_path / "vis" / "r.pvd").read_text().split("\n")[1]  # provenance
    for k, e in enumerate(entries):
        points, data, cells = _vtu_arrays(tmp_path / "vis" / e.get("file"))
        np.testing.assert_allclose(points, pos[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(data["velocity"], vel[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(data["radius"], diameter / 2, rtol=1e-9)
        np.testing.assert_array_equal(data["state"], state[k])
        np.testing.assert_array_equal(data["fixed"], fixed)
        np.testing.assert_array_equal(cells["types"], 1)  # vertices
        np.testing.assert_array_equal(cells["offsets"], np.arange(1, len(diameter) + 1))
    assert np.ptp(state) > 0 or np.abs(vel).max() > 0  # something to see


def test_xyz_holds_the_selected_frames_with_radius_and_box(run_file, tmp_path):
    t, pos, vel, state, diameter, _, length, width = _frames(run_file)
    res = bedsim("export", run_file, "--format", "xyz", "--frames", "1::2", "-o", tmp_path)
    assert res.returncode == 0, res.stderr
    lines = (tmp_path / "r.xyz").read_text().splitlines()
    n = len(diameter)
    picked = [1, 3]
    assert len(lines) == len(picked) * (n + 2)
    for block, k in enumerate(picked):
        head = lines[block * (n + 2): block * (n + 2) + 2]
        assert int(head[0]) == n
        assert f"Time={t[k]:.10g}" in head[1] and f'frame="{k}"' in head[1]
        assert ("Properties=species:S:1:pos:R:3:radius:R:1:diameter:R:1:velo:R:3:state:I:1"
                in head[1])
        lattice = head[1].split('Lattice="')[1].split('"')[0].split()
        assert float(lattice[0]) == pytest.approx(length)
        assert float(lattice[4]) == pytest.approx(width)
        rows = np.array([r.split()[1:] for r in lines[block * (n + 2) + 2:(block + 1) * (n + 2)]],
                        float)
        np.testing.assert_allclose(rows[:, 0:3], pos[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(rows[:, 3], diameter / 2, rtol=1e-9)
        np.testing.assert_allclose(rows[:, 5:8], vel[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(rows[:, 8], state[k])


def test_a_second_export_replaces_the_first(run_file, tmp_path):
    assert bedsim("export", run_file, "-o", tmp_path).returncode == 0
    assert len(list(tmp_path.glob("r_*.vtu"))) == 5
    assert bedsim("export", run_file, "--frames", "-1", "-o", tmp_path).returncode == 0
    assert [p.name for p in tmp_path.glob("r_*.vtu")] == ["r_000004.vtu"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.pvd", "r_000004.vtu"]


def test_an_export_case_file_does_the_same(run_file, tmp_path):
    case = tmp_path / "e.yaml"
    case.write_text(f"export: {{input: {run_file}, format: xyz, frames: '0:2'}}\n")
    res = bedsim("export", case, "-o", tmp_path / "out")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "out" / "r.xyz").read_text().count("Properties=") == 2


@pytest.mark.parametrize("args, key", [
    (["--frames", "1:2:0"], "export.frames"),
    (["--frames", "a:b"], "export.frames"),
    (["--frames", "9"], "export.frames"),
    (["--frames", "7:"], "export.frames"),
    (["--format", "vtk"], "--format"),
])
def test_bad_export_options_are_refused(run_file, tmp_path, args, key):
    res = bedsim("export", run_file, *args, "-o", tmp_path / "out")
    assert res.returncode == 2, res.stderr
    assert key in res.stderr and "Traceback" not in res.stderr
    # (click's own usage errors put a blank line before their third line)
    assert len([line for line in res.stderr.splitlines() if line.strip()]) <= 3
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_a_partial_run_is_refused_unless_allowed(run_file, tmp_path):
    partial = tmp_path / "p.nc.part"
    partial.write_bytes(run_file.read_bytes())
    res = bedsim("export", partial, "-o", tmp_path / "out")
    assert res.returncode == 2 and "partial" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
    res = bedsim("export", partial, "--allow-partial", "-o", tmp_path / "out")
    assert res.returncode == 0 and "partial" in res.stderr
    assert (tmp_path / "out" / "p.pvd").exists()


def test_a_vtk_reader_opens_every_frame(run_file, tmp_path):
    import meshio

    t, pos, vel, state, diameter, _, _, _ = _frames(run_file)
    assert bedsim("export", run_file, "-o", tmp_path).returncode == 0
    for k in range(len(t)):
        mesh = meshio.read(tmp_path / f"r_{k:06d}.vtu")
        assert mesh.points.shape == (len(diameter), 3)
        assert [c.type for c in mesh.cells] == ["vertex"]
        assert {"radius", "diameter", "state", "velocity", "fixed", "n_contacts"} <= set(
            mesh.point_data)
        np.testing.assert_allclose(mesh.points, pos[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(mesh.point_data["velocity"], vel[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(mesh.point_data["state"].ravel(), state[k])
