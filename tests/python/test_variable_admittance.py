import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import dlomimic
from core_reference import NumpyAdmittance, quat_wxyz, rot, same_rotation

IDENTITY = np.array([0, 0, 0, 1, 0, 0, 0], float)


def pose(position, rotvec=(0, 0, 0)):
    return np.concatenate([position, quat_wxyz(Rotation.from_rotvec(rotvec))])


@pytest.mark.parametrize("condition", ["zero", "normal", "high"])
@pytest.mark.parametrize("form", ["paper", "tracking"])
def test_steps_match_the_numpy_reimplementation(condition, form):
    gains = dlomimic.AdmittanceParams.paper(condition)
    p = dlomimic.AdmittanceParams(p_m=gains.p_m, p_d=gains.p_d, p_k=gains.p_k, form=form,
                                  K_o=[40.0, 30.0, 20.0])
    rng = np.random.default_rng(8)
    start = pose([0.3, -0.1, 0.6], [0.1, 0.2, -0.3])
    twist = rng.normal(scale=0.05, size=6)
    cpp = dlomimic.VariableAdmittance(p)
    ref = NumpyAdmittance(p)
    cpp.reset(start, twist)
    ref.reset(start, twist)
    dt = 0.001
    for i in range(300):
        pose_d = pose([0.3 + 0.02 * math.sin(0.01 * i), -0.1 + 0.03 * i / 300, 0.6],
                      [0.1 + 0.001 * i, 0.2, -0.3])
        wrench_d = rng.normal(scale=2.0, size=6)
        wrench = rng.normal(scale=5.0, size=6)
        got = cpp.step(pose_d, wrench_d, wrench, dt)
        expected = ref.step(pose_d, wrench_d, wrench, dt)
        np.testing.assert_allclose(got[:3], expected[:3], atol=1e-10)
        assert same_rotation(got[3:], expected[3:], atol=1e-10)
        np.testing.assert_allclose(cpp.error, ref.error, atol=1e-10)
        np.testing.assert_allclose(cpp.twist, ref.twist, atol=1e-8)
        for G, H in zip(cpp.gains, ref.gains):
            np.testing.assert_allclose(G, H, atol=1e-9)
    np.testing.assert_allclose(cpp.pose, got)


@pytest.mark.parametrize("condition", ["zero", "normal", "high"])
def test_constant_force_settles_where_K_of_e_times_e_is_F(condition):
    p = dlomimic.AdmittanceParams.paper(condition)
    F = np.array([3.0, -4.0, 12.0])  # |F| = 13 N
    reference = pose([0.2, 0.0, 0.4])
    admittance = dlomimic.VariableAdmittance(p)
    admittance.reset(reference)
    wrench = np.concatenate([F, np.zeros(3)])
    # dt = 5 ms: the fixed point of the step is K(e) e = F for any dt, and the scheme is stable
    # for any dt; 150 s cover the slowest pole (k_min / d_min for "high").
    for _ in range(30000):
        cmd = admittance.step(reference, np.zeros(6), wrench, 0.005)
    # Along F the error solves max(k_min, k - p_k s) s = |F|; starting from s = 0 the admittance
    # settles at the smallest root (for "high" the ascending branch peaks at k^2/(4 p_k) = 8 N < |F|,
    # so that is on the k_min branch).
    f = np.linalg.norm(F)
    g = lambda s: max(p.k_min, p.k - p.p_k * s) * s - f
    grid = np.linspace(0.0, 2.0, 20001)
    first = np.argmax([g(s) >= 0 for s in grid])
    s = brentq(g, grid[first - 1], grid[first])
    np.testing.assert_allclose(cmd[:3] - reference[:3], s * F / f, atol=1e-6)
    # Compliance: the end-effector moved along the external force.
    assert (cmd[:3] - reference[:3]) @ F > 0


def test_constant_torque_settles_at_torque_over_rotational_stiffness():
    p = dlomimic.AdmittanceParams(K_o=[40.0, 20.0, 10.0], D_o=[40.0, 20.0, 20.0])
    reference = pose([0, 0, 0], [0.5, -0.2, 0.1])
    admittance = dlomimic.VariableAdmittance(p)
    admittance.reset(reference)
    torque = np.array([1.0, 0.6, -0.3])
    for _ in range(30000):
        cmd = admittance.step(reference, np.zeros(6), np.concatenate([np.zeros(3), torque]), 0.001)
    e_r = (rot(cmd) * rot(reference).inv()).as_rotvec()
    np.testing.assert_allclose(e_r, torque / np.array([40.0, 20.0, 10.0]), atol=1e-6)


@pytest.mark.parametrize("form, lag", [("paper", -600.0 / 400.0 * 0.05), ("tracking", 0.0)])
def test_ramp_lag_of_the_two_forms(form, lag):
    admittance = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams(p_m=0, p_d=0, p_k=0, form=form))
    admittance.reset(IDENTITY)
    for i in range(15000):
        admittance.step(pose([0.05 * i * 0.001, 0, 0]), np.zeros(6), np.zeros(6), 0.001)
    assert admittance.error[0] == pytest.approx(lag, abs=1e-4)


@pytest.mark.parametrize("argument", ["pose_d", "wrench_d", "wrench", "dt"])
def test_non_finite_input_raises_invalid_sample_naming_it_and_keeps_state(argument):
    admittance = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams())
    admittance.reset(IDENTITY)
    args = dict(pose_d=pose([0.01, 0, 0]), wrench_d=np.zeros(6), wrench=np.ones(6), dt=0.001)
    admittance.step(**args)
    before = (admittance.pose.copy(), admittance.twist.copy(), admittance.error.copy())
    bad = dict(args)
    if argument == "dt":
        bad["dt"] = math.nan
    else:
        bad[argument] = np.array(args[argument], float)
        bad[argument][1] = math.inf
    with pytest.raises(dlomimic.InvalidSample, match=f"VariableAdmittance.step: {argument} must be"):
        admittance.step(**bad)
    for got, expected in zip((admittance.pose, admittance.twist, admittance.error), before):
        np.testing.assert_array_equal(got, expected)
    # and the next valid step continues exactly as if nothing happened
    ref = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams())
    ref.reset(IDENTITY)
    ref.step(**args)
    np.testing.assert_array_equal(admittance.step(**args), ref.step(**args))


def test_reset_and_shape_errors():
    admittance = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams())
    with pytest.raises(dlomimic.InvalidSample,
                       match="VariableAdmittance.reset: pose must be finite with a non-zero quaternion"):
        admittance.reset(np.zeros(7))
    with pytest.raises(dlomimic.InvalidSample, match="VariableAdmittance.reset: twist must be finite"):
        admittance.reset(IDENTITY, np.full(6, math.nan))
    with pytest.raises(dlomimic.ParameterError,
                       match=r"VariableAdmittance.step: wrench must have shape \(6,\), got \(3,\)"):
        admittance.step(IDENTITY, np.zeros(6), np.zeros(3), 0.001)
    with pytest.raises(dlomimic.InvalidSample, match="dt must be finite and > 0"):
        admittance.step(IDENTITY, np.zeros(6), np.zeros(6), -0.001)
    admittance.reset(IDENTITY, np.array([0.1, 0, 0, 0, 0, 0.2]))
    np.testing.assert_array_equal(admittance.twist, [0.1, 0, 0, 0, 0, 0.2])
    np.testing.assert_array_equal(admittance.pose, IDENTITY)
