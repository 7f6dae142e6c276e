import numpy as np
import pytest

import dlomimic
from core_reference import paper_gains


@pytest.mark.parametrize("condition", ["zero", "normal", "high"])
def test_closed_form_matches_the_paper_construction_on_random_errors(condition):
    p = dlomimic.AdmittanceParams.paper(condition)
    rng = np.random.default_rng(1)
    for scale in (1e-4, 1e-2, 0.1, 1.0):
        for e in rng.normal(scale=scale, size=(50, 3)):
            for got, expected in zip(dlomimic.core.adapted_gains(p, e), paper_gains(p, e)):
                np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("e", [[0, 0, 0], [0.05, 0, 0], [-0.05, 0, 0], [0.3, 0, 0]])
def test_footnote_cases(e):
    p = dlomimic.AdmittanceParams.paper("normal")
    M, D, K = dlomimic.core.adapted_gains(p, np.array(e, float))
    n = np.linalg.norm(e)
    # R = I: diagonal with the adapted value on x.
    np.testing.assert_allclose(K, np.diag([max(p.k_min, p.k - p.p_k * n), p.k, p.k]), atol=1e-12)
    np.testing.assert_allclose(D, np.diag([max(p.d_min, p.d - p.p_d * n), p.d, p.d]), atol=1e-12)
    np.testing.assert_allclose(M, np.diag([p.m + p.p_m * n, p.m, p.m]), atol=1e-12)


def test_gains_stay_positive_definite_for_large_errors():
    p = dlomimic.AdmittanceParams.paper("high")
    for e in np.random.default_rng(2).normal(scale=5.0, size=(20, 3)):
        for G in dlomimic.core.adapted_gains(p, e):
            assert np.all(np.linalg.eigvalsh(G) > 0)


def test_non_finite_error_raises_invalid_sample():
    with pytest.raises(dlomimic.InvalidSample, match="adapted_gains: e must be finite, got"):
        dlomimic.core.adapted_gains(dlomimic.AdmittanceParams(), np.array([np.nan, 0, 0]))
    with pytest.raises(dlomimic.ParameterError, match=r"e must have shape \(3,\), got \(2,\)"):
        dlomimic.core.adapted_gains(dlomimic.AdmittanceParams(), np.zeros(2))
