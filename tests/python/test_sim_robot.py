"""dlomimic.simulation.SimRobot: the simulated robot driven from Python (Cartesian commands, gripper,
safety stop, testbed estimate, bad input)."""
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic
from dlomimic.simulation import simulator as sim


def pose(position, rotation: Rotation) -> np.ndarray:
    x, y, z, w = rotation.as_quat()
    return np.concatenate([position, [w, x, y, z]])


def point_at_arc_length(centerline: np.ndarray, s: float) -> np.ndarray:
    """Linear interpolation of the (N+1, 3) centerline polyline at arc length s [m]."""
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(centerline, axis=0), axis=1))])
    return np.array([np.interp(s, lengths, centerline[:, k]) for k in range(3)])


@pytest.fixture()
def robot():
    return sim.SimRobot(sim.Simulator())


def test_grasp_lifts_the_tube_and_holds_it(robot):
    simulator = robot.simulator
    marker = simulator.params.markers[2].arc_length  # 1.0 m, on the left arm's side
    centerline = simulator.tube_centerline("base")
    target = point_at_arc_length(centerline, marker)
    axis = point_at_arc_length(centerline, marker + 0.01) - point_at_arc_length(centerline, marker - 0.01)
    axis /= np.linalg.norm(axis)
    # Gripper frame: z (approach) down, x along the tube (the paper's n), y = z x x closes across it.
    z_axis = np.array([0.0, 0.0, -1.0])
    x_axis = axis - axis.dot(z_axis) * z_axis
    x_axis /= np.linalg.norm(x_axis)
    grasp_rotation = Rotation.from_matrix(np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis]))
    robot.command_gripper("left", 0.0)
    robot.command_pose("left", pose(target + [0, 0, 0.10], grasp_rotation))
    robot.run(1800)
    # TCP 15 mm above the tube axis: the 60 mm pads then end 5 mm above the table.
    robot.command_pose("left", pose(target + [0, 0, 0.015], grasp_rotation))
    robot.run(800)
    assert robot.state("left").grasp_point == 0.0  # open: not holding
    robot.command_gripper("left", 100.0)
    robot.run(500)
    grasp_point = robot.state("left").grasp_point
    segment = simulator.tube_segment_length
    assert abs(grasp_point - marker) < segment
    robot.command_pose("left", pose(target + [0, 0, 0.15], grasp_rotation))
    robot.run(1000)
    state = robot.state("left")
    lifted = point_at_arc_length(simulator.tube_centerline("base"), grasp_point)
    assert lifted[2] > target[2] + 0.12  # the tube came up with the gripper
    start_offset = np.linalg.norm(lifted - state.pose[:3])
    assert start_offset < 0.02  # the held point sits between the fingers
    # Hold for 5 s: neither the grasp point nor the tube point at the ee may slip by 5 mm.
    for _ in range(10):
        robot.run(500)
        state = robot.state("left")
        held = point_at_arc_length(simulator.tube_centerline("base"), grasp_point)
        assert abs(np.linalg.norm(held - state.pose[:3]) - start_offset) < 0.005
        assert abs(state.grasp_point - grasp_point) < 0.005
    assert robot.time() > 9.0


def test_contact_force_raises_safety_error_naming_arm_force_time(robot):
    testbed = robot.simulator.testbed_pose()
    start = robot.state("left").pose
    # Beside the tube and beyond constraint 2's walls, then 10 cm into the table.
    above = np.array([testbed[0] - 0.08, 0.45, testbed[2] + 0.12])
    robot.command_pose("left", np.concatenate([above, start[3:]]))
    robot.run(1000)
    robot.command_pose("left", np.concatenate([above - [0, 0, 0.22], start[3:]]))
    with pytest.raises(dlomimic.SafetyError) as info:
        robot.run(3000)
    force = np.linalg.norm(robot.state("left").wrench[:3])
    assert force > robot.limits.contact_force
    assert str(info.value) == (
        f"safety stop: left arm contact force {force:.1f} N exceeds the limit "
        f"{robot.limits.contact_force:.1f} N at t = {robot.time():.3f} s"
    )
    assert robot.state("left").wrench[2] > 0  # pushing down: +z on the end effector
    assert robot.stopped("left") and not robot.stopped("right")
    q = robot.state("left").q
    with pytest.raises(dlomimic.SafetyError, match="left arm contact force"):
        robot.run(100)  # still held
    np.testing.assert_allclose(robot.state("left").q, q, atol=2e-3)
    with pytest.raises(dlomimic.SafetyError):
        robot.command_pose("left", robot.state("left").pose)
    robot.clear_safety_stop("left")
    assert robot.fault() == ""
    # Released while still pressing: it may move out of the contact, and stops again if pushed
    # harder than at the release.
    robot.command_pose("left", np.concatenate([above, start[3:]]))
    robot.run(1000)
    assert np.linalg.norm(robot.state("left").wrench[:3]) < 1.0
    assert not robot.stopped("left")


def test_run_holds_the_last_command_and_reaches_it(robot):
    start = robot.state("right").pose
    rotation = Rotation.from_rotvec([0.0, 0.0, 0.3]) * Rotation.from_quat(np.roll(start[3:], -1))
    target = pose(start[:3] + [0.05, -0.05, 0.05], rotation)
    robot.command_pose("right", target)
    t0 = robot.time()
    robot.run(1500)
    assert robot.time() == pytest.approx(t0 + 1500 * robot.period())
    state = robot.state("right")
    assert np.linalg.norm(state.pose[:3] - target[:3]) < 1e-3
    q_err = Rotation.from_quat(np.roll(state.pose[3:], -1)) * rotation.inv()
    assert q_err.magnitude() < 1e-3
    np.testing.assert_allclose(robot.commanded_pose("right"), target, atol=1e-12)
    lower, upper = robot.joint_limits("right")
    assert np.all(state.q > lower) and np.all(state.q < upper)


def test_testbed_estimate_is_the_truth_plus_bounded_seeded_noise():
    simulator = sim.Simulator()
    truth = simulator.testbed_pose()
    a = sim.SimRobot(simulator, seed=3).testbed_pose_estimate()
    b = sim.SimRobot(simulator, seed=3).testbed_pose_estimate()
    c = sim.SimRobot(simulator, seed=4).testbed_pose_estimate()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    for estimate in (a, c):
        assert 0 < np.linalg.norm(estimate[:3] - truth[:3]) <= 0.005
        np.testing.assert_array_equal(estimate[3:], truth[3:])
    exact = sim.SimRobot(simulator, testbed_noise=0.0).testbed_pose_estimate()
    np.testing.assert_array_equal(exact, truth)


def test_bad_input_raises_clear_errors(robot):
    valid = "valid arms are 'left', 'right'"
    with pytest.raises(dlomimic.ParameterError, match=valid):
        robot.state("middle")
    with pytest.raises(dlomimic.ParameterError, match=valid):
        robot.command_pose("Left", robot.state("left").pose)
    before = robot.commanded_pose("left")
    bad = before.copy()
    bad[2] = np.nan
    with pytest.raises(dlomimic.InvalidSample, match=r"command_pose: pose must be finite"):
        robot.command_pose("left", bad)
    with pytest.raises(dlomimic.InvalidSample, match=r"unit quaternion"):
        robot.command_pose("left", np.concatenate([before[:3], 2 * before[3:]]))
    np.testing.assert_array_equal(robot.commanded_pose("left"), before)
    with pytest.raises(dlomimic.ParameterError, match=re.escape("pose must have shape (7,) [x y z qw qx qy qz], got (6,)")):
        robot.command_pose("left", before[:6])
    with pytest.raises(dlomimic.InvalidSample, match="force must be finite"):
        robot.command_gripper("left", float("nan"))
    with pytest.raises(dlomimic.ParameterError, match="force must be >= 0 N"):
        robot.command_gripper("left", -5.0)
    with pytest.raises(dlomimic.ParameterError, match="n_steps must be >= 0, got -1"):
        robot.run(-1)
    with pytest.raises(dlomimic.ParameterError, match=r"SafetyLimits.linear_speed \[m/s\] must be finite and > 0, got 0"):
        dlomimic.core.SafetyLimits(linear_speed=0.0)
    with pytest.raises(dlomimic.ParameterError, match="testbed_noise"):
        sim.SimRobot(robot.simulator, testbed_noise=-1.0)
