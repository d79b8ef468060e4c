"""camchar.atmosphere: Elterman attenuation, LED sources, and marker visibility for cameras.

SYNOPSIS
--------
>>> from camchar.atmosphere import extinction, transmittance
>>> round(extinction(550.0, 0.0).total_km, 3)
0.17
>>> round(transmittance(660.0, 300.0, 1.0).transmittance, 3)
0.98

Modules: :mod:`~camchar.atmosphere.standard1976` (US Standard Atmosphere 1976),
:mod:`~camchar.atmosphere.rayleigh`, :mod:`~camchar.atmosphere.ozone`,
:mod:`~camchar.atmosphere.elterman` (tables, rebuilt parts, extinction),
:mod:`~camchar.atmosphere.path` (transmittance), :mod:`~camchar.atmosphere.study` (the
study's printed table corrected), :mod:`~camchar.atmosphere.led` (LED sources),
:mod:`~camchar.atmosphere.observer` (human and camera observers),
:mod:`~camchar.atmosphere.visibility` (range, required power, LED choice, the report's data),
:mod:`~camchar.atmosphere.plots` (its figures, matplotlib ``Figure`` objects) and
:mod:`~camchar.atmosphere.outputs` (writes them).

``camchar led choose --out DIR`` writes ``DIR/visibility.json`` (schema
``"camchar.visibility/1"``, documented in :mod:`camchar.atmosphere.visibility`) and PNG/PDF plots.

References
----------
- Elterman, L. (1968). UV, Visible, and IR Attenuation for Altitudes to 50 km. AFCRL-68-0153.
- Bodhaine, B. A. et al. (1999). On Rayleigh optical depth calculations. JTECH 16, 1854-1861.
- NOAA/NASA/USAF (1976). U.S. Standard Atmosphere, 1976.
- Koschmieder, H. (1924). Theorie der horizontalen Sichtweite.
- Ohno, Y. (2005). Spectral design considerations for white LED color rendering. Opt. Eng. 44.
"""

from camchar.atmosphere.elterman import Extinction, extinction
from camchar.atmosphere.path import band_transmittance, optical_depth, transmittance

__all__ = ["Extinction", "extinction", "transmittance", "optical_depth", "band_transmittance"]
