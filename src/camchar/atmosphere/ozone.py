"""Ozone absorption: cross-sections (Chappuis and Huggins bands) and the standard ozone profile.

References
----------
- Serdyuchenko, A., Gorshelev, V., Weber, M., Chehade, W. and Burrows, J. P. (2014). High
  spectral resolution ozone absorption cross-sections, Part 2. Atmos. Meas. Tech. 7, 625-636
  (data released 2011; 233 K, 10 nm bin means).
- Bird, R. E. and Riordan, C. (1986). J. Climate Appl. Meteor. 25, 87-97 (SPECTRL2 ozone
  coefficients after Vigroux 1953).
- Anderson, G. P. et al. (1986). AFGL Atmospheric Constituent Profiles (0-120 km).
  AFGL-TR-86-0110 (U.S. Standard ozone profile).

Examples
--------
>>> f"{float(ozone_cross_section_cm2(600.0)):.3e}"
'4.860e-21'
>>> round(float(ozone_column_DU()), 0)
343.0
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from camchar.atmosphere._data import numeric_table, read_table
from camchar.errors import InputError

__all__ = ["ozone_cross_section_cm2", "ozone_number_density_cm3", "ozone_column_DU"]

LOSCHMIDT_CM3 = 2.687e19  # molecules per cm^3 at 0 degC, 1 atm: one atm-cm of ozone per cm


@lru_cache(maxsize=1)
def _sigma_table():
    _, rows = read_table("ozone_cross_section.csv")
    w = np.array([float(r[0]) for r in rows])
    s = np.array([float(r[1]) for r in rows])
    return w, s


def ozone_cross_section_cm2(wavelength_nm):
    """Ozone absorption cross-section (cm^2), 300-4000 nm; zero beyond 835 nm.

    Linear interpolation between tabulated points (log interpolation fails at the zeros of
    the band edges). Below 300 nm (Hartley band) raises: no tabulated source here.

    References
    ----------
    Serdyuchenko et al. (2014) 233 K; Bird and Riordan (1986) / Vigroux (1953).

    Examples
    --------
    >>> f"{float(ozone_cross_section_cm2(1060.0)):.1f}"
    '0.0'
    """
    w = np.asarray(wavelength_nm, dtype=float)
    tw, ts = _sigma_table()
    if np.any(w < tw[0]):
        raise InputError(f"no ozone cross-section below {tw[0]:g} nm in camchar's data")
    return np.interp(w, tw, ts, right=0.0)


@lru_cache(maxsize=1)
def _profile():
    _, a = numeric_table("afgl1986_us_standard_ozone.csv")
    return a[:, 0], a[:, 1] * a[:, 2] * 1e-6


def ozone_number_density_cm3(altitude_km):
    """Ozone number density (cm^-3) of the U.S. Standard profile, 0-50 km (log-linear interpolation).

    References
    ----------
    Anderson et al. (1986), AFGL-TR-86-0110, Table 1f.

    Examples
    --------
    >>> f"{float(ozone_number_density_cm3(0.0)):.3e}"
    '6.778e+11'
    """
    z = np.asarray(altitude_km, dtype=float)
    zz, n = _profile()
    if np.any(z < zz[0]) or np.any(z > zz[-1]):
        raise InputError(f"ozone profile covers {zz[0]:g}-{zz[-1]:g} km, got {z.min():g}..{z.max():g} km")
    return np.exp(np.interp(z, zz, np.log(n)))


def ozone_column_DU(top_km: float = 50.0) -> float:
    """Ozone column from the ground to ``top_km`` in Dobson units (1 DU = 2.687e16 cm^-2).

    Examples
    --------
    >>> round(ozone_column_DU(10.0), 1)
    25.1
    """
    z = np.linspace(0.0, top_km, 2001)
    return float(np.trapezoid(ozone_number_density_cm3(z), z * 1e5) / 2.687e16)
