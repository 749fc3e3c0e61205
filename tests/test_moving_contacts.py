"""Moving grains that meet moving grains (docs/engine.md, "Collisions",
"Between moving grains").

The engine advances grains one at a time, so a grain that hits a moving
grain and would run on into where that grain still stands waits at the
contact while the other takes its step, and then goes on; nothing of its
momentum is deleted. These tests compare a line of grains in free flight
(Newton's cradle) with an exact event-driven solution of the same
collisions written here, check that the impulses are equal and opposite in
the momentum ledger, and that a fast grain rolling down a tilted floor
behind slower ones catches up and pushes them, the group reaching the speed
at which its drag balances its downslope weight.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from .enginekit import particles, sim_from_yaml

D = 0.005
RHO_S = 2650.0


def cradle_oracle(x, v, d, restitution):
    """Exact 1-D event-driven collisions of equal hard spheres of diameter
    ``d`` on a line: centres ``x``, velocities ``v``; ``restitution(u)`` the
    coefficient for an approach speed ``u``. Returns the velocities once no
    pair approaches any more, and the number of collisions."""
    x = np.array(x, float)
    v = np.array(v, float)
    n = len(x)
    count = 0
    while True:
        first, k = math.inf, -1
        for i in range(n - 1):
            rel = v[i] - v[i + 1]
            if rel > 0.0 and (x[i + 1] - x[i] - d) / rel < first:
                first, k = (x[i + 1] - x[i] - d) / rel, i
        if k < 0:
            return v, count
        x += v * first
        u = v[k] - v[k + 1]
        e = restitution(u)
        mean = 0.5 * (v[k] + v[k + 1])
        v[k], v[k + 1] = mean - 0.5 * e * u, mean + 0.5 * e * u
        count += 1


def stokes_gate(e, mu, st_crit=105.0):
    """The Stokes-number law for two equal grains of diameter D: ``e`` above
    the critical collision Stokes number (reduced mass m/2, reduced radius
    r/2), else 0."""
    m = RHO_S * math.pi / 6.0 * D**3
    r_star = D / 4.0
    return lambda u: e if 0.5 * m * u / (6.0 * math.pi * mu * r_star**2) > st_crit else 0.0


def cradle(e, mu, gaps=0.3 * D, v0=0.5, steps=200, moving="binary"):
    """Four grains in free flight on a line, the first moving at ``v0`` toward
    the others at rest (no fluid forces, gravity 1e-6 m/s2), collisions
    among moving grains by ``moving``."""
    x = [0.05 + k * (D + gaps) for k in range(4)]
    rows = [dict(x=x[0], y=0.025, z=0.02, diameter=D, vx=v0)]
    rows += [dict(x=xk, y=0.025, z=0.02, diameter=D) for xk in x[1:]]
    sim = sim_from_yaml("domain: {length: 0.3, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 1.0, output_interval: 0.001}\n"
                        "physics: {drag: false, buoyancy: false, added_mass: false}\n"
                        f"collisions: {{restitution: {e}, moving: {moving}}}\n"
                        f"fluid: {{viscosity: {mu}}}\n"
                        "gravity: {g: 1.0e-6}\n" + particles(*rows))
    p0 = sim.momentum().copy()
    sim.advance(steps)
    return sim, x, p0


@pytest.mark.parametrize("e", [1.0, 0.65])
def test_newtons_cradle_matches_the_exact_collisions(e):
    # a viscosity of 1e-9 Pa s puts every collision far above the critical
    # Stokes number: the restitution is e at every one
    sim, x, p0 = cradle(e, 1e-9)
    v_exact, n_exact = cradle_oracle(x, [0.5, 0, 0, 0], D, lambda u: e)
    assert np.allclose(sim.vel[:, 0], v_exact, rtol=0, atol=1e-12)
    assert np.all(sim.vel[:, 1] == 0.0)
    assert np.allclose(sim.vel[:, 2], -1e-6 * sim.time, rtol=0.01)  # falling at 1e-6 m/s2
    stats = sim.stats_dict()
    assert stats["binary_impacts"] == n_exact
    # all four fly through every step: one moving grain-step each, however
    # often a grain waits for another and resumes within the step
    assert stats["moving_grain_steps"] == 4 * 200
    if e < 1.0:
        # a hitting grain moves on after the impact, toward where the grain
        # it hit stands until its own step: it waits for that step instead
        # of losing its motion toward it
        assert stats["waits_for_partner"] >= 1
    m = RHO_S * math.pi / 6.0 * D**3
    energy = 0.5 * m * np.sum(sim.vel[:, 0] ** 2)
    exact = 0.5 * m * np.sum(v_exact**2)
    assert energy == pytest.approx(exact, rel=1e-11)
    if e == 1.0:
        assert energy == pytest.approx(0.5 * m * 0.5**2, rel=1e-12)
    else:
        assert energy < 0.5 * m * 0.5**2 * 0.99
    assert sim.momentum()[0] == pytest.approx(p0[0], rel=1e-13)
    budget = sim.momentum_budget()
    # every impulse between the grains has its equal and opposite
    assert abs(budget["sources"]["impacts_between_moving"][0]) < 1e-14 * p0[0]
    # and nothing of the grains' motion toward each other was removed
    assert np.linalg.norm(budget["sources"]["partner_normal_removed"]) < 1e-14 * p0[0]


def test_newtons_cradle_follows_the_stokes_number_law():
    # in water the later, slower collisions fall below the critical Stokes
    # number and are plastic: the first three grains leave together
    sim, x, _p0 = cradle(0.65, 1e-3)
    v_exact, _n = cradle_oracle(x, [0.5, 0, 0, 0], D, stokes_gate(0.65, 1e-3))
    # the plastic collisions among the first three converge geometrically;
    # the engine and the exact sequence stop at different members of it
    # (26 and 57 collisions), a few 1e-9 m/s apart
    assert np.allclose(sim.vel[:, 0], v_exact, rtol=0, atol=1e-8)
    assert v_exact[0] == pytest.approx(v_exact[2], rel=1e-9)


def rolling_group(n_small, steps, d_big=0.008, d_small=0.005, tilt=5.0, cd=0.45,
                  moving="binary"):
    """A grain of ``d_big`` rolling down a floor tilted ``tilt`` degrees, in
    still water with a constant drag coefficient and no wake, behind a line
    of ``n_small`` touching grains of ``d_small``; all start at rest.
    Collisions among moving grains by ``moving``."""
    rows = [dict(x=0.02, y=0.025, z=d_big / 2, diameter=d_big)]
    x = 0.02 + d_big / 2 + 0.01 + d_small / 2
    for _k in range(n_small):
        rows.append(dict(x=x, y=0.025, z=d_small / 2, diameter=d_small))
        x += d_small * (1.0 + 1e-6)
    sim = sim_from_yaml("domain: {length: 2.0, width: 0.05}\n"
                        "time: {dt: 1.0e-3, duration: 10.0, output_interval: 0.001}\n"
                        "physics: {wake: false}\n"
                        f"drag: {{curve: constant, cd: {cd}}}\n"
                        f"gravity: {{tilt_deg: {tilt}}}\n"
                        f"collisions: {{moving: {moving}}}\n"
                        "forcing: {kind: constant, mean: 0.0}\n" + particles(*rows))
    sim.advance(steps)
    return sim


def balance_speed(diameters, tilt=5.0, cd=0.45, rho_f=1000.0, g=9.81):
    """The speed at which the drag 1/2 rho_f C_d (pi d^2 / 4) U^2 on the grains
    together balances their downslope submerged weight."""
    weight = sum((RHO_S - rho_f) * g * math.sin(math.radians(tilt)) * math.pi / 6 * d**3
                 for d in diameters)
    area = sum(math.pi / 4 * d**2 for d in diameters)
    return math.sqrt(weight / (0.5 * rho_f * cd * area))


def test_one_grain_rolls_at_its_balance_speed():
    sim = rolling_group(0, 3000)
    assert sim.state[0] == 2
    assert sim.vel[0, 0] == pytest.approx(balance_speed([0.008]), rel=1e-3)


@pytest.mark.parametrize("n_small", [1, 3])
def test_a_faster_grain_catches_up_and_the_group_moves_as_one(n_small):
    alone_small, alone_big = balance_speed([0.005]), balance_speed([0.008])
    assert alone_big > 1.2 * alone_small
    sim = rolling_group(n_small, 6000)
    group = balance_speed([0.008] + [0.005] * n_small)
    v = sim.vel[:, 0]
    # all of them at the group's speed, which lies between the two alone
    assert np.allclose(v, group, rtol=0.01, atol=0)
    assert alone_small < group < alone_big
    # the big one stays behind the first small one, in touch with it
    gap = np.linalg.norm(sim.pos[1] - sim.pos[0]) - 0.5 * (0.008 + 0.005)
    assert -1e-8 < gap < 0.01 * 0.005
    budget = sim.momentum_budget()
    # the push between the grains is booked on both sides, forward on the
    # group's leaders: equal and opposite impulses, so the sum stays at
    # round-off of the drag impulse
    drag = np.linalg.norm(budget["sources"]["drag"])
    assert abs(budget["sources"]["impacts_between_moving"][0]) < 1e-9 * drag
    assert budget["unaccounted_relative"] < 1e-9
    assert sim.stats_dict()["binary_impacts"] > 0


def test_refuse_meets_a_grain_that_does_not_move_off_like_a_resting_one():
    # the paper's rule reverts a step into a moving grain so that the grain
    # may move off; the three grains of the cradle only fall at 1e-6 m/s2
    # and never will: refused, the first would stand against the second
    # with its 0.5 m/s at every step (as it did before this rule)
    e = 0.65
    sim, _x, _p0 = cradle(e, 1e-9, moving="refuse")
    stats = sim.stats_dict()
    assert stats["refusals_met_standing"] == 1
    assert stats["refused_steps"] == 0
    assert stats["binary_impacts"] == 0
    # it rebounds as from a resting grain, far above the critical Stokes number
    assert sim.vel[0, 0] == pytest.approx(-e * 0.5, rel=1e-12)
    assert np.all(sim.vel[1:, 0] == 0.0)
    assert sim.xu[0] < 0.05 - 0.1 * D  # on its way back
    # the grain it met takes no impulse: the bed's impact, on the bed's books
    budget = sim.momentum_budget()
    m = RHO_S * math.pi / 6.0 * D**3
    assert budget["sources"]["impacts_on_rest"][0] == pytest.approx(-(1.0 + e) * 0.5 * m,
                                                                     rel=1e-12)
    assert np.linalg.norm(budget["sources"]["impacts_between_moving"]) == 0.0
    assert np.linalg.norm(budget["unaccounted"]) < 1e-12 * m * 0.5  # no drag to scale by


def test_refuse_holds_a_faster_grain_behind_one_that_moves_off():
    # the paper's rule: the big grain catches the small one up and is
    # refused whenever its step would run into it; it follows at the small
    # one's pace, with no impulse between them, and is never stuck
    sim = rolling_group(1, 3000, moving="refuse")
    stats = sim.stats_dict()
    assert stats["refused_steps"] > 100
    assert stats["binary_impacts"] == 0
    alone_small, alone_big = balance_speed([0.005]), balance_speed([0.008])
    p = sim.xu.copy()
    sim.advance(1000)  # 1 s more
    pace = sim.xu - p
    assert pace[1] == pytest.approx(alone_small, rel=1e-3)
    assert pace[0] == pytest.approx(pace[1], rel=0.01)  # not stuck: with it
    assert sim.vel[0, 0] > 1.1 * alone_small  # its own speed, kept by the rule
    gap = np.linalg.norm(sim.pos[1] - sim.pos[0]) - 0.5 * (0.008 + 0.005)
    assert -1e-8 < gap < 2e-3 * alone_big  # within a step's move of it
    budget = sim.momentum_budget()
    assert np.linalg.norm(budget["sources"]["impacts_between_moving"]) == 0.0
    assert budget["unaccounted_relative"] < 1e-9
