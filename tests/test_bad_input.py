"""Every malformed input, across all commands, is an exit 2 with at most
three lines on stderr that name the file and the key, no traceback, and no
output left behind (README, "Exit status")."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from types import SimpleNamespace

import numpy as np
import pytest

from bedsim.edge.case import load_case
from bedsim.io.netcdf import provenance_attrs, write_bed, write_tilt

GOOD = textwrap.dedent("""\
    name: bad-input
    seed: 1
    domain: {length: 0.06, width: 0.04}
    grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
    bed: {count: 20}
    forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}
    time: {dt: 1.0e-4, duration: 0.01, output_interval: 0.005}
    flux: {bin: 0.01}
    """)

SCENE = textwrap.dedent("""\
    name: scene
    domain: {length: 0.06, width: 0.04}
    time: {dt: 1.0e-4, duration: 0.01, output_interval: 0.005}
    scene:
      particles:
    """)


def with_scene(*grains):
    return SCENE + "".join(f"        - {{{g}}}\n" for g in grains)


def edit(old, new, base=GOOD):
    assert old in base
    return base.replace(old, new)


# name, files to write (name -> text; None: the fixture's bed/tilt), argv, words in stderr
CASES = [
    # the case file itself
    ("no-case-file", {}, ["run", "nothere.yaml", "-o", "out.nc"], ["nothere.yaml"]),
    ("yaml-syntax", {"c.yaml": "time: {dt: [1\n"}, ["run", "c.yaml", "-o", "out.nc"],
     ["c.yaml"]),
    ("case-is-a-list", {"c.yaml": "- 1\n- 2\n"}, ["run", "c.yaml", "-o", "out.nc"], ["c.yaml"]),
    ("unknown-section", {"c.yaml": GOOD + "gravityy: {g: 9.8}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["gravityy"]),
    ("unknown-key", {"c.yaml": edit("mean: 0.005,", "meen: 0.005,")},
     ["run", "c.yaml", "-o", "out.nc"], ["grains.meen"]),
    ("dt-text", {"c.yaml": edit("dt: 1.0e-4", "dt: fast")}, ["run", "c.yaml", "-o", "out.nc"],
     ["time.dt"]),
    ("dt-negative", {"c.yaml": edit("dt: 1.0e-4", "dt: -1.0e-4")},
     ["run", "c.yaml", "-o", "out.nc"], ["time.dt"]),
    ("dt-zero", {"c.yaml": edit("dt: 1.0e-4", "dt: 0")}, ["run", "c.yaml", "-o", "out.nc"],
     ["time.dt"]),
    ("duration-not-whole-steps", {"c.yaml": edit("duration: 0.01", "duration: 0.01005")},
     ["run", "c.yaml", "-o", "out.nc"], ["time.duration"]),
    ("duration-below-one-step", {"c.yaml": edit("duration: 0.01,", "duration: 5.0e-5,")},
     ["run", "c.yaml", "-o", "out.nc"], ["time."]),
    ("output-interval-over-duration", {"c.yaml": edit("output_interval: 0.005",
                                                      "output_interval: 0.02")},
     ["run", "c.yaml", "-o", "out.nc"], ["time.output_interval"]),
    ("output-interval-not-whole-steps", {"c.yaml": edit("output_interval: 0.005",
                                                        "output_interval: 0.00505")},
     ["run", "c.yaml", "-o", "out.nc"], ["time.output_interval"]),
    ("max-below-mean", {"c.yaml": edit("max: 0.015", "max: 0.004")},
     ["run", "c.yaml", "-o", "out.nc"], ["grains.max"]),
    ("std-negative", {"c.yaml": edit("std: 0.002", "std: -0.002")},
     ["run", "c.yaml", "-o", "out.nc"], ["grains.std"]),
    ("box-too-small", {"c.yaml": edit("length: 0.06", "length: 0.02")},
     ["run", "c.yaml", "-o", "out.nc"], ["domain.length"]),
    ("tolerance-too-large", {"c.yaml": GOOD + "collisions: {tolerance: 1.0e-4}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["collisions.tolerance"]),
    ("restitution-over-one", {"c.yaml": GOOD + "collisions: {restitution: 1.5}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["collisions.restitution"]),
    ("moving-rule-unknown", {"c.yaml": GOOD + "collisions: {moving: bounce}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["collisions.moving"]),
    ("forcing-kind-unknown", {"c.yaml": edit("kind: sinusoid", "kind: storm")},
     ["run", "c.yaml", "-o", "out.nc"], ["forcing.kind"]),
    ("series-file-missing", {"c.yaml": edit(
        "forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}",
        "forcing: {kind: series, file: nothere.csv}")},
     ["run", "c.yaml", "-o", "out.nc"], ["forcing.file"]),
    ("series-too-short", {"u.csv": "t,u\n0.0,0.5\n0.001,0.6\n", "c.yaml": edit(
        "forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}",
        "forcing: {kind: series, file: u.csv}")},
     ["run", "c.yaml", "-o", "out.nc"], ["forcing.file", "u.csv"]),
    ("series-not-numbers", {"u.csv": "t,u\n0.0,fast\n1.0,slow\n", "c.yaml": edit(
        "forcing: {kind: sinusoid, mean: 0.6, amplitude: 0.5, period: 0.1}",
        "forcing: {kind: series, file: u.csv}")},
     ["run", "c.yaml", "-o", "out.nc"], ["u.csv"]),
    ("flush-frames-zero", {"c.yaml": GOOD + "output: {flush_frames: 0}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["output.flush_frames"]),
    ("checkpoint-interval-negative", {"c.yaml": GOOD + "output: {checkpoint_interval: -1}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["output.checkpoint_interval"]),
    ("tilt-90", {"c.yaml": GOOD + "gravity: {tilt_deg: 90}\n"},
     ["run", "c.yaml", "-o", "out.nc"], ["gravity.tilt_deg"]),
    ("spin-up-negative", {"c.yaml": edit("flux: {bin: 0.01}", "flux: {bin: 0.01, spin_up: -1}")},
     ["run", "c.yaml", "-o", "out.nc"], ["flux.spin_up"]),
    # scenes
    ("scene-overlap", {"c.yaml": with_scene("x: 0.01, y: 0.02, z: 0.0025, diameter: 0.005",
                                            "x: 0.011, y: 0.02, z: 0.0025, diameter: 0.005")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles[1]", "overlaps"]),
    ("scene-overlap-across-the-edge", {"c.yaml": with_scene(
        "x: 0.0005, y: 0.02, z: 0.0025, diameter: 0.005",
        "x: 0.0595, y: 0.02, z: 0.0025, diameter: 0.005")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles[1]", "overlaps"]),
    ("scene-x-at-length", {"c.yaml": with_scene("x: 0.06, y: 0.02, z: 0.0025, diameter: 0.005")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles[0].x"]),
    ("scene-y-negative", {"c.yaml": with_scene("x: 0.01, y: -0.001, z: 0.0025, diameter: 0.005")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles[0].y"]),
    ("scene-below-floor", {"c.yaml": with_scene("x: 0.01, y: 0.02, z: 0.001, diameter: 0.005")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles[0].z"]),
    ("scene-no-diameter", {"c.yaml": with_scene("x: 0.01, y: 0.02, z: 0.0025")},
     ["run", "c.yaml", "-o", "out.nc"], ["diameter"]),
    ("scene-unknown-key", {"c.yaml": with_scene(
        "x: 0.01, y: 0.02, z: 0.0025, diameter: 0.005, colour: 1")},
     ["run", "c.yaml", "-o", "out.nc"], ["colour"]),
    ("scene-empty", {"c.yaml": SCENE.replace("      particles:\n", "      particles: []\n")},
     ["run", "c.yaml", "-o", "out.nc"], ["scene.particles"]),
    # requests too large for memory
    ("count-too-large", {"c.yaml": edit("count: 20", "count: 10000000000")},
     ["run", "c.yaml", "-o", "out.nc"], ["bed.count", "memory"]),
    ("duration-too-long", {"c.yaml": edit("duration: 0.01", "duration: 1.0e+9")},
     ["run", "c.yaml", "-o", "out.nc"], ["time.duration", "memory"]),
    # overrides
    ("set-no-value", {"c.yaml": GOOD}, ["run", "c.yaml", "-o", "out.nc", "--set", "time.dt"],
     ["--set"]),
    ("set-unknown-key", {"c.yaml": GOOD},
     ["run", "c.yaml", "-o", "out.nc", "--set", "time.dtt=1e-4"], ["time.dtt"]),
    ("set-bad-value", {"c.yaml": GOOD},
     ["run", "c.yaml", "-o", "out.nc", "--set", "time.dt=[1,"], ["time.dt"]),
    # outputs
    ("run-output-folder-missing", {"c.yaml": GOOD}, ["run", "c.yaml", "-o", "no/out.nc"],
     ["-o", "no"]),
    ("run-output-is-a-folder", {"c.yaml": GOOD, "sub/keep": ""}, ["run", "c.yaml", "-o", "sub"],
     ["-o", "folder"]),
    ("run-output-is-the-case", {"c.yaml": GOOD}, ["run", "c.yaml", "-o", "c.yaml"],
     ["-o", "CASE.yaml"]),
    ("run-output-is-the-bed", {"c.yaml": GOOD, "bed.nc": None},
     ["run", "c.yaml", "--bed", "bed.nc", "-o", "bed.nc"], ["-o", "--bed"]),
    ("run-output-under-a-file", {"c.yaml": GOOD}, ["run", "c.yaml", "-o", "c.yaml/out.nc"],
     ["-o"]),
    # bed files
    ("bed-missing", {"c.yaml": GOOD}, ["run", "c.yaml", "--bed", "nothere.nc", "-o", "out.nc"],
     ["nothere.nc"]),
    ("bed-not-netcdf", {"c.yaml": GOOD, "bed.txt": "x,y,z\n"},
     ["run", "c.yaml", "--bed", "bed.txt", "-o", "out.nc"], ["bed.txt"]),
    ("bed-is-a-tilt-file", {"c.yaml": GOOD, "tilt.nc": None},
     ["run", "c.yaml", "--bed", "tilt.nc", "-o", "out.nc"], ["tilt.nc", "tilt file"]),
    ("bed-of-other-grains", {"c.yaml": edit("mean: 0.005,", "mean: 0.006,"), "bed.nc": None},
     ["run", "c.yaml", "--bed", "bed.nc", "-o", "out.nc"], ["bed.nc", "grains.mean"]),
    ("bed-of-another-box", {"c.yaml": edit("width: 0.04", "width: 0.05"), "bed.nc": None},
     ["run", "c.yaml", "--bed", "bed.nc", "-o", "out.nc"], ["bed.nc", "domain.width"]),
    # build-bed
    ("build-bed-of-a-scene", {"c.yaml": with_scene("x: 0.01, y: 0.02, z: 0.0025, diameter: 0.005")},
     ["build-bed", "c.yaml", "-o", "out.nc"], ["scene.particles"]),
    ("build-bed-count-zero", {"c.yaml": edit("count: 20", "count: 0")},
     ["build-bed", "c.yaml", "-o", "out.nc"], ["bed.count"]),
    ("build-bed-count-too-large", {"c.yaml": edit("count: 20", "count: 10000000000")},
     ["build-bed", "c.yaml", "-o", "out.nc"], ["bed.count", "memory"]),
    ("build-bed-output-folder-missing", {"c.yaml": GOOD},
     ["build-bed", "c.yaml", "-o", "no/out.nc"], ["-o"]),
    ("build-bed-output-is-the-case", {"c.yaml": GOOD}, ["build-bed", "c.yaml", "-o", "c.yaml"],
     ["-o"]),
    # tilt-test
    ("tilt-of-a-tilt-file", {"tilt.nc": None}, ["tilt-test", "tilt.nc", "-o", "out.nc"],
     ["tilt.nc", "tilt file"]),
    ("tilt-output-is-the-input", {"bed.nc": None}, ["tilt-test", "bed.nc", "-o", "bed.nc"],
     ["-o", "IN.nc"]),
    ("tilt-frame-out-of-range", {"bed.nc": None},
     ["tilt-test", "bed.nc", "-o", "out.nc", "--frame", "5"], ["--frame"]),
    ("tilt-of-a-text-file", {"bed.txt": "not netcdf\n"},
     ["tilt-test", "bed.txt", "-o", "out.nc"], ["bed.txt"]),
    ("tilt-case-without-input", {"t.yaml": "tilt: {method: exact}\n"},
     ["tilt-test", "t.yaml", "-o", "out.nc"], ["t.yaml", "tilt.input"]),
    ("tilt-method-unknown", {"bed.nc": None},
     ["tilt-test", "bed.nc", "-o", "out.nc", "--set", "tilt.method=guess"], ["tilt.method"]),
    # analyze
    ("analyze-missing-run", {}, ["analyze", "nothere.nc", "-o", "out"], ["nothere.nc"]),
    ("analyze-text-file", {"r.txt": "no\n"}, ["analyze", "r.txt", "-o", "out"], ["r.txt"]),
    ("analyze-output-is-a-file", {"bed.nc": None, "out": "a file\n"},
     ["analyze", "bed.nc", "-o", "out"], ["-o", "not a folder"]),
    ("analyze-empty-runs", {"a.yaml": "analyze: {runs: []}\n"}, ["analyze", "a.yaml", "-o", "out"],
     ["analyze.runs", "at least one"]),
    ("analyze-unknown-key", {"a.yaml": "analyze: {runs: [r.nc], colour: red}\n"},
     ["analyze", "a.yaml", "-o", "out"], ["colour"]),
    ("analyze-a-bed-file", {"bed.nc": None}, ["analyze", "bed.nc", "-o", "out"], ["bed.nc"]),
]


@pytest.fixture(scope="module")
def made_files(tmp_path_factory):
    """A small bed file and a tilt file, written with bedsim's own writers
    (no engine needed)."""
    folder = tmp_path_factory.mktemp("made")
    (folder / "c.yaml").write_text(GOOD)
    case = load_case(folder / "c.yaml")
    n = 4
    pos = np.array([[0.01 * (k + 1), 0.02, 0.0025] for k in range(n)])
    bed = SimpleNamespace(pos=pos, diameter=np.full(n, 0.005), fixed=np.zeros(n, np.int8),
                          state=np.full(n, 4, np.int8), n_contacts=np.ones(n, np.int8),
                          d50=0.005, d50_number=0.005)
    write_bed(folder / "bed.nc", bed, case)
    write_tilt(folder / "tilt.nc", angle=np.full(n, 30.0), carriers=np.ones(n, np.int8),
               surface=np.ones(n, bool), diameter=bed.diameter, fixed=bed.fixed, pos=pos,
               attrs=provenance_attrs(case, d50=0.005, d50_number=0.005, title="tilt"))
    return folder


@pytest.mark.parametrize("name, files, argv, words", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_a_short_error_and_writes_nothing(name, files, argv, words, made_files,
                                                       tmp_path):
    for rel, text in files.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes((made_files / rel).read_bytes() if text is None else text.encode())
    before = {p.relative_to(tmp_path) for p in tmp_path.rglob("*")}
    res = subprocess.run([sys.executable, "-m", "bedsim", *argv, "--quiet"], cwd=tmp_path,
                         capture_output=True, text=True)
    err = res.stderr.strip()
    assert res.returncode == 2, err
    assert "Traceback" not in err and 1 <= len(err.splitlines()) <= 3, err
    for word in words:
        assert word in err, err
    after = {p.relative_to(tmp_path) for p in tmp_path.rglob("*")}
    assert after == before, f"left behind: {sorted(map(str, after - before))}"
    for rel, text in files.items():  # the inputs are untouched
        if text is not None:
            assert (tmp_path / rel).read_bytes() == text.encode()


def test_the_table_is_large_enough():
    assert len(CASES) >= 50
    assert {c[2][0] for c in CASES} == {"run", "build-bed", "tilt-test", "analyze"}
