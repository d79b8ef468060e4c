"""Elterman (1968) clear standard atmosphere: tables, rebuilt components, interpolation, extinction.

Elterman's *total* attenuation coefficient (22 wavelengths 270-4000 nm x 0-50 km) is the
authority. Its three parts are rebuilt from independent sources and shipped as data files:

* Rayleigh: Bodhaine et al. (1999) cross-section x U.S. Standard Atmosphere 1976 density;
* aerosol: Elterman's aerosol profile (340 nm, from TUV), the same shape at every
  wavelength, scaled per wavelength by one least-squares factor against
  ``total - Rayleigh - ozone``;
* ozone: Serdyuchenko (2011, 233 K) / Vigroux (SPCTRL2) cross-sections x the AFGL 1986
  U.S. Standard ozone profile; at 270 and 280 nm (Hartley band, no tabulated cross-section
  in camchar's data) one cross-section per wavelength is fitted to the totals.

``tests/atmosphere/test_elterman.py`` shows how closely the parts sum to Elterman's totals and
where they do not (ozone-dominated levels: Hartley/Huggins UV and the Chappuis band above
~20 km, where Elterman's own ozone profile differs from the 1986 standard one).

Regenerate the component files with ``python -m camchar.atmosphere.elterman``.

References
----------
- Elterman, L. (1968). UV, Visible, and IR Attenuation for Altitudes to 50 km. AFCRL-68-0153.
- Bodhaine, B. A. et al. (1999). J. Atmos. Oceanic Technol. 16, 1854-1861.
- Anderson, G. P. et al. (1986). AFGL-TR-86-0110.
- Serdyuchenko, A. et al. (2014). Atmos. Meas. Tech. 7, 625-636.
- Koschmieder, H. (1924). Theorie der horizontalen Sichtweite. Beitr. Phys. freien Atmos. 12
  (meteorological optical range V = 3.912 / beta_ext at 550 nm).
- Kneizys, F. X. et al. (1983). Atmospheric transmittance/radiance: computer code LOWTRAN 6.
  AFGL-TR-83-0187 (visibility sets the 0-2 km boundary-layer aerosol).

Examples
--------
>>> e = extinction(550.0, 0.0)
>>> round(e.total_km, 3), round(e.rayleigh_km, 4)
(0.17, 0.0115)
>>> round(extinction(550.0, 0.0, visibility_km=10.0).total_km, 4)
0.3912
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import lru_cache

import numpy as np

from camchar.atmosphere._data import numeric_table, provenance
from camchar.atmosphere.ozone import ozone_cross_section_cm2, ozone_number_density_cm3
from camchar.atmosphere.rayleigh import rayleigh_coefficient_km
from camchar.errors import InputError
from camchar.registry import method_name

__all__ = [
    "Extinction", "extinction", "elterman_total", "elterman_components", "rebuild_components",
    "aerosol_visibility_factor", "EXTINCTION_METHODS", "KOSCHMIEDER", "ELTERMAN_VISIBILITY_KM",
]

KOSCHMIEDER = 3.912  # -ln(0.02): 2 % contrast threshold
_COMPONENTS = ("rayleigh", "aerosol", "ozone")


@lru_cache(maxsize=1)
def elterman_total():
    """Elterman's total extinction: ``(wavelengths_nm (22,), altitudes_km (51,), total (51, 22))`` km^-1.

    References
    ----------
    Elterman (1968), AFCRL-68-0153.

    Examples
    --------
    >>> w, h, t = elterman_total()
    >>> t.shape, float(t[5, list(w).index(450)])
    ((51, 22), 0.0216)
    """
    cols, a = numeric_table("elterman1968_total_extinction.csv")
    return np.array([float(c) for c in cols[1:]]), a[:, 0], a[:, 1:]


@lru_cache(maxsize=1)
def _aerosol_shape():
    _, a = numeric_table("elterman1968_aerosol_profile_340nm.csv")
    return a[:, 0], a[:, 1] / a[0, 1]


def rebuild_components() -> dict[str, np.ndarray]:
    """Rebuild Rayleigh, aerosol and ozone parts on Elterman's grid from the source data.

    Returns
    -------
    dict with ``wavelength_nm (22,)``, ``altitude_km (51,)``, ``rayleigh``, ``aerosol``,
    ``ozone``, ``total`` (Elterman's), each ``(51, 22)`` km^-1, and per wavelength
    ``aerosol_ground_km`` (fitted aerosol at 0 km), ``ozone_sigma_cm2`` and
    ``ozone_sigma_fitted`` (bool).

    References
    ----------
    See the module docstring.
    """
    w, h, tot = elterman_total()
    _, shape = _aerosol_shape()
    ray = rayleigh_coefficient_km(w[None, :], h[:, None])
    n_o3_km = ozone_number_density_cm3(h) * 1e5  # cm^-3 * (cm per km)
    sigma = np.empty(w.size)
    fitted = w < 300
    sigma[~fitted] = ozone_cross_section_cm2(w[~fitted])
    a0 = np.empty(w.size)
    for j in np.flatnonzero(~fitted):
        wt = 1.0 / tot[:, j]  # relative residuals: every level counts
        r = tot[:, j] - ray[:, j] - sigma[j] * n_o3_km
        a0[j] = np.sum(wt**2 * r * shape) / np.sum(wt**2 * shape**2)
    # Hartley band: aerosol carried flat from 300-320 nm (Elterman's aerosol is flat there),
    # then one ozone cross-section per wavelength fitted to what is left.
    first = np.flatnonzero(~fitted)[0]
    for j in np.flatnonzero(fitted):
        a0[j] = a0[first]
        wt = 1.0 / tot[:, j]
        r = tot[:, j] - ray[:, j] - a0[j] * shape
        sigma[j] = np.sum(wt**2 * r * n_o3_km) / np.sum(wt**2 * n_o3_km**2)
    return {
        "wavelength_nm": w, "altitude_km": h, "rayleigh": ray,
        "aerosol": shape[:, None] * a0[None, :], "ozone": n_o3_km[:, None] * sigma[None, :],
        "total": tot, "aerosol_ground_km": a0, "ozone_sigma_cm2": sigma, "ozone_sigma_fitted": fitted,
    }


def _write_component_tables(folder) -> list[str]:
    """Write ``elterman1968_<part>.csv`` (3 significant digits, as Elterman printed)."""
    from pathlib import Path

    comp = rebuild_components()
    w, h = comp["wavelength_nm"], comp["altitude_km"]
    how = {
        "rayleigh": "Bodhaine et al. (1999) eq. 29 cross-section (360 ppm CO2) x U.S. Standard Atmosphere 1976 "
                    "number density (camchar.atmosphere.standard1976)",
        "aerosol": "Elterman's 340 nm aerosol profile shape (elterman1968_aerosol_profile_340nm.csv) x one factor per "
                   "wavelength, least squares (relative) against Elterman total - Rayleigh - ozone",
        "ozone": "cross-section (ozone_cross_section.csv; 270 and 280 nm fitted to the totals, Hartley band) "
                 "x AFGL 1986 U.S. Standard ozone profile (afgl1986_us_standard_ozone.csv)",
    }
    out = []
    for part in _COMPONENTS:
        lines = [
            f"# title: Elterman (1968) clear standard atmosphere, {part} attenuation coefficient, REBUILT by camchar",
            "# units: km^-1; rows altitude_km 0-50 in 1 km steps; columns wavelength in nm",
            f"# method: {how[part]}",
            "# generated_by: python -m camchar.atmosphere.elterman (camchar.atmosphere.elterman.rebuild_components)",
            "# closure: the three parts are compared with Elterman's totals in tests/atmosphere/test_elterman.py",
            "altitude_km," + ",".join(f"{v:g}" for v in w),
        ]
        for i, hh in enumerate(h):
            lines.append(f"{hh:g}," + ",".join(f"{v:.3e}" for v in comp[part][i]))
        p = Path(folder) / f"elterman1968_{part}.csv"
        p.write_text("\n".join(lines) + "\n")
        out.append(str(p))
    return out


@lru_cache(maxsize=1)
def elterman_components() -> dict[str, np.ndarray]:
    """The shipped component tables: dict part -> ``(51, 22)`` km^-1 (plus ``total``).

    Examples
    --------
    >>> c = elterman_components()
    >>> sorted(c)
    ['aerosol', 'altitude_km', 'ozone', 'rayleigh', 'total', 'wavelength_nm']
    """
    w, h, tot = elterman_total()
    out = {"wavelength_nm": w, "altitude_km": h, "total": tot}
    for part in _COMPONENTS:
        _, a = numeric_table(f"elterman1968_{part}.csv")
        out[part] = a[:, 1:]
    return out


# --- interpolation -----------------------------------------------------------------------

def _check_range(wavelength_nm, altitude_km, wl_range, h_range, extrapolate):
    w = np.asarray(wavelength_nm, dtype=float)
    h = np.asarray(altitude_km, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InputError("wavelength must be a positive number of nm")
    if not np.all(np.isfinite(h)):
        raise InputError("altitude must be finite")
    if not extrapolate:
        if np.any(w < wl_range[0]) or np.any(w > wl_range[1]):
            raise InputError(
                f"wavelength {w.min():g}..{w.max():g} nm is outside the tables ({wl_range[0]:g}-{wl_range[1]:g} nm); "
                "pass extrapolate=True (--extrapolate) to extrapolate")
        if np.any(h < h_range[0]) or np.any(h > h_range[1]):
            raise InputError(
                f"altitude {h.min():g}..{h.max():g} km is outside the tables ({h_range[0]:g}-{h_range[1]:g} km); "
                "pass extrapolate=True (--extrapolate) to extrapolate")
    return w, h


def _interp_grid(table, w_grid, h_grid, w, h):
    """Log-log in wavelength (linear where a value is zero), linear in altitude; end-segment extrapolation."""
    w, h = np.broadcast_arrays(np.asarray(w, float), np.asarray(h, float))
    lw = np.log(w_grid)
    x = np.log(w)
    j = np.clip(np.searchsorted(lw, x, side="right") - 1, 0, lw.size - 2)
    fw = (x - lw[j]) / (lw[j + 1] - lw[j])
    i = np.clip(np.searchsorted(h_grid, h, side="right") - 1, 0, h_grid.size - 2)
    fh = (h - h_grid[i]) / (h_grid[i + 1] - h_grid[i])

    def at_level(ii):
        a, b = table[ii, j], table[ii, j + 1]
        pos = (a > 0) & (b > 0)
        loglog = np.exp(np.log(np.where(pos, a, 1.0)) * (1 - fw) + np.log(np.where(pos, b, 1.0)) * fw)
        return np.where(pos, loglog, np.maximum(a * (1 - fw) + b * fw, 0.0))

    lo, hi = at_level(i), at_level(i + 1)
    inside = (h >= h_grid[0]) & (h <= h_grid[-1])
    lin = lo * (1 - fh) + hi * fh
    # Outside the altitude table: log-linear (exponential) from the end segment.
    pos = (lo > 0) & (hi > 0)
    expo = np.exp(np.log(np.where(pos, lo, 1.0)) * (1 - fh) + np.log(np.where(pos, hi, 1.0)) * fh)
    return np.where(inside | ~pos, np.maximum(lin, 0.0), expo)


# --- visibility --------------------------------------------------------------------------

def _elterman_ground_550():
    c = elterman_components()
    k = list(c["wavelength_nm"]).index(550)
    return c["total"][0, k], c["rayleigh"][0, k], c["ozone"][0, k], c["aerosol"][0, k]


#: Elterman's clear-state meteorological optical range from his 550 nm sea-level total (~23 km).
ELTERMAN_VISIBILITY_KM = KOSCHMIEDER / 0.170


def aerosol_visibility_factor(visibility_km, altitude_km):
    """Factor on Elterman's aerosol that makes the ground-level 550 nm extinction ``3.912 / V``.

    The factor applies in full in the 0-2 km boundary layer (as LOWTRAN's visibility does)
    and tapers linearly to 1 (Elterman's profile) at 6 km.

    Parameters
    ----------
    visibility_km : float
        Meteorological optical range (Koschmieder, 2 % contrast).
    altitude_km : array_like

    References
    ----------
    Koschmieder (1924); Kneizys et al. (1983), LOWTRAN 6.

    Examples
    --------
    >>> [round(float(v), 3) for v in aerosol_visibility_factor(10.0, [0.0, 4.0, 8.0])]
    [2.406, 1.703, 1.0]
    """
    v = float(visibility_km)
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"visibility must be a positive number of km, got {visibility_km}")
    tot, ray, oz, aer = _elterman_ground_550()
    k = 1.0 + (KOSCHMIEDER / v - tot) / aer
    if k < 0:
        raise InputError(
            f"visibility {v:g} km is longer than pure Rayleigh + ozone air allows "
            f"({KOSCHMIEDER / (ray + oz):.0f} km)")
    h = np.asarray(altitude_km, dtype=float)
    w = np.clip((6.0 - h) / 4.0, 0.0, 1.0)
    return 1.0 + (k - 1.0) * w


# --- extinction --------------------------------------------------------------------------

@dataclass
class Extinction:
    """Extinction coefficients (km^-1) at one or many wavelengths/altitudes (arrays broadcast)."""

    wavelength_nm: np.ndarray
    altitude_km: np.ndarray
    rayleigh_km: np.ndarray
    aerosol_km: np.ndarray
    ozone_km: np.ndarray
    total_km: np.ndarray
    method: str
    visibility_km: float | None = None
    sources: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("wavelength_nm", "altitude_km", "rayleigh_km", "aerosol_km", "ozone_km", "total_km"):
            v = np.asarray(getattr(self, name), dtype=float)
            setattr(self, name, float(v) if v.ndim == 0 else v)

    @property
    def closure_km(self):
        """Sum of the parts minus the total (zero by construction for "First principles")."""
        return self.rayleigh_km + self.aerosol_km + self.ozone_km - self.total_km

    def to_dict(self) -> dict:
        d = asdict(self)
        d["closure_km"] = self.closure_km
        return d


def _extinction_elterman(w, h, visibility_km):
    c = elterman_components()
    wg, hg = c["wavelength_nm"], c["altitude_km"]
    parts = {p: _interp_grid(c[p], wg, hg, w, h) for p in (*_COMPONENTS, "total")}
    src = {
        "total": "Elterman (1968) AFCRL-68-0153 table (via easchersim 1.1 data file)",
        "rayleigh": provenance("elterman1968_rayleigh.csv")["method"],
        "aerosol": provenance("elterman1968_aerosol.csv")["method"],
        "ozone": provenance("elterman1968_ozone.csv")["method"],
        "interpolation": "log-log in wavelength, linear in altitude",
    }
    return parts, src


def _aerosol_ground_spectrum():
    comp = elterman_components()
    return comp["wavelength_nm"], comp["aerosol"][0]


def _extinction_first_principles(w, h, visibility_km):
    w, h = np.broadcast_arrays(np.asarray(w, float), np.asarray(h, float))
    ray = rayleigh_coefficient_km(w, h)
    hs, shape = _aerosol_shape()
    wa, a0 = _aerosol_ground_spectrum()
    a_w = np.exp(np.interp(np.log(w), np.log(wa), np.log(a0)))
    # beyond the table: Angstrom power law from the end segments
    lo, hi = np.log(wa[:2]), np.log(wa[-2:])
    a_w = np.where(w < wa[0], a0[0] * (w / wa[0]) ** ((np.log(a0[1]) - np.log(a0[0])) / (lo[1] - lo[0])), a_w)
    a_w = np.where(w > wa[-1], a0[-1] * (w / wa[-1]) ** ((np.log(a0[-1]) - np.log(a0[-2])) / (hi[1] - hi[0])), a_w)
    hsafe = np.clip(h, hs[0], hs[-1])
    shp = np.exp(np.interp(hsafe, hs, np.log(shape)))
    shp = np.where(h > hs[-1], shape[-1] * np.exp(-(h - hs[-1]) / 3.8), shp)
    aer = a_w * shp
    oz_table = elterman_components()
    hartley = w < 300
    sig = np.zeros_like(w)
    if np.any(~hartley):
        sig[~hartley] = ozone_cross_section_cm2(w[~hartley])
    if np.any(hartley):
        comp = rebuild_components()
        ws, ss = comp["wavelength_nm"][:3], comp["ozone_sigma_cm2"][:3]
        ss = ss.copy()
        ss[2] = ozone_cross_section_cm2(300.0)
        sig[hartley] = np.exp(np.interp(np.log(w[hartley]), np.log(ws), np.log(ss)))
    del oz_table
    n_o3 = ozone_number_density_cm3(np.clip(h, 0.0, 50.0)) * 1e5
    n_o3 = np.where(h > 50, n_o3 * np.exp(-(h - 50.0) / 4.5), n_o3)
    oz = sig * n_o3
    parts = {"rayleigh": ray, "aerosol": aer, "ozone": oz, "total": ray + aer + oz}
    src = {
        "rayleigh": "Bodhaine et al. (1999) x US Standard Atmosphere 1976",
        "aerosol": "Elterman (1968) profile shape x his rebuilt ground-level spectrum (log-log)",
        "ozone": "Serdyuchenko 2011 / Vigroux (SPCTRL2) cross-sections x AFGL 1986 US Standard ozone"
                 + ("; Hartley band below 300 nm fitted to Elterman" if np.any(hartley) else ""),
        "total": "sum of the parts",
    }
    return parts, src


#: Registry: method name -> (function(w, h, V) -> (parts, sources), wavelength range, altitude range).
#: Names are matched as in :func:`camchar.registry.method_name` (``elterman1968`` works too).
EXTINCTION_METHODS = {
    "Elterman 1968": (_extinction_elterman, (270.0, 4000.0), (0.0, 50.0)),
    "First principles": (_extinction_first_principles, (270.0, 4000.0), (0.0, 86.0)),
}


def extinction(wavelength_nm, altitude_km, method: str = "Elterman 1968", visibility_km: float | None = None,
               extrapolate: bool = False) -> Extinction:
    """Rayleigh, aerosol, ozone and total extinction coefficients (km^-1).

    Parameters
    ----------
    wavelength_nm, altitude_km : array_like
        Broadcast together.
    method : {"Elterman 1968", "First principles"}
        ``"Elterman 1968"``: Elterman's tabulated total with the rebuilt parts, interpolated
        log-log in wavelength and linearly in altitude (tables 270-4000 nm, 0-50 km).
        ``"First principles"``: Rayleigh from the formula and the 1976 density at any altitude
        to 86 km, Elterman's aerosol shape, ozone cross-section x standard profile.
    visibility_km : float, optional
        Meteorological optical range; scales the boundary-layer aerosol so that the
        ground-level 550 nm total is 3.912 / V (Elterman's clear state is ~23 km).
    extrapolate : bool
        Allow wavelengths/altitudes outside the method's range (end-segment extrapolation);
        otherwise they raise :class:`~camchar.errors.InputError`.

    Returns
    -------
    Extinction

    References
    ----------
    Elterman (1968); Bodhaine et al. (1999); Koschmieder (1924). See the module docstring.

    Examples
    --------
    >>> e = extinction(568.0, 5.0)
    >>> round(e.total_km, 4), round(e.ozone_km, 6)
    (0.0113, 0.00022)
    >>> round(extinction(550.0, 60.0, method="First principles").rayleigh_km, 7)
    2.9e-06
    """
    method = method_name(EXTINCTION_METHODS, method, "extinction method")
    func, wr, hr = EXTINCTION_METHODS[method]
    w, h = _check_range(wavelength_nm, altitude_km, wr, hr, extrapolate)
    if method == "First principles" and np.any(h > 86):
        raise InputError("the first-principles density (US Standard Atmosphere 1976) stops at 86 km")
    parts, src = func(w, h, visibility_km)
    if visibility_km is not None:
        f = aerosol_visibility_factor(visibility_km, h)
        extra = (f - 1.0) * parts["aerosol"]
        parts["aerosol"] = parts["aerosol"] + extra
        parts["total"] = parts["total"] + extra
        src["visibility"] = (f"aerosol scaled to meteorological optical range {visibility_km:g} km "
                             "(Koschmieder 3.912/V at 550 nm, ground; full in 0-2 km, tapering to Elterman at 6 km)")
    w, h = np.broadcast_arrays(w, h)
    return Extinction(w, h, parts["rayleigh"], parts["aerosol"], parts["ozone"], parts["total"],
                      method, visibility_km, src)


def _main(argv=None) -> int:  # pragma: no cover - maintenance entry point
    import sys
    from importlib import resources

    folder = resources.files("camchar.atmosphere").joinpath("data")
    for p in _write_component_tables(str(folder)):
        sys.stdout.write(f"wrote {p}\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(_main())
