"""Drag laws: the standard sphere drag curve against published values, the
constant curve, the frontal slices, terminal settling.

Sources of the reference numbers (checked, not recalled):

* Standard drag curve: Clift, Grace & Weber (1978), *Bubbles, Drops, and
  Particles*, Academic Press, Table 5.2 (p. 112), the authors' recommended
  piecewise correlation of the standard drag curve of a rigid sphere. The
  values below were evaluated from that table's formulas as transcribed,
  identically, in two independent libraries (CalebBell/fluids
  ``fluids/drag.py::Clift`` and jjgomera/pychemqt ``lib/drag.py::Clift``,
  both citing CGW Table 5.2).
* Experiment: Roos, F.W. & Willmarth, W.W. (1971), Some experimental results
  on sphere and disk drag, AIAA J. 9(2), 285-291, doi:10.2514/3.6164; the
  sphere points (5.3 <= Re <= 1.18e5) as digitised in atrettel/sheardata
  ``data/E1971001/spheres.csv`` (CC-BY-4.0).
* Settling: Ferguson, R.I. & Church, M. (2004), A simple universal equation
  for grain settling velocity, J. Sediment. Res. 74(6), 933-937:
  ``w = R g D^2 / (C1 nu + sqrt(0.75 C2 R g D^3))``, with ``C1 = 18``,
  ``C2 = 0.4`` for smooth spheres (``C2 = 1`` for natural grains); formula
  and constants as quoted in several independent implementations (e.g.
  openearth/matlab-tools ``settling_velocity.m``; a RillGrow
  ``settling_speed.cpp`` comment: "C1 is a constant = 18 for smooth spheres,
  C2 is a constant = 0.4 for smooth spheres, 1 for natural sand grains").
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from bedsim.core.drag import (
    CURVE_CONSTANT,
    CURVE_STANDARD,
    RE_MIN,
    cd_standard,
    drag_coefficient,
    slice_areas,
    terminal_velocity,
)
from bedsim.core.jit import jit

# quartz in water at about 20 C
RHO_S, RHO_F, MU, G = 2650.0, 1000.0, 1.0e-3, 9.81
NU = MU / RHO_F
R_SUB = (RHO_S - RHO_F) / RHO_F  # submerged specific gravity s - 1 = 1.65


# --- the standard curve ---------------------------------------------------

# Re, C_D of the CGW (1978) Table 5.2 standard drag curve (see module doc)
CGW_STANDARD_CURVE = [
    (1.0, 27.156),
    (10.0, 4.258),
    (100.0, 1.087),
    (1.0e3, 0.4711),
    (1.0e4, 0.4052),
    (1.0e5, 0.5018),
]


@pytest.mark.parametrize("re, cd_ref", CGW_STANDARD_CURVE)
def test_standard_curve_against_cgw_table(re, cd_ref):
    """Within 4 % of the standard curve at each decade from Re = 1 to 1e5.

    4 %: a five-constant smooth fit cannot follow the curve exactly; over
    1 <= Re <= 2e5 the Clift-Gauvin fit stays within -5 %/+6 % of the CGW
    piecewise curve (largest near Re = 20 and 260), and the sphere data the
    curve summarises scatter by more than that (next test). At these six
    points it is within 3 %.
    """
    assert cd_standard(re) == pytest.approx(cd_ref, rel=0.04)


# Roos & Willmarth (1971), spheres: (Re, C_D)
ROOS_WILLMARTH_1971 = np.array([
    (5.33, 7.060), (5.99, 6.410), (11.0, 4.010), (13.1, 3.760), (13.2, 3.660),
    (13.9, 3.590), (14.6, 3.410), (16.2, 3.290), (21.1, 2.820), (23.4, 2.480),
    (29.1, 2.280), (45.0, 1.790), (50.6, 1.580), (54.4, 1.520), (68.9, 1.350),
    (68.9, 1.330), (78.2, 1.270), (88.1, 1.120), (93.8, 1.030), (101.0, 1.080),
    (104.0, 1.050), (108.0, 1.020), (109.0, 1.030), (124.0, 0.994), (130.0, 0.927),
    (138.0, 0.907), (163.0, 0.879), (168.0, 0.799), (170.0, 0.819), (186.0, 0.799),
    (186.0, 0.841), (189.0, 0.778), (190.0, 0.751), (191.0, 0.799), (193.0, 0.732),
    (229.0, 0.711), (229.0, 0.710), (240.0, 0.700), (258.0, 0.721), (280.0, 0.674),
    (284.0, 0.646), (286.0, 0.675), (311.0, 0.592), (312.0, 0.607), (318.0, 0.656),
    (358.0, 0.627), (361.0, 0.600), (364.0, 0.632), (379.0, 0.595), (409.0, 0.579),
    (444.0, 0.585), (468.0, 0.578), (472.0, 0.566), (480.0, 0.572), (500.0, 0.547),
    (522.0, 0.544), (532.0, 0.543), (532.0, 0.556), (557.0, 0.552), (579.0, 0.523),
    (588.0, 0.520), (603.0, 0.531), (644.0, 0.525), (713.0, 0.505), (727.0, 0.480),
    (833.0, 0.485), (932.0, 0.472), (984.0, 0.466), (985.0, 0.477), (985.0, 0.485),
    (1000.0, 0.472), (1000.0, 0.483), (1070.0, 0.452), (1330.0, 0.436), (1650.0, 0.440),
    (1690.0, 0.435), (1950.0, 0.427), (2000.0, 0.430), (5570.0, 0.460), (5990.0, 0.430),
    (6210.0, 0.390), (6250.0, 0.451), (6900.0, 0.460), (7280.0, 0.430), (7520.0, 0.435),
    (8230.0, 0.429), (8580.0, 0.390), (8700.0, 0.490), (9620.0, 0.490), (13300.0, 0.460),
    (13400.0, 0.480), (13900.0, 0.400), (14700.0, 0.460), (16800.0, 0.452), (18000.0, 0.510),
    (18700.0, 0.523), (19500.0, 0.500), (21200.0, 0.509), (23100.0, 0.511), (23600.0, 0.529),
    (23700.0, 0.455), (24100.0, 0.524), (24200.0, 0.520), (25000.0, 0.519), (28000.0, 0.495),
    (31900.0, 0.500), (32400.0, 0.479), (33800.0, 0.457), (35400.0, 0.482), (35500.0, 0.504),
    (38200.0, 0.513), (41800.0, 0.485), (45900.0, 0.467), (46800.0, 0.468), (52400.0, 0.503),
    (53500.0, 0.497), (57500.0, 0.480), (57700.0, 0.492), (71900.0, 0.451), (89000.0, 0.502),
    (100000.0, 0.467), (118300.0, 0.476),
])


def test_standard_curve_against_experiment():
    """The curve runs through the Roos & Willmarth (1971) sphere data.

    The data scatter point to point (Re = 186: 0.799 and 0.841; 6e3-9e3:
    0.39 to 0.49), so the test is statistical, on log(C_D / C_D,data):
    no bias beyond 3 %, r.m.s. below 8 %, each decade's geometric mean
    within 8 %, and no point off by more than 20 %. (Measured: bias -1.1 %,
    r.m.s. 6.8 %, worst decade 7.0 % (1e3-1e4), worst point 16.5 %.)
    """
    re, cd = ROOS_WILLMARTH_1971.T
    err = np.log(cd_standard(re) / cd)
    assert abs(err.mean()) < 0.03
    assert np.sqrt(np.mean(err**2)) < 0.08
    for lo in 10.0 ** np.arange(0, 6):
        sel = (re >= lo) & (re < 10 * lo)
        assert sel.any()
        assert abs(err[sel].mean()) < np.log(1.08), lo
    assert np.abs(err).max() < np.log(1.20)


def test_stokes_limit():
    """C_D -> 24/Re for Re << 1: the correction 0.15 Re^0.687 is 0.6 % at
    Re = 0.01 and falls monotonically to zero."""
    re = np.array([0.01, 1e-3, 1e-4, 1e-6, 1e-9])
    ratio = cd_standard(re) * re / 24.0
    assert ratio[0] == pytest.approx(1.0, rel=0.01)
    assert ratio[2] == pytest.approx(1.0, rel=5e-4)  # 0.15e-4^0.687 = 2.7e-4
    assert np.all(ratio > 1.0)
    assert np.all(np.diff(ratio) < 0.0)


def test_newton_plateau_and_smoothness():
    """On 1e3 <= Re <= 2e5 C_D stays on the Newton plateau (0.38-0.50), and
    C_D Re^2 (drag at fixed size and fluid) rises with Re throughout, so the
    settling speed is unique."""
    re = np.logspace(3, np.log10(2e5), 200)
    cd = cd_standard(re)
    assert cd.min() > 0.38 and cd.max() < 0.50
    re = np.logspace(-8, np.log10(2e5), 2000)
    assert np.all(np.diff(cd_standard(re) * re**2) > 0.0)


def test_rest_is_safe():
    """Re = 0 (a grain at rest in still water) gives a finite C_D, no
    warning, and zero force once multiplied by |w|^2."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            c0 = cd_standard(0.0)
            cneg = cd_standard(-1.0)
            carr = cd_standard(np.array([0.0, RE_MIN, 1.0]))
    assert np.isfinite(c0) and c0 > 1e12
    assert c0 == cd_standard(RE_MIN) == cneg == carr[0] == carr[1]
    assert c0 * 0.0**2 == 0.0
    assert np.isnan(cd_standard(np.nan))


def test_scalar_and_array_agree():
    re = np.array([0.0, 1e-3, 0.7, 42.0, 3.3e3, 1.5e5])
    np.testing.assert_array_equal(cd_standard(re), [cd_standard(float(r)) for r in re])


# --- dispatch -------------------------------------------------------------

def test_drag_coefficient_dispatch():
    for re in (0.0, 0.5, 17.0, 2.5e3, 1e5):
        assert drag_coefficient(re, CURVE_STANDARD, 0.45) == cd_standard(re)
        assert drag_coefficient(re, CURVE_CONSTANT, 0.45) == 0.45
        assert drag_coefficient(re, CURVE_CONSTANT, 1.2) == 1.2
    assert (CURVE_STANDARD, CURVE_CONSTANT) == (0, 1)
    with pytest.raises(ValueError):
        drag_coefficient(1.0, 7, 0.45)


@jit(cache=False)
def _slice_drag(speeds, areas, curve, cd_const, rho, diameter, nu):
    """docs/engine.md, "Drag and wake" drag of one grain in a uniform stream, x only:
    the area-weighted speed sets Re, then sum_k |w_k| w_k dA_k."""
    a = 0.0
    s = 0.0
    for k in range(areas.size):
        a += areas[k]
        s += abs(speeds[k]) * areas[k]
    re = diameter * s / a / nu
    cd = drag_coefficient(re, curve, cd_const)
    f = 0.0
    for k in range(areas.size):
        f += abs(speeds[k]) * speeds[k] * areas[k]
    return 0.5 * rho * cd * f


def test_laws_compose_in_a_kernel():
    """Called from compiled code: a grain at rest in still water feels zero
    drag (no NaN); in a uniform stream the slices give the whole-sphere
    drag rho/2 C_D U^2 pi r^2; the sign follows the relative velocity."""
    d = 0.005
    r = d / 2
    areas, _ = slice_areas(10)
    areas = areas * r * r
    still = np.zeros(10)
    for curve in (CURVE_STANDARD, CURVE_CONSTANT):
        assert _slice_drag(still, areas, curve, 0.45, RHO_F, d, NU) == 0.0
    u = 0.3
    f = _slice_drag(np.full(10, u), areas, CURVE_STANDARD, 0.45, RHO_F, d, NU)
    assert f == pytest.approx(0.5 * RHO_F * cd_standard(u * d / NU) * u * u * np.pi * r * r,
                              rel=1e-13)
    assert _slice_drag(np.full(10, -u), areas, CURVE_STANDARD, 0.45, RHO_F, d, NU) == -f


# --- slices ---------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 7, 10, 64])
def test_slice_areas(n):
    areas, centres = slice_areas(n)
    assert areas.shape == centres.shape == (n,)
    assert np.sum(areas) == pytest.approx(np.pi, rel=1e-14)
    assert np.all(areas > 0.0)
    np.testing.assert_array_equal(areas, areas[::-1])  # symmetric, exactly
    np.testing.assert_allclose(centres, -centres[::-1], atol=1e-15)
    edges = np.linspace(-1.0, 1.0, n + 1)
    np.testing.assert_allclose(centres, 0.5 * (edges[:-1] + edges[1:]), atol=1e-15)
    assert np.all(np.diff(centres) > 0.0)  # bottom to top
    for k in range(n):
        ref, _ = quad(lambda z: 2.0 * np.sqrt(1.0 - z * z), edges[k], edges[k + 1],
                      epsabs=1e-14, epsrel=1e-12)
        assert areas[k] == pytest.approx(ref, rel=1e-10, abs=1e-13)


def test_slice_areas_ten():
    """The paper's ten slices: the middle two are the widest; the
    centres are at -0.9, -0.7, ..., 0.9."""
    areas, centres = slice_areas(10)
    np.testing.assert_allclose(centres, np.arange(-0.9, 1.0, 0.2), atol=1e-15)
    assert np.argmax(areas) in (4, 5)
    assert np.all(np.diff(areas[:5]) > 0.0)


@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_slice_areas_rejects_bad_counts(n):
    with pytest.raises(ValueError):
        slice_areas(n)


# --- terminal settling ----------------------------------------------------

def _balance(w, d, curve=CURVE_STANDARD, cd_const=0.45):
    """Drag over submerged weight at speed w."""
    cd = drag_coefficient(RHO_F * w * d / MU, curve, cd_const)
    drag = 0.5 * RHO_F * cd * w * w * np.pi * d * d / 4.0
    weight = (RHO_S - RHO_F) * G * np.pi * d**3 / 6.0
    return drag / weight


def test_terminal_velocity_stokes():
    """Stokes regime, w -> (rho_s - rho_f) g d^2 / (18 mu).

    10 um quartz (Re ~ 1e-3): within 0.5 %. 50 um quartz (Re = 0.11): the
    finite-Re drag is real and makes it settle slower than Stokes; Oseen's
    correction 3 Re / 16 alone is 2 %, and Clift-Gauvin, which lies 1.3 %
    above the CGW curve at Re = 0.1, gives 3.2 %: accept 1-4 % below.
    """
    for d, lo, hi in ((10e-6, 0.995, 1.0), (50e-6, 0.96, 0.99)):
        w_stokes = (RHO_S - RHO_F) * G * d * d / (18.0 * MU)
        w = terminal_velocity(d, RHO_S, RHO_F, MU, G)
        assert lo < w / w_stokes < hi, (d, w / w_stokes)
        assert _balance(w, d) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("d, cd", [(0.005, 0.45), (0.02, 0.4), (1e-4, 1.0)])
def test_terminal_velocity_constant_curve(d, cd):
    """Newton's law with a constant C_D: w = sqrt(4 (s-1) g d / (3 C_D))."""
    w = terminal_velocity(d, RHO_S, RHO_F, MU, G, curve=CURVE_CONSTANT, cd_const=cd)
    assert w == pytest.approx(np.sqrt(4.0 * R_SUB * G * d / (3.0 * cd)), rel=1e-10)


def test_terminal_velocity_5mm_against_ferguson_church():
    """A 5 mm quartz sphere in water (Re ~ 2600), against Ferguson & Church
    (2004) with the smooth-sphere constants C1 = 18, C2 = 0.4.

    Tolerance 10 %: at this Re the standard curve's C_D (~0.40) is close to
    F&C's constant C2 = 0.4 and the viscous term C1 nu adds ~2 %; the rest
    allows for F&C being an empirical two-asymptote blend, which is off by
    far more in the transition (~17 % at D = 0.5-1 mm, Re 40-150), so the
    comparison is made only in the Newton regime. (Measured: +3.6 %.)
    """
    d = 0.005
    fc = R_SUB * G * d * d / (18.0 * NU + np.sqrt(0.75 * 0.4 * R_SUB * G * d**3))
    w = terminal_velocity(d, RHO_S, RHO_F, MU, G)
    assert w == pytest.approx(fc, rel=0.10)
    assert 1e3 < w * d / NU < 1e4
    assert _balance(w, d) == pytest.approx(1.0, rel=1e-12)


def test_terminal_velocity_edge_cases():
    assert terminal_velocity(0.005, RHO_F, RHO_F, MU, G) == 0.0
    d = np.logspace(-6, -1, 11)
    w = np.array([terminal_velocity(x, RHO_S, RHO_F, MU, G) for x in d])
    assert np.all(np.diff(w) > 0.0)  # bigger grains fall faster
    bad = [
        dict(diameter=0.0), dict(diameter=-1e-3), dict(rho_f=0.0), dict(mu=0.0),
        dict(g=0.0), dict(rho_s=900.0), dict(curve=9),
        dict(curve=CURVE_CONSTANT, cd_const=0.0),
    ]
    base = dict(diameter=0.005, rho_s=RHO_S, rho_f=RHO_F, mu=MU, g=G)
    for b in bad:
        with pytest.raises(ValueError):
            terminal_velocity(**{**base, **b})
