import math

import numpy as np
import pytest

import dlomimic
from core_reference import time_warp_increment


def test_defaults_are_sec_iv_b():
    warp = dlomimic.TimeWarp()
    assert (warp.delta_tau, warp.delta_tau_min, warp.p_tau, warp.tau) == (1.2, 0.2, 10.0, 0.0)


def test_random_sequence_follows_eq_4():
    warp = dlomimic.TimeWarp(delta_tau=1.0, delta_tau_min=0.3, p_tau=5.0)
    tau = 0.0
    for e in np.abs(np.random.default_rng(3).normal(scale=0.1, size=200)):
        tau += time_warp_increment(e, 1.0, 0.3, 5.0)
        assert warp.advance(e) == pytest.approx(tau, abs=1e-12)
    warp.reset()
    assert warp.tau == 0.0


def test_known_sequence():
    warp = dlomimic.TimeWarp()
    # e = 0 -> 1.2, e = 0.05 -> 0.7, e = 0.2 -> saturates at 0.2
    assert [warp.advance(e) for e in (0.0, 0.05, 0.2)] == pytest.approx([1.2, 1.9, 2.1])
    assert warp.advance(0.0, cycles=2.0) == pytest.approx(4.5)


@pytest.mark.parametrize("value", [math.nan, math.inf, -0.1])
def test_invalid_error_norm_raises_and_keeps_tau(value):
    warp = dlomimic.TimeWarp()
    warp.advance(0.0)
    with pytest.raises(dlomimic.InvalidSample,
                       match=f"TimeWarp.advance: e_norm must be finite and >= 0, got {value}"):
        warp.advance(value)
    with pytest.raises(dlomimic.InvalidSample, match="TimeWarp.advance: cycles must be finite"):
        warp.advance(0.0, cycles=value)
    assert warp.tau == pytest.approx(1.2)


@pytest.mark.parametrize("kwargs, message", [
    (dict(delta_tau=0.0), "TimeWarp.delta_tau must be > 0, got 0"),
    (dict(delta_tau_min=0.0), "TimeWarp.delta_tau_min must be in (0, delta_tau], got 0"),
    (dict(delta_tau_min=2.0), "TimeWarp.delta_tau_min must be in (0, delta_tau], got 2"),
    (dict(p_tau=-1.0), "TimeWarp.p_tau must be >= 0, got -1"),
])
def test_invalid_parameters(kwargs, message):
    with pytest.raises(dlomimic.ParameterError) as info:
        dlomimic.TimeWarp(**kwargs)
    assert str(info.value) == message
