"""Rayleigh (molecular) scattering by dry air at any wavelength and altitude.

The coefficient is the Bodhaine et al. (1999) cross-section (their eq. 29, 360 ppm CO2) times
the U.S. Standard Atmosphere 1976 number density.

References
----------
- Bodhaine, B. A., Wood, N. B., Dutton, E. G. and Slusser, J. R. (1999). On Rayleigh optical
  depth calculations. J. Atmos. Oceanic Technol. 16, 1854-1861.
- Bucholtz, A. (1995). Rayleigh-scattering calculations for the terrestrial atmosphere.
  Applied Optics 34(15), 2765-2773.
- Elterman, L. (1968). AFCRL-68-0153 (sea-level value 1.162e-2 km^-1 at 550 nm).

Examples
--------
>>> round(float(rayleigh_coefficient_km(550.0, 0.0)), 5)
0.01149
"""

from __future__ import annotations

import numpy as np

from camchar.atmosphere.standard1976 import number_density_1976_m3
from camchar.errors import InputError

__all__ = ["rayleigh_cross_section_Bodhaine1999", "rayleigh_coefficient_km"]


def rayleigh_cross_section_Bodhaine1999(wavelength_nm):
    """Rayleigh scattering cross-section of dry air (cm^2 per molecule), 360 ppm CO2.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelength in vacuum-ish nm (the fit covers 250-4000 nm... it is smooth beyond).

    Returns
    -------
    sigma_cm2 : ndarray

    References
    ----------
    Bodhaine et al. (1999), eq. 29.

    Examples
    --------
    >>> f"{float(rayleigh_cross_section_Bodhaine1999(550.0)):.4e}"
    '4.5105e-27'
    """
    lam = np.asarray(wavelength_nm, dtype=float) / 1000.0
    if np.any(lam <= 0):
        raise InputError("wavelength must be positive")
    l2 = lam * lam
    num = 1.0455996 - 341.29061 / l2 - 0.90230850 * l2
    den = 1.0 + 0.0027059889 / l2 - 85.968563 * l2
    return num / den * 1e-28


def rayleigh_coefficient_km(wavelength_nm, altitude_km):
    """Rayleigh extinction coefficient (km^-1) at wavelength and altitude (Bodhaine et al. 1999).

    Parameters
    ----------
    wavelength_nm, altitude_km : array_like
        Broadcast together; altitude 0-86 km (US Standard Atmosphere 1976).

    Returns
    -------
    beta_km : ndarray

    References
    ----------
    Bodhaine et al. (1999); U.S. Standard Atmosphere 1976.

    Examples
    --------
    >>> r = rayleigh_coefficient_km([450.0, 650.0], 5.0)
    >>> [round(float(v), 5) for v in r]
    [0.01573, 0.0035]
    """
    sigma = rayleigh_cross_section_Bodhaine1999(wavelength_nm)
    n_cm3 = number_density_1976_m3(altitude_km) * 1e-6
    return sigma * n_cm3 * 1e5
