"""The numerical tilting board (`bedsim tilt-test`): closed-form pockets,
the floor, the engine's own motion at tilts either side of the pocket angle,
agreement of the exact and stepping methods on a built bed, the surface
definition against a brute-force oracle, and the command line."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import netCDF4
import numpy as np
import pytest
import xarray as xr
from scipy.optimize import nnls as scipy_nnls

from bedsim.commands.tilt import critical_tilt, pocket_angles, surface_mask
from tests.enginekit import particles, sim_from_case_text, sim_from_yaml

D = 0.01
CLIMB_OVER_ONE = math.degrees(math.atan(1 / math.sqrt(2)))  # 35.26 deg
SADDLE_OF_TWO = math.degrees(math.asin(1 / 3))  # 19.47 deg


def triplet_rows(first_deg):
    """Three touching equal fixed spheres on the floor, the first at
    ``first_deg`` from +x about the pocket centre, and a free equal sphere
    resting in their pocket."""
    rc = D / math.sqrt(3)
    rows = []
    for k in range(3):
        a = math.radians(first_deg + 120 * k)
        rows.append(dict(x=0.05 + rc * math.cos(a), y=0.05 + rc * math.sin(a), z=D / 2,
                         diameter=D, fixed="true"))
    rows.append(dict(x=0.05, y=0.05, z=D / 2 + D * math.sqrt(2 / 3), diameter=D))
    return rows


def scene(rows, extra=""):
    return sim_from_yaml("domain: {length: 0.1, width: 0.1}\nphysics: {drag: false}\n" + extra
                         + particles(*rows))


@pytest.mark.parametrize("first, expected, carriers", [
    (0.0, CLIMB_OVER_ONE, 1),     # one support straight downstream: it climbs over that one
    (180.0, SADDLE_OF_TWO, 2),    # one straight upstream: it rolls over the other two
])
def test_closed_form_pockets(first, expected, carriers):
    sim = scene(triplet_rows(first))
    exact, carried, top = pocket_angles(sim, "exact")
    assert top[3] and np.isnan(exact[:3]).all()  # fixed supports get NaN
    assert abs(exact[3] - expected) < 1e-9
    assert carried[3] == carriers
    stepped, _, _ = pocket_angles(sim, "stepping", 0.05)
    assert 0.0 <= stepped[3] - expected < 0.05 + 1e-9
    assert abs(stepped[3] - expected) < 0.1


def test_pocket_angle_depends_on_orientation_only_through_the_supports():
    """Turning the supports by 120 degrees gives the same pocket; turning
    by 60 degrees swaps the two closed-form cases."""
    a0, _, _ = pocket_angles(scene(triplet_rows(120.0)), "exact")
    a1, _, _ = pocket_angles(scene(triplet_rows(60.0)), "exact")
    assert abs(a0[3] - CLIMB_OVER_ONE) < 1e-9
    assert abs(a1[3] - SADDLE_OF_TWO) < 1e-9


def test_grain_alone_on_the_frictionless_floor_has_no_resistance():
    """The model has no friction: on the floor alone any tilt moves a grain,
    so its pocket angle is 0 (stepping: its first step)."""
    sim = scene([dict(x=0.05, y=0.05, z=D / 2, diameter=D)])
    exact, carried, top = pocket_angles(sim, "exact")
    assert top[0] and exact[0] == 0.0 and carried[0] == 1
    stepped, _, _ = pocket_angles(sim, "stepping", 0.05)
    assert stepped[0] == pytest.approx(0.05)


@pytest.mark.parametrize("first, angle", [(0.0, CLIMB_OVER_ONE), (180.0, SADDLE_OF_TWO)])
def test_engine_moves_the_grain_just_above_the_pocket_angle_only(first, angle):
    """The tilt test's onset is the engine's: with gravity tilted 0.3 degree
    below the pocket angle the grain stays put for 0.05 s; 0.3 degree above
    it leaves the pocket."""
    moved = {}
    for delta in (-0.3, 0.3):
        sim = scene(triplet_rows(first), extra=f"gravity: {{tilt_deg: {angle + delta}}}\n")
        start = sim.pos[3].copy()
        sim.advance(500)
        moved[delta] = float(np.linalg.norm(sim.pos[3] - start))
    assert moved[-0.3] < 1e-9
    assert moved[0.3] > 1e-5


@pytest.mark.slow
def test_critical_tilt_against_an_independent_scan():
    """Random pockets: the closed form equals the first tilt at which
    scipy's NNLS (an independent solver) can no longer balance the load."""
    rng = np.random.default_rng(3)
    lam = np.empty(8)
    checked = 0
    for _ in range(60):
        k = int(rng.integers(2, 6))
        nrm = rng.normal(size=(k, 3))
        nrm[:, 2] = np.abs(nrm[:, 2]) + 0.2
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        b, _ = critical_tilt(nrm, k, lam)
        tilts = np.radians(np.arange(0.0, 90.0, 0.01))
        rests = [scipy_nnls(nrm.T, np.array([-math.sin(t), 0.0, math.cos(t)]))[1] < 1e-9
                 for t in tilts]
        if not rests[0]:
            assert np.isnan(b)
            continue
        first_move = tilts[np.argmin(rests)] if not all(rests) else math.pi / 2
        first_deg = math.degrees(first_move)
        assert first_deg - 0.01 - 1e-6 <= math.degrees(b) <= first_deg + 1e-6
        checked += 1
    assert checked >= 15


BED = """\
    seed: 4
    domain: {length: 0.05, width: 0.04}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
    bed: {count: 220}
    physics: {drag: false}
    """


@pytest.fixture(scope="module")
def bed_sim():
    return sim_from_case_text(BED)


def test_exact_and_stepping_agree_on_a_built_bed(bed_sim):
    exact, carried, top = pocket_angles(bed_sim, "exact")
    stepped, _, top2 = pocket_angles(bed_sim, "stepping", 0.05)
    ok = np.isfinite(exact)
    assert (top == top2).all() and ok.sum() >= 10
    assert (np.isfinite(stepped) == ok).all()
    diff = stepped[ok] - exact[ok]
    assert diff.min() >= -1e-9 and diff.max() < 0.05 + 1e-9
    assert ((carried[ok] == 1) | (carried[ok] == 2)).all()
    assert 10.0 < np.median(exact[ok]) < 70.0


def test_surface_mask_against_brute_force(bed_sim):
    pos, r = bed_sim.pos, bed_sim.radius
    length, width = bed_sim.prm.length, bed_sim.prm.width
    mask = surface_mask(pos, r, length, width)
    n = len(r)
    for i in range(n):
        covered = False
        for j in range(n):
            if j == i:
                continue
            dx = (pos[j, 0] - pos[i, 0] + length / 2) % length - length / 2
            dy = (pos[j, 1] - pos[i, 1] + width / 2) % width - width / 2
            h2 = dx * dx + dy * dy
            if h2 < r[j] ** 2 and pos[j, 2] + math.sqrt(r[j] ** 2 - h2) > pos[i, 2] + r[i]:
                covered = True
                break
        assert mask[i] == (not covered), i
    assert 0 < mask.sum() < n


def test_grain_under_an_overhang_is_not_at_the_top():
    rows = triplet_rows(0.0) + [dict(x=0.05 + 0.3 * D, y=0.05, z=0.04, diameter=2 * D,
                                     fixed="true")]
    exact, _, top = pocket_angles(scene(rows), "exact")
    assert not top[3] and np.isnan(exact[3])


# -- command line ------------------------------------------------------------

def bedsim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bedsim", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd)


@pytest.fixture(scope="module")
def bed_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tilt")
    (folder / "c.yaml").write_text(textwrap.dedent(BED).replace("physics: {drag: false}\n", ""))
    res = bedsim("build-bed", folder / "c.yaml", "-o", folder / "bed.nc")
    assert res.returncode == 0, res.stderr
    return folder


@pytest.mark.slow
def test_cli_writes_a_tilt_file(bed_file, bed_sim):
    res = bedsim("tilt-test", bed_file / "bed.nc", "-o", bed_file / "t.nc", "-q")
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(bed_file / "t.nc") as ds:
        a = ds.pocket_angle.values
        assert ds.pocket_angle.attrs["units"] == "degree"
        ok = np.isfinite(a)
        assert ds.attrs["pocket_angle_median"] == pytest.approx(np.median(a[ok]))
        assert ds.attrs["pocket_angle_mean"] == pytest.approx(np.mean(a[ok]))
        assert ds.attrs["tilt_method"] == "exact" and ds.attrs["source_kind"] == "bed"
        assert "config" in ds.attrs and "bedsim_version" in ds.attrs
        assert (ds.diameter.values > 0).all()
        # the same bed as the in-memory one (floor grains fixed the same way)
        exact, _, _ = pocket_angles(bed_sim, "exact")
        np.testing.assert_array_equal(np.isfinite(exact), ok)
        np.testing.assert_allclose(a[ok], exact[ok], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_cli_case_file_form_and_determinism(bed_file):
    (bed_file / "tilt.yaml").write_text("tilt: {input: bed.nc, method: stepping, step_deg: 0.1}\n")
    res = bedsim("tilt-test", "tilt.yaml", "-o", "t2.nc", "-q", cwd=bed_file)
    assert res.returncode == 0, res.stderr
    res = bedsim("tilt-test", "tilt.yaml", "-o", "t3.nc", "-q", cwd=bed_file)
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(bed_file / "t2.nc") as a, xr.open_dataset(bed_file / "t3.nc") as b:
        assert a.attrs["tilt_method"] == "stepping" and a.attrs["tilt_step_deg"] == 0.1
        xr.testing.assert_identical(a.drop_attrs(), b.drop_attrs())
        assert {k: v for k, v in a.attrs.items() if k != "date_created"} == \
            {k: v for k, v in b.attrs.items() if k != "date_created"}


@pytest.mark.slow
@pytest.mark.parametrize("args, key", [
    (["missing.nc"], "missing.nc"),
    (["c.yaml"], "only 'name' and 'tilt' belong here"),   # a run's case file
    (["empty.yaml"], "tilt.input"),
    (["bed.nc", "--frame", "3"], "--frame"),
    (["bed.nc", "--step-deg", "0.1"], "tilt.step_deg"),
    (["bed.nc", "--set", "tilt.method=steping"], "tilt.method"),
])
def test_cli_bad_input_is_a_short_error(bed_file, args, key):
    (bed_file / "empty.yaml").write_text("name: nothing-to-tilt\n")
    res = bedsim("tilt-test", *args, "-o", "bad.nc", cwd=bed_file)
    assert res.returncode == 2, res.stderr
    assert key in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) <= 3
    assert not (bed_file / "bad.nc").exists()


def test_not_a_bedsim_file_is_rejected(tmp_path):
    with netCDF4.Dataset(tmp_path / "other.nc", "w") as ds:
        ds.createDimension("x", 2)
    res = bedsim("tilt-test", tmp_path / "other.nc", "-o", tmp_path / "t.nc")
    assert res.returncode == 2 and "config" in res.stderr
    assert not (tmp_path / "t.nc").exists()
