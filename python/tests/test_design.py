"""icocal.design(): the dict of `icocal design --json`."""

import icocal
from conftest import cli_json


def test_design_is_the_cli_json():
    d = icocal.design()
    assert d == cli_json("design")
    assert len(d["targets"]) == 12
    assert abs(d["d_efficiency"] - 1.0) < 1e-9  # the icosahedron is D-optimal (Ye & Su 2015)
    assert abs(d["max_prediction_variance"] - 9.0) < 1e-9  # and G-optimal: max d = p = 9


def test_errors_are_a_hierarchy():
    for sub in (icocal.FileError, icocal.FormatError, icocal.DesignError):
        assert issubclass(sub, icocal.Error)
        assert sub is not icocal.Error
    assert issubclass(icocal.Error, Exception)
