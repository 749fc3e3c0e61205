"""Single-grain saltation: the hops taken from the impact log, the published
fits, and a short version of scripts/validate_saltation.py."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from bedsim.analysis.saltation import (
    SD_TAU_C,
    hop_summary,
    hops_from_impacts,
    shields_of_stage,
    sklar_dietrich,
    transport_stage,
)

ROOT = Path(__file__).resolve().parent.parent


def test_the_fits_give_sklar_and_dietrich_s_worked_values():
    # D = 5 mm quartz in water, tau*_c = 0.03: at tau* = 0.06 H_s = 7.2 mm,
    # L_s = 40 mm, u_s = 0.44 m/s; at tau* = 0.09 10.2 mm, 75 mm, 0.65 m/s
    d, rgd = 0.005, math.sqrt(1.65 * 9.81 * 0.005)
    assert SD_TAU_C == 0.03
    for tau, (h, l_, u) in ((0.06, (7.2e-3, 40e-3, 0.44)), (0.09, (10.2e-3, 75e-3, 0.65))):
        stage = transport_stage(tau)
        assert shields_of_stage(stage) == pytest.approx(tau, rel=1e-12)
        fh, fl, fu = sklar_dietrich(stage)
        assert fh * d == pytest.approx(h, rel=0.01)
        assert fl * d == pytest.approx(l_, rel=0.02)
        assert fu * rgd == pytest.approx(u, rel=0.01)


def test_hops_run_from_a_rebound_to_the_next_impact_from_free_flight():
    length, r, z_top = 0.3, 0.0025, 0.01
    # t, grain, other, x (wrapped), y, z, vn, rebound, supports
    rows = np.array([
        [0.10, 7, 1, 0.28, 0.0, 0.0125, 0.2, 1, 0],   # rebound
        [0.20, 7, 2, 0.02, 0.0, 0.0126, 0.2, 1, 0],   # rebound, across x = L: 0.32
        [0.30, 7, 3, 0.06, 0.0, 0.0124, 0.1, 0, 0],   # damped: it rolls on
        [0.35, 7, 4, 0.08, 0.0, 0.0124, 0.1, 0, 1],   # met while rolling: not a landing
        [0.50, 7, 5, 0.10, 0.0, 0.0125, 0.2, 1, 0],   # rebound after a roll
        [0.60, 7, 6, 0.15, 0.0, 0.0125, 0.2, 0, 0],   # damped landing
    ])
    t = np.arange(0.0, 0.7001, 0.01)
    xu = np.interp(t, [0.0, 0.1, 0.2, 0.3, 0.5, 0.6, 0.7],
                   [0.27, 0.28, 0.32, 0.36, 0.40, 0.45, 0.46])
    z = np.full_like(t, 0.0125)
    z[np.isclose(t, 0.15)] = 0.020
    z[np.isclose(t, 0.25)] = 0.030
    z[np.isclose(t, 0.40)] = 0.050  # while rolling between hops: in no hop
    z[np.isclose(t, 0.55)] = 0.015
    hops = hops_from_impacts(rows, t, xu, z, r, z_top, length)
    assert len(hops) == 3 and hops.impacts == 5 and hops.rebounds == 3
    np.testing.assert_allclose(hops.t_start, [0.1, 0.2, 0.5])
    np.testing.assert_allclose(hops.length, [0.04, 0.04, 0.05], atol=1e-12)
    np.testing.assert_allclose(hops.height, np.array([0.020, 0.030, 0.015]) - r - z_top,
                               atol=1e-15)
    np.testing.assert_allclose(hops.speed, [0.4, 0.4, 0.5], rtol=1e-10)
    s = hop_summary(hops, 2 * r, 1.65 * 9.81)
    assert s["n"] == 3 and s["rebound_fraction"] == pytest.approx(0.6)
    assert s["length_d"] == pytest.approx(np.mean([0.04, 0.04, 0.05]) / 0.005, rel=1e-10)
    assert s["length_d_se"] == pytest.approx(np.std([8, 8, 10], ddof=1) / math.sqrt(3),
                                             rel=1e-10)


def load_script():
    spec = importlib.util.spec_from_file_location(
        "validate_saltation", ROOT / "scripts" / "validate_saltation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def committed(combo, stage):
    """The committed result of ``make validate-saltation`` for a combination."""
    import json
    name = f"{'_'.join(combo)}_T{stage:g}.json"
    return json.loads((ROOT / "benchmarks" / "saltation" / name).read_text())


RECOMMENDED = ("log", "off", "measured")


@pytest.mark.slow
def test_the_recommended_physics_saltates_as_reported_short_of_the_fits():
    # docs/validation.md, "Single-grain saltation": no combination comes
    # within 1.5 times of Sklar & Dietrich's fits at every stage. The gap of
    # the recommended one at T = 5 (tau* = 0.18): hops about 0.4 of the fit's
    # length, 0.6 of its height and speed. A short run (40 hops) must give
    # the committed 100-hop means within their statistical error, and the gap
    salt = load_script()
    r = salt.run_stage(5.0, RECOMMENDED, 40, 20.0)
    ref = committed(RECOMMENDED, 5.0)
    assert r["n"] >= 40
    for name in ("height_d", "length_d", "speed_rgd"):
        se = math.hypot(r[name + "_se"], ref[name + "_se"])
        assert abs(r[name] - ref[name]) < 3 * se, (name, r[name], ref[name], se)
    assert r["length_d_ratio"] < 1 / 1.5 and r["speed_rgd_ratio"] < 1 / 1.5  # the gap


@pytest.mark.slow
def test_the_paper_s_uniform_profile_makes_hops_far_shorter_than_the_fits():
    # the evidence behind the recommendation: with the velocity at the bed
    # top at every height, the grain only skips from pocket to pocket, and
    # the log profile lengthens its hops several times at the same stage
    salt = load_script()
    r = salt.run_stage(5.0, ("uniform", "off", "step"), 40, 20.0)
    assert r["n"] >= 40
    assert r["length_d_ratio"] < 1 / 3 and r["height_d_ratio"] < 1 / 3
    assert committed(RECOMMENDED, 5.0)["length_d"] > 3 * r["length_d"]
