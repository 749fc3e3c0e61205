"""The physics options beyond the paper: the log profile above the bed top
(forcing.profile), lift (physics.lift), the measured restitution law
(collisions.law) and friction at impacts (collisions.friction); each against
a value computed here from its own formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedsim.core.collisions import rebound_restitution
from bedsim.core.drag import cd_standard
from bedsim.core.profile import KAPPA, bed_top, increment, size_by_volume
from bedsim.core.wake import drag_force

from .enginekit import particles, sim_from_yaml

D = 0.005
RHO_S, RHO_F, MU = 2650.0, 1000.0, 1.0e-3


def box(extra="", dt=1e-4):
    return (f"domain: {{length: 0.2, width: 0.05}}\n"
            f"time: {{dt: {dt}, duration: 1.0, output_interval: {dt}}}\n" + extra)


# --------------------------------------------------------------------------
# The restitution law
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def measured():
    return sim_from_yaml(box("collisions: {law: measured}\n")
                         + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D)))


@pytest.mark.parametrize("st_l, ratio", [(10.0, 0.030), (35.0, 0.368), (100.0, 0.705),
                                         (500.0, 0.932)])
def test_the_measured_law_gives_legendre_et_al_s_values(measured, st_l, ratio):
    # the check values of e / e_dry = exp(-35 / St_L), with St_L counting
    # the added mass: St_L = St (rho_s + rho_f / 2) / rho_s
    st = st_l * RHO_S / (RHO_S + 0.5 * RHO_F)
    e = rebound_restitution(st, measured.prm)
    assert e / 0.65 == pytest.approx(ratio, abs=5e-4)
    assert e / 0.65 == pytest.approx(math.exp(-35.0 / st_l), rel=1e-12)


def test_no_rebound_below_st_10_and_the_step_law_unchanged(measured):
    below = 9.99 * RHO_S / (RHO_S + 0.5 * RHO_F)
    assert rebound_restitution(below, measured.prm) == -1.0
    step = sim_from_yaml(box() + particles(dict(x=0.1, y=0.025, z=D / 2, diameter=D)))
    assert rebound_restitution(105.01, step.prm) == 0.65
    assert rebound_restitution(104.99, step.prm) == -1.0


def drop(extra, vx=0.0, vz=-0.5):
    """A grain dropped on a fixed equal grain (or on the floor, ``vx``) in
    near-zero gravity without drag: its velocity just after the impact."""
    on_grain = vx == 0.0
    rows = [dict(x=0.1, y=0.025, z=D / 2, diameter=D, fixed="true")] if on_grain else []
    z0 = (1.5 * D if on_grain else 0.5 * D) + 2e-5
    rows.append(dict(x=0.1, y=0.025, z=z0, diameter=D, vx=vx, vz=vz))
    sim = sim_from_yaml(box("physics: {drag: false, buoyancy: false, added_mass: false}\n"
                            "gravity: {g: 1.0e-6}\n" + extra) + particles(*rows))
    i = len(rows) - 1
    for _ in range(400):
        sim.advance(1)
        if sim.vel[i, 2] >= 0.0 or sim.state[i] != 1:
            break
    sim.advance(5)
    return sim, i


def test_a_grain_rebounds_with_the_measured_restitution_of_its_stokes_number():
    sim, i = drop("collisions: {law: measured}\n", vz=-0.01)
    m = RHO_S * math.pi / 6 * D**3
    st = m * 0.01 / (6 * math.pi * MU * (D / 4) ** 2)       # Eq. 45, equal spheres
    e = 0.65 * math.exp(-35.0 / (st * (RHO_S + 0.5 * RHO_F) / RHO_S))
    assert 0.05 < e / 0.65 < 0.95  # the law's sloping part, where a step would differ
    assert sim.state[i] == 1
    assert st < 105  # the step law would give no rebound
    assert sim.vel[i, 2] == pytest.approx(e * 0.01, rel=1e-4)


@pytest.mark.parametrize("mu_c", [0.05, 2.0])
def test_friction_at_an_impact_slides_or_sticks(mu_c):
    vx, vz, e = 0.3, -0.5, 0.65
    sim, i = drop(f"collisions: {{friction: {mu_c}}}\n", vx=vx, vz=vz)
    assert sim.state[i] == 1 and sim.vel[i, 2] == pytest.approx(-e * vz, rel=1e-4)
    # no added mass: m_n = m_s, so sticking keeps 5/7 of the tangential speed
    slide = vx - mu_c * (1 + e) * -vz
    stick = vx * 5.0 / 7.0
    assert sim.vel[i, 0] == pytest.approx(max(slide, stick), rel=1e-6)
    assert (slide > stick) == (mu_c < 0.1)
    # every change of the velocity was booked
    budget = sim.momentum_budget()
    assert np.abs(budget["unaccounted"]).max() < 1e-15
    assert budget["sources"]["impacts_on_rest"][0] < 0.0


def test_friction_off_leaves_the_tangential_velocity():
    sim, i = drop("", vx=0.3, vz=-0.5)
    assert sim.vel[i, 0] == 0.3


# --------------------------------------------------------------------------
# The log profile and lift
# --------------------------------------------------------------------------

def layer(n=8, d=D):
    """A square layer of equal grains resting on the floor, n x n, touching."""
    return [dict(x=(a + 0.5) * d, y=(b + 0.5) * d, z=d / 2, diameter=d, fixed="true")
            for a in range(n) for b in range(n)]


def test_the_bed_top_is_the_mean_highest_top_of_the_columns():
    rows = layer()
    pos = np.array([[r["x"], r["y"], r["z"]] for r in rows])
    radius = np.full(len(rows), D / 2)
    assert bed_top(pos, radius, 8 * D, 8 * D, D) == pytest.approx(D, rel=1e-12)
    # one grain on top of the first column's grain raises one column of 64 by D
    pos2 = np.vstack([pos, [0.5 * D, 0.5 * D, 1.5 * D]])
    top = bed_top(pos2, np.append(radius, D / 2), 8 * D, 8 * D, D)
    assert top == pytest.approx(D + D / 64, rel=1e-12)
    assert size_by_volume(np.array([1.0, 2.0]), 0.5) == pytest.approx(
        np.interp(0.5, [1 / 9, 1.0], [1.0, 2.0]))


def profile_sim(extra, z_grain, u=0.5):
    """A free grain at height ``z_grain`` [m] over a fixed square layer, with
    constant drag, no wake, under constant flow ``u``."""
    rows = layer() + [dict(x=4 * D, y=4 * D, z=z_grain, diameter=D)]
    text = (f"domain: {{length: {8 * D}, width: {8 * D}}}\n"
            "time: {dt: 1.0e-4, duration: 1.0, output_interval: 1.0e-4}\n"
            f"forcing: {{kind: constant, mean: {u}{extra}}}\n"
            "physics: {wake: false}\n")
    return sim_from_yaml(text + particles(*rows))


def test_the_log_profile_raises_every_slice_by_the_log_law():
    z = 3.0 * D
    sim = profile_sim(", profile: log", z)
    u, ustar = 0.5, 0.17 * 0.5
    top = sim.bed_top
    # the free grain (top at 3.5 D) is the highest of its column of the 64
    assert top == pytest.approx(D + 2.5 * D / 64, rel=1e-12)
    # D84 of equal grains is D, z0 = 0.1 D84; the law's zero plane lies
    # z_ref below the top, where it gives the forcing's mean: u/u* = ln(z_ref/z0)/kappa
    z_ref = 0.1 * D * math.exp(KAPPA * u / ustar)
    assert sim.prm.z_ref == pytest.approx(z_ref, rel=1e-14)
    zk = z + D / 2 * sim.zeta
    uk = u + ustar / KAPPA * np.log(1 + np.maximum(zk - top, 0) / z_ref)
    # the whole law, U = (u*/kappa) ln((z - top + z_ref) / z0), is what the slices see
    np.testing.assert_allclose(uk[zk > top],
                               ustar / KAPPA * np.log((zk[zk > top] - top + z_ref) / (0.1 * D)),
                               rtol=1e-12)
    assert sim.prm.ustar_kappa == pytest.approx(ustar / KAPPA, rel=1e-14)
    for k, zz in enumerate(zk):
        assert increment(zz, sim.prm) == pytest.approx(uk[k] - u, rel=1e-13, abs=1e-15)
    # the drag of the slices, one C_D for the grain (Eq. 4), against numpy
    fac, mk = np.ones(len(zk)), np.full(len(zk), -1)
    force = np.empty(3)
    drag_force(u, np.zeros(3), D / 2, z, fac, mk, sim.vel, sim.area, sim.zeta, sim.prm, force)
    area = sim.area * (D / 2) ** 2
    w = math.sqrt(np.sum(uk**2 * area) / np.sum(area))
    cd = cd_standard(RHO_F * D * w / MU)
    assert force[0] == pytest.approx(0.5 * RHO_F * cd * np.sum(uk * uk * area), rel=1e-12)
    assert force[2] == 0.0  # no lift unless asked
    # below the bed top nothing changes
    assert increment(top - 1e-6, sim.prm) == 0.0
    uniform = profile_sim("", z)
    assert uniform.prm.ustar_kappa == 0.0 and increment(z, uniform.prm) == 0.0


def test_lift_from_the_top_and_bottom_slices():
    z = 3.0 * D
    sim = profile_sim(", profile: log", z, u=0.5)
    rows = layer() + [dict(x=4 * D, y=4 * D, z=z, diameter=D)]
    text = (f"domain: {{length: {8 * D}, width: {8 * D}}}\n"
            "time: {dt: 1.0e-4, duration: 1.0, output_interval: 1.0e-4}\n"
            "forcing: {kind: constant, mean: 0.5, profile: log}\n"
            "physics: {wake: false, lift: true}\nlift: {coefficient: 0.2}\n")
    with_lift = sim_from_yaml(text + particles(*rows))
    fac, mk = np.ones(len(sim.zeta)), np.full(len(sim.zeta), -1)
    v = np.array([0.1, 0.0, 0.05])
    f0, f1 = np.empty(3), np.empty(3)
    drag_force(0.5, v, D / 2, z, fac, mk, sim.vel, sim.area, sim.zeta, sim.prm, f0)
    drag_force(0.5, v, D / 2, z, fac, mk, with_lift.vel, with_lift.area, with_lift.zeta,
               with_lift.prm, f1)
    zk = z + D / 2 * sim.zeta
    wx = 0.5 + increment(zk[-1], sim.prm) - v[0], 0.5 + increment(zk[0], sim.prm) - v[0]
    expected = 0.5 * RHO_F * 0.2 * math.pi * (D / 2) ** 2 * (wx[0] ** 2 - wx[1] ** 2)
    assert expected > 0
    assert f1[2] - f0[2] == pytest.approx(expected, rel=1e-12)
    assert f1[0] == f0[0] and f1[1] == f0[1]
    # in a uniform flow with no wake the top and bottom slices see the same
    # velocity: lift on changes nothing
    flat = sim_from_yaml(text.replace(", profile: log", "") + particles(*rows))
    f2, f3 = np.empty(3), np.empty(3)
    drag_force(0.5, v, D / 2, z, fac, mk, flat.vel, flat.area, flat.zeta, flat.prm, f2)
    drag_force(0.5, v, D / 2, z, fac, mk, flat.vel, flat.area, flat.zeta,
               flat.prm._replace(lift_on=0), f3)
    assert flat.prm.lift_on == 1 and np.array_equal(f2, f3)


def test_a_run_file_states_the_bed_top(tmp_path):
    from bedsim import api
    from bedsim.io.netcdf import open_netcdf

    rows = layer(4) + [dict(x=2 * D, y=2 * D, z=1.6 * D, diameter=D)]
    text = (f"domain: {{length: {4 * D}, width: {4 * D}}}\n"
            "time: {dt: 1.0e-3, duration: 0.01, output_interval: 0.005}\n"
            "forcing: {kind: constant, mean: 0.3, profile: log}\n" + particles(*rows))
    (tmp_path / "c.yaml").write_text(text)
    api.run(api.load_case(tmp_path / "c.yaml"), tmp_path / "r.nc")
    with open_netcdf(str(tmp_path / "r.nc")) as ds:
        top = float(ds.getncattr("bed_top"))
    # 16 columns of D: 15 with a layer grain's top at D, one with the grain above at 2.1 D
    assert top == pytest.approx((15 * D + 2.1 * D) / 16, rel=1e-12)
