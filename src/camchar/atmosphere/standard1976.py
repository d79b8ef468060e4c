"""U.S. Standard Atmosphere 1976 below 86 km: temperature, pressure, number density.

Computed from the standard's defining layers (``data/ussa1976_layers.csv``): piecewise-linear
molecular-scale temperature in geopotential height, hydrostatic pressure.

References
----------
- NOAA, NASA, USAF (1976). U.S. Standard Atmosphere, 1976. U.S. Government Printing Office,
  Washington DC. Eqs. 18 (geopotential height), 23 (temperature), 33a/33b (pressure), 42
  (number density).

Examples
--------
>>> t, p, n = standard_atmosphere_1976(11.0)
>>> round(float(t), 2), round(float(p)), f"{float(n):.4e}"
(216.77, 22700, '7.5848e+24')
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from camchar.atmosphere._data import numeric_table
from camchar.errors import InputError

__all__ = ["standard_atmosphere_1976", "number_density_1976_m3"]

G0 = 9.80665
M0 = 28.9644  # kg/kmol
R_STAR = 8.31432e3  # J/(kmol K)
R0_KM = 6356.766
K_BOLTZMANN = 1.380622e-23
T0, P0 = 288.15, 101325.0


@lru_cache(maxsize=1)
def _layers():
    _, a = numeric_table("ussa1976_layers.csv")
    hb, lapse = a[:, 0], a[:-1, 1]
    tb, pb = [T0], [P0]
    for i in range(len(lapse)):
        dh = hb[i + 1] - hb[i]
        t1 = tb[i] + lapse[i] * dh
        if lapse[i] == 0:
            p1 = pb[i] * np.exp(-G0 * M0 * dh * 1e3 / (R_STAR * tb[i]))
        else:
            p1 = pb[i] * (tb[i] / t1) ** (G0 * M0 / (R_STAR * lapse[i] * 1e-3))
        tb.append(t1)
        pb.append(p1)
    return hb, lapse, np.array(tb), np.array(pb)


def standard_atmosphere_1976(altitude_km):
    """Temperature (K), pressure (Pa) and number density (m^-3) at geometric altitude.

    Parameters
    ----------
    altitude_km : array_like
        Geometric altitude, 0 to 86 km (-5 km allowed, the standard's lower limit).

    Returns
    -------
    temperature_K, pressure_Pa, number_density_m3 : ndarray
        Same shape as ``altitude_km``.

    References
    ----------
    NOAA/NASA/USAF (1976), U.S. Standard Atmosphere 1976, eqs. 18, 23, 33a, 33b.

    Examples
    --------
    >>> [round(float(v), 2) for v in standard_atmosphere_1976(0.0)[:2]]
    [288.15, 101325.0]
    """
    z = np.asarray(altitude_km, dtype=float)
    if np.any(z < -5) or np.any(z > 86):
        raise InputError(f"US Standard Atmosphere 1976 here covers -5 to 86 km, got {z.min()}..{z.max()} km")
    hb, lapse, tb, pb = _layers()
    h = R0_KM * z / (R0_KM + z)
    i = np.clip(np.searchsorted(hb, h, side="right") - 1, 0, len(lapse) - 1)
    lam = lapse[i]
    t = tb[i] + lam * (h - hb[i])
    iso = lam == 0
    safe = np.where(iso, 1.0, lam)
    p = np.where(
        iso,
        pb[i] * np.exp(-G0 * M0 * (h - hb[i]) * 1e3 / (R_STAR * tb[i])),
        pb[i] * (tb[i] / t) ** (G0 * M0 / (R_STAR * safe * 1e-3)),
    )
    n = p / (K_BOLTZMANN * t)
    return t, p, n


def number_density_1976_m3(altitude_km):
    """Air number density (m^-3) of the 1976 standard atmosphere (see :func:`standard_atmosphere_1976`).

    Examples
    --------
    >>> f"{float(number_density_1976_m3(0.0)):.4e}"
    '2.5470e+25'
    """
    return standard_atmosphere_1976(altitude_km)[2]
