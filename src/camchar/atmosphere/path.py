"""Transmittance along horizontal and slant paths, spectral and band-integrated.

The optical depth is the extinction coefficient integrated along a straight path (flat
Earth: over the few kilometres a marker is seen, curvature changes altitude by < 1 m/km^2/13),
by Gauss-Legendre quadrature in altitude.

References
----------
- Beer-Lambert-Bouguer law: T = exp(-tau), tau = integral of beta_ext ds.
- Elterman (1968), AFCRL-68-0153 (the coefficients; see :mod:`camchar.atmosphere.elterman`).

Examples
--------
>>> t = transmittance(660.0, 300.0, 1.0)
>>> round(t.transmittance, 4)
0.9801
>>> round(transmittance(660.0, 1e-6, 1.0).transmittance, 9)
1.0
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from camchar.atmosphere.elterman import EXTINCTION_METHODS, extinction
from camchar.errors import InputError
from camchar.registry import method_name

__all__ = ["PathTransmittance", "optical_depth", "transmittance", "band_transmittance"]

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)


def _path(range_m, altitude_km, slant_to_km):
    r = float(range_m)
    if not np.isfinite(r) or r < 0:
        raise InputError(f"range must be a non-negative number of metres, got {range_m}")
    h0 = float(altitude_km)
    h1 = h0 if slant_to_km is None else float(slant_to_km)
    if abs(h1 - h0) * 1000.0 > r * (1 + 1e-12):
        raise InputError(
            f"a {r:g} m path cannot climb from {h0:g} km to {h1:g} km (height change {abs(h1 - h0) * 1000:g} m)")
    return r, h0, h1


def optical_depth(wavelength_nm, range_m, altitude_km, slant_to_km=None, **kwargs):
    """Optical depth along a straight path.

    Parameters
    ----------
    wavelength_nm : array_like
        One wavelength or ``(W,)`` wavelengths.
    range_m : float
        Path length (slant range), metres, >= 0.
    altitude_km : float
        Altitude of one end (the observer).
    slant_to_km : float, optional
        Altitude of the other end; ``None`` for a horizontal path.
    **kwargs
        Passed to :func:`~camchar.atmosphere.elterman.extinction` (``method``,
        ``visibility_km``, ``extrapolate``).

    Returns
    -------
    tau : ndarray, shape of ``wavelength_nm``

    References
    ----------
    Beer-Lambert-Bouguer law.

    Examples
    --------
    >>> round(float(optical_depth(550.0, 1000.0, 0.0)), 3)
    0.17
    """
    r, h0, h1 = _path(range_m, altitude_km, slant_to_km)
    w = np.asarray(wavelength_nm, dtype=float)
    if h0 == h1:
        return extinction(w, h0, **kwargs).total_km * r / 1000.0
    s = 0.5 * (_NODES + 1.0)  # fraction along the path
    h = h0 + (h1 - h0) * s
    beta = extinction(w[..., None], h, **kwargs).total_km
    return np.sum(beta * 0.5 * _WEIGHTS, axis=-1) * r / 1000.0


@dataclass
class PathTransmittance:
    """Transmittance of one path at one or many wavelengths."""

    wavelength_nm: object
    range_m: float
    altitude_km: float
    slant_to_km: float | None
    optical_depth: object
    transmittance: object
    method: str
    visibility_km: float | None

    def to_dict(self) -> dict:
        return asdict(self)


def transmittance(wavelength_nm, range_m, altitude_km, slant_to_km=None, method="Elterman 1968",
                  visibility_km=None, extrapolate=False) -> PathTransmittance:
    """Direct transmittance ``exp(-tau)`` along a horizontal or slant path.

    References
    ----------
    Beer-Lambert-Bouguer law; Elterman (1968).

    Examples
    --------
    >>> round(transmittance(660.0, 300.0, 1.0, visibility_km=5.0).transmittance, 3)
    0.914
    """
    method = method_name(EXTINCTION_METHODS, method, "extinction method")
    tau = optical_depth(wavelength_nm, range_m, altitude_km, slant_to_km, method=method,
                        visibility_km=visibility_km, extrapolate=extrapolate)
    tau = np.asarray(tau, dtype=float)
    t = np.exp(-tau)
    conv = (lambda v: float(v)) if tau.ndim == 0 else (lambda v: v)
    w = np.asarray(wavelength_nm, dtype=float)
    return PathTransmittance(conv(w), float(range_m), float(altitude_km),
                             None if slant_to_km is None else float(slant_to_km),
                             conv(tau), conv(t), method, visibility_km)


def band_transmittance(wavelength_nm, source, response, range_m, altitude_km, slant_to_km=None, **kwargs) -> float:
    """Band-integrated transmittance of a source spectrum seen through a detector response.

    ``T_band = sum(S R T) / sum(S R)`` on a common wavelength grid.

    Parameters
    ----------
    wavelength_nm : (W,) array_like
        Grid (nm), uniform or not (trapezoidal weights).
    source : (W,) array_like
        Source spectral radiant intensity (any scale).
    response : (W,) array_like
        Detector relative spectral response (V(lambda) for a luminous quantity).

    References
    ----------
    Beer-Lambert-Bouguer law applied per wavelength.

    Examples
    --------
    >>> w = np.arange(600.0, 721.0, 1.0)
    >>> s = np.exp(-((w - 660) / 10) ** 2)
    >>> round(band_transmittance(w, s, np.ones_like(w), 300.0, 1.0), 4)
    0.9801
    """
    w = np.asarray(wavelength_nm, dtype=float)
    s = np.asarray(source, dtype=float)
    r = np.asarray(response, dtype=float)
    if w.ndim != 1 or s.shape != w.shape or r.shape != w.shape:
        raise InputError("wavelength, source and response must be 1-D arrays of one length")
    weight = s * r
    if not np.any(weight > 0):
        raise InputError("the source and the response do not overlap")
    t = transmittance(w, range_m, altitude_km, slant_to_km, **kwargs).transmittance
    return float(np.trapezoid(weight * t, w) / np.trapezoid(weight, w))
