"""Sweep files: one YAML file -> the validated members of a parameter sweep.

A sweep file names a base case and the case keys to vary (docs/sweeps.md)::

    base: ../paper_mixed.yaml          # a case file, or an inline case (a mapping)
    set: {time.duration: 5.0}          # keys every member takes (optional; a section
                                       # given as a mapping replaces the base's)
    axes:
      forcing.scale: [1.0, 1.2, 1.4]   # a list, or {start, stop, num} (both ends included)
    combine: product                   # product (every combination) or zip (the i-th of each)
    seeds: 4                           # seeds base seed + 0 ... 3 for every point
    bed: shared                        # one bed from the base seed, or one per member
    output: fig8_runs                  # folder of the member files (default: the sweep's name)

Members are numbered from 0: the points of the axes in order (the last axis
varies fastest), and within a point the seeds. Each member is a full case,
validated here, before anything runs; its files are named by the sweep, its
index and :func:`member_hash` of its overrides (seed included), so that a
member whose overrides change gets a new name.

Errors are :class:`InputError` naming the sweep file and the key
(``axes.forcing.scale``), or the member and key whose case is invalid.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bedsim.edge.case import (
    _BY_PATH,
    PARTICLE_KEYS,
    SECTIONS,
    SET,
    Case,
    _show,
    _suggest,
    case_from_dict,
    parse_yaml,
    read_case_text,
)
from bedsim.edge.errors import InputError

TOP_KEYS = ("name", "base", "set", "axes", "combine", "seeds", "bed", "output")
COMBINE = ("product", "zip")
BED_MODES = ("shared", "per-member")

#: Keys a geometric (sequential-deposition) bed depends on, besides the seed;
#: a dynamic bed depends on every key but these (:func:`bed_overrides`).
GEOMETRIC_BED_SECTIONS = ("grains", "bed", "domain")
GEOMETRIC_BED_KEYS = ("collisions.tolerance",)
NOT_BED_SECTIONS = ("forcing", "flux", "output")
NOT_BED_KEYS = ("name", "seed", "time.duration", "time.output_interval")

_SIGNIFICANT = 12  # digits kept of the values of a {start, stop, num} range


@dataclass(frozen=True)
class Member:
    """One member of a sweep.

    ``overrides``: the swept case keys and their values for this member (in
    the order of the sweep file's axes; the seed is ``seed``); ``stem``: the
    name of its files without extension; ``bed``: the stem of its shared bed
    file, None when it builds its own (``bed: per-member``, or a scene).
    """

    index: int
    overrides: dict
    seed: int
    stem: str
    case: Case
    bed: str | None
    bed_case: Case | None

    def overrides_text(self) -> str:
        """The overrides as ``key=value`` words (values as JSON), no seed."""
        return " ".join(f"{k}={json.dumps(v)}" for k, v in self.overrides.items())


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file: its members and where their files go."""

    file: str
    name: str
    output: Path
    keys: tuple[str, ...]
    combine: str
    seeds: int
    bed: str
    members: tuple[Member, ...]

    @property
    def manifest(self) -> Path:
        return self.output / "manifest.csv"


def member_hash(overrides: Mapping, seed: int) -> str:
    """Eight hex digits of the SHA-256 of the overrides and seed (keys
    sorted, values as JSON): the same member gets the same name on every
    machine and in every run of the sweep."""
    text = json.dumps({"overrides": dict(overrides), "seed": int(seed)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def is_sweep_file(raw: Any) -> bool:
    """Is the parsed YAML a sweep file (it has ``axes`` or ``base``)?"""
    return isinstance(raw, Mapping) and ("axes" in raw or "base" in raw)


def _known_key(key: str) -> bool:
    if key in _BY_PATH:
        return True
    head, _, field = key.rpartition(".")
    return (head.startswith("scene.particles[") and head.endswith("]")
            and field in {k.path for k in PARTICLE_KEYS})


def _check_key(key: str, where: str, file: str, whole: bool = False) -> None:
    """A case key a sweep may set (under ``where``: ``axes`` or ``set``):
    any key of the case, or a whole section when ``whole``; not ``seed``
    nor ``name``, which the sweep sets itself."""
    if key == "seed":
        raise InputError(file, f"{where}.seed", "members take the base's seed plus 0 ... "
                         "seeds - 1: give their number as 'seeds: N'")
    if key == "name":
        raise InputError(file, f"{where}.name", "members are named by the sweep")
    if not (whole or _known_key(key)):
        raise InputError(file, f"{where}.{key}",
                         "unknown case key; " + _suggest(key, sorted(_BY_PATH), ""))


def _range_values(spec: Mapping, where: str, file: str) -> list:
    for k in spec:
        if k not in ("start", "stop", "num"):
            raise InputError(file, f"{where}.{k}", "unknown key; a range has start, stop, num")
    missing = [k for k in ("start", "stop", "num") if k not in spec]
    if missing:
        raise InputError(file, where, f"a range needs start, stop and num (missing: "
                         f"{', '.join(missing)})")
    start, stop, num = spec["start"], spec["stop"], spec["num"]
    for k, v in (("start", start), ("stop", stop)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(file, f"{where}.{k}", f"must be a number, got {_show(v)}")
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise InputError(file, f"{where}.num", f"must be a whole number >= 1, got {_show(num)}")
    if num == 1:
        return [start]
    step = (stop - start) / (num - 1)
    values = [float(f"{start + i * step:.{_SIGNIFICANT}g}") for i in range(num)]
    if isinstance(start, int) and isinstance(stop, int) and all(v.is_integer() for v in values):
        return [int(v) for v in values]
    return values


def _axis_values(key: str, spec: Any, file: str) -> list:
    where = f"axes.{key}"
    if isinstance(spec, Mapping):
        return _range_values(spec, where, file)
    if not isinstance(spec, list):
        raise InputError(file, where, f"must be a list of values or {{start, stop, num}}, "
                         f"got {_show(spec)}")
    if not spec:
        raise InputError(file, where, "is empty: give at least one value")
    return list(spec)


def _axes(raw: Any, file: str) -> dict[str, list]:
    if not isinstance(raw, Mapping) or not raw:
        raise InputError(file, "axes", "must be a mapping of case keys to values, e.g. "
                         "axes: {forcing.scale: [1.0, 1.2]}")
    axes = {}
    for key, spec in raw.items():
        key = str(key)
        _check_key(key, "axes", file)
        axes[key] = _axis_values(key, spec, file)
    return axes


def _points(axes: dict[str, list], combine: str, file: str) -> list[dict]:
    keys = list(axes)
    if combine == "zip":
        lengths = {k: len(v) for k, v in axes.items()}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{k}: {n}" for k, n in lengths.items())
            raise InputError(file, f"axes.{keys[-1]}", f"combine: zip needs axes of equal "
                             f"length, got {shown}")
        return [dict(zip(keys, values)) for values in zip(*axes.values())]
    points = [{}]
    for k in keys:
        points = [dict(p, **{k: v}) for p in points for v in axes[k]]
    return points


def _choice(raw: Mapping, key: str, choices: Sequence[str], default: str, file: str) -> str:
    value = raw.get(key, default)
    if value not in choices:
        raise InputError(file, key, f"must be one of {', '.join(choices)}, got {_show(value)}")
    return value


def _absolute(key: str, value: Any, folder: str) -> Any:
    """A path value of an axis, relative to the sweep file's folder."""
    k = _BY_PATH.get(key)
    if k is None or k.type not in ("path", "paths") or not isinstance(value, str):
        return value
    return os.path.normpath(os.path.join(folder, os.path.expanduser(value)))


def bed_overrides(overrides: Mapping, method: str) -> dict:
    """The overrides a shared bed must take from a member: those of the keys
    its builder reads (geometric: grains, bed, domain and the contact
    tolerance; dynamic: everything but the forcing, flux, output and run
    length, since it drops grains through the engine)."""
    def matters(key: str) -> bool:
        section = key.split(".")[0]
        if method == "dynamic":
            return section not in NOT_BED_SECTIONS and key not in NOT_BED_KEYS
        return section in GEOMETRIC_BED_SECTIONS or key in GEOMETRIC_BED_KEYS
    return {k: v for k, v in overrides.items() if matters(k)}


def _member_case(base: dict, overrides: Mapping, seed: int | None, name: str, where: str,
                 key_file: str, base_dir: str, check_files: bool,
                 fixed: Sequence[str] = (), sets: Sequence[str] = ()) -> Case:
    """The case of the base with the sweep's ``fixed`` keys, the command
    line's ``sets``, the swept ``overrides``, ``seed`` (None: the base's)
    and ``name``. An invalid value names its axis (``axes.KEY``) or the
    sweep's ``set.KEY`` in the sweep file ``where``; one from the command
    line names ``--set``."""
    swept = [f"{k}={json.dumps(v)}" for k, v in overrides.items()]
    raw = dict(base, name=name) if seed is None else dict(base, seed=seed, name=name)
    try:
        return case_from_dict(raw, source=key_file, base_dir=base_dir,
                              sets=[*fixed, *sets, *swept], check_files=check_files)
    except InputError as err:
        if err.file == SET:
            if err.key in overrides:
                raise InputError(where, f"axes.{err.key}", err.message) from None
            for f in fixed:
                key = f.split("=", 1)[0]
                if err.key == key or str(err.key).startswith(key + "."):
                    raise InputError(where, f"set.{err.key}", err.message) from None
        raise


def _fixed(raw: Any, file: str, folder: str) -> list[str]:
    """The ``set`` mapping of a sweep file as ``KEY=VALUE`` overrides."""
    if raw is None:
        return []
    if not isinstance(raw, Mapping):
        raise InputError(file, "set", f"must be a mapping of case keys to values, "
                         f"got {_show(raw)}")
    out = []
    for key, value in raw.items():
        key = str(key)
        _check_key(key, "set", file, whole=key in SECTIONS and isinstance(value, Mapping))
        out.append(f"{key}={json.dumps(_absolute(key, value, folder))}")
    return out


def _base(raw: Any, file: str, folder: str) -> tuple[dict, str, str]:
    """(the base case as a mapping, the file its errors name, its folder)."""
    if isinstance(raw, str):
        path = os.path.normpath(os.path.join(folder, os.path.expanduser(raw)))
        try:
            text = read_case_text(path)
        except InputError as err:
            raise InputError(file, "base", err.message + f" ({path})") from None
        case_raw = parse_yaml(text, path)
        where, base_dir = path, os.path.dirname(path)
    elif isinstance(raw, Mapping):
        case_raw, where, base_dir = dict(raw), file, folder
    else:
        raise InputError(file, "base", f"must be a case file name or a case (a mapping), "
                         f"got {_show(raw)}")
    if not isinstance(case_raw, Mapping):
        raise InputError(where, None, f"a case file must be a mapping of sections, "
                         f"got {_show(case_raw)}")
    return dict(case_raw), where, base_dir


def sweep_from_dict(raw: Any, file: str, sets: Sequence[str] = (),
                    check_files: bool = True) -> Sweep:
    """Validate a parsed sweep file (``file`` names it in errors and sets
    the folder of its relative paths); ``sets`` override keys of the base."""
    folder = os.path.dirname(os.path.abspath(file))
    if not isinstance(raw, Mapping):
        raise InputError(file, None, f"a sweep file must be a mapping, got {_show(raw)}")
    for key in raw:
        if key not in TOP_KEYS:
            raise InputError(file, str(key), "unknown key; " + _suggest(str(key), TOP_KEYS, ""))
    if "base" not in raw:
        raise InputError(file, "base", "required: the case file (or inline case) to vary")
    if "axes" not in raw:
        raise InputError(file, "axes", "required: the case keys to vary and their values")
    name = raw.get("name", Path(file).stem or "sweep")
    if not isinstance(name, str) or not name.strip() or os.sep in name:
        raise InputError(file, "name", f"must be a plain name (no '{os.sep}'), got {_show(name)}")
    combine = _choice(raw, "combine", COMBINE, "product", file)
    bed = _choice(raw, "bed", BED_MODES, "shared", file)
    seeds = raw.get("seeds", 1)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise InputError(file, "seeds", f"must be a whole number >= 1, got {_show(seeds)}")
    output = raw.get("output", name)
    if not isinstance(output, str) or not output.strip():
        raise InputError(file, "output", f"must be a folder name, got {_show(output)}")
    output = Path(os.path.normpath(os.path.join(folder, os.path.expanduser(output))))
    axes = _axes(raw["axes"], file)
    fixed = _fixed(raw.get("set"), file, folder)
    base, base_file, base_dir = _base(raw["base"], file, folder)

    def case_of(overrides, seed, stem, where):
        return _member_case(base, overrides, seed, stem, where, base_file, base_dir, check_files,
                            fixed, sets)

    base_case = case_of({}, None, name, file)
    points = _points(axes, combine, file)
    count = len(points) * seeds
    width = max(3, len(str(count - 1)))
    members, beds = [], {}
    for p, point in enumerate(points):
        for s in range(seeds):
            index = p * seeds + s
            seed = base_case.seed + s
            stem = f"{name}_{index:0{width}d}_{member_hash(point, seed)}"
            where = f"{file}: member {index}"
            # paths as the sweep file gives them name the member (the same on every
            # machine); the case takes them relative to the sweep file's folder
            case = case_of({k: _absolute(k, v, folder) for k, v in point.items()}, seed, stem,
                           where)
            bed_stem, bed_case = None, None
            if bed == "shared" and case.scene.particles is None:
                shared = bed_overrides({k: _absolute(k, v, folder) for k, v in point.items()},
                                       case.bed.method)
                bed_stem = f"bed_{member_hash(shared, base_case.seed)}"
                if bed_stem not in beds:
                    beds[bed_stem] = case_of(shared, base_case.seed, f"{name}-{bed_stem}", where)
                bed_case = beds[bed_stem]
            members.append(Member(index=index, overrides=point, seed=seed, stem=stem, case=case,
                                  bed=bed_stem, bed_case=bed_case))
    return Sweep(file=file, name=name, output=output, keys=tuple(axes), combine=combine,
                 seeds=seeds, bed=bed, members=tuple(members))


def load_sweep(path, sets: Sequence[str] = ()) -> Sweep:
    """Read and validate a sweep file (see the module docstring)."""
    file = os.fspath(path)
    raw = parse_yaml(read_case_text(file), file)
    return sweep_from_dict(raw, file, sets)
