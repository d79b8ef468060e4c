"""Mfitvid's matrix layout: written as Mfitvid did, parsed back (also the study's 3-digit exponents)."""

import numpy as np
import pytest

from camchar.errors import InputError
from camchar.pose import fit_pose, load_study_experiment3
from camchar.pose.mfitvid import fmt_e3, parse_mfitvid_matrices

STUDY_SNIPPET = """# Curvature and covariance matrices from modelfit, v 1.10
# Calculated on Tue Aug 05 18:38:26 2008
# Source file is spycamimage17JLY13dat.txt
# SVD routines have deleted 0 (fit), 0 (error bounds) eigenvectors
# Curvature matrix (alpha):
  2   2
  1.077940e+002 -1.273632e+002
 -1.273632e+002  4.009583e+003
# Covariance matrix (covar):
  2   2
  2.400387e-002 -2.230673e-004
 -2.230673e-004  4.315779e-003
vector of covariance eigenvalues
  0.046283  0.023172
# Correlation matrix (corr):
  2   2
  1.000000e+000 -0.997000e+000
 -0.997000e+000  1.000000e+000
"""


def test_number_format_matches_mfitvid():
    assert fmt_e3(107.794) == " 1.077940e+002"
    assert fmt_e3(-127.3632) == "-1.273632e+002"
    assert fmt_e3(2.230673e-4) == " 2.230673e-004"


def test_study_layout_parses():
    m = parse_mfitvid_matrices(STUDY_SNIPPET)
    assert m["source"] == "spycamimage17JLY13dat.txt" and m["deleted"] == (0, 0)
    assert m["calculated"] == "Tue Aug 05 18:38:26 2008"
    np.testing.assert_array_equal(m["alpha"], [[107.794, -127.3632], [-127.3632, 4009.583]])
    np.testing.assert_array_equal(m["eigenvalues"], [0.046283, 0.023172])
    assert m["corr"][0, 1] == -0.997


def test_fit_output_round_trips():
    s = load_study_experiment3()
    o = s.observations["17jul-0013"]
    r = fit_pose(s.model, o.xyz, o.pixels, start_xyz=s.truth["17jul-0013"], source="17jul-0013")
    text = r.mfitvid_text(when="Tue Aug 05 18:38:26 2008")
    lines = text.splitlines()
    assert lines[5] == "  6   6" and lines[4] == "# Curvature matrix (alpha):"
    assert "vector of covariance eigenvalues" in lines
    m = parse_mfitvid_matrices(text)
    np.testing.assert_allclose(m["alpha"], r.curvature, rtol=1e-6)
    np.testing.assert_allclose(m["covar"], r.covariance, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(m["corr"], r.correlation, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(np.sort(m["eigenvalues"]), np.sort(np.linalg.eigvalsh(r.covariance)), atol=1e-6)
    assert m["source"] == "17jul-0013"


def test_malformed_layout():
    bad = STUDY_SNIPPET.replace(" -1.273632e+002  4.009583e+003", " -1.273632e+002")
    with pytest.raises(InputError, match="row 2 has 1 values") as e:
        parse_mfitvid_matrices(bad, path="m.txt")
    assert e.value.line == 8
