"""Drag on a sphere: the drag-coefficient law, the frontal slices, settling.

Pointwise laws only: arrays or scalars in, numbers out, no state. The engine
assembles the drag vector of docs/engine.md, "Drag and wake" from them,

    F_D = rho_f / 2 * C_D(Re) * sum_k |w_k| w_k dA_k,     Re = D |w| / nu,

where ``w_k`` is the fluid velocity relative to the grain at the centre of
horizontal slice ``k`` and ``dA_k`` its frontal area (:func:`slice_areas`
scaled by ``r**2``), and ``|w|`` is the area-weighted relative speed (one
C_D per grain).

Drag curves (the ``curve`` code of :func:`drag_coefficient`):

* ``CURVE_STANDARD`` (0): the standard drag curve of a smooth rigid sphere,
  the Clift & Gauvin (1971) correlation, :func:`cd_standard`;
* ``CURVE_CONSTANT`` (1): a constant ``cd_const`` (Newton's law).

Units are SI throughout: m, s, kg; C_D and Re are dimensionless.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from bedsim.core.jit import jit

CURVE_STANDARD = 0
"""Curve code: the Clift & Gauvin (1971) standard sphere drag curve."""

CURVE_CONSTANT = 1
"""Curve code: a constant drag coefficient."""

RE_MIN = 1e-12
"""Reynolds numbers at or below this are evaluated at ``RE_MIN`` (see
:func:`cd_standard`)."""


@jit
def cd_standard(re):
    r"""Drag coefficient of a smooth rigid sphere, the standard drag curve.

    Clift & Gauvin (1971), as given by Clift, Grace & Weber (1978, ch. 5):

    .. math::

        C_D = \frac{24}{Re}\left(1 + 0.15\,Re^{0.687}\right)
              + \frac{0.42}{1 + 42500\,Re^{-1.16}}

    with ``Re = rho_f |w| D / mu`` the particle Reynolds number. The first
    term is the Schiller & Naumann (1933) drag, exact Stokes drag ``24/Re``
    as ``Re -> 0``; the second brings in the Newton plateau (C_D ~ 0.4-0.5).
    Valid for a smooth sphere below the drag crisis, ``Re`` up to about
    ``2e5`` (the range usually quoted for it). Above it the formula
    stays smooth and finite (C_D ~ 0.48) but the real drag falls to ~0.1 at
    Re ~ 3e5-4e5, which is not modelled.

    Rest: at ``Re <= RE_MIN`` (1e-12, including ``Re = 0`` and any negative
    input) the curve is evaluated at ``RE_MIN`` and returns the large finite
    value ``C_D(RE_MIN) ~ 2.4e13``, never ``inf``. The caller multiplies C_D
    by ``|w|^2`` (or ``|w_k| w_k``), so the drag of a grain at rest in still
    water is exactly 0; below ``RE_MIN`` the force goes to zero
    quadratically instead of linearly (Stokes), which is immaterial
    (``|w| < 1e-15`` m/s for a millimetre grain in water). NaN propagates.

    Parameters
    ----------
    re : float or ndarray of float
        Particle Reynolds number [-].

    Returns
    -------
    float or ndarray of float
        C_D [-], the shape of ``re``.

    References
    ----------
    Clift, R. & Gauvin, W.H. (1971) Motion of entrained particles in gas
    streams. Can. J. Chem. Eng. 49, 439-448.
    Clift, R., Grace, J.R. & Weber, M.E. (1978) Bubbles, Drops, and
    Particles. Academic Press, New York, chapter 5.
    """
    r = np.maximum(re, RE_MIN)
    return 24.0 / r * (1.0 + 0.15 * r**0.687) + 0.42 / (1.0 + 42500.0 * r**-1.16)


@jit
def drag_coefficient(re, curve, cd_const):
    """C_D of the selected drag curve at one Reynolds number.

    Parameters
    ----------
    re : float
        Particle Reynolds number [-] (``>= 0``; see :func:`cd_standard` for 0).
    curve : int
        ``CURVE_STANDARD`` (0): :func:`cd_standard`;
        ``CURVE_CONSTANT`` (1): ``cd_const`` whatever ``re``.
    cd_const : float
        The constant drag coefficient [-] (used by ``CURVE_CONSTANT`` only).

    Returns
    -------
    float
        C_D [-].

    Raises
    ------
    ValueError
        For an unknown curve code.
    """
    if curve == CURVE_STANDARD:
        return cd_standard(re)
    if curve == CURVE_CONSTANT:
        return cd_const
    raise ValueError("unknown drag curve code")


def slice_areas(n):
    r"""Frontal areas of ``n`` equal-height horizontal slices of a unit circle.

    The sphere seen from upstream is a disc of radius 1 (in units of the
    radius). Slice ``k`` (``k = 0`` at the bottom) spans
    ``z_k <= z <= z_{k+1}``, ``z_k = -1 + 2k/n``, and has area

    .. math::

        A_k = \int_{z_k}^{z_{k+1}} 2\sqrt{1 - z^2}\,dz = F(z_{k+1}) - F(z_k),
        \qquad F(z) = z\sqrt{1 - z^2} + \arcsin z ,

    so that ``sum_k A_k = F(1) - F(-1) = pi``. The slice centre is the
    midpoint ``(z_k + z_{k+1}) / 2``. The areas are symmetrised
    (``A_k = A_{n-1-k}`` exactly).

    The engine scales the areas by ``r**2`` [m^2] and the centre heights by
    ``r`` [m] (offsets from the grain centre). The paper uses ``n = 10``.

    Parameters
    ----------
    n : int
        Number of slices, ``>= 1``.

    Returns
    -------
    areas : ndarray of float, shape (n,)
        Slice areas of the unit disc, bottom to top [-].
    centres : ndarray of float, shape (n,)
        Slice-centre heights relative to the disc centre, bottom to top [-].
    """
    if int(n) != n or n < 1:
        raise ValueError(f"slice count must be a positive integer, got {n!r}")
    n = int(n)
    z = np.linspace(-1.0, 1.0, n + 1)
    f = z * np.sqrt(np.clip(1.0 - z * z, 0.0, None)) + np.arcsin(np.clip(z, -1.0, 1.0))
    areas = np.diff(f)
    areas = 0.5 * (areas + areas[::-1])
    centres = 0.5 * (z[:-1] + z[1:])
    return areas, centres


def terminal_velocity(diameter, rho_s, rho_f, mu, g, curve=CURVE_STANDARD, cd_const=0.45):
    r"""Terminal settling speed of a sphere in still fluid [m/s].

    The speed ``w`` at which drag balances the submerged weight,

    .. math::

        \frac{\rho_f}{2} C_D(Re)\, w^2 \frac{\pi d^2}{4}
            = (\rho_s - \rho_f)\, g\, \frac{\pi d^3}{6},
        \qquad Re = \frac{\rho_f w d}{\mu},

    i.e. ``C_D(Re) w^2 = 4 (s - 1) g d / 3`` with ``s = rho_s / rho_f``,
    solved with Brent's method (``scipy.optimize.brentq``) to a relative
    tolerance of ``4 eps``. Limits: Stokes, ``C_D = 24/Re``, gives
    ``w = (rho_s - rho_f) g d^2 / (18 mu)``; a constant ``C_D`` gives
    ``w = sqrt(4 (s - 1) g d / (3 C_D))``. No added mass or wall effects:
    this is the steady state only.

    Parameters
    ----------
    diameter : float
        Sphere diameter d [m], ``> 0``.
    rho_s, rho_f : float
        Grain and fluid densities [kg/m^3], ``rho_s >= rho_f > 0``.
    mu : float
        Dynamic viscosity of the fluid [Pa s], ``> 0``.
    g : float
        Gravitational acceleration [m/s^2], ``> 0``.
    curve : int, optional
        Drag curve code (:func:`drag_coefficient`), default ``CURVE_STANDARD``.
    cd_const : float, optional
        C_D of ``CURVE_CONSTANT`` [-], ``> 0``.

    Returns
    -------
    float
        Settling speed ``w >= 0`` [m/s] (0 for a neutrally buoyant grain).

    Raises
    ------
    ValueError
        For non-positive diameter, fluid density, viscosity, gravity or
        ``cd_const``, an unknown curve, or a grain lighter than the fluid.
    """
    diameter, rho_s, rho_f, mu, g, cd_const = map(float, (diameter, rho_s, rho_f, mu, g, cd_const))
    curve = int(curve)
    for name, value in (("diameter", diameter), ("rho_f", rho_f), ("mu", mu), ("g", g)):
        if not value > 0.0:
            raise ValueError(f"{name} must be positive, got {value!r}")
    if curve not in (CURVE_STANDARD, CURVE_CONSTANT):
        raise ValueError(f"unknown drag curve code {curve!r}")
    if curve == CURVE_CONSTANT and not cd_const > 0.0:
        raise ValueError(f"cd_const must be positive, got {cd_const!r}")
    if not rho_s >= rho_f:
        raise ValueError(f"grain lighter than the fluid (rho_s={rho_s!r} < rho_f={rho_f!r})")
    if rho_s == rho_f:
        return 0.0

    # C_D w^2 = target; residual scaled by target, so it is O(1).
    target = 4.0 / 3.0 * (rho_s - rho_f) / rho_f * g * diameter
    re_per_w = rho_f * diameter / mu

    def residual(w):
        return drag_coefficient(re_per_w * w, curve, cd_const) * w * w / target - 1.0

    # start from the smaller of the Stokes and Newton (C_D = 0.4) speeds and
    # widen the bracket by factors of 2 until the residual changes sign
    w_stokes = (rho_s - rho_f) * g * diameter**2 / (18.0 * mu)
    guess = min(w_stokes, np.sqrt(target / 0.4))
    lo = hi = guess
    r_lo = r_hi = residual(guess)
    if r_hi == 0.0:
        return float(guess)
    for _ in range(2000):
        if r_hi > 0.0:
            break
        hi *= 2.0
        r_hi = residual(hi)
    for _ in range(2000):
        if r_lo < 0.0:
            break
        lo *= 0.5
        r_lo = residual(lo)
    if not (r_lo < 0.0 < r_hi):  # pragma: no cover - defensive
        raise RuntimeError("could not bracket the terminal velocity")
    return float(brentq(residual, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500))
