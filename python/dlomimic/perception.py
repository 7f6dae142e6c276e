"""Perception as objects: where to grasp, from a camera or from the simulator's truth.

`run_plan` pauses at the start of every Grasp and asks its *locator* for the grasp pose:
``locator.locate(arm, grasp_spec) -> (7,)`` in the robot base frame, or it raises
:class:`MarkerNotFound` (a grasp never proceeds on a guess; defined here, without OpenCV, so that a
locator of one's own can raise it; `dlomimic.vision.MarkerNotFound` is the same class). Two
locators ship:

- :class:`VisionLocator` (the paper's look-and-move, Sec. IV-A-5) over any :class:`Camera`: it
  captures one RGB-D frame, detects the ring marker nearest the plan's arc length
  (:func:`dlomimic.vision.detect_marker`) and orients the grasp with ``grasp_orientation(R_ref, n)``;
- :class:`OracleLocator` reads the simulator's true tube centreline (perfect perception).

A hardware user implements :class:`Camera` over their RGB-D driver; nothing else changes. The
simulator's camera is :class:`dlomimic.sim.SimCamera`.

OpenCV and SciPy are imported when a frame is first processed, not when this module is imported.
"""
from __future__ import annotations

import time

from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from . import so3
from ._core import Error, ParameterError, grasp_orientation

__all__ = ["Camera", "GraspLocator", "VisionLocator", "OracleLocator", "MarkerNotFound", "GRASP_OFFSET",
           "MARKER_THICKNESS"]

#: Distance of the end-effector point (the pad centre) behind the tube axis at a grasp, along the
#: approach axis -a [m]: the 3 cm pads reach 1 cm beyond the axis and clear a table under the tube.
GRASP_OFFSET = 0.02
#: How far a ring marker stands out of the tube surface [m] (the scene's markers are 2 mm rings).
MARKER_THICKNESS = 0.002


class MarkerNotFound(Error):
    """The marker is not visible (too few pixels of one of its colours, or no adjacent pair)."""


#: Optical-frame conventions of `Camera.pose()` (`Camera.optical_frame`).
OPTICAL_FRAMES = ("opencv", "opengl")


@runtime_checkable
class Camera(Protocol):
    """An RGB-D camera whose pose in the robot base frame is known (e.g. mounted on the robot's head
    with its kinematics known, or calibrated).

    - ``capture() -> (rgb, depth)``: rgb (H, W, 3) uint8 top row first; depth (H, W) float32
      metres along the optical axis, registered to rgb (0 or NaN where there is no reading);
    - ``intrinsics``: (fx, fy, cx, cy) [px] of the pinhole model of those images;
    - ``pose() -> (7,)``: [x y z qw qx qy qz], the camera's optical frame in the robot base frame at
      the time of the last capture.
    - optional ``optical_frame``: "opencv" (x right, y down, z forward: ROS/OpenCV drivers; the
      default when absent) or "opengl" (x right, y up, looking along -z: MuJoCo's cameras).
    """

    intrinsics: tuple

    def capture(self) -> tuple[np.ndarray, np.ndarray]: ...

    def pose(self) -> np.ndarray: ...


class GraspLocator(Protocol):
    """``locate(arm, grasp_spec) -> (7,)``: the grasp pose in the robot base frame for the pending
    Grasp (`grasp_spec` is its GraspSpec: `arc_length` [m], `grasp_pose` the demonstrated grasp
    pose). Raises MarkerNotFound when it cannot see the marker. Optional attributes read by
    `run_plan` for the result: `name` (str) and `last_axis` ((3,) the tube axis it used)."""

    def locate(self, arm: str, grasp_spec) -> np.ndarray: ...


def quat_of(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion [w x y z] of a rotation matrix (so3.from_matrix)."""
    return so3.from_matrix(rotation)


def pose_of(transform: np.ndarray) -> np.ndarray:
    """Pose (7,) [x y z qw qx qy qz] of a (4, 4) homogeneous transform."""
    return np.concatenate([transform[:3, 3], quat_of(transform[:3, :3])])


def _rotation_of(pose) -> np.ndarray:
    from .vision import pose_matrix

    return pose_matrix(pose)[:3, :3]


def _grasp_pose(position: np.ndarray, axis: np.ndarray, reference_pose, grasp_offset: float) -> np.ndarray:
    """Grasp pose (7,): rotation grasp_orientation(R_ref, n), the end-effector point held
    `grasp_offset` behind the tube axis point `position` along -a (a = the rotation's z axis)."""
    R = np.asarray(grasp_orientation(_rotation_of(reference_pose), axis))
    return np.concatenate([position - grasp_offset * R[:, 2], quat_of(R)])


def _marker_field(marker: Any, name: str):
    return marker[name] if isinstance(marker, Mapping) else getattr(marker, name)


class _Frame:
    """The RGB-D frame shape `detect_marker` reads (rgb, depth, intrinsics.fx..cy, camera_pose)."""

    class _Intrinsics:
        def __init__(self, fx: float, fy: float, cx: float, cy: float):
            self.fx, self.fy, self.cx, self.cy = fx, fy, cx, cy

    def __init__(self, rgb, depth, intrinsics, camera_pose):
        self.rgb, self.depth, self.camera_pose = rgb, depth, camera_pose
        self.intrinsics = self._Intrinsics(*(float(v) for v in intrinsics))


class VisionLocator:
    """Look-and-move grasp localisation with a `Camera` (paper Sec. IV-A-5).

    camera: a :class:`Camera` (its pose is in the robot base frame, so is the result).
    markers: the scene's ring markers as recorded in a demonstration (``demo.scene["markers"]``):
        dicts (or objects) with ``arc_length`` [m], ``color_a``, ``color_b`` (RGB(A) in [0, 1]).
    tube_radius: the tube's radius [m] (``demo.scene["tube_radius"]``); the markers are
        `marker_thickness` [m] thicker.
    grasp_offset: the end-effector point is held this far behind the tube axis [m].

    ``locate(arm, grasp_spec)`` captures one frame, detects the marker whose arc length is nearest
    ``grasp_spec.arc_length`` (of several same-coloured candidates the one nearest the demonstrated
    grasp position ``grasp_spec.grasp_pose[:3]``), and returns the grasp pose (7,). ``last_detection``
    keeps the MarkerDetection of the last call and ``last_axis`` its axis.
    """

    name = "vision"

    def __init__(self, camera: Camera, markers: Sequence, *, tube_radius: float,
                 marker_thickness: float = MARKER_THICKNESS, grasp_offset: float = GRASP_OFFSET):
        for method in ("capture", "pose"):
            if not callable(getattr(camera, method, None)):
                raise ParameterError(f"VisionLocator: camera must have a {method}() method (dlomimic.perception."
                                     f"Camera), got {type(camera).__name__}")
        frame = getattr(camera, "optical_frame", "opencv")
        if frame not in OPTICAL_FRAMES:
            raise ParameterError(f"VisionLocator: camera.optical_frame must be one of {', '.join(OPTICAL_FRAMES)}; "
                                 f"got {frame!r}")
        self.markers = list(markers)
        if not self.markers:
            raise ParameterError("VisionLocator: the scene has no tube markers to grasp")
        for i, marker in enumerate(self.markers):
            for key in ("arc_length", "color_a", "color_b"):
                try:
                    _marker_field(marker, key)
                except (KeyError, AttributeError):
                    raise ParameterError(f"VisionLocator: marker {i} has no '{key}' (expected arc_length, "
                                         f"color_a, color_b)") from None
        for label, value in (("tube_radius", tube_radius), ("marker_thickness", marker_thickness),
                             ("grasp_offset", grasp_offset)):
            if not (np.isfinite(value) and value >= 0.0) or (label == "tube_radius" and value <= 0.0):
                raise ParameterError(f"VisionLocator: {label} must be finite and "
                                     f"{'> 0' if label == 'tube_radius' else '>= 0'} m, got {value!r}")
        self.camera = camera
        self.tube_radius = float(tube_radius)
        self.marker_thickness = float(marker_thickness)
        self.grasp_offset = float(grasp_offset)
        self.last_detection = None
        self.last_axis = None
        self.last_timing = None  # capture_s, detect_s of the last locate() [s]

    def locate(self, arm: str, grasp_spec) -> np.ndarray:
        from .vision import detect_marker

        arc_length = float(grasp_spec.arc_length)
        k = int(np.argmin([abs(float(_marker_field(m, "arc_length")) - arc_length) for m in self.markers]))
        start = time.perf_counter()
        rgb, depth = self.camera.capture()
        camera_pose = np.asarray(self.camera.pose(), float)
        captured = time.perf_counter()
        frame = _Frame(np.asarray(rgb), np.asarray(depth), self.camera.intrinsics, camera_pose)
        reference = np.asarray(grasp_spec.grasp_pose, float)
        detection = detect_marker(frame, _marker_field(self.markers[k], "color_a"),
                                  _marker_field(self.markers[k], "color_b"),
                                  self.tube_radius + self.marker_thickness, name=f"marker{k}",
                                  camera_pose=camera_pose, near=reference[:3],
                                  optical_frame=getattr(self.camera, "optical_frame", "opencv"))
        self.last_detection, self.last_axis = detection, detection.axis
        self.last_timing = {"capture_s": captured - start, "detect_s": time.perf_counter() - captured}
        return _grasp_pose(detection.position, detection.axis, reference, self.grasp_offset)


class OracleLocator:
    """Perfect perception (ablations, scenes whose camera cannot see a marker): the grasp pose
    of `VisionLocator` computed from the simulator's true tube centreline at the plan's arc length
    (position and axis n, in the robot base frame). ``last_axis`` keeps the axis used."""

    name = "oracle"

    def __init__(self, simulator, *, grasp_offset: float = GRASP_OFFSET):
        if not callable(getattr(simulator, "tube_centerline", None)):
            raise ParameterError(f"OracleLocator: expected a dlomimic.sim.Simulator, got {type(simulator).__name__}")
        self.simulator = simulator
        self.grasp_offset = float(grasp_offset)
        self.last_axis = None

    def locate(self, arm: str, grasp_spec) -> np.ndarray:
        from .vision import pose_matrix

        arc_length = float(grasp_spec.arc_length)
        c = self.simulator.tube_centerline()
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
        world = lambda a: np.array([np.interp(a, s, c[:, i]) for i in range(3)])
        T = np.linalg.inv(pose_matrix(self.simulator.base_pose()))
        p = T[:3, :3] @ world(arc_length) + T[:3, 3]
        n = T[:3, :3] @ (world(arc_length + 0.01) - world(arc_length - 0.01))
        n /= np.linalg.norm(n)
        self.last_axis = n
        return _grasp_pose(p, n, np.asarray(grasp_spec.grasp_pose, float), self.grasp_offset)
