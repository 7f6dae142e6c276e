"""Perception objects (dlomimic.perception): VisionLocator over any Camera, the OpenCV optical-frame
convention against the simulator's OpenGL one, OracleLocator, SimCamera, bad input, lazy imports."""
import subprocess
import sys

import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic.perception import GRASP_OFFSET, OracleLocator, VisionLocator, pose_of, quat_of
from dlomimic.so3 import pose_matrix


class OpenCvCamera:
    """The simulator's head camera as an OpenCV-convention driver would report it: the same images,
    the pose of the optical frame x right, y down, z forward (R_cv = R_gl diag(1, -1, -1))."""

    optical_frame = "opencv"

    def __init__(self, camera):
        self.camera = camera

    @property
    def intrinsics(self):
        return self.camera.intrinsics

    def capture(self):
        return self.camera.capture()

    def pose(self):
        T = pose_matrix(self.camera.pose())
        T[:3, :3] = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])
        return pose_of(T)


@pytest.fixture(scope="module")
def scene():
    simulator = sim.Simulator()
    simulator.reset()
    # The middle marker: the hands at rest hide the ones near the ends from the head camera.
    marker = min(simulator.params.markers, key=lambda m: abs(m.arc_length - 0.625))
    c = simulator.tube_centerline()
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
    T = np.linalg.inv(pose_matrix(simulator.base_pose()))
    truth = T[:3, :3] @ np.array([np.interp(marker.arc_length, s, c[:, i]) for i in range(3)]) + T[:3, 3]
    spec = dlomimic.core.GraspSpec(grasp_pose=np.r_[truth + [0, 0, GRASP_OFFSET], 0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0],
                              arc_length=marker.arc_length)
    return simulator, spec, truth


def test_vision_locator_finds_the_marker_in_either_optical_frame_convention(scene):
    simulator, spec, truth = scene
    camera = sim.SimCamera(simulator)
    gl = VisionLocator(camera, simulator.params.markers, tube_radius=simulator.params.tube_radius)
    pose_gl = gl.locate("left", spec)
    # The grasp point GRASP_OFFSET behind the detected axis point is within 5 mm of the truth's.
    R = pose_matrix(pose_gl)[:3, :3]
    assert np.linalg.norm(pose_gl[:3] + GRASP_OFFSET * R[:, 2] - truth) < 0.005
    assert gl.last_axis is not None and abs(np.linalg.norm(gl.last_axis) - 1.0) < 1e-9
    # Markers as recorded in a demonstration (dicts) and an OpenCV-convention camera: same pose.
    markers = sim.SceneParams().to_dict()["markers"]
    cv = VisionLocator(OpenCvCamera(sim.SimCamera(simulator)), markers, tube_radius=simulator.params.tube_radius)
    np.testing.assert_allclose(cv.locate("left", spec), pose_gl, atol=1e-9)
    # The oracle: the true axis point.
    oracle = OracleLocator(simulator).locate("left", spec)
    np.testing.assert_allclose(oracle[:3] + GRASP_OFFSET * pose_matrix(oracle)[:3, 2], truth, atol=1e-9)


def test_sim_camera_is_a_camera_seeded_per_capture(scene):
    simulator, _, _ = scene
    a, b = sim.SimCamera(simulator, 64, 48, depth_noise=0.002, seed=3), sim.SimCamera(simulator, 64, 48, depth_noise=0.002, seed=3)
    assert isinstance(a, dlomimic.perception.Camera)
    with pytest.raises(dlomimic.ParameterError, match=r"SimCamera.pose\(\): no frame captured yet"):
        a.pose()
    rgb, depth = a.capture()
    assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8 and depth.shape == (48, 64) and depth.dtype == np.float32
    first = depth.copy()
    np.testing.assert_array_equal(b.capture()[1], first)  # same seed, same capture index
    assert not np.array_equal(a.capture()[1], first)  # the next capture draws new noise
    fx, fy, cx, cy = a.intrinsics
    assert (cx, cy) == ((64 - 1) / 2, (48 - 1) / 2) and fx == fy > 0


def mjcf_pose_matrix(element):
    """4x4 pose of an MJCF element from its `pos` and `xyaxes` (y made orthogonal to x, z = x cross y)."""
    x, y = np.split(np.array(element.get("xyaxes").split(), float), 2)
    x /= np.linalg.norm(x)
    y -= (y @ x) * x
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    T[:3, 3] = np.array(element.get("pos").split(), float)
    return T


def test_sim_camera_pose_is_the_head_camera_in_the_robot_base_frame():
    """The truth from the scene's MJCF: the head camera is fixed in the robot's base body at `pos`,
    `xyaxes`; with the base moved and turned, its world pose (the renderer's) is the base pose
    composed with that, and SimCamera.pose() (the base frame) is that local pose."""
    import xml.etree.ElementTree as ET

    simulator = sim.Simulator()
    simulator.set_base_offset(0.02, -0.03, 0.05)
    simulator.reset()
    head = ET.fromstring(simulator.mjcf).find(".//body[@name='base']/camera[@name='head']")
    assert head is not None, "the head camera is not a child of the base body"
    local = mjcf_pose_matrix(head)
    world_base = pose_matrix(simulator.base_pose())
    p = simulator.params
    assert np.linalg.norm(world_base[:3, 3] - [p.base_x + 0.02, p.base_y - 0.03, 0.0]) < 1e-12  # moved
    camera = sim.SimCamera(simulator, 64, 48)
    camera.capture()
    np.testing.assert_allclose(pose_matrix(simulator.render_rgbd("head").camera_pose), world_base @ local, atol=1e-9)
    np.testing.assert_allclose(pose_matrix(camera.pose()), local, atol=1e-9)


def test_bad_input():
    with pytest.raises(dlomimic.ParameterError, match=r"VisionLocator: camera must have a capture\(\) method"):
        VisionLocator(object(), [], tube_radius=0.02)

    class Cam:
        intrinsics = (1, 1, 0, 0)
        optical_frame = "ros"

        def capture(self):
            return None

        def pose(self):
            return None

    with pytest.raises(dlomimic.ParameterError, match="optical_frame must be one of opencv, opengl; got 'ros'"):
        VisionLocator(Cam(), [{"arc_length": 1.0, "color_a": [1, 0, 0], "color_b": [0, 1, 0]}], tube_radius=0.02)
    Cam.optical_frame = "opencv"
    with pytest.raises(dlomimic.ParameterError, match="VisionLocator: the scene has no tube markers to grasp"):
        VisionLocator(Cam(), [], tube_radius=0.02)
    with pytest.raises(dlomimic.ParameterError, match="VisionLocator: marker 0 has no 'color_b'"):
        VisionLocator(Cam(), [{"arc_length": 1.0, "color_a": [1, 0, 0]}], tube_radius=0.02)
    with pytest.raises(dlomimic.ParameterError, match="VisionLocator: tube_radius must be finite and > 0 m, got 0"):
        VisionLocator(Cam(), [{"arc_length": 1.0, "color_a": [1, 0, 0], "color_b": [0, 1, 0]}], tube_radius=0)
    with pytest.raises(dlomimic.ParameterError, match="OracleLocator: expected a dlomimic.simulation.Simulator, got int"):
        OracleLocator(3)


def test_perception_does_not_import_opencv_until_used():
    code = ("import sys, dlomimic.perception, dlomimic.execution.session; "
            "print(sorted(m for m in ('cv2', 'scipy', 'dlomimic.perception.detection') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
