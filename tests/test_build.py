"""Components named by import path and configured from tables (robustctl.build)."""
import pytest

import robustctl as rc
from robustctl.build import configure, load, nest
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.errors import ParameterError, UnknownNameError


def test_load_names_a_class_and_checks_its_kind():
    assert load("robustctl.controllers.rise_quadrotor:RiseQuadrotor", kind=rc.Controller) is RiseQuadrotor
    with pytest.raises(ParameterError, match="not an import path"):
        load("robustctl.controllers.rise_quadrotor.RiseQuadrotor")
    with pytest.raises(ParameterError, match="module 'nopkg' is not found"):
        load("nopkg.laws:X")
    with pytest.raises(UnknownNameError, match="did you mean 'RiseQuadrotor'"):
        load("robustctl.controllers.rise_quadrotor:RiseQuadrotr")
    with pytest.raises(ParameterError, match="is not a Plant class"):
        load("robustctl.controllers.rise_quadrotor:RiseQuadrotor", kind=rc.Plant)


def test_configure_dotted_and_nested_keys():
    a = configure(RiseQuadrotor, {"nominal.m": 0.5, "k1": [2.0, 6.0, 3.0, 3.0]})
    b = configure(RiseQuadrotor(), {"nominal": {"m": 0.5}, "k1": [2.0, 6.0, 3.0, 3.0]})
    assert a == b and a.nominal.m == 0.5 and a.nominal.Jx == RiseQuadrotor().nominal.Jx and a.k1 == (2.0, 6.0, 3.0, 3.0)
    assert configure(a, {}) is a
    with pytest.raises(UnknownNameError, match="field of RiseQuadrotor.nominal 'mass'"):
        configure(RiseQuadrotor, {"nominal.mass": 1.0})
    with pytest.raises(ParameterError, match="k1"):
        configure(RiseQuadrotor, {"k1": [1.0, 2.0]})                 # the component's own shape check
    with pytest.raises(ParameterError, match="given twice"):
        nest({"nominal.m": 1.0, "nominal": {"m": 2.0}})
