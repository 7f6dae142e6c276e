"""The camera protocol and what every locator shares: the RGB-D frame, the grasp geometry's
constants, and `MarkerNotFound`.

`run_plan` pauses at the start of every Grasp and asks its *locator* for the grasp pose:
``locator.locate(arm, grasp_spec) -> (7,)`` in the robot base frame, or it raises
:class:`MarkerNotFound` (a grasp never proceeds on a guess; defined here, without OpenCV, so that a
locator of one's own can raise it). A hardware user implements :class:`Camera` over their RGB-D
driver; the simulator's camera is :class:`dlomimic.simulation.SimCamera`.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .. import so3
from .._core import Error

__all__ = ["Camera", "GraspLocator", "Frame", "MarkerNotFound", "OPTICAL_FRAMES", "GRASP_OFFSET",
           "MARKER_THICKNESS", "quat_of", "pose_of"]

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



class Frame:
    """The RGB-D frame shape `detect_marker` reads (rgb, depth, intrinsics.fx..cy, camera_pose)."""

    class _Intrinsics:
        def __init__(self, fx: float, fy: float, cx: float, cy: float):
            self.fx, self.fy, self.cx, self.cy = fx, fy, cx, cy

    def __init__(self, rgb, depth, intrinsics, camera_pose):
        self.rgb, self.depth, self.camera_pose = rgb, depth, camera_pose
        self.intrinsics = self._Intrinsics(*(float(v) for v in intrinsics))

