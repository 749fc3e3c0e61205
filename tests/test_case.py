"""Tests for bedsim.case: YAML case files -> validated, immutable Case."""

from __future__ import annotations

import copy
import dataclasses
import os
import pickle

import pytest
import yaml

from bedsim.edge.case import (
    PARTICLE_KEYS,
    SCHEMA,
    TOOL_SCHEMAS,
    Case,
    CaseLoader,
    Particle,
    apply_overrides,
    case_from_text,
    defaults_markdown,
    load_case,
    load_tool_file,
    parse_yaml,
    tool_options,
)
from bedsim.edge.errors import InputError

UNIFORM = """\
domain: {length: 0.2, width: 0.05}
grains: {distribution: uniform, diameter: 0.005}
"""

LOGNORMAL = """\
domain: {length: 0.2, width: 0.05}
grains: {distribution: lognormal, mean: 0.005, std: 0.002}
"""

BASE = {"domain": {"length": 0.2, "width": 0.05},
        "grains": {"distribution": "uniform", "diameter": 0.005}}
LOG_GRAINS = {"distribution": "lognormal", "mean": 0.005, "std": 0.002}


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def write(tmp_path, text, name="case.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def merged(mods):
    """BASE with ``mods`` merged in one level deep (a section value replaces keys)."""
    out = copy.deepcopy(BASE)
    for sec, val in mods.items():
        if isinstance(val, dict) and isinstance(out.get(sec), dict) and sec != "grains":
            out[sec].update(val)
        else:
            out[sec] = val
    return out


def load_error(tmp_path, data, sets=(), name="case.yaml"):
    text = data if isinstance(data, str) else yaml.safe_dump(data)
    write(tmp_path, text, name)
    with pytest.raises(InputError) as info:
        load_case(name, sets)  # relative: the autouse fixture works in tmp_path
    return info.value


def check_message(err, file, key):
    """``file`` and ``key`` named, in that order, in at most three lines."""
    text = str(err)
    assert err.file == file or err.file.endswith(os.sep + file)
    assert err.key == key
    assert text.startswith(f"{err.file}: {key}: ")
    assert len(text.splitlines()) <= 3
    return text


# --------------------------------------------------------------------------
# Valid files and defaults
# --------------------------------------------------------------------------

def test_minimal_uniform_defaults(tmp_path):
    case = load_case(write(tmp_path, UNIFORM, "mybed.yaml"))
    assert case.name == "mybed"
    assert case.seed == 0
    assert case.grains.distribution == "uniform"
    assert case.grains.diameter == 0.005
    assert case.grains.mean is None and case.grains.min is None
    assert case.fluid.density == 1000.0 and case.fluid.viscosity == 1.0e-3
    assert case.sediment.density == 2650.0
    assert case.bed.count == 1000 and isinstance(case.bed.count, int)
    assert case.bed.method == "geometric"
    assert case.forcing.kind == "constant" and case.forcing.mean == 0.0
    assert case.forcing.period is None and case.forcing.file is None
    assert case.forcing.scale == 1.0 and case.forcing.ustar_ratio == 0.17
    assert case.physics.drag and case.physics.buoyancy and case.physics.added_mass
    assert case.physics.wake
    assert case.drag.curve == "standard" and case.drag.cd is None
    assert (case.wake.offset, case.wake.search_d50, case.wake.slices) == (1.0, 10.0, 10)
    assert case.rolling.two_supports == "paper"
    assert case.gravity.tilt_deg == 0.0 and case.gravity.g == 9.81
    assert case.collisions.restitution == 0.65
    assert case.collisions.critical_stokes == 105.0
    assert case.collisions.moving == "cluster"
    assert case.collisions.cluster_events == "step_end"
    assert case.collisions.tolerance == 1.0e-9
    assert case.flux.bin == 0.2 and case.engine.direct is False
    assert (case.time.dt, case.time.duration, case.time.output_interval) == (1e-4, 5.0, 0.01)
    assert case.output.flush_frames == 50
    assert case.scene.particles is None
    assert case.largest_diameter == case.smallest_diameter == 0.005
    assert case.source == str(tmp_path / "mybed.yaml")


def test_minimal_lognormal_defaults(tmp_path):
    case = load_case(write(tmp_path, LOGNORMAL))
    g = case.grains
    assert (g.distribution, g.mean, g.std) == ("lognormal", 0.005, 0.002)
    assert g.min == pytest.approx(0.005 / 5)
    assert g.max == pytest.approx(4 * 0.005)
    assert g.diameter is None
    assert case.smallest_diameter == pytest.approx(0.001)
    assert case.largest_diameter == pytest.approx(0.02)


def test_text_without_file_is_named_case():
    case = case_from_text(UNIFORM)
    assert case.name == "case"
    assert case.source == "<text>"


def test_contract_example_loads(tmp_path):
    (tmp_path / "series.csv").write_text("t,u\n0,0.5\n1,0.6\n")
    text = """\
name: mixed-bed
seed: 7
fluid:    {density: 1000.0, viscosity: 1.0e-3}
sediment: {density: 2650.0}
domain:   {length: 0.20, width: 0.05}
grains:
  {distribution: lognormal, mean: 0.005, std: 0.002, min: 0.001, max: 0.02}
bed:      {count: 1100}
forcing:
  kind: synthetic
  mean: 0.60
  intensity: 0.29
  integral_time: 0.1
  scale: 1.0
  ustar_ratio: 0.17
physics: {drag: true, buoyancy: true, added_mass: true, wake: true}
drag:     {curve: standard}
wake:     {offset: 1.0, search_d50: 10.0, slices: 10}
rolling:  {two_supports: paper}
gravity:  {tilt_deg: 0.0}
collisions: {restitution: 0.65, critical_stokes: 105.0, moving: binary, tolerance: 1.0e-9}
flux:     {bin: 0.2}
engine:   {direct: false}
time:     {dt: 1.0e-4, duration: 5.0, output_interval: 0.01}
output:   {flush_frames: 50}
scene:
  particles:
    - {x: 0.10, y: 0.025, z: 0.0025, diameter: 0.005, fixed: true}
    - {x: 0.10, y: 0.025, z: 0.0075, diameter: 0.005, vx: 0.0, vy: 0.0, vz: 0.0}
"""
    case = load_case(write(tmp_path, text))
    assert case.name == "mixed-bed" and case.seed == 7
    assert case.forcing.kind == "synthetic" and case.forcing.intensity == 0.29
    assert case.forcing.amplitude is None
    assert case.scene.particles == (
        Particle(0.10, 0.025, 0.0025, 0.005, fixed=True),
        Particle(0.10, 0.025, 0.0075, 0.005))
    # The scene, not the (unused) distribution, sets the diameter range.
    assert case.largest_diameter == case.smallest_diameter == 0.005


def test_scene_without_grains(tmp_path):
    text = """\
domain: {length: 0.1, width: 0.1}
scene:
  particles:
    - {x: 0.05, y: 0.05, z: 0.002, diameter: 0.004}
    - {x: 0.01, y: 0.02, z: 0.01, diameter: 0.01, vx: 0.5, fixed: false}
"""
    case = load_case(write(tmp_path, text))
    assert case.grains is None
    assert case.smallest_diameter == 0.004 and case.largest_diameter == 0.01
    assert case.scene.particles[1].vx == 0.5
    assert isinstance(case.scene.particles, tuple)


def test_int_accepted_for_float_and_integral_float_for_int(tmp_path):
    case = load_case(write(tmp_path, UNIFORM + "bed: {count: 1100.0}\nfluid: {density: 1000}\n"))
    assert case.bed.count == 1100 and type(case.bed.count) is int
    assert case.fluid.density == 1000.0 and type(case.fluid.density) is float


def test_empty_section_takes_defaults(tmp_path):
    case = load_case(write(tmp_path, UNIFORM + "bed:\nphysics:\n"))
    assert case.bed.count == 1000 and case.physics.wake is True


# --------------------------------------------------------------------------
# YAML numbers
# --------------------------------------------------------------------------

@pytest.mark.parametrize("text, value", [
    ("1e-4", 1e-4), ("1E5", 1e5), (".5", 0.5), ("-2.5e+3", -2500.0), ("1.0e-9", 1e-9),
    ("-.5", -0.5), ("3.", 3.0), ("2.5", 2.5)])
def test_loader_reads_float_spellings(text, value):
    v = yaml.load(f"v: {text}", Loader=CaseLoader)["v"]
    assert type(v) is float and v == value


def test_loader_keeps_ints_and_strings():
    data = yaml.load("a: 10\nb: -3\nc: e5\nd: 1e\ne: 0x1f\nf: abc", Loader=CaseLoader)
    assert data == {"a": 10, "b": -3, "c": "e5", "d": "1e", "e": 31, "f": "abc"}
    assert type(data["a"]) is int
    # The plain SafeLoader is left alone.
    assert yaml.safe_load("v: 1e-4")["v"] == "1e-4"


def test_exponent_float_in_file_and_in_set(tmp_path):
    path = write(tmp_path, UNIFORM + "time: {dt: 1e-4, output_interval: 1e-2}\n")
    case = load_case(path)
    assert case.time.dt == 1e-4 and type(case.time.dt) is float
    case = load_case(path, ["time.dt=2e-4", "collisions.tolerance=1E-8"])
    assert case.time.dt == 2e-4 and case.collisions.tolerance == 1e-8


def test_fast_loader_agrees():
    text = "a: 1e-4\nb: [1, .5, -2.5e+3, 1E5, x]\nc: {d: 10, e: true, f: null}\n"
    assert parse_yaml(text) == yaml.load(text, Loader=CaseLoader) == {
        "a": 1e-4, "b": [1, 0.5, -2500.0, 1e5, "x"], "c": {"d": 10, "e": True, "f": None}}


def test_duplicate_key_is_an_error(tmp_path):
    err = load_error(tmp_path, "domain: {length: 0.2, width: 0.05}\n"
                               "grains: {distribution: uniform, diameter: 0.005}\n"
                               "seed: 1\nseed: 2\n")
    assert err.key == "line 4" and "duplicate" in str(err)


# --------------------------------------------------------------------------
# Range and type checks
# --------------------------------------------------------------------------

RANGE_CASES = [
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"name": ""}, "name"),
    ({"fluid": {"density": 0}}, "fluid.density"),
    ({"fluid": {"viscosity": -1e-3}}, "fluid.viscosity"),
    ({"sediment": {"density": 0.0}}, "sediment.density"),
    ({"domain": {"length": 0.0}}, "domain.length"),
    ({"domain": {"width": -0.05}}, "domain.width"),
    ({"grains": {"distribution": "uniform", "diameter": 0}}, "grains.diameter"),
    ({"grains": {"distribution": "gaussian", "diameter": 0.005}}, "grains.distribution"),
    ({"grains": {**LOG_GRAINS, "mean": 0}}, "grains.mean"),
    ({"grains": {**LOG_GRAINS, "std": -0.001}}, "grains.std"),
    ({"grains": {**LOG_GRAINS, "min": 0}}, "grains.min"),
    ({"grains": {**LOG_GRAINS, "max": -1.0}}, "grains.max"),
    ({"grains": {**LOG_GRAINS, "min": 0.006}}, "grains.min"),          # min > mean
    ({"grains": {**LOG_GRAINS, "max": 0.004}}, "grains.max"),          # max < mean
    ({"grains": {**LOG_GRAINS, "min": 0.005, "max": 0.005}}, "grains.max"),  # min == max
    ({"bed": {"count": 0}}, "bed.count"),
    ({"bed": {"count": 1100.5}}, "bed.count"),
    ({"bed": {"method": "random"}}, "bed.method"),
    ({"forcing": {"kind": "steady"}}, "forcing.kind"),
    ({"forcing": {"mean": -0.1}}, "forcing.mean"),
    ({"forcing": {"kind": "sinusoid", "amplitude": -0.5}}, "forcing.amplitude"),
    ({"forcing": {"kind": "sinusoid", "period": 0}}, "forcing.period"),
    ({"forcing": {"kind": "synthetic", "intensity": -0.29}}, "forcing.intensity"),
    ({"forcing": {"kind": "synthetic", "integral_time": 0}}, "forcing.integral_time"),
    ({"forcing": {"kind": "series"}}, "forcing.file"),                  # required
    ({"forcing": {"kind": "series", "file": "nope.csv"}}, "forcing.file"),  # missing file
    ({"forcing": {"kind": "series", "file": "u.csv", "wrap": "yes please"}}, "forcing.wrap"),
    ({"forcing": {"scale": 0}}, "forcing.scale"),
    ({"forcing": {"ustar_ratio": -0.17}}, "forcing.ustar_ratio"),
    ({"physics": {"drag": 1}}, "physics.drag"),
    ({"physics": {"buoyancy": "maybe"}}, "physics.buoyancy"),
    ({"drag": {"curve": "stokes"}}, "drag.curve"),
    ({"drag": {"curve": "constant", "cd": 0}}, "drag.cd"),
    ({"wake": {"offset": -1.0}}, "wake.offset"),
    ({"wake": {"search_d50": 0}}, "wake.search_d50"),
    ({"wake": {"slices": 0}}, "wake.slices"),
    ({"rolling": {"two_supports": "slip"}}, "rolling.two_supports"),
    ({"gravity": {"tilt_deg": 90}}, "gravity.tilt_deg"),
    ({"gravity": {"tilt_deg": -1.0}}, "gravity.tilt_deg"),
    ({"gravity": {"g": 0}}, "gravity.g"),
    ({"collisions": {"restitution": 1.5}}, "collisions.restitution"),
    ({"collisions": {"restitution": -0.1}}, "collisions.restitution"),
    ({"collisions": {"critical_stokes": -1}}, "collisions.critical_stokes"),
    ({"collisions": {"moving": "all"}}, "collisions.moving"),
    ({"collisions": {"tolerance": 0}}, "collisions.tolerance"),
    ({"collisions": {"tolerance": 1e-5}}, "collisions.tolerance"),     # >= 1e-3 * d
    ({"flux": {"bin": 0}}, "flux.bin"),
    ({"engine": {"direct": "no way"}}, "engine.direct"),
    ({"time": {"dt": 0}}, "time.dt"),
    ({"time": {"duration": -5.0}}, "time.duration"),
    ({"time": {"output_interval": 0}}, "time.output_interval"),
    ({"time": {"output_interval": 5e-5}}, "time.output_interval"),     # < dt
    ({"time": {"output_interval": 1.5e-4}}, "time.output_interval"),   # not a multiple
    ({"output": {"flush_frames": 0}}, "output.flush_frames"),
    ({"fluid": {"density": float("nan")}}, "fluid.density"),
    ({"fluid": {"density": "heavy"}}, "fluid.density"),
    ({"fluid": {"density": None}}, "fluid.density"),
    ({"fluid": {"density": [1, 2]}}, "fluid.density"),
    ({"scene": {"particles": [{"x": 0, "y": 0, "z": 0.01, "diameter": 0}]}},
     "scene.particles[0].diameter"),
    ({"scene": {"particles": [{"x": 0, "y": 0, "z": 0.01, "diameter": 0.004},
                              {"x": 0, "y": 0, "z": 0.001, "diameter": 0.004}]}},
     "scene.particles[1].z"),
    ({"scene": {"particles": [{"x": 0, "y": 0, "diameter": 0.004}]}}, "scene.particles[0].z"),
    ({"scene": {"particles": [{"x": 0, "y": 0, "z": 0.01, "diameter": 0.004,
                               "fixed": 1}]}}, "scene.particles[0].fixed"),
    ({"scene": {"particles": [5]}}, "scene.particles[0]"),
    ({"scene": {"particles": []}}, "scene.particles"),
    ({"scene": {"particles": {"x": 1}}}, "scene.particles"),
]


@pytest.mark.parametrize("mods, key", RANGE_CASES, ids=[f"{k}-{i}" for i, (_, k) in
                                                         enumerate(RANGE_CASES)])
def test_range_and_type_checks(tmp_path, mods, key):
    (tmp_path / "u.csv").write_text("t,u\n0,0\n")
    err = load_error(tmp_path, merged(mods))
    text = check_message(err, "case.yaml", key)
    assert "\n" not in text


def test_message_format_example(tmp_path):
    err = load_error(tmp_path, merged({"grains": {**LOG_GRAINS, "std": -0.001}}))
    assert str(err) == "case.yaml: grains.std: must be >= 0 m, got -0.001"


def test_range_message_two_bounds(tmp_path):
    err = load_error(tmp_path, merged({"gravity": {"tilt_deg": 95}}))
    assert str(err) == "case.yaml: gravity.tilt_deg: must be >= 0 and < 90 deg, got 95.0"


def test_bool_is_never_a_number(tmp_path):
    err = load_error(tmp_path, merged({"fluid": {"density": True}}))
    check_message(err, "case.yaml", "fluid.density")
    assert "boolean" in err.message
    err = load_error(tmp_path, merged({"bed": {"count": True}}))
    check_message(err, "case.yaml", "bed.count")


def test_choice_suggests_closest(tmp_path):
    err = load_error(tmp_path, merged({"collisions": {"moving": "binry"}}))
    assert "did you mean 'binary'?" in err.message
    assert "'binary', 'cluster', 'refuse'" in err.message


def test_section_not_a_mapping(tmp_path):
    err = load_error(tmp_path, merged({"fluid": 5}))
    check_message(err, "case.yaml", "fluid")
    assert "mapping" in err.message


def test_top_level_not_a_mapping(tmp_path):
    err = load_error(tmp_path, "- 1\n- 2\n")
    assert err.file == "case.yaml" and "mapping" in err.message


def test_domain_required(tmp_path):
    err = load_error(tmp_path, "grains: {distribution: uniform, diameter: 0.005}\n")
    check_message(err, "case.yaml", "domain.length")
    assert "required" in err.message


def test_grains_required_without_scene(tmp_path):
    err = load_error(tmp_path, "domain: {length: 0.2, width: 0.05}\n")
    check_message(err, "case.yaml", "grains")
    assert "scene.particles" in err.message


def test_grains_distribution_required(tmp_path):
    err = load_error(tmp_path, merged({"grains": {"diameter": 0.005}}))
    check_message(err, "case.yaml", "grains.distribution")


@pytest.mark.parametrize("grains, domain, key", [
    ({"distribution": "uniform", "diameter": 0.03}, {"length": 0.2, "width": 0.05},
     "domain.width"),
    ({"distribution": "uniform", "diameter": 0.03}, {"length": 0.06, "width": 0.1},
     "domain.length"),
    (LOG_GRAINS, {"length": 0.2, "width": 0.04}, "domain.width"),  # max = 4 mean = 0.02
    ({**LOG_GRAINS, "max": 0.03}, {"length": 0.2, "width": 0.05}, "domain.width"),
])
def test_domain_too_small_for_largest_grain(tmp_path, grains, domain, key):
    err = load_error(tmp_path, {"domain": domain, "grains": grains})
    check_message(err, "case.yaml", key)
    assert "periodic" in err.message and "largest grain" in err.message


def test_domain_too_small_for_scene(tmp_path):
    text = """\
domain: {length: 0.2, width: 0.015}
grains: {distribution: uniform, diameter: 0.001}
scene: {particles: [{x: 0.1, y: 0.01, z: 0.004, diameter: 0.008}]}
"""
    err = load_error(tmp_path, text)
    check_message(err, "case.yaml", "domain.width")
    assert "0.008" in err.message


def test_domain_exactly_fits_lognormal_default_max(tmp_path):
    # 0.041 > 2 x 4 x 0.005 = 0.04: fine.
    case = load_case(write(tmp_path, yaml.safe_dump(
        {"domain": {"length": 0.041, "width": 0.041}, "grains": LOG_GRAINS})))
    assert case.domain.width == 0.041


def test_output_interval_equal_to_dt_and_multiple(tmp_path):
    case = load_case(write(tmp_path, UNIFORM + "time: {dt: 1e-4, output_interval: 1e-4}\n"))
    assert case.time.output_interval == case.time.dt
    case = load_case(write(tmp_path, UNIFORM + "time: {dt: 1e-4, output_interval: 0.0003}\n"))
    assert case.time.output_interval == 0.0003


# --------------------------------------------------------------------------
# Unknown keys and variants
# --------------------------------------------------------------------------

def test_unknown_top_level_key(tmp_path):
    err = load_error(tmp_path, UNIFORM + "fluids: {density: 1000}\n")
    check_message(err, "case.yaml", "fluids")
    assert "did you mean 'fluid'?" in err.message


def test_unknown_key_in_section(tmp_path):
    err = load_error(tmp_path, merged({"grains": {**LOG_GRAINS, "maen": 0.005}}))
    check_message(err, "case.yaml", "grains.maen")
    assert "did you mean 'grains.mean'?" in err.message


def test_unknown_key_nothing_close_lists_valid_keys(tmp_path):
    err = load_error(tmp_path, merged({"fluid": {"zzzz": 1}}))
    check_message(err, "case.yaml", "fluid.zzzz")
    assert "density" in err.message and "viscosity" in err.message


def test_unknown_key_in_scene_particle(tmp_path):
    particles = [{"x": 0.1, "y": 0.02, "z": 0.003, "diameter": 0.005}] * 3 + [
        {"x": 0.1, "y": 0.02, "z": 0.003, "diamter": 0.005}]
    err = load_error(tmp_path, merged({"scene": {"particles": particles}}))
    check_message(err, "case.yaml", "scene.particles[3].diamter")
    assert "did you mean 'scene.particles[3].diameter'?" in err.message


@pytest.mark.parametrize("mods, key, selector", [
    ({"grains": {**LOG_GRAINS, "diameter": 0.005}}, "grains.diameter", "grains.distribution"),
    ({"grains": {"distribution": "uniform", "diameter": 0.005, "mean": 0.005}},
     "grains.mean", "grains.distribution"),
    ({"forcing": {"kind": "constant", "period": 0.5}}, "forcing.period", "forcing.kind"),
    ({"forcing": {"period": 0.5}}, "forcing.period", "forcing.kind"),   # kind by default
    ({"forcing": {"kind": "series", "file": "u.csv", "mean": 0.5}}, "forcing.mean",
     "forcing.kind"),
    ({"drag": {"curve": "standard", "cd": 0.45}}, "drag.cd", "drag.curve"),
])
def test_key_unused_by_variant_is_error(tmp_path, mods, key, selector):
    (tmp_path / "u.csv").write_text("t,u\n0,0\n")
    err = load_error(tmp_path, merged(mods))
    check_message(err, "case.yaml", key)
    assert "not used" in err.message and selector in err.message


def test_variant_keys_used(tmp_path):
    case = load_case(write(tmp_path, yaml.safe_dump(merged({
        "forcing": {"kind": "sinusoid", "mean": 0.4, "period": 2.0},
        "drag": {"curve": "constant"}}))))
    assert case.forcing.period == 2.0 and case.forcing.amplitude == 0.5
    assert case.forcing.intensity is None
    assert case.drag.cd == 0.45


# --------------------------------------------------------------------------
# Malformed YAML and files
# --------------------------------------------------------------------------

def test_malformed_yaml_names_line(tmp_path):
    text = "domain: {length: 0.2, width: 0.05}\ngrains:\n  distribution: uniform\n" \
           "  diameter: [0.005\nbed: {count: 3}\n"
    err = load_error(tmp_path, text)
    assert err.file == "case.yaml"
    assert err.key.startswith("line ")
    assert int(err.key.split()[1]) in (4, 5, 6)
    assert len(str(err).splitlines()) <= 3


def test_malformed_yaml_exact_line(tmp_path):
    err = load_error(tmp_path, "seed: 1\nfluid:\n  density: 1000\n viscosity: 1\n")
    assert err.key == "line 4"


def test_missing_case_file(tmp_path):
    with pytest.raises(InputError) as info:
        load_case(tmp_path / "nope.yaml")
    assert info.value.file == str(tmp_path / "nope.yaml")


# --------------------------------------------------------------------------
# Overrides
# --------------------------------------------------------------------------

def test_apply_overrides_nested_and_new_section():
    raw = {"grains": {"distribution": "uniform", "diameter": 0.005}}
    out = apply_overrides(raw, ["grains.diameter=0.006", "gravity.tilt_deg=5",
                                "name=run 1", "seed=3"])
    assert out["grains"]["diameter"] == 0.006
    assert out["gravity"] == {"tilt_deg": 5}
    assert out["name"] == "run 1" and out["seed"] == 3
    assert raw == {"grains": {"distribution": "uniform", "diameter": 0.005}}  # not modified


def test_override_changes_type_and_variant(tmp_path):
    path = write(tmp_path, UNIFORM)
    case = load_case(path, ["grains={distribution: lognormal, mean: 0.004, std: 1e-3}"])
    assert case.grains.distribution == "lognormal"
    assert case.grains.max == pytest.approx(0.016)
    case = load_case(path, ["forcing.kind=sinusoid", "forcing.period=1", "physics.wake=false"])
    assert case.forcing.period == 1.0 and type(case.forcing.period) is float
    assert case.physics.wake is False


def test_override_creates_key_in_missing_section(tmp_path):
    case = load_case(write(tmp_path, UNIFORM), ["collisions.moving=refuse"])
    assert case.collisions.moving == "refuse"
    assert case.collisions.restitution == 0.65


def test_override_scene_particles(tmp_path):
    path = write(tmp_path, UNIFORM)
    case = load_case(path, ["scene.particles=[{x: 0.1, y: 0.02, z: 0.0025, diameter: 5e-3}]"])
    assert case.scene.particles == (Particle(0.1, 0.02, 0.0025, 0.005),)
    case = load_case(path, ["scene.particles=[{x: 0.1, y: 0.02, z: 0.0025, diameter: 5e-3}]",
                            "scene.particles[0].vx=0.25"])
    assert case.scene.particles[0].vx == 0.25


@pytest.mark.parametrize("bad", ["grains.diameter", "=3", "grains..mean=1", "a.b=[1,"])
def test_bad_override_string(bad):
    with pytest.raises(InputError) as info:
        apply_overrides({}, [bad])
    assert info.value.file == "--set"
    assert len(str(info.value).splitlines()) <= 3


def test_override_into_non_section():
    with pytest.raises(InputError) as info:
        apply_overrides({"seed": 3}, ["seed.x=1"])
    assert info.value.file == "--set" and info.value.key == "seed.x"


def test_error_from_override_names_set(tmp_path):
    path = write(tmp_path, UNIFORM)
    err = pytest.raises(InputError, load_case, path, ["grains.diameter=-1"]).value
    check_message(err, "--set", "grains.diameter")
    err = pytest.raises(InputError, load_case, path, ["fluid.densty=1"]).value
    check_message(err, "--set", "fluid.densty")
    assert "did you mean 'fluid.density'?" in err.message
    # A file error stays the file's, even with an unrelated override.
    bad = write(tmp_path, UNIFORM + "wake: {slices: 0}\n", "bad.yaml")
    err = pytest.raises(InputError, load_case, bad, ["seed=2"]).value
    check_message(err, "bad.yaml", "wake.slices")


def test_cross_check_caused_by_override_names_set(tmp_path):
    path = write(tmp_path, UNIFORM)
    err = pytest.raises(InputError, load_case, path, ["grains.diameter=0.03"]).value
    check_message(err, "--set", "domain.width")
    # Switching the variant makes the file's grains.diameter unused: caused by --set.
    err = pytest.raises(InputError, load_case, path,
                        ["grains.distribution=lognormal", "grains.mean=1e-3",
                         "grains.std=0"]).value
    check_message(err, "--set", "grains.diameter")
    assert "remove it from " in err.message and err.message.endswith("case.yaml")


def test_override_path_relative_to_working_directory(tmp_path, monkeypatch):
    sub = tmp_path / "cases"
    sub.mkdir()
    path = write(sub, UNIFORM)
    (tmp_path / "u.csv").write_text("t,u\n0,0\n")
    monkeypatch.chdir(tmp_path)
    case = load_case(path, ["forcing.kind=series", "forcing.file=u.csv"])
    assert case.forcing.file == str(tmp_path / "u.csv")
    err = pytest.raises(InputError, load_case, path,
                        ["forcing.kind=series", "forcing.file=missing.csv"]).value
    check_message(err, "--set", "forcing.file")


def test_override_bad_list_index(tmp_path):
    err = pytest.raises(InputError, load_case, write(tmp_path, UNIFORM),
                        ["scene.particles[2].x=1"]).value
    check_message(err, "--set", "scene.particles[2].x")


# --------------------------------------------------------------------------
# The Case object
# --------------------------------------------------------------------------

def test_case_is_immutable():
    case = case_from_text(UNIFORM)
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.seed = 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.domain.length = 1.0
    text = UNIFORM + "scene: {particles: [{x: 0.1, y: 0.02, z: 0.0025, diameter: 0.005}]}\n"
    scene_case = case_from_text(text)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene_case.scene.particles[0].x = 0.0
    with pytest.raises(TypeError):
        scene_case.scene.particles[0] = None


@pytest.mark.parametrize("extra", [
    "",
    "forcing: {kind: sinusoid, mean: 0.3}\ndrag: {curve: constant, cd: 0.5}\n",
    "forcing: {kind: synthetic, mean: 0.6}\nseed: 12\nname: x\n",
    "scene: {particles: [{x: 0.1, y: 0.02, z: 0.0025, diameter: 0.005, fixed: true}]}\n",
])
def test_to_yaml_round_trip(tmp_path, extra):
    case = load_case(write(tmp_path, UNIFORM + extra))
    text = case.to_yaml()
    again = case_from_text(text, source="run.nc")
    assert again == case
    assert again.to_yaml() == text
    assert pickle.loads(pickle.dumps(case)) == case


def test_to_yaml_round_trip_lognormal_and_series(tmp_path):
    (tmp_path / "u.csv").write_text("t,u\n0,0\n")
    case = load_case(write(tmp_path, LOGNORMAL + "forcing: {kind: series, file: u.csv}\n"))
    again = case_from_text(case.to_yaml())
    assert again == case
    d = case.to_dict()
    assert d["grains"] == {"distribution": "lognormal", "mean": 0.005, "std": 0.002,
                           "min": pytest.approx(0.001), "max": pytest.approx(0.02)}
    assert "mean" not in d["forcing"] and "period" not in d["forcing"]
    assert d["forcing"]["wrap"] is False
    assert "scene" not in d


def test_source_not_part_of_equality(tmp_path):
    a = load_case(write(tmp_path, UNIFORM + "name: same\n", "a.yaml"))
    b = case_from_text(UNIFORM + "name: same\n")
    assert a.source != b.source
    assert a == b


def test_relative_forcing_file_resolved_against_case_folder(tmp_path, monkeypatch):
    sub = tmp_path / "cases"
    sub.mkdir()
    (sub / "data").mkdir()
    (sub / "data" / "u.csv").write_text("t,u\n0,0\n")
    path = write(sub, UNIFORM + "forcing: {kind: series, file: data/u.csv, wrap: true}\n")
    monkeypatch.chdir(tmp_path)  # not the case folder
    case = load_case(os.path.relpath(path))
    assert case.forcing.file == str(sub / "data" / "u.csv")
    assert os.path.isabs(case.forcing.file)
    assert case.forcing.wrap is True
    # The stored, resolved case reloads from anywhere.
    monkeypatch.chdir(sub / "data")
    assert case_from_text(case.to_yaml()) == case


def test_case_from_text_base_dir(tmp_path):
    (tmp_path / "u.csv").write_text("t,u\n0,0\n")
    text = UNIFORM + "forcing: {kind: series, file: u.csv}\n"
    case = case_from_text(text, base_dir=str(tmp_path))
    assert case.forcing.file == str(tmp_path / "u.csv")
    case = case_from_text(text, base_dir=str(tmp_path / "elsewhere"), check_files=False)
    assert case.forcing.file == str(tmp_path / "elsewhere" / "u.csv")


def test_case_from_text_errors_name_source():
    with pytest.raises(InputError) as info:
        case_from_text(UNIFORM + "seed: -4\n", source="run.nc")
    check_message(info.value, "run.nc", "seed")


# --------------------------------------------------------------------------
# The README table
# --------------------------------------------------------------------------

def test_defaults_markdown_lists_every_key():
    table = defaults_markdown()
    lines = table.strip().splitlines()
    assert lines[0].replace(" ", "") == "|key|default|unit|meaning|"
    for k in SCHEMA:
        assert f"| `{k.path}` |" in table, k.path
    for k in PARTICLE_KEYS:
        assert f"| `scene.particles[].{k.path}` |" in table, k.path
    tool_keys = [k for keys in TOOL_SCHEMAS.values() for k in keys]
    for k in tool_keys:
        assert f"| `{k.path}` |" in table, k.path
    assert len(lines) == 2 + len(SCHEMA) + len(PARTICLE_KEYS) + len(tool_keys)
    row = next(line for line in lines if line.startswith("| `grains.min` |"))
    assert "mean/5" in row and "| m |" in row
    row = next(line for line in lines if line.startswith("| `time.dt` |"))
    assert "`0.0001`" in row
    for line in lines:
        assert line.replace("\\|", "").count("|") == 5, line


def test_schema_matches_case_records():
    case = case_from_text(UNIFORM)
    for k in SCHEMA:
        rec = case if not k.section else getattr(case, k.section)
        assert hasattr(rec, k.name), k.path
    assert isinstance(case, Case)


# --------------------------------------------------------------------------
# Case files of tilt-test and analyze
# --------------------------------------------------------------------------

def test_tool_options_defaults_and_paths(tmp_path):
    (tmp_path / "a.nc").write_bytes(b"")
    (tmp_path / "b.nc").write_bytes(b"")
    (tmp_path / "t.yaml").write_text("analyze: {runs: [a.nc, b.nc], tau_c: 0.05}\n")
    opts = load_tool_file(tmp_path / "t.yaml", "analyze")
    assert opts.runs == (str(tmp_path / "a.nc"), str(tmp_path / "b.nc"))
    assert opts.tau_c == 0.05 and opts.bin_width == 0.5 and opts.tilt_before is None
    tilt = tool_options("tilt", {}, source="x", sets=["tilt.method=stepping"])
    assert (tilt.method, tilt.step_deg, tilt.frame, tilt.input) == ("stepping", 0.05, -1, None)


@pytest.mark.parametrize("text, key, words", [
    ("analyze: {runs: [missing.nc]}", "analyze.runs[0]", "no such file"),
    ("analyze: {runs: []}", "analyze.runs", "at least one file"),
    ("analyze: {bin_widht: 0.5}", "analyze.bin_widht", "did you mean"),
    ("domain: {length: 1.0}", "domain", "only 'name' and 'analyze'"),
    ("analyze: {tau_c: -1}", "analyze.tau_c", "must be > 0"),
])
def test_tool_options_errors_name_the_key(tmp_path, text, key, words):
    (tmp_path / "t.yaml").write_text(text + "\n")
    with pytest.raises(InputError) as err:
        load_tool_file(tmp_path / "t.yaml", "analyze")
    msg = str(err.value)
    assert msg.startswith(str(tmp_path / "t.yaml")) and key in msg and words in msg


def test_cluster_events_only_with_clusters(tmp_path):
    path = write(tmp_path, UNIFORM)
    assert load_case(path).collisions.cluster_events == "step_end"  # the default
    case = load_case(path, ["collisions.cluster_events=located"])
    assert case.collisions.cluster_events == "located"
    case = load_case(path, ["collisions.moving=binary"])
    assert case.collisions.cluster_events is None  # binary: not used
    with pytest.raises(InputError) as info:
        load_case(path, ["collisions.moving=binary", "collisions.cluster_events=step_end"])
    assert info.value.key == "collisions.cluster_events"
    assert "collisions.moving" in str(info.value)
    assert len(str(info.value).splitlines()) <= 3
