"""The report's imagecal error map measures what the imagecal file's header says (truth: the
approximation error computed when the file is fitted, and an exact polynomial)."""

import numpy as np

from camchar.calib import OpenCVFisheye
from camchar.calib.formats.imagecal import fit_polyangle
from camchar.reports.geometry import imagecal_error_map

FISH = OpenCVFisheye((800, 600), fx=390.0, fy=390.0, cx=401.0, cy=298.0, k1=0.02, k2=-0.005)


def test_error_map_agrees_with_the_fit_and_is_zero_for_the_polynomial_itself():
    poly, err = fit_polyangle(FISH, order=5, step_px=8.0)
    g, e = imagecal_error_map(FISH, poly, step=8)
    assert g.shape == (e.size, 2)
    assert abs(np.nanmax(e) - err["max_px"]) < 0.1 * err["max_px"]
    assert abs(np.sqrt(np.nanmean(e**2)) - err["rms_px"]) < 0.1 * err["rms_px"]
    _, zero = imagecal_error_map(poly, poly, step=16)
    assert np.nanmax(zero) < 1e-6
