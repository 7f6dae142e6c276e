import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic
from core_reference import NumpyAdmittance, quat_wxyz, same_rotation, sample, time_warp_increment


def demo(T=400, dt=0.001):
    t = np.arange(T) * dt
    positions = np.column_stack([0.4 + 0.1 * t, 0.05 * np.sin(3 * t), 0.3 - 0.05 * t])
    quats = np.array([quat_wxyz(Rotation.from_rotvec([0, 0.3 * s, 0.1])) for s in t])
    wrenches = np.column_stack([np.zeros((T, 2)), -2.0 * t, np.zeros((T, 3))])
    return np.hstack([positions, quats]), wrenches


def test_steps_match_a_numpy_loop_of_sample_admittance_and_time_warp():
    poses, wrenches = demo()
    params = dlomimic.AdmittanceParams.paper("normal")
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001), params,
                                         dlomimic.TimeWarp())
    start = poses[0].copy()
    start[:3] += [0.0, 0.0, 0.02]  # 2 cm positioning error
    primitive.reset(start)
    ref = NumpyAdmittance(params)
    ref.reset(start)
    tau = 0.0
    rng = np.random.default_rng(9)
    for _ in range(250):
        wrench = rng.normal(scale=3.0, size=6)
        got = primitive.step(wrench, 0.001)
        pose_d, wrench_d = sample(poses, wrenches, tau)
        expected = ref.step(pose_d, wrench_d, wrench, 0.001)
        tau += time_warp_increment(np.linalg.norm(ref.error[:3]))
        np.testing.assert_allclose(got[:3], expected[:3], atol=1e-10)
        assert same_rotation(got[3:], expected[3:], atol=1e-10)
        assert primitive.tau == pytest.approx(tau, abs=1e-9)
        np.testing.assert_allclose(primitive.wrench_d, wrench_d, atol=1e-12)
        np.testing.assert_allclose(primitive.pose_d[:3], pose_d[:3], atol=1e-12)
    log = primitive.log
    assert log["tau"].shape == (250,) and log["e"].shape == (250, 3)
    assert log["tau"][-1] == pytest.approx(tau, abs=1e-9)
    np.testing.assert_allclose(log["e_norm"], np.linalg.norm(log["e"], axis=1), atol=1e-12)
    np.testing.assert_allclose(log["k"], np.maximum(params.k_min, params.k - params.p_k * log["e_norm"]))
    np.testing.assert_allclose(log["d"], np.maximum(params.d_min, params.d - params.p_d * log["e_norm"]))
    np.testing.assert_allclose(log["m"], params.m + params.p_m * log["e_norm"])
    np.testing.assert_allclose(log["time"], 0.001 * np.arange(1, 251))


def test_finishes_and_holds_the_final_set_point():
    poses, wrenches = demo(T=50)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                         dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    steps = 0
    while not primitive.finished:
        primitive.step(np.zeros(6), 0.001)
        steps += 1
    # As many steps as the NumPy loop of eq. (1) and eq. (4) (the paper's time-warp parameters)
    # takes to reach the last sample: the lag behind the moving reference (up to 9 mm) slows tau
    # down, so eq. (4) takes more steps than the (T - 1) / 1.2 of a constant increment.
    reference = NumpyAdmittance(dlomimic.AdmittanceParams())
    reference.reset(poses[0])
    tau, expected = 0.0, 0
    while tau < len(poses) - 1:
        pose_d, wrench_d = sample(poses, wrenches, tau)
        reference.step(pose_d, wrench_d, np.zeros(6), 0.001)
        tau += time_warp_increment(np.linalg.norm(reference.error[:3]))
        expected += 1
    assert expected > math.ceil((len(poses) - 1) / 1.2)
    assert steps == expected
    # The admittance keeps running on the final set-point and converges to it (slow pole ~ k/d).
    for _ in range(15000):
        cmd = primitive.step(np.zeros(6), 0.001)
    np.testing.assert_allclose(primitive.pose_d, poses[-1], atol=1e-12)
    # ... offset by the final demonstrated force: K(e) e = 0 - f_d (along z here).
    params = dlomimic.AdmittanceParams()
    f = -wrenches[-1, 2]
    s = (params.k - np.sqrt(params.k ** 2 - 4 * params.p_k * f)) / (2 * params.p_k)
    np.testing.assert_allclose(cmd[:3], poses[-1, :3] + [0, 0, s], atol=1e-6)


def test_control_period_different_from_the_demonstration_scales_the_increment():
    poses, wrenches = demo(T=100)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                         dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    primitive.step(np.zeros(6), 0.002)  # e = 0 on the first step
    assert primitive.tau == pytest.approx(2 * 1.2)


def test_invalid_wrench_raises_and_changes_nothing():
    poses, wrenches = demo(T=50)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                         dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    primitive.step(np.ones(6), 0.001)
    tau, cmd = primitive.tau, primitive.pose.copy()
    with pytest.raises(dlomimic.InvalidSample, match=r"HapticPrimitive.step: wrench must be finite, got array\(\[nan"):
        primitive.step(np.full(6, math.nan), 0.001)
    with pytest.raises(dlomimic.InvalidSample, match="HapticPrimitive.step: dt must be finite and > 0"):
        primitive.step(np.zeros(6), 0.0)
    assert primitive.tau == tau
    np.testing.assert_array_equal(primitive.pose, cmd)
    assert len(primitive.log["tau"]) == 1
    with pytest.raises(dlomimic.InvalidSample, match="HapticPrimitive.reset: pose must be finite"):
        primitive.reset(np.full(7, math.nan))


def test_log_capacity_and_reset():
    poses, wrenches = demo(T=20)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                         dlomimic.AdmittanceParams(), dlomimic.TimeWarp(),
                                         log_capacity=5)
    for _ in range(8):
        primitive.step(np.zeros(6), 0.001)
    assert len(primitive.log["tau"]) == 5 and primitive.log_dropped == 3
    primitive.reset(poses[0])
    assert primitive.tau == 0.0 and len(primitive.log["tau"]) == 0 and primitive.log_dropped == 0
    assert not primitive.finished


def test_time_haptic_primitive_steps_runs_the_steps():
    poses, wrenches = demo(T=1000)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                         dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    twin = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001),
                                    dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    wrench = np.array([1.0, 0, -2.0, 0, 0.1, 0])
    elapsed = dlomimic.core.time_haptic_primitive_steps(primitive, wrench, 0.001, 100)
    for _ in range(100):
        twin.step(wrench, 0.001)
    assert elapsed > 0
    assert primitive.tau == twin.tau
    np.testing.assert_array_equal(primitive.pose, twin.pose)
