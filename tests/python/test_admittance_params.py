import math
import re

import numpy as np
import pytest

import dlomimic
from core_reference import PAPER, TABLE_I


@pytest.mark.parametrize("condition", ["zero", "normal", "high"])
def test_paper_conditions_are_sec_iv_b_and_table_i(condition):
    p = dlomimic.AdmittanceParams.paper(condition)
    assert (p.m, p.d, p.k) == (PAPER["m"], PAPER["d"], PAPER["k"])
    assert (p.p_m, p.p_d, p.p_k) == TABLE_I[condition]
    np.testing.assert_array_equal(p.M_o, [0.3] * 3)
    np.testing.assert_array_equal(p.D_o, [40.0] * 3)
    np.testing.assert_array_equal(p.K_o, [40.0] * 3)
    assert p.form == "paper"


def test_keyword_defaults_are_the_normal_condition_with_documented_floors():
    p = dlomimic.AdmittanceParams()
    assert (p.p_m, p.p_d, p.p_k) == TABLE_I["normal"]
    assert p.k_min == pytest.approx(0.1 * p.k)
    assert p.d_min == pytest.approx(0.5 * p.d)
    # Floors follow a user's k and d unless given.
    q = dlomimic.AdmittanceParams(k=1000.0, d=200.0)
    assert (q.k_min, q.d_min) == (pytest.approx(100.0), pytest.approx(100.0))
    r = dlomimic.AdmittanceParams(k_min=5.0, d_min=7.0, form="tracking", M_o=[1, 2, 3])
    assert (r.k_min, r.d_min, r.form) == (5.0, 7.0, "tracking")
    np.testing.assert_array_equal(r.M_o, [1, 2, 3])


@pytest.mark.parametrize("kwargs, message", [
    (dict(k=-1.0), "AdmittanceParams.k must be > 0, got -1"),
    (dict(m=0.0), "AdmittanceParams.m must be > 0, got 0"),
    (dict(d=math.nan), "AdmittanceParams.d must be > 0, got nan"),
    (dict(p_k=-5.0), "AdmittanceParams.p_k must be >= 0, got -5"),
    (dict(k_min=401.0), "AdmittanceParams.k_min must be in (0, k] = (0, 400], got 401"),
    (dict(k_min=0.0), "AdmittanceParams.k_min must be in (0, k] = (0, 400], got 0"),
    (dict(d_min=-1.0), "AdmittanceParams.d_min must be in (0, d] = (0, 600], got -1"),
    (dict(K_o=[40.0, -1.0, 40.0]), "AdmittanceParams.K_o[1] must be > 0, got -1"),
    (dict(D_o=[40.0, 40.0]), "AdmittanceParams: D_o must have shape (3,), got (2,)"),
    (dict(form="absolute"), "AdmittanceParams.form must be one of 'paper', 'tracking', got 'absolute'"),
])
def test_invalid_values_raise_parameter_error_naming_field_and_value(kwargs, message):
    with pytest.raises(dlomimic.ParameterError) as info:
        dlomimic.AdmittanceParams(**kwargs)
    assert str(info.value) == message
    assert isinstance(info.value, ValueError)


def test_unknown_condition():
    with pytest.raises(dlomimic.ParameterError, match="condition must be one of 'zero', 'normal', "
                       "'high', got 'medium'"):
        dlomimic.AdmittanceParams.paper("medium")


def test_fields_are_read_only():
    p = dlomimic.AdmittanceParams()
    with pytest.raises(AttributeError):
        p.k = -1.0


def constructor_keywords() -> list[str]:
    """The keyword arguments of AdmittanceParams(...), in order, from its pybind11 signature."""
    signature = dlomimic.AdmittanceParams.__init__.__doc__.splitlines()[0]
    keywords = signature.split("*, ", 1)[1]
    return re.findall(r"(?:^|, )(\w+): ", keywords)


def test_fields_are_the_constructor_keywords_and_every_field():
    fields = dlomimic.AdmittanceParams.fields()
    assert isinstance(fields, tuple) and list(fields) == constructor_keywords()
    p = dlomimic.AdmittanceParams(passivity="tank")
    assert set(fields) == {n for n in dir(p) if not n.startswith("_") and not callable(getattr(p, n))}


def test_fields_rebuild_the_params():
    p = dlomimic.AdmittanceParams(m=5.0, p_k=2000.0, k_min=7.0, M_o=[0.1, 0.2, 0.3], form="tracking",
                                  passivity="tank", tank_initial=0.4, tank_max=2.0, tank_min=0.05, tank_share=0.5)
    again = dlomimic.AdmittanceParams(**{name: getattr(p, name) for name in dlomimic.AdmittanceParams.fields()})
    assert repr(again) == repr(p)
