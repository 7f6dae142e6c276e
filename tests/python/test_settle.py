"""The settle phase of a haptic primitive (SettleParams, beyond the paper): after the reference's
end the remaining error is integrated into the wrench reference. Checked against eq. (1)'s static
balance, K e = e_f - b, at a constant external force: without the phase the hand rests F / k from
the set-point, with it the hand reaches the set-point when F <= max_force, and rests
(F - max_force) / k from it otherwise."""
import json

import numpy as np
import pytest

import dlomimic
from dlomimic.execution.options import ControlOptions
from dlomimic.experiments.trials import TrialOptions, TrialSpec

K = 400.0  # zero condition: k = 400 N/m, no adaptation (p_k = 0), so K(e) = k exactly


def hold(T=6000, dt=0.001):
    """A reference that holds one pose with zero wrench for T samples."""
    pose = np.array([0.5, 0.1, 0.3, 1.0, 0.0, 0.0, 0.0])
    return dlomimic.core.Trajectory(np.tile(pose, (T, 1)), np.zeros((T, 6)), dt), pose


def primitive(settle=None):
    trajectory, pose = hold()
    args = (trajectory, dlomimic.AdmittanceParams.paper("zero"), dlomimic.TimeWarp())
    p = dlomimic.HapticPrimitive(*args) if settle is None else dlomimic.HapticPrimitive(*args, settle=settle)
    p.reset(pose)
    return p, pose


def settle_params(**fields):
    settle = dlomimic.core.SettleParams()
    settle.enabled = True
    for name, value in fields.items():
        setattr(settle, name, value)
    return settle


def run(p, force, seconds, dt=0.001, until_finished=False):
    wrench = np.array([0.0, 0.0, force, 0.0, 0.0, 0.0])
    for _ in range(int(round(seconds / dt))):
        if until_finished and p.finished:
            break
        cmd = p.step(wrench, dt)
    return cmd


def test_off_by_default_and_the_paper_primitive_rests_f_over_k_short():
    p, pose = primitive()
    assert not p.settle.enabled
    cmd = run(p, 3.0, 15.0)
    assert p.finished and p.settle_time == 0.0 and np.all(p.settle_force == 0.0)
    assert cmd[2] - pose[2] == pytest.approx(3.0 / K, rel=1e-3)  # K e = e_f


def test_settling_reaches_the_set_point_against_a_force_below_the_bound():
    settle = settle_params()
    p, pose = primitive(settle)
    while not p.reference_done:  # the reference (5 s at tau's 1.2 samples per cycle) ends 7 mm short
        run(p, 3.0, 0.001)
    assert not p.finished and p.pose[2] - pose[2] > settle.tolerance
    run(p, 3.0, settle.duration + 1.0, until_finished=True)
    assert p.finished and 0.0 < p.settle_time < settle.duration
    assert abs(p.pose[2] - pose[2]) < settle.tolerance
    b = p.settle_force.copy()
    assert 0.0 < b[2] < 3.0
    np.testing.assert_allclose(b[:2], 0.0, atol=1e-9)
    # settled, b is kept (no more integration) and the hand comes to rest at K e = F - b
    run(p, 3.0, 15.0)
    np.testing.assert_array_equal(p.settle_force, b)
    np.testing.assert_allclose(p.wrench_d[:3], b, atol=1e-12)  # the reference used
    assert p.pose[2] - pose[2] == pytest.approx((3.0 - b[2]) / K, rel=1e-3)
    assert abs(p.pose[2] - pose[2]) < settle.tolerance


def test_settling_pushes_at_most_max_force_more_and_ends_after_duration():
    settle = settle_params(max_force=5.0, duration=30.0)
    p, pose = primitive(settle)
    run(p, 12.0, 40.0, until_finished=True)
    assert p.finished and p.settle_time == pytest.approx(settle.duration, abs=2e-3)
    assert np.linalg.norm(p.settle_force) == pytest.approx(5.0, abs=1e-9)
    assert p.pose[2] - pose[2] == pytest.approx((12.0 - 5.0) / K, rel=2e-3)  # K e = F - max_force


def test_until_the_reference_ends_settling_changes_nothing():
    off, _ = primitive()
    on, _ = primitive(settle_params())
    rng = np.random.default_rng(3)
    while not off.reference_done:
        wrench = rng.normal(scale=4.0, size=6)
        np.testing.assert_array_equal(off.step(wrench, 0.001), on.step(wrench, 0.001))
    assert on.reference_done and np.all(on.settle_force == 0.0)


def test_reset_clears_the_phase():
    p, pose = primitive(settle_params())
    run(p, 3.0, 20.0, until_finished=True)
    assert p.finished and p.settle_time > 0.0
    p.reset(pose)
    assert not p.finished and p.settle_time == 0.0 and np.all(p.settle_force == 0.0)


@pytest.mark.parametrize("field", ["gain", "max_force", "tolerance", "duration"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_bad_params_are_named(field, value):
    bad = settle_params(**{field: value})
    with pytest.raises(dlomimic.ParameterError, match=rf"^SettleParams\.{field} must be finite and > 0"):
        bad.validate()
    with pytest.raises(dlomimic.ParameterError, match=rf"^SettleParams\.{field} must be"):
        primitive(bad)
    rp = dlomimic.core.TaskRunnerParams()
    rp.settle = bad
    with pytest.raises(dlomimic.ParameterError, match=rf"^TaskRunnerParams\.settle\.{field} must be"):
        rp.validate()


def test_control_options_apply_it_and_name_it_in_the_key_only_when_on():
    assert ControlOptions(settle=True).runner_params_for("normal").settle.enabled
    assert not ControlOptions().runner_params_for("normal").settle.enabled
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions\.settle must be True or False"):
        ControlOptions(settle=1)

    def key(control):
        spec = TrialSpec(demo="d.h5", condition="normal", seed=0, demo_sha256="0" * 64,
                         options=TrialOptions(control=control))
        return json.loads(spec.key)

    assert key(ControlOptions(settle=False)) == key(ControlOptions())  # old keys unchanged
    assert "settle" not in json.dumps(key(ControlOptions()))
    assert key(ControlOptions(settle=True)) != key(ControlOptions())
    assert "settle" in json.dumps(key(ControlOptions(settle=True)))
