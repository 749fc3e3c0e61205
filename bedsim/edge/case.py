"""Case files: YAML -> one validated, immutable :class:`Case`.

Everything here is driven by one declarative table, :data:`SCHEMA` (plus
:data:`PARTICLE_KEYS` for the entries of ``scene.particles``): each
:class:`Key` names a dotted path, its type, default (or :data:`REQUIRED`),
allowed range or choices, unit, a one-line meaning and the variant that uses
it. Validation, defaults, the frozen section records and the README table
(:func:`defaults_markdown`) are all generated from it.

Public API::

    load_case(path, sets=())                       -> Case
    load_tool_file(path, section, sets=(), raw=None) -> Tilt | Analyze (tilt-test, analyze)
    tool_options(section, raw, *, source, ...)     -> Tilt | Analyze
    case_from_text(text, *, source="<text>", base_dir=None, sets=()) -> Case
    apply_overrides(raw, sets)                     -> dict   (``--set a.b=value``)
    defaults_markdown()                            -> str
    Case.to_yaml(), Case.to_dict(), Case.largest_diameter, Case.smallest_diameter

Every user error is an :class:`bedsim.errors.InputError` whose text is one
line, ``FILE: KEY: message``, e.g.
``case.yaml: grains.std: must be >= 0 m, got -0.001``. Errors caused by an
override name ``--set`` as the file.

YAML is read with :class:`CaseLoader`, a SafeLoader whose float resolver
accepts ``1e-4``, ``1E5``, ``.5``, ``-2.5e+3`` (YAML 1.1 reads some of these
as strings); integers stay integers and duplicate keys are errors.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import numbers
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bedsim.edge.errors import InputError
from bedsim.io.variables import FRAME_VARIABLES, REQUIRED_FRAME_VARIABLES

__all__ = [
    "Case",
    "Particle",
    "Key",
    "REQUIRED",
    "SCHEMA",
    "PARTICLE_KEYS",
    "CaseLoader",
    "parse_yaml",
    "load_case",
    "case_from_text",
    "case_from_dict",
    "apply_overrides",
    "defaults_markdown",
    "TOOL_SCHEMAS",
    "tool_options",
    "load_tool_file",
]

SET = "--set"  # the "file" named by errors that come from an override


# --------------------------------------------------------------------------
# YAML loading
# --------------------------------------------------------------------------

_FLOAT_TAG = "tag:yaml.org,2002:float"
_FLOAT_RE = re.compile(
    r"""^(?:
        [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?   # 1.  1.5  1.5e-3
      | [-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?              # .5  -.5e3
      | [-+]?[0-9][0-9_]*[eE][-+]?[0-9]+                     # 1e-4  1E5
      | [-+]?\.(?:inf|Inf|INF)
      | \.(?:nan|NaN|NAN)
    )$""",
    re.X,
)


class _CaseConstructor:
    """Mixin: a key given twice in one mapping is an error (PyYAML keeps the last)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:  # unhashable key: let PyYAML complain
                    continue
                if dup:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {key!r}", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


class CaseLoader(_CaseConstructor, yaml.SafeLoader):
    """SafeLoader that reads every usual float spelling as a float.

    YAML 1.1 (PyYAML's resolver) needs a dot for a float, so ``1e-4`` would be
    the string ``"1e-4"``. Integers stay integers. A key given twice in one
    mapping is an error (PyYAML would silently keep the last one).
    """


# The same rules on libyaml's parser where PyYAML has it (large scenes parse
# much faster); the resolver and constructor are the same Python code.
_FastLoader = (type("_FastCaseLoader", (_CaseConstructor, yaml.CSafeLoader), {})
               if getattr(yaml, "__with_libyaml__", False) else CaseLoader)

for _cls in {CaseLoader, _FastLoader}:
    # Copy the resolver table so that plain SafeLoader is left untouched.
    _cls.yaml_implicit_resolvers = {
        ch: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT_TAG]
        for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    _cls.add_implicit_resolver(_FLOAT_TAG, _FLOAT_RE, list("-+0123456789."))


def _yaml_error(file: str, exc: yaml.YAMLError, what: str = "invalid YAML") -> InputError:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or str(exc)
    problem = " ".join(str(problem).split())
    if mark is not None and file != SET:
        return InputError(file, f"line {mark.line + 1}",
                          f"{what}: {problem} (column {mark.column + 1})")
    return InputError(file, None, f"{what}: {problem}")


def parse_yaml(text: str, source: str = "<text>") -> Any:
    """Parse YAML text with :class:`CaseLoader`; errors name ``source`` and the line."""
    try:
        return yaml.load(text, Loader=_FastLoader)
    except yaml.YAMLError as exc:
        raise _yaml_error(source, exc) from None


# --------------------------------------------------------------------------
# The schema
# --------------------------------------------------------------------------

class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Default of a key that has none: the user must give it."""


@dataclass(frozen=True)
class Derived:
    """A default computed from other values: ``fn(values, ctx)``."""

    doc: str
    fn: Callable[[dict, _Ctx], Any]


@dataclass(frozen=True)
class Key:
    """One case-file key.

    ``type`` is one of ``float``, ``int``, ``bool``, ``str``, ``choice``,
    ``path`` (a file name, resolved to an absolute path), ``particles`` or
    ``float_or_auto`` (a number, range-checked like ``float``, or the word
    ``auto``, kept as the string for the consumer to resolve).
    ``when = (selector, values)``: the key is used only when the key
    ``selector`` (same section) has one of ``values``; otherwise giving it is
    an error and the case holds ``None``.
    """

    path: str
    type: str
    default: Any = REQUIRED
    unit: str = "-"
    doc: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] = ()
    when: tuple[str, tuple[str, ...]] | None = None

    @property
    def section(self) -> str:
        return self.path.rpartition(".")[0]

    @property
    def name(self) -> str:
        return self.path.rpartition(".")[2]


def _stem_default(values: dict, ctx: _Ctx) -> str:
    return ctx.default_name


_UNI = ("grains.distribution", ("uniform",))
_LOG = ("grains.distribution", ("lognormal",))
_F_MEAN = ("forcing.kind", ("constant", "sinusoid", "synthetic"))
_F_SIN = ("forcing.kind", ("sinusoid",))
_F_SYN = ("forcing.kind", ("synthetic",))
_F_SER = ("forcing.kind", ("series",))

SCHEMA: tuple[Key, ...] = (
    Key("name", "str", Derived("file stem", _stem_default), "-",
        "Case name (the case file's stem, or `case` for text without a file)."),
    Key("seed", "int", 0, "-", "Seed every random choice derives from.", ge=0),
    Key("fluid.density", "float", 1000.0, "kg/m3", "Fluid density.", gt=0),
    Key("fluid.viscosity", "float", 1.0e-3, "Pa s", "Dynamic viscosity of the fluid.", gt=0),
    Key("sediment.density", "float", 2650.0, "kg/m3", "Grain density.", gt=0),
    Key("domain.length", "float", REQUIRED, "m",
        "Periodic length in x (downstream); must exceed 2 x the largest grain.", gt=0),
    Key("domain.width", "float", REQUIRED, "m",
        "Periodic width in y; must exceed 2 x the largest grain.", gt=0),
    Key("grains.distribution", "choice", REQUIRED, "-",
        "Grain-size distribution (section required unless `scene.particles` is given).",
        choices=("uniform", "lognormal")),
    Key("grains.diameter", "float", REQUIRED, "m", "Diameter of every grain.", gt=0, when=_UNI),
    Key("grains.mean", "float", REQUIRED, "m", "Arithmetic mean diameter (number basis).",
        gt=0, when=_LOG),
    Key("grains.std", "float", REQUIRED, "m", "Standard deviation of the diameter (number basis).",
        ge=0, when=_LOG),
    Key("grains.min", "float", Derived("mean/5", lambda v, c: v["grains.mean"] / 5), "m",
        "Smallest diameter drawn (truncation).", gt=0, when=_LOG),
    Key("grains.max", "float", Derived("4 x mean", lambda v, c: 4 * v["grains.mean"]), "m",
        "Largest diameter drawn (truncation).", gt=0, when=_LOG),
    Key("bed.count", "int", 1000, "-", "Number of grains that build-bed drops.", ge=1),
    Key("bed.method", "choice", "geometric", "-",
        "Bed-building method: `geometric` (quasi-static steepest descent) or `dynamic` "
        "(each drop integrated by the engine in still water, every impact damped).",
        choices=("geometric", "dynamic")),
    Key("bed.drop_time", "float", 2.0, "s",
        "dynamic: longest simulated time one drop may take to come to rest.", gt=0),
    Key("bed.fix_floor_grains", "bool", True, "-",
        "In `run`, grains of a built or loaded bed that touch the floor never move (an "
        "immobile base: on the frictionless floor the bottom layer would slide out)."),
    Key("forcing.kind", "choice", "constant", "-", "Kind of flow forcing.",
        choices=("constant", "sinusoid", "series", "synthetic")),
    Key("forcing.mean", "float", 0.0, "m/s",
        "Mean velocity at the top of the bed (0 is still water).", ge=0, when=_F_MEAN),
    Key("forcing.amplitude", "float", 0.5, "-", "Sinusoid amplitude as a fraction of the mean.",
        ge=0, when=_F_SIN),
    Key("forcing.period", "float", 0.5, "s", "Sinusoid period.", gt=0, when=_F_SIN),
    Key("forcing.intensity", "float_or_auto", 0.29, "-",
        "Turbulence intensity, std / mean (0.29: the paper's); `auto`: 2.30 x "
        "`forcing.ustar_ratio`, the near-bed u'/u* of Nezu & Nakagawa (1993).",
        ge=0, when=_F_SYN),
    Key("forcing.integral_time", "float", 0.1, "s", "Integral time scale of the synthetic signal.",
        gt=0, when=_F_SYN),
    Key("forcing.spectrum", "choice", "exponential", "-",
        "Spectrum of the synthetic signal: `exponential` (Ornstein-Uhlenbeck: autocorrelation "
        "exp(-t/T), Lorentzian spectrum) or `vonkarman` (von Karman 1948: "
        "S(f) = 4 T / (1 + 70.8 (f T)^2)^(5/6), a -5/3 inertial range above f ~ 1/T).",
        choices=("exponential", "vonkarman"), when=_F_SYN),
    Key("forcing.file", "path", REQUIRED, "-",
        "Velocity series: CSV (columns t [s], u [m/s]) or NetCDF (variables time, u); "
        "relative to the case file's folder.", when=_F_SER),
    Key("forcing.wrap", "bool", False, "-", "Repeat the series when the run needs more.",
        when=_F_SER),
    Key("forcing.scale", "float", 1.0, "-", "Multiplies every velocity and the shear velocity.",
        gt=0),
    Key("forcing.ustar_ratio", "float", 0.17, "-", "Shear velocity over mean velocity, u*/u_bar.",
        gt=0),
    Key("forcing.sample_interval", "float", 0.001, "s",
        "Spacing of the forcing samples. The series is drawn (synthetic) or resampled "
        "(series) on this grid whatever `time.dt`, and interpolated linearly at every time "
        "the engine asks for, so runs at any step see one series.", gt=0),
    Key("forcing.profile", "choice", "uniform", "-",
        "Mean velocity above the bed top: `uniform` (the paper: the forcing at every height) "
        "or `log` (a rough-wall log law added above the bed top).",
        choices=("uniform", "log")),
    Key("forcing.z0_d84", "float", 0.1, "-",
        "Roughness length z0 of the log law in D84 (0.1: k_s = 3 D84 and z0 = k_s / 30).",
        gt=0, when=("forcing.profile", ("log",))),
    Key("physics.drag", "bool", True, "-", "Model fluid drag."),
    Key("physics.buoyancy", "bool", True, "-", "Model buoyancy."),
    Key("physics.added_mass", "bool", True, "-", "Model added mass."),
    Key("physics.wake", "bool", True, "-", "Model wake shading by upstream grains."),
    Key("physics.lift", "bool", False, "-",
        "Model lift from the difference of the squared slip velocities at a grain's top and "
        "bottom slices (Wiberg & Smith 1985)."),
    Key("lift.coefficient", "float", 0.2, "-", "Lift coefficient C_L.", gt=0),
    Key("drag.curve", "choice", "standard", "-",
        "Drag coefficient: `standard` (a drag curve of Re) or `constant` (uses `drag.cd`).",
        choices=("standard", "constant")),
    Key("drag.cd", "float", 0.45, "-", "Constant drag coefficient.", gt=0,
        when=("drag.curve", ("constant",))),
    Key("wake.offset", "float", 1.0, "-",
        "Wake offset: 1.5 = Eq. 1, 1.0 = Eq. 2, 0 = Eq. 3 as printed.", ge=0),
    Key("wake.search_d50", "float", 10.0, "-", "Upstream search distance in d50.", gt=0),
    Key("wake.slices", "int", 10, "-", "Slices per grain in the wake computation.", ge=1),
    Key("wake.buried", "choice", "sheltered", "-",
        "Slices below a resting grain: `sheltered` (no flow inside the bed) or `exposed` "
        "(the wake law at every depth).", choices=("sheltered", "exposed")),
    Key("rolling.two_supports", "choice", "paper", "-",
        "Rolling on two supports: `paper` (7/5) or `no-slip` (exact rolling on both).",
        choices=("paper", "no-slip")),
    Key("gravity.tilt_deg", "float", 0.0, "deg", "Tilt of gravity toward +x.", ge=0, lt=90),
    Key("gravity.g", "float", 9.81, "m/s2", "Gravitational acceleration.", gt=0),
    Key("collisions.restitution", "float", 0.65, "-", "Dry coefficient of restitution.",
        ge=0, le=1),
    Key("collisions.law", "choice", "step", "-",
        "Restitution against the collision Stokes number: `step` (the paper: `restitution` "
        "above `critical_stokes`, 0 below) or `measured` (Legendre et al. 2005: "
        "restitution x exp(-35 / St), none below St = 10).", choices=("step", "measured")),
    Key("collisions.critical_stokes", "float", 105.0, "-",
        "Stokes number below which collisions are fully damped.", ge=0,
        when=("collisions.law", ("step",))),
    Key("collisions.friction", "float", 0.0, "-",
        "Coulomb friction coefficient of the tangential impulse when a grain in free flight "
        "hits the bed, capped where the contact point would stop slipping (0: none).", ge=0),
    Key("collisions.moving", "choice", "cluster", "-",
        "Collisions among moving grains: `cluster` (touching moving grains stepped "
        "together, docs/engine.md), `binary` (one impact at a time, the engine before "
        "clusters) or `refuse` (the paper's rule).",
        choices=("binary", "cluster", "refuse")),
    Key("collisions.cluster_events", "choice", "step_end", "-",
        "Events inside a cluster's step: `step_end` (one leg over the step; contacts it "
        "made met where it ends, docs/engine.md) or `located` (in time order, the step "
        "cut into legs).", choices=("located", "step_end"),
        when=("collisions.moving", ("cluster",))),
    Key("collisions.tolerance", "float", 1.0e-9, "m",
        "Contact tolerance; must be < 1e-3 x the smallest grain diameter.", gt=0),
    Key("flux.bin", "float", 0.2, "s", "Width of the time bins of the transport rate.", gt=0),
    Key("flux.spin_up", "float", 0.0, "s",
        "Time at the start whose flux bins `phi_s_mean` leaves out (bins that begin before it).",
        ge=0),
    Key("engine.direct", "bool", False, "-", "Every shortcut off (the reference method)."),
    Key("engine.rest_speed", "float", 1.0e-3, "m/s",
        "A moving grain whose contacts can balance its load comes to rest below this speed.",
        gt=0),
    Key("time.dt", "float", 1.0e-4, "s", "Time step.", gt=0),
    Key("time.duration", "float", 5.0, "s", "Simulated time.", gt=0),
    Key("time.output_interval", "float", 0.01, "s",
        "Time between frames; a whole multiple of `time.dt` (= dt writes every step).", gt=0),
    Key("output.flush_frames", "int", 50, "-", "Frames buffered between flushes to disk.", ge=1),
    Key("output.checkpoint_interval", "float", 0.0, "s",
        "Simulated time between checkpoints for `run --resume`, each written at a flush; "
        "0: at every flush.", ge=0),
    Key("output.compression", "int", 4, "-",
        "zlib level (1-9) of the per-grain frame variables of run files; 0: uncompressed. "
        "The values are stored exactly either way.", ge=0, le=9),
    Key("output.variables", "names", FRAME_VARIABLES, "-",
        "Per-grain variables a run file stores at every frame; `x`, `y`, `z` and `state` "
        "must be kept (every reader needs them).", choices=FRAME_VARIABLES),
    Key("scene.particles", "particles", None, "-",
        "Explicit grains instead of a built bed: a list of mappings (keys below)."),
)

PARTICLE_KEYS: tuple[Key, ...] = (
    Key("x", "float", REQUIRED, "m", "Centre x."),
    Key("y", "float", REQUIRED, "m", "Centre y."),
    Key("z", "float", REQUIRED, "m",
        "Centre height; at least diameter/2 (not below the floor z = 0)."),
    Key("diameter", "float", REQUIRED, "m", "Grain diameter.", gt=0),
    Key("vx", "float", 0.0, "m/s", "Initial velocity x."),
    Key("vy", "float", 0.0, "m/s", "Initial velocity y."),
    Key("vz", "float", 0.0, "m/s", "Initial velocity z."),
    Key("fixed", "bool", False, "-", "The grain never moves."),
)

TOOL_SCHEMAS: dict[str, tuple[Key, ...]] = {
    # Sections of the case files of `tilt-test` and `analyze`, which read
    # output files and take the run's case from them; nothing else belongs there.
    "tilt": (
        Key("tilt.input", "path", None, "-",
            "tilt-test: bed or run file to tilt (required in a tilt-test case file)."),
        Key("tilt.frame", "int", -1, "-",
            "tilt-test: frame of the input file (negative counts from the end)."),
        Key("tilt.method", "choice", "exact", "-",
            "tilt-test: `exact` (critical tilt of each pivot in closed form) or `stepping` "
            "(the engine's initiation-of-motion test at tilts growing by `tilt.step_deg`).",
            choices=("exact", "stepping")),
        Key("tilt.step_deg", "float", 0.05, "deg", "tilt-test: tilt increment of `stepping`.",
            gt=0, le=5, when=("tilt.method", ("stepping",))),
    ),
    "analyze": (
        Key("analyze.runs", "paths", None, "-",
            "analyze: run files (required in an analyze case file); a name with `*`, `?` or "
            "`[` is a pattern (glob), expanded in sorted order, and must match a file."),
        Key("analyze.tilt_before", "path", None, "-",
            "analyze: tilt file of the bed before the flow."),
        Key("analyze.tilt_after", "path", None, "-",
            "analyze: tilt file of the bed after the flow."),
        Key("analyze.tau_c", "float", 0.06, "-",
            "analyze: critical Shields stress of the Fernandez-Luque & van Beek curve.", gt=0),
        Key("analyze.bin_width", "float", 0.5, "-", "analyze: width of the D/D50 bins.", gt=0),
        Key("analyze.fig10_grains", "choice", "top", "-",
            "analyze: the grains of fig10, `top` (the free grains at the top of the bed at the "
            "first frame after the spin-up, as in the paper) or `free` (every free grain).",
            choices=("top", "free")),
        Key("analyze.spin_up", "float", None, "s",
            "analyze: start of each run left out of its means (default: the run's own "
            "`flux.spin_up`).", ge=0),
    ),
    "export": (
        Key("export.input", "path", None, "-",
            "export: bed or run file to export (required in an export case file)."),
        Key("export.format", "choice", "pvd", "-",
            "export: `pvd` (ParaView time series of `.vtu` point files) or `xyz` (extended "
            "XYZ, for OVITO).", choices=("pvd", "xyz")),
        Key("export.frames", "str", ":", "-",
            "export: frames as `START:STOP:STEP` (slice rules, quoted in YAML) or one frame."),
    ),
    "render": (
        Key("render.input", "path", None, "-",
            "render: bed or run file to draw (required in a render case file)."),
        Key("render.frames", "str", ":", "-",
            "render: frames as `START:STOP:STEP` (slice rules, quoted in YAML) or one frame."),
        Key("render.times", "str", None, "s",
            "render: times `T1,T2,...` instead of `render.frames` (the nearest frames)."),
        Key("render.event", "bool", False, "-",
            "render: the frames within `render.window` of the largest flux bin's middle."),
        Key("render.window", "float", 1.0, "s", "render: half-width of `render.event`'s window.",
            gt=0),
        Key("render.color", "choice", "state", "-",
            "render: grain colours by `state`, `diameter`, `speed` or `hiding`.",
            choices=("state", "diameter", "speed", "hiding")),
        Key("render.view", "choice", "oblique", "-",
            "render: `oblique` (from upstream and above), `plan` (from above) or `side` "
            "(across the flow).", choices=("oblique", "plan", "side")),
        Key("render.size", "str", "1280x720", "px", "render: picture size `WIDTHxHEIGHT`."),
        Key("render.movie", "bool", False, "-", "render: also an MP4 of the frames."),
        Key("render.gif", "bool", False, "-", "render: also an animated GIF of the frames."),
        Key("render.fps", "float", 25.0, "1/s", "render: movie frames per second.", gt=0),
        Key("render.renderer", "choice", "auto", "-",
            "render: `ovito` (OVITO's Tachyon ray tracer), `spheres` (bedsim's own) or `auto` "
            "(OVITO where it can render, else bedsim's).", choices=("auto", "ovito", "spheres")),
    ),
}

_BY_PATH: dict[str, Key] = {k.path: k for k in SCHEMA}
_TOP_KEYS: tuple[Key, ...] = tuple(k for k in SCHEMA if not k.section)
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.section for k in SCHEMA if k.section))
_SECTION_KEYS: dict[str, tuple[Key, ...]] = {
    s: tuple(k for k in SCHEMA if k.section == s) for s in SECTIONS}
_OPTIONAL_SECTIONS = ("grains", "scene")  # may be absent (None) in a Case

for _k in SCHEMA:  # the table's own consistency
    if _k.when is not None:
        assert _BY_PATH[_k.when[0]].section == _k.section, _k.path
        assert _SECTION_KEYS[_k.section].index(_BY_PATH[_k.when[0]]) < \
            _SECTION_KEYS[_k.section].index(_k), _k.path
    assert "." not in _k.section, _k.path


# --------------------------------------------------------------------------
# Immutable records
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Particle:
    """One grain of ``scene.particles`` (SI units)."""

    x: float
    y: float
    z: float
    diameter: float
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    fixed: bool = False


assert [f.name for f in dataclasses.fields(Particle)] == [k.name for k in PARTICLE_KEYS]

_PYTYPES = {"float": float | None, "float_or_auto": float | str | None,
            "int": int | None, "bool": bool | None,
            "str": str | None, "choice": str | None, "path": str | None,
            "paths": tuple[str, ...] | None, "names": tuple[str, ...] | None,
            "particles": tuple[Particle, ...] | None}


def _make_section_class(section: str, keys: Sequence[Key] | None = None) -> type:
    keys = _SECTION_KEYS[section] if keys is None else keys
    cls = dataclasses.make_dataclass(
        section.capitalize(), [(k.name, _PYTYPES[k.type]) for k in keys], frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = (f"The ``{section}`` section (generated from SCHEMA). Keys: "
                   + ", ".join(k.name for k in keys)
                   + ". Keys the chosen variant does not use are None.")
    return cls


SECTION_CLASSES: dict[str, type] = {s: _make_section_class(s) for s in SECTIONS}
TOOL_CLASSES: dict[str, type] = {s: _make_section_class(s, keys)
                                 for s, keys in TOOL_SCHEMAS.items()}
globals().update({cls.__name__: cls for cls in SECTION_CLASSES.values()})
globals().update({cls.__name__: cls for cls in TOOL_CLASSES.values()})


@dataclass(frozen=True)
class Case:
    """A validated, immutable case. ``source`` is not part of equality.

    ``grains`` is None only when ``scene.particles`` is given and the file
    has no ``grains`` section; ``scene.particles`` is None when no scene is
    given. Keys the chosen variants do not use are None.
    """

    name: str
    seed: int
    fluid: Any
    sediment: Any
    domain: Any
    grains: Any
    bed: Any
    forcing: Any
    physics: Any
    lift: Any
    drag: Any
    wake: Any
    rolling: Any
    gravity: Any
    collisions: Any
    flux: Any
    engine: Any
    time: Any
    output: Any
    scene: Any
    source: str = field(default="<text>", compare=False)

    @property
    def largest_diameter(self) -> float:
        """Largest grain diameter possible (scene, else the distribution)."""
        return _diameter_range(self)[1]

    @property
    def smallest_diameter(self) -> float:
        """Smallest grain diameter possible (scene, else the distribution)."""
        return _diameter_range(self)[0]

    def to_dict(self) -> dict:
        """The resolved case as plain nested dicts/lists (only used keys)."""
        out: dict[str, Any] = {k.name: getattr(self, k.name) for k in _TOP_KEYS}
        for sec in SECTIONS:
            rec = getattr(self, sec)
            if rec is None:
                continue
            if sec == "scene":
                if rec.particles is None:
                    continue
                out[sec] = {"particles": [dataclasses.asdict(p) for p in rec.particles]}
                continue
            out[sec] = {k.name: list(v) if isinstance(v, tuple) else v
                        for k in _SECTION_KEYS[sec]
                        if (v := getattr(rec, k.name)) is not None}
        return out

    def to_yaml(self) -> str:
        """The full resolved case as YAML; :func:`case_from_text` reads it back equal."""
        data = self.to_dict()
        if "scene" in data:
            data["scene"] = {"particles": [_Flow(p) for p in data["scene"]["particles"]]}
        return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                         width=100)


assert [f.name for f in dataclasses.fields(Case)] == \
    [k.name for k in _TOP_KEYS] + list(SECTIONS) + ["source"]


class _Flow(dict):
    pass


class _Dumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):
    pass


_Dumper.add_representer(
    _Flow, lambda d, data: d.represent_mapping("tag:yaml.org,2002:map", data.items(),
                                               flow_style=True))


def _diameter_range(case: Case) -> tuple[float, float]:
    if case.scene is not None and case.scene.particles is not None:
        ds = [p.diameter for p in case.scene.particles]
        return min(ds), max(ds)
    g = case.grains
    if g.distribution == "uniform":
        return g.diameter, g.diameter
    return g.min, g.max


# --------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------

@dataclass
class _Ctx:
    file: str
    base_dir: str  # for relative paths in the file
    overrides: frozenset = frozenset()  # dotted paths set by --set
    check_files: bool = True
    default_name: str = "case"

    def file_for(self, *paths: str) -> str:
        """``--set`` when any of ``paths`` overlaps an overridden path."""
        for p in paths:
            for o in self.overrides:
                if _overlaps(p, o):
                    return SET
        return self.file

    def error(self, key: str, message: str, *also: str) -> InputError:
        return InputError(self.file_for(key, *also), key, message)


def _overlaps(a: str, b: str) -> bool:
    def under(x, y):
        return x == y or x.startswith(y + ".") or x.startswith(y + "[")
    return under(a, b) or under(b, a)


def _show(v: Any) -> str:
    """A value as the user would have written it, kept short."""
    if v is None:
        return "nothing (null)"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, Mapping):
        return "a mapping"
    if isinstance(v, (list, tuple)):
        return "a list"
    text = repr(v) if isinstance(v, str) else (repr(float(v)) if isinstance(v, float) else str(v))
    return text if len(text) <= 60 else text[:57] + "..."


def _num(v: float) -> str:
    return f"{v:g}"


def _unit(k: Key) -> str:
    return "" if k.unit == "-" else " " + k.unit


def _suggest(name: str, valid: Sequence[str], prefix: str) -> str:
    close = difflib.get_close_matches(name, list(valid), n=1)
    if close:
        return f"did you mean '{prefix}{close[0]}'?"
    return "valid keys here: " + ", ".join(valid)


def _coerce(k: Key, v: Any, path: str, ctx: _Ctx) -> Any:
    """Type-check and range-check one value; returns the converted value."""
    t = k.type
    if v is None:
        raise ctx.error(path, "has no value; give one or remove the key")
    if t == "float_or_auto":
        if isinstance(v, str) and v == "auto":
            return v
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            extra = " (a boolean)" if isinstance(v, bool) else ""
            unit = f" ({k.unit})" if k.unit != "-" else ""
            raise ctx.error(path, f"must be a number{unit} or auto, got {_show(v)}{extra}")
        t = "float"  # a number: checked as one
    if t in ("float", "int"):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            what = "a whole number" if t == "int" else "a number"
            extra = " (a boolean)" if isinstance(v, bool) else ""
            unit = f" ({k.unit})" if k.unit != "-" else ""
            raise ctx.error(path, f"must be {what}{unit}, got {_show(v)}{extra}")
        if not isinstance(v, numbers.Integral):
            v = float(v)
            if not math.isfinite(v):
                raise ctx.error(path, f"must be a finite number, got {_show(v)}")
        if t == "int":
            if isinstance(v, float):
                if not v.is_integer():
                    raise ctx.error(path, f"must be a whole number, got {_show(v)}")
            v = int(v)
        else:
            v = float(v)
        _check_range(k, v, path, ctx)
        return v
    if t == "bool":
        if not isinstance(v, bool):
            raise ctx.error(path, f"must be true or false, got {_show(v)}")
        return v
    if t == "paths":
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, (list, tuple)):
            raise ctx.error(path, f"must be a list of file names, got {_show(v)}")
        if not v:
            raise ctx.error(path, "must name at least one file, got an empty list")
        one = dataclasses.replace(k, type="path")
        out = []
        for i, item in enumerate(v):
            if isinstance(item, str) and any(c in item for c in "*?["):
                out.extend(_glob(item, f"{path}[{i}]", ctx))
            else:
                out.append(_coerce(one, item, f"{path}[{i}]", ctx))
        return tuple(out)
    if t == "names":
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) for x in v):
            raise ctx.error(path, f"must be a list of names, got {_show(v)}")
        for x in v:
            if x not in k.choices:
                close = difflib.get_close_matches(x, k.choices, n=1)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                raise ctx.error(path, f"unknown name {_show(x)}; allowed: "
                                f"{', '.join(k.choices)}{hint}")
        if len(set(v)) != len(v):
            raise ctx.error(path, f"names a variable twice: {_show(v)}")
        return tuple(c for c in k.choices if c in v)  # in the table's order
    if t in ("str", "choice", "path"):
        if not isinstance(v, str):
            raise ctx.error(path, f"must be text (quote it), got {_show(v)}")
        if t == "choice" and v not in k.choices:
            opts = ", ".join(f"'{c}'" for c in k.choices)
            close = difflib.get_close_matches(v, k.choices, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ctx.error(path, f"must be one of {opts}, got {_show(v)}{hint}")
        if not v.strip():
            raise ctx.error(path, "must not be empty")
        if t == "path":
            v = _resolve_path(v, path, ctx)
        return v
    raise AssertionError(f"unknown key type {t!r}")  # pragma: no cover


def _glob(pattern: str, path: str, ctx: _Ctx) -> list[str]:
    """The files a pattern of a ``paths`` key matches, sorted (relative to
    the case file's folder, like a plain name); none is an error."""
    import glob

    found = sorted(os.path.normpath(f) for f in glob.glob(_absolute_path(pattern, path, ctx))
                   if os.path.isfile(f))
    if not found and ctx.check_files:
        raise ctx.error(path, f"no file matches the pattern {_show(pattern)}")
    return found


def _check_range(k: Key, v: float, path: str, ctx: _Ctx) -> None:
    ok = ((k.gt is None or v > k.gt) and (k.ge is None or v >= k.ge)
          and (k.lt is None or v < k.lt) and (k.le is None or v <= k.le))
    if ok:
        return
    parts = [f"{op} {_num(b)}" for op, b in ((">", k.gt), (">=", k.ge), ("<", k.lt), ("<=", k.le))
             if b is not None]
    alt = " or auto" if k.type == "float_or_auto" else ""
    raise ctx.error(path, f"must be {' and '.join(parts)}{_unit(k)}{alt}, got {_show(v)}")


def _absolute_path(v: str, path: str, ctx: _Ctx) -> str:
    """The file name ``v`` of key ``path`` as an absolute, normalised path."""
    p = os.path.expanduser(v)
    if not os.path.isabs(p):
        # A path given with --set is relative to the working directory (the
        # shell's view); one in the case file is relative to the file's folder.
        base = os.getcwd() if ctx.file_for(path) == SET else ctx.base_dir
        p = os.path.join(base, p)
    return os.path.normpath(os.path.abspath(p))


def _resolve_path(v: str, path: str, ctx: _Ctx) -> str:
    p = _absolute_path(v, path, ctx)
    if ctx.check_files and not os.path.isfile(p):
        raise ctx.error(path, f"no such file: {p}")
    return p


def _section_mapping(raw: Mapping, sec: str, ctx: _Ctx) -> dict | None:
    """The mapping for a section, None when absent; checks unknown keys."""
    if sec not in raw:
        return None
    val = raw[sec]
    if val is None:
        return {}
    if not isinstance(val, Mapping):
        names = ", ".join(k.name for k in _SECTION_KEYS[sec])
        raise ctx.error(sec, f"must be a mapping of keys ({names}), got {_show(val)}")
    valid = [k.name for k in _SECTION_KEYS[sec]]
    for name in val:
        if name not in valid:
            raise ctx.error(f"{sec}.{name}",
                            "unknown key; " + _suggest(str(name), valid, sec + "."))
    return dict(val)


def _validate_section(keys: Sequence[Key], given: Mapping, ctx: _Ctx, values: dict,
                      prefix: str = "") -> dict:
    """Validate ``given`` against ``keys``; fills ``values`` (by full path)."""
    out = {}
    for k in keys:
        full = prefix + k.path
        if k.when is not None:
            sel_path, used_with = k.when
            sel = values[prefix + sel_path]
            if sel not in used_with:
                if k.name in given:
                    allowed = ", ".join(used_with)
                    where = ""
                    if ctx.file_for(full) != ctx.file_for(prefix + sel_path):
                        where = f" from {ctx.file}"  # the selector came from --set
                    raise ctx.error(
                        full, f"not used with {sel_path}: {sel} (only with {allowed}); "
                        f"remove it{where}", prefix + sel_path)
                values[full] = out[k.name] = None
                continue
        if k.name in given:
            if k.type == "particles":
                v = _particles(given[k.name], full, ctx)
            else:
                v = _coerce(k, given[k.name], full, ctx)
        elif k.default is REQUIRED:
            hint = f" ({k.unit})" if k.unit != "-" else ""
            if k.choices:
                hint = " (one of " + ", ".join(k.choices) + ")"
            if k.when is not None:
                hint += f" for {k.when[0]}: {values[prefix + k.when[0]]}"
            raise ctx.error(full, f"required{hint}; it has no default", *(
                [prefix + k.when[0]] if k.when else []))
        elif isinstance(k.default, Derived):
            v = k.default.fn(values, ctx)
        else:
            v = k.default
        values[full] = out[k.name] = v
    return out


def _particles(v: Any, path: str, ctx: _Ctx) -> tuple[Particle, ...] | None:
    if v is None:
        return None
    if not isinstance(v, (list, tuple)):
        raise ctx.error(path,
                        f"must be a list of particles ({{x, y, z, diameter}}), got {_show(v)}")
    if not v:
        raise ctx.error(path, "must list at least one particle (or leave scene out)")
    valid = [k.name for k in PARTICLE_KEYS]
    out = []
    for i, item in enumerate(v):
        p = f"{path}[{i}]"
        if not isinstance(item, Mapping):
            raise ctx.error(p, f"must be a mapping with keys x, y, z, diameter, got {_show(item)}")
        for name in item:
            if name not in valid:
                raise ctx.error(f"{p}.{name}",
                                "unknown key; " + _suggest(str(name), valid, p + "."))
        vals = _validate_section(PARTICLE_KEYS, item, ctx, {}, prefix=p + ".")
        if vals["z"] < vals["diameter"] / 2 - 1e-9:
            raise ctx.error(
                f"{p}.z", f"must be >= diameter/2 ({_num(vals['diameter'] / 2)} m) so the grain "
                f"is not below the floor z = 0, got {_show(vals['z'])}", f"{p}.diameter")
        out.append(Particle(**vals))
    return tuple(out)


def _build(raw: Any, ctx: _Ctx) -> Case:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise InputError(ctx.file, None,
                         f"a case file must be a mapping of sections, got {_show(raw)}")
    top_valid = [k.name for k in _TOP_KEYS] + list(SECTIONS)
    for name in raw:
        if name not in top_valid:
            raise ctx.error(str(name), "unknown key; " + _suggest(str(name), top_valid, ""))

    values: dict[str, Any] = {}
    top = _validate_section(_TOP_KEYS, raw, ctx, values)
    given = {s: _section_mapping(raw, s, ctx) for s in SECTIONS}
    records: dict[str, Any] = {}
    for sec in SECTIONS:
        if given[sec] is None and sec == "grains":
            records[sec] = None
            continue
        vals = _validate_section(_SECTION_KEYS[sec], given[sec] or {}, ctx, values)
        records[sec] = SECTION_CLASSES[sec](**vals)

    scene = records["scene"].particles
    if scene is None and records["grains"] is None:
        raise ctx.error("grains", "required unless scene.particles is given, e.g. "
                        "grains: {distribution: uniform, diameter: 0.005}", "scene")
    case = Case(**top, **records, source=ctx.file)
    _cross_checks(case, ctx)
    return case


def _cross_checks(case: Case, ctx: _Ctx) -> None:
    missing = [v for v in REQUIRED_FRAME_VARIABLES if v not in case.output.variables]
    if missing:
        raise ctx.error("output.variables", f"must keep {', '.join(missing)}: every reader of "
                        f"run files needs {', '.join(REQUIRED_FRAME_VARIABLES)}")
    g = case.grains
    # Lognormal bounds: min <= mean <= max and min < max.
    if g is not None and g.distribution == "lognormal":
        if g.min > g.mean:
            raise ctx.error("grains.min", f"must be <= grains.mean ({_num(g.mean)} m), "
                            f"got {_show(g.min)}", "grains.mean")
        if g.max < g.mean:
            raise ctx.error("grains.max", f"must be >= grains.mean ({_num(g.mean)} m), "
                            f"got {_show(g.max)}", "grains.mean")
        if not g.min < g.max:
            raise ctx.error("grains.max", f"must be > grains.min ({_num(g.min)} m), "
                            f"got {_show(g.max)}", "grains.min", "grains.mean")

    if case.scene.particles is not None:
        d_keys = ("scene.particles",)
    elif g.distribution == "uniform":
        d_keys = ("grains.diameter",)
    else:
        d_keys = ("grains.min", "grains.max", "grains.mean")
    dmin, dmax = case.smallest_diameter, case.largest_diameter

    for side in ("length", "width"):
        size = getattr(case.domain, side)
        if not size > 2 * dmax:
            raise ctx.error(
                f"domain.{side}", f"must exceed 2 x the largest grain diameter "
                f"(2 x {_num(dmax)} m = {_num(2 * dmax)} m) so that minimum-image periodic "
                f"geometry holds, got {_show(size)}", *d_keys)

    tol = case.collisions.tolerance
    if not tol < 1e-3 * dmin:
        raise ctx.error(
            "collisions.tolerance", f"must be < 1e-3 x the smallest grain diameter "
            f"(1e-3 x {_num(dmin)} m = {_num(1e-3 * dmin)} m), got {_show(tol)}", *d_keys)

    dt, oi = case.time.dt, case.time.output_interval
    if oi < dt:
        raise ctx.error("time.output_interval", f"must be >= time.dt ({_num(dt)} s), "
                        f"got {_show(oi)}", "time.dt")
    ratio = oi / dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ctx.error("time.output_interval", f"must be a whole multiple of time.dt "
                        f"({_num(dt)} s), got {_show(oi)} ({ratio:.6g} x dt)", "time.dt")
    duration = case.time.duration
    steps = duration / dt
    if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-9 * steps:
        raise ctx.error("time.duration", f"must be a whole number of steps of time.dt "
                        f"({_num(dt)} s), got {_show(duration)} ({steps:.6g} x dt)", "time.dt")
    if oi > duration * (1.0 + 1e-12):
        raise ctx.error("time.output_interval", f"must be <= time.duration "
                        f"({_num(duration)} s), got {_show(oi)}", "time.duration")


# --------------------------------------------------------------------------
# Overrides
# --------------------------------------------------------------------------

_PART_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[[0-9]+\])*)$")


def _parse_set(s: str) -> tuple[str, list, Any]:
    if not isinstance(s, str) or "=" not in s:
        raise InputError(SET, None, f"expected KEY=VALUE, got {_show(s)}")
    key, _, text = s.partition("=")
    key = key.strip()
    steps: list = []
    for part in key.split("."):
        m = _PART_RE.match(part.strip())
        if not m:
            raise InputError(SET, key or None,
                             f"bad key in {_show(s)}; expected a dotted path such as grains.mean")
        steps.append(m.group(1))
        steps.extend(int(i) for i in re.findall(r"\[([0-9]+)\]", m.group(2)))
    try:
        value = yaml.load(text, Loader=_FastLoader) if text.strip() else None
    except yaml.YAMLError as exc:
        err = _yaml_error(SET, exc, f"cannot read the value {_show(text)}")
        raise InputError(SET, key, err.message) from None
    if value is None:
        raise InputError(SET, key, "has no value; write KEY=VALUE")
    return key, steps, value


def _apply(raw: Any, sets: Sequence[str]) -> tuple[dict, frozenset]:
    if isinstance(sets, str):
        sets = [sets]
    out = copy.deepcopy(raw) if raw is not None else {}
    if not isinstance(out, dict):
        raise InputError(SET, None, "cannot override keys: the case is not a mapping")
    paths = set()
    for s in sets:
        key, steps, value = _parse_set(s)
        node: Any = out
        where = prev = ""
        for i, step in enumerate(steps):
            last = i == len(steps) - 1
            if isinstance(step, int):
                where += f"[{step}]"
                if not isinstance(node, list):
                    raise InputError(SET, key, f"cannot index {prev}: it is not a list")
                if step >= len(node):
                    raise InputError(SET, key, f"{where} does not exist "
                                     f"(the list has {len(node)} entries)")
            else:
                where += ("." if where else "") + step
                if not isinstance(node, dict):
                    raise InputError(SET, key, f"cannot set {step!r}: {prev} is not a section")
                if not last and (step not in node or node[step] is None):
                    node[step] = [] if isinstance(steps[i + 1], int) else {}
            if last:
                node[step] = value
            else:
                prev = where
                node = node[step]
        paths.add(where)
    return out, frozenset(paths)


def apply_overrides(raw: dict, sets: Sequence[str]) -> dict:
    """Return a copy of ``raw`` with ``--set a.b=value`` overrides applied.

    Values are YAML (read with :class:`CaseLoader`, so ``1e-4`` is a float);
    missing sections are created; ``scene.particles=[...]`` replaces the whole
    list and ``scene.particles[2].x=0.1`` sets one entry. ``raw`` is not
    modified. A malformed override is an ``InputError`` with file ``--set``.
    """
    return _apply(raw, sets)[0]


# --------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------

def case_from_dict(raw: Any, *, source: str = "<text>", base_dir: str | None = None,
                   sets: Sequence[str] = (), check_files: bool = True,
                   default_name: str = "case") -> Case:
    """Validate an already parsed case (e.g. one a sweep built) into a :class:`Case`."""
    if sets and (raw is None or isinstance(raw, Mapping)):
        merged, overridden = _apply(raw, sets)
    else:  # nothing to override, or not a mapping: _build reports it against the file
        merged, overridden = raw, frozenset()
    ctx = _Ctx(file=source, base_dir=os.path.abspath(base_dir or os.getcwd()),
               overrides=overridden, check_files=check_files, default_name=default_name)
    return _build(merged, ctx)


def case_from_text(text: str, *, source: str = "<text>", base_dir: str | None = None,
                   sets: Sequence[str] = (), check_files: bool = True) -> Case:
    """Read a case from YAML text (e.g. the ``config`` attribute of an output file).

    Relative paths resolve against ``base_dir`` (default: the working
    directory); ``check_files=False`` skips the check that ``forcing.file``
    exists (for reloading a stored case on another machine).
    """
    raw = parse_yaml(text, source)
    return case_from_dict(raw, source=source, base_dir=base_dir, sets=sets,
                          check_files=check_files)


def tool_options(section: str, raw: Any, *, source: str, base_dir: str | None = None,
                 sets: Sequence[str] = (), check_files: bool = True):
    """Validate the options of ``tilt-test`` or ``analyze`` (``section`` is
    ``tilt`` or ``analyze``): ``raw`` is a mapping that holds at most ``name``
    and that section (a case file of those commands, or the command-line
    options gathered under the section). Returns the frozen section record.
    """
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise InputError(source, None,
                         f"a case file must be a mapping of sections, got {_show(raw)}")
    merged, overridden = _apply(raw, sets) if sets else (dict(raw), frozenset())
    ctx = _Ctx(file=source, base_dir=os.path.abspath(base_dir or os.getcwd()),
               overrides=overridden, check_files=check_files)
    for name in merged:
        if name not in ("name", section):
            if name in SECTIONS or name == "seed":
                raise ctx.error(str(name), f"only 'name' and '{section}' belong here: the grains "
                                "and the run's case come from the output files")
            raise ctx.error(str(name), "unknown key; " + _suggest(str(name), [section], ""))
    keys = TOOL_SCHEMAS[section]
    given = merged.get(section)
    if given is None:
        given = {}
    if not isinstance(given, Mapping):
        names = ", ".join(k.name for k in keys)
        raise ctx.error(section, f"must be a mapping of keys ({names}), got {_show(given)}")
    valid = [k.name for k in keys]
    for name in given:
        if name not in valid:
            raise ctx.error(f"{section}.{name}",
                            "unknown key; " + _suggest(str(name), valid, section + "."))
    vals = _validate_section(keys, given, ctx, {})
    return TOOL_CLASSES[section](**vals)


def read_case_text(path: str | os.PathLike) -> str:
    """The text of a case file; a missing or unreadable file is an :class:`InputError`."""
    file = os.fspath(path)
    try:
        with open(file, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise InputError(file, None, "no such case file") from None
    except IsADirectoryError:
        raise InputError(file, None, "is a folder, not a case file") from None
    except UnicodeDecodeError as exc:
        raise InputError(file, None, f"is not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise InputError(file, None, f"cannot read it ({exc.strerror})") from None
    return text


def load_tool_file(path: str | os.PathLike, section: str, sets: Sequence[str] = (),
                   raw: Any = None):
    """Read a ``tilt-test`` or ``analyze`` case file: see :func:`tool_options`.
    ``raw``: its YAML, when the caller has parsed it already."""
    file = os.fspath(path)
    if raw is None:
        raw = parse_yaml(read_case_text(file), file)
    return tool_options(section, raw, source=file,
                        base_dir=os.path.dirname(os.path.abspath(file)), sets=sets)


def load_case(path: str | os.PathLike, sets: Sequence[str] = ()) -> Case:
    """Read, override and validate a YAML case file."""
    file = os.fspath(path)
    raw = parse_yaml(read_case_text(file), file)
    return case_from_dict(raw, source=file, base_dir=os.path.dirname(os.path.abspath(file)),
                          sets=sets, default_name=Path(file).stem or "case")


def defaults_markdown() -> str:
    """A Markdown table (key | default | unit | meaning) generated from the schema."""
    def default(k: Key) -> str:
        if k.default is REQUIRED:
            return "required"
        if isinstance(k.default, Derived):
            return k.default.doc
        if k.default is None:
            return "none"
        if isinstance(k.default, bool):
            return "`true`" if k.default else "`false`"
        if isinstance(k.default, tuple):
            return "`[" + ", ".join(k.default) + "]`"
        return f"`{k.default}`"

    def meaning(k: Key) -> str:
        text = k.doc
        if k.choices:
            text += (" A list of " if k.type == "names" else " One of ") + ", ".join(
                f"`{c}`" for c in k.choices) + "."
        rng = [f"{op} {_num(b)}" for op, b in
               ((">", k.gt), (">=", k.ge), ("<", k.lt), ("<=", k.le)) if b is not None]
        if k.type == "float_or_auto":
            bounds = " " + " and ".join(rng) if rng else ""
            text += f" Allowed: a number{bounds}, or `auto`."
        elif rng:
            text += " Allowed: " + " and ".join(rng) + "."
        if k.when is not None:
            text += f" Only with `{k.when[0]}: " + " | ".join(k.when[1]) + "`."
        return text.replace("|", "\\|")

    rows = ["| key | default | unit | meaning |", "|---|---|---|---|"]
    keys = list(SCHEMA) + [dataclasses.replace(k, path=f"scene.particles[].{k.path}")
                           for k in PARTICLE_KEYS]
    keys += [k for tool in TOOL_SCHEMAS.values() for k in tool]
    for k in keys:
        unit = "" if k.unit == "-" else k.unit
        rows.append(f"| `{k.path}` | {default(k)} | {unit} | {meaning(k)} |")
    return "\n".join(rows) + "\n"


def stored_cases(path):
    """The case stored in a bed or run file, and the still-water copy the
    tilting board uses (constant zero forcing, drag off, gravity untilted).
    Also whether the file is a bed file and its number of frames."""
    import numpy as np

    from bedsim.io.netcdf import open_netcdf

    name = str(path)
    with open_netcdf(name) as ds:
        if "config" not in ds.ncattrs():
            raise InputError(name, "config", "attribute missing: not a bedsim bed or run file")
        text = str(ds.getncattr("config"))
        is_bed = "bed_method" in ds.ncattrs()
        times = np.asarray(ds["time"][:], dtype=float) if "time" in ds.variables else np.zeros(0)
    case = case_from_text(text, source=name, check_files=False)
    raw = parse_yaml(text, name)
    raw["forcing"] = {"kind": "constant", "mean": 0.0}
    raw.setdefault("physics", {})["drag"] = False
    raw.setdefault("gravity", {})["tilt_deg"] = 0.0
    still = case_from_dict(raw, source=name, check_files=False)
    return case, still, is_bed, times
