"""``bedsim render``: pictures of a run's frames, and a movie of them.

Reads output files only, like analyze. Each frame is drawn by the software
renderer of :mod:`bedsim.analysis.spheres` (shaded spheres to scale, a depth
buffer, periodic images cut at the box's sides) and composed with matplotlib:
the box outline, a colour legend and a stamp of the time and the forcing
velocity. Movies go through imageio (MP4 with imageio-ffmpeg, GIF with
Pillow). docs/render.md describes the views and colours.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bedsim import __version__
from bedsim.analysis.spheres import Canvas, periodic_images, view_rotation
from bedsim.edge.errors import InputError
from bedsim.io.export import FRAME_DIGITS, made_by, output_stem, staged
from bedsim.io.netcdf import Frames, read_frames

STATE_COLOURS = {1: ("free", "#d62728"), 2: ("rolling on one", "#ff7f0e"),
                 3: ("rolling on two", "#e8c100"), 4: ("resting", "#9fb7c6"),
                 5: ("locked", "#6f7b84")}
"""Colour of each state (``--color state``), with its legend label."""

COLORMAPS = {"diameter": "viridis", "speed": "inferno", "hiding": "cividis"}
NO_VALUE = (0.75, 0.75, 0.75)
"""Colour of a grain with no value to show (a hiding ratio that is NaN)."""

BACKGROUND = (1.0, 1.0, 1.0)


def event_window(flux_time, flux, window: float, times) -> tuple[float, float]:
    """``(t0, t1)`` [s]: ``window`` either side of the middle of the flux bin
    with the largest flux (``flux_time`` its end times)."""
    flux_time = np.asarray(flux_time, float)
    k = int(np.nanargmax(np.asarray(flux, float)))
    start = flux_time[k - 1] if k > 0 else min(float(times[0]), 0.0)
    mid = 0.5 * (start + flux_time[k])
    return mid - window, mid + window


class Colouring:
    """Colours of the grains of a frame, and the legend that explains them."""

    def __init__(self, by: str, frames: Frames):
        import matplotlib

        self.by = by
        if by == "state":
            self.cmap, self.lo, self.hi = None, None, None
            return
        self.cmap = matplotlib.colormaps[COLORMAPS[by]]
        if by == "diameter":
            values = frames.diameter * 1e3
            self.label = "diameter [mm]"
        elif by == "speed":
            values = np.linalg.norm(frames.vel, axis=2)
            self.label = "speed [m/s]"
        else:
            values = frames.hiding
            self.label = "hiding (U_r / U_0)^2 [1]"
        finite = values[np.isfinite(values)]
        self.lo = float(finite.min()) if finite.size else 0.0
        self.hi = float(finite.max()) if finite.size else 1.0
        if by in ("speed", "hiding"):
            self.lo = 0.0
        if self.hi <= self.lo:
            self.hi = self.lo + 1.0

    def values(self, frames: Frames, k: int) -> np.ndarray | None:
        if self.by == "diameter":
            return frames.diameter * 1e3
        if self.by == "speed":
            return np.linalg.norm(frames.vel[k], axis=1)
        if self.by == "hiding":
            return frames.hiding
        return None

    def colours(self, frames: Frames, k: int) -> np.ndarray:
        """(N, 3) RGB in [0, 1] of the grains of frame ``k``."""
        from matplotlib.colors import to_rgb

        if self.by == "state":
            table = {s: to_rgb(c) for s, (_label, c) in STATE_COLOURS.items()}
            return np.array([table.get(int(s), NO_VALUE) for s in frames.state[k]])
        v = self.values(frames, k)
        out = self.cmap(np.clip((v - self.lo) / (self.hi - self.lo), 0.0, 1.0))[:, :3]
        out[~np.isfinite(v)] = NO_VALUE
        return out

    def legend(self, fig, ax):
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize
        from matplotlib.patches import Patch

        if self.by == "state":
            handles = [Patch(color=c, label=f"{s} {label}")
                       for s, (label, c) in STATE_COLOURS.items()]
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                      fontsize="small", frameon=False, title="state")
            return
        sm = ScalarMappable(norm=Normalize(self.lo, self.hi), cmap=self.cmap)
        fig.colorbar(sm, ax=ax, fraction=0.04, pad=0.02, label=self.label)


def _box_corners(length, width, height):
    return np.array([[x, y, z] for x in (0, length) for y in (0, width) for z in (0, height)])


_EDGES = [(0, 1), (0, 2), (0, 4), (1, 3), (1, 5), (2, 3), (2, 6), (3, 7), (4, 5), (4, 6),
          (5, 7), (6, 7)]


def grains_image(frames: Frames, k: int, cols, rot, extent, pixels, renderer: str):
    """The grains of frame ``k`` with colours ``cols`` (N, 3), and their
    periodic images, through the view rotation ``rot`` over the screen
    rectangle ``extent`` [m] in ``pixels = (nu, nv)``: an (nv, nu, 3) float
    image, drawn by ``renderer`` (``spheres``: cut at the box's sides;
    ``ovito``: whole)."""
    radius = frames.diameter / 2.0
    L, W = frames.length, frames.width
    centres, which = periodic_images(frames.pos[k], radius, L, W)
    if renderer == "ovito":
        from bedsim.analysis import ovito_view

        return ovito_view.draw(centres, radius[which], cols[which], rot, extent, pixels,
                               BACKGROUND)
    canvas = Canvas(*extent, *pixels, BACKGROUND)
    screen = centres @ rot.T
    inv = rot.T  # world = inv @ (u, v, w)

    def inside_box(u, v, w):
        x = inv[0, 0] * u + inv[0, 1] * v + inv[0, 2] * w
        y = inv[1, 0] * u + inv[1, 1] * v + inv[1, 2] * w
        return (x >= 0) & (x < L) & (y >= 0) & (y < W)

    for m in np.argsort(screen[:, 2]):  # far to near: fewer depth-buffer rewrites
        j = which[m]
        canvas.sphere(screen[m, 0], screen[m, 1], screen[m, 2], radius[j], cols[j], inside_box)
    return canvas.rgb


def draw_frame(frames: Frames, k: int, colouring: Colouring, view: str, size, top: float,
               renderer: str = "spheres"):
    """The picture of frame ``k`` as an (H, W, 3) uint8 array, and the
    function that maps a world point [m] to its pixel (column, row) in it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    width_px, height_px = size
    rot = view_rotation(view)
    L, W = frames.length, frames.width
    corners = _box_corners(frames.length, frames.width, top) @ rot.T
    (u0, v0), (u1, v1) = corners[:, :2].min(axis=0), corners[:, :2].max(axis=0)
    pad = 0.02 * max(u1 - u0, v1 - v0)
    u0, u1, v0, v1 = u0 - pad, u1 + pad, v0 - pad, v1 + pad
    fig = plt.figure(figsize=(width_px / 100.0, height_px / 100.0), dpi=100)
    ax = fig.add_axes([0.02, 0.06, 0.74, 0.86])
    # the image fills the axes at its own aspect: the canvas gets the pixels
    # the axes cover
    bbox = ax.get_window_extent()
    nu, nv = max(1, int(bbox.width)), max(1, int(bbox.height))
    span_u, span_v = u1 - u0, v1 - v0
    if span_u / nu > span_v / nv:  # width-limited: widen v to keep pixels square
        extra = span_u / nu * nv - span_v
        v0, v1 = v0 - extra / 2, v1 + extra / 2
    else:
        extra = span_v / nv * nu - span_u
        u0, u1 = u0 - extra / 2, u1 + extra / 2
    image = grains_image(frames, k, colouring.colours(frames, k), rot, (u0, u1, v0, v1),
                         (nu, nv), renderer)
    ax.imshow(image, extent=(u0, u1, v0, v1), origin="upper", interpolation="nearest")
    for a, b in _EDGES:
        ax.plot(corners[[a, b], 0], corners[[a, b], 1], color="0.25", lw=0.8)
    ax.set_xlim(u0, u1)
    ax.set_ylim(v0, v1)
    ax.set_aspect("auto")  # the spans already match the pixels: keep the axes' box
    ax.set_axis_off()
    u = frames.u_forcing[k]
    stamp = f"t = {frames.time[k]:.3f} s"
    if np.isfinite(u):
        stamp += f"    u = {u:.3f} m/s"
    fig.text(0.02, 0.95, stamp, fontsize="medium", family="monospace", va="center")
    fig.text(0.02, 0.02, f"{view} view, box {L * 1e3:.0f} x {W * 1e3:.0f} mm", fontsize="small",
             color="0.35")
    colouring.legend(fig, ax)
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    transform = ax.transData
    plt.close(fig)

    def to_pixel(p):
        q = np.asarray(p, float) @ rot.T
        col, row = transform.transform((q[0], q[1]))
        return col, height_px - row

    return image, to_pixel


def parse_size(text: str, source: str) -> tuple[int, int]:
    """``WxH`` in pixels (each 64 to 8192)."""
    try:
        w, h = (int(p) for p in str(text).lower().split("x"))
    except ValueError:
        raise InputError(source, "render.size", f"must be WIDTHxHEIGHT in pixels, got "
                         f"{text!r}") from None
    if not (64 <= w <= 8192 and 64 <= h <= 8192):
        raise InputError(source, "render.size", f"each side must be 64 to 8192 pixels, got {text}")
    return w, h


def parse_times(text: str, source: str) -> np.ndarray:
    """Times [s] given as ``T1,T2,...``."""
    try:
        wanted = np.array([float(p) for p in str(text).split(",")])
    except ValueError:
        raise InputError(source, "render.times", f"must be times in s separated by commas, got "
                         f"{text!r}") from None
    if not np.all(np.isfinite(wanted)):
        raise InputError(source, "render.times", f"must be finite, got {text!r}")
    return wanted


def pick_frames(opts, source: str):
    """A ``picked_by(times, ds)`` for :func:`read_frames` from the options:
    ``event`` (the window about the largest flux), ``times`` (the frames
    nearest those times) or ``frames`` (slice rules)."""
    from bedsim.io.export import frame_selection

    def picked_by(times, ds):
        nt = len(times)
        if opts.event:
            if "flux" not in ds.variables or len(ds.dimensions.get("flux_time", [])) == 0:
                raise InputError(source, "render.event", "the file has no flux bins to find "
                                 "an event in (a bed file?)")
            t0, t1 = event_window(ds["flux_time"][:], ds["flux"][:], opts.window, times)
            chosen = np.nonzero((times >= t0 - 1e-12) & (times <= t1 + 1e-12))[0]
            if chosen.size == 0:
                raise InputError(source, "render.window", "holds no frame")
            return chosen
        if opts.times is not None:
            wanted = parse_times(opts.times, source)
            bad = (wanted < times[0] - 1e-9) | (wanted > times[-1] + 1e-9)
            if bad.any():
                raise InputError(source, "render.times", f"{wanted[bad][0]:g} s is outside the "
                                 f"file's frames ({times[0]:g} to {times[-1]:g} s)")
            return np.array([int(np.argmin(np.abs(times - t))) for t in wanted])
        return np.array(frame_selection(opts.frames, nt, source, "render.frames"))

    return picked_by


SPHERES_NAME = "bedsim's sphere renderer (numpy, legend by matplotlib)"


def choose_renderer(wanted: str, source: str, warn=None) -> tuple[str, str]:
    """``(renderer, its name)`` for ``render.renderer``: ``auto`` takes OVITO
    where it can render (:func:`bedsim.analysis.ovito_view.usable`) and else
    the sphere renderer, saying why through ``warn``; ``ovito`` where it
    cannot is an error."""
    if wanted == "spheres":
        return "spheres", SPHERES_NAME
    from bedsim.analysis import ovito_view

    ok, why = ovito_view.usable()
    if ok:
        return "ovito", f"OVITO {ovito_view.version()} (Tachyon ray tracer)"
    if wanted == "ovito":
        raise InputError(source, "render.renderer", why)
    if warn is not None:
        warn(f"{why}; drawing with the sphere renderer")
    return "spheres", SPHERES_NAME


def render(input_path, out_dir: Path, opts, *, source="command line", allow_partial=False,
           warn=None) -> dict:
    """Draw the chosen frames of ``input_path`` into ``out_dir`` as
    ``STEM_NNNNNN.png`` (NNNNNN the frame index in the file), and with
    ``opts.movie`` / ``opts.gif`` a movie ``STEM.mp4`` / ``STEM.gif`` of
    them. Earlier pictures of the same file are replaced; nothing appears
    until every file is made. Returns ``{"files": [...], "frames": n,
    "renderer": name}``."""
    name = str(input_path)
    size = parse_size(opts.size, source)
    frames = read_frames(name, pick_frames(opts, source), allow_partial, warn)
    colouring = Colouring(opts.color, frames)
    renderer, renderer_name = choose_renderer(opts.renderer, source, warn)
    top = float(np.max(frames.pos[:, :, 2] + frames.diameter / 2.0))
    stem = output_stem(name)
    made = made_by(name, "render", f"{opts.view} view, colour by {opts.color}")
    with staged(out_dir, stem, "render", f"{stem}_{FRAME_DIGITS}.png") as (tmp, written):
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.image import imsave

        images = []
        for k in range(len(frames.index)):
            image, _ = draw_frame(frames, k, colouring, opts.view, size, top, renderer)
            fname = f"{stem}_{int(frames.index[k]):06d}.png"
            imsave(tmp / fname, image, metadata={
                "Software": f"bedsim {__version__}",
                "Description": f"{made}; frame {int(frames.index[k])}, "
                               f"t = {frames.time[k]:.6g} s"})
            written.append(fname)
            if opts.movie or opts.gif:
                images.append(image)
        for suffix, wanted in ((".mp4", opts.movie), (".gif", opts.gif)):
            if wanted:
                write_movie(tmp / f"{stem}{suffix}", images, opts.fps, made)
                written.append(f"{stem}{suffix}")
    return {"files": [out_dir / f for f in written], "frames": len(frames.index),
            "renderer": renderer_name}


def write_movie(path: Path, images, fps: float, made: str) -> None:
    """An MP4 (H.264, through imageio-ffmpeg's own ffmpeg) or GIF of the
    images, ``fps`` frames per second; ``made`` (how) goes into the MP4's
    comment."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise InputError("--movie", None, "needs imageio and imageio-ffmpeg: "
                         "pip install 'bedsim[render]'") from None
    if path.suffix == ".gif":
        imageio.mimsave(path, images, duration=1.0 / fps, loop=0)
        return
    # H.264 in yuv420p needs even sides: pad by one row or column of background
    h, w = images[0].shape[:2]
    ph, pw = h % 2, w % 2
    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=1,
                            pixelformat="yuv420p",
                            ffmpeg_params=["-metadata", f"comment={made}"]) as writer:
        for im in images:
            if ph or pw:
                im = np.pad(im, ((0, ph), (0, pw), (0, 0)), constant_values=255)
            writer.append_data(im)
