"""Empirical bedload transport laws and the flume data they were fitted to.

Every law here is an excess-shear power law in the Shields stress tau* (the
paper's Eq. 53) giving the dimensionless transport rate
phi = q_s / ((rho_s/rho - 1) g D^3)^(1/2) (Eq. 52):

    phi = a (tau* - tau*_c)^1.5   for tau* > tau*_c,   phi = 0 otherwise.

=====================================  ======  ==========
law                                     a       tau*_c
=====================================  ======  ==========
Fernandez-Luque & van Beek (1976)       5.7     parameter (default 0.06)
Meyer-Peter & Mueller (1948)            8       0.047
Wong & Parker (2006)                    3.97    0.0495
=====================================  ======  ==========

References
----------
Fernandez-Luque, R. and van Beek, R. (1976). Erosion and transport of bed-load
sediment. Journal of Hydraulic Research 14, 127-144.
Meyer-Peter, E. and Mueller, R. (1948). Formulas for bed-load transport.
Proc. 2nd Meeting IAHR, Stockholm, 39-64.
Wong, M. and Parker, G. (2006). Reanalysis and correction of bed-load relation
of Meyer-Peter and Mueller using their own database. Journal of Hydraulic
Engineering 132, 1159-1168.

:func:`load_mpm_1948` returns the 105 flume runs of Meyer-Peter & Mueller
(1948) as recompiled by Recking (2010), shipped in ``bedsim/analysis/data`` (see the
README there for the source).
"""

from __future__ import annotations

import csv
from importlib import resources

import numpy as np

MPM_1948_FILE = "meyer_peter_muller_1948.csv"
_TAU_COLUMN = "Shields stress"
_PHI_COLUMN = "dimensionless bedload flux per unit width"


def excess_shear_law(tau_star, coefficient, tau_c, exponent=1.5):
    """phi = coefficient * (tau* - tau*_c)^exponent above threshold, 0 below.

    Parameters
    ----------
    tau_star : array_like
        Shields stress tau* [1] (Eq. 53).
    coefficient : float
        The law's prefactor [1].
    tau_c : float
        Critical Shields stress tau*_c [1].
    exponent : float
        Power of the excess shear [1].

    Returns
    -------
    numpy.ndarray or float
        phi [1] (Eq. 52), the shape of ``tau_star``; NaN where tau* is NaN.
    """
    tau = np.asarray(tau_star, dtype=float)
    # Clip the excess at 0 so that tau* <= tau*_c gives exactly 0 (a negative
    # base to a fractional power would be NaN); NaN stays NaN through maximum.
    excess = np.maximum(tau - tau_c, 0.0)
    phi = coefficient * excess**exponent
    return phi if phi.ndim else float(phi)


def fernandez_luque_van_beek(tau_star, tau_c=0.06):
    """Fernandez-Luque & van Beek (1976): phi = 5.7 (tau* - tau*_c)^1.5.

    Parameters
    ----------
    tau_star : array_like
        Shields stress [1].
    tau_c : float
        Critical Shields stress [1]; 0.06 by default. The law is usually
        quoted with the threshold as a free parameter, so any may be passed.

    Returns
    -------
    numpy.ndarray or float
        phi [1], 0 where tau* <= tau*_c.
    """
    return excess_shear_law(tau_star, 5.7, tau_c)


def meyer_peter_mueller(tau_star):
    """Meyer-Peter & Mueller (1948): phi = 8 (tau* - 0.047)^1.5.

    Parameters
    ----------
    tau_star : array_like
        Shields stress [1].

    Returns
    -------
    numpy.ndarray or float
        phi [1], 0 where tau* <= 0.047.
    """
    return excess_shear_law(tau_star, 8.0, 0.047)


def wong_parker(tau_star):
    """Wong & Parker (2006) correction of Meyer-Peter & Mueller:
    phi = 3.97 (tau* - 0.0495)^1.5.

    Parameters
    ----------
    tau_star : array_like
        Shields stress [1].

    Returns
    -------
    numpy.ndarray or float
        phi [1], 0 where tau* <= 0.0495.
    """
    return excess_shear_law(tau_star, 3.97, 0.0495)


def load_mpm_1948():
    """The 105 flume runs of Meyer-Peter & Mueller (1948) (Recking 2010).

    Returns
    -------
    tau_star : numpy.ndarray, shape (105,)
        Shields stress [1] (Eq. 53).
    phi : numpy.ndarray, shape (105,)
        Dimensionless bedload flux per unit width [1] (Eq. 52).
    """
    text = (resources.files("bedsim.analysis").joinpath("data", MPM_1948_FILE)
            .read_text(encoding="utf-8"))
    rows = list(csv.DictReader(text.splitlines()))
    tau = np.array([float(r[_TAU_COLUMN]) for r in rows])
    phi = np.array([float(r[_PHI_COLUMN]) for r in rows])
    return tau, phi
