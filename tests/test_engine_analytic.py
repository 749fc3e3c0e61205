"""The integrator against the analytic cases of docs/engine.md, "Analytic cases"."""

from __future__ import annotations

import math

import numpy as np
import pytest

from .enginekit import particles, sim_from_yaml

D = 0.005
S = 2.65  # quartz in water
CM = 0.5


def box(extra="", dt=1e-4, duration=1.0):
    return (f"domain: {{length: 0.2, width: 0.05}}\n"
            f"time: {{dt: {dt}, duration: {duration}, output_interval: {dt}}}\n" + extra)


def test_rolling_on_a_tilted_floor():
    b = 10.0
    sim = sim_from_yaml(box(f"physics: {{drag: false}}\ngravity: {{tilt_deg: {b:g}}}\n")
                        + particles(dict(x=0.05, y=0.025, z=D / 2, diameter=D)))
    assert sim.state[0] == 2  # rolling on the floor from the start
    sim.advance(1000)
    t = sim.time
    a = (S - 1) * 9.81 * math.sin(math.radians(b)) / (1.4 * S + CM)
    assert a / 9.81 / math.sin(math.radians(b)) == pytest.approx(0.392, abs=1e-3)
    assert sim.vel[0, 0] == pytest.approx(a * t, rel=1e-10)
    assert sim.pos[0, 0] == pytest.approx(0.05 + 0.5 * a * t * t, rel=1e-10)
    assert sim.pos[0, 2] == pytest.approx(D / 2, abs=1e-15)


def separation_angle(physics, dt, gprime):
    """Angle [deg] at which a grain released beside the apex of a fixed
    equal sphere leaves it: the free-flight parabola after the step in which
    it left is traced back to the sphere's surface (drag is off, so it is
    exact)."""
    sim = sim_from_yaml(box(f"physics: {physics}\n", dt=dt)
                        + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1, y=0.025, z=1.5 * D, diameter=D, vx=1e-4)))
    c = sim.pos[0].copy()
    for _ in range(200000):
        sim.advance(1)
        if sim.state[1] == 1:
            break
    x1, v1 = sim.pos[1].copy(), sim.vel[1].copy()
    acc = np.array([0.0, 0.0, -gprime])
    lo, hi = 0.0, dt  # time back from the end of the step
    for _ in range(200):
        tau = 0.5 * (lo + hi)
        p = x1 - v1 * tau + 0.5 * acc * tau * tau
        if np.linalg.norm(p - c) > D:
            lo = tau
        else:
            hi = tau
    p = x1 - v1 * lo + 0.5 * acc * lo * lo
    return float(np.degrees(np.arccos((p[2] - c[2]) / np.linalg.norm(p - c))))


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 2e-3])  # 2 ms: the paper case's step
def test_apex_roll_off_in_water_with_added_mass(dt):
    expected = math.degrees(math.acos(2 * (S + CM) / (3.4 * S + 3 * CM)))
    assert expected == pytest.approx(53.17, abs=0.01)
    gp = (S - 1) / (S + CM) * 9.81
    assert abs(separation_angle("{drag: false}", dt, gp) - expected) < 0.4


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 2e-3])  # 2 ms: the paper case's step
def test_apex_roll_off_in_vacuum(dt):
    expected = math.degrees(math.acos(10 / 17))
    assert expected == pytest.approx(53.97, abs=0.01)
    ang = separation_angle("{drag: false, buoyancy: false, added_mass: false}", dt, 9.81)
    assert abs(ang - expected) < 0.4


def test_energy_of_an_off_meridian_roll_in_vacuum():
    sim = sim_from_yaml(box("physics: {drag: false, buoyancy: false, added_mass: false}\n",
                            dt=1e-4)
                        + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1004, y=0.025, z=D / 2 + math.sqrt(D**2 - 0.0004**2),
                                         diameter=D, vy=0.05)))
    m = 2650.0 * math.pi / 6 * D**3

    def energy():
        v2 = float(np.sum(sim.vel[1] ** 2))
        return 0.7 * m * v2 + m * 9.81 * sim.pos[1, 2]

    e0 = energy()
    ys = []
    for _ in range(300):
        sim.advance(1)
        if sim.state[1] != 2:
            break
        ys.append(sim.pos[1, 1])
        assert abs(energy() - e0) < 1e-7 * e0
    assert len(ys) > 100  # it rolled on the sphere for a while
    assert max(ys) - min(ys) > 5e-4  # and left the meridian


@pytest.mark.parametrize("option, k", [("paper", 1.4), ("no-slip", 23 / 15)])
def test_groove_acceleration(option, k):
    b = 5.0
    h = D * math.sqrt(3) / 2
    sim = sim_from_yaml(box(f"physics: {{drag: false}}\ngravity: {{tilt_deg: {b}}}\n"
                            f"rolling: {{two_supports: {option}}}\n", dt=1e-5)
                        + particles(dict(x=0.1, y=0.025 - D / 2, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1, y=0.025 + D / 2, z=D / 2, diameter=D, fixed="true"),
                                    dict(x=0.1, y=0.025, z=D / 2 + h, diameter=D)))
    assert sim.state[2] == 3
    sim.advance(200)
    a = (S - 1) * 9.81 * math.sin(math.radians(b)) / (k * S + CM)
    assert sim.vel[2, 0] / sim.time == pytest.approx(a, rel=2e-3)
    # the two options differ by far more than that
    assert abs((1.4 * S + CM) / (23 / 15 * S + CM) - 1) > 0.05


def test_integrator_order_on_a_smooth_roll():
    def final(dt):
        sim = sim_from_yaml(box("physics: {drag: false}\n", dt=dt)
                            + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                        dict(x=0.1 + 0.001, y=0.025,
                                             z=D / 2 + math.sqrt(D**2 - 1e-6),
                                             diameter=D, vy=0.02)))
        sim.advance(int(round(0.016 / dt)))
        assert sim.state[1] == 2  # still rolling: a smooth case, no contact event
        return sim.pos[1].copy()

    ref = final(1.25e-5)
    dts = np.array([4e-4, 2e-4, 1e-4])
    err = np.array([np.linalg.norm(final(dt) - ref) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert 3.5 < slope < 4.6, (err, slope)


def test_rebound_above_critical_stokes_and_none_below():
    def drop(vz):
        sim = sim_from_yaml(box("physics: {drag: false, buoyancy: false, added_mass: false}\n"
                                "gravity: {g: 1.0e-6}\n", dt=1e-4)
                            + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true"),
                                        dict(x=0.1, y=0.025, z=1.5 * D + 2e-5, diameter=D, vz=vz)))
        for _ in range(400):
            sim.advance(1)
            if sim.vel[1, 2] >= 0.0 or sim.state[1] != 1:
                break
        sim.advance(5)
        return sim

    m = 2650.0 * math.pi / 6 * D**3
    stokes = lambda v: m * v / (6 * math.pi * 1e-3 * (D / 4) ** 2)
    fast = drop(-0.5)
    assert stokes(0.5) > 105
    assert fast.state[1] == 1
    assert fast.vel[1, 2] == pytest.approx(0.65 * 0.5, rel=1e-4)
    slow = drop(-0.01)
    assert stokes(0.01) < 105
    assert slow.state[1] != 1 or slow.vel[1, 2] <= 1e-9
    assert abs(slow.vel[1, 2]) < 1e-6
    assert np.linalg.norm(slow.pos[1] - slow.pos[0]) == pytest.approx(D, abs=1e-9)
