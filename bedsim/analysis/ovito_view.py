"""OVITO's Tachyon ray tracer as the sphere renderer of ``bedsim render``,
where the ``ovito`` package (``pip install 'bedsim[render]'``) and a Vulkan
driver (Debian: ``libvulkan1``, ``mesa-vulkan-drivers``; ``make render-deps``)
are installed. Without the driver OVITO refuses to start even for Tachyon,
so :func:`usable` first renders one sphere in a separate process.

The camera is the orthographic view of :mod:`bedsim.analysis.spheres`: it
looks along ``-w`` with ``v`` up, centred on the screen rectangle, and
OVITO's ``fov`` of an orthographic viewport is half the visible height, so
the same world point lands on the same pixel under either renderer.
"""

from __future__ import annotations

import functools
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

_PROBE = """
import sys, numpy as np
from ovito.data import DataCollection, Particles
from ovito.pipeline import Pipeline, StaticSource
from ovito.vis import TachyonRenderer, Viewport
data = DataCollection()
p = Particles(count=1)
p.create_property("Position", data=np.zeros((1, 3)))
p.create_property("Radius", data=np.ones(1))
data.objects.append(p)
pipe = Pipeline(source=StaticSource(data=data))
pipe.add_to_scene()
vp = Viewport(type=Viewport.Type.Ortho, camera_pos=(0, 0, 5), camera_dir=(0, 0, -1), fov=2.0)
vp.render_image(size=(16, 16), filename=sys.argv[1], renderer=TachyonRenderer())
"""


@functools.cache
def usable() -> tuple[bool, str]:
    """Whether OVITO can render here, and why not (one line) if it cannot."""
    if importlib.util.find_spec("ovito") is None:
        return False, "OVITO is not installed (pip install 'bedsim[render]')"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "probe.png"
        try:
            res = subprocess.run([sys.executable, "-c", _PROBE, str(out)], capture_output=True,
                                 text=True, timeout=120)
        except subprocess.TimeoutExpired:
            return False, "OVITO did not render a test sphere within 120 s"
        if res.returncode != 0 or not out.exists():
            lines = [ln for ln in (res.stderr or "").splitlines() if ln.strip()]
            why = lines[-1] if lines else f"exit status {res.returncode}"
            return False, f"OVITO cannot render here ({why}; Debian needs libvulkan1 and " \
                          "mesa-vulkan-drivers: make render-deps)"
    return True, ""


def version() -> str:
    import ovito

    return ".".join(str(v) for v in ovito.version)


def draw(centres, radius, colours, rot, extent, pixels, background) -> np.ndarray:
    """The spheres ``centres`` (M, 3) [m] of radii ``radius`` (M,) [m] and
    colours ``colours`` (M, 3) seen through the view rotation ``rot`` over
    the screen rectangle ``extent = (u0, u1, v0, v1)`` [m], ray traced by
    Tachyon into ``pixels = (nu, nv)``: an (nv, nu, 3) float image in [0, 1]."""
    from matplotlib.image import imread
    from ovito.data import DataCollection, Particles
    from ovito.pipeline import Pipeline, StaticSource
    from ovito.vis import TachyonRenderer, Viewport

    u0, u1, v0, v1 = extent
    nu, nv = pixels
    data = DataCollection()
    particles = Particles(count=len(centres))
    particles.create_property("Position", data=np.asarray(centres, float))
    particles.create_property("Radius", data=np.asarray(radius, float))
    particles.create_property("Color", data=np.asarray(colours, float))
    data.objects.append(particles)
    pipeline = Pipeline(source=StaticSource(data=data))
    pipeline.add_to_scene()
    try:
        depth = (np.asarray(centres) @ rot[2]).max() + float(np.max(radius)) + 1.0
        eye = rot.T @ np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1), depth])
        vp = Viewport(type=Viewport.Type.Ortho, camera_pos=tuple(eye),
                      camera_dir=tuple(-rot[2]), camera_up=tuple(rot[1]), fov=0.5 * (v1 - v0))
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "frame.png"
            vp.render_image(size=(nu, nv), filename=str(out), background=tuple(background),
                            renderer=TachyonRenderer(ambient_occlusion=False, shadows=False))
            image = imread(out)[:, :, :3].astype(float)
    finally:
        pipeline.remove_from_scene()
    return image
