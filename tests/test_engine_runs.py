"""Whole runs of built beds: stability, bookkeeping, shortcuts against the direct method."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bedsim.core.drag import terminal_velocity
from bedsim.core.forcing import make_forcing

from .enginekit import particles, sim_from_case_text, sim_from_yaml
from .oracles import touching_pairs

BED = """\
seed: 5
domain: {length: 0.06, width: 0.04}
grains: {distribution: lognormal, mean: 0.005, std: 0.002, max: 0.015}
bed: {count: 260}
time: {dt: 1.0e-4, duration: 1.0, output_interval: 0.01}
"""

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
# simulated s of the long run: a window of 57 flux bins of 0.2 s after the spin-up
LONG_RUN = 12.0

STRONG = BED + "forcing: {kind: synthetic, mean: 1.0, intensity: 0.29, integral_time: 0.05}\n"


def overlaps(sim):
    _pairs, gap, _sep = touching_pairs(sim.pos, 2 * sim.radius, sim.case.domain.length,
                                       sim.case.domain.width, 1e-6)
    return -gap.min() if len(gap) else 0.0


@pytest.mark.slow
def test_ambiguous_support_choices_and_jams_die_out_in_still_water():
    # docs/engine.md, "Constrained motion": near a climbing threshold no support set
    # may be consistent
    # (M_t != M_n); the tie-break must not chatter indefinitely. Under strong
    # forcing such choices and the jams they lead to are frequent with the
    # binary engine for moving contacts (clusters have few jams); once the
    # flow stops, every grain must come to rest and both must stop.
    from bedsim.core.forcing import make_forcing
    from bedsim.core.records import Grains
    from bedsim.driver.simulation import Simulation
    from bedsim.edge.case import case_from_text

    binary = ["collisions.moving=binary"]
    sim = sim_from_case_text(STRONG, sets=binary)
    sim.advance(2000)
    assert (sim.state <= 3).sum() >= 50
    case = case_from_text(STRONG.replace(
        "forcing: {kind: synthetic, mean: 1.0, intensity: 0.29, integral_time: 0.05}",
        "forcing: {kind: constant, mean: 0.0}"), sets=binary)
    still = Simulation(case, Grains(sim.pos, sim.vel, 2 * sim.radius, sim.fixed),
                       make_forcing(case), sim.d50)
    still.classify()
    still.advance(1000)
    during = still.stats_dict()
    assert during["ambiguous_contact_sets"] > 100 and during["jams"] > 100
    # 2 s of still water in all: a grain left rolling alone on the bare floor
    # slows only by its own drag (e-folding time about 1 s at 1 mm/s), and
    # one left at 1.3 mm/s took 1.4 s to fall below engine.rest_speed
    still.advance(19000)
    assert (still.state >= 4).all()
    before = still.stats_dict()
    still.advance(1000)
    after = still.stats_dict()
    for key in ("ambiguous_contact_sets", "jams", "event_cap_hits", "moving_grain_steps"):
        assert after[key] == before[key]


@pytest.mark.slow
@pytest.mark.parametrize("dt, seed, duration",
                         [(1e-4, 3, 0.6), (1e-3, 1, 0.6), (2e-3, 1, 0.6), (2e-3, 2, 3.0)])
def test_paper_bed_keeps_grains_apart(dt, seed, duration):
    # The shipped paper-size bed under its turbulent forcing (sampled at
    # 1e-4 s, as in scripts/bench_dt.py), at its own step and at 10 and 20
    # times it (1 and 2 ms: grains cover tens of micrometres per step and
    # meet several others in one). Four bugs put a grain deeper than the tolerance into
    # another here:
    # - the exact state at a contact located on the dense output overlapped
    #   the contact by up to 2 um, and the push-out drove it into a third
    #   (2 ms, seed 2 at 2.9 s);
    # - a touching contact was tested for penetration only at the leg's end,
    #   not where the next leg starts (2 ms, seed 1 at 0.3 s: 18 nm);
    # - the collision search kept the first candidate the cells gave when the
    #   leg's end overlapped two grains (3 um at 1 ms; test_engine_hard.py);
    # - a grain wedged by four contacts was projected onto new supports, or
    #   pushed out of one contact, into a third that no event asked about
    #   (0.1 ms, seed 3 at 0.51 s: 2.6 nm, and 56 nm by 2.6 s as repeated
    #   starts and stops added up).
    from pathlib import Path

    from bedsim.commands.run import initial_grains
    from bedsim.driver.simulation import Simulation
    from bedsim.edge.case import load_case

    case = load_case(Path(__file__).resolve().parents[1] / "configs" / "paper_mixed.yaml",
                     [f"time.dt={dt}", f"seed={seed}"])
    grains, d50, _ = initial_grains(case)
    sim = Simulation(case, grains, make_forcing(case, sample_dt=1.0e-4), d50)
    sim.classify()
    tol = case.collisions.tolerance
    for _ in range(int(round(duration / dt))):  # every step: an overlap may not last
        sim.advance(1)
        assert np.isfinite(sim.pos).all() and np.isfinite(sim.vel).all()
        assert overlaps(sim) < 2 * tol
        assert (sim.pos[:, 2] - sim.radius > -2 * tol).all()
    assert (sim.state <= 3).sum() >= 20  # the forcing moves grains


@pytest.mark.slow
def test_strong_forcing_run_keeps_grains_apart_and_counts_flux():
    sim = sim_from_case_text(STRONG)
    x0, xu0 = sim.pos[:, 0].copy(), sim.xu.copy()
    total = 0.0
    moved = 0
    for _ in range(40):
        sim.advance(25)
        total += sim.take_crossing()
        moved = max(moved, int((sim.state <= 3).sum()))
        assert np.isfinite(sim.pos).all() and np.isfinite(sim.vel).all()
        assert overlaps(sim) < 2 * sim.case.collisions.tolerance
        assert (sim.pos[:, 2] - sim.radius > -2e-9).all()
    assert moved >= 5  # the forcing moves grains
    # docs/engine.md, "Analytic cases": integral of q dt = sum V (dx_unwrapped - dx_wrapped) / (L W)
    # integral of q dt is the net volume through x = L per unit width
    length, width = sim.case.domain.length, sim.case.domain.width
    rhs = float(np.sum(sim.vol * ((sim.xu - xu0) - (sim.pos[:, 0] - x0)))) / (length * width)
    assert rhs != 0.0  # grains did cross
    assert total / width == pytest.approx(rhs, rel=1e-12, abs=1e-18)


# the physics options that change the force on resting grains (profile, lift)
# or the impacts (law, friction): the shortcuts' cached thresholds must hold
OPTIONS = ("forcing.profile=log", "physics.lift=true", "collisions.law=measured",
           "collisions.friction=0.5")


@pytest.mark.slow
@pytest.mark.parametrize("buried, options", [("sheltered", ()), ("exposed", ()),
                                             ("sheltered", OPTIONS),
                                             ("sheltered", ("collisions.moving=binary",)),
                                             ("sheltered", ("collisions.moving=cluster",
                                                            "collisions.cluster_events=located"))],
                         ids=["sheltered", "exposed", "sheltered-options", "sheltered-binary",
                              "sheltered-located-clusters"])
def test_direct_and_shortcut_engines_agree(buried, options):
    runs = []
    for direct in ("false", "true"):
        sim = sim_from_case_text(STRONG, sets=[f"engine.direct={direct}", f"wake.buried={buried}",
                                               *options])
        states = []
        for _ in range(30):
            sim.advance(10)
            states.append(sim.state.copy())
        runs.append((np.array(states), sim.pos.copy(), sim.stats_dict()))
    (s_a, p_a, st_a), (s_b, p_b, st_b) = runs
    np.testing.assert_array_equal(s_a, s_b)
    assert np.abs(p_a - p_b).max() < 1e-9
    assert (s_a <= 3).any()  # grains moved
    # the shortcut saves work even here, where a fifth of the grains move and
    # keep invalidating their neighbours (its full effect shows at rest, below)
    assert st_a["rest_evaluations"] < st_b["rest_evaluations"]


@pytest.mark.slow
def test_bed_at_zero_flow_stays_put_default_engine():
    sim = sim_from_case_text(BED)
    p0 = sim.pos.copy()
    evals0 = sim.stats_dict()["rest_evaluations"]
    sim.advance(int(round(10.0 / sim.dt)))
    assert np.abs(sim.pos - p0).max() < 1e-9
    assert (sim.state >= 4).all()
    # resting and locked grains cost next to nothing: after the first look at
    # t = 0 none was evaluated again in 100,000 steps
    assert sim.stats_dict()["rest_evaluations"] - evals0 <= len(sim.radius)


@pytest.mark.slow
def test_bed_at_zero_flow_stays_put_direct_engine():
    sim = sim_from_case_text(BED, sets=["engine.direct=true"])
    p0 = sim.pos.copy()
    sim.advance(int(round(0.2 / sim.dt)))
    assert np.abs(sim.pos - p0).max() < 1e-9
    assert (sim.state >= 4).all()


def test_terminal_settling_follows_the_drag_curve():
    d = 0.005
    sim = sim_from_yaml("domain: {length: 0.2, width: 0.05}\n"
                        "time: {dt: 1.0e-4, duration: 1.0, output_interval: 0.01}\n"
                        + particles(dict(x=0.1, y=0.025, z=2.0, diameter=d, vz=-0.01)))
    sim.advance(8000)
    w = terminal_velocity(d, 2650.0, 1000.0, 1e-3, 9.81)
    assert -sim.vel[0, 2] == pytest.approx(w, rel=1e-4)


def test_a_moving_grain_drops_only_the_verdicts_of_grains_it_touches():
    # A verdict depends on the contact set only: a grain that passes close by
    # (1 mm gap) leaves it cached, one that touches drops it.
    from bedsim.core.state import CACHED, STALE
    from bedsim.core.step.invalidate import invalidate_around

    sim = sim_from_yaml("domain: {length: 0.05, width: 0.05}\n"
                        "time: {dt: 1.0e-4, duration: 0.01}\n"
                        + particles({"x": 0.010, "y": 0.02, "z": 0.0025, "diameter": 0.005},
                                    {"x": 0.030, "y": 0.02, "z": 0.0025, "diameter": 0.005}))
    g = sim.filled_grid()
    cand = np.empty(64, dtype=np.int64)
    for x, expect in ((0.0161, CACHED), (0.0150, STALE)):
        sim.valid[:] = CACHED
        mover = np.array([x, 0.02, 0.0025])
        invalidate_around(mover, 0.0025, sim.grains, g, sim.prm, 0.0, sim.valid, cand)
        assert sim.valid[0] == expect
        assert sim.valid[1] == CACHED  # 14 mm away either way


@pytest.mark.slow
def test_a_long_run_under_steady_forcing_keeps_its_transport(tmp_path):
    # docs/validation.md, "Whole runs". The paper bed as shipped (tau* about
    # 0.12; its series statistically steady), with clusters of touching
    # moving grains: the paper found that "longer time series result in
    # reduced transport rates", as pairs of grains jammed one after another.
    # Transport over the last third of the window after the spin-up must not
    # be lower than over the first third beyond the noise of the bins
    import netCDF4

    from bedsim import api
    from bedsim.analysis.summary import drift_of_thirds
    from bedsim.io.netcdf import after_spin_up

    case = api.load_case(CONFIGS / "paper_mixed.yaml",
                         sets=["seed=1", "collisions.moving=cluster",
                               "collisions.cluster_events=step_end", f"time.duration={LONG_RUN}",
                               "flux.spin_up=0.5", "time.output_interval=0.5"])
    api.run(case, tmp_path / "long.nc")
    with netCDF4.Dataset(tmp_path / "long.nc") as ds:
        t_end = ds["flux_time"][:].filled(np.nan)
        phi = ds["phi_s"][:].filled(np.nan)
        start = float(ds["time"][0])
        assert ds.getncattr("momentum_unaccounted") < 1e-9
        jams = ds.getncattr("stat_jams") / ds.getncattr("stat_moving_grain_steps")
    window = phi[after_spin_up(t_end, start, case.flux.spin_up)]
    assert len(window) >= 24 and np.isfinite(window).all()
    assert window.mean() > 0.0
    first, last, noise, _rho = drift_of_thirds(window)
    assert last - first > -noise, (first, last, noise)
    assert jams < 1e-3
