"""Ring-marker detection on rendered head-camera images of the scene, with depth noise, against the
ground truth of the simulator (the tube centerline at the marker's arc length)."""
import re

import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic import so3
from dlomimic.perception import detection

DEPTH_NOISE = 0.002  # Kinect-like depth noise at ~1.5 m [m]


def unit(v):
    return v / np.linalg.norm(v)


def truth(simulator, arc_length, frame="world"):
    """Position and axis (from arc length 0 onwards) of the tube axis at arc_length."""
    centerline = np.asarray(simulator.tube_centerline(frame))
    seg = simulator.tube_segment_length
    k = min(int(arc_length / seg), len(centerline) - 2)
    t = arc_length / seg - k
    position = centerline[k] + t * (centerline[k + 1] - centerline[k])
    axis = unit(centerline[k + 1] - centerline[k])
    if t < 1e-6 and k > 0:  # on a joint: the marker spans both segments
        axis = unit(axis + unit(centerline[k] - centerline[k - 1]))
    return position, axis


def tube_pose(params, yaw, dz=0.0, x=0.15):
    """A straight tube on the table centred at testbed (x, 0) (beyond the walls, in the middle of the
    camera's view), axis at `yaw` in the table plane."""
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    centre = np.array([x, 0.0, params.table_height + params.tube_radius + dz])
    start = centre - 0.5 * params.tube_length * axis
    return np.concatenate([start, [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]])


def marker_radius(params):
    return params.tube_radius + 0.002  # scene.cpp: the ring is 2 mm proud of the tube


@pytest.fixture(scope="module")
def simulator():
    return sim.Simulator()


def detect(frame, params, i, **kwargs):
    marker = params.markers[i]
    return detection.detect_marker(frame, marker.color_a, marker.color_b, marker_radius(params),
                                name=f"marker{i}", tube_radius=params.tube_radius, **kwargs)


@pytest.mark.parametrize("yaw_deg", [90.0, 75.0, 110.0])
def test_marker_position_and_axis_within_5mm_and_3deg(simulator, yaw_deg):
    params = simulator.params
    simulator.set_tube_pose(tube_pose(params, np.radians(yaw_deg)))
    frame = simulator.render_rgbd("head", depth_noise=DEPTH_NOISE, seed=int(yaw_deg))
    detected = 0
    for i, marker in enumerate(params.markers):
        position, axis = truth(simulator, marker.arc_length)
        try:
            found = detect(frame, params, i)
        except detection.MarkerNotFound:
            continue  # out of view or behind an arm: an error, never a wrong pose
        detected += 1
        assert np.linalg.norm(found.position - position) < 0.005, (i, found.position, position)
        angle = np.degrees(np.arccos(np.clip(found.axis @ axis, -1.0, 1.0)))
        assert angle < 3.0, (i, angle)
        assert 0.0 < found.quality <= 1.0 and found.residual_rms < 0.005
    assert detected >= 2


def test_the_axis_sign_follows_the_colour_order(simulator):
    params = simulator.params
    simulator.set_tube_pose(tube_pose(params, np.radians(90.0)))
    frame = simulator.render_rgbd("head")
    marker = params.markers[1]
    forward = detect(frame, params, 1)
    backward = detection.detect_marker(frame, marker.color_b, marker.color_a, marker_radius(params))
    assert forward.axis @ backward.axis < -0.999
    np.testing.assert_allclose(forward.position, backward.position, atol=1e-3)


def test_points_in_the_robot_base_frame(simulator):
    params = simulator.params
    simulator.set_base_offset(0.01, -0.008, 0.001)
    try:
        simulator.set_tube_pose(tube_pose(params, np.radians(95.0)))
        frame = simulator.render_rgbd("head", depth_noise=DEPTH_NOISE, seed=3)
        # The camera pose in the base frame (the robot's own kinematics): base^-1 * camera (world).
        camera_in_base = detection.pose_in_frame(frame.camera_pose, simulator.base_pose())
        found = detect(frame, params, 1, camera_pose=camera_in_base)
        position, axis = truth(simulator, params.markers[1].arc_length, frame="base")
        assert np.linalg.norm(found.position - position) < 0.005
        assert np.degrees(np.arccos(np.clip(found.axis @ axis, -1, 1))) < 3.0
    finally:
        simulator.set_base_offset(0.0, 0.0, 0.0)


def test_a_marker_out_of_view_is_a_clear_error(simulator):
    params = simulator.params
    pose = tube_pose(params, np.radians(90.0))
    pose[0] += 3.0  # 3 m beyond the table, outside the camera's view
    simulator.set_tube_pose(pose)
    frame = simulator.render_rgbd("head")
    with pytest.raises(detection.MarkerNotFound) as error:
        detect(frame, params, 1)
    # (other things in view may share a colour: the walls are blue like marker 1's half a)
    assert re.fullmatch(
        r"marker 'marker1' not visible: \d+ pixels of colour a and \d+ pixels of colour b, "
        r"no adjacent pair of blobs with at least 30 pixels each",
        str(error.value),
    )
    assert isinstance(error.value, dlomimic.Error)


def test_an_occluded_marker_is_a_clear_error(simulator):
    params = simulator.params
    simulator.set_tube_pose(tube_pose(params, np.radians(90.0), dz=-0.1))  # under the table top
    frame = simulator.render_rgbd("head")
    with pytest.raises(detection.MarkerNotFound, match=r"marker 'marker1' not visible: \d+ pixels of colour a"):
        detect(frame, params, 1)


def test_bad_arguments(simulator):
    frame = simulator.render_rgbd("head")
    with pytest.raises(ValueError, match="too unsaturated to segment by hue"):
        detection.detect_marker(frame, [0.5, 0.5, 0.5], [0, 1, 0], 0.02)
    with pytest.raises(ValueError, match=r"a marker colour is RGB\(A\) in \[0, 1\], got \[255"):
        detection.detect_marker(frame, [255, 0, 0], [0, 1, 0], 0.02)
    with pytest.raises(ValueError, match="marker radius must be > 0 m, got 0"):
        detection.detect_marker(frame, [1, 0, 0], [0, 1, 0], 0.0)


def test_pose_helpers_against_numpy():
    pose = np.array([0.1, -0.2, 0.3, np.cos(0.4), 0.0, np.sin(0.4), 0.0])
    T = so3.pose_matrix(pose)
    c, s = np.cos(0.8), np.sin(0.8)
    np.testing.assert_allclose(T[:3, :3], [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-12)
    frame = np.array([1.0, 2.0, 0.0, np.cos(0.3), 0.0, 0.0, np.sin(0.3)])
    relative = detection.pose_in_frame(pose, frame)
    np.testing.assert_allclose(so3.pose_matrix(frame) @ so3.pose_matrix(relative), T, atol=1e-12)
