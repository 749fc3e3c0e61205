"""`bedsim render`: frames drawn where the grains are, in the colours of the
legend, at the size asked; a movie of them; bad input refused."""

from __future__ import annotations

import textwrap
from types import SimpleNamespace

import numpy as np
import pytest

from bedsim.analysis.render import STATE_COLOURS, Colouring, draw_frame, read_frames
from bedsim.analysis.spheres import AMBIENT, LIGHT
from bedsim.edge.case import case_from_text
from bedsim.io.netcdf import write_bed

from .test_cli_export import run_file  # noqa: F401  (the module's small run)
from .test_cli_run import bedsim

THREE = textwrap.dedent("""\
    name: three-grains
    seed: 1
    domain: {length: 0.06, width: 0.04}
    grains: {distribution: uniform, diameter: 0.008}
    bed: {count: 3}
    forcing: {kind: constant, mean: 0.5}
    time: {dt: 1.0e-4, duration: 0.01, output_interval: 0.005}
    """)

# three grains of known place, size and state (1 free, 4 resting, 5 locked)
POS = np.array([[0.012, 0.010, 0.004], [0.030, 0.026, 0.004], [0.048, 0.015, 0.006]])
DIAMETER = np.array([0.008, 0.010, 0.012])
STATE = np.array([1, 4, 5], np.int8)


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    folder = tmp_path_factory.mktemp("three")
    case = case_from_text(THREE)
    bed = SimpleNamespace(pos=POS, diameter=DIAMETER, fixed=np.zeros(3, np.int8), state=STATE,
                          n_contacts=np.ones(3, np.int16), d50=0.01, d50_number=0.01)
    write_bed(folder / "three.nc", bed, case)
    return folder / "three.nc"


def _renderers():
    from bedsim.analysis import ovito_view

    return ["spheres"] + (["ovito"] if ovito_view.usable()[0] else [])


RENDERERS = _renderers()
"""bedsim's sphere renderer always; OVITO where it can render (CI installs it)."""


def _centre_shade(renderer):
    # the light at a sphere's centre, which faces the viewer: bedsim's Lambert
    # shading with ambient light, or Tachyon's headlight (measured 0.99)
    if renderer == "ovito":
        return 1.0
    return AMBIENT + (1 - AMBIENT) * max(0.0, LIGHT[2])


@pytest.mark.parametrize("renderer", RENDERERS)
def test_the_plan_view_puts_each_grain_at_its_pixels_in_its_legend_colour(three, renderer):
    from matplotlib.colors import to_rgb

    frames = read_frames(str(three), lambda t, ds: [0])
    image, to_pixel = draw_frame(frames, 0, Colouring("state", frames), "plan", (800, 600), 0.012,
                                 renderer)
    assert image.shape == (600, 800, 3)
    shade = _centre_shade(renderer)
    scale = None
    for p, d, s in zip(POS, DIAMETER, STATE):
        col, row = to_pixel(p)
        got = image[int(round(row)), int(round(col))] / 255.0
        want = shade * np.array(to_rgb(STATE_COLOURS[int(s)][1]))
        np.testing.assert_allclose(got, want, atol=0.04)  # 8-bit rounding, Tachyon's shading
        # the disc has the grain's radius: the pixel just inside is the grain's
        # hue, the pixel just outside is background
        edge_col, _ = to_pixel(p + np.array([d / 2, 0, 0]))
        scale = abs(edge_col - col) / (d / 2)
        inside = image[int(round(row)), int(round(col + 0.8 * (edge_col - col)))] / 255.0
        outside = image[int(round(row)), int(round(col + 1.25 * (edge_col - col)))] / 255.0
        assert np.abs(inside - 1.0).max() > 0.1
        np.testing.assert_allclose(outside, 1.0, atol=0.01)
    # elsewhere in the box: empty (white)
    col, row = to_pixel(np.array([0.03, 0.005, 0.0]))
    np.testing.assert_allclose(image[int(round(row)), int(round(col))] / 255.0, 1.0, atol=0.01)
    assert scale > 0


@pytest.mark.parametrize("renderer", RENDERERS)
def test_a_grain_across_the_box_edge_is_drawn_on_both_sides(three, renderer):
    from bedsim.analysis.render import Frames

    f = read_frames(str(three), lambda t, ds: [0])
    pos = f.pos.copy()
    pos[0, 0] = [0.0595, 0.02, 0.004]  # 0.5 mm from x = L, radius 4 mm
    f = Frames(**{**f.__dict__, "pos": pos})
    image, to_pixel = draw_frame(f, 0, Colouring("state", f), "plan", (800, 600), 0.012, renderer)
    for x in (0.0585, 0.002):  # inside the box near x = L, and its image near x = 0
        col, row = to_pixel(np.array([x, 0.02, 0.004]))
        assert np.abs(image[int(round(row)), int(round(col))] / 255.0 - 1.0).max() > 0.1


@pytest.mark.parametrize("renderer", RENDERERS)
def test_colours_follow_the_colour_bar_for_diameter(three, renderer):
    import matplotlib

    frames = read_frames(str(three), lambda t, ds: [0])
    colouring = Colouring("diameter", frames)
    image, to_pixel = draw_frame(frames, 0, colouring, "plan", (800, 600), 0.012, renderer)
    cmap = matplotlib.colormaps["viridis"]
    for p, d in zip(POS, DIAMETER):
        col, row = to_pixel(p)
        frac = (d * 1e3 - colouring.lo) / (colouring.hi - colouring.lo)
        want = _centre_shade(renderer) * np.array(cmap(frac)[:3])
        np.testing.assert_allclose(image[int(round(row)), int(round(col))] / 255.0, want,
                                   atol=0.04)
    assert colouring.lo == pytest.approx(8.0) and colouring.hi == pytest.approx(12.0)


def test_render_writes_the_frames_asked_at_the_size_asked(run_file, tmp_path):  # noqa: F811
    from matplotlib.image import imread

    res = bedsim("render", run_file, "--frames", "0:5:2", "--size", "320x240", "--view",
                 "oblique", "--color", "speed", "-o", tmp_path)
    assert res.returncode == 0, res.stderr
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["r_000000.png", "r_000002.png", "r_000004.png"]
    assert imread(tmp_path / pngs[0]).shape[:2] == (240, 320)
    assert "frames drawn by" in res.stderr  # which renderer, in one line
    from PIL import Image

    with Image.open(tmp_path / pngs[1]) as im:  # how it was made
        assert im.text["Software"].startswith("bedsim ")
        assert "render of r.nc (sha256 " in im.text["Description"]
        assert "frame 2" in im.text["Description"]


def test_a_movie_holds_every_frame(run_file, tmp_path):  # noqa: F811
    import imageio.v2 as imageio

    res = bedsim("render", run_file, "--movie", "--size", "321x241", "--view", "side",
                 "-o", tmp_path, "--quiet")
    assert res.returncode == 0, res.stderr
    reader = imageio.get_reader(tmp_path / "r.mp4")
    frames = [im for im in reader]
    assert len(frames) == 5
    assert frames[0].shape[:2] == (242, 322)  # padded to even sides for H.264


def test_the_event_window_is_centred_on_the_largest_flux(run_file, tmp_path):  # noqa: F811
    import netCDF4

    with netCDF4.Dataset(run_file) as ds:
        t = np.asarray(ds["time"][:])
        q = np.asarray(ds["flux"][:])
        ft = np.asarray(ds["flux_time"][:])
    res = bedsim("render", run_file, "--event", "--window", "0.004", "-o", tmp_path, "--quiet")
    assert res.returncode == 0, res.stderr
    k = int(np.argmax(q))
    mid = 0.5 * ((ft[k - 1] if k else 0.0) + ft[k])
    want = [j for j, tj in enumerate(t) if mid - 0.004 - 1e-12 <= tj <= mid + 0.004 + 1e-12]
    got = sorted(int(p.stem.split("_")[-1]) for p in tmp_path.glob("*.png"))
    assert got == want and got


@pytest.mark.parametrize("args, key", [
    (["--frames", "12"], "render.frames"),
    (["--times", "5.0"], "render.times"),
    (["--size", "10x10"], "render.size"),
    (["--size", "big"], "render.size"),
])
def test_bad_render_options_are_refused(run_file, tmp_path, args, key):  # noqa: F811
    res = bedsim("render", run_file, *args, "-o", tmp_path / "out")
    assert res.returncode == 2, res.stderr
    assert key in res.stderr and "Traceback" not in res.stderr
    assert len([line for line in res.stderr.splitlines() if line.strip()]) <= 3
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_a_file_without_frames_is_refused(run_file, tmp_path):  # noqa: F811
    import netCDF4

    empty = tmp_path / "empty.nc"
    with netCDF4.Dataset(run_file) as src, netCDF4.Dataset(empty, "w") as dst:
        for k in src.ncattrs():
            dst.setncattr(k, src.getncattr(k))
        dst.createDimension("time", None)
        dst.createDimension("particle", len(src.dimensions["particle"]))
        for v in ("x", "y", "z", "state"):
            dst.createVariable(v, src[v].dtype, ("time", "particle"))
        dst.createVariable("time", "f8", ("time",))
        d = dst.createVariable("diameter", "f8", ("particle",))
        d[:] = src["diameter"][:]
    res = bedsim("render", empty, "-o", tmp_path / "out")
    assert res.returncode == 2 and "no frames" in res.stderr and "Traceback" not in res.stderr


def test_the_renderer_falls_back_to_bedsims_own_and_says_why(monkeypatch):
    from bedsim.analysis import ovito_view
    from bedsim.analysis.render import SPHERES_NAME, choose_renderer
    from bedsim.edge.errors import InputError

    monkeypatch.setattr(ovito_view, "usable", lambda: (False, "OVITO is not installed"))
    notes = []
    assert choose_renderer("auto", "case.yaml", notes.append) == ("spheres", SPHERES_NAME)
    assert notes and "OVITO is not installed" in notes[0]
    with pytest.raises(InputError, match="render.renderer"):
        choose_renderer("ovito", "case.yaml")
    assert choose_renderer("spheres", "case.yaml")[0] == "spheres"



def test_a_render_case_file_does_the_same(run_file, tmp_path):  # noqa: F811
    from matplotlib.image import imread

    case = tmp_path / "r.yaml"
    case.write_text(f"render: {{input: {run_file}, frames: '-1', size: 200x150, view: plan, "
                    "renderer: spheres}\n")
    res = bedsim("render", case, "-o", tmp_path / "out")
    assert res.returncode == 0, res.stderr
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["r_000004.png"]
    assert imread(tmp_path / "out" / "r_000004.png").shape[:2] == (150, 200)
    assert "bedsim's sphere renderer" in res.stderr
