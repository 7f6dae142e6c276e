"""Perception as objects: where to grasp, from a camera or from the simulator's truth.

- `camera`: the :class:`Camera` protocol, the RGB-D :class:`Frame`, the :class:`GraspLocator`
  protocol, :class:`MarkerNotFound` and the grasp geometry's constants (no OpenCV);
- `locators`: :class:`VisionLocator` (look-and-move over any camera) and :class:`OracleLocator`
  (the simulator's true tube axis);
- `detection`: the two-coloured ring marker detection in an RGB-D frame (OpenCV), over
  `axis_fit`, the tube-axis fit (SciPy).

Detection depends on the camera module, never the reverse; `import dlomimic.perception` and an
`OracleLocator` load neither OpenCV nor SciPy (a `VisionLocator` loads them with its first frame).
"""
from .camera import GRASP_OFFSET, MARKER_THICKNESS, Camera, GraspLocator, MarkerNotFound, pose_of, quat_of
from .locators import AXIS_ESTIMATORS, OracleLocator, VisionLocator, true_tube_axis

__all__ = ["Camera", "GraspLocator", "VisionLocator", "OracleLocator", "true_tube_axis", "MarkerNotFound",
           "GRASP_OFFSET", "MARKER_THICKNESS", "AXIS_ESTIMATORS", "pose_of", "quat_of"]
