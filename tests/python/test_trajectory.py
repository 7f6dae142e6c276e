import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic
from core_reference import quat_wxyz, same_rotation, sample


def random_trajectory(T, seed=4):
    rng = np.random.default_rng(seed)
    quats = np.array([quat_wxyz(r) for r in Rotation.random(T, random_state=seed)])
    poses = np.hstack([rng.normal(size=(T, 3)), quats])
    return poses, rng.normal(size=(T, 6))


def test_sample_matches_numpy_interpolation_on_random_indices():
    poses, wrenches = random_trajectory(20)
    traj = dlomimic.core.Trajectory(poses, wrenches, 0.001)
    for tau in np.concatenate([np.random.default_rng(5).uniform(-2, 22, 100), [0.0, 19.0, 7.0]]):
        pose, wrench = traj.sample(tau)
        ref_pose, ref_wrench = sample(poses, wrenches, tau)
        np.testing.assert_allclose(pose[:3], ref_pose[:3], atol=1e-12)
        np.testing.assert_allclose(wrench, ref_wrench, atol=1e-12)
        assert same_rotation(pose[3:], ref_pose[3:])


def test_slerp_follows_an_analytic_rotation():
    # Rotation about a fixed axis at a constant rate: the sample at a fractional index is the
    # rotation by the interpolated angle.
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    angles = 0.3 * np.arange(6)
    quats = [quat_wxyz(Rotation.from_rotvec(a * axis)) for a in angles]
    poses = np.hstack([np.zeros((6, 3)), quats])
    traj = dlomimic.core.Trajectory(poses, np.zeros((6, 6)), 0.01)
    for tau in (0.5, 1.25, 3.9, 4.999):
        pose, _ = traj.sample(tau)
        assert same_rotation(pose[3:], quat_wxyz(Rotation.from_rotvec(0.3 * tau * axis)))


def test_length_duration_dt_and_read_only_views():
    poses, wrenches = random_trajectory(11)
    traj = dlomimic.core.Trajectory(poses, wrenches, 0.002)
    assert len(traj) == 11
    assert traj.duration == pytest.approx(0.02)
    assert traj.dt == 0.002
    assert traj.poses.shape == (11, 7) and traj.wrenches.shape == (11, 6)
    np.testing.assert_allclose(traj.poses, poses, atol=1e-12)
    with pytest.raises(ValueError):
        traj.poses[0, 0] = 1.0
    part = traj.slice(2, 5)
    assert len(part) == 3
    np.testing.assert_array_equal(part.wrenches, traj.wrenches[2:5])


def test_quaternions_are_normalised_within_tolerance():
    poses = np.array([[0, 0, 0, 1.0008, 0, 0, 0]])
    traj = dlomimic.core.Trajectory(poses, np.zeros((1, 6)), 0.001)
    assert traj.poses[0, 3] == pytest.approx(1.0, abs=1e-15)
    pose, _ = traj.sample(0.3)  # T = 1: a set-point
    np.testing.assert_allclose(pose, [0, 0, 0, 1, 0, 0, 0])


@pytest.mark.parametrize("poses, wrenches, dt, message", [
    (np.zeros((3, 6)), np.zeros((3, 6)), 0.001,
     "Trajectory.poses must have shape (T, 7) with T >= 1, got (3, 6)"),
    (np.zeros(7), np.zeros((1, 6)), 0.001, "Trajectory.poses must have shape (T, 7), got (7,)"),
    (np.tile([0, 0, 0, 1, 0, 0, 0.0], (3, 1)), np.zeros((2, 6)), 0.001,
     "Trajectory.wrenches must have shape (T, 6) = (3, 6) like poses, got (2, 6)"),
    (np.tile([0, 0, 0, 1, 0, 0, 0.0], (3, 1)), np.zeros((3, 6)), 0.0,
     "Trajectory.dt must be > 0 [s], got 0"),
    (np.array([[0, 0, 0, 1, 0, 0, 0], [0, 0, 0, 0.9, 0, 0, 0]]), np.zeros((2, 6)), 0.001,
     "Trajectory.poses row 1: quaternion [qw qx qy qz] has norm 0.9, expected 1 within 0.001"),
    (np.array([[0, 0, 0, 1, 0, 0, 0], [0, math.nan, 0, 1, 0, 0, 0]]), np.zeros((2, 6)), 0.001,
     "Trajectory.poses row 1 column 1 is not finite: nan"),
])
def test_invalid_input_says_what_is_wrong(poses, wrenches, dt, message):
    with pytest.raises(dlomimic.ParameterError) as info:
        dlomimic.core.Trajectory(poses, wrenches, dt)
    assert str(info.value) == message


def test_non_finite_tau_and_bad_slice():
    poses, wrenches = random_trajectory(4)
    traj = dlomimic.core.Trajectory(poses, wrenches, 0.001)
    with pytest.raises(dlomimic.InvalidSample, match="Trajectory.sample: tau must be finite, got nan"):
        traj.sample(math.nan)
    with pytest.raises(dlomimic.ParameterError, match="start < stop <= T = 4, got start=3, stop=3"):
        traj.slice(3, 3)
