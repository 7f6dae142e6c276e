"""The locators: where to grasp, from a camera or from the simulator's truth.

`run_plan` asks its locator for the grasp pose of every Grasp (`dlomimic.perception.GraspLocator`).
Two locators ship:

- :class:`VisionLocator` (the paper's look-and-move, Sec. IV-A-5) over any :class:`Camera`: it
  captures an RGB-D frame (or averages the depth of ``frames`` of them), detects the ring marker
  nearest the plan's arc length (:func:`dlomimic.perception.detection.detect_marker`; the axis from
  the marker alone or, ``axis="tube"``, refined by the bare tube beside it; with ``marker_width`` a
  marker half hidden is found from its visible half), looks again (``looks``, other ``views``) when
  it is not found or its axis is too uncertain, and orients the grasp with
  ``grasp_orientation(R_ref, n)``;
- :class:`OracleLocator` reads the simulator's true tube centreline (perfect perception).

OpenCV and SciPy (`dlomimic.perception.detection`) are imported when a frame is first processed,
not when this module is imported: the oracle needs neither.
"""
from __future__ import annotations

import time

from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import so3
from .._core import ParameterError, grasp_orientation
from .camera import GRASP_OFFSET, MARKER_THICKNESS, OPTICAL_FRAMES, Camera, Frame, MarkerNotFound, quat_of

__all__ = ["VisionLocator", "OracleLocator", "true_tube_axis", "AXIS_ESTIMATORS"]


def _rotation_of(pose) -> np.ndarray:
    return so3.pose_matrix(pose)[:3, :3]


def _grasp_pose(position: np.ndarray, axis: np.ndarray, reference_pose, grasp_offset: float) -> np.ndarray:
    """Grasp pose (7,): rotation grasp_orientation(R_ref, n), the end-effector point held
    `grasp_offset` behind the tube axis point `position` along -a (a = the rotation's z axis)."""
    R = np.asarray(grasp_orientation(_rotation_of(reference_pose), axis))
    return np.concatenate([position - grasp_offset * R[:, 2], quat_of(R)])


def _marker_field(marker: Any, name: str):
    return marker[name] if isinstance(marker, Mapping) else getattr(marker, name)


#: Axis estimators of `VisionLocator` (its ``axis`` option).
AXIS_ESTIMATORS = ("tube", "marker")


def _average_depth(depths: Sequence[np.ndarray]) -> np.ndarray:
    """The per-pixel mean of the depth images' readings (a reading: finite and > 0; a pixel with
    none in any image is NaN, a hole)."""
    stack = np.stack([np.asarray(d, dtype=np.float64) for d in depths])
    valid = np.isfinite(stack) & (stack > 0.0)
    count = valid.sum(axis=0)
    total = np.where(valid, stack, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan).astype(np.float32)


class VisionLocator:
    """Look-and-move grasp localisation with a `Camera` (paper Sec. IV-A-5).

    camera: a :class:`Camera` (its pose is in the robot base frame, so is the result).
    markers: the scene's ring markers as recorded in a demonstration (``demo.scene["markers"]``):
        dicts (or objects) with ``arc_length`` [m], ``color_a``, ``color_b`` (RGB(A) in [0, 1]).
    tube_radius: the tube's radius [m] (``demo.scene["tube_radius"]``); the markers are
        `marker_thickness` [m] thicker.
    grasp_offset: the end-effector point is held this far behind the tube axis [m].
    axis: the tube axis estimator: "tube" (the default): the cylinder fit of the marker's points
        joined by the bare tube's surface points within 8 cm of the marker (`detect_marker(...,
        tube_radius=...)`), a robust M-estimator (soft-L1 loss, gates re-set at 3 robust sigmas):
        within 0.3 deg from one frame at 2 mm of depth noise; "marker": the fit of the marker's own
        points alone (30 mm long: a short baseline, 1-3 degrees off from one frame at 2 mm; the two
        compared in docs/results.md, "Perception" and "Execution success against the head camera").
    frames: depth images averaged per look (the robot holds still while it looks): the per-pixel
        mean of the readings of `frames` captures (holes left out), the last colour image.
    marker_width: the markers' axial length [m] (``demo.scene["marker_width"]``); when given, a
        marker of which one half is hidden is located from the other half (`detect_marker`).
    looks: how many looks a Grasp gets before it fails. A look fails when the marker is not found
        or, with `max_axis_sigma_deg`, when its axis is more uncertain than that. After `looks`
        failed looks `locate` raises :class:`MarkerNotFound` naming every look and why it failed:
        it never returns a guess.
    views: other cameras (each a :class:`Camera` in the same base frame); look k (0, 1, ...) uses
        ``(camera, *views)[k % (1 + len(views))]``.
    between_looks: optional ``between_looks(look)`` called before every look after the first
        (look = 1, 2, ...): a small motion of a pan-tilt head, say; it returns when the motion is
        done.
    max_axis_sigma_deg: a look whose `MarkerDetection.axis_sigma_deg` (1-sigma, from the fit's
        covariance) exceeds this fails and is taken again (default: None, every detection counts).

    ``locate(arm, grasp_spec)`` detects the marker whose arc length is nearest
    ``grasp_spec.arc_length`` (of several same-coloured candidates the one nearest the demonstrated
    grasp position ``grasp_spec.grasp_pose[:3]``), and returns the grasp pose (7,). ``last_detection``
    keeps the MarkerDetection of the last call, ``last_axis`` its axis and ``last_looks`` one dict
    per look (view index, found, the detection's figures or the reason).
    """

    name = "vision"

    def __init__(self, camera: Camera, markers: Sequence, *, tube_radius: float,
                 marker_thickness: float = MARKER_THICKNESS, grasp_offset: float = GRASP_OFFSET,
                 axis: str = "tube", frames: int = 1, marker_width: float | None = None, looks: int = 1,
                 views: Sequence[Camera] = (), between_looks: Callable[[int], None] | None = None,
                 max_axis_sigma_deg: float | None = None):
        cameras = [camera, *views]
        for i, cam in enumerate(cameras):
            label = "camera" if i == 0 else f"views[{i - 1}]"
            for method in ("capture", "pose"):
                if not callable(getattr(cam, method, None)):
                    raise ParameterError(f"VisionLocator: {label} must have a {method}() method (dlomimic."
                                         f"perception.Camera), got {type(cam).__name__}")
            frame = getattr(cam, "optical_frame", "opencv")
            if frame not in OPTICAL_FRAMES:
                raise ParameterError(f"VisionLocator: {label}.optical_frame must be one of {', '.join(OPTICAL_FRAMES)}; "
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
        if axis not in AXIS_ESTIMATORS:
            raise ParameterError(f"VisionLocator: axis must be one of {', '.join(AXIS_ESTIMATORS)}; got {axis!r}")
        for label, value in (("frames", frames), ("looks", looks)):
            if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 1):
                raise ParameterError(f"VisionLocator: {label} must be an integer >= 1, got {value!r}")
        if marker_width is not None and not (np.isfinite(marker_width) and marker_width > 0.0):
            raise ParameterError(f"VisionLocator: marker_width must be finite and > 0 m, got {marker_width!r}")
        if max_axis_sigma_deg is not None and not (np.isfinite(max_axis_sigma_deg) and max_axis_sigma_deg > 0.0):
            raise ParameterError(f"VisionLocator: max_axis_sigma_deg must be finite and > 0 deg, got "
                                 f"{max_axis_sigma_deg!r}")
        if between_looks is not None and not callable(between_looks):
            raise ParameterError(f"VisionLocator: between_looks must be callable, got {type(between_looks).__name__}")
        self.camera = camera
        self.cameras = cameras
        # A candidate nearer another marker of the same colours than this one is not this marker:
        # half the arc length to the nearest such marker bounds how far from its expected position
        # it may be seen (None when its colours are its own).
        self._max_distance = []
        for i, marker in enumerate(self.markers):
            colours = (list(_marker_field(marker, "color_a"))[:3], list(_marker_field(marker, "color_b"))[:3])
            gaps = [abs(float(_marker_field(m, "arc_length")) - float(_marker_field(marker, "arc_length")))
                    for j, m in enumerate(self.markers) if j != i
                    and (list(_marker_field(m, "color_a"))[:3], list(_marker_field(m, "color_b"))[:3]) == colours]
            self._max_distance.append(0.5 * min(gaps) if gaps and min(gaps) > 0 else None)
        self.tube_radius = float(tube_radius)
        self.marker_thickness = float(marker_thickness)
        self.grasp_offset = float(grasp_offset)
        self.axis = axis
        self.frames = int(frames)
        self.marker_width = None if marker_width is None else float(marker_width)
        self.looks = int(looks)
        self.between_looks = between_looks
        self.max_axis_sigma_deg = None if max_axis_sigma_deg is None else float(max_axis_sigma_deg)
        self.last_detection = None
        self.last_axis = None
        self.last_looks: list[dict] = []
        self.last_timing = None  # capture_s, detect_s of the last locate() [s]

    def capture(self, view: int = 0) -> Frame:
        """One look's frame from camera `view` (0: `camera`, i: `views[i - 1]`): `frames` captures,
        their depth averaged, the pose in the base frame at the last."""
        camera = self.cameras[view]
        shots = [camera.capture() for _ in range(self.frames)]
        rgb, depth = shots[-1]
        if self.frames > 1:
            depth = _average_depth([d for _, d in shots])
        return Frame(np.asarray(rgb), np.asarray(depth), camera.intrinsics, np.asarray(camera.pose(), float))

    def detect(self, frame: Frame, k: int, near=None, view: int = 0):
        """The MarkerDetection of marker `k` in `frame` (of camera `view`), with this locator's
        estimator; raises MarkerNotFound."""
        from .detection import detect_marker

        marker = self.markers[k]
        return detect_marker(frame, _marker_field(marker, "color_a"), _marker_field(marker, "color_b"),
                             self.tube_radius + self.marker_thickness, name=f"marker{k}",
                             camera_pose=frame.camera_pose, near=near,
                             optical_frame=getattr(self.cameras[view], "optical_frame", "opencv"),
                             tube_radius=self.tube_radius if (self.axis == "tube" or self.marker_width) else None,
                             marker_width=self.marker_width, tube_refinement=self.axis == "tube",
                             max_distance=None if near is None else self._max_distance[k])

    def survey(self, near: Mapping[int, Sequence[float]] | None = None, view: int = 0) -> list[dict]:
        """Which markers one look of camera `view` sees, and how well: one dict per marker (index,
        arc_length, found, halves, pixels_a, pixels_b, quality, axis_sigma_deg, position, axis; or
        the reason it was not found). `near` maps a marker index to its approximate position (3,)
        in the base frame: markers that share their colours are told apart by it (without it each
        reports the largest candidate of its colours)."""
        frame = self.capture(view)
        out = []
        for k, marker in enumerate(self.markers):
            row = {"index": k, "arc_length": float(_marker_field(marker, "arc_length"))}
            try:
                row |= _look_row(self.detect(frame, k, None if near is None else near.get(k), view))
            except MarkerNotFound as error:
                row |= {"found": False, "reason": str(error)}
            out.append(row)
        return out

    def locate(self, arm: str, grasp_spec) -> np.ndarray:
        arc_length = float(grasp_spec.arc_length)
        k = int(np.argmin([abs(float(_marker_field(m, "arc_length")) - arc_length) for m in self.markers]))
        reference = np.asarray(grasp_spec.grasp_pose, float)
        start = time.perf_counter()
        capture_s = 0.0
        self.last_looks, self.last_detection, self.last_axis = [], None, None
        for look in range(self.looks):
            view = look % len(self.cameras)
            if look > 0 and self.between_looks is not None:
                self.between_looks(look)
            tick = time.perf_counter()
            frame = self.capture(view)
            capture_s += time.perf_counter() - tick
            try:
                detection = self.detect(frame, k, reference[:3], view)
            except MarkerNotFound as error:
                self.last_looks.append({"look": look, "view": view, "found": False, "reason": str(error)})
                continue
            row = {"look": look, "view": view} | _look_row(detection)
            if self.max_axis_sigma_deg is not None and not detection.axis_sigma_deg <= self.max_axis_sigma_deg:
                row |= {"found": False, "reason": f"axis uncertain: 1-sigma {detection.axis_sigma_deg:.2f} deg > "
                                                  f"{self.max_axis_sigma_deg:g} deg"}
                self.last_looks.append(row)
                continue
            self.last_looks.append(row)
            self.last_detection, self.last_axis = detection, detection.axis
            self.last_timing = {"capture_s": capture_s, "detect_s": time.perf_counter() - start - capture_s}
            return _grasp_pose(detection.position, detection.axis, reference, self.grasp_offset)
        self.last_timing = {"capture_s": capture_s, "detect_s": time.perf_counter() - start - capture_s}
        if self.looks == 1:
            raise MarkerNotFound(self.last_looks[0]["reason"])
        raise MarkerNotFound(f"marker{k} (arc length {_marker_field(self.markers[k], 'arc_length'):.3f} m) not found "
                             f"in {self.looks} looks: " + "; ".join(f"look {r['look'] + 1} (view {r['view']}): "
                                                                    f"{r['reason']}" for r in self.last_looks))


def _look_row(detection) -> dict:
    return {"found": True, "halves": detection.halves, "pixels_a": detection.pixels_a,
            "pixels_b": detection.pixels_b, "quality": detection.quality,
            "axis_sigma_deg": detection.axis_sigma_deg, "position": detection.position.tolist(),
            "axis": detection.axis.tolist()}


class OracleLocator:
    """Perfect perception (ablations, scenes whose camera cannot see a marker): the grasp pose
    of `VisionLocator` computed from the simulator's true tube centreline at the plan's arc length
    (position and axis n, in the robot base frame). ``last_axis`` keeps the axis used."""

    name = "oracle"

    def __init__(self, simulator, *, grasp_offset: float = GRASP_OFFSET):
        if not callable(getattr(simulator, "tube_centerline", None)):
            raise ParameterError(f"OracleLocator: expected a dlomimic.simulation.Simulator, got {type(simulator).__name__}")
        self.simulator = simulator
        self.grasp_offset = float(grasp_offset)
        self.last_axis = None

    def locate(self, arm: str, grasp_spec) -> np.ndarray:
        p, n = true_tube_axis(self.simulator, float(grasp_spec.arc_length))
        self.last_axis = n
        return _grasp_pose(p, n, np.asarray(grasp_spec.grasp_pose, float), self.grasp_offset)


def true_tube_axis(simulator, arc_length: float) -> tuple[np.ndarray, np.ndarray]:
    """The simulator's true tube axis at `arc_length` [m], in the robot base frame: the point (3,) on
    the centreline (linear between its nodes) and the unit tangent (3,) over +-1 cm around it."""
    c = np.asarray(simulator.tube_centerline())
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]

    def world(a: float) -> np.ndarray:
        return np.array([np.interp(a, s, c[:, i]) for i in range(3)])

    T = np.linalg.inv(so3.pose_matrix(simulator.base_pose()))
    n = T[:3, :3] @ (world(arc_length + 0.01) - world(arc_length - 0.01))
    return T[:3, :3] @ world(arc_length) + T[:3, 3], n / np.linalg.norm(n)
