"""Model names: the light parser agrees with the fit registry."""

import pytest

from camchar.calib.calibrate import FITS, _fitter
from camchar.calib.names import ALL_MODELS, parse_models
from camchar.errors import InputError


def test_registry_and_names_agree():
    assert set(FITS) == set(ALL_MODELS)
    assert parse_models("all") == list(ALL_MODELS)
    assert _fitter("poly7") is not None


@pytest.mark.parametrize("spec,order,match", [("heikkila,nope", None, "unknown model 'nope'"),
                                              ("poly12", None, "unknown model"), (None, 11, "--order")])
def test_bad_names(spec, order, match):
    with pytest.raises(InputError, match=match):
        parse_models(spec, order)
